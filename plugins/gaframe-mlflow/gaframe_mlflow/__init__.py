"""gaframe-mlflow: a run's parameters, metrics and files in MLflow (``gaframe run --track mlflow``)."""

from gaframe_mlflow.writer import wait

__all__ = ["wait"]
