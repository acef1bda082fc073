"""The simulated robot adapter: the world's robot of :mod:`regard.sim.robot`, with a voice.

:class:`SimulatedRobot` is :class:`regard.sim.robot.WorldRobot` (motor frames clamped to a
robot model's limits, behaviour levels held, a :meth:`view` of what people around perceive)
plus what a robot adapter does with the levels on real hardware: a volume level above 0 speaks
that level's utterance of 000 §III-B-1's ladder ("hi", "hello there", ... "look at me!", the
same table as the Pepper adapter, :mod:`regard.robots.pepper_gestures`) whenever the voice is
free, so the simulated people hear what a Pepper would say, unless the ladder is muted
(:meth:`SimulatedRobot.mute_ladder`: the session's voice arbiter mutes it while 002's dialogue
holds a conversation, :mod:`regard.runtime.voice`). Motor frames advance the robot's clock,
which ends utterances on time. It is the default robot of ``regard run`` and ``regard demo``.

Fault injection: :meth:`SimulatedRobot.drop_connection` makes the robot behave like one that fell
off the network (``state().connected`` false, every command refused) until ``refuse`` further
``connect()`` calls have failed, so that reconnection (:mod:`regard.robots.reconnect`) can be
tested without a network.
"""

from __future__ import annotations

from collections.abc import Callable

from regard.animation.model import RobotModel
from regard.robots.navigation import NavigationStatus, SimNavigator
from regard.robots.pepper_gestures import utterance_for_level
from regard.sim.robot import WorldRobot
from regard.types import BehaviorLevels, CommandResult, MotorFrame

__all__ = ["SimulatedRobot"]


class SimulatedRobot(WorldRobot):
    """The simulated world's robot driven like a real one; implements :class:`~regard.types.Robot`.

    Parameters
    ----------
    model
        A robot model or the name of a shipped one (default ``"pepper"``).
    on_say
        Called with ``(text, volume)`` for every utterance.
    """

    def __init__(
        self,
        model: RobotModel | str = "pepper",
        *,
        on_say: Callable[[str, float], None] | None = None,
    ) -> None:
        super().__init__(model)
        self._on_say = on_say
        self.ladder_muted = False
        """Whether :meth:`apply_behavior` says no ladder line (see :meth:`mute_ladder`)."""
        self.navigation = SimNavigator()
        """The base on the shop's site map (:mod:`regard.robots.navigation`)."""
        self._fault = False
        self._refuse = 0

    def drop_connection(self, refuse: int = 0) -> None:
        """Fault injection: lose the connection now; the next ``refuse`` ``connect()`` calls
        fail (``refuse=-1``: every one), after which ``connect()`` succeeds again."""
        self._fault = True
        self._connected = False
        self._refuse = int(refuse)

    def connect(self) -> CommandResult:
        """Succeeds, unless a dropped connection still refuses (:meth:`drop_connection`)."""
        if self._fault and self._refuse != 0:
            self._refuse -= 1 if self._refuse > 0 else 0
            return CommandResult(False, "connection refused (injected fault)")
        self._fault = False
        return super().connect()

    def _refused(self) -> CommandResult | None:
        return CommandResult(False, "connection lost (injected fault)") if self._fault else None

    def navigate_to(self, location: str) -> CommandResult:
        """Drive to a named place of the site map, along an A* route, as the clock advances."""
        return self.navigation.navigate_to(location, self._t)

    def navigation_status(self) -> NavigationStatus:
        """Where the current trip stands at the robot's time."""
        return self.navigation.status(self._t)

    def mute_ladder(self, muted: bool) -> None:
        """While ``muted``, hold the levels as usual but say no ladder line (one voice)."""
        self.ladder_muted = bool(muted)

    def apply_motor_frame(self, frame: MotorFrame) -> CommandResult:
        """Advance the robot's clock to the frame's time and take its positions."""
        refused = self._refused()
        if refused is not None:
            return refused
        self.advance(frame.t)
        return super().apply_motor_frame(frame)

    def apply_behavior(self, levels: BehaviorLevels) -> CommandResult:
        """Hold the levels; with the voice free, volume > 0 and the ladder not muted, say the
        level's utterance."""
        refused = self._refused()
        if refused is not None:
            return refused
        result = super().apply_behavior(levels)
        utterance = utterance_for_level(levels.volume)
        free = self.state().speaking is None and not self.ladder_muted
        if result.ok and utterance is not None and free:
            return self.say(utterance, levels.volume / 10)
        return result

    def rest(self) -> CommandResult:
        """Stop any trip where the base is, then rest (neutral pose, rest levels, silent);
        refused while the connection is down (:meth:`drop_connection`)."""
        refused = self._refused()
        if refused is not None:
            return refused
        self.navigation.stop(self._t)
        return super().rest()

    def say(self, text: str, volume: float) -> CommandResult:
        """Speak ``text`` at ``volume`` in [0, 1]."""
        refused = self._refused()
        if refused is not None:
            return refused
        result = super().say(text, volume)
        if result.ok and self._on_say is not None:
            self._on_say(text, volume)
        return result
