"""Guiding a person to what they asked for, speaking on the way and checking they follow.

002 §4.4's shop robot answered "where is X" and led the way. :class:`Guide` does this with any
robot that can ``navigate_to(location)`` (the simulated robot on its site map, Pepper through
ALNavigation, :mod:`regard.robots.navigation`): it announces the trip, drives, and on each
:meth:`Guide.update` checks that the person follows, from their engagement while the robot moves
(002's engagement HMM, the comfort stage or any "is this person with me" signal) and, when
measured, their distance:

========= ========================================================= ======================
state     meaning                                                   leaves on
========= ========================================================= ======================
LEADING   driving, the person following                             arrival -> ARRIVED;
                                                                    lost ``lost_after_s``
                                                                    -> WAITING
WAITING   stopped, "I will wait for you"                            back -> LEADING;
                                                                    ``give_up_after_s`` ->
                                                                    GAVE_UP (directions)
ARRIVED   "here it is"                                              -
GAVE_UP   told the way instead                                      -
FAILED    no route (the robot's message), directions given          -
========= ========================================================= ======================

The guide never reads a clock (``t`` is given) and only talks through the lines it returns, which
the caller hands to the voice (the dialogue's one-voice rules apply to them as to any line).
"""

from __future__ import annotations

import enum
import logging
import math
from dataclasses import dataclass
from typing import Any, Protocol

from regard.errors import ConfigError
from regard.types import CommandResult

__all__ = ["Guide", "GuideConfig", "GuideState", "Navigable"]

logger = logging.getLogger(__name__)


class Navigable(Protocol):
    """A robot that drives to named places (:mod:`regard.robots.navigation`)."""

    def navigate_to(self, location: str) -> CommandResult:
        """Start driving to ``location``."""
        ...

    def navigation_status(self) -> Any:
        """An object with ``state`` (``moving``, ``arrived``, ``failed``...) and
        ``remaining_m``."""
        ...


class GuideState(enum.Enum):
    """The states of one guided trip (module docstring)."""

    LEADING = "leading"
    WAITING = "waiting"
    ARRIVED = "arrived"
    GAVE_UP = "gave_up"
    FAILED = "failed"


@dataclass(frozen=True, slots=True)
class GuideConfig:
    """Lines and patience of :class:`Guide` (002 gives none of them)."""

    lost_after_s: float = 3.0
    """The person counts as not following after this long disengaged or too far, s; >= 0.
    3 s: longer than a glance at a shelf, shorter than stopping to shop elsewhere."""
    max_distance_m: float = 3.0
    """Farther than this from the robot counts as not following, m; > 0 (Hall's social
    distance ends at 3.6 m)."""
    give_up_after_s: float = 15.0
    """After waiting this long the robot tells the way instead and stops guiding, s; >= 0."""
    start_line: str = "Follow me, I will show you the {name}."
    on_the_way_line: str = "This way, it is not far."
    wait_line: str = "I will wait for you here."
    resume_line: str = "There you are. This way."
    arrive_line: str = "Here we are: the {name}."
    give_up_line: str = "No problem: you will find the {name} {location}."
    on_the_way_after_s: float = 8.0
    """A reassuring line this long into a trip, s; >= 0 (``inf``: never)."""

    def __post_init__(self) -> None:
        for name in ("lost_after_s", "give_up_after_s", "on_the_way_after_s"):
            value = getattr(self, name)
            if not value >= 0.0:
                raise ConfigError(f"GuideConfig.{name}={value!r} must be >= 0 s")
        if not (math.isfinite(self.max_distance_m) and self.max_distance_m > 0):
            raise ConfigError(f"GuideConfig.max_distance_m={self.max_distance_m!r} must be > 0")


class Guide:
    """Leads one person to one place at a time (module docstring).

    Parameters
    ----------
    robot
        Drives to the places.
    config
        Lines and patience.
    """

    def __init__(self, robot: Navigable, config: GuideConfig | None = None) -> None:
        self.robot = robot
        self.config = config if config is not None else GuideConfig()
        self.state: GuideState | None = None
        """The trip's state; ``None`` before the first trip."""
        self.history: list[tuple[float, GuideState]] = []
        """(time, state entered) of every trip."""
        self._fields: dict[str, str] = {}
        self._location = ""
        self._since = 0.0
        self._lost_since: float | None = None
        self._reassured = False
        self.message = ""
        """The robot's message when a trip started (the route) or failed."""

    def _enter(self, state: GuideState, t: float) -> None:
        self.state = state
        self.history.append((t, state))
        self._since = t
        logger.debug("guide -> %s at %.2f s", state.value, t)

    @property
    def active(self) -> bool:
        """Whether a trip is under way (leading or waiting)."""
        return self.state in (GuideState.LEADING, GuideState.WAITING)

    def start(self, location: str, t: float, fields: dict[str, str] | None = None) -> list[str]:
        """Guide to ``location`` from ``t`` (s); ``fields`` fill the lines (``name``,
        ``location``: the catalogue entry's). Returns what to say now."""
        self._fields = {"name": location, "location": "nearby", **(fields or {})}
        self._location = location
        self._lost_since, self._reassured = None, False
        result = self.robot.navigate_to(location)
        self.message = result.message
        if not result.ok:
            logger.info("cannot guide to %s: %s", location, result.message)
            self._enter(GuideState.FAILED, t)
            return [self.config.give_up_line.format(**self._fields)]
        self._enter(GuideState.LEADING, t)
        return [self.config.start_line.format(**self._fields)]

    def update(self, t: float, engaged: bool, distance_m: float | None = None) -> list[str]:
        """Advance to ``t`` (s) with whether the person is engaged now and their distance (m,
        ``None`` when not measured); returns what to say now (0 or 1 lines)."""
        if not self.active:
            return []
        c = self.config
        following = engaged and (distance_m is None or distance_m <= c.max_distance_m)
        status = self.robot.navigation_status()
        if self.state is GuideState.LEADING:
            if status.state == "arrived":
                self._enter(GuideState.ARRIVED, t)
                return [c.arrive_line.format(**self._fields)]
            if status.state == "failed":
                self.message = str(getattr(status, "message", ""))
                self._enter(GuideState.FAILED, t)
                return [c.give_up_line.format(**self._fields)]
            if following:
                self._lost_since = None
            elif self._lost_since is None:
                self._lost_since = t
            if self._lost_since is not None and t - self._lost_since >= c.lost_after_s:
                stop = getattr(self.robot, "navigation", None)
                self._stop(stop, t)
                self._enter(GuideState.WAITING, t)
                return [c.wait_line]
            if not self._reassured and t - self._since >= c.on_the_way_after_s:
                self._reassured = True
                return [c.on_the_way_line]
            return []
        # WAITING
        if following:
            result = self.robot.navigate_to(self._location)
            self._lost_since = None
            if result.ok:
                self._enter(GuideState.LEADING, t)
                return [c.resume_line]
            self._enter(GuideState.FAILED, t)
            return [c.give_up_line.format(**self._fields)]
        if t - self._since >= c.give_up_after_s:
            self._enter(GuideState.GAVE_UP, t)
            return [c.give_up_line.format(**self._fields)]
        return []

    def cancel(self, t: float) -> None:
        """End the trip under way at ``t`` without a word (an operator stopped the robot): the
        base stops where it is; :attr:`state` becomes ``None``."""
        if self.active:
            self._stop(getattr(self.robot, "navigation", None), t)
            self.state = None

    @staticmethod
    def _stop(navigation: Any, t: float) -> None:
        """Stop the base where it is (``robot.navigation.stop(t)`` where the robot has one)."""
        stop = getattr(navigation, "stop", None)
        if callable(stop):
            stop(t)
