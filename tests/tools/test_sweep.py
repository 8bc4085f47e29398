"""`gaframe sweep`: every setting with several seeds, one run directory each, and summary.csv."""

import csv
import io
import json
import os
import signal
import statistics
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import pytest

from gaframe.cli import SweepBar
from gaframe.tools.sweep import Planned, summarize, wilson

COLUMNS = ["setting", "runs", "solved", "solved_low", "solved_high", "solved_gen1", "gen1_low", "gen1_high",
           "median_generations", "median_seconds", "median_best_fitness"]
GAFRAME = str(Path(sys.executable).with_name("gaframe"))
ECHO = ("sweep", "--env", "echo", "--population", "20", "--generations", "6", "--seeds", "4")


def read_summary(sweep_dir):
    with open(sweep_dir / "summary.csv", newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def test_a_seed_range_runs_those_seeds_only(echo_plugin, gaframe, tmp_path):
    """Design seeds apart from the reported ones: --seeds 7-9 is seeds 7, 8 and 9, each its own seed."""
    out = tmp_path / "sweep"
    code, printed, err = gaframe(*ECHO[:-1], "7-9", "--out", out)
    assert code == 0, err
    assert sorted(p.name for p in (out / "base").iterdir()) == ["seed-7", "seed-8", "seed-9"]
    for seed in (7, 8, 9):
        assert json.loads((out / "base" / f"seed-{seed}" / "result.json").read_text())["seed"] == seed
    assert read_summary(out)[0]["runs"] == "3"


@pytest.mark.parametrize("gens, shown", [((2, 4), 3), ((2, 3), 2.5), ((7,), 7)])
def test_median_generations_is_whole_when_it_is_whole(tmp_path, gens, shown):
    """An even count's median of 2 and 4 is 3 in summary.csv and the printed table, not 3.0; of 2 and 3, 2.5."""
    runs = []
    for seed, gen in enumerate(gens):
        path = tmp_path / f"seed-{seed}"
        path.mkdir()
        (path / "result.json").write_text(json.dumps({"solved": True, "generation_solved": gen,
                                                      "wall_seconds": 1.0, "best_fitness": 1.0}))
        runs.append(Planned("base", None, path))
    median = summarize(runs)[0]["median_generations"]
    assert median == shown and type(median) is type(shown) and str(median) == f"{shown}"


def test_summary_agrees_with_the_run_directories(echo_plugin, gaframe, tmp_path):
    out = tmp_path / "sweep"
    code, printed, err = gaframe(*ECHO, "--vary", "elitism=0|2", "--out", out)
    assert code == 0, err
    assert sorted(p.name for p in out.iterdir()) == ["elitism=0", "elitism=2", "summary.csv", "sweep.json"]
    assert (out / "summary.csv").read_text().splitlines()[0] == ",".join(COLUMNS)
    rows = read_summary(out)
    assert [row["setting"] for row in rows] == ["elitism=0", "elitism=2"]
    solved_anywhere = []
    for row, elitism in zip(rows, (0, 2)):
        setting = out / row["setting"]
        assert sorted(p.name for p in setting.iterdir()) == ["seed-0", "seed-1", "seed-2", "seed-3"]
        results = []
        for seed in range(4):
            run = setting / f"seed-{seed}"
            config = tomllib.loads((run / "config.toml").read_text())
            assert (config["seed"], config["elitism"], config["population"]) == (seed, elitism, 20)
            result = json.loads((run / "result.json").read_text())
            assert result["seed"] == seed and 1 <= result["generations"] <= 6
            results.append(result)
        solved = [r for r in results if r["solved"]]
        solved_anywhere += [r["solved"] for r in results]
        assert (int(row["runs"]), int(row["solved"])) == (4, len(solved))
        first = [r for r in solved if r["generation_solved"] == 1]
        assert int(row["solved_gen1"]) == len(first)
        low, high = wilson(len(solved), 4)
        assert (float(row["solved_low"]), float(row["solved_high"])) == (round(low, 3), round(high, 3))
        low, high = wilson(len(first), 4)
        assert (float(row["gen1_low"]), float(row["gen1_high"])) == (round(low, 3), round(high, 3))
        if solved:
            median = statistics.median(r["generation_solved"] for r in solved)  # 3.0 for an even count, as 2 and 4
            assert row["median_generations"] == f"{median:g}"  # written and printed as 3, not 3.0; a half as 2.5
            line = next(x for x in printed.splitlines() if x.startswith(row["setting"] + " "))
            assert f" {median:g} " in line
            assert float(row["median_seconds"]) == round(statistics.median(r["wall_seconds"] for r in solved), 3)
        else:
            assert row["median_generations"] == row["median_seconds"] == ""
        assert float(row["median_best_fitness"]) == round(statistics.median(r["best_fitness"] for r in results), 4)
        line = next(x for x in printed.splitlines() if x.startswith(row["setting"] + " "))
        assert f"{len(solved)}/4" in line and row["median_best_fitness"] in line
    # the premise of the checks above: some runs solved (medians over them) and some did not
    assert any(solved_anywhere) and not all(solved_anywhere), solved_anywhere
    assert printed.strip().splitlines()[-1] == f"summary: {out / 'summary.csv'}"


def test_an_existing_out_is_refused_in_one_line(echo_plugin, gaframe, tmp_path):
    out = tmp_path / "sweep"
    out.mkdir()
    code, printed, err = gaframe(*ECHO, "--vary", "elitism=0|2", "--out", out)
    assert code == 2 and printed == ""
    assert err.startswith("error: ") and "already exists; choose another --out, or pass --resume" in err
    assert len(err.strip().splitlines()) == 1
    assert list(out.iterdir()) == []


@pytest.mark.parametrize("vary, message", [
    ("elitism", "--vary takes KEY=V1|V2|..., got 'elitism'"),
    ("elitism=", "--vary takes KEY=V1|V2|..., got 'elitism='"),
    ("=0|2", "--vary takes KEY=V1|V2|..., got '=0|2'"),
    ("colour=red|blue", "environment 'echo' has no option 'colour'"),
    ("mutation_rate=0.1|2", "mutation-rate must be a number in [0, 1], got 2"),  # the second setting only
])
def test_a_bad_vary_is_refused_before_any_run(echo_plugin, gaframe, tmp_path, vary, message):
    out = tmp_path / "sweep"
    code, _, err = gaframe(*ECHO, "--vary", vary, "--out", out)
    assert code == 2 and err.startswith("error: ") and message in err
    assert len(err.strip().splitlines()) == 1
    assert not out.exists()


def test_parallel_jobs_give_the_same_sweep_as_one(gaframe, tmp_path):
    args = ("sweep", "--env", "maze", "--population", "50", "--generations", "25", "--seeds", "2",
            "--vary", "series_length=2|5")
    for jobs in (1, 2):
        code, _, err = gaframe(*args, "--jobs", jobs, "--out", tmp_path / f"jobs-{jobs}")
        assert code == 0, err
    one, two = (read_summary(tmp_path / f"jobs-{jobs}") for jobs in (1, 2))
    without_seconds = lambda rows: [{k: v for k, v in row.items() if k != "median_seconds"} for row in rows]
    assert without_seconds(one) == without_seconds(two)
    assert [row["setting"] for row in one] == ["series_length=2", "series_length=5"]
    assert sum(int(row["solved"]) for row in one) > 0  # some run solved: median generations are compared too
    for setting in ("series_length=2", "series_length=5"):
        for seed in range(2):
            run = f"{setting}/seed-{seed}/elitist.json"
            assert (tmp_path / "jobs-1" / run).read_text() == (tmp_path / "jobs-2" / run).read_text(), run


def test_generation_one_and_the_intervals_on_a_real_game(gaframe, tmp_path):
    """The oval is driven by about 28% of random tables, the chicane by 0.5%: generation 1 solves
    every oval run and few chicane ones; the summary counts exactly the runs solved in generation 1."""
    out = tmp_path / "sweep"
    code, printed, err = gaframe("sweep", "--env", "vehicle", "--seeds", "5", "--vary", "course=oval|chicane",
                                 "--out", out)
    assert code == 0, err
    rows = {row["setting"]: row for row in read_summary(out)}
    generations = {}
    for setting, row in rows.items():
        results = [json.loads((out / setting / f"seed-{s}" / "result.json").read_text()) for s in range(5)]
        generations[setting] = [r["generation_solved"] for r in results]
        first = sum(r["generation_solved"] == 1 for r in results)
        solved = sum(r["solved"] for r in results)
        assert (int(row["solved"]), int(row["solved_gen1"])) == (solved, first)
        assert (float(row["gen1_low"]), float(row["gen1_high"])) == tuple(round(x, 3) for x in wilson(first, 5))
        line = next(x for x in printed.splitlines() if x.startswith(setting + " "))
        assert f"{first}/5" in line.split()[3] and f"{float(row['solved_low']):.2f}-" in line
    assert generations["course=oval"] == [1] * 5
    assert any(g != 1 for g in generations["course=chicane"]), generations  # the premise: not all in gen 1


@pytest.mark.parametrize("successes, n, low, high", [
    (0, 20, 0.0, 0.16113), (20, 20, 0.83887, 1.0), (18, 20, 0.69897, 0.97211),
    (16, 20, 0.58398, 0.91930), (1, 20, 0.00888, 0.23613), (5, 10, 0.23659, 0.76341),
])
def test_the_wilson_interval(successes, n, low, high):
    """Against values computed by hand: (p + z^2/2n +- z sqrt(p(1-p)/n + z^2/4n^2)) / (1 + z^2/n), z = 1.96."""
    got = wilson(successes, n)
    assert got == pytest.approx((low, high), abs=6e-5)
    assert got[0] <= successes / n <= got[1]


def sweep_process(out, *extra):
    return subprocess.Popen([GAFRAME, "sweep", "--env", "maze", "--seeds", "6", "--population", "40",
                             "--generations", "60", "--vary", "series_length=4", "--out", str(out), *extra],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)


def run_files(run):
    """What a run is, without its wall times."""
    result = json.loads((run / "result.json").read_text())
    for key in ("wall_seconds", "directory"):
        result.pop(key)
    with open(run / "history.csv", newline="", encoding="utf-8") as fh:
        history = [{k: v for k, v in row.items() if k != "seconds"} for row in csv.DictReader(fh)]
    return result, (run / "elitist.json").read_text(), history


@pytest.fixture(scope="module")
def uncut(tmp_path_factory):
    """The sweep the killed ones are compared with, never interrupted."""
    out = tmp_path_factory.mktemp("uncut") / "sweep"
    assert sweep_process(out).wait(timeout=300) == 0
    return out


@pytest.mark.parametrize("jobs", ["1", "2"])
def test_a_killed_sweep_resumes_without_redoing_finished_runs(tmp_path, jobs, uncut):
    """SIGKILL (the whole process group) while a run is part-way, then --resume: finished runs
    are kept as they are, the part-way one goes on from its checkpoint, and every run ends up
    exactly as in a sweep that was never interrupted."""
    out = tmp_path / "cut"
    process = sweep_process(out, "--jobs", jobs)
    runs = [out / "series_length=4" / f"seed-{s}" for s in range(6)]
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:  # at least one run finished and one part-way
        done = [r for r in runs if (r / "result.json").exists()]
        partway = [r for r in runs if (r / "checkpoint.npz").exists() and not (r / "result.json").exists()]
        if done and partway:
            break
        assert process.poll() is None, "the sweep ended before it could be cut"
        time.sleep(0.005)
    else:
        pytest.fail("no moment with a finished and a part-way run")
    os.killpg(process.pid, signal.SIGKILL)
    process.wait()
    assert not (out / "summary.csv").exists()
    kept = {r: (r / "result.json").stat().st_mtime_ns for r in runs if (r / "result.json").exists()}
    assert kept and len(kept) < 6
    resumed = sweep_process(out, "--resume", "--jobs", jobs)
    printed, err = resumed.communicate(timeout=300)
    assert resumed.returncode == 0, err
    assert {r: (r / "result.json").stat().st_mtime_ns for r in kept} == kept  # not run again
    for seed, run in enumerate(runs):
        assert run_files(run) == run_files(uncut / "series_length=4" / f"seed-{seed}"), seed
    strip = lambda rows: [{k: v for k, v in row.items() if k != "median_seconds"} for row in rows]
    assert strip(read_summary(out)) == strip(read_summary(uncut))
    assert printed.strip().splitlines()[-1] == f"summary: {out / 'summary.csv'}"


def test_resume_finishes_a_run_killed_after_its_last_checkpoint(echo_plugin, gaframe, tmp_path):
    """A run whose checkpoint was written but not its result.json is finished, not replayed."""
    out = tmp_path / "sweep"
    assert gaframe(*ECHO, "--out", out).code == 0
    before = read_summary(out)
    run = out / "base" / "seed-2"
    checkpoint = (run / "checkpoint.npz").read_bytes()
    for name in ("result.json", "elitist.json", "trajectory.png"):
        (run / name).unlink(missing_ok=True)
    (out / "summary.csv").unlink()
    code, _, err = gaframe(*ECHO, "--out", out, "--resume")
    assert code == 0, err
    assert (run / "checkpoint.npz").read_bytes() == checkpoint and (run / "result.json").exists()
    assert [{k: v for k, v in r.items() if k != "median_seconds"} for r in read_summary(out)] == \
        [{k: v for k, v in r.items() if k != "median_seconds"} for r in before]


@pytest.mark.parametrize("change, message", [
    (("--seeds", "3"), "was swept with other settings (settings or seeds differ: it holds 4 runs, this command makes 3"),
    (("--population", "30"), "was swept with other settings (run base/seed-0 differs in population)"),
    (("--vary", "elitism=0|2"), "was swept with other settings (settings or seeds differ"),
])
def test_resume_with_other_settings_is_refused_in_one_line(echo_plugin, gaframe, tmp_path, change, message):
    out = tmp_path / "sweep"
    assert gaframe(*ECHO, "--out", out).code == 0
    args = [a for a in ECHO if a not in ("--seeds", "4")] if change[0] == "--seeds" else list(ECHO)
    if change[0] == "--population":
        args = [a for a in args if a not in ("--population", "20")]
    listing = sorted(str(p) for p in out.rglob("*"))
    code, printed, err = gaframe(*args, *change, "--out", out, "--resume")
    assert code == 2 and printed == "" and err.startswith("error: ") and message in err, err
    assert len(err.strip().splitlines()) == 1
    assert sorted(str(p) for p in out.rglob("*")) == listing


def test_a_sweep_recorded_before_a_game_could_suggest_the_mutation_still_resumes(echo_plugin, gaframe, tmp_path):
    """gaframe 0.3.0 wrote sweep.json's format 1 with the default mutation written out; 0.3.1 leaves an unset
    one out. A sweep started with 0.3.0 and resumed with this version is not refused for that."""
    out = tmp_path / "sweep"
    assert gaframe(*ECHO, "--out", out).code == 0
    record = json.loads((out / "sweep.json").read_text())
    assert record["format"] == 2 and all("mutation" not in r["config"] for r in record["runs"])
    old = {**record, "format": 1, "runs": [{**r, "config": {**r["config"], "mutation": "gaframe-ga:bitflip"}}
                                           for r in record["runs"]]}
    (out / "sweep.json").write_text(json.dumps(old, indent=1) + "\n")
    run = out / "base" / "seed-3"
    for name in ("result.json", "elitist.json"):
        (run / name).unlink()
    code, _, err = gaframe(*ECHO, "--out", out, "--resume")
    assert code == 0, err
    assert (run / "result.json").exists()
    code, _, err = gaframe(*ECHO, "--vary", "mutation=entry", "--out", out, "--resume")  # another: refused
    assert code == 2 and "was swept with other settings" in err


@pytest.mark.parametrize("args, message", [
    (("--resume",), "no sweep to resume in"),
    (("--jobs", "0"), "--jobs must be >= 1, got 0"),
    (("--seeds", "0"), "--seeds must be a count N >= 1 (seeds 0..N-1) or a range FIRST-LAST with FIRST <= LAST "
                       "(e.g. 200-399), got '0'"),
    (("--seeds", "9-3"), "FIRST <= LAST (e.g. 200-399), got '9-3'"),
    (("--seeds", "ten"), "got 'ten'"),
    (("--seeds", "-3"), "got '-3'"),
])
def test_bad_sweep_arguments_are_refused_in_one_line(echo_plugin, gaframe, tmp_path, args, message):
    out = tmp_path / "sweep"
    code, printed, err = gaframe(*ECHO, "--out", out, *args)
    assert code == 2 and printed == "" and err.startswith("error: ") and message in err, err
    assert len(err.strip().splitlines()) == 1
    assert not out.exists()


def test_resume_of_a_directory_that_is_no_sweep_is_refused(echo_plugin, gaframe, tmp_path):
    out = tmp_path / "sweep"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    code, _, err = gaframe(*ECHO, "--out", out, "--resume")
    assert code == 2 and "holds no sweep.json: not a sweep directory" in err
    assert [p.name for p in out.iterdir()] == ["notes.txt"]


def test_the_progress_bar_is_drawn_on_a_terminal_only():
    class Terminal(io.StringIO):
        def isatty(self):
            return True

    shown = Terminal()
    bar = SweepBar(shown, width=10)
    for done, solved in ((0, 0), (1, 1), (2, 1), (4, 2)):
        bar(done, 4, solved)
    bar.close()
    frames = shown.getvalue().split("\r")[1:]
    assert frames[0].startswith("[..........] 0/4 runs, 0 solved")
    assert frames[2].startswith("[#####.....] 2/4 runs, 1 solved  left ~")
    assert frames[3].rstrip().endswith("[##########] 4/4 runs, 2 solved") and shown.getvalue().endswith("\n")
    quiet = io.StringIO()
    bar = SweepBar(quiet)
    bar(0, 4, 0)
    bar(4, 4, 2)
    bar.close()
    assert quiet.getvalue() == ""


def test_the_sweep_prints_no_bar_when_stderr_is_not_a_terminal(echo_plugin, gaframe, tmp_path):
    code, printed, err = gaframe(*ECHO, "--out", tmp_path / "sweep")
    assert code == 0 and "runs," not in err and "\r" not in printed + err


def test_ctrl_c_says_how_to_finish_the_sweep_and_resume_does(tmp_path, uncut):
    out = tmp_path / "cut"
    process = sweep_process(out, "--jobs", "2")
    deadline = time.monotonic() + 120
    while not list(out.glob("*/seed-*/checkpoint.npz")) and time.monotonic() < deadline:
        time.sleep(0.005)
    os.killpg(process.pid, signal.SIGINT)
    printed, err = process.communicate(timeout=120)
    assert process.returncode == 130 and printed == ""
    assert err.strip() == ("interrupted: the sweep's finished runs are kept and each unfinished one has its "
                           "checkpoint; finish it with the same command and --resume")
    resumed = sweep_process(out, "--resume")
    assert resumed.wait(timeout=300) == 0
    for seed in range(6):
        run = f"series_length=4/seed-{seed}"
        assert run_files(out / run) == run_files(uncut / run), seed
