"""Real `gaframe run` processes killed at random moments, interrupted and terminated.

* 20 SIGKILLs at random moments (from start-up to the final writes; half of the trials
  kill the first resume as well): each run, resumed (or, when the kill left no directory,
  run again), ends with exactly the uncut run's history, elitist and result.
* Ctrl-C (SIGINT to the process group, as a terminal sends it) with the serial, the
  processes and the dask evaluator (its LocalCluster): one line, exit status 130 within seconds, no process left behind.
* SIGKILL of the run's process with the processes evaluator: its workers die with it.
"""

import csv
import json
import os
import random
import signal
import subprocess
import sys
import time
from collections import Counter
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

GAFRAME = str(Path(sys.executable).with_name("gaframe"))
# 60 generations of the maze played one episode at a time: about 1.7 s, never solved early, so the
# checkpoint written once a second lands mid-run (15 generations, once a second, had become too fast)
GENERATIONS = 60
ARGS = ("--env", "maze", "-m", "1", "--rollout", "reference", "--evaluator", "serial", "--seed", "4",
        "--population", "40", "--generations", str(GENERATIONS), "--quiet")


def outcome(run):
    """What a finished run directory says, without wall times."""
    result = json.loads((run / "result.json").read_text())
    for key in ("wall_seconds", "directory"):
        result.pop(key, None)
    with open(run / "history.csv", newline="") as fh:
        history = [{k: v for k, v in row.items() if k != "seconds"} for row in csv.DictReader(fh)]
    return result, history, (run / "elitist.json").read_text(), (run / "trajectory.png").exists()


def state(run):
    if not run.exists():
        return "nothing"
    if all((run / name).exists() for name in ("result.json", "elitist.json", "trajectory.png")):
        return "finished"
    if (run / "checkpoint.npz").exists():
        return "checkpointed"
    return "config only"


def start(*args, **kw):
    return subprocess.Popen([GAFRAME, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kw)


def kill_when(proc, run, aim, extra):
    """SIGKILL ``proc`` ``extra`` seconds after ``aim``: "start" (at once), "config" (config.toml is
    there), or generation G (history.csv has G rows); sooner if it ends by itself."""
    deadline = time.monotonic() + 120
    while proc.poll() is None and time.monotonic() < deadline:
        if aim == "start" or (aim == "config" and (run / "config.toml").exists()) or (
                isinstance(aim, int) and (run / "history.csv").exists()
                and len((run / "history.csv").read_text().splitlines()) > aim):
            break
        time.sleep(0.002)
    try:
        proc.wait(timeout=extra)
    except subprocess.TimeoutExpired:
        proc.kill()
    proc.communicate()


def test_twenty_sigkills_at_random_moments_each_resume_to_the_uncut_result(tmp_path):
    uncut = tmp_path / "uncut"
    assert subprocess.run([GAFRAME, "run", *ARGS, "--out", str(uncut)], capture_output=True).returncode == 0
    expected = outcome(uncut)
    rng = random.Random(13)
    # where each kill aims: during start-up, during generation 1, after generation g, during the final writes
    aims = ([("start", rng.uniform(0.0, 0.5)) for _ in range(3)] + [("config", rng.uniform(0.0, 0.05)) for _ in range(3)]
            + [(rng.randint(1, GENERATIONS - 1), rng.uniform(0.0, 0.08)) for _ in range(12)]
            + [(GENERATIONS, rng.uniform(0.0, 0.3))] * 2)
    second_kills = [rng.uniform(0.2, 1.5) for _ in aims]

    def trial(number):
        run = tmp_path / f"cut{number}"
        aim, extra = aims[number]
        kill_when(start("run", *ARGS, "--out", str(run)), run, aim, extra)
        where = state(run)
        if number % 2 and where == "checkpointed":  # kill the resume too
            kill_when(start("resume", str(run), "--quiet"), run, "start", second_kills[number])
        if state(run) == "finished":  # nothing to resume: `resume` would say so
            done = subprocess.run([GAFRAME, "show", str(run)], capture_output=True, text=True)
        elif run.exists():
            done = subprocess.run([GAFRAME, "resume", str(run), "--quiet"], capture_output=True, text=True)
        else:
            done = subprocess.run([GAFRAME, "run", *ARGS, "--out", str(run)], capture_output=True, text=True)
        assert done.returncode == 0, (number, aim, where, done.stderr)
        assert "Traceback" not in done.stderr
        assert outcome(run) == expected, (number, aim, where)
        return where

    with ThreadPoolExecutor(2) as pool:  # two trials at a time: each is mostly a process waiting
        seen = Counter(pool.map(trial, range(len(aims))))
    print("killed with the run directory holding:", dict(seen))
    # a run writes its checkpoint at most once a second and at its stop, so most kills aimed after a
    # generation land in its final writes, finished or not yet: 5-8 of the 20 resume from a checkpoint
    assert seen["checkpointed"] >= 3 and seen["nothing"] + seen["config only"] >= 3, seen


def descendants(pid):
    """Every process below ``pid``, from /proc."""
    parents = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            parents.setdefault(int(fields[1]), []).append(int(entry.name))
    found, todo = [], [pid]
    while todo:
        for child in parents.get(todo.pop(), []):
            found.append(child)
            todo.append(child)
    return found


def alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    try:  # a zombie waiting for its parent is gone for every purpose here
        return (Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]) != "Z"
    except OSError:
        return False


def wait_gone(pids, seconds=10.0):
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline and any(alive(p) for p in pids):
        time.sleep(0.05)
    return [p for p in pids if alive(p)]


def started_generations(run, proc, count=1, seconds=60.0):
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline and proc.poll() is None:
        if (run / "history.csv").exists() and len((run / "history.csv").read_text().splitlines()) > count:
            return
        time.sleep(0.05)
    raise AssertionError(f"the run did not reach generation {count}: {proc.communicate()}")


def resume_one_more(run):
    done = len((run / "history.csv").read_text().splitlines()) - 1
    return subprocess.run([GAFRAME, "resume", str(run), "--generations", str(done + 1), "--quiet"],
                          capture_output=True, text=True)


SLOW = ("--env", "platformer", "--set", "level=gauntlet", "--rollout", "reference", "--seed", "2", "--population", "24",
        "--generations", "500", "--quiet")


@pytest.mark.parametrize("evaluator", ["serial", "processes", "dask"])
def test_ctrl_c_is_one_line_exit_130_within_seconds_and_leaves_no_process(tmp_path, evaluator):
    run = tmp_path / "run"
    proc = start("run", *SLOW, "--evaluator", evaluator, "--out", str(run), start_new_session=True)
    started_generations(run, proc)
    below = descendants(proc.pid)
    assert evaluator == "serial" or len(below) >= 2, below  # the workers (and multiprocessing's tracker)
    os.killpg(proc.pid, signal.SIGINT)  # what a terminal does: the whole process group
    begun = time.monotonic()
    _out, err = proc.communicate(timeout=30)
    assert time.monotonic() - begun < 10
    assert proc.returncode == 130, err
    lines = [line for line in err.splitlines() if line.strip() and not line.startswith("warning: ")]
    assert lines == [lines[-1]] and lines[-1].startswith("interrupted: "), err
    assert wait_gone(below) == [], f"left behind: {below}"
    assert resume_one_more(run).returncode == 0


def test_ctrl_c_the_moment_a_background_checkpoint_begins_still_exits_at_once(tmp_path):
    """The once-a-second checkpoint is written by a thread of its own; a Ctrl-C that lands just as
    that thread starts (``gaframe sweep``'s interrupted workers did, 3 times in 30 under load) must not
    leave a thread the interpreter waits for at exit. The KeyboardInterrupt is raised right after
    the first writer thread starts, in the command's own process."""
    run = tmp_path / "run"
    code = ("import sys, threading\n"
            "from gaframe.cli import main\n"
            "real = threading.Thread.start\n"
            "def start(self):\n"
            "    real(self)\n"
            "    if self.name.startswith('gaframe-checkpoint'):\n"
            "        threading.Thread.start = real\n"
            "        raise KeyboardInterrupt\n"
            "threading.Thread.start = start\n"
            "sys.argv = ['gaframe', *sys.argv[1:]]\n"
            "main()\n")
    proc = subprocess.Popen([sys.executable, "-c", code, "run", *SLOW, "--evaluator", "serial", "--out", str(run)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        _out, err = proc.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        proc.kill()
        raise AssertionError(f"the interrupted run did not exit: {proc.communicate()}") from None
    assert proc.returncode == 130, err
    assert err.strip().splitlines()[-1].startswith("interrupted: "), err
    assert (run / "checkpoint.npz").exists()
    assert resume_one_more(run).returncode == 0


def test_a_sigkilled_run_takes_its_workers_with_it(tmp_path):
    run = tmp_path / "run"
    proc = start("run", *SLOW, "--evaluator", "processes", "--out", str(run), start_new_session=True)
    started_generations(run, proc)
    below = descendants(proc.pid)
    assert len(below) >= 2, below
    proc.kill()
    proc.communicate()
    assert wait_gone(below) == [], f"outlived the run: {below}"
    done = resume_one_more(run)
    assert done.returncode == 0, done.stderr
