"""`gaframe sweep`: every setting with several seeds, one run directory each, and summary.csv."""

import csv
import json
import statistics
import tomllib

import pytest

COLUMNS = ["setting", "runs", "solved", "median_generations", "median_seconds", "median_best_fitness"]
ECHO = ("sweep", "--env", "echo", "--population", "20", "--generations", "6", "--seeds", "4")


def read_summary(sweep_dir):
    with open(sweep_dir / "summary.csv", newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def test_summary_agrees_with_the_run_directories(echo_plugin, gaframe, tmp_path):
    out = tmp_path / "sweep"
    code, printed, err = gaframe(*ECHO, "--vary", "elitism=0|2", "--out", out)
    assert code == 0, err
    assert sorted(p.name for p in out.iterdir()) == ["elitism=0", "elitism=2", "summary.csv"]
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
        if solved:
            assert float(row["median_generations"]) == statistics.median(r["generation_solved"] for r in solved)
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
    assert err.startswith("error: ") and "already exists; choose another --out" in err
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
