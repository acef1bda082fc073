"""Guiding in a running session: "where is X" answered, then the robot leads the way.

002 §4.4's shop robot answered where a product was and took the customer there. In a session,
:class:`GuidingStage` watches the dialogue's lines (``/dialogue``): when one answers a where-is
intent (:attr:`GuidingConfig.intents`, ``product_location`` and ``exhibit_introduction`` in the
shop domain) whose slot names a place of the robot's site map, it starts a trip there once that
answer has been said (``/speech``, then its words at the dialogue's speaking rate) with
:class:`regard.dialogue.guiding.Guide`, which drives the robot there (``navigate_to``: the
simulated base on the map, Pepper through ALNavigation) and checks on every camera frame that
the person follows: their engagement from 002's engagement HMM (``/engagement``) and their
distance from 001's attention engine (``/attention``). The guide's rules (not following for
``lost_after_s`` -> the robot stops and says it waits; ``give_up_after_s`` of waiting -> it
tells the way instead and stops guiding; on arrival it says so) are in
:class:`regard.dialogue.guiding.GuideConfig`.

Its lines go on ``/guiding/line`` (intent ``guiding``) to the robot stage, which says them
through the same one voice as the dialogue's (:class:`regard.runtime.voice.VoiceArbiter`), and
they are recorded with their timing like every line (``/speech``, ``/speech/voice``). Each change
of a trip's state is a :class:`GuidingEvent` on ``/guiding``; each trip that ends is a
:class:`GuidedRoute` on ``/guiding/route`` (from, to, waypoints, length driven, duration, whether
the person followed and how far they trailed), so the recording, the report and the replay show
it. After a trip the robot drives back to the map's home (``return_after_s`` later).

On a simulated scene (``sim:shop``) the stage also tells the scene whom it guides, and the
person follows the robot by the follow model of :mod:`regard.sim.following` (the scene source
reads ``/guiding``). One trip at a time: a where-is request during a trip is answered in words
only. While an operator has stopped the robot (``halt``) no trip starts and the one under way
ends (``stopped``).

If the guided person's track is lost (a tracker's id switch), the closest engaged person within
``max_distance_m`` of the robot is taken as them (logged): a guess, as a camera cannot tell.
"""

from __future__ import annotations

import itertools
import logging
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

from regard.dialogue.domain import Domain
from regard.dialogue.guiding import Guide, GuideConfig, GuideState
from regard.dialogue.manager import Utterance
from regard.errors import ConfigError
from regard.robots.navigation import HOME, Route
from regard.runtime.bus import Bus
from regard.runtime.messages import AttentionSnapshot, EngagementSnapshot

__all__ = [
    "GUIDING_INTENT",
    "GuidedRoute",
    "GuidingConfig",
    "GuidingEvent",
    "GuidingStage",
    "route_from_json",
    "scene_pose",
]

logger = logging.getLogger(__name__)

GUIDING_INTENT = "guiding"
"""The intent of the guide's lines on ``/guiding/line`` and ``/speech``."""

Point = tuple[float, float]


@dataclass(frozen=True, slots=True)
class GuidingConfig:
    """When a session guides and how patiently (the lines and patience are the guide's)."""

    intents: tuple[str, ...] = ("product_location", "exhibit_introduction")
    """The dialogue intents whose answer leads to a trip (their slot names the place)."""
    guide: GuideConfig = field(default_factory=GuideConfig)
    """Lines and patience of each trip."""
    return_after_s: float = 6.0
    """The robot drives back home this long after a trip ends, s; >= 0 (``inf``: it stays)
    -- time for the arrival line and the person's thanks."""

    def __post_init__(self) -> None:
        if not self.return_after_s >= 0.0:
            raise ConfigError(f"GuidingConfig.return_after_s={self.return_after_s!r} must be >= 0")


@dataclass(frozen=True, slots=True)
class GuidingEvent:
    """A guided trip changed state (``/guiding``).

    Attributes
    ----------
    t
        Session time, s.
    person_id
        Whom the robot guides.
    location
        Where to.
    state
        ``started`` (a trip begins, the robot leading), ``waiting``, ``leading`` (again, the
        person back), ``arrived``, ``gave_up``, ``failed``, ``stopped`` (by an operator), then
        ``returning`` (driving home) and ``home``.
    message
        The route (on ``leading``) or why it failed.
    distance_m
        The person's distance to the robot then, m (``None``: not seen).
    """

    t: float
    person_id: str
    location: str
    state: str
    message: str = ""
    distance_m: float | None = None


@dataclass(frozen=True, slots=True)
class GuidedRoute:
    """One guided trip (``/guiding/route``), for the report.

    Attributes
    ----------
    person_id
        Whom the robot guided.
    origin, location
        Where from (``home`` or the previous place) and where to.
    start_t, end_t
        When it started and ended, s.
    duration_s
        ``end_t - start_t``, s.
    waypoints
        The path on the site map, m: the start, the corners driven, the end.
    length_m
        Distance driven, m.
    outcome
        ``arrived``, ``gave_up``, ``failed``, ``stopped`` (an operator stopped the robot) or
        ``unfinished`` (the session ended first).
    followed
        Whether the person followed to the end (arrived without giving up on them).
    waits
        Times the robot stopped to wait for them.
    lag_mean_m, lag_max_m
        Their mean and largest distance to the robot while it led, m (``None``: never seen).
    lost_s
        Time they were not following while the robot led (disengaged or too far), s.
    """

    person_id: str
    origin: str
    location: str
    start_t: float
    end_t: float
    duration_s: float
    waypoints: tuple[Point, ...]
    length_m: float
    outcome: str
    followed: bool
    waits: int
    lag_mean_m: float | None
    lag_max_m: float | None
    lost_s: float

    def describe(self) -> str:
        """``home -> batteries: 9.4 m in 31 s, followed (lag 1.6 m mean, 2.1 m max)``."""
        if self.lag_mean_m is None or self.lag_max_m is None:
            lag = "not seen"
        else:
            lag = f"lag {self.lag_mean_m:.1f} m mean, {self.lag_max_m:.1f} m max"
        how = "followed" if self.followed else f"not followed ({self.outcome})"
        waits = f", waited {self.waits}x" if self.waits else ""
        return (
            f"{self.origin} -> {self.location}: {self.length_m:.1f} m in {self.duration_s:.0f} s, "
            f"{how} ({lag}){waits}"
        )


def route_from_json(data: Mapping[str, Any]) -> GuidedRoute:
    """A recorded ``/guiding/route`` message."""
    values = dict(data)
    values["waypoints"] = tuple((float(x), float(y)) for x, y in data["waypoints"])
    return GuidedRoute(**values)


def _driven(route: Route, travelled_m: float) -> list[Point]:
    """The part of ``route`` driven after ``travelled_m`` along it: its passed corners and the
    point reached."""
    points = [route.waypoints[0]]
    covered = 0.0
    for a, b in itertools.pairwise(route.waypoints):
        leg = math.dist(a, b)
        if covered + leg > travelled_m + 1e-9:
            break
        covered += leg
        points.append(b)
    end, _ = route.point_at(travelled_m)
    if math.dist(points[-1], end) > 1e-6:
        points.append(end)
    return points


def scene_pose(robot: Any) -> tuple[float, float, float]:
    """The robot's base in a scene's frame (its rest frame: the site map's home at the origin,
    facing +x), from ``robot.navigation_status().pose`` and ``robot.navigation.site.home``;
    (0, 0, 0) for a robot without navigation."""
    status_of = getattr(robot, "navigation_status", None)
    site = getattr(getattr(robot, "navigation", None), "site", None)
    if not callable(status_of) or site is None:
        return (0.0, 0.0, 0.0)
    status = status_of()
    if status.state == "idle":
        return (0.0, 0.0, 0.0)
    x, y, heading = status.pose
    hx, hy = site.home
    return (float(x - hx), float(y - hy), float(heading))


class _Trip:
    """The bookkeeping of the trip under way."""

    def __init__(self, person_id: str, origin: str, location: str, t: float) -> None:
        self.person_id = person_id
        self.origin = origin
        self.location = location
        self.start_t = t
        self.path: list[Point] = []
        self.length_m = 0.0
        self.route: Route | None = None
        self.distances: list[float] = []
        self.lost_s = 0.0
        self.waits = 0
        self.last_t = t

    def plan(self, route: Route | None) -> None:
        """A (re)planned route from where the base stands."""
        self.route = route
        if route is not None and not self.path:
            self.path.append(route.waypoints[0])

    def close_leg(self, remaining_m: float) -> None:
        """The current route ends (stopped, arrived): add what was driven of it."""
        route = self.route
        if route is None:
            return
        travelled = max(0.0, route.length_m - remaining_m)
        driven = _driven(route, travelled)
        for point in driven[1:]:
            if math.dist(self.path[-1], point) > 1e-6:
                self.path.append(point)
        self.length_m += travelled
        self.route = None


class GuidingStage:
    """Starts a trip for each answered where-is request and runs it (module docstring).

    Parameters
    ----------
    bus
        Reads ``/dialogue``, ``/engagement`` and ``/attention``; publishes ``/guiding``,
        ``/guiding/line`` and ``/guiding/route``.
    robot
        Drives (``navigate_to``, ``navigation_status``).
    domain
        The dialogue's domain (the where-is intents' slots and the entries' fields).
    period_s
        Step period, s (the camera's frame period).
    config
        Which intents guide, the guide's lines and patience, the return home.
    is_halted
        Whether an operator has stopped the robot.
    words_per_s
        The speaking rate the dialogue assumes (``DialogueConfig.words_per_s``): a trip starts
        once the answer has been said, its words at this rate after the voice took it.
    """

    name = "guiding"

    def __init__(
        self,
        bus: Bus,
        robot: Any,
        domain: Domain,
        *,
        period_s: float,
        config: GuidingConfig | None = None,
        is_halted: Callable[[], bool] = lambda: False,
        words_per_s: float = 2.5,
    ) -> None:
        self.bus = bus
        self.robot = robot
        self.domain = domain
        self.period_s = period_s
        self.config = config if config is not None else GuidingConfig()
        self._is_halted = is_halted
        self._lines = bus.subscribe("/dialogue", maxlen=64)
        self._speech = bus.subscribe("/speech", maxlen=256)
        self.words_per_s = words_per_s
        self._pending: tuple[Utterance, str, dict[str, str]] | None = None
        self._start_at: float | None = None
        self._engagement = bus.subscribe("/engagement", maxlen=256)
        self._attention = bus.subscribe("/attention", maxlen=256)
        self.guide = Guide(robot, self.config.guide)
        self.routes: list[GuidedRoute] = []
        """Every trip that ended, oldest first."""
        self._trip: _Trip | None = None
        self._state: GuideState | None = None
        self._return_at: float | None = None
        self._returning = False
        self._place = HOME
        self._volume = 0.7
        self.reacquired = 0
        """Times the guided person's lost track was replaced by the closest engaged person."""

    def reset(self) -> None:
        """A restart after a failure: the trip under way is stopped (the base too) and
        recorded."""
        if self._trip is not None:
            t = self._trip.last_t
            self.guide.cancel(t)
            self._finish(t, "stopped")
        self._pending, self._start_at = None, None

    def close(self, t: float) -> None:
        """The session ends: a trip under way is recorded (outcome ``unfinished``)."""
        if self._trip is not None:
            self._finish(t, "unfinished")

    # -----------------------------------------------------------------------------------------

    def _place_of(self, utterance: Utterance) -> tuple[str, dict[str, str]] | None:
        """The catalogue entry an answer names and its fields, when it is a where-is answer
        for a place on the robot's map."""
        if utterance.intent not in self.config.intents:
            return None
        intent = self.domain.intents.get(utterance.intent)
        if intent is None or intent.slot is None or intent.slot not in utterance.slots:
            return None
        try:
            entry = self.domain.entry(intent.slot, utterance.slots[intent.slot])
        except KeyError:
            return None
        site = getattr(getattr(self.robot, "navigation", None), "site", None)
        if site is not None:
            try:
                site.place(entry.name)
            except ConfigError:
                logger.info("%s is not on the %s map: answered, not guided", entry.name, site.name)
                return None
        fields = entry.template_fields()
        fields.setdefault("location", "nearby")
        return entry.name, fields

    def _say(self, t: float, lines: list[str], person_id: str) -> None:
        for text in lines:
            self.bus.publish(
                "/guiding/line", t, Utterance(t, person_id, text, GUIDING_INTENT, self._volume)
            )

    def _event(
        self, t: float, state: str, distance: float | None = None, message: str = ""
    ) -> None:
        trip = self._trip
        person = trip.person_id if trip is not None else ""
        location = trip.location if trip is not None else HOME
        self.bus.publish("/guiding", t, GuidingEvent(t, person, location, state, message, distance))

    def _start(self, t: float, utterance: Utterance, location: str, fields: dict[str, str]) -> None:
        self._return_at, self._returning = None, False
        trip = _Trip(utterance.person_id, self._place, location, t)
        self._trip = trip
        self._volume = utterance.volume
        lines = self.guide.start(location, t, fields)
        self._state = self.guide.state
        if self.guide.state is GuideState.FAILED:
            self._event(t, "failed", message=self.guide.message)
            self._finish(t, "failed")
            return
        trip.plan(self._route())
        self._say(t, lines, trip.person_id)
        self._event(t, "started", message=self.guide.message)

    def _await_answer(self, t: float) -> None:
        """Start the pending trip once its answer has been said (``/speech``) and spoken."""
        records = [e.payload for e in self._speech.drain()]
        if self._pending is None:
            return
        answer = self._pending[0]
        for record in records:
            if self._start_at is None and (
                record.person_id == answer.person_id and record.text == answer.text
            ):
                words = max(1, len(answer.text.split()))
                spoken = words / self.words_per_s if record.status == "said" else 0.0
                self._start_at = record.t + spoken
        if self._start_at is not None and t >= self._start_at:
            utterance, location, fields = self._pending
            self._pending, self._start_at = None, None
            if not self._is_halted():
                self._start(t, utterance, location, fields)

    def _route(self) -> Route | None:
        status = self.robot.navigation_status()
        route = getattr(status, "route", None)
        return route if isinstance(route, Route) else None

    def _person(self, t: float) -> tuple[bool, float | None]:
        """Whether the guided person is engaged now (002's HMM) and their distance (001's
        engine), re-acquiring a lost track (module docstring)."""
        engagement: EngagementSnapshot | None = None
        for envelope in self._engagement.drain():
            engagement = envelope.payload
        attention: AttentionSnapshot | None = None
        for envelope in self._attention.drain():
            attention = envelope.payload
        trip = self._trip
        assert trip is not None
        if engagement is None:
            return False, None
        distances = {}
        if attention is not None:
            distances = {p.person_id: p.distance_m for p in attention.people if p.present}
        people = {p.person_id: p for p in engagement.people if p.visible}
        if trip.person_id not in people:
            limit = self.config.guide.max_distance_m
            nearby = sorted(
                (distances[p], p)
                for p, e in people.items()
                if e.engaged and p in distances and distances[p] <= limit
            )
            if not nearby:
                return False, None
            logger.info("guided person %s lost: taking %s (closest engaged)",
                        trip.person_id, nearby[0][1])  # fmt: skip
            trip.person_id = nearby[0][1]
            self.reacquired += 1
        person = people[trip.person_id]
        distance = distances.get(trip.person_id)
        if distance is not None and not math.isfinite(distance):
            distance = None
        return person.engaged, distance

    def step(self, t: float) -> None:
        """Take new where-is answers, advance the trip, drive home after it."""
        for envelope in self._lines.drain():
            utterance: Utterance = envelope.payload
            found = self._place_of(utterance)
            if found is None:
                continue
            if self._trip is not None or self._pending is not None or self._is_halted():
                logger.info("already guiding (or halted): %s answered in words", found[0])
                continue
            self._pending = (utterance, *found)
        self._await_answer(t)
        trip = self._trip
        if trip is None:
            self._engagement.drain()
            self._attention.drain()
            self._home(t)
            return
        if self._is_halted():
            self.guide.cancel(t)
            self._event(t, "stopped")
            self._finish(t, "stopped")
            return
        engaged, distance = self._person(t)
        before = self.guide.state
        remaining = self._remaining()  # before the guide stops the base
        lines = self.guide.update(t, engaged, distance)
        limit = self.config.guide.max_distance_m
        if before is GuideState.LEADING:
            if distance is not None:
                trip.distances.append(distance)
            if not (engaged and (distance is None or distance <= limit)):
                trip.lost_s += t - trip.last_t
        trip.last_t = t
        state = self.guide.state
        if state is not before and state is not None:
            if before is GuideState.LEADING:
                trip.close_leg(0.0 if state is GuideState.ARRIVED else remaining)
            if state is GuideState.WAITING:
                trip.waits += 1
            if state is GuideState.LEADING:
                trip.plan(self._route())
        self._say(t, lines, trip.person_id)
        if state is not before and state is not None:
            self._event(t, state.value, distance, self.guide.message)
            if not self.guide.active:
                self._finish(t, state.value)

    def _remaining(self) -> float:
        return float(getattr(self.robot.navigation_status(), "remaining_m", 0.0))

    def _finish(self, t: float, outcome: str) -> None:
        trip = self._trip
        if trip is None:
            return
        if trip.route is not None:
            trip.close_leg(self._remaining())
        distances = trip.distances
        route = GuidedRoute(
            person_id=trip.person_id,
            origin=trip.origin,
            location=trip.location,
            start_t=trip.start_t,
            end_t=t,
            duration_s=t - trip.start_t,
            waypoints=tuple(trip.path),
            length_m=trip.length_m,
            outcome=outcome,
            followed=outcome == "arrived",
            waits=trip.waits,
            lag_mean_m=sum(distances) / len(distances) if distances else None,
            lag_max_m=max(distances) if distances else None,
            lost_s=trip.lost_s,
        )
        self.routes.append(route)
        self.bus.publish("/guiding/route", t, route)
        logger.info("guided %s", route.describe())
        if trip.length_m > 0.0:
            arrived = outcome == "arrived"
            self._place = trip.location if arrived else f"on the way to {trip.location}"
        self._trip = None
        self._return_at = t + self.config.return_after_s

    def _home(self, t: float) -> None:
        """Drive back home after a trip, once ``return_after_s`` has passed."""
        if self._returning:
            status = self.robot.navigation_status()
            if status.state in ("arrived", "failed", "stopped"):
                self._returning = False
                if status.state == "arrived":
                    self._place = HOME
                self._event(t, "home" if status.state == "arrived" else status.state)
            return
        if self._return_at is None or t < self._return_at or self._place == HOME:
            return
        if self._is_halted():
            return
        self._return_at = None
        result = self.robot.navigate_to(HOME)
        if result.ok:
            self._returning = True
            self._place = "on the way home"
            self._event(t, "returning", message=result.message)
        else:
            logger.warning("cannot drive home: %s", result.message)
