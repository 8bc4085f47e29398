"""gaframe's games as Gymnasium environments, with real Gymnasium: spaces, check_env, frames, policies."""

import subprocess
import sys
import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium import spaces
from gymnasium.utils.env_checker import check_env

import gaframe
import gaframe_gymnasium
from gaframe import GaframeError
from gaframe_gymnasium.export import ActionSeries, GameEnv, PerceptionCode

IDS = ["gaframe/Vehicle-v0", "gaframe/Platformer-v0", "gaframe/Maze-v0"]


def test_importing_the_package_registers_every_game_and_again_changes_nothing():
    assert all(env_id in gymnasium.registry for env_id in IDS)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # Gymnasium warns when an id is registered over
        assert gaframe_gymnasium.register() == IDS
        assert gaframe_gymnasium.register() == IDS


@pytest.mark.parametrize("order", ["import gaframe_gymnasium, gymnasium", "import gymnasium, gaframe_gymnasium"])
def test_registering_imports_neither_gymnasium_nor_a_game_until_gymnasium_is_imported(order):
    code = ("import sys, gaframe_gymnasium; before = 'gymnasium' in sys.modules;"
            f"{order}; import gymnasium;"
            "print(before, sorted(i for i in gymnasium.registry if i.startswith('gaframe/')),"
            "sorted(m for m in sys.modules if m.startswith(('gaframe_vehicle', 'gaframe_maze', 'gaframe_gymnasium.'))))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == f"False {sorted(IDS)} []"


@pytest.mark.parametrize("env_id, options, observation, action", [
    ("gaframe/Vehicle-v0", {}, spaces.MultiBinary(5), spaces.Discrete(4)),
    ("gaframe/Vehicle-v0", {"observation": "code"}, spaces.Discrete(32), spaces.Discrete(4)),
    ("gaframe/Platformer-v0", {}, spaces.Discrete(4096), spaces.Discrete(4)),
    ("gaframe/Platformer-v0", {"observation": "code"}, spaces.Discrete(4096), spaces.Discrete(4)),
    ("gaframe/Maze-v0", {}, spaces.MultiDiscrete([10, 20, 10, 20]), spaces.Discrete(4)),
    ("gaframe/Maze-v0", {"observation": "code"}, spaces.Discrete(16), spaces.Discrete(4)),
])
def test_spaces(env_id, options, observation, action):
    env = gymnasium.make(env_id, **options)
    assert env.observation_space == observation and env.action_space == action
    obs, info = env.reset(seed=3)
    assert obs in env.observation_space and isinstance(info, dict)


@pytest.mark.parametrize("env_id, options", [
    ("gaframe/Vehicle-v0", {}), ("gaframe/Vehicle-v0", {"course": "pillars", "observation": "code"}),
    ("gaframe/Platformer-v0", {}), ("gaframe/Platformer-v0", {"level": "gaps"}),
    ("gaframe/Maze-v0", {}), ("gaframe/Maze-v0", {"map": "rooms", "observation": "code"}),
])
def test_check_env_passes_without_a_warning(env_id, options):
    env = gymnasium.make(env_id, render_mode="rgb_array", **options)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped)


def test_the_code_observation_is_the_perception_of_the_raw_one_and_the_wrapper_gives_the_same():
    raw, code = gymnasium.make("gaframe/Maze-v0"), gymnasium.make("gaframe/Maze-v0", observation="code")
    wrapped = PerceptionCode(gymnasium.make("gaframe/Maze-v0"))
    assert wrapped.observation_space == code.observation_space == spaces.Discrete(16)
    observations = [(raw.reset(seed=0)[0], code.reset(seed=0)[0], wrapped.reset(seed=0)[0])]
    for action in [1, 1, 2, 2, 1, 1, 0, 3] * 3:
        observations.append(tuple(env.step(action)[0] for env in (raw, code, wrapped)))
    perception = raw.unwrapped.perception
    for r, c, w in observations:
        assert perception(tuple(r)) == c == w


def test_an_episode_ends_as_the_game_says_with_the_games_reward_and_info():
    env = gymnasium.make("gaframe/Platformer-v0")
    game = env.unwrapped.game
    env.reset(seed=0)
    steps, done = 0, False
    while not done:
        _, reward, terminated, truncated, info = env.step(2)  # jump on the spot until the step cap
        steps += 1
        done = terminated or truncated
    assert truncated and not terminated and steps == game.cap and info["ticks"] == game.cap and reward == 0.0
    env = gymnasium.make("gaframe/Vehicle-v0")
    env.reset()
    for _ in range(400):  # turning left all the time crashes into the wall sooner or later, or is capped
        _, reward, terminated, truncated, info = env.step(1)
        if terminated or truncated:
            break
    assert terminated == info["crashed"] or info["finished"]


@pytest.mark.parametrize("env_id, options", [("gaframe/Vehicle-v0", {"course": "hairpin"}),
                                             ("gaframe/Platformer-v0", {}), ("gaframe/Maze-v0", {"map": "spiral"})])
def test_rgb_array_frames_are_the_games_own_render(env_id, options):
    env = gymnasium.make(env_id, render_mode="rgb_array", **options)
    env.reset(seed=0)
    first = env.render()
    for _ in range(5):
        env.step(1)
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    assert np.array_equal(frame, env.unwrapped.game.render()) and not np.array_equal(frame, first)
    assert gymnasium.make(env_id).render_mode is None


def test_step_takes_a_code_or_what_the_codec_decodes_to_and_refuses_anything_else():
    env = gymnasium.make("gaframe/Vehicle-v0").unwrapped
    assert env.actions == [0, 1, -1, 0]                      # straight, left, right, straight
    assert [env.code_of(a) for a in (0, 1, 2, 3, -1, np.int64(2), np.array(1))] == [0, 1, 2, 3, 2, 2, 1]
    with pytest.raises(GaframeError, match="neither a code of Discrete"):
        env.code_of(4)
    with pytest.raises(GaframeError, match="observation must be one of"):
        gymnasium.make("gaframe/Maze-v0", observation="pixels")
    with pytest.raises(GaframeError, match="no option 'colour'"):
        gymnasium.make("gaframe/Maze-v0", colour="red")
    with pytest.raises(GaframeError, match="plays one course: make one env for each"):
        gymnasium.make("gaframe/Vehicle-v0", course="oval,pillars")


@pytest.mark.filterwarnings("ignore:.*not having a spec")
def test_any_gaframe_game_by_its_gaframe_name():
    env = GameEnv("maze", observation="code", map="rooms")
    assert env.observation_space == spaces.Discrete(16) and env.label == "map rooms"
    check_env(env)


# -- a learned table is a policy for a Gymnasium loop ------------------------------------------------

@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    folder = tmp_path_factory.mktemp("runs")
    gaframe.evolve("maze", seed=1, series_length=5, generations=8, evaluator="serial", out=folder / "maze")
    gaframe.evolve("vehicle", seed=2, course="pillars", generations=6, evaluator="serial", out=folder / "vehicle")
    return folder


def gymnasium_loop(env, policy):
    """The loop of docs/gymnasium-export.md: every step's info, and the total reward."""
    observation, info = env.reset(seed=0)
    policy.reset()
    infos, total, done = [info], 0.0, False
    while not done:
        observation, reward, terminated, truncated, info = env.step(policy(observation))
        infos.append(info)
        total += reward
        done = terminated or truncated
        if info.get("interrupt"):  # the game cut the action series short: perceive again
            policy.reset()
    return infos, total, terminated, truncated


@pytest.mark.parametrize("game, env_id, options", [("maze", "gaframe/Maze-v0", {}),
                                                   ("vehicle", "gaframe/Vehicle-v0", {"course": "pillars"})])
def test_load_policy_in_a_gymnasium_loop_replays_the_elitist_exactly(runs, game, env_id, options):
    played = gaframe.open_run(runs / game).elitist.play()
    (episode,) = played.episodes
    infos, total, terminated, truncated = gymnasium_loop(gymnasium.make(env_id, **options),
                                                         gaframe.load_policy(runs / game))
    assert len(infos) - 1 == episode.steps and total == episode.reward
    assert (terminated, truncated) == (episode.terminated, episode.truncated)
    assert infos[-1] == episode.info
    assert infos == [{k: v for k, v in step.items() if k != "code"} for step in episode.trace]  # every step


def test_in_the_maze_the_loop_must_reset_the_policy_on_interrupt(runs):
    """Without policy.reset() on info["interrupt"] the series runs on past an item: another episode."""
    episode = gaframe.open_run(runs / "maze").elitist.play().episodes[0]
    env, policy = gymnasium.make("gaframe/Maze-v0"), gaframe.load_policy(runs / "maze")
    observation, _ = env.reset(seed=0)
    infos, done = [], False
    while not done:
        observation, _, terminated, truncated, info = env.step(policy(observation))
        infos.append(info)
        done = terminated or truncated
    assert [{k: v for k, v in step.items() if k != "code"} for step in episode.trace[1:]] != infos


def test_action_series_plays_a_table_entry_per_action_in_order():
    from gaframe_gymnasium.export import ActionSeries

    env = ActionSeries(gymnasium.make("gaframe/Maze-v0", observation="code"), 4)
    assert env.action_space == spaces.Discrete(256) and env.series(0b01_01_10_11) == [1, 1, 2, 3]
    env.reset(seed=0)
    plain = gymnasium.make("gaframe/Maze-v0")
    plain.reset(seed=0)
    for action in (0b01_01_01_01, 0b10_10_10_10):
        *_, info = env.step(action)
        for code in env.series(action):
            *_, expected = plain.step(code)
        assert info["moves"] == 4 and {k: v for k, v in info.items() if k != "moves"} == expected
    check_env(env.unwrapped)
    with pytest.raises(GaframeError, match="m must be an integer >= 1"):
        ActionSeries(gymnasium.make("gaframe/Maze-v0"), 0)


@pytest.mark.filterwarnings("ignore:.*the paper's maps are 20 x 10")
def test_action_series_stops_where_an_item_is_collected(tmp_path):
    from gaframe_gymnasium.export import ActionSeries

    small = tmp_path / "small.map"
    small.write_text("#######\n#S..#.#\n#.#...#\n#..1.2#\n#######\n")
    env = ActionSeries(gymnasium.make("gaframe/Maze-v0", map=str(small)), 5)
    env.reset(seed=0)
    down, right = 2, 1
    obs, reward, terminated, _, info = env.step(int("".join(map(str, [down, down, right, right, right])), 4))
    assert info["moves"] == 4 and info["interrupt"] and reward == 1.0 and info["collected"] == 1
    assert list(obs) == [3, 3, 3, 5] and not terminated  # on the first item, the second one targeted


def _wrapped(env_id: str, how: str, options: dict) -> gymnasium.Env:
    if how == "raw":
        return gymnasium.make(env_id, **options)
    if how == "code":
        return PerceptionCode(gymnasium.make(env_id, **options))
    if how == "series":
        return ActionSeries(gymnasium.make(env_id, observation="code", **options), 3)
    return ActionSeries(PerceptionCode(gymnasium.make(env_id, **options)), 2)  # both


def _played(env: gymnasium.Env, seed: int = 5, steps: int = 12) -> list:
    obs, _ = env.reset(seed=seed)
    seen = [np.asarray(obs).tolist()]
    rng = np.random.default_rng(seed)
    for _ in range(steps):
        obs, reward, terminated, truncated, _ = env.step(int(rng.integers(env.action_space.n)))
        seen.append((np.asarray(obs).tolist(), float(reward), bool(terminated), bool(truncated)))
        if terminated or truncated:
            break
    return seen


@pytest.mark.parametrize("how", ["raw", "code", "series", "both"])
@pytest.mark.parametrize("env_id, options", [
    ("gaframe/Vehicle-v0", {"course": "oval"}), ("gaframe/Platformer-v0", {"level": "gaps"}),
    ("gaframe/Maze-v0", {"map": "rooms"}),
])
def test_gymnasiums_checker_passes_every_game_raw_and_wrapped_and_its_spec_rebuilds_it(env_id, options, how):
    env = _wrapped(env_id, how, options)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env if how != "raw" else env.unwrapped)
    # the one note check_env gives any wrapped env: it is not the bare one
    said = [str(w.message) for w in caught if "is different from the unwrapped version" not in str(w.message)]
    assert said == []
    again = env.spec.make()
    assert type(again) is type(env) and again.spec == env.spec
    assert again.observation_space == env.observation_space and again.action_space == env.action_space
    assert _played(again) == _played(_wrapped(env_id, how, options))
