"""Registers the novelty and MAP-Elites engines with gaframe, and draws a MAP-Elites run's archive."""

from gaframe import EngineSpec, hookimpl


@hookimpl
def gaframe_engines():
    yield EngineSpec(name="novelty", factory="gaframe_novelty.engine:NoveltyGA",
                     summary="the GA's breeding, parents ranked by fitness + weight * novelty of their behaviour "
                             "(options: weight=1.0, neighbours=15, archive=500, add=2, mates=1): for sparse rewards")
    yield EngineSpec(name="map-elites", factory="gaframe_novelty.mapelites:MapElites",
                     summary="MAP-Elites: the fittest table of each cell of the game's behaviour descriptor, "
                             "children of elites drawn at random (option: bins=10 per dimension)")
    yield EngineSpec(name="credit", factory="gaframe_novelty.credit:CreditGA",
                     summary="the GA with credit-aware crossover: each entry of a child from the parent that does "
                             "better from that entry (policy switching on the game's credit): for sparse rewards "
                             "where the dynamics are known")
    yield EngineSpec(name="blame", factory="gaframe_novelty.blame:BlameGA",
                     summary="plus selection whose mutation is aimed at the entries the game's credit blames "
                             "(options: blamed=0.3, rate=0.25): for a game whose credit says where a table "
                             "went wrong, as the maze's does")


@hookimpl
def gaframe_run_finished(run, result):
    """A map-elites run's archive.png, beside its other pictures, from its last checkpoint."""
    if str(run.config.engine).rpartition(":")[2] != "map-elites" or run.path is None:
        return
    checkpoint = run.path / "checkpoint.npz"
    if checkpoint.exists():
        from gaframe_novelty.picture import draw_archive

        draw_archive(checkpoint, run.path / "archive.png")
