"""GazeModulationEnv: the Gymnasium contract, SB3's check_env, determinism and eq. (4) rewards."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env

from regard.behavior.modulation.actions import KEEP, delta_to_action
from regard.behavior.modulation.env import GazeModulationEnv, make_env
from regard.behavior.modulation.goals import Goal
from regard.behavior.modulation.schedules import GoalSequence, RandomGoals
from regard.errors import ConfigError
from regard.runtime.clock import WallClock
from regard.types import BehaviorLevels, CommandResult, GazeSample
from tests.behavior.modulation.doubles import FractionEstimator, ScriptedParticipant


def _env(**kwargs: object) -> GazeModulationEnv:
    kwargs.setdefault("estimator", FractionEstimator())
    return GazeModulationEnv(ScriptedParticipant(), **kwargs)  # type: ignore[arg-type]


MODES = [pytest.param(m, id=m) for m in ("paper", "rich", "history")]


@pytest.mark.parametrize("mode", MODES)
def test_gymnasium_env_checker_passes(mode: str) -> None:
    gym_check_env(_env(observation=mode), skip_render_check=True)


@pytest.mark.parametrize("mode", MODES)
def test_sb3_check_env_passes(mode: str) -> None:
    sb3_env_checker = pytest.importorskip("stable_baselines3.common.env_checker")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        sb3_env_checker.check_env(_env(observation=mode), warn=True, skip_render_check=True)


def test_observation_shapes() -> None:
    obs, _ = _env(observation="paper").reset(seed=1)
    assert obs["observation"].shape == (3,)
    obs, _ = _env(observation="rich").reset(seed=1)
    assert obs["observation"].shape == (9,)
    assert obs["achieved_goal"].shape == (5,)
    assert obs["desired_goal"].shape == (5,)


def test_same_seed_same_rollout() -> None:
    def rollout(seed: int) -> list[float]:
        env = _env(initial_levels="random")
        env.reset(seed=seed)
        rng = np.random.default_rng(3)
        return [env.step(int(rng.integers(81)))[1] for _ in range(15)] + [env.score]

    assert rollout(7) == rollout(7)
    assert rollout(7) != rollout(8)


def test_step_applies_the_delta_holds_step_s_and_rewards_eq_4() -> None:
    env = _env(goal_schedule=Goal.HIGH, step_s=2.0)
    _, info = env.reset(seed=0)
    assert info["levels"] == BehaviorLevels()
    assert info["t"] == pytest.approx(3.0)  # the DGEI warm-up window
    previous = env.score
    _obs, reward, terminated, truncated, info = env.step(80)
    assert env.levels == BehaviorLevels(1, 3, 1, 1)
    assert info["t"] == pytest.approx(5.0)
    assert not terminated and not truncated
    t_min, t_max = 67.0, 100.0
    target = (t_min + t_max) / 2
    d_prev, d_cur = abs(previous - target), abs(env.score - target)
    if t_min <= env.score <= t_max:
        expected = 50.0
    elif d_cur < d_prev:
        expected = (d_prev - d_cur) / 2
    elif d_cur > d_prev:
        expected = -(d_cur - d_prev)
    else:
        expected = -2.0
    assert reward == pytest.approx(expected, abs=1e-3)


def test_high_intensity_raises_the_score_of_a_responsive_participant() -> None:
    env = _env(goal_schedule=Goal.HIGH)
    env.reset(seed=0)
    for _ in range(12):
        env.step(80)
    assert env.score > 80.0
    for _ in range(12):
        env.step(0)
    assert env.score < 10.0


def test_goal_schedule_changes_the_desired_goal() -> None:
    env = _env(goal_schedule=GoalSequence([Goal.LOW, Goal.HIGH], steps_each=2))
    obs, _ = env.reset(seed=0)
    goals = [int(np.argmax(obs["desired_goal"][:3]))]
    for _ in range(4):
        obs, *_ = env.step(KEEP)
        goals.append(int(np.argmax(obs["desired_goal"][:3])))
    assert goals == [0, 0, 2, 2, 0]


def test_random_goals_drawn_per_episode_and_reset_option() -> None:
    env = _env(goal_schedule=RandomGoals())
    seen = {env.reset(seed=s)[1]["goal"] for s in range(20)}
    assert seen == set(Goal)
    _, info = env.reset(seed=0, options={"goal": "medium", "levels": BehaviorLevels(2, 2, 2, 2)})
    assert info["goal"] is Goal.MEDIUM
    assert info["levels"] == BehaviorLevels(2, 2, 2, 2)


def test_weighted_goals_draw_in_proportion_and_uniform_weights_draw_as_before() -> None:
    counts = {g: 0 for g in Goal}
    schedule = RandomGoals(weights=(1.0, 2.0, 1.0))
    schedule.reset(np.random.default_rng(3))
    weighted = RandomGoals(segment_steps=1, weights=(1.0, 2.0, 1.0))
    weighted.reset(np.random.default_rng(3))
    for step in range(4_000):
        counts[weighted.goal(step)] += 1
    # Expected 1,000 / 2,000 / 1,000; binomial sd ~ 27-32.
    assert abs(counts[Goal.LOW] - 1_000) < 130 and abs(counts[Goal.MEDIUM] - 2_000) < 130
    assert schedule.probabilities == pytest.approx((0.25, 0.5, 0.25))
    only_medium = RandomGoals(segment_steps=1, weights=(0, 5, 0))
    only_medium.reset(np.random.default_rng(0))
    assert {only_medium.goal(s) for s in range(50)} == {Goal.MEDIUM}
    # Equal weights keep the unweighted draw, so runs without weights are unchanged.
    plain, equal = RandomGoals(segment_steps=1), RandomGoals(segment_steps=1, weights=(2, 2, 2))
    plain.reset(np.random.default_rng(9))
    equal.reset(np.random.default_rng(9))
    assert equal.probabilities is None
    assert [plain.goal(s) for s in range(30)] == [equal.goal(s) for s in range(30)]


@pytest.mark.parametrize(
    ("weights", "message"),
    [
        pytest.param((1.0, 1.0), "three numbers", id="two"),
        pytest.param((1.0, -1.0, 1.0), "three numbers >= 0", id="negative"),
        pytest.param((1.0, float("nan"), 1.0), "three numbers >= 0", id="nan"),
        pytest.param((0.0, 0.0, 0.0), "must not all be 0", id="zero"),
    ],
)
def test_bad_goal_weights_raise(weights: tuple[float, ...], message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        RandomGoals(weights=weights)


def test_time_limit_wrapper_truncates() -> None:
    env = make_env(ScriptedParticipant(), max_episode_steps=3, estimator=FractionEstimator())
    env.reset(seed=0)
    flags = [env.step(KEEP)[3] for _ in range(3)]
    assert flags == [False, False, True]


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        pytest.param({"observation": "full"}, "unknown observation mode 'full'", id="mode"),
        pytest.param({"step_s": 0.0}, r"step_s must be > 0 s, got 0.0", id="step"),
        pytest.param({"initial_levels": "max"}, "initial_levels must be", id="levels"),
    ],
)
def test_bad_arguments_raise(kwargs: dict[str, object], message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        _env(**kwargs)


def test_bad_action_raises() -> None:
    env = _env()
    env.reset(seed=0)
    with pytest.raises(ConfigError, match="action must be an integer 0..80, got 81"):
        env.step(81)
    with pytest.raises(ConfigError, match="action must be an integer 0..80, got 2.5"):
        env.step(2.5)  # type: ignore[arg-type]


def test_exploration_moves_each_level_by_at_most_one_unit() -> None:
    env = _env(initial_levels="random")
    env.reset(seed=4)
    rng = np.random.default_rng(0)
    before = np.array(env.levels.as_tuple())
    for _ in range(50):
        env.step(int(rng.integers(81)))
        after = np.array(env.levels.as_tuple())
        assert np.abs(after - before).max() <= 1
        before = after


def test_one_dimension_delta_changes_only_that_level() -> None:
    env = _env(initial_levels=BehaviorLevels(1, 2, 5, 5))
    env.reset(seed=0)
    env.step(delta_to_action((0, 0, 1, 0)))
    assert env.levels == BehaviorLevels(1, 2, 6, 5)


class _Glitchy(ScriptedParticipant):
    """Emits a sample with a NaN time in every interval."""

    def respond(self, behavior: BehaviorLevels, t: float, dt: float) -> list[GazeSample]:
        samples = super().respond(behavior, t, dt)
        return [GazeSample(t=float("nan"), person_id="p", aoi="robot_head"), *samples]


def test_bad_samples_are_dropped_and_counted_not_raised() -> None:
    env = GazeModulationEnv(_Glitchy(), goal_schedule=Goal.LOW)
    env.reset(seed=0)
    for _ in range(3):
        env.step(KEEP)
    assert env.loop.estimator.stats.bad_time == 4  # type: ignore[attr-defined]
    assert 0.0 <= env.score <= 100.0


class _FakeWall:
    """A wall clock whose sleeps are recorded instead of slept."""

    def __init__(self) -> None:
        self.now_s = 100.0
        self.sleeps: list[float] = []

    def monotonic(self) -> float:
        return self.now_s

    def sleep(self, seconds: float) -> None:
        self.sleeps.append(seconds)
        self.now_s += seconds


class _Robot:
    def __init__(self) -> None:
        self.applied: list[BehaviorLevels] = []

    def apply_behavior(self, levels: BehaviorLevels) -> CommandResult:
        self.applied.append(levels)
        return CommandResult(ok=len(self.applied) != 2, message="busy")


def test_online_steps_wait_for_real_time_and_drive_the_robot() -> None:
    fake = _FakeWall()
    robot = _Robot()
    env = GazeModulationEnv(
        ScriptedParticipant(),
        goal_schedule=Goal.HIGH,
        estimator=FractionEstimator(),
        clock=WallClock(monotonic=fake.monotonic, sleep=fake.sleep),
        robot=robot,  # type: ignore[arg-type]
    )
    env.reset(seed=0)
    env.step(80)
    env.step(KEEP)
    # The warm-up and each step last step_s of (fake) wall time, in order.
    assert fake.sleeps == pytest.approx([3.0, 3.0, 3.0])
    assert robot.applied == [
        BehaviorLevels(),
        BehaviorLevels(1, 3, 1, 1),
        BehaviorLevels(1, 3, 1, 1),
    ]
