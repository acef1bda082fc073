"""What a session did: :class:`SessionSummary` (the CLI's table and the report's headline) and
:class:`SummaryMonitor`, which accumulates its figures from the bus as the session runs."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from regard.behavior.modulation.goals import Goal, GoalBands
from regard.runtime.bus import Envelope

if TYPE_CHECKING:
    from regard.runtime.guiding_stage import GuidedRoute

__all__ = ["SessionSummary", "SummaryMonitor"]


@dataclass
class SessionSummary:
    """What a session did, for the CLI table and the report.

    Attributes
    ----------
    duration_s
        Session time run, s.
    wall_s
        Wall time it took, s.
    recording
        The recording written, if any.
    time_in_band
        Goal -> fraction of the modulated participant's DGEI scores inside that goal's band
        while it was in force.
    goal_time_s
        Goal -> session seconds it was in force.
    people
        Everyone seen (person ids): seated participants and people in the scene.
    states
        Selection state (001 §IV-B) -> session seconds spent in it (scene sources only).
    engaged
        The people 002's engagement HMM judged engaged at some time (scene sources only).
    utterances
        What the robot said, counted (robots that keep a list of ``utterances``).
    conversations
        Conversations 002's dialogue manager opened (IDLE -> OPENING; scene sources).
    dialogue
        Dialogue intent (``greeting``, ``goodbye``, an answered intent...) -> lines said.
    speech
        Outcome of the dialogue's lines at the robot (``said``, ``failed``, ``dropped``) ->
        count.
    messages
        Messages published per topic.
    ticks
        Steps run per stage.
    deadline_misses
        Robot ticks that started more than one period late (wall clock only).
    stalls
        (detected, resumed or None) session times of each source stall.
    failures
        Stage -> exceptions caught.
    dropped
        Bus messages dropped by full queues.
    interrupted
        Whether a signal or :meth:`Session.stop` ended the session early.
    disabled
        Stages disabled after failing repeatedly: the session did not run as configured.
    invalid_inputs
        Recorded input messages (``--source FILE.mcap``) skipped as malformed.
    routes
        Every guided trip (``regard.runtime.guiding_stage``): from, to, waypoints, length,
        duration, whether the person followed and how far they trailed.
    """

    duration_s: float = 0.0
    wall_s: float = 0.0
    recording: Path | None = None
    time_in_band: dict[str, float] = field(default_factory=dict)
    goal_time_s: dict[str, float] = field(default_factory=dict)
    people: list[str] = field(default_factory=list)
    states: dict[str, float] = field(default_factory=dict)
    engaged: list[str] = field(default_factory=list)
    utterances: int = 0
    conversations: int = 0
    dialogue: dict[str, int] = field(default_factory=dict)
    speech: dict[str, int] = field(default_factory=dict)
    messages: dict[str, int] = field(default_factory=dict)
    ticks: dict[str, int] = field(default_factory=dict)
    deadline_misses: int = 0
    stalls: list[tuple[float, float | None]] = field(default_factory=list)
    failures: dict[str, int] = field(default_factory=dict)
    dropped: int = 0
    interrupted: bool = False
    disabled: list[str] = field(default_factory=list)
    invalid_inputs: int = 0
    routes: list[GuidedRoute] = field(default_factory=list)


class SummaryMonitor:
    """Accumulates the summary's figures from the bus as the session runs."""

    def __init__(self, person_id: str, bands: GoalBands) -> None:
        self.person_id = person_id
        self.bands = bands
        self.goal: str | None = None
        self.goal_since = 0.0
        self.goal_time: dict[str, float] = {}
        self.in_band: dict[str, list[int]] = {}
        self.people: dict[str, None] = {}
        self.engaged: dict[str, None] = {}
        self.conversations = 0
        self.dialogue: dict[str, int] = {}
        self.speech: dict[str, int] = {}

    def __call__(self, envelope: Envelope) -> None:
        topic, payload = envelope.topic, envelope.payload
        if topic == "/gaze":
            self.people.setdefault(payload.person_id, None)
        elif topic == "/observations":
            for observation in payload.observations:
                self.people.setdefault(observation.person_id, None)
        elif topic == "/engagement":
            for person in payload.people:
                if person.engaged:
                    self.engaged.setdefault(person.person_id, None)
        elif topic == "/dgei" and payload.person_id == self.person_id and self.goal:
            counts = self.in_band.setdefault(self.goal, [0, 0])
            counts[0] += int(self.bands.contains(Goal[self.goal.upper()], payload.score))
            counts[1] += 1
        elif topic == "/speech":
            self.speech[payload.status] = self.speech.get(payload.status, 0) + 1
            if payload.status == "said":
                self.dialogue[payload.intent] = self.dialogue.get(payload.intent, 0) + 1
        elif topic == "/dialogue/state":
            self.conversations += payload.target.value == "opening"
        elif topic == "/goal":
            self.close(envelope.t)
            self.goal, self.goal_since = payload.goal, envelope.t

    def close(self, t: float) -> None:
        if self.goal is not None:
            self.goal_time[self.goal] = self.goal_time.get(self.goal, 0.0) + t - self.goal_since
            self.goal_since = t
