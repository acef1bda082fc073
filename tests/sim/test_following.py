"""The follow model of a simulated person behind a guiding robot (regard.sim.following)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from regard.errors import ConfigError
from regard.sim.following import Follow, FollowConfig, FollowPhase, to_robot_frame
from regard.sim.people import PersonScript, SyntheticPerson, Waypoint
from regard.sim.robot import RobotView

FPS = 15.0
SPEED = 0.35  # the simulated base's guiding pace, m/s


def _person(x: float = 1.5, y: float = 0.0) -> SyntheticPerson:
    script = PersonScript("help-0", 0.0, (x, y), (Waypoint(x, y, dwell_s=100.0),))
    return SyntheticPerson(script, np.random.default_rng(0))


def _lead(person: SyntheticPerson, seconds: float, *, heading: float = 0.0) -> list[float]:
    """The robot drives along ``heading`` at 0.35 m/s from the origin; the distances each
    frame."""
    follow = person.follow
    assert follow is not None
    out = []
    for k in range(1, int(seconds * FPS) + 1):
        t = k / FPS
        d = SPEED * t
        pose = (d * math.cos(heading), d * math.sin(heading), heading)
        follow.travel_heading = heading
        truth = person.step(t, 1 / FPS, RobotView(pose=pose))
        if truth is None:
            break
        out.append(math.hypot(person.position[0] - pose[0], person.position[1] - pose[1]))
    return out


STEADY = FollowConfig(speed_mps=(1.0, 1.0), lag_m=(1.2, 1.2), reaction_s=(0.0, 0.0),
                      give_up_prob=0.0)  # fmt: skip


def test_a_follower_settles_behind_and_beside_the_robot() -> None:
    """At 0.35 m/s with gain 1.5/s the gap g to their target (1.2 m behind, 1 m aside) settles
    where a frame's step closes what the robot opened: g = 0.35 / 1.5 = 0.233 m before their
    step, g (1 - 1.5 / 15) = 0.21 m after it, so their distance to the robot after each frame
    settles at sqrt((1.2 + 0.21)^2 + 1^2) = 1.7286 m (hand-computed)."""
    person = _person(1.5, 0.5)  # stood in front of the robot, in its way, to its left
    person.follow = Follow(0.0, np.random.default_rng(1), STEADY)
    distances = _lead(person, 40.0)
    expected = math.hypot(1.2 + SPEED / 1.5 * (1 - 1.5 / FPS), 1.0)
    assert distances[-1] == pytest.approx(expected, abs=1e-3)
    assert person.position[1] > 0  # on the side they started from
    assert person.follow.phase is FollowPhase.FOLLOWING and person.follow.engaged


def test_the_same_seed_draws_the_same_follower() -> None:
    a = Follow(2.0, np.random.default_rng(7))
    b = Follow(2.0, np.random.default_rng(7))
    assert (a.speed_mps, a.lag_m, a.set_off_t, a.give_up_t) == (
        b.speed_mps, b.lag_m, b.set_off_t, b.give_up_t,
    )  # fmt: skip
    c = FollowConfig()
    assert c.speed_mps[0] <= a.speed_mps <= c.speed_mps[1]
    assert 2.0 + c.reaction_s[0] <= a.set_off_t <= 2.0 + c.reaction_s[1]


def test_a_follower_who_gives_up_stops_looks_away_and_leaves() -> None:
    config = FollowConfig(reaction_s=(0.0, 0.0), give_up_prob=1.0, give_up_after_s=(2.0, 2.0),
                          linger_s=(1.0, 1.0))  # fmt: skip
    person = _person()
    follow = Follow(0.0, np.random.default_rng(0), config)
    person.follow = follow
    assert follow.give_up_t == pytest.approx(2.0)
    _lead(person, 2.5)
    assert follow.phase is FollowPhase.GAVE_UP and not follow.engaged
    stood = person.position
    _lead_from(person, 2.5, 2.9)
    assert person.position == stood  # lingering 1 s after giving up at 2 s
    _lead_from(person, 2.9, 30.0)
    assert person.gone  # walked away out of the camera's range


def _lead_from(person: SyntheticPerson, t0: float, t1: float) -> None:
    for k in range(int(t0 * FPS) + 1, int(t1 * FPS) + 1):
        t = k / FPS
        truth = person.step(t, 1 / FPS, RobotView(pose=(SPEED * t, 0.0, 0.0)))
        if truth is None:
            return


def test_the_end_of_a_trip_makes_them_thank_and_leave() -> None:
    person = _person()
    follow = Follow(0.0, np.random.default_rng(0), STEADY)
    person.follow = follow
    _lead(person, 5.0)
    follow.end(5.0)
    assert follow.phase is FollowPhase.THANKING and follow.engaged
    _lead_from(person, 5.0, 60.0)
    assert person.gone


def test_robot_frame_of_a_person_ahead_of_a_turned_robot() -> None:
    """A robot at (1, 0) facing +y sees a person standing at (1, 2) straight ahead at 2 m; a
    point's robot-frame x is its scene y (x' = cos(h) dx + sin(h) dy, h = pi/2)."""
    person = _person(1.0, 2.0)
    truth = person.step(0.0, 0.0, RobotView())
    assert truth is not None
    seen = to_robot_frame(truth, (1.0, 0.0, math.pi / 2))
    assert seen.position == pytest.approx((2.0, 0.0))
    assert seen.skeleton[:, 0] == pytest.approx(truth.skeleton[:, 1])
    assert seen.heading == pytest.approx(truth.heading - math.pi / 2)


def test_robot_view_pose_moves_its_eyes_and_gaze() -> None:
    """A robot at (2, 1) facing +y with its head at (0, 0, 1.2): its eyes at (2, 1, 1.2), and
    looking straight ahead it looks at a point at (2, 3)."""
    view = RobotView(pose=(2.0, 1.0, math.pi / 2))
    assert view.eyes == pytest.approx((2.0, 1.0, 1.2))
    assert view.looks_at((2.0, 3.0, 1.2)) == pytest.approx(0.0, abs=1e-9)
    with pytest.raises(ConfigError, match="RobotView.pose"):
        RobotView(pose=(0.0, math.nan, 0.0))


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        pytest.param({"lag_m": (2.0, 1.0)}, "FollowConfig.lag_m", id="lag-order"),
        pytest.param({"give_up_prob": 1.5}, "give_up_prob=1.5 is outside", id="prob"),
        pytest.param({"speed_mps": (0.0, 1.0)}, "speed_mps", id="speed"),
        pytest.param({"gain_per_s": 0.0}, "gain_per_s", id="gain"),
    ],
)
def test_follow_config_errors(changes: dict[str, object], message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        FollowConfig(**changes)  # type: ignore[arg-type]
