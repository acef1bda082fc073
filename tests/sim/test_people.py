"""Synthetic people: skeleton geometry, walking, looking and reacting to the robot."""

from __future__ import annotations

import math

import numpy as np
import pytest

from regard.errors import ConfigError
from regard.sim.people import PersonScript, SyntheticPerson, Waypoint, skeleton_points
from regard.sim.robot import RobotView
from regard.types import JOINTS, Skeleton


def joint(points: np.ndarray, name: str) -> np.ndarray:
    return points[JOINTS.index(name)]


def test_standing_skeleton_by_hand() -> None:
    """A 1.70-m person at the origin facing +x: nose 10 cm ahead at 1.60 m, feet on the floor."""
    pts = skeleton_points((0.0, 0.0), 0.0, 1.70, 0.0, 0.0, None, None, 0.0)
    assert pts.shape == (len(JOINTS), 3)
    np.testing.assert_allclose(joint(pts, "nose"), (0.10, 0.0, 1.60))
    assert joint(pts, "left_shoulder")[1] > 0 > joint(pts, "right_shoulder")[1]  # y is left
    assert max(pts[:, 2]) < 1.70 and min(pts[:, 2]) >= 0.0
    Skeleton(pts)  # fits the shared type


def test_heading_rotates_and_position_translates() -> None:
    pts = skeleton_points((2.0, 1.0), math.pi / 2, 1.70, 0.0, 0.0, None, None, 0.0)
    # Facing +y: the nose is 10 cm further along +y.
    np.testing.assert_allclose(joint(pts, "nose"), (2.0, 1.10, 1.60), atol=1e-12)


def test_height_scales_uniformly() -> None:
    tall = skeleton_points((0.0, 0.0), 0.0, 1.87, 0.0, 0.0, None, None, 0.0)
    assert joint(tall, "neck")[2] == pytest.approx(1.45 * 1.87 / 1.70)


def test_head_yaw_turns_the_face_only() -> None:
    turned = skeleton_points((0.0, 0.0), 0.0, 1.70, math.pi / 2, 0.0, None, None, 0.0)
    straight = skeleton_points((0.0, 0.0), 0.0, 1.70, 0.0, 0.0, None, None, 0.0)
    assert joint(turned, "nose")[1] == pytest.approx(0.10)  # now pointing left
    np.testing.assert_allclose(joint(turned, "left_hip"), joint(straight, "left_hip"))


@pytest.mark.parametrize("action", [pytest.param("wave", id="wave"),
                                    pytest.param("raise_hand", id="raise-hand")])
def test_gestures_lift_the_right_hand_above_the_shoulder(action: str) -> None:
    pts = skeleton_points((0.0, 0.0), 0.0, 1.70, 0.0, 0.0, None, action, 0.3)
    assert joint(pts, "right_wrist")[2] > joint(pts, "right_shoulder")[2] + 0.2
    assert joint(pts, "left_wrist")[2] < joint(pts, "left_shoulder")[2]


def test_walking_swings_the_legs() -> None:
    a = skeleton_points((0.0, 0.0), 0.0, 1.70, 0.0, 0.0, math.pi / 2, None, 0.0)
    assert joint(a, "left_ankle")[0] > 0.2 > -0.2 > joint(a, "right_ankle")[0]


def walker(**kwargs: object) -> SyntheticPerson:
    script = PersonScript(
        key="w",
        enter_t=1.0,
        start=(3.0, 4.0),
        waypoints=(Waypoint(3.0, -4.0, speed_mps=1.0),),
        **kwargs,  # type: ignore[arg-type]
    )
    return SyntheticPerson(script, np.random.default_rng(0))


def test_a_walker_enters_walks_at_its_speed_and_leaves() -> None:
    p = walker(glance_rate_per_min=0.0)
    view = RobotView()
    assert p.step(0.5, 0.1, view) is None  # not yet entered
    first = p.step(1.0, 0.1, view)
    assert first is not None and first.position == (3.0, 4.0) and first.walking
    truth = None
    for k in range(1, 11):
        truth = p.step(1.0 + 0.1 * k, 0.1, view)
    assert truth is not None
    assert truth.position[1] == pytest.approx(3.0)  # 1 m/s for 1 s
    assert truth.heading == pytest.approx(-math.pi / 2)
    assert not truth.truth.engaged and truth.truth.intention == "unawareness"
    for k in range(11, 100):
        truth = p.step(1.0 + 0.1 * k, 0.1, view)
    assert truth is None and p.gone


def glances(p: SyntheticPerson, view: RobotView, seconds: float = 120.0) -> float:
    looked = 0
    n = 0
    t = 1.0
    while t < 1.0 + seconds:
        truth = p.step(t, 0.1, view)
        if truth is not None:
            looked += truth.looking_at_robot
            n += 1
        t += 0.1
    return looked / max(n, 1)


def test_a_loud_robot_draws_more_glances() -> None:
    def slow_walker() -> SyntheticPerson:
        script = PersonScript("w", 0.0, (3.0, 60.0), (Waypoint(3.0, -60.0, speed_mps=1.0),),
                              glance_rate_per_min=3.0)
        return SyntheticPerson(script, np.random.default_rng(1))

    quiet = glances(slow_walker(), RobotView(volume=0.0))
    loud = glances(slow_walker(), RobotView(volume=1.0))
    assert loud > 2 * quiet > 0


def test_a_moving_robot_draws_more_glances() -> None:
    def stander() -> SyntheticPerson:
        script = PersonScript("s", 0.0, (3.0, 1.0), (Waypoint(3.0, 1.0, dwell_s=200.0),),
                              glance_rate_per_min=3.0)
        return SyntheticPerson(script, np.random.default_rng(5))

    assert glances(stander(), RobotView(motion=1.0)) > 1.8 * glances(stander(), RobotView())


def test_being_looked_at_draws_a_look_back() -> None:
    def stander() -> SyntheticPerson:
        script = PersonScript("s", 0.0, (2.0, 0.0), (Waypoint(2.0, 0.0, dwell_s=200.0),),
                              glance_rate_per_min=2.0)
        return SyntheticPerson(script, np.random.default_rng(2))

    # The head of a 1.70-m person at 2 m: 0.42 m above the robot's head.
    at_person = RobotView(head_yaw=0.0, head_pitch=math.atan2(1.62 - 1.2, 2.0))
    away = RobotView(head_yaw=1.0)
    assert glances(stander(), at_person) > 2 * glances(stander(), away)


def test_looking_at_the_robot_holds_mutual_gaze_with_short_breaks() -> None:
    script = PersonScript("s", 0.0, (1.5, 0.0),
                          (Waypoint(1.5, 0.0, dwell_s=120.0, look="robot", engaged=True,
                                    intention="attention"),))
    p = SyntheticPerson(script, np.random.default_rng(3))
    share = glances(p, RobotView(), seconds=100.0)
    assert 0.6 < share < 0.95
    truth = p.step(101.0, 0.1, RobotView())
    assert truth is not None and truth.truth.engaged and truth.truth.intention == "attention"
    # Facing the robot: the body turned towards it (heading back towards -x).
    assert abs(abs(truth.heading) - math.pi) < 0.1


def test_a_customer_waits_for_the_robot_s_gaze_then_speaks() -> None:
    def customer() -> SyntheticPerson:
        script = PersonScript("c", 0.0, (1.5, 0.0), (
            Waypoint(1.5, 0.0, dwell_s=2.0, look="robot", wait_for_gaze_s=10.0,
                     gaze_needed_s=1.0, utterance="Can you help me?"),
        ))
        return SyntheticPerson(script, np.random.default_rng(4))

    def said(view: RobotView) -> list[tuple[float, str]]:
        p, out, t = customer(), [], 0.0
        while t < 20.0 and not p.gone:
            truth = p.step(t, 0.1, view)
            if truth is not None and truth.utterance:
                out.append((t, truth.utterance))
            t += 0.1
        return out

    looked_at = RobotView(head_pitch=math.atan2(1.62 - 1.2, 1.5))
    spoken = said(looked_at)
    assert [u for _, u in spoken] == ["Can you help me?"]
    assert spoken[0][0] == pytest.approx(1.0, abs=0.15)
    assert said(RobotView(head_yaw=1.2)) == []  # never noticed: gives up without a word


@pytest.mark.parametrize(
    ("factory", "message"),
    [
        pytest.param(lambda: Waypoint(0, 0, speed_mps=0.0), r"speed_mps=0.0 is outside",
                     id="speed"),
        pytest.param(lambda: Waypoint(0, 0, look="sky"), "Waypoint.look='sky' is not one of",
                     id="look"),
        pytest.param(lambda: Waypoint(0, 0, action="dance"), "Waypoint.action='dance'",
                     id="action"),
        pytest.param(lambda: Waypoint(float("inf"), 0), "Waypoint.x=inf must be finite",
                     id="infinite"),
        pytest.param(lambda: PersonScript("k", 0, (0, 0), ()), "needs at least one waypoint",
                     id="no-waypoints"),
        pytest.param(lambda: PersonScript("k", 0, (0, 0), (Waypoint(1, 1),), height_m=3.0),
                     r"height_m=3.0 is outside", id="height"),
    ],
)
def test_bad_scripts(factory: object, message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        factory()  # type: ignore[operator]
