"""Damaged run files: resume, eval, show and plot answer in one line with exit status 2, and change nothing."""

import pytest

from gaframe.testing import invoke

RUN = ("--env", "maze", "-m", "5", "--seed", "1", "--generations", "3", "--evaluator", "serial", "--quiet")

DAMAGE = {
    "empty": b"",
    "truncated": None,  # the first half of the real file
    "garbled": b"\x89\xff\xfe not what it was \x00\x01",
}


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    out = tmp_path_factory.mktemp("runs") / "run"
    # two checkpoints, of generations 2 and 3 (a run writes one at most once a second, and at its stop)
    two = [("2" if a == "3" and b == "--generations" else a) for b, a in zip(("",) + RUN, RUN)]
    assert invoke("run", *two, "--out", out).code == 0
    assert invoke("resume", out, "--generations", "3", "--quiet").code == 0
    return out


def damaged_copy(finished, tmp_path, name, how):
    import shutil

    copy = tmp_path / "copy"
    shutil.copytree(finished, copy)
    data = (copy / name).read_bytes()
    (copy / name).write_bytes(data[: len(data) // 2] if DAMAGE[how] is None else DAMAGE[how])
    return copy


COMMANDS = {
    "checkpoint.npz": [("resume", "--generations", "5")],  # with checkpoint.prev.npz damaged too: see below
    "result.json": [("show",), ("eval",)],
    "elitist.json": [("show",), ("eval",)],
    "history.csv": [("show",), ("plot",)],
    "config.toml": [("show",), ("eval",), ("resume", "--generations", "5")],  # plot reads only history.csv
}


@pytest.mark.parametrize("how", sorted(DAMAGE))
@pytest.mark.parametrize("name, command", [(n, c) for n, cs in COMMANDS.items() for c in cs])
def test_a_damaged_file_is_one_line_naming_it(finished, tmp_path, name, command, how):
    copy = damaged_copy(finished, tmp_path, name, how)
    if name == "checkpoint.npz":
        (copy / "checkpoint.prev.npz").write_bytes((copy / name).read_bytes())  # both of the last two
    before = {p.name: p.read_bytes() for p in copy.iterdir()}
    args = [command[0], copy, *command[1:]]
    if command[0] == "plot":
        args += ["--out", tmp_path / "curve.png"]
    result = invoke(*args)
    if name == "history.csv" and how == "truncated":
        # half a CSV can still be whole rows: then show and plot work from what is there
        assert result.code in (0, 2)
    else:
        assert result.code == 2, (result.out, result.err)
        assert result.err.startswith("error: ") and len(result.err.strip().splitlines()) == 1, result.err
        assert name in result.err or "config" in result.err, result.err
    assert "Traceback" not in result.err
    assert {p.name: p.read_bytes() for p in copy.iterdir()} == before  # nothing the user had is changed


@pytest.mark.parametrize("how", sorted(DAMAGE))
def test_a_damaged_last_checkpoint_falls_back_to_the_one_before(finished, tmp_path, how):
    copy = damaged_copy(finished, tmp_path, "checkpoint.npz", how)
    result = invoke("resume", copy, "--generations", "5", "--quiet")
    assert result.code == 0, result.err
    assert "checkpoint.npz: damaged" in result.err and "using the checkpoint before it (generation 2)" in result.err
    from gaframe.runtime.directory import RunDirectory

    assert RunDirectory.open(copy).read_json("result.json")["generations"] == 5
