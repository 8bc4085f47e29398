"""The dask evaluator on real clusters: embedded, and a scheduler with workers started by hand."""

import json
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
                               "--no-dashboard"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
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
