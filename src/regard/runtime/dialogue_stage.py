"""002's HRI model in the running system: comfort, intention and the dialogue, frame by frame.

:class:`DialogueModel` is the per-frame computation (002 §3.3, §4.4): after the engagement HMM,
:class:`~regard.engagement.comfort.ComfortMonitor` turns each person's engagement into comfort
stages and the index E; :class:`~regard.engagement.intention.IntentionDetector` decodes the
intention of Table 3; :func:`~regard.dialogue.inputs_from_engagement` joins them with what each
person said (naturalness N*, one shared VADER :class:`~regard.engagement.sentiment.SpeechAnalyzer`)
and the distance measured by 001's attention engine; and
:class:`~regard.dialogue.DialogueManager` decides what to say. It is a plain object over
recorded-able inputs, so :mod:`regard.runtime.replay` runs the very same code.

:class:`DialogueStage` runs the model on every camera frame, pairing each ``/observations``
frame with the ``/engagement`` and ``/attention`` snapshots of the same frame time, and
publishes ``/comfort``, ``/intention``, ``/dialogue`` (each :class:`~regard.dialogue.Utterance`)
and ``/dialogue/state`` (each :class:`~regard.dialogue.Transition`). It does not talk to the
robot: the robot stage takes the utterances through :class:`regard.runtime.voice.VoiceArbiter`.

Speech in: given a :class:`~regard.dialogue.speech.SpeechRecognizer` (typed text, a WAV, the
microphone through Vosk), the stage polls it at each frame. Each utterance heard is attributed to
its speaker (the recogniser's, else the interlocutor, else the most engaged person: flagged as a
guess, :mod:`regard.dialogue.speech.attribution`), published on ``/speech/heard`` (and each
change of voice activity on ``/speech/activity``, so a replay feeds both back) and put into
that person's observation of the frame, so it takes the simulator's path: VADER sentiment (002
eq. (10)) into the intention model and the naturalness index into the dialogue. While the recogniser
hears a voice everyone in view counts as speaking (one microphone cannot tell who), so the manager
never starts a line over a person.

Guiding: while the robot leads its interlocutor somewhere (``/guiding``,
:mod:`regard.runtime.guiding_stage`), the conversation is held open
(:meth:`regard.dialogue.DialogueManager.hold`): no goodbye when they glance away on the walk,
no wrap-up; the guide checks that they follow. The guide's lines (``/guiding/line``) count as
the robot's speech (:meth:`~regard.dialogue.DialogueManager.robot_said`), so the dialogue's next
line waits for their end.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from regard.attention.engine import PersonAttention
from regard.dialogue import (
    DialogueConfig,
    DialogueManager,
    Transition,
    Utterance,
    inputs_from_engagement,
)
from regard.dialogue.speech.attribution import attribute, merge_heard, speaking_people
from regard.dialogue.speech.base import HeardUtterance, SpeechRecognizer
from regard.engagement.comfort import ComfortMonitor, ComfortReading
from regard.engagement.detection import PersonEngagement
from regard.engagement.intention import IntentionDetector
from regard.engagement.sentiment import SpeechAnalyzer
from regard.runtime.bus import Bus
from regard.runtime.messages import (
    AttentionSnapshot,
    ComfortSnapshot,
    EngagementSnapshot,
    IntentionSnapshot,
    ObservationFrame,
    PersonComfort,
)

__all__ = [
    "DIALOGUE_STREAM",
    "LINE_KINDS",
    "DialogueModel",
    "DialogueStage",
    "DialogueStep",
    "VoiceActivity",
    "guiding_hold",
    "heard_from_json",
    "line_kind",
]

logger = logging.getLogger(__name__)

DIALOGUE_STREAM = 3
"""A session's dialogue generator is ``default_rng([seed, DIALOGUE_STREAM])`` (1 is the
attention engine's stream, 2 the animation's), so the same seed gives the same conversation, in
the session and in its replay."""

LINE_KINDS: dict[str, str] = {
    "greeting": "greeted",
    "greeting_gentle": "greeted",
    "greeting_addressing": "greeted",
    "greeting_reflection": "greeted",
    "welcome_back": "welcomed back",
    "wrap_up": "wrapped up",
    "goodbye": "farewelled",
    "apology": "apologised to",
    "go_on": "offered more",
}
"""The robot's own prompts (:data:`regard.dialogue.domain.PROMPTS`) -> what they did to the
person, for the demo's table and the report's timeline; any other intent is ``answered``
(but ``guiding``, a guided trip's lines, :mod:`regard.runtime.guiding_stage`)."""


def line_kind(intent: str) -> str:
    """What a dialogue line did: ``greeted``, ``answered``, ``farewelled``...

    A domain intent named like a prompt (``greeting``, ``goodbye``) means the same (the
    dialogue shares the names where they do), so it counts as that prompt.

    Examples
    --------
    >>> line_kind("greeting_gentle"), line_kind("product_location"), line_kind("goodbye")
    ('greeted', 'answered', 'farewelled')
    >>> line_kind("guiding")  # a guided trip's lines (regard.runtime.guiding_stage)
    'guided'
    """
    if intent == "guiding":
        return "guided"
    return LINE_KINDS.get(intent, "answered")


GUIDED_STATES = frozenset({"started", "leading", "waiting"})
"""``/guiding`` states during which the robot leads its interlocutor (the conversation is held,
:meth:`regard.dialogue.DialogueManager.hold`)."""
TRIP_ENDS = frozenset({"arrived", "gave_up", "failed", "stopped"})
"""``/guiding`` states that end a trip (the hold is released)."""


def guiding_hold(manager: DialogueManager, state: str, person_id: str, t: float) -> None:
    """Tell ``manager`` about a guided trip's ``state`` at ``t`` (s), a ``/guiding`` event
    (:mod:`regard.runtime.guiding_stage`); the replay calls it with the recorded events."""
    if state in GUIDED_STATES:
        manager.hold(person_id, t)
    elif state in TRIP_ENDS:
        manager.hold(None, t)


@dataclass(frozen=True, slots=True)
class VoiceActivity:
    """The recogniser's voice activity changed at ``t`` (s): ``/speech/activity``."""

    t: float
    active: bool


def heard_from_json(data: Mapping[str, object]) -> HeardUtterance:
    """A recorded ``/speech/heard`` message as the recogniser gave it: an attributed speaker
    (``speaker_guess``) is cleared, so that a replay attributes it again the same way."""
    guess = bool(data.get("speaker_guess", False))
    speaker = data.get("speaker_id")
    return HeardUtterance(
        str(data["text"]),
        float(data["start_s"]),  # type: ignore[arg-type]
        float(data["end_s"]),  # type: ignore[arg-type]
        float(data.get("confidence", 1.0)),  # type: ignore[arg-type]
        None if guess or speaker is None else str(speaker),
    )


@dataclass(frozen=True, slots=True)
class DialogueStep:
    """What one frame gave: the messages to publish."""

    comfort: ComfortSnapshot
    intention: IntentionSnapshot
    utterances: tuple[Utterance, ...]
    transitions: tuple[Transition, ...]
    heard: tuple[HeardUtterance, ...] = ()
    """The utterances heard this frame, with their (attributed) speakers."""


class DialogueModel:
    """Comfort, intention and dialogue of one session, advanced one frame at a time.

    Parameters
    ----------
    config
        The dialogue's configuration (its domain included).
    rng
        The dialogue's randomness (which variant of a prompt); seeded by the session.
    """

    def __init__(self, config: DialogueConfig | None, rng: np.random.Generator) -> None:
        self.config = config if config is not None else DialogueConfig()
        self.analyzer = SpeechAnalyzer()
        self.comfort = ComfortMonitor()
        self.intention = IntentionDetector(analyzer=self.analyzer)
        self.manager = DialogueManager(self.config, rng=rng)
        self._last: Transition | None = None
        self.unattributed = 0
        """Heard utterances dropped because nobody in view could have said them."""

    def step(
        self,
        frame: ObservationFrame,
        engagement: Sequence[PersonEngagement],
        attention: Sequence[PersonAttention] = (),
        *,
        heard: Sequence[HeardUtterance] = (),
        voice_active: bool = False,
    ) -> DialogueStep:
        """Advance every model to ``frame.t`` (s) with this frame's engagement and attention.

        ``heard`` are the utterances a recogniser finished since the last frame and
        ``voice_active`` its voice activity now (module docstring, speech in); the heard
        utterances, attributed, are in :attr:`DialogueStep.heard`.
        """
        t = frame.t
        engaged = {p.person_id: p for p in engagement}
        observations = frame.observations
        attributed: tuple[HeardUtterance, ...] = ()
        speaking: frozenset[str] = frozenset()
        if heard or voice_active:
            scores = {p.person_id: p.p_engaged for p in engagement if p.visible}
            who = self.manager.interlocutor
            attributed = tuple(attribute(u, interlocutor=who, engagement=scores) for u in heard)
            observations, unheard = merge_heard(observations, attributed)
            self.unattributed += len(unheard)
            speaking = speaking_people(voice_active, interlocutor=who, engagement=scores)
        readings = self.comfort.update(engaged, t)
        intentions = self.intention.update(observations, engaged, t)
        distances = {p.person_id: p.distance_m for p in attention}
        people = inputs_from_engagement(
            readings,
            intentions,
            observations,
            analyzer=self.analyzer,
            distances_m=distances,
            speaking=speaking,
        )
        utterances = tuple(self.manager.update(t, people))
        return DialogueStep(
            comfort=_comfort_snapshot(t, readings),
            intention=IntentionSnapshot(t, tuple(intentions[p] for p in sorted(intentions))),
            utterances=utterances,
            transitions=self._new_transitions(),
            heard=attributed,
        )

    def _new_transitions(self) -> tuple[Transition, ...]:
        """The transitions since the previous step (the manager keeps a bounded history)."""
        history = self.manager.transitions
        new: list[Transition] = []
        for transition in reversed(history):
            if transition is self._last:
                break
            new.append(transition)
        if history:
            self._last = history[-1]
        return tuple(reversed(new))


def _comfort_snapshot(t: float, readings: Mapping[str, ComfortReading]) -> ComfortSnapshot:
    return ComfortSnapshot(t, tuple(PersonComfort(p, readings[p]) for p in sorted(readings)))


class DialogueStage:
    """:class:`DialogueModel` on every camera frame (``/comfort``, ``/intention``,
    ``/dialogue``, ``/dialogue/state``).

    Parameters
    ----------
    bus
        Reads ``/observations``, ``/engagement`` and ``/attention``.
    config
        The dialogue's configuration.
    rng
        The dialogue's randomness; seeded by the session.
    period_s
        Step period, s (the frame period: every frame is processed anyway).
    recognizer
        Speech in (typed text, a WAV, the microphone), polled at every frame time; ``None``:
        only the observations' own utterances (the simulator's).
    """

    name = "dialogue"

    def __init__(
        self,
        bus: Bus,
        config: DialogueConfig | None,
        rng: np.random.Generator,
        *,
        period_s: float,
        recognizer: SpeechRecognizer | None = None,
    ) -> None:
        self.bus = bus
        self.period_s = period_s
        self.recognizer = recognizer
        self._config = config
        self._rng = rng
        self._frames = bus.subscribe("/observations", maxlen=256)
        self._engagement = bus.subscribe("/engagement", maxlen=256)
        self._attention = bus.subscribe("/attention", maxlen=256)
        self._guiding = bus.subscribe("/guiding", maxlen=64)
        self._guide_lines = bus.subscribe("/guiding/line", maxlen=64)
        self.model = DialogueModel(config, rng)
        self.unpaired = 0
        """Frames skipped because their engagement snapshot was missing (a failed stage)."""
        self.recognizer_errors = 0
        """Polls of the recogniser that raised (counted, the frame goes on without speech)."""
        self._voice = False

    @property
    def manager(self) -> DialogueManager:
        """The dialogue manager (its state, interlocutor and history)."""
        return self.model.manager

    def reset(self) -> None:
        """Start afresh (the supervisor's restart): every conversation forgotten."""
        self.model = DialogueModel(self._config, self._rng)

    def close(self) -> None:
        """Release the recogniser's microphone or file (the session's end)."""
        if self.recognizer is not None:
            try:
                self.recognizer.close()
            except Exception:  # closing a dead device must not hide the session's outcome
                logger.warning("closing the speech recogniser failed", exc_info=True)

    def step(self, t: float) -> None:
        """Process each frame that arrived, with its engagement and attention."""
        for envelope in self._guiding.drain():
            guiding_hold(self.manager, envelope.payload.state, envelope.payload.person_id,
                         envelope.payload.t)  # fmt: skip
        for envelope in self._guide_lines.drain():
            self.manager.robot_said(envelope.payload.text, envelope.payload.t)
        engagement: dict[float, EngagementSnapshot] = {
            e.payload.t: e.payload for e in self._engagement.drain()
        }
        attention: dict[float, AttentionSnapshot] = {
            e.payload.t: e.payload for e in self._attention.drain()
        }
        for envelope in self._frames.drain():
            frame: ObservationFrame = envelope.payload
            snapshot = engagement.get(frame.t)
            if snapshot is None:
                self.unpaired += 1
                continue
            scores = attention.get(frame.t)
            heard: list[HeardUtterance] = []
            voice = False
            if self.recognizer is not None:
                try:
                    heard = self.recognizer.poll(frame.t)
                    voice = self.recognizer.voice_active(frame.t)
                except Exception:  # a failing microphone must not stop the conversation
                    self.recognizer_errors += 1
                    logger.warning("speech recogniser failed at t=%.2f", frame.t, exc_info=True)
            out = self.model.step(
                frame,
                snapshot.people,
                () if scores is None else scores.people,
                heard=heard,
                voice_active=voice,
            )
            for said in out.heard:
                self.bus.publish("/speech/heard", envelope.t, said)
            if voice != self._voice:
                self._voice = voice
                self.bus.publish("/speech/activity", envelope.t, VoiceActivity(frame.t, voice))
            self.bus.publish("/comfort", envelope.t, out.comfort)
            self.bus.publish("/intention", envelope.t, out.intention)
            for transition in out.transitions:
                self.bus.publish("/dialogue/state", envelope.t, transition)
            for utterance in out.utterances:
                self.bus.publish("/dialogue", envelope.t, utterance)
