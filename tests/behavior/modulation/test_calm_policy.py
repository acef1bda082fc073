"""The calm decision rule around a Q-policy, against traces worked out by hand."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import numpy.typing as npt
import pytest

from regard.behavior.modulation.actions import KEEP, N_ACTIONS, apply_action, delta_to_action
from regard.behavior.modulation.calm_policy import CalmConfig, CalmPolicy
from regard.behavior.modulation.dqn_policy import DQNPolicy
from regard.behavior.modulation.env import build_observation, observation_size
from regard.behavior.modulation.goals import Goal, GoalBands
from regard.behavior.modulation.heuristic import HeuristicPolicy
from regard.behavior.modulation.loading import load_policy
from regard.behavior.modulation.policy import read_policy_file, write_policy_file
from regard.behavior.modulation.reward import GOAL_DIM
from regard.errors import ConfigError, DataFormatError
from regard.types import BehaviorLevels

UP = 80
"""(+1, +1, +1, +1)."""
BANDS = GoalBands()


class FixedQ:
    """A Q-policy whose Q-values are set by the test: ``gap`` above keep for ``best``."""

    kind = "fixed-q"

    def __init__(self, best: int = UP, gap: float = 1.0, mode: str = "rich") -> None:
        self.best, self.gap, self.observation_mode = best, gap, mode
        self.meta: dict[str, object] = {}
        self.calls = 0

    def q_values(self, observation: object) -> npt.NDArray[np.float64]:
        self.calls += 1
        q = np.zeros(N_ACTIONS)
        q[self.best] = self.gap
        return q

    def act(self, observation: object) -> int:
        return int(np.argmax(self.q_values(observation)))

    def reset(self) -> None:
        pass

    def save(self, path: str | Path) -> Path:
        return Path(path)


def run(
    policy: CalmPolicy, scores: list[float], goal: Goal = Goal.MEDIUM, mode: str = "rich"
) -> list[int]:
    """Play ``scores`` (one per step) through ``policy``; the levels follow its actions."""
    policy.reset()
    levels = BehaviorLevels(1, 1, 1, 1)
    actions = []
    previous = scores[0]
    for score in scores:
        obs = build_observation(
            mode, score=score, previous_score=previous, levels=levels, goal=goal, bands=BANDS
        )
        action = policy.act(obs)
        actions.append(action)
        levels = apply_action(levels, action)
        previous = score
    return actions


def rule(**kwargs: object) -> CalmConfig:
    """A rule with no dwell and patience 1 unless the test says otherwise."""
    return CalmConfig(**{"patience": 1, "wait": 0, "wait_within": None, **kwargs})  # type: ignore[arg-type]


def test_the_default_rule_holds_in_band_and_dwells_near_it() -> None:
    """Defaults: hold in band; out of it act at once; after a change keep two steps while
    within 15 points of the band. Medium (34-66): 25 (9 below) UP, keep, keep, UP; 50 keep;
    5 (29 below) UP at once, and again."""
    calm = CalmPolicy(FixedQ())  # type: ignore[arg-type]
    assert run(calm, [25, 25, 25, 25, 50, 5, 5]) == [UP, KEEP, KEEP, UP, KEEP, UP, UP]


def test_the_plain_rule_is_the_greedy_policy() -> None:
    """CalmConfig.plain(): every step the inner argmax, in band or not."""
    calm = CalmPolicy(FixedQ(), CalmConfig.plain())  # type: ignore[arg-type]
    assert run(calm, [50, 50, 20, 80]) == [UP, UP, UP, UP]


def test_hold_in_band_keeps_and_patience_waits_out_one_reading() -> None:
    """Medium band 34-66, patience 2. Scores 20, 50, 50, 20, 20, 50:
    20 out, never in band -> greedy UP (levels change); 50 in band -> keep; 50 keep;
    20 first reading out after being in band -> keep (patience); 20 second -> UP;
    50 (new levels) in band -> keep."""
    calm = CalmPolicy(FixedQ(), rule(patience=2))  # type: ignore[arg-type]
    assert run(calm, [20, 50, 50, 20, 20, 50]) == [UP, KEEP, KEEP, KEEP, UP, KEEP]


def test_patience_one_acts_on_the_first_reading_out_of_band() -> None:
    calm = CalmPolicy(FixedQ(), rule(patience=1))  # type: ignore[arg-type]
    assert run(calm, [50, 20, 50, 20]) == [KEEP, UP, KEEP, UP]


def test_band_edges_read_from_float32_goal_vectors_count_as_in_band() -> None:
    """66 and 34 are in the medium band (bounds included), though 0.66 in float32 is above."""
    calm = CalmPolicy(FixedQ(), rule(patience=1))  # type: ignore[arg-type]
    assert run(calm, [66, 34, 66.5]) == [KEEP, KEEP, UP]


def test_wait_holds_the_new_levels_before_deciding_again() -> None:
    """wait 2, all scores 20 (low for the medium goal): UP, then two steps kept, UP, ..."""
    calm = CalmPolicy(FixedQ(), rule(wait=2))  # type: ignore[arg-type]
    assert run(calm, [20] * 7) == [UP, KEEP, KEEP, UP, KEEP, KEEP, UP]


def test_wait_in_the_paper_mode_counts_the_chosen_changes() -> None:
    """No levels in the paper observation: a non-keep action counts as the change."""
    inner = FixedQ(mode="paper")
    calm = CalmPolicy(inner, rule(wait=1))  # type: ignore[arg-type]
    assert run(calm, [20] * 5, mode="paper") == [UP, KEEP, UP, KEEP, UP]


def test_a_change_at_a_bound_is_no_change() -> None:
    """At the maximal levels UP changes nothing, so wait never starts (rich mode)."""
    calm = CalmPolicy(FixedQ(), rule(wait=1))  # type: ignore[arg-type]
    calm.reset()
    top = BehaviorLevels(2, 4, 10, 10)
    obs = build_observation(
        "rich", score=20, previous_score=20, levels=top, goal=Goal.HIGH, bands=BANDS
    )
    assert [calm.act(obs) for _ in range(3)] == [UP, UP, UP]


def test_margin_keeps_unless_the_greedy_action_beats_keep_by_more() -> None:
    """Q(UP) - Q(keep) = 0.05: kept with margin 0.1, taken with margin 0.01."""
    keep = CalmPolicy(FixedQ(gap=0.05), rule(margin=0.1))  # type: ignore[arg-type]
    take = CalmPolicy(FixedQ(gap=0.05), rule(margin=0.01))  # type: ignore[arg-type]
    assert run(keep, [20, 20]) == [KEEP, KEEP]
    assert run(take, [20, 20]) == [UP, UP]


def test_smoothing_judges_the_mean_since_the_last_change() -> None:
    """smoothing 3, patience 1, levels kept while in band: scores 50, 50, 20 -> mean 40 in
    band (keep); 20 -> mean of the last three (50, 20, 20) 30 -> UP; after the change the
    memory restarts: 50 -> keep."""
    calm = CalmPolicy(FixedQ(), rule(smoothing=3))  # type: ignore[arg-type]
    assert run(calm, [50, 50, 20, 20, 50]) == [KEEP, KEEP, KEEP, UP, KEEP]


def test_reset_forgets_that_the_goal_was_reached() -> None:
    calm = CalmPolicy(FixedQ(), rule(patience=3))  # type: ignore[arg-type]
    assert run(calm, [50, 20]) == [KEEP, KEEP]
    assert run(calm, [20]) == [UP]  # run() resets first: not reached, greedy


def test_the_inner_q_values_are_only_asked_when_the_rule_lets_it_act() -> None:
    inner = FixedQ()
    calm = CalmPolicy(inner)  # type: ignore[arg-type]
    run(calm, [50, 50, 50])
    assert inner.calls == 0


def _network(mode: str = "rich") -> DQNPolicy:
    rng = np.random.default_rng(0)
    n_in = 2 * GOAL_DIM + observation_size(mode)
    return DQNPolicy([(rng.normal(size=(N_ACTIONS, n_in)), np.zeros(N_ACTIONS))], mode, {"a": 1})


def test_the_rule_travels_in_the_policy_file(tmp_path: Path) -> None:
    chosen = CalmConfig(smoothing=2, patience=3, wait=1, margin=0.05)
    path = CalmPolicy(_network(), chosen).save(tmp_path / "calm.npz")
    meta, _ = read_policy_file(path)
    assert meta["kind"] == "dqn" and meta["calm"]["config"]["patience"] == 3
    loaded = load_policy(path)
    assert isinstance(loaded, CalmPolicy)
    assert loaded.config == chosen
    assert isinstance(loaded.inner, DQNPolicy) and "calm" not in loaded.inner.meta
    assert loaded.inner.meta == {"a": 1}


def test_a_plain_network_file_loads_as_the_plain_greedy_policy(tmp_path: Path) -> None:
    network = _network()
    path = network.save(tmp_path / "plain.npz")
    assert isinstance(load_policy(path), DQNPolicy)
    assert network.meta == {"a": 1}  # saving through a CalmPolicy leaves the inner meta alone
    CalmPolicy(network).save(tmp_path / "calm.npz")
    assert network.meta == {"a": 1}


def test_a_bad_rule_in_a_file_is_a_data_format_error(tmp_path: Path) -> None:
    path = CalmPolicy(_network()).save(tmp_path / "calm.npz")
    meta, arrays = read_policy_file(path)
    meta["calm"]["config"]["patience"] = 0
    write_policy_file(tmp_path / "bad.npz", meta, arrays)
    with pytest.raises(DataFormatError, match="patience"):
        load_policy(tmp_path / "bad.npz")


@pytest.mark.parametrize(
    "kwargs", [{"smoothing": 0}, {"patience": 0}, {"wait": -1}, {"margin": -0.1}]
)
def test_bad_rules_are_refused(kwargs: dict[str, float]) -> None:
    with pytest.raises(ConfigError, match=next(iter(kwargs))):
        CalmConfig(**kwargs)  # type: ignore[arg-type]


def test_only_a_q_policy_can_be_wrapped() -> None:
    with pytest.raises(ConfigError, match="Q-values"):
        CalmPolicy(HeuristicPolicy())  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match="another CalmPolicy"):
        CalmPolicy(CalmPolicy(_network()))  # type: ignore[arg-type]


def test_band_margin_lets_a_clearly_better_change_through_in_band() -> None:
    """In band (50, medium): Q(UP) - Q(keep) = 0.3 passes band_margin 0.2, not 0.5."""
    through = CalmPolicy(FixedQ(gap=0.3), rule(band_margin=0.2))  # type: ignore[arg-type]
    held = CalmPolicy(FixedQ(gap=0.3), rule(band_margin=0.5))  # type: ignore[arg-type]
    assert run(through, [50]) == [UP]
    assert run(held, [50, 50]) == [KEEP, KEEP]


def test_a_band_margin_below_the_margin_is_refused() -> None:
    with pytest.raises(ConfigError, match="band_margin"):
        CalmConfig(margin=0.2, band_margin=0.1)


def test_wait_within_moves_on_at_once_far_from_the_band() -> None:
    """wait 1 within 10 points of the medium band (34-66): at 10 (24 below) UP every step; at
    30 (4 below) UP, then one step kept."""
    within = rule(wait=1, wait_within=10.0)
    assert run(CalmPolicy(FixedQ(), within), [10, 10, 10]) == [UP, UP, UP]  # type: ignore[arg-type]
    assert run(CalmPolicy(FixedQ(), within), [30, 30, 30]) == [UP, KEEP, UP]  # type: ignore[arg-type]


def test_each_goal_may_have_its_own_rule(tmp_path: Path) -> None:
    """Low: the greedy action through in band (band margin 0.5 < gap 1); medium: held."""
    calm = CalmPolicy(
        FixedQ(),  # type: ignore[arg-type]
        rule(),
        per_goal={"low": rule(band_margin=0.5)},
    )
    assert run(calm, [10, 10], goal=Goal.LOW) == [UP, UP]
    assert run(calm, [50, 50], goal=Goal.MEDIUM) == [KEEP, KEEP]
    assert calm.rule("low").band_margin == 0.5 and calm.rule(Goal.HIGH) == rule()
    path = CalmPolicy(_network(), CalmConfig(), per_goal=dict(calm.per_goal)).save(  # type: ignore[arg-type]
        tmp_path / "g.npz"
    )
    loaded = load_policy(path)
    assert isinstance(loaded, CalmPolicy) and loaded.per_goal == calm.per_goal


def test_a_new_goal_in_the_session_is_not_yet_reached() -> None:
    """patience 3: in band at medium (50), then the goal turns high at 50: the high rule has
    not been reached, so it acts at once."""
    calm = CalmPolicy(FixedQ(), rule(patience=3))  # type: ignore[arg-type]
    calm.reset()
    levels = BehaviorLevels(1, 1, 1, 1)
    actions = []
    for goal in (Goal.MEDIUM, Goal.HIGH):
        obs = build_observation(
            "rich", score=50, previous_score=50, levels=levels, goal=goal, bands=BANDS
        )
        actions.append(calm.act(obs))
    assert actions == [KEEP, UP]


def test_personalisation_fine_tunes_the_q_policy_inside() -> None:
    """personalize unwraps the rule: the network inside must be a DQN (here it is not)."""
    from regard.behavior.modulation.personalize import personalize
    from regard.behavior.modulation.training import TrainConfig
    from tests.behavior.modulation.doubles import ScriptedParticipant

    calm = CalmPolicy(FixedQ())  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match="only a DQN policy can be fine-tuned, not FixedQ"):
        personalize(calm, ScriptedParticipant(), TrainConfig())


class TwoQ(FixedQ):
    """Q 1.0 for ``best``, 0.5 for ``second``, 0 elsewhere."""

    def __init__(self, best: int, second: int) -> None:
        super().__init__(best=best, gap=1.0)
        self.second = second

    def q_values(self, observation: object) -> npt.NDArray[np.float64]:
        q = super().q_values(observation)
        q[self.second] = 0.5
        return q


MIXED = delta_to_action((-1, 1, 1, 1))
"""Head down, the rest up: away from both extremes."""
ALL_UP = delta_to_action((1, 1, 1, 1))
ALL_DOWN = delta_to_action((-1, -1, -1, -1))


def test_towards_the_extreme_takes_the_best_action_that_lowers_nothing_on_high() -> None:
    """Q: MIXED 1.0, UP 0.5, the rest 0. High (67-100), score 20: the plain rule takes MIXED;
    towards the extreme UP, the best of the actions with no -1. Low (0-33), score 80: MIXED
    and UP both raise a level; the best allowed action is worth 0, no more than keep: keep."""
    plain = CalmPolicy(TwoQ(MIXED, ALL_UP), rule())  # type: ignore[arg-type]
    towards = CalmPolicy(TwoQ(MIXED, ALL_UP), rule(towards_extreme=True))  # type: ignore[arg-type]
    assert run(plain, [20, 20], goal=Goal.HIGH) == [MIXED, MIXED]
    assert run(towards, [20, 20], goal=Goal.HIGH) == [ALL_UP, ALL_UP]
    assert run(towards, [80, 80], goal=Goal.LOW) == [KEEP, KEEP]


def test_towards_the_extreme_on_low_and_not_at_medium() -> None:
    """Q: MIXED 1.0, ALL_DOWN 0.5. Low, score 80: ALL_DOWN (MIXED raises three levels).
    Medium, score 20: no effect, MIXED."""
    towards = CalmPolicy(TwoQ(MIXED, ALL_DOWN), rule(towards_extreme=True))  # type: ignore[arg-type]
    assert run(towards, [80, 80], goal=Goal.LOW) == [ALL_DOWN, ALL_DOWN]
    assert run(towards, [20], goal=Goal.MEDIUM) == [MIXED]


def test_towards_the_extreme_keeps_when_the_best_allowed_action_is_no_better_than_keep() -> None:
    """Q: MIXED 1.0, the rest 0 (keep included): on high nothing allowed beats keep, so keep."""
    towards = CalmPolicy(FixedQ(best=MIXED), rule(towards_extreme=True))  # type: ignore[arg-type]
    assert run(towards, [20], goal=Goal.HIGH) == [KEEP]
