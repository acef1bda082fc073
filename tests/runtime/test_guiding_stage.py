"""Guiding inside a session: a where-is answer becomes a trip on the site map, the person's
following is checked on every frame, and the trip is recorded and reported."""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest

from regard.attention.result import PersonAttention
from regard.dialogue.domain import load_domain
from regard.dialogue.manager import Utterance
from regard.engagement.detection import EngagementState, PersonEngagement
from regard.robots.simulated import SimulatedRobot
from regard.runtime.bus import Bus
from regard.runtime.config import SessionConfig
from regard.runtime.guiding_stage import (
    GuidingConfig,
    GuidingStage,
    route_from_json,
    scene_pose,
)
from regard.runtime.messages import AttentionSnapshot, EngagementSnapshot
from regard.runtime.recorder import Recording, read_recording
from regard.runtime.replay import replay_recording
from regard.runtime.session import Session
from regard.runtime.summary import SessionSummary
from regard.runtime.voice import SpeechRecord
from regard.sim.following import FollowConfig
from regard.study.report import write_report
from regard.types import MotorFrame

SHOP = load_domain("shop")
HOME, BATTERIES = (1.5, 1.2), (10.6, 1.9)  # regard/data/maps/shop.toml
FPS = 15.0


def _engagement(t: float, engaged: bool, person: str = "p1") -> EngagementSnapshot:
    state = EngagementState.ENGAGED if engaged else EngagementState.DISENGAGED
    p = PersonEngagement(person, t, state, 0.9 if engaged else 0.1, 0.0, True, 6)
    return EngagementSnapshot(t, (p,))


def _attention(t: float, distance: float, person: str = "p1") -> AttentionSnapshot:
    a = PersonAttention(
        person, t, 0.0, 1.0, True, False, True, distance, (False, False), (False, False),
        (0.0, 0.0, 0.0),
    )  # fmt: skip
    return AttentionSnapshot(t, (a,))


ANSWER = Utterance(
    1.0, "p1", "You will find the batteries at the electronics stand beside the tills.",
    "product_location", 0.7, {"product": "batteries"},
)  # fmt: skip


def _drive(
    bus: Bus, stage: GuidingStage, robot: SimulatedRobot, t0: float, t1: float, engaged: bool,
    distance: float,
) -> float:  # fmt: skip
    """Frames from ``t0`` to ``t1``: the robot's clock, the person's engagement and distance."""
    k = 0
    t = t0
    while t < t1:
        t = t0 + k / FPS
        robot.apply_motor_frame(MotorFrame(t, {}))
        bus.publish("/engagement", t, _engagement(t, engaged))
        bus.publish("/attention", t, _attention(t, distance))
        stage.step(t)
        k += 1
    return t


def _stage() -> tuple[Bus, GuidingStage, SimulatedRobot]:
    bus = Bus()
    robot = SimulatedRobot()
    robot.connect()
    stage = GuidingStage(bus, robot, SHOP, period_s=1 / FPS, config=GuidingConfig())
    return bus, stage, robot


def test_an_answered_where_is_starts_a_trip_once_the_answer_is_said() -> None:
    """The trip waits for the answer: said at 1.2 s, 12 words at 2.5 words/s, so the robot sets
    off at 1.2 + 4.8 = 6.0 s; the person follows 1.5 m behind all the way."""
    bus, stage, robot = _stage()
    lines = bus.subscribe("/guiding/line")
    events = bus.subscribe("/guiding")
    bus.publish("/dialogue", 1.0, ANSWER)
    _drive(bus, stage, robot, 0.0, 1.2, True, 1.5)
    assert robot.navigation_status().state == "idle"  # the answer is not said yet
    said = SpeechRecord(1.2, "p1", ANSWER.intent, ANSWER.text, 0.7, "said", 0.2)
    bus.publish("/speech", 1.2, said)
    _drive(bus, stage, robot, 1.2, 5.9, True, 1.5)
    assert robot.navigation_status().state == "idle"
    _drive(bus, stage, robot, 5.9, 40.0, True, 1.5)
    started = [e.payload for e in events.drain()]
    assert [e.state for e in started][:2] == ["started", "arrived"]
    assert started[0].t == pytest.approx(6.0, abs=1 / FPS)
    texts = [e.payload.text for e in lines.drain()]
    assert texts[0] == "Follow me, I will show you the batteries."
    assert texts[-1] == "Here we are: the batteries."
    (route,) = stage.routes
    length = math.dist(HOME, BATTERIES)  # a straight line: nothing in the way
    assert route.waypoints == (HOME, BATTERIES)
    assert route.length_m == pytest.approx(length)
    # 0.35 m/s (SimNavigator), arrival seen on the first frame after it
    assert route.duration_s == pytest.approx(length / 0.35, abs=1.5 / FPS)
    assert route.followed and route.outcome == "arrived" and route.waits == 0
    assert route.lag_mean_m == pytest.approx(1.5) and route.lag_max_m == pytest.approx(1.5)
    assert route.lost_s == 0.0
    assert (route.origin, route.location, route.person_id) == ("home", "batteries", "p1")


def test_a_person_who_stops_following_makes_the_robot_wait_then_give_up() -> None:
    """Not engaged from 10 s on: 3 s later the robot stops and says it waits; 15 s of waiting
    later it tells the way and the trip ends, not followed; the robot drives home 6 s after."""
    bus, stage, robot = _stage()
    events = bus.subscribe("/guiding")
    lines = bus.subscribe("/guiding/line")
    bus.publish("/dialogue", 0.0, ANSWER)
    bus.publish("/speech", 0.0, SpeechRecord(0.0, "p1", "x", ANSWER.text, 0.7, "dropped", 2.0))
    t = _drive(bus, stage, robot, 0.0, 10.0, True, 1.5)
    t = _drive(bus, stage, robot, t, 40.0, False, 1.5)
    states = [(round(e.payload.t, 1), e.payload.state) for e in events.drain()]
    assert [s for _, s in states] == ["started", "waiting", "gave_up", "returning"]
    waiting_t = states[1][0]
    assert waiting_t == pytest.approx(10.0 + 3.0, abs=0.2)
    assert states[2][0] == pytest.approx(waiting_t + 15.0, abs=0.2)
    assert states[3][0] == pytest.approx(states[2][0] + 6.0, abs=0.2)
    texts = [e.payload.text for e in lines.drain()]
    assert "I will wait for you here." in texts
    assert texts[-1] == (
        "No problem: you will find the batteries at the electronics stand beside the tills."
    )
    (route,) = stage.routes
    assert route.outcome == "gave_up" and not route.followed and route.waits == 1
    # it drove 0.35 m/s from 0 s until it stopped at the wait
    assert route.length_m == pytest.approx(0.35 * waiting_t, abs=0.05)
    assert route.waypoints[-1] != BATTERIES
    assert route.lost_s == pytest.approx(3.0, abs=0.15)


def test_nothing_is_guided_for_an_answer_without_a_place() -> None:
    bus, stage, robot = _stage()
    time = Utterance(0.0, "p1", "It is 10:00.", "time", 0.7)
    unknown = Utterance(0.0, "p1", "Sorry.", "product_location", 0.7, {"product": "caviar"})
    for u in (time, unknown):
        bus.publish("/dialogue", 0.0, u)
        bus.publish("/speech", 0.0, SpeechRecord(0.0, "p1", u.intent, u.text, 0.7, "said", 0.0))
    _drive(bus, stage, robot, 0.0, 10.0, True, 1.5)
    assert robot.navigation_status().state == "idle" and stage.routes == []


def test_scene_pose_is_the_base_relative_to_home() -> None:
    robot = SimulatedRobot()
    robot.connect()
    assert scene_pose(robot) == (0.0, 0.0, 0.0)
    robot.navigate_to("batteries")
    robot.apply_motor_frame(MotorFrame(10.0, {}))
    x, y, heading = scene_pose(robot)
    assert math.hypot(x, y) == pytest.approx(3.5)  # 10 s at 0.35 m/s
    assert heading == pytest.approx(math.atan2(0.7, 9.1))


# --- a whole session ----------------------------------------------------------------------


@dataclass
class Run:
    summary: SessionSummary
    recording: Recording
    session: Session


def _shop(path: Path, follow: FollowConfig | None = None) -> Run:
    """sim:shop, seed 0: the customer help-0 asks for the batteries at about 19 s."""
    cfg = SessionConfig(source="sim:shop", policy="heuristic", duration_s=60.0, seed=0)
    session = Session(cfg, recording=path)
    if follow is not None:
        scene = next(s for s in session.stages if s.name == "scene")
        scene.scene.follow_config = follow  # type: ignore[attr-defined]
    summary = session.run()
    return Run(summary, read_recording(path), session)


@pytest.fixture(scope="module")
def followed(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Run]:
    yield _shop(tmp_path_factory.mktemp("guided") / "shop.mcap")


@pytest.mark.slow
def test_a_shop_customer_asks_and_follows_the_robot_there(followed: Run) -> None:
    (route,) = followed.summary.routes
    assert (route.origin, route.location, route.outcome) == ("home", "batteries", "arrived")
    assert route.followed and route.waits == 0
    assert route.waypoints == (HOME, BATTERIES)
    assert route.length_m == pytest.approx(math.dist(HOME, BATTERIES))
    assert route.duration_s == pytest.approx(route.length_m / 0.35, abs=1.5 / FPS)
    # they trailed within the guide's 3 m, about lag + side offset behind (regard.sim.following)
    assert route.lag_mean_m is not None and route.lag_max_m is not None
    assert 1.0 < route.lag_mean_m <= route.lag_max_m < 3.0
    # the robot went there, then home
    trips = followed.session.robot.navigation.trips  # type: ignore[attr-defined]
    assert [place for _, place, _ in trips] == ["batteries", "home"]


@pytest.mark.slow
def test_the_recording_holds_the_trip_and_the_lines_said(followed: Run) -> None:
    rec = followed.recording
    (recorded,) = [route_from_json(m.data) for m in rec.of("/guiding/route")]
    assert recorded == followed.summary.routes[0]
    states = [m.data["state"] for m in rec.of("/guiding")]
    assert states[:2] == ["started", "arrived"] and "returning" in states
    lines = [m.data["text"] for m in rec.of("/guiding/line")]
    said = {m.data["text"]: m.data["status"] for m in rec.of("/speech")}
    assert lines[0] == "Follow me, I will show you the batteries."
    assert all(said[text] == "said" for text in lines)  # the one voice said every one
    # the answer came first, then the trip
    answer = next(m for m in rec.of("/dialogue") if m.data["intent"] == "product_location")
    assert answer.data["slots"] == {"product": "batteries"}
    assert rec.of("/guiding")[0].t > answer.t


@pytest.mark.slow
def test_replay_still_reproduces_a_guided_session(followed: Run) -> None:
    result = replay_recording(followed.recording.path)
    assert result.equal, result.mismatches


@pytest.mark.slow
def test_the_report_shows_the_route(followed: Run, tmp_path: Path) -> None:
    page = write_report(followed.recording.path, tmp_path / "report.html").read_text()
    assert "<h2>Guiding (002)</h2>" in page
    assert "(1.5, 1.2) &rarr; (10.6, 1.9)" in page
    assert "<td>home</td><td>batteries</td>" in page


@pytest.mark.slow
def test_a_customer_who_gives_up_is_detected(tmp_path: Path) -> None:
    """Every follower gives up 3 s after setting off: the guide sees them stop following
    (002's HMM, their distance), waits, and gives up on them."""
    follow = FollowConfig(give_up_prob=1.0, give_up_after_s=(3.0, 3.0))
    run = _shop(tmp_path / "gave-up.mcap", follow)
    (route,) = run.summary.routes
    assert route.outcome == "gave_up" and not route.followed
    assert route.waits >= 1 and route.lost_s >= 3.0
    assert route.length_m < math.dist(HOME, BATTERIES)
    states = [m.data["state"] for m in run.recording.of("/guiding")]
    assert states[:3] == ["started", "waiting", "gave_up"]


@pytest.mark.slow
def test_pepper_guides_inside_a_session_through_alnavigation(tmp_path: Path) -> None:
    """sim:shop with a Pepper (stand-in NAOqi services on loopback): the customer greeted at
    about 15 s asks for the batteries (heard through a scripted recogniser); the trip's legs
    reach ALNavigation.navigateTo in FRAME_ROBOT, then the way home."""
    pytest.importorskip("qi")
    from regard.dialogue.speech.recognizers import ScriptedRecognizer
    from regard.robots.naoqi_standin import StandInNaoqi
    from regard.robots.pepper import PepperConfig, PepperRobot
    from regard.runtime.dialogue_stage import DialogueStage

    with StandInNaoqi() as naoqi:
        robot = PepperRobot(PepperConfig(url=naoqi.url))
        cfg = SessionConfig(source="sim:shop", policy="heuristic", duration_s=40.0, seed=0)
        session = Session(cfg, robot=robot, recording=tmp_path / "pepper.mcap")
        dialogue = next(s for s in session.stages if isinstance(s, DialogueStage))
        dialogue.recognizer = ScriptedRecognizer([(16.0, 17.0, "where are the batteries")])
        summary = session.run()
        assert not summary.failures
        (route,) = summary.routes
        assert (route.location, route.outcome) == ("batteries", "arrived")
        assert route.waypoints == (HOME, BATTERIES)
        legs = [c.args for c in naoqi.calls_to("ALNavigation", "navigateTo")]
        x, y = BATTERIES[0] - HOME[0], BATTERIES[1] - HOME[1]
        # facing +x at home: the one leg is the batteries in FRAME_ROBOT, turned to face them
        assert legs[0] == pytest.approx((x, y, math.atan2(y, x)))
        assert len(legs) == 2  # there, and (6 s after arriving) back home
        assert naoqi.calls_to("ALNavigation", "stopNavigateTo") == []
