"""The kernel's own components, registered like any plugin's: the two evaluators."""

from gaframe.contract.hookspecs import hookimpl
from gaframe.contract.specs import EvaluatorSpec


@hookimpl
def gaframe_evaluators():
    yield EvaluatorSpec(
        name="serial",
        factory="gaframe.runtime.evaluators:SerialEvaluator",
        summary="evaluate in this process",
    )
    yield EvaluatorSpec(
        name="processes",
        factory="gaframe.runtime.evaluators:ProcessEvaluator",
        summary="evaluate in a pool of worker processes (options: workers, chunks_per_worker)",
    )
