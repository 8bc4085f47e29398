"""gaframe-mlflow: a run's parameters, metrics and files in MLflow (``gaframe run --track mlflow``)."""

__all__ = ["wait"]


def wait() -> None:
    """Block until everything this process's MLflow runs sent is in the store (``writer.wait``); imported
    only when called, so that listing the plugins loads nothing of it."""
    from gaframe_mlflow.writer import wait as waiting

    waiting()
