"""Registers the TensorBoard tracker with gaframe."""

from gaframe import TrackerSpec, hookimpl


@hookimpl
def gaframe_trackers():
    yield TrackerSpec(name="tensorboard", factory="gaframe_tensorboard.tracker:TensorboardTracker",
                      summary="TensorBoard event files in the run directory: the scalars and each "
                              "generation's fitness histogram (options: logdir, bins)")
