"""The kernel's own components, registered like any plugin's: the two evaluators."""

from gaframe.hookspecs import hookimpl
from gaframe.specs import EvaluatorSpec


@hookimpl
def gaframe_evaluators():
    yield EvaluatorSpec(
        name="serial",
        factory="gaframe.evaluation:SerialEvaluator",
        summary="evaluate in this process",
    )
    yield EvaluatorSpec(
        name="processes",
        factory="gaframe.evaluation:ProcessEvaluator",
        summary="evaluate in a pool of worker processes (options: workers, chunks_per_worker)",
    )
