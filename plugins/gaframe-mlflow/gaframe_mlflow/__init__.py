"""gaframe-mlflow: a run's parameters, metrics and files in MLflow (``gaframe run --track mlflow``)."""
