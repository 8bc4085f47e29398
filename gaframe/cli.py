"""The ``gaframe`` command: run, resume, eval, show, explain, slim, plot, sweep, plugins, new-plugin.

A user's mistake prints one line, ``error: ...``, and exits with status 2.
"""

from __future__ import annotations

import dataclasses
import math
import os
import signal
import sys
import threading
import time
import traceback
import warnings
from pathlib import Path
from typing import Any

import click
import numpy as np

from gaframe.contract.errors import GaframeError
from gaframe.contract.specs import KINDS
from gaframe.runtime.config import RunConfig, parse_sets
from gaframe.runtime.registry import get_registry

DEFAULTS = {f.name: f.default for f in dataclasses.fields(RunConfig) if f.default is not dataclasses.MISSING}


def _opt(*decls: str, help: str, default_text: str | None = None, **kw: Any):
    """An option whose value is None unless given, so a --config file's value can stand."""
    name = decls[-1] if not decls[-1].startswith("-") else decls[0].lstrip("-").replace("-", "_")
    shown = default_text if default_text is not None else DEFAULTS.get(name)
    if shown is not None:
        help = f"{help}  [default: {shown}]"
    return click.option(*decls, default=None, help=help, **kw)


@click.group(context_settings={"help_option_names": ["-h", "--help"], "show_default": True, "max_content_width": 100})
@click.version_option(package_name="gaframe")
def cli() -> None:
    """Evolve game-AI controllers as perception-action lookup tables."""


@cli.command()
@_opt("--env", "env", help="Environment (game) to learn, e.g. vehicle.")
@_opt("--config", "config_file", type=click.Path(dir_okay=False), help="TOML file with run settings.")
@_opt("--engine", help="Search engine.",
      default_text="generational (the paper's GA); the game may suggest another: credit on a Gymnasium toy-text grid")
@_opt("--selection", help="Selection scheme.")
@_opt("--crossover", help="Crossover operator.")
@_opt("--mutation", help="Mutation operator.",
      default_text="bitflip, or the game's suggestion with its suggested engine (entry on a toy-text grid)")
@_opt("--evaluator", help="Evaluator.",
      default_text="serial where the game's batch path plays, else processes if >1 core is free")
@_opt("--perception", help="Perception.", default_text="the environment's")
@_opt("--codec", help="Action codec.", default_text="the environment's")
@_opt("--fitness", help="Fitness function.", default_text="the environment's")
@_opt("--population", type=int, help="Population size.")
@_opt("--generations", type=int, help="Generation limit (of each round).",
      default_text="100, or the game's suggestion (1000 on a Gymnasium toy-text grid)")
@_opt("--rounds", type=int, help="Learning rounds (iterated learning): a round that ends unsolved starts the next "
                                 "from the elitist.")
@_opt("--stagnation", type=int, help="End a round when the best has not improved for this many generations.",
      default_text="off: a round ends at its generation limit")
@_opt("--crossover-rate", type=float, help="Probability a pair is crossed over.")
@_opt("--mutation-rate", type=float, help="Mutation rate (see the operator).",
      default_text="0.05, or the game's suggestion with its suggested engine (0.02 an entry on a toy-text grid)")
@_opt("--elitism", type=int, help="Genomes copied unchanged each generation.")
@_opt("--series-length", "-m", "series_length", type=int, help="Action series length m.",
      default_text="the environment's")
@_opt("--target", type=float, help="Stop when the elitist reaches this fitness.")
@_opt("--seed", type=int, help="Master seed.", default_text="random, recorded in config.toml")
@_opt("--episodes", type=int, help="Episodes per scenario in one evaluation, each with its own seed.")
@_opt("--validation", type=int,
      help="Held-out evaluations re-scoring the elitist of a game that is not deterministic.")
@_opt("--max-steps", type=int, help="Steps an episode may take before the run stops with an error (endless games).")
@_opt("--episode-seconds", type=float,
      help="Seconds an episode may take before the run stops with an error (a batch path: this times its "
           "tables); 0: none.")
@_opt("--rollout", type=click.Choice(["auto", "batch", "reference"]),
      help="auto: the game's batch path where it plays these components; reference: one episode at a time.")
@_opt("--out", type=click.Path(file_okay=False), help="Run directory (must not exist).",
      default_text="runs/<env>-<timestamp>")
@_opt("--from", "seed_from", type=click.Path(file_okay=False),
      help="Seed the population with this run's elitist (iterated learning).")
@click.option("--set", "sets", multiple=True, metavar="KEY=VALUE",
              help="Component option: KEY for the environment, KIND.KEY for another (selection.size=5), "
                   "track.NAME.KEY for a tracker's.")
@click.option("--track", "track", multiple=True, metavar="NAME",
              help="Log the run to an experiment tracker too (mlflow, tensorboard; may be repeated).")
@click.option("--quiet", "-q", is_flag=True, help="Print nothing but errors.")
def run(config_file: str | None, out: str | None, seed_from: str | None, sets: tuple[str, ...],
        track: tuple[str, ...], quiet: bool, **flags: Any) -> None:
    """Evolve a controller for an environment and write a run directory."""
    from gaframe.runtime.run import Run

    data: dict[str, Any] = RunConfig.load(config_file) if config_file else {}
    data.update({k: v for k, v in flags.items() if v is not None})
    where = config_file or "command line"
    if "env" not in data:
        raise GaframeError("no environment given: pass --env NAME (see `gaframe plugins`)")
    config = RunConfig.from_mapping(data, where=where).with_options(parse_sets(sets)).with_tracks(track)
    progress = None if quiet else Progress()
    run_ = Run(config, out, seed_from=seed_from, progress=progress)
    result = _execute(run_, progress)
    if progress:
        progress.close()
    if not quiet:
        _summary(result, run_.config.target)


@cli.command()
@click.argument("run_dir", type=click.Path(file_okay=False))
@_opt("--generations", type=int, help="New generation limit.", default_text="the run's")
@click.option("--quiet", "-q", is_flag=True, help="Print nothing but errors.")
def resume(run_dir: str, generations: int | None, quiet: bool) -> None:
    """Continue a run from its checkpoint, exactly where it stopped."""
    from gaframe.runtime.run import Run

    progress = None if quiet else Progress()
    run_ = Run.resume(run_dir, generations, progress=progress)
    if run_.generation_solved is not None and run_.finished:
        if not quiet:
            click.echo(f"{run_dir}: already solved at generation {run_.generation_solved}; nothing to do")
        return
    result = _execute(run_, progress)  # plays on, or only writes the files a kill after the last checkpoint left out
    if progress:
        progress.close()
    if not quiet:
        _summary(result, run_.config.target)


def _execute(run_: Any, progress: Any) -> Any:
    """``run_.execute()``; stopped by Ctrl-C or SIGTERM, it says what its run directory now holds and the way on."""
    try:
        result = run_.execute()
    except (click.exceptions.Abort, KeyboardInterrupt) as exc:
        run_.tracking.wait(quiet=True)  # a tracker writing in the background ends its record (KILLED)
        if progress:
            progress.close()
        terminated = Terminated.behind(exc)
        where = run_.directory.path if run_.directory is not None else None
        if where is None or not where.exists():
            state = "nothing was written"
        elif (where / "checkpoint.npz").exists():
            state = (f"the checkpoint in {where} holds the last finished generation; "
                     f"continue with: gaframe resume {where}")
        else:
            state = (f"{where} holds no checkpoint yet (no generation finished): "
                     f"gaframe resume {where} starts it afresh")
        click.echo(f"\n{'terminated' if terminated else 'interrupted'}: {state}", err=True)
        sys.exit(143 if terminated else 130)
    except BaseException:
        run_.tracking.wait(quiet=True)
        raise
    run_.wait_for_trackers()  # the command's end: what the trackers sent is stored, or it is an error
    return result


@cli.command(name="eval")
@click.argument("run_dir", type=click.Path(file_okay=False), required=False)
@click.option("--controller", type=click.Path(dir_okay=False), default=None,
              help="Play this controller file (written by gaframe slim) instead of a run's elitist.")
@click.option("--env", "env", default=None,
              help="With --controller: the game to play it in.  [default: the one it was slimmed on]")
@click.option("--set", "sets", multiple=True, metavar="KEY=VALUE",
              help="Environment option to change, e.g. course=hairpin.")
@click.option("--png", type=click.Path(dir_okay=False), default=None,
              help="Also draw the episodes to this PNG (must not exist).")
@click.option("--seeds", type=click.IntRange(min=1), default=None, metavar="N",
              help="Also score it on N new episode seeds (random starts, random levels), the held-out seeds "
                   "a run's --validation plays: mean, range and how many reach the target.")
def eval_(run_dir: str | None, controller: str | None, env: str | None, sets: tuple[str, ...],
          png: str | None, seeds: int | None) -> None:
    """Play a run's elitist (or a slimmed controller) again, optionally in another setting; print its fitness."""
    from gaframe.runtime.compose import check_pairing
    from gaframe.runtime.directory import RunDirectory
    from gaframe.runtime.elitist import load_elitist_bits
    from gaframe.runtime.problem import Problem

    if (run_dir is None) == (controller is None):
        raise GaframeError("eval plays a run directory (gaframe eval RUN) or a controller file "
                           "(gaframe eval --controller FILE), one of the two")
    if env is not None and controller is None:
        raise GaframeError("--env goes with --controller; a run directory plays its own environment")
    if png:
        from gaframe.runtime.directory import new_file

        png = new_file(png, (".png",), "--png")
    if controller is not None:
        from gaframe.tools.slim import controller_config, load

        slimmed = load(controller)
        config = controller_config(slimmed, controller, env, parse_sets(sets))
        where, seed = controller, slimmed.seed
    else:
        directory = RunDirectory.open(run_dir)
        config = RunConfig.from_mapping(RunConfig.load(directory.config_path), where=str(directory.config_path))
        config = config.with_options(parse_sets(sets)).resolved()
        where, seed = f"the elitist of {run_dir}", int(directory.read_json("result.json").get("elitist_seed", 0))
    check_pairing(config, get_registry())
    task = Problem.of(config).build()
    if controller is not None:
        if slimmed.layout != task.layout:
            lay = lambda t: f"n={t.n}, k={t.k}, m={t.m}"  # noqa: E731
            raise GaframeError(f"{controller}: the controller is a table of {lay(slimmed.layout)}; this setting "
                               f"needs {lay(task.layout)}")
        genome = slimmed.genome()
    else:
        genome = load_elitist_bits(run_dir)
        if genome.shape[0] != task.layout.genome_length:
            raise GaframeError(f"{where} has {genome.shape[0]} bits; this setting needs {task.layout.genome_length}")
    episodes = task.play(genome, seed)
    per = task.episodes_per_scenario
    for i, fit in enumerate(task.scenario_fitness(episodes)):
        label = task.scenario_name(i)
        click.echo(f"{label}: fitness {fit:.4f} in {episodes[i * per].steps} steps")
    click.echo(f"fitness {task.fitness_of(episodes):.4f}")
    if seeds:
        _eval_seeds(task, genome, config, seeds)
    if png:
        from gaframe.runtime.directory import writing_new

        with writing_new(png, "--png") as tmp:
            if not task.draw(episodes[::per], tmp):
                raise GaframeError(f"environment {config.env!r} cannot draw episodes (it has no draw method)")


def _eval_seeds(task: Any, genome: Any, config: RunConfig, count: int) -> None:
    """``gaframe eval --seeds N``: the genome on N held-out seeds, played as training plays them."""
    if task.deterministic:
        click.echo(f"on {count} new seeds: the same episodes each time ({config.env} does not depend on the "
                   f"seed in this setting)")
        return
    import numpy as np

    from gaframe.runtime.seeds import validation_seed

    per = np.stack([task.scenario_scores(genome[None, :], validation_seed(config.seed, i))[:, 0]
                    for i in range(count)])  # (seeds, scenarios)
    values = per.mean(axis=1) if task.aggregate == "mean" else per.min(axis=1)
    solved = int(np.count_nonzero(values >= config.target))
    click.echo(f"on {count} new seeds: fitness mean {values.mean():.4f}, min {values.min():.4f}, "
               f"max {values.max():.4f}; {solved}/{count} reach the target {config.target:g}")


@cli.command()
@click.argument("run_dir", type=click.Path(file_okay=False))
@click.option("--format", "fmt", type=click.Choice(["text", "json", "csv", "markdown"]), default="text",
              help="Output format.")
@click.option("--alternatives", type=click.Choice(["auto", "all", "positions"]), default="auto",
              help="Ablation: every other series of an entry (all), each action position over its other "
                   "actions (positions), or all when an entry has at most 256 series (auto).")
@click.option("--evaluator", default=None, help="Evaluator of the variant tables.  [default: as a run picks]")
def explain(run_dir: str, fmt: str, alternatives: str, evaluator: str | None) -> None:
    """Each entry the elitist used: its perception in words, actions, decisions, and an ablation."""
    from gaframe.tools.explain import explain as explain_run

    click.echo(explain_run(run_dir, alternatives=alternatives, evaluator=evaluator).render(fmt))


@cli.command()
@click.argument("run_dir", type=click.Path(file_okay=False))
@click.option("--out", type=click.Path(dir_okay=False), required=True, help="Controller file to write (must not exist).")
@click.option("--default", "default", default="most-frequent", metavar="most-frequent|ACTION[,ACTION...]",
              help="The series of every code the elitist never saw: the most frequent entry's, or actions "
                   "by name or code.")
def slim(run_dir: str, out: str, default: str) -> None:
    """Write the elitist's used entries, plus a default, as a controller file for gaframe eval --controller."""
    from gaframe.tools.slim import slim as slim_run

    data = slim_run(run_dir, out, default)
    click.echo(f"wrote {out}: {data['entries_used']} of {data['entries_total']} entries, default "
               f"{', '.join(data['default']['actions'])} ({data['default']['rule']})")


@cli.command()
@click.argument("run_dir", type=click.Path(file_okay=False))
def show(run_dir: str) -> None:
    """Summarize a run directory."""
    from gaframe.runtime.directory import RunDirectory

    directory = RunDirectory.open(run_dir)
    config = RunConfig.from_mapping(RunConfig.load(directory.config_path), where=str(directory.config_path))
    history = directory.read_history()
    click.echo(f"run        {directory.path}")
    click.echo(f"env        {config.env}  (perception {config.perception}, codec {config.codec}, "
               f"fitness {config.fitness}, m={config.series_length})")
    click.echo(f"ga         {config.engine}, {config.selection}, {config.crossover} @ {config.crossover_rate}, "
               f"{config.mutation} @ {config.mutation_rate}, population {config.population}, "
               f"elitism {config.elitism}, seed {config.seed}")
    options = {k: v for k, v in config.options.items() if v}
    if options:
        click.echo("options    " + "; ".join(f"{k}: " + ", ".join(f"{a}={b}" for a, b in v.items())
                                            for k, v in options.items()))
    if history:
        click.echo(f"progress   {sparkline([h['best'] for h in history])}  best per generation")
    result_path = directory.path / "result.json"
    if not result_path.exists():
        if not (directory.path / "checkpoint.npz").exists():
            click.echo(f"status     stopped before its first generation finished; gaframe resume {run_dir} "
                       f"starts it afresh from its config.toml")
            return
        click.echo(f"status     unfinished after {len(history)} generations (gaframe resume {run_dir})")
        return
    result = directory.read_json("result.json", keys=("best_fitness", "solved", "generation_solved",
                                                       "generations", "evaluations", "wall_seconds"))
    status = (f"solved at generation {result['generation_solved']}" if result["solved"]
              else f"not solved in {result['generations']} generations")
    if result.get("round", 1) > 1:  # iterated learning
        status += f" (round {result['round']}; rounds began at generations {result.get('round_starts')})"
    click.echo(f"result     best fitness {result['best_fitness']:.4f}, {status}, "
               f"{result['evaluations']} evaluations, {result['wall_seconds']:.1f} s, "
               f"{result.get('evaluation_path', 'reference')} path")
    if result.get("validation_fitness") is not None:
        click.echo(f"validation fitness {result['validation_fitness']:.4f} on {result['validation_evaluations']} "
                   f"held-out evaluations (the training best overstates a game that is not deterministic)")
    elitist = directory.read_json("elitist.json", keys=("used_entries", "entries", "rules"))
    click.echo(f"elitist    {elitist['used_entries']} of {elitist['entries']} entries used:")
    for rule in elitist["rules"][:16]:
        click.echo(f"           {rule}")
    if len(elitist["rules"]) > 16:
        click.echo(f"           ... {len(elitist['rules']) - 16} more in elitist.json")


@cli.command(name="sweep")
@click.option("--env", "env", required=True, help="Environment (game) to learn.")
@click.option("--config", "config_file", type=click.Path(dir_okay=False), default=None,
              help="TOML file with the base run settings.")
@click.option("--seeds", default="20", metavar="N|FIRST-LAST",
              help="Seeds per setting: N is 0..N-1; FIRST-LAST a range of its own, e.g. 200-399 for design "
                   "seeds kept apart from the 0..19 a table reports.")
@click.option("--vary", "vary", multiple=True, metavar="KEY=V1|V2|...",
              help="A run setting or component option to vary, values split by |, e.g. series_length=1|2|3 "
                   "or course=oval|hairpin (a comma stays in a value: course=oval|oval,chicane).")
@click.option("--set", "sets", multiple=True, metavar="KEY=VALUE", help="Component option for every run.")
@click.option("--track", "track", multiple=True, metavar="NAME",
              help="Log the sweep to an experiment tracker (one parent record, a child per run; may be repeated).")
@click.option("--jobs", type=int, default=1, help="Whole runs at once: this process and J - 1 worker processes.")
@click.option("--out", type=click.Path(file_okay=False), required=True,
              help="Sweep directory (must not exist, unless --resume).")
@click.option("--resume", is_flag=True, default=False,
              help="Finish the interrupted sweep in --out (same settings): finished runs are kept, "
                   "unfinished ones go on from their checkpoint.")
@click.option("--evaluator", default="serial", help="Evaluator of each run.")
@click.option("--generations", type=int, default=None, help="Generation limit.  [default: 100]")
@click.option("--population", type=int, default=None, help="Population size.  [default: 100]")
def sweep_(env: str, config_file: str | None, seeds: str, vary: tuple[str, ...], sets: tuple[str, ...],
           track: tuple[str, ...], jobs: int, out: str, resume: bool, evaluator: str, generations: int | None,
           population: int | None) -> None:
    """Run every setting with several seeds and tabulate how often each solved (95% Wilson intervals),
    and how often generation 1, the random initial population, already did."""
    from gaframe.tools.sweep import Variation, seed_range, sweep

    seed_list = seed_range(seeds)
    data: dict[str, Any] = RunConfig.load(config_file) if config_file else {}
    data.update({"env": env, "evaluator": evaluator})
    data.update({k: v for k, v in (("generations", generations), ("population", population)) if v is not None})
    base = RunConfig.from_mapping(data, where=config_file or "command line").with_options(parse_sets(sets)) \
        .with_tracks(track)
    bar = SweepBar()
    try:
        rows = sweep(base, [Variation.parse(v) for v in vary], seed_list, Path(out), jobs,
                     resume=resume, progress=bar)
    except (click.exceptions.Abort, KeyboardInterrupt) as exc:  # Ctrl-C or SIGTERM: say how to finish it
        bar.close()
        terminated = Terminated.behind(exc)
        click.echo(f"\n{'terminated' if terminated else 'interrupted'}: the sweep's finished runs are kept and "
                   f"each unfinished one has its checkpoint; finish it with the same command and --resume",
                   err=True)
        sys.exit(143 if terminated else 130)
    finally:
        bar.close()
    width = max(len("setting"), *(len(r["setting"]) for r in rows))
    click.echo(f"{'setting':<{width}} {'solved':>8} {'95% interval':>13} {'gen 1':>7} {'median gens':>12} "
               f"{'median s':>9} {'median best':>12}")
    for row in rows:
        interval = f"{row['solved_low']:.2f}-{row['solved_high']:.2f}"
        click.echo(f"{row['setting']:<{width}} {row['solved']:>4}/{row['runs']:<3} {interval:>13} "
                   f"{row['solved_gen1']:>3}/{row['runs']:<3} {row['median_generations']!s:>12} "
                   f"{row['median_seconds']!s:>9} {row['median_best_fitness']:>12}"
                   + (f"  held-out median {row['median_test_fitness']}" if row.get("median_test_fitness") != "" else ""))
    click.echo(f"summary: {Path(out) / 'summary.csv'}")


class SweepBar:
    """A bar over a sweep's runs on stderr, redrawn in place; silent when stderr is not a terminal."""

    def __init__(self, stream: Any = None, width: int = 30) -> None:
        import time

        self.stream = stream or sys.stderr
        self.live = self.stream.isatty()
        self.width = width
        self.clock = time.perf_counter
        self.start = self.clock()
        self.first: int | None = None
        self.drawn = False

    def __call__(self, done: int, total: int, solved: int) -> None:
        if self.first is None:
            self.first, self.start = done, self.clock()  # runs kept by --resume do not count for the rate
        if not self.live:
            return
        filled = round(self.width * done / total) if total else self.width
        played, seconds = done - self.first, self.clock() - self.start
        left = f"  left ~{int(seconds / played * (total - done))} s" if played and done < total else ""
        self.stream.write(f"\r[{'#' * filled}{'.' * (self.width - filled)}] {done}/{total} runs, "
                          f"{solved} solved{left}   ")
        self.stream.flush()
        self.drawn = True

    def close(self) -> None:
        if self.live and self.drawn:
            self.stream.write("\n")
            self.stream.flush()


@cli.command()
@click.argument("run_dirs", nargs=-1, required=True, type=click.Path(file_okay=False))
@click.option("--out", "out", type=click.Path(dir_okay=False), default=None,
              help="PNG to write (must not exist).  [default: RUN/fitness.png]")
def plot(run_dirs: tuple[str, ...], out: str | None) -> None:
    """Draw best and mean fitness per generation of one or more runs to a PNG (and an engine's own curves,
    novelty or coverage, beside them)."""
    from gaframe.runtime.directory import RunDirectory, new_file, writing_new

    directories = [RunDirectory.open(d) for d in run_dirs]
    target = new_file(Path(out) if out else directories[0].path / "fitness.png", (".png",), "--out")
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        raise GaframeError("gaframe plot needs matplotlib: pip install 'gaframe[plot]'") from None
    fig, ax = plt.subplots(figsize=(8, 4.5))
    names = [d.path.name for d in directories]
    if len(set(names)) < len(names):  # seed-0 of two sweeps: name them by their folders too
        names = [f"{d.path.parent.name}/{d.path.name}" for d in directories]
    curve_ax = None  # the engines' own curves (engine.NAME columns: novelty, coverage) on a second axis
    for directory, name in zip(directories, names):
        history = directory.read_history()
        if not history:
            raise GaframeError(f"{str(directory.path)!r} has no generations in history.csv yet")
        gens = [h["generation"] for h in history]
        line, = ax.plot(gens, [h["best"] for h in history], lw=2, label=f"{name} best")
        ax.plot(gens, [h["mean"] for h in history], lw=1, ls="--", color=line.get_color(),
                label=f"{name} mean")
        for curve in dict.fromkeys(k for h in history for k in h if k.startswith("engine.")):
            if curve == "engine.cells":  # a count, which coverage already shows as a share
                continue
            points = [(h["generation"], h[curve]) for h in history if curve in h]
            curve_ax = curve_ax or ax.twinx()
            curve_ax.plot([g for g, _ in points], [v for _, v in points], lw=1, ls=":", color=line.get_color(),
                          label=f"{name} {curve[len('engine.'):]}")
    ax.set_xlabel("generation")
    ax.set_ylabel("fitness")
    ax.set_ylim(0, 1.02)
    ax.grid(alpha=0.3)
    handles, labels = ax.get_legend_handles_labels()
    if curve_ax is not None:
        curve_ax.set_ylabel("the engine's curves (dotted): novelty, coverage")
        more, more_labels = curve_ax.get_legend_handles_labels()
        handles, labels = handles + more, labels + more_labels
    ax.legend(handles, labels, fontsize=8)
    fig.tight_layout()
    with writing_new(target, "--out") as tmp:
        fig.savefig(tmp, dpi=90, format="png")
    plt.close(fig)
    click.echo(f"wrote {target}")


@cli.command(name="new-plugin")
@click.argument("name")
@click.option("--kind", type=click.Choice(["game", "selection", "crossover", "mutation", "fitness", "perception"]),
              default="game", help="What the plugin provides.")
@click.option("--out", type=click.Path(file_okay=False), default=None,
              help="Folder to write (must not exist).  [default: ./gaframe-NAME]")
def new_plugin_(name: str, kind: str, out: str | None) -> None:
    """Write a working plugin distribution to start from: pyproject, component, README, test."""
    from gaframe.tools.scaffold import new_plugin

    folder = new_plugin(name, kind, Path(out) if out else None)
    click.echo(f"wrote {folder}: pip install -e \"{folder}[test]\", then pytest {folder}")


@cli.command()
def plugins() -> None:
    """List every registered component by kind, and plugins that failed to load."""
    from gaframe.runtime.registry import get_registry

    registry = get_registry()
    for kind in KINDS:
        entries = registry.entries(kind)
        click.echo(f"{kind}:")
        if not entries:
            click.echo("  (none installed)")
        width = max((len(e.spec.name) for e in entries), default=0)
        for entry in entries:
            click.echo(f"  {entry.spec.name:<{width}}  {entry.provider!s:<24}  {entry.spec.summary}")
    for (kind, name), items in sorted(registry.clashes.items()):
        who = " and ".join(str(i.provider) for i in items)
        click.echo(f"clash: {kind} {name!r} is registered by {who}")
    if registry.failures:
        click.echo("failed to load:")
        for failure in registry.failures:
            click.echo(f"  {failure.provider}: {failure.reason}")
    deprecated = [m for messages in registry.deprecations.values() for m in messages]
    if deprecated:
        click.echo("deprecated (still working):")
        for message in deprecated:
            click.echo(f"  {message}")


from gaframe.tools.replay import replay_command  # noqa: E402 - light: Pillow and the game load when it runs

cli.add_command(replay_command)


class Progress:
    """One line, redrawn in place on a terminal (silent when stderr is not one): at most every
    ``every`` seconds, and the last generation's when the run ends. A generation can take well under
    a millisecond, and a terminal redrawn that often slows the run it shows."""

    def __init__(self, stream: Any = None, every: float = 0.1) -> None:
        self.stream = stream or sys.stderr
        self.live = self.stream.isatty()
        self.every, self._drawn_at, self._pending = every, -math.inf, None

    def __call__(self, stats: Any) -> None:
        if not self.live:
            return
        now = time.monotonic()
        if now - self._drawn_at < self.every:
            self._pending = stats
            return
        self._drawn_at, self._pending = now, None
        self._draw(stats)

    def _draw(self, stats: Any) -> None:
        rate = stats.evaluations / stats.seconds if stats.seconds > 0 else 0.0
        left = stats.seconds_left
        line = (f"gen {stats.generation:>4}/{stats.generations}  best {stats.best:.4f}  "
                f"mean {stats.mean:.4f}  {rate:>8.0f} evals/s  "
                f"left <= {int(left // 60)}:{int(left % 60):02d}")
        self.stream.write("\r" + line)
        self.stream.flush()

    def close(self) -> None:
        if self.live:
            if self._pending is not None:  # the last generation, not drawn yet
                self._draw(self._pending)
                self._pending = None
            self.stream.write("\n")
            self.stream.flush()


def sparkline(values: list[float]) -> str:
    bars = "▁▂▃▄▅▆▇█"
    if len(values) > 60:
        idx = np.linspace(0, len(values) - 1, 60).round().astype(int)
        values = [values[i] for i in idx]
    return "".join(bars[min(int(v * (len(bars) - 1) + 0.5), len(bars) - 1)] for v in values)


def _summary(result: Any, target: float) -> None:
    held = (f" on {result.confirmation_evaluations} held-out evaluations spent on candidates"
            if getattr(result, "solved_on", "training") == "held-out" and result.solved else "")
    status = (f"solved (fitness >= {target}{held}) at generation {result.generation_solved}"
              if result.solved else f"not solved in {result.generations} generations")
    held_out = ("" if result.validation_fitness is None else
                f"; validation fitness {result.validation_fitness:.4f} on {result.validation_evaluations} "
                f"held-out evaluations")
    click.echo(f"best fitness {result.best_fitness:.4f}: {status}; "
               f"{result.evaluations} evaluations in {result.wall_seconds:.1f} s{held_out}")
    if getattr(result, "round", 1) > 1:
        click.echo(f"learning rounds: {result.round} (they began at generations "
                   f"{', '.join(map(str, result.round_starts))})")
    if getattr(result, "test_fitness", None) is not None:
        click.echo(f"held out: fitness {result.test_fitness:.4f} on " + ", ".join(
            f"{name} {value:.4f}" for name, value in zip(result.test_scenarios, result.test_scenario_fitness)))
    click.echo(f"run directory: {result.directory}")


def _one_line_warning(message: Any, category: Any, filename: str, lineno: int, file: Any = None,
                      line: Any = None) -> None:
    """A warning as one line, whatever its lines (Dask's port warning is three)."""
    text = " ".join(part.strip() for part in str(message).splitlines() if part.strip())
    click.echo(f"warning: {text}", err=True)


class Terminated(KeyboardInterrupt):
    """SIGTERM, handled as Ctrl-C is: the checkpoint of the last finished generation stands."""

    @staticmethod
    def behind(exc: BaseException) -> bool:
        """Was this interruption SIGTERM (itself, or the cause of click's Abort), not Ctrl-C?"""
        return isinstance(exc, Terminated) or isinstance(exc.__cause__, Terminated)


def _terminate(signum: int, frame: Any) -> None:
    raise Terminated()


def main(argv: list[str] | None = None) -> None:
    """Entry point: one-line errors with exit status 2 for every user mistake, one-line warnings."""
    warnings.showwarning = _one_line_warning
    previous = None
    if threading.current_thread() is threading.main_thread():
        previous = signal.signal(signal.SIGTERM, _terminate)
    try:
        _main(argv)
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
        if argv is None:  # the command line's process, about to exit
            _quick_exit()


def _quick_exit() -> None:
    """Let the process exit without the interpreter's last garbage collections.

    Once numba has loaded a compiled kernel, those collections take about a quarter of a
    second (they free numba's and LLVM's objects one by one; measured in
    ``benchmarks/cold_start.py``), a quarter of a cold ``gaframe run``. Freezing what is alive
    moves it out of their reach: the operating system takes the memory back at once. Files
    are written, flushed and closed by the commands themselves before this, and ``atexit``
    handlers and ``weakref.finalize`` callbacks still run; only objects in reference cycles
    are left unfinalized. Not for an in-process call with ``argv`` (a test, a notebook),
    where the process goes on.
    """
    import gc

    gc.freeze()


def _main(argv: list[str] | None) -> None:
    if any("\x00" in arg for arg in (sys.argv[1:] if argv is None else argv)):
        click.echo("error: an argument holds a NUL byte (\\x00); no file name or value can", err=True)
        sys.exit(2)
    try:
        cli.main(args=argv, prog_name="gaframe", standalone_mode=False)
    except GaframeError as exc:
        if os.environ.get("GAFRAME_TRACEBACK", "") not in ("", "0"):
            traceback.print_exception(exc)
        click.echo(f"error: {exc}", err=True)
        sys.exit(2)
    except click.exceptions.UsageError as exc:
        click.echo(f"error: {exc.format_message()}", err=True)
        sys.exit(2)
    except OSError as exc:  # a file or folder the command reads or writes: one line, not a traceback
        if os.environ.get("GAFRAME_TRACEBACK", "") not in ("", "0"):
            traceback.print_exception(exc)
        from gaframe.runtime.directory import file_error

        click.echo(f"error: {file_error(exc, 'use')}", err=True)
        sys.exit(2)
    except (click.exceptions.Abort, KeyboardInterrupt) as exc:  # click turns Ctrl-C into Abort
        terminated = Terminated.behind(exc)
        click.echo(f"\n{'terminated' if terminated else 'interrupted'}: the run directory's checkpoint holds the "
                   "last finished generation; continue with: gaframe resume RUN", err=True)
        sys.exit(143 if terminated else 130)
    except click.exceptions.Exit as exc:
        sys.exit(exc.exit_code)
    sys.exit(0)
