"""Registers the dask evaluator with gaframe."""

from gaframe import EvaluatorSpec, hookimpl


@hookimpl
def gaframe_evaluators():
    yield EvaluatorSpec(
        name="dask",
        factory="gaframe_dask.evaluator:DaskEvaluator",
        summary="evaluate on a Dask cluster: an embedded LocalCluster, or one at `address` "
                "(options: address, workers, chunks_per_worker)",
    )
