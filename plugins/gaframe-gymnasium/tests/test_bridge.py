"""The Gymnasium bridge on real Gymnasium environments: runs, conformance, errors, the batch path."""

import json
import re

import gymnasium
import numpy as np
import pytest

from gaframe import Episodes, GaframeError, rollout
from gaframe.testing import check_environment, check_plugin, invoke
from gaframe_gymnasium.bridge import GymEnv
from gaframe_gymnasium.fitness import NormalizedReturn, Success
from gaframe_gymnasium.spaces import GymActions, GymAuto

RUN = ("--evaluator", "serial", "--quiet")


def one_line_error(result) -> str:
    code, _, err = result
    assert code == 2, err
    lines = [line for line in err.strip().splitlines() if not line.startswith("warning")]
    assert len(lines) == 1 and lines[0].startswith("error: ") and "Traceback" not in err, err
    return lines[0]


# -- runs ----------------------------------------------------------------------------------------
def test_gaframe_run_solves_the_non_slippery_frozen_lake(tmp_path):
    out = tmp_path / "run"
    code, _, err = invoke("run", "--env", "gym", "--set", "id=FrozenLake-v1", "--set", "is_slippery=false",
                          "--seed", "1", "--out", out, *RUN)
    assert code == 0, err
    result = json.loads((out / "result.json").read_text())
    assert result["solved"] and result["deterministic"] and result["validation_fitness"] is None
    elitist = json.loads((out / "elitist.json").read_text())
    assert elitist["layout"] == {"n": 4, "k": 2, "m": 1}
    assert "state 0 (row 0, col 0, start) -> " in elitist["rules"][0]
    assert 'is_slippery = false' in (out / "config.toml").read_text()


def test_a_slippery_frozen_lake_reports_validation_on_held_out_seeds(tmp_path):
    out = tmp_path / "run"
    code, _, err = invoke("run", "--env", "gym", "--set", "id=FrozenLake-v1", "--set", "exact=off",
                          "--generations", "3", "--population", "20", "--episodes", "2", "--validation", "10", "--seed", "2",
                          "--out", out, *RUN)
    assert code == 0, err
    result = json.loads((out / "result.json").read_text())
    assert not result["deterministic"] and result["validation_evaluations"] == 10
    assert isinstance(result["validation_fitness"], float) and 0.0 <= result["validation_fitness"] <= 1.0


def test_cartpole_runs_on_the_batch_path(tmp_path):
    out = tmp_path / "run"
    code, _, err = invoke("run", "--env", "gym", "--set", "id=CartPole-v1", "--generations", "5", "--seed", "1",
                          "--out", out, *RUN)
    assert code == 0, err
    result = json.loads((out / "result.json").read_text())
    assert result["evaluation_path"] == "batch" and result["validation_fitness"] is not None
    rules = json.loads((out / "elitist.json").read_text())["rules"]
    assert any("pole angle < 0" in r or "pole angle >= 0" in r for r in rules)
    assert all(r.endswith(("-> push left", "-> push right")) for r in rules)


def test_list_options_reach_the_perception_from_the_command_line(tmp_path):
    out = tmp_path / "run"
    code, _, err = invoke("run", "--env", "gym", "--set", "id=CartPole-v1", "--set", "perception.bits=[0,0,2,2]",
                          "--set", "perception.bounds=[[-1,1],[-1,1],[-0.2,0.2],[-2,2]]", "--generations", "1",
                          "--population", "10", "--validation", "2", "--out", out, *RUN)
    assert code == 0, err
    elitist = json.loads((out / "elitist.json").read_text())
    assert elitist["layout"]["n"] == 4 and "bits = [" in (out / "config.toml").read_text()
    assert all(r.startswith("pole angle ") and "pole angular velocity" in r for r in elitist["rules"])


# -- the conformance kit -------------------------------------------------------------------------
@pytest.mark.parametrize("options", [
    {"id": "CartPole-v1"}, {"id": "MountainCar-v0"}, {"id": "Acrobot-v1", "max_steps": 200},
    {"id": "FrozenLake-v1", "is_slippery": False}, {"id": "FrozenLake-v1"}, {"id": "CliffWalking-v1"},
    {"id": "Taxi-v4"}, {"id": "Blackjack-v1"}, {"id": "CartPole-v1", "vector": "off"},
])
def test_environments_conform_over_whole_episodes(options):
    """Every perception code in range at every step, repeatable per seed; a game declared
    deterministic gives the same episode for every seed; the batch path gives the reference's."""
    check_plugin("environment", "gym", **options)


def test_the_components_conform():
    check_plugin("perception", "gym-auto")                      # on the default game, CartPole-v1
    check_plugin("perception", "gym-auto", bits=2, bins="quantile")
    check_plugin("codec", "gym-actions")
    check_plugin("fitness", "normalized-return")
    check_plugin("fitness", "success")


def test_worker_processes_build_the_same_perception_and_give_the_serial_fitness():
    """Bounds estimated from random play are seeded: a worker process estimates the same."""
    check_plugin("evaluator", "processes", env="gym", workers=2)


def test_deterministic_is_declared_exactly_where_the_seed_does_not_matter():
    assert GymEnv(id="FrozenLake-v1", is_slippery=False).deterministic
    assert GymEnv(id="CliffWalking-v1").deterministic
    for env in (GymEnv(id="FrozenLake-v1"), GymEnv(id="CliffWalkingSlippery-v1"), GymEnv(id="Taxi-v4"),
                GymEnv(id="CartPole-v1")):
        assert not env.deterministic
    taxi = GymEnv(id="Taxi-v4")  # Taxi's start depends on the seed: declaring it deterministic would be wrong
    with pytest.raises(AssertionError, match="declared deterministic, but seeds"):
        check_environment(taxi, GymAuto(taxi), GymActions(taxi), deterministic=True)


# -- perceptions ---------------------------------------------------------------------------------
def test_box_dimensions_are_named_and_binned():
    env = GymEnv(id="CartPole-v1")
    perception = GymAuto(env)
    assert perception.n == 4
    assert perception.describe(0b1010) == ("cart position >= 0, cart velocity < {0}, pole angle >= 0, "
                                           "pole angular velocity < {1}").format(
        *[f"{d['edges'][0]:.3g}" for d in perception.bounds_used()[1::2]])
    sources = [d["source"] for d in perception.bounds_used()]
    assert sources == ["space", "random play, 2000 steps", "space", "random play, 2000 steps"]
    again = GymAuto(GymEnv(id="CartPole-v1"))  # seeded random play: every process gets the same bounds
    assert again.bounds_used() == perception.bounds_used()
    two = GymAuto(env, bits=[0, 0, 2, 2], bounds=[[-1, 1], [-1, 1], [-0.2, 0.2], [-2, 2]])
    assert two.n == 4 and two.describe(0b0111) == "pole angle in [-0.1, 0), pole angular velocity >= 1"
    observation = np.array([0.0, 0.0, 0.15, -5.0], dtype=np.float32)
    assert two(observation) == 0b1100
    assert two(np.array([9, 9, 9, 9], dtype=np.float32)) == 0b1111  # out of bounds: clipped to the last bin


def test_every_code_is_in_range_even_for_wild_observations():
    env = GymEnv(id="MountainCar-v0")
    perception = GymAuto(env, bits=3)
    wild = [np.array([x, v], dtype=np.float32) for x in (-1e9, -1.2, 0.0, 0.6, 1e9, np.inf)
            for v in (-np.inf, -0.07, 0.0, 0.07, 1e9, np.nan)]
    assert {perception(o) for o in wild} <= set(range(64))


def test_discrete_and_tuple_spaces():
    taxi = GymAuto(GymEnv(id="Taxi-v4"))
    assert taxi.n == 9 and taxi(499) == 499
    assert taxi.describe(0) == "state 0 (taxi at row 0, col 0, passenger at R, destination R)"
    assert "never perceived" in taxi.describe(511)
    blackjack = GymAuto(GymEnv(id="Blackjack-v1"))  # Tuple(Discrete(32), Discrete(11), Discrete(2))
    assert blackjack.n == 5 + 4 + 1
    assert blackjack((14, 10, 1)) == 14 << 5 | 10 << 1 | 1
    assert blackjack.describe(14 << 5 | 10 << 1 | 1) == "player sum 14, dealer card 10, usable ace 1"


class Lamps(gymnasium.Env):
    """A real Gymnasium environment with MultiBinary spaces (none is built in): switch the lamps
    to the pattern shown; the episode ends when they match."""

    observation_space = gymnasium.spaces.Dict({"pattern": gymnasium.spaces.MultiBinary(3),
                                               "note": gymnasium.spaces.Text(5)})
    action_space = gymnasium.spaces.MultiBinary(3)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.pattern = self.np_random.integers(0, 2, size=3).astype(np.int8)
        return {"pattern": self.pattern.copy(), "note": "lamps"}, {}

    def step(self, action):
        done = bool(np.array_equal(action, self.pattern))
        return {"pattern": self.pattern.copy(), "note": "lamps"}, float(done), done, False, {}


gymnasium.register("gaframe-test/Lamps-v0", entry_point=Lamps, max_episode_steps=20)


def test_multibinary_spaces_and_a_dict_key_left_out():
    env = GymEnv(id="gaframe-test/Lamps-v0")
    with pytest.raises(GaframeError, match=r"cannot encode Text\(.*at 'note'.*perception.skip"):
        GymAuto(env)
    perception, codec = GymAuto(env, skip=["note"]), GymActions(env)
    assert perception.n == 3 and codec.k == 3 and codec.names[5] == "bits 101"
    assert perception({"pattern": np.array([1, 0, 1]), "note": "x"}) == 0b101
    assert np.array_equal(codec.decode(0b101), [1, 0, 1])
    check_environment(env, perception, codec)
    table = np.arange(8)[:, None]  # plays the pattern it sees: success at the first step
    episode = rollout(env, perception, table, codec, seed=3)
    assert episode.steps == 1 and Success()(Episodes.stack([episode]))[0] == 1.0


S = gymnasium.spaces


class Vault(gymnasium.Env):
    """Nested spaces, three levels deep: a Dict holding a Tuple holding a Dict. The door opens to the
    action that is the sum of the dial, the lever and the two switches, mod 4."""

    observation_space = S.Dict({"dial": S.Discrete(3),
                                "panel": S.Tuple((S.Discrete(2), S.Dict({"switches": S.MultiBinary(2),
                                                                        "lock": S.Tuple((S.Discrete(2),))}))),
                                "note": S.Text(4)})
    action_space = S.Discrete(4)

    def _observe(self):
        return {"dial": int(self.state[0]), "note": "safe",
                "panel": (int(self.state[1]), {"switches": self.state[2:4].astype(np.int8), "lock": (int(self.state[4]),)})}

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.state = np.concatenate([self.np_random.integers(0, 3, 1), self.np_random.integers(0, 2, 4)])
        return self._observe(), {}

    def step(self, action):
        opened = int(action) == int(self.state[:4].sum()) % 4
        return self._observe(), float(opened), opened, False, {}


gymnasium.register("gaframe-test/Vault-v0", entry_point=Vault, max_episode_steps=5)


def test_nested_dict_and_tuple_spaces_at_any_depth(tmp_path):
    env = GymEnv(id="gaframe-test/Vault-v0")
    perception = GymAuto(env, skip=["note"])
    assert perception.n == 2 + 1 + 2 + 1  # dial (3 values: 2 bits), lever, two switches, lock
    seen = {}
    for seed in range(60):
        observation, _ = env.reset(seed=seed)
        code = perception(observation)
        key = (observation["dial"], observation["panel"][0], *observation["panel"][1]["switches"],
               observation["panel"][1]["lock"][0])
        assert seen.setdefault(key, code) == code and 0 <= code < 2 ** perception.n
    assert len(set(seen.values())) == len(seen)  # distinct observations, distinct codes
    assert perception.describe(0b100101) == "dial 2, panel[0] 0, panel[1].lock[0] 1, panel[1].switches[0] 0, panel[1].switches[1] 1"
    check_environment(env, perception, GymActions(env))
    res = invoke("run", "--env", "gym", "--set", "id=gaframe-test/Vault-v0", "--set", 'perception.skip=["note"]',
                 "--fitness", "success", "--evaluator", "serial", "--generations", "60", "--seed", "1", "--quiet",
                 "--out", tmp_path / "v")
    assert res.code == 0, res.err
    assert json.loads((tmp_path / "v" / "result.json").read_text())["best_fitness"] > 0.9


@pytest.mark.parametrize("id, skip, message", [
    ("gaframe-test/Lamps-v0", ["notes"], "skip names 'notes', which the observation space of gaframe-test/Lamps-v0 "
                                         "does not hold (its Dict keys are note, pattern)"),
    ("CartPole-v1", ["mission"], "skip names 'mission', which the observation space of CartPole-v1 does not hold "
                                 "(it has no Dict)"),
    ("CartPole-v1", [3], "skip must be a list of Dict keys"),
])
def test_a_skip_that_leaves_nothing_out_is_refused(id, skip, message):
    """A key that is not there would leave nothing out, silently: the user meant another."""
    with pytest.raises(GaframeError, match=re.escape(message)):
        GymAuto(GymEnv(id=id), skip=skip)


# -- codecs and fitness --------------------------------------------------------------------------
def test_spare_action_codes_play_code_mod_k_and_say_so():
    codec = GymActions(GymEnv(id="MountainCar-v0"))
    assert codec.k == 2 and codec.names == ("accelerate left", "don't accelerate", "accelerate right",
                                            "accelerate left (code 3 = 3 % 3)")
    assert [codec.decode(c) for c in range(4)] == [0, 1, 2, 0]
    taxi = GymActions(GymEnv(id="Taxi-v4"))
    assert taxi.k == 3 and taxi.names[7] == "north (code 7 = 7 % 6)" and taxi.decode(7) == 1


def test_fitness_bounds(monkeypatch):
    assert (NormalizedReturn(GymEnv(id="CartPole-v1")).low, NormalizedReturn(GymEnv(id="CartPole-v1")).high) == (0, 475)
    mountain = NormalizedReturn(GymEnv(id="MountainCar-v0"))
    assert (mountain.low, mountain.high) == (-200, -110)
    episodes = Episodes(steps=np.array([200, 150, 90]), reward=np.array([-200.0, -155.0, -90.0]),
                        terminated=np.array([False, True, True]), truncated=np.array([True, False, False]),
                        info={"last_reward": np.array([-1.0, -1.0, -1.0])}, visited=np.zeros((3, 4), bool))
    assert np.allclose(mountain(episodes), [0.0, 0.5, 1.0])
    assert list(Success()(episodes)) == [0, 0, 0] and list(Success(last_reward="any")(episodes)) == [0, 1, 1]
    pendulum = NormalizedReturn(GymEnv(id="Pendulum-v1"))  # no reward_threshold: the bridge's own bounds
    assert (pendulum.low, pendulum.high) == (-3300, -200)
    from gaframe_gymnasium import known

    monkeypatch.delitem(known.RETURNS, "Pendulum")  # an environment the bridge knows no bounds of
    with pytest.raises(GaframeError, match="Pendulum-v1 has no reward_threshold.*fitness.high"):
        NormalizedReturn(GymEnv(id="Pendulum-v1"))
    assert NormalizedReturn(GymEnv(id="Pendulum-v1"), low=-1600, high=-200).high == -200


# -- mistakes: one line, exit status 2 -----------------------------------------------------------
def test_a_bad_id_is_one_line(tmp_path):
    line = one_line_error(invoke("run", "--env", "gym", "--set", "id=FrozenLak-v1", "--out", tmp_path / "x"))
    assert "no environment 'FrozenLak-v1'" in line and "Did you mean 'FrozenLake-v1'?" in line
    assert not (tmp_path / "x").exists()


def test_a_misspelled_option_is_one_line(tmp_path):
    line = one_line_error(invoke("run", "--env", "gym", "--set", "id=FrozenLake-v1", "--set", "max_step=5",
                                 "--out", tmp_path / "x"))
    assert "no option 'max_step'" in line and "Did you mean 'max_steps'?" in line
    line = one_line_error(invoke("run", "--env", "gym", "--set", "id=FrozenLake-v1", "--set", "is_slipery=true",
                                 "--out", tmp_path / "x"))
    assert "Did you mean 'is_slippery'?" in line and "is_slippery" in line.split("FrozenLake-v1's: ")[1]
    line = one_line_error(invoke("run", "--env", "gym", "--set", "vector=yes", "--out", tmp_path / "x"))
    assert "vector must be 'auto', 'on' or 'off'" in line


def test_an_error_inside_gymnasium_make_is_one_line(tmp_path):
    line = one_line_error(invoke("run", "--env", "gym", "--set", "id=FrozenLake-v1", "--set", "map_name=9x9",
                                 "--out", tmp_path / "x"))
    assert "gymnasium.make('FrozenLake-v1', map_name='9x9') failed: KeyError" in line


@pytest.mark.parametrize("key, owner", [("high", "fitness"), ("bits", "perception")])
def test_another_components_option_given_as_the_games_says_whose_it_is(tmp_path, key, owner):
    line = one_line_error(invoke("run", "--env", "gym", "--set", f"{key}=2", "--out", tmp_path / "x"))
    assert f"'{key}' is the {owner}'s option: --set {owner}.{key}=VALUE" in line
    with pytest.raises(GaframeError, match=rf"from Python: options=\{{'{owner}': \{{'{key}': VALUE\}}\}}"):
        import gaframe

        gaframe.evolve("gym", generations=1, **{key: 2})


def test_vector_on_where_there_is_no_vector_form_is_one_line(tmp_path):
    line = one_line_error(invoke("run", "--env", "gym", "--set", "id=MountainCar-v0", "--set", "vector=on",
                                 "--out", tmp_path / "x"))
    assert "MountainCar-v0 has no vector form" in line


@pytest.mark.parametrize("bounds", ["[[-1,1],[-1,1],[-0.2,0.2],[0,inf]]", "[[-1,1],[-1,1],[-0.2,0.2],[-inf,2]]",
                                    "[[-1,1],[-1,1],[0.2,-0.2],[-2,2]]"])
def test_bounds_that_cannot_be_cut_into_bins_are_one_line(tmp_path, bounds):
    """An infinite bound would put every value in one bin: refused, as low >= high is."""
    line = one_line_error(invoke("run", "--env", "gym", "--set", f"perception.bounds={bounds}",
                                 "--out", tmp_path / "x"))
    assert "finite [low, high] pairs with low < high" in line and not (tmp_path / "x").exists()


# -- the step cap --------------------------------------------------------------------------------
def test_the_step_cap():
    assert GymEnv(id="CartPole-v1").cap == 500                     # its TimeLimit
    assert GymEnv(id="CartPole-v1", max_steps=50).cap == 50         # capped further
    assert GymEnv(id="CartPole-v1", max_episode_steps=80).cap == 80  # gymnasium.make's own option
    cliff = GymEnv(id="CliffWalking-v1")                            # no TimeLimit: the bridge's cap
    assert cliff.cap == 200
    episode = rollout(cliff, GymAuto(cliff), np.zeros((64, 1), dtype=np.int64), GymActions(cliff), seed=0)
    assert episode.steps == 200 and episode.truncated and not episode.terminated  # "up" forever


def test_every_bridge_run_draws_the_returns_and_the_first_and_last_frames(tmp_path):
    from PIL import Image

    res = invoke("run", "--env", "gym", "--set", "id=CartPole-v1", "--generations", "3", "--seed", "2", "--quiet",
                 "--out", tmp_path / "cp")
    assert res.code == 0, res.err
    picture = Image.open(tmp_path / "cp" / "trajectory.png")
    result = json.loads((tmp_path / "cp" / "result.json").read_text())
    returns = json.loads(picture.info["returns"])
    assert len(returns) == 1 and picture.info["frames"] == "1" and picture.height > 400  # the chart and two frames
    # the elitist's episode on the seed it was scored with: normalized-return is return / 475, clipped
    assert min(returns[0], 475) / 475 == pytest.approx(result["best_fitness"], abs=1e-9)
    assert "XDG_RUNTIME_DIR" not in res.err and res.err.strip() == ""
    # a game that renders no rgb_array frames still gets its return chart
    res = invoke("run", "--env", "gym", "--set", "id=gaframe-test/Vault-v0", "--set", 'perception.skip=["note"]',
                 "--fitness", "success", "--generations", "2", "--seed", "1", "--quiet", "--out", tmp_path / "v")
    assert res.code == 0, res.err
    vault = Image.open(tmp_path / "v" / "trajectory.png")
    assert vault.info["frames"] == "0" and len(json.loads(vault.info["returns"])) == 1
