"""002's HRI model as an explicit turn-taking state machine: whom to address, when, what, how loud.

002 §3.3 and §4.4: the robot watches each person's engagement comfort index; when a person
reaches the **point of engagement** it greets them and offers help; it answers their requests;
it closes the topic when **eye-contact anxiety** approaches (E toward -1: "the topic must be
closed in case of interaction fatigue"); it says goodbye on **disengagement** and welcomes the
person back on **re-engagement**; and it adapts to the user's feedback through the
**naturalness index** (negative: apologise and back off; positive: go on) and to the intention
state of Table 3 (Appealing/Empathy, "potentially needs help": a gentler offer).

One conversation at a time, in five states (:class:`DialogueState`, transitions in
:data:`TRANSITIONS`):

========== ====================================================== ===========================
state      meaning                                                leaves on
========== ====================================================== ===========================
IDLE       nobody addressed                                       a person past the point of
                                                                  engagement -> OPENING
OPENING    interlocutor chosen, greeting not yet said             greeting said -> CONVERSING;
                                                                  anxiety -> CLOSING;
                                                                  disengagement -> IDLE
CONVERSING greeted; answering requests                            anxiety -> CLOSING;
                                                                  disengagement -> PARTED
CLOSING    topic wrapped up; still answers a direct request       disengagement -> PARTED;
                                                                  wrap-up said and someone
                                                                  else waiting -> IDLE (and on
                                                                  to OPENING with them)
PARTED     disengaged; goodbye due; open for a re-engagement      re-engagement -> CONVERSING;
                                                                  ``rejoin_hold_s`` -> IDLE
========== ====================================================== ===========================

Rules that hold in every state:

- **Whom**: the interlocutor is the person whose point of engagement came first among those
  now in the period of engagement (ties by id); the robot never addresses anyone else until
  that conversation is over (no barging in). A request from someone else, or from anyone before
  their point of engagement, is held (``request_hold_s``) and answered right after the greeting
  if they become the interlocutor. Once the wrap-up is said, the topic is closed and the
  person released: someone else waiting gets the robot then. A person already past anxiety is
  not opened a conversation with, unless they asked something that is still held: then they get
  the greeting, the answer and the wrap-up.
- **When**: nothing is said before the point of engagement; at most one utterance per update;
  the goodbye waits ``goodbye_after_s`` and is dropped if the person comes back meanwhile;
  never while the interlocutor is speaking; and after each utterance the robot stays silent for
  its estimated duration (``words_per_s``) plus ``min_gap_s``. What cannot be said yet waits on
  an agenda, and what would come too late (an answer, a goodbye) expires.
- **What**: the domain's prompts and intent responses (:mod:`regard.dialogue.domain`), a variant
  drawn from the seeded generator (never the same variant twice in a row).
- **How loud**: ``volume``, softer for Appealing/Empathy and after negative feedback, louder with
  distance, within [``min_volume``, ``max_volume``].
- **Guiding** (:meth:`DialogueManager.hold`): while the robot leads its interlocutor to what
  they asked for, their disengagement, absence and anxiety do not close the conversation (the
  guide checks that they follow); when the trip ends with them gone, it parts then.
- **Feedback** (002 §3.3.2): a turn whose naturalness index is at or below
  ``negative_feedback`` is answered with an apology first, and the robot backs off for the rest
  of the conversation (softer, no follow-ups); one at or above ``positive_feedback`` gets a
  ``go_on`` follow-up after an answer whose intent allows it (not while closing the topic).

The robot's speaking time is an estimate from the word count: the manager cannot hear the
text-to-speech engine. :attr:`Utterance.intent` names the prompt or the answered intent; the two
share a name where they mean the same (``greeting``, ``goodbye``).

Inputs come per person as :class:`~regard.dialogue.inputs.DialogueInputs`; the manager never
reads a clock (``t`` is given) and never raises inside :meth:`DialogueManager.update`: a
non-finite or decreasing ``t`` is dropped and counted.
"""

from __future__ import annotations

import enum
import logging
import math
from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np

from regard.dialogue.config import DialogueConfig
from regard.dialogue.domain import FALLBACK, Domain, load_domain
from regard.dialogue.inputs import DialogueInputs
from regard.dialogue.intents import IntentMatch, IntentMatcher, PatternMatcher
from regard.dialogue.wording import Wording
from regard.engagement.comfort import ComfortEvent, ComfortStage
from regard.engagement.intention import IntentionState

__all__ = [
    "OPENING_PROMPTS",
    "TRANSITIONS",
    "DialogueManager",
    "DialogueState",
    "Transition",
    "Utterance",
]

logger = logging.getLogger(__name__)


class DialogueState(enum.Enum):
    """The states of one conversation (see the module docstring)."""

    IDLE = "idle"
    OPENING = "opening"
    CONVERSING = "conversing"
    CLOSING = "closing"
    PARTED = "parted"


_S = DialogueState
TRANSITIONS: Mapping[DialogueState, frozenset[DialogueState]] = MappingProxyType(
    {
        _S.IDLE: frozenset({_S.OPENING}),
        _S.OPENING: frozenset({_S.CONVERSING, _S.CLOSING, _S.IDLE}),
        _S.CONVERSING: frozenset({_S.CLOSING, _S.PARTED}),
        _S.CLOSING: frozenset({_S.PARTED, _S.IDLE}),
        _S.PARTED: frozenset({_S.CONVERSING, _S.IDLE}),
    }
)
"""The allowed transitions: state -> the states it may go to."""

OPENING_PROMPTS: Mapping[IntentionState, str] = MappingProxyType(
    {
        IntentionState.APPEALING: "greeting_gentle",
        IntentionState.EMPATHY: "greeting_gentle",
        IntentionState.ADDRESSING: "greeting_addressing",
        IntentionState.REFLECTION: "greeting_reflection",
    }
)
"""The greeting prompt for a person's intention (002 Table 3); others get ``greeting``.
Appealing and Empathy carry negative sentiment ("potentially needs help", Table 2): a gentle
offer; Addressing is already turned to the robot: invite them to speak; Reflection is thinking:
an offer that leaves them time."""

_GENTLE = frozenset({IntentionState.APPEALING, IntentionState.EMPATHY})
_GREETINGS = frozenset({"greeting", *OPENING_PROMPTS.values()})


@dataclass(frozen=True, slots=True)
class Utterance:
    """Something the robot says.

    Attributes
    ----------
    t
        When to say it, s (the update's time).
    person_id
        Whom it is addressed to.
    text
        The words (for ``Robot.say``).
    intent
        What it is: a prompt (``"greeting"``, ``"wrap_up"``, ``"goodbye"``, ...) or the intent it
        answers (``"product_location"``, ``"fallback"``, ...).
    volume
        Voice volume in [0, 1].
    slots
        The answered request's slots (``{"product": "batteries"}``), for what follows the
        answer (guiding there, :mod:`regard.dialogue.guiding`); empty for a prompt.
    """

    t: float
    person_id: str
    text: str
    intent: str
    volume: float
    slots: Mapping[str, str] = field(default_factory=lambda: MappingProxyType({}))


@dataclass(frozen=True, slots=True)
class Transition:
    """A change of :class:`DialogueState`, kept in :attr:`DialogueManager.transitions`."""

    t: float
    source: DialogueState
    target: DialogueState
    person_id: str | None
    reason: str


@dataclass(slots=True)
class _Say:
    """An agenda item: something to say when the robot may speak."""

    kind: str  # a prompt name, or "answer"
    person_id: str
    expires_t: float = math.inf
    not_before_t: float = -math.inf
    match: IntentMatch | None = None
    apology: bool = False
    go_on: bool = False


@dataclass(slots=True)
class _Person:
    inputs: DialogueInputs
    last_seen: float
    point_t: float | None = None
    greeted: bool = False
    backed_off: bool = False
    request: tuple[float, str, float | None] | None = None  # (t, text, naturalness)


@dataclass(slots=True)
class _Conversation:
    state: DialogueState = DialogueState.IDLE
    person_id: str | None = None
    parted_t: float = 0.0
    goodbye_said: bool = False
    wrapped_up: bool = False
    spoke: bool = False  # the robot said something in this conversation
    agenda: list[_Say] = field(default_factory=list)


class DialogueManager:
    """002's HRI model: decides whom to address, when to speak, what to say and how loud.

    Parameters
    ----------
    config
        Timing, feedback thresholds and volume.
    rng
        Draws the response variants (required: the same seed gives the same conversation).
    domain
        Intents, prompts and catalogues; loaded from ``config.domain`` when not given.
    matcher
        Turns requests into intents; a :class:`~regard.dialogue.intents.PatternMatcher` over
        ``domain`` when not given (plug in Dialogflow, Rasa or an LLM here).

    Examples
    --------
    >>> import numpy as np
    >>> from regard.engagement.comfort import ComfortTracker
    >>> tracker, manager = ComfortTracker(), DialogueManager(rng=np.random.default_rng(0))
    >>> said = []
    >>> for k in range(60):  # a person looks at the robot for 4 s at 15 fps
    ...     t = k / 15
    ...     said += manager.update(t, {"p1": DialogueInputs(tracker.update(True, t))})
    >>> [(round(u.t, 2), u.intent) for u in said]
    [(3.0, 'greeting')]
    """

    def __init__(
        self,
        config: DialogueConfig | None = None,
        *,
        rng: np.random.Generator,
        domain: Domain | None = None,
        matcher: IntentMatcher | None = None,
    ) -> None:
        self.config = config if config is not None else DialogueConfig()
        self.rng = rng
        self.domain = domain if domain is not None else load_domain(self.config.domain)
        self.matcher = matcher if matcher is not None else PatternMatcher(self.domain)
        self.wording = Wording(self.domain, rng, self.config.day_start_s)
        """Puts the lines into words (:mod:`regard.dialogue.wording`)."""
        self.reset()

    def reset(self) -> None:
        """Forget everyone and every conversation."""
        self._people: dict[str, _Person] = {}
        self._conversation = _Conversation()
        self._next_allowed_t = -math.inf
        self._last_t = -math.inf
        self.wording.reset()
        self.utterances: deque[Utterance] = deque(maxlen=self.config.history)
        """The latest utterances, oldest first."""
        self.transitions: deque[Transition] = deque(maxlen=self.config.history)
        """The latest state transitions, oldest first."""
        self.n_dropped = 0
        """Updates dropped for a non-finite or decreasing time."""
        self.n_matcher_errors = 0
        """Requests the intent matcher failed on (answered with the fallback)."""
        self._held: str | None = None

    @property
    def held(self) -> str | None:
        """The person the robot is guiding (:meth:`hold`), if any."""
        return self._held

    def hold(self, person_id: str | None, t: float) -> None:
        """The robot guides ``person_id`` from ``t`` (``None``: the trip ended).

        While it does, the conversation with them stays open: their disengagement, absence and
        eye-contact anxiety neither part nor wrap up (a guided walk is not a stare; the guide
        checks that they follow, :mod:`regard.dialogue.guiding`), and requests are answered.
        When the trip ends with them disengaged or out of view, the conversation parts then.
        """
        released = self._held
        self._held = person_id
        conv = self._conversation
        if person_id is not None and person_id == conv.person_id and released is None:
            # leading them to what they asked for is not the end of the topic
            conv.agenda = [s for s in conv.agenda if s.kind != "wrap_up"]
        if person_id is not None or released is None:
            return
        person = self._people.get(released)
        if conv.person_id != released or person is None:
            return
        gone = person.last_seen < self._last_t
        if gone or person.inputs.comfort.stage is ComfortStage.DISENGAGED:
            self._on_disengagement(t, "disengaged while guided")

    @property
    def state(self) -> DialogueState:
        """The conversation's state."""
        return self._conversation.state

    @property
    def interlocutor(self) -> str | None:
        """Whom the robot is talking with (``None`` when idle)."""
        return self._conversation.person_id

    def update(self, t: float, people: Mapping[str, DialogueInputs]) -> list[Utterance]:
        """Advance to time ``t`` (s, non-decreasing) and return what to say now (0 or 1 items).

        Call it every frame, also with nobody in view, so that holds and expiries advance.

        Parameters
        ----------
        t
            Time of the frame, s.
        people
            Every tracked person's inputs for this frame; a person missing here counts as
            disengaged.
        """
        if not math.isfinite(t) or t < self._last_t:
            self.n_dropped += 1
            return []
        self._last_t = t
        conv = self._conversation
        for person_id, inputs in people.items():
            self._observe(person_id, inputs, t)
        absent = conv.person_id is not None and conv.person_id not in people
        if absent and conv.person_id != self._held:  # a guided person is the guide's to find
            self._on_disengagement(t, "interlocutor out of view")
        for person_id in [p for p in self._people if p not in people]:
            if person_id != conv.person_id and t - self._people[person_id].last_seen > (
                self.config.forget_after_s
            ):
                del self._people[person_id]
        if (
            conv.state is DialogueState.PARTED
            and t - conv.parted_t >= self.config.rejoin_hold_s
            and not conv.agenda
        ):
            self._enter(t, DialogueState.IDLE, "no re-engagement")
            conv.person_id = None
        if (
            conv.state is DialogueState.CLOSING
            and conv.wrapped_up
            and not conv.agenda
            and self._waiting(t, people, exclude=conv.person_id)
        ):
            # The topic is closed and the person released (002 §3.3.1): the next one's turn.
            self._enter(t, DialogueState.IDLE, "released after the wrap-up")
            conv.person_id = None
        if conv.state is DialogueState.IDLE:
            self._choose_interlocutor(t, people)
        return self._speak(t)

    def robot_said(self, text: str, t: float) -> None:
        """The robot said ``text`` at ``t`` (s) for someone else than this manager (the guide,
        :mod:`regard.dialogue.guiding`): the next line waits for its estimated end, as after
        one of its own."""
        duration = len(text.split()) / self.config.words_per_s
        self._next_allowed_t = max(self._next_allowed_t, t + duration + self.config.min_gap_s)

    # --- per-person input ---------------------------------------------------------------------

    def _observe(self, person_id: str, inputs: DialogueInputs, t: float) -> None:
        person = self._people.get(person_id)
        if person is None:
            person = self._people[person_id] = _Person(inputs, t)
        person.inputs, person.last_seen = inputs, t
        reading = inputs.comfort
        is_interlocutor = person_id == self._conversation.person_id
        guided = person_id == self._held  # the guide watches them (hold)
        for event in reading.events:
            if event in (ComfortEvent.POINT_OF_ENGAGEMENT, ComfortEvent.REENGAGEMENT):
                person.point_t = t
            elif event is ComfortEvent.DISENGAGEMENT:
                person.point_t = None
            if is_interlocutor:
                if event is ComfortEvent.DISENGAGEMENT and not guided:
                    self._on_disengagement(t, "disengagement")
                elif event is ComfortEvent.REENGAGEMENT:
                    self._on_reengagement(t)
                elif event is ComfortEvent.EYE_CONTACT_ANXIETY and not guided:
                    self._wrap_up(t, "eye-contact anxiety")
        conv = self._conversation
        if (
            is_interlocutor
            and conv.state is DialogueState.PARTED
            and (reading.stage is not ComfortStage.DISENGAGED)
        ):
            # Engaged again (a new episode, past the re-engagement window): no goodbye now.
            conv.agenda = [s for s in conv.agenda if s.kind != "goodbye"]
        past_point = reading.stage in (ComfortStage.PERIOD, ComfortStage.ANXIETY)
        if person.point_t is None and past_point:
            person.point_t = t  # first seen already past the point of engagement
        if (
            is_interlocutor
            and not guided
            and past_point
            and reading.index <= self.config.wrap_up_index
        ):
            self._wrap_up(t, f"comfort index {reading.index:.3f}")
        text = inputs.utterance
        if text is None or not text.strip():
            return
        if is_interlocutor and conv.state in (
            DialogueState.OPENING,
            DialogueState.CONVERSING,
            DialogueState.CLOSING,
        ):
            self._queue_answer(person, person_id, text, inputs.naturalness, t)
        else:
            person.request = (t, text, inputs.naturalness)
            logger.debug("holding a request of %s at t=%.2f: %r", person_id, t, text)

    def _queue_answer(
        self, person: _Person, person_id: str, text: str, naturalness: float | None, t: float
    ) -> None:
        try:
            match = self.matcher.match(text)
        except Exception:  # a plugged-in matcher (a network service) must not stop the loop
            logger.warning(
                "intent matcher failed on %r; answering with the fallback", text, exc_info=True
            )
            self.n_matcher_errors += 1
            match = IntentMatch(FALLBACK, 0.0, text=text)
        negative = naturalness is not None and naturalness <= self.config.negative_feedback
        positive = naturalness is not None and naturalness >= self.config.positive_feedback
        if negative:
            person.backed_off = True
            # Negative feedback drops follow-ups already waiting.
            self._conversation.agenda = [s for s in self._conversation.agenda if not s.go_on]
        intent = self.domain.intents.get(match.intent)
        follow_up = intent is not None and intent.follow_up
        closing = self._conversation.state is DialogueState.CLOSING
        answer = _Say(
            "answer",
            person_id,
            expires_t=t + self.config.request_hold_s,
            match=match,
            apology=negative,
            go_on=positive and follow_up and not person.backed_off and not closing,
        )
        # The person asked: answer before closing the topic.
        agenda = self._conversation.agenda
        at = next((i for i, s in enumerate(agenda) if s.kind == "wrap_up"), len(agenda))
        agenda.insert(at, answer)

    # --- transitions --------------------------------------------------------------------------

    def _enter(self, t: float, target: DialogueState, reason: str) -> None:
        conv = self._conversation
        if target not in TRANSITIONS[conv.state]:
            raise RuntimeError(f"dialogue transition {conv.state.value} -> {target.value}")
        self.transitions.append(Transition(t, conv.state, target, conv.person_id, reason))
        logger.debug("dialogue %s -> %s (%s)", conv.state.value, target.value, reason)
        conv.state = target

    def _waiting(
        self, t: float, people: Mapping[str, DialogueInputs], exclude: str | None = None
    ) -> list[tuple[float, str]]:
        """(point of engagement time, id) of everyone in view the robot may open a talk with."""
        return [
            (p.point_t, person_id)
            for person_id, p in self._people.items()
            if person_id in people
            and person_id != exclude
            and p.point_t is not None
            and self._may_open(p, t)
        ]

    def _choose_interlocutor(self, t: float, people: Mapping[str, DialogueInputs]) -> None:
        waiting = self._waiting(t, people)
        if not waiting:
            return
        _, person_id = min(waiting)
        person = self._people[person_id]
        conv = self._conversation
        conv.person_id, conv.goodbye_said, conv.wrapped_up = person_id, False, False
        conv.spoke = False
        conv.agenda = []
        self._enter(t, DialogueState.OPENING, "point of engagement")
        if person.greeted:
            opening = "welcome_back"
        else:
            intention = person.inputs.intention
            opening = OPENING_PROMPTS.get(intention, "greeting") if intention else "greeting"
        conv.agenda.append(_Say(opening, person_id))
        if person.request is not None:
            asked_t, text, naturalness = person.request
            person.request = None
            if t - asked_t <= self.config.request_hold_s:
                self._queue_answer(person, person_id, text, naturalness, asked_t)

    def _may_open(self, person: _Person, t: float) -> bool:
        """In the period of engagement; or past anxiety with a request still waiting (someone
        who asked while the robot was busy is answered, then released at once)."""
        stage = person.inputs.comfort.stage
        if stage is ComfortStage.PERIOD:
            return True
        return (
            stage is ComfortStage.ANXIETY
            and person.request is not None
            and t - person.request[0] <= self.config.request_hold_s
        )

    def _wrap_up(self, t: float, reason: str) -> None:
        conv = self._conversation
        if conv.state is DialogueState.CONVERSING:
            conv.agenda = [s for s in conv.agenda if s.kind == "answer"]
            for item in conv.agenda:
                item.go_on = False
            conv.agenda.append(_Say("wrap_up", str(conv.person_id)))
            self._enter(t, DialogueState.CLOSING, reason)
        elif conv.state is DialogueState.OPENING:
            # Anxiety before the greeting could be said: too late to open a topic.
            conv.agenda = [s for s in conv.agenda if s.kind == "answer"]
            self._enter(t, DialogueState.CLOSING, reason)

    def _on_disengagement(self, t: float, reason: str) -> None:
        conv = self._conversation
        if conv.state is DialogueState.OPENING:
            conv.agenda = []
            self._enter(t, DialogueState.IDLE, reason)
            conv.person_id = None
        elif conv.state in (DialogueState.CONVERSING, DialogueState.CLOSING):
            conv.agenda = []
            person_id = str(conv.person_id)
            if conv.spoke and not conv.goodbye_said:
                not_before = t + self.config.goodbye_after_s
                conv.agenda.append(
                    _Say(
                        "goodbye",
                        person_id,
                        expires_t=not_before + self.config.rejoin_hold_s,
                        not_before_t=not_before,
                    )
                )
            conv.parted_t = t
            self._enter(t, DialogueState.PARTED, reason)

    def _on_reengagement(self, t: float) -> None:
        conv = self._conversation
        if conv.state is not DialogueState.PARTED:
            return
        conv.agenda = []
        person_id = str(conv.person_id)
        if conv.goodbye_said:  # reset when the welcome back is said, not before
            conv.agenda.append(_Say("welcome_back", person_id))
        self._enter(t, DialogueState.CONVERSING, "re-engagement")
        person = self._people[person_id]
        if person.request is not None:
            asked_t, text, naturalness = person.request
            person.request = None
            if t - asked_t <= self.config.request_hold_s:
                self._queue_answer(person, person_id, text, naturalness, asked_t)

    # --- speaking -----------------------------------------------------------------------------

    def _speak(self, t: float) -> list[Utterance]:
        conv = self._conversation
        conv.agenda = [s for s in conv.agenda if s.expires_t >= t]
        if not conv.agenda or t < self._next_allowed_t:
            return []
        item = conv.agenda[0]
        if t < item.not_before_t:
            return []
        person = self._people.get(item.person_id)
        if person is None:  # forgotten meanwhile: nobody to say it to
            conv.agenda.pop(0)
            return []
        if person.inputs.speaking and person.last_seen == t:  # (absent: not heard speaking)
            return []
        conv.agenda.pop(0)
        text, intent = self.wording.words(
            item.kind, item.match, t, apology=item.apology, go_on=item.go_on
        )
        slots = MappingProxyType(dict(item.match.slots) if item.match is not None else {})
        utterance = Utterance(t, item.person_id, text, intent, self._volume(person), slots)
        duration = len(text.split()) / self.config.words_per_s
        self._next_allowed_t = t + duration + self.config.min_gap_s
        self.utterances.append(utterance)
        conv.spoke = True
        if item.kind in _GREETINGS or item.kind == "welcome_back":
            person.greeted = True
            conv.goodbye_said = False
            if conv.state is DialogueState.OPENING:
                self._enter(t, DialogueState.CONVERSING, f"said {item.kind}")
        elif item.kind == "goodbye" or intent == "goodbye":
            conv.goodbye_said = True
        elif item.kind == "wrap_up":
            conv.wrapped_up = True
        elif item.kind == "answer":
            person.greeted = True  # talked with, even if the greeting was dropped
        return [utterance]

    def render(self, what: str | IntentMatch, t: float = 0.0) -> str:
        """The words of a prompt (``"greeting"``...) or of the answer to a match, drawn as in a
        conversation but outside the turn taking (a typed chat, a test)."""
        if isinstance(what, str):
            return self.wording.words(what, None, t)[0]
        return self.wording.words("answer", what, t)[0]

    def _volume(self, person: _Person) -> float:
        c = self.config
        volume = c.volume
        if person.inputs.intention in _GENTLE:
            volume *= c.gentle_volume_factor
        if person.backed_off:
            volume *= c.backoff_volume_factor
        distance = person.inputs.distance_m
        if distance is not None and math.isfinite(distance):
            volume += c.volume_per_m * (distance - c.reference_distance_m)
        return min(max(volume, c.min_volume), c.max_volume)
