"""Registers the MLflow tracker with gaframe."""

from gaframe import TrackerSpec, hookimpl


@hookimpl
def gaframe_trackers():
    yield TrackerSpec(name="mlflow", factory="gaframe_mlflow.tracker:MlflowTracker",
                      summary="MLflow: params, a metric row a generation, the run's files "
                              "(options: tracking_uri, experiment)")
