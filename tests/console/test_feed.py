"""The console's feed: sampled from the bus, never tapping it, bounded, JSON-safe."""

from __future__ import annotations

import json

from regard.console.feed import ConsoleFeed
from regard.runtime.bus import Bus
from regard.runtime.messages import HealthEvent, MarkEvent, ObservationFrame
from regard.types import BehaviorLevels, Emotion, PersonObservation


def test_a_feed_adds_no_tap_to_the_bus() -> None:
    bus = Bus()
    ConsoleFeed(bus)
    assert bus._taps == []


def test_points_are_new_messages_only() -> None:
    bus = Bus()
    feed = ConsoleFeed(bus)
    bus.publish("/levels", 3.0, BehaviorLevels(head=1, volume=4))
    first = feed.sample()
    assert first["points"]["/levels"] == {
        "t": 3.0,
        "head": 1,
        "navigation": 2,
        "gesture": 0,
        "volume": 4,
    }
    assert "/levels" not in feed.sample()["points"]  # nothing new
    bus.publish("/levels", 6.0, BehaviorLevels(head=2))
    assert feed.sample()["points"]["/levels"]["head"] == 2
    assert [p["t"] for p in feed.history()["series"]["/levels"]] == [3.0, 6.0]


def test_dgei_points_are_the_modulated_persons_only() -> None:
    bus = Bus()
    feed = ConsoleFeed(bus, person_id="p0")
    bus.publish("/dgei", 1.0, {"person_id": "p1", "score": 10.0, "components": {}})
    assert "/dgei" not in feed.sample()["points"]
    bus.publish("/dgei", 2.0, {"person_id": "p0", "score": 70.0, "components": {"ar": 0.5}})
    assert feed.sample()["points"]["/dgei"] == {
        "t": 2.0,
        "score": 70.0,
        "ar": 0.5,
        "h_norm": None,
        "c": None,
        "d": None,
    }


def test_events_are_listed_once_each_and_kept_for_late_pages() -> None:
    bus = Bus()
    feed = ConsoleFeed(bus)
    bus.publish("/runtime/health", 1.0, HealthEvent(1.0, "stall", "source"))
    bus.publish("/events/mark", 2.0, MarkEvent(2.0, "laughed", "console"))
    events = feed.sample()["events"]
    assert [(e["topic"], e["seq"]) for e in events] == [("/runtime/health", 1), ("/events/mark", 2)]
    assert events[1]["data"] == {"t": 2.0, "note": "laughed", "source": "console"}
    assert feed.sample()["events"] == []
    assert len(feed.history()["events"]) == 2


def test_history_is_bounded_by_its_window() -> None:
    bus = Bus()
    feed = ConsoleFeed(bus, history_s=10.0)
    for k in range(30):
        bus.publish("/levels", float(k), BehaviorLevels())
        feed.sample()
    times = [p["t"] for p in feed.history()["series"]["/levels"]]
    assert times[0] == 19.0 and times[-1] == 29.0


def test_updates_are_strict_json_even_with_nan() -> None:
    bus = Bus()
    feed = ConsoleFeed(bus, facts=lambda: {"t": 1.0, "odd": float("nan")})
    bus.publish("/dgei", 1.0, {"person_id": "p0", "score": float("inf"), "components": {}})
    update = feed.sample()
    json.dumps(update, allow_nan=False)
    assert update["facts"]["odd"] is None and update["points"]["/dgei"]["score"] is None


def test_naturalness_of_a_turn_from_what_was_said_and_the_face() -> None:
    """002 §3.3.2: a friendly sentence with a happy face gives N* > 0, an angry one < 0."""
    bus = Bus()
    feed = ConsoleFeed(bus)
    said = (
        PersonObservation(5.0, "t1", emotion=Emotion.HAPPY, utterance="thank you, that is great"),
        PersonObservation(5.0, "t2", emotion=Emotion.ANGRY, utterance="this is terrible, go away"),
    )
    bus.publish("/observations", 5.0, ObservationFrame(5.0, said))
    people = {p["id"]: p for p in feed.sample()["people"]}
    assert people["t1"]["naturalness"] > 0 > people["t2"]["naturalness"]


def test_recorded_json_payloads_give_the_same_view() -> None:
    bus = Bus()
    feed = ConsoleFeed(bus)
    bus.publish(
        "/observations",
        5.0,
        {
            "t": 5.0,
            "observations": [
                {"person_id": "t1", "emotion": "happy", "utterance": "thank you, that is great"}
            ],
        },
    )
    assert feed.sample()["people"][0]["naturalness"] > 0


def test_the_camera_image_is_one_frame_in_memory() -> None:
    feed = ConsoleFeed(Bus())
    assert feed.frame() is None and feed.sample()["camera"] is False
    feed.set_frame(b"\xff\xd8one", 1.0)
    feed.set_frame(b"\xff\xd8two", 2.0)
    assert feed.frame() == (2.0, b"\xff\xd8two") and feed.sample()["camera"] is True


def test_the_scene_is_the_same_from_the_slim_observations_and_the_full_ones() -> None:
    """The feed converts only the joints the scene view places people by; the view it shows is
    the one the full frame (as a recording holds it) gives."""
    from regard.console.feed import _observations_json
    from regard.console.view import scene_view
    from regard.runtime.encoding import to_json
    from regard.sim.scenes import build_scene

    scene = build_scene("crowd", 2)
    for _ in range(30):
        people = scene.step()
    frame = ObservationFrame(scene.t, tuple(people))
    assert len(frame.observations) >= 5
    slim = _observations_json(frame)
    assert scene_view(slim) == scene_view(to_json(frame))
    assert len(json.dumps(slim)) < len(json.dumps(to_json(frame))) / 3
    recorded = to_json(frame)
    assert _observations_json(recorded) == recorded  # a recording's frame is shown as it is


def test_idle_keeps_the_history_and_the_events_for_a_page_that_connects_later() -> None:
    bus = Bus()
    feed = ConsoleFeed(bus)
    bus.publish("/levels", 3.0, BehaviorLevels(head=1))
    bus.publish("/events/mark", 3.5, MarkEvent(3.5, "before the page", "console"))
    feed.idle()
    assert feed.samples == 0  # no update was built
    history = feed.history()
    assert [p["t"] for p in history["series"]["/levels"]] == [3.0]
    assert [e["topic"] for e in history["events"]] == ["/events/mark"]
    assert feed.sample()["events"] == []  # already in the history, not sent again


def test_the_history_is_joined_from_each_points_json_as_it_arrived() -> None:
    """The history a page gets first holds the points as they were sent, NaN as null, in
    order, with the events and facts around them; it is valid JSON however many points."""
    bus = Bus()
    feed = ConsoleFeed(bus, person_id="p0", info={"source": "test"})
    scores = [12.5, float("nan"), 80.0]
    for k, score in enumerate(scores):
        bus.publish("/dgei", float(k), {"person_id": "p0", "score": score, "components": {}})
        bus.publish("/levels", float(k), BehaviorLevels(head=k % 3))
        feed.sample()
    bus.publish("/events/mark", 3.0, MarkEvent(3.0, "a note", "console"))
    feed.sample()
    text = feed.history_text()
    history = json.loads(text)
    assert history["type"] == "history" and history["info"] == {"source": "test"}
    assert [p["score"] for p in history["series"]["/dgei"]] == [12.5, None, 80.0]
    assert [p["head"] for p in history["series"]["/levels"]] == [0, 1, 2]
    assert history["series"]["/action"] == [] and history["series"]["/engagement"] == []
    assert [e["topic"] for e in history["events"]] == ["/events/mark"]
    assert "NaN" not in text and feed.history() == history
