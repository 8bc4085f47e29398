"""The dask evaluator on real clusters: embedded, and a scheduler with workers started by hand."""

import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from gaframe import get_registry

ARGS = ("run", "--env", "vehicle", "--set", "course=pillars", "--seed", "5", "--generations", "3",
        "--target", "1.0", "--quiet")


def history(path):
    return [r.split(",")[:5] for r in (path / "history.csv").read_text().splitlines()]


def test_dask_is_listed_among_the_evaluators():
    assert "dask" in get_registry().names("evaluator")


def test_an_embedded_cluster_gives_the_serial_result(gaframe, tmp_path):
    assert gaframe(*ARGS, "--evaluator", "serial", "--out", tmp_path / "serial").code == 0
    code, _, err = gaframe(*ARGS, "--evaluator", "dask", "--set", "evaluator.workers=2", "--out", tmp_path / "dask")
    assert code == 0, err
    assert history(tmp_path / "serial") == history(tmp_path / "dask")
    assert (tmp_path / "serial" / "elitist.json").read_text() == (tmp_path / "dask" / "elitist.json").read_text()
    versions = json.loads((tmp_path / "dask" / "result.json").read_text())["versions"]
    assert "gaframe-dask" in versions


def test_an_embedded_cluster_does_not_need_port_8787(gaframe, tmp_path):
    # a cluster already running (or anything else) holds Dask's default dashboard port: the embedded cluster
    # has no dashboard, and its scheduler's HTTP server takes a free port, without a warning
    holder = socket.socket()
    try:
        holder.bind(("127.0.0.1", 8787))
        holder.listen()
    except OSError:  # already held by something else: the same situation
        pass
    try:
        code, _, err = gaframe(*ARGS, "--evaluator", "dask", "--set", "evaluator.workers=1", "--out", tmp_path / "run")
    finally:
        holder.close()
    assert code == 0, err
    assert "already in use" not in err and "Hosting the HTTP server" not in err, err


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def scheduler(tmp_path):
    """A dask scheduler and two single-thread workers on loopback, as separate processes."""
    port = free_port()
    address = f"tcp://127.0.0.1:{port}"
    dask = str(Path(sys.executable).with_name("dask"))
    procs = [subprocess.Popen([dask, "scheduler", "--host", "127.0.0.1", "--port", str(port),
                               "--no-dashboard", "--dashboard-address", "127.0.0.1:0"],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    for _ in range(2):
        procs.append(subprocess.Popen([dask, "worker", address, "--nthreads", "1", "--no-dashboard"],
                                      stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
    from dask.distributed import Client

    deadline = time.time() + 60
    while True:
        try:
            with Client(address, timeout=5) as client:
                client.wait_for_workers(2, timeout=max(1, deadline - time.time()))
            break
        except Exception:
            if time.time() > deadline:
                raise
            time.sleep(0.5)
    yield address
    for p in procs:
        p.terminate()
    for p in procs:
        p.wait(timeout=30)


def test_a_separate_scheduler_and_workers_give_the_serial_result(gaframe, tmp_path, scheduler):
    assert gaframe(*ARGS, "--evaluator", "serial", "--out", tmp_path / "serial").code == 0
    code, _, err = gaframe(*ARGS, "--evaluator", "dask", "--set", f"evaluator.address={scheduler}",
                           "--set", "evaluator.chunks_per_worker=3", "--out", tmp_path / "remote")
    assert code == 0, err
    assert history(tmp_path / "serial") == history(tmp_path / "remote")


def test_an_unreachable_scheduler_is_a_one_line_error(gaframe, tmp_path):
    code, _, err = gaframe(*ARGS, "--evaluator", "dask", "--set", f"evaluator.address=tcp://127.0.0.1:{free_port()}",
                           "--set", "evaluator.timeout=2", "--out", tmp_path / "never")
    assert code == 2 and "cannot reach a scheduler" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "never").exists()


def test_an_engine_that_sees_behaviour_gets_it_from_the_cluster_as_from_serial(gaframe, tmp_path):
    novelty = ("run", "--env", "gym", "--set", "id=CliffWalking-v1", "--engine", "novelty", "--seed", "3",
               "--generations", "8", "--quiet")
    assert gaframe(*novelty, "--evaluator", "serial", "--out", tmp_path / "serial").code == 0
    code, _, err = gaframe(*novelty, "--evaluator", "dask", "--set", "evaluator.workers=2", "--out", tmp_path / "dask")
    assert code == 0, err
    assert history(tmp_path / "serial") == history(tmp_path / "dask")


def test_the_chunks_keep_the_tasks_overhead_small():
    from gaframe_dask.evaluator import MOST_CHUNKS_PER_WORKER, chunks_for

    assert chunks_for(1.0, 0.010, 2) == 2 * 5  # 5 tasks a worker of 10 ms each: 5% of the generation's second
    assert chunks_for(0.05, 0.010, 4) == 4  # a short generation: one chunk a worker
    assert chunks_for(100.0, 0.001, 3) == 3 * MOST_CHUNKS_PER_WORKER == 3 * 16
    # many workers: the scheduler's 2 ms a task bounds them, 10 workers x 2 tasks = 40 ms of a 1 s generation
    assert chunks_for(1.0, 0.001, 10, scheduler_seconds=0.002) == 10 * 2


def test_each_chunk_gets_its_share_of_every_part_of_the_population_and_the_largest_go_first():
    import numpy as np
    from gaframe_dask.evaluator import chunk_sizes, spread

    order = spread(200)
    assert sorted(order.tolist()) == list(range(200))  # every genome once
    sizes = chunk_sizes(200, 8)
    assert sizes.sum() == 200 and sizes.min() >= 1 and list(sizes) == sorted(sizes, reverse=True)
    assert sizes[0] >= 2.5 * sizes[-1]
    edges = np.concatenate([[0], np.cumsum(sizes)])
    for a, b in zip(edges[:-1], edges[1:]):  # the elites at the front: one chunk does not get them all
        chunk = order[a:b]
        assert (chunk < 50).sum() <= 0.25 * len(chunk) + 1 and (chunk >= 150).sum() <= 0.25 * len(chunk) + 1
    assert chunk_sizes(5, 8).tolist() == [1] * 5 and chunk_sizes(1, 1).tolist() == [1]


def test_what_crosses_the_wire_is_the_packed_genomes(tmp_path):
    import numpy as np
    from gaframe import Problem
    from gaframe_dask.evaluator import _evaluate

    problem = Problem(env="vehicle", perception="range5", codec="steering", fitness="progress", series_length=1,
                      options={"env": {"course": "pillars"}})
    genomes = problem.build().layout.random(6, np.random.default_rng(0))
    packed = np.packbits(genomes, axis=1)
    assert packed.nbytes * 8 >= genomes.size and packed.nbytes < genomes.nbytes / 7
    np.testing.assert_array_equal(_evaluate(problem, packed, genomes.shape[1], 3), problem.build().evaluate(genomes, 3))


SLOW = ("run", "--env", "slowsim", "--set", "sleep=0.02", "--seed", "4", "--generations", "5", "--population", "60",
        "--validation", "0", "--quiet")


def _slow_env():
    benchmarks = Path(__file__).resolve().parents[3] / "benchmarks"
    return {**os.environ, "PYTHONPATH": f"{benchmarks}{os.pathsep}{os.environ.get('PYTHONPATH', '')}",
            "GAFRAME_PLUGINS": "slowsim"}


def test_killing_a_worker_in_the_middle_of_a_generation_gives_the_identical_result(tmp_path):
    """A scheduler and two workers as processes; one worker is killed while a generation plays (0.6 s a
    generation a worker): its chunks are played again on the other, and the history is serial's."""
    env = _slow_env()
    gaframe_bin = str(Path(sys.executable).with_name("gaframe"))
    serial = subprocess.run([gaframe_bin, *SLOW, "--evaluator", "serial", "--out", str(tmp_path / "serial")],
                            env=env, capture_output=True, text=True)
    assert serial.returncode == 0, serial.stderr
    port = free_port()
    address = f"tcp://127.0.0.1:{port}"
    dask = str(Path(sys.executable).with_name("dask"))
    quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL, "env": env}
    procs = [subprocess.Popen([dask, "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
                              **quiet)]
    workers = [subprocess.Popen([dask, "worker", address, "--nthreads", "1", "--no-dashboard", "--no-nanny"],
                                **quiet) for _ in range(2)]
    try:
        from dask.distributed import Client

        with Client(address, timeout=30) as client:
            client.wait_for_workers(2, timeout=60)
            pids = client.run(os.getpid)  # worker address -> its process
            run = subprocess.Popen([gaframe_bin, *SLOW, "--evaluator", "dask", "--set",
                                    f"evaluator.address={address}", "--out", str(tmp_path / "killed")], env=env,
                                   stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
            deadline, busy, seen = time.time() + 60, None, 0
            while busy is None:  # a worker seen with chunks in hand 20 times (0.4 s or more into the evaluations)
                assert run.poll() is None and time.time() < deadline, "the run ended before a worker was busy"
                processing = {w: t for w, t in client.processing().items() if t}
                if processing:
                    seen += 1
                    if seen > 20:
                        busy = next(iter(processing))
                time.sleep(0.02)
            os.kill(pids[busy], signal.SIGKILL)
        _, err = run.communicate(timeout=120)
        assert run.returncode == 0, err
        rows = history(tmp_path / "killed")
        assert len(rows) == 6 and rows == history(tmp_path / "serial")
    finally:
        for p in procs + workers:
            p.kill()
            p.wait(timeout=30)
