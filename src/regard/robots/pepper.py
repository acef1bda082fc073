"""Pepper over NAOqi (``qi``): head, base, gestures and voice for regard's stages.

The adapter implements :class:`regard.types.Robot` on NAOqi's services (NAOqi 2.5 API docs):

- head: ``ALMotion.setAngles`` on ``HeadYaw``/``HeadPitch`` at a fraction of their maximum speed,
  clamped to the limits ``ALMotion.getLimits`` reports, with the head behaviour level of 000
  §III-B-1 ("0 = downward, 1 = intermediate, 2 = direct") added as a pitch offset;
- navigation: ``ALMotion.moveTo`` by the change of the base offset, kept inside 000's
  -0.15..+0.15 m band;
- gestures: ``ALAnimationPlayer.run`` of the level's animation (:mod:`.pepper_gestures`);
- voice: ``ALAudioDevice.setOutputVolume`` and ``ALTextToSpeech.say`` of the level's utterance;
- ``ALAutonomousLife`` and ``ALBasicAwareness`` are switched off while regard drives the head
  (they fight for it otherwise) and restored by :meth:`PepperRobot.rest`.

Motion and speech calls are sent asynchronously so that a slow network never blocks the
animation loop; a lost connection makes commands return a failed :class:`CommandResult` while
the adapter retries with exponential backoff, so the session carries on with its other stages.
``qi`` is imported lazily: ``import regard.robots.pepper`` works without it.
"""

from __future__ import annotations

import ipaddress
import logging
import math
import re
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from regard.errors import ConfigError, DependencyNotInstalled
from regard.robots.navigation import NaoqiNavigator, NavigationStatus
from regard.robots.pepper_gestures import (
    gesture_for_level,
    head_pitch_for_level,
    output_volume_percent,
    utterance_for_level,
)
from regard.types import BehaviorLevels, CommandResult, MotorFrame, RobotState

__all__ = ["NAOQI_PORTS", "PEPPER_HEAD_LIMITS", "PepperConfig", "PepperRobot", "naoqi_url"]

logger = logging.getLogger(__name__)

PEPPER_HEAD_LIMITS: dict[str, tuple[float, float, float]] = {
    "HeadYaw": (-2.08567, 2.08567, 7.33998),
    "HeadPitch": (-0.706858, 0.637045, 9.22756),
}
"""(min rad, max rad, max velocity rad/s) of Pepper's head (ros-naoqi pepper_head.xacro);
used until ``getLimits`` answers, and as a hard bound on whatever it answers."""


NAOQI_PORTS = {"tcp": 9559, "tcps": 9503}
"""NAOqi's default port per scheme: 9559 in clear (NAOqi 2.5), 9503 over TLS (NAOqi 2.9)."""

_HOSTNAME = re.compile(
    r"^(?=.{1,253}$)[A-Za-z0-9](?:[A-Za-z0-9-]{0,61}[A-Za-z0-9])?"
    r"(?:\.[A-Za-z0-9](?:[A-Za-z0-9-]{0,61}[A-Za-z0-9])?)*\.?$"
)


def naoqi_url(address: str) -> str:
    """The NAOqi endpoint ``scheme://host:port`` of a robot address, checked.

    ``address`` is ``HOST``, ``HOST:PORT``, ``[IPv6]:PORT`` or a URL ``tcp://HOST[:PORT]`` /
    ``tcps://HOST[:PORT]``; HOST is an IPv4 or bracketed IPv6 address or a host name; the port
    defaults to :data:`NAOQI_PORTS` of the scheme (``tcp`` when none is given).

    Raises
    ------
    ConfigError
        Naming the address and what is wrong with it (no host, a bad port, another scheme, a
        path, a port given twice...).

    Examples
    --------
    >>> naoqi_url("192.168.1.10"), naoqi_url("pepper.local:9560"), naoqi_url("tcps://[::1]")
    ('tcp://192.168.1.10:9559', 'tcp://pepper.local:9560', 'tcps://[::1]:9503')
    """
    text = address.strip()

    def bad(why: str) -> ConfigError:
        return ConfigError(
            f"Pepper address {address!r}: {why}; expected HOST, HOST:PORT or "
            "tcp://HOST:PORT (tcps:// for NAOqi 2.9), e.g. pepper:192.168.1.10"
        )

    if not text or text != address or any(c.isspace() for c in text):
        raise bad("empty or contains spaces")
    scheme, sep, rest = text.partition("://")
    if not sep:
        scheme, rest = "tcp", text
    if scheme not in NAOQI_PORTS:
        raise bad(f"scheme {scheme!r} is not tcp or tcps")
    if any(c in rest for c in "/?#@"):
        raise bad("has a path, query or user part; give only the host and port")
    if rest.startswith("["):
        host, close, tail = rest[1:].partition("]")
        if not close:
            raise bad("an IPv6 address needs its closing ']'")
        try:
            ipaddress.IPv6Address(host)
        except ValueError:
            raise bad(f"{host!r} is not an IPv6 address") from None
        if tail and not tail.startswith(":"):
            raise bad(f"unexpected {tail!r} after the IPv6 address")
        port_text = tail[1:] if tail else None
        host = f"[{host}]"
    else:
        host, colon, port_text_or_empty = rest.partition(":")
        port_text = port_text_or_empty if colon else None
        if not host:
            raise bad("no host")
        if ":" in port_text_or_empty:
            raise bad("more than one ':' (an IPv6 address goes in brackets: [::1]:9559)")
        if not _HOSTNAME.match(host):
            raise bad(f"{host!r} is not a host name or IPv4 address")
        if host.replace(".", "").isdigit():
            try:
                ipaddress.IPv4Address(host)
            except ValueError:
                raise bad(f"{host!r} is not an IPv4 address") from None
    if port_text is None:
        port = NAOQI_PORTS[scheme]
    else:
        if not port_text.isdigit() or not 1 <= int(port_text) <= 65535:
            raise bad(f"port {port_text!r} is not a number in 1..65535")
        port = int(port_text)
    return f"{scheme}://{host}:{port}"


@dataclass(frozen=True, slots=True)
class PepperConfig:
    """How regard drives a Pepper.

    Attributes
    ----------
    url
        NAOqi endpoint, ``tcp://IP:9559`` (NAOqi 2.5) or ``tcps://IP:9503`` (2.9).
    head_speed_fraction
        ``fractionMaxSpeed`` of ``setAngles`` for the head, in (0, 1].
    head_pitch_by_level_rad
        ``HeadPitch`` offset (rad, positive down) for head levels 0, 1, 2 of 000 §III-B-1
        ("downward, intermediate, direct"); the paper gives no angles: 25°, 12.5° and 0°.
    navigation_band_m
        Largest base offset from the start position either way, metres (000: ±0.15 m).
    max_output_volume_percent
        ``ALAudioDevice`` output volume at volume level 10, 0-100 %.
    speech_output_volume_percent
        The least output volume while the robot speaks a line of its own (:meth:`say`, 002's
        dialogue) or while the ladder is muted for a conversation, 0-100 %. Volume level 0 sets
        the loudspeaker to 0 %, which would make a greeting inaudible; 45 % is the output of
        volume level 5, a conversational level.
    joints
        ``(motor-frame DOF, NAOqi joint, sign)`` triples. The ``pepper`` robot model of
        :mod:`regard.animation.model` already names its DOFs ``HeadYaw``/``HeadPitch`` in NAOqi's
        signs (pitch positive down), hence the identity default.
    head_deadband_rad
        A head command closer than this to the last one sent (every joint, rad) is not sent:
        the 100 Hz animation loop then costs no network traffic while the head holds still.
    retry_initial_s, retry_max_s
        Reconnection backoff: first wait and cap, seconds (doubling in between).
    pending_limit
        Most asynchronous calls kept for error checking before the oldest are forgotten.
    """

    url: str = "tcp://127.0.0.1:9559"
    head_speed_fraction: float = 0.2
    head_pitch_by_level_rad: tuple[float, float, float] = (0.436, 0.218, 0.0)
    navigation_band_m: float = 0.15
    max_output_volume_percent: int = 90
    speech_output_volume_percent: int = 45
    joints: tuple[tuple[str, str, float], ...] = (
        ("HeadYaw", "HeadYaw", 1.0),
        ("HeadPitch", "HeadPitch", 1.0),
    )
    head_deadband_rad: float = 0.002
    retry_initial_s: float = 0.5
    retry_max_s: float = 8.0
    pending_limit: int = 64

    def __post_init__(self) -> None:
        if not self.url.startswith(("tcp://", "tcps://")):
            raise ConfigError(
                f"PepperConfig.url must start with tcp:// or tcps://, got {self.url!r}"
            )
        try:
            canonical = naoqi_url(self.url)
        except ConfigError as exc:
            raise ConfigError(f"PepperConfig.url: {exc}") from None
        if canonical != self.url:
            raise ConfigError(f"PepperConfig.url={self.url!r} needs its port: {canonical!r}")
        if not 0.0 < self.head_speed_fraction <= 1.0:
            raise ConfigError(
                f"PepperConfig.head_speed_fraction={self.head_speed_fraction} is outside (0, 1]"
            )
        if not 0.0 <= self.navigation_band_m <= 0.5:
            raise ConfigError(
                f"PepperConfig.navigation_band_m={self.navigation_band_m} is outside 0..0.5 m"
            )
        if not 0 <= self.max_output_volume_percent <= 100:
            raise ConfigError(
                "PepperConfig.max_output_volume_percent="
                f"{self.max_output_volume_percent} is outside 0..100"
            )
        if not 0 <= self.speech_output_volume_percent <= 100:
            raise ConfigError(
                "PepperConfig.speech_output_volume_percent="
                f"{self.speech_output_volume_percent} is outside 0..100"
            )
        if not 0.0 < self.retry_initial_s <= self.retry_max_s:
            raise ConfigError(
                f"PepperConfig needs 0 < retry_initial_s <= retry_max_s, got "
                f"{self.retry_initial_s} and {self.retry_max_s}"
            )
        if not 0.0 <= self.head_deadband_rad <= 0.1:
            raise ConfigError(
                f"PepperConfig.head_deadband_rad={self.head_deadband_rad} is outside 0..0.1 rad"
            )
        if self.pending_limit < 1:
            raise ConfigError(f"PepperConfig.pending_limit={self.pending_limit} must be >= 1")
        for _dof, joint, _sign in self.joints:
            if joint not in PEPPER_HEAD_LIMITS:
                raise ConfigError(
                    f"PepperConfig.joints names {joint!r}; known: {', '.join(PEPPER_HEAD_LIMITS)}"
                )


def _default_session() -> Any:
    try:
        import qi
    except ImportError as exc:
        raise DependencyNotInstalled("qi", "pepper", "the Pepper robot adapter") from exc
    return qi.Session()


class PepperRobot:
    """A Pepper driven through NAOqi; implements :class:`regard.types.Robot`.

    Parameters
    ----------
    config
        Endpoint, limits and tables; defaults to :class:`PepperConfig`.
    session_factory
        Makes a fresh ``qi.Session`` (injected for tests); defaults to ``qi.Session``.
    monotonic
        Wall clock for the reconnection backoff, seconds.
    """

    def __init__(
        self,
        config: PepperConfig | None = None,
        *,
        session_factory: Callable[[], Any] = _default_session,
        monotonic: Callable[[], float] = time.monotonic,
    ) -> None:
        self.config = config or PepperConfig()
        self._session_factory = session_factory
        self._monotonic = monotonic
        self._session: Any = None
        self._motion: Any = None
        self._tts: Any = None
        self._audio: Any = None
        self._animation: Any = None
        self._life: Any = None
        self._awareness: Any = None
        self._saved: dict[str, Any] | None = None
        self._limits = dict(PEPPER_HEAD_LIMITS)
        self._behavior = BehaviorLevels()
        self._base_offset_m = 0.0
        self._positions: dict[str, float] = {}
        self._frame_pitch = 0.0
        self._pending: deque[Any] = deque(maxlen=self.config.pending_limit)
        self._gesture_future: Any = None
        self._speech_future: Any = None
        self._speaking: str | None = None
        self._output_percent: int | None = None
        self._resend_head = False
        self._ladder_muted = False
        self._line_future: Any = None
        self._next_retry = 0.0
        self._backoff = self.config.retry_initial_s
        self._message = "not connected"
        self._attempted = False
        self.errors = 0
        """Commands that failed (lost connection, refused call) since construction."""
        self.navigation = NaoqiNavigator()
        """Routes on the shop's site map, driven through ALNavigation."""

    # ---------------------------------------------------------------------------------------
    # Connection
    # ---------------------------------------------------------------------------------------

    @property
    def connected(self) -> bool:
        """Whether the NAOqi session is up."""
        return self._session is not None and bool(self._session.isConnected())

    def connect(self) -> CommandResult:
        """Connect, take the head from autonomous life and awareness, wake up, stiffen the head.

        A failure is returned, not raised; later commands retry with backoff.
        """
        self._attempted = True
        try:
            session = self._session_factory()
            session.connect(self.config.url)
            self._motion = session.service("ALMotion")
            self._tts = session.service("ALTextToSpeech")
            self._audio = session.service("ALAudioDevice")
            self._animation = session.service("ALAnimationPlayer")
            self._life = self._optional(session, "ALAutonomousLife")
            self._awareness = self._optional(session, "ALBasicAwareness")
        except RuntimeError as exc:
            self._session = None
            self._schedule_retry()
            self._message = f"cannot connect to {self.config.url}: {exc}"
            logger.warning(self._message)
            return CommandResult(False, self._message)
        self._session = session
        self._output_percent = None  # a fresh connection: the loudspeaker's volume is unknown
        # and so is the head (wakeUp moves it): the next levels send its pitch again
        self._positions.clear()
        self._resend_head = True
        try:
            if self._saved is None:
                self._saved = {
                    "life": None if self._life is None else self._life.getState(),
                    "awareness": None if self._awareness is None else self._awareness.isEnabled(),
                    "volume": self._audio.getOutputVolume(),
                }
            if self._life is not None:
                self._life.setState("disabled")
            if self._awareness is not None:
                self._awareness.setEnabled(False)
            self._motion.wakeUp()
            self._motion.setStiffnesses("Head", 1.0)
            for joint, (low, high, vmax) in PEPPER_HEAD_LIMITS.items():
                got = self._motion.getLimits(joint)[0]
                self._limits[joint] = (max(low, got[0]), min(high, got[1]), min(vmax, got[2]))
        except RuntimeError as exc:
            return self._failed("taking over the robot", exc)
        self._backoff = self.config.retry_initial_s
        self._message = f"connected to {self.config.url}"
        logger.info(self._message)
        return CommandResult(True, self._message)

    @staticmethod
    def _optional(session: Any, name: str) -> Any:
        try:
            return session.service(name)
        except RuntimeError:
            logger.info("%s is not available; leaving it alone", name)
            return None

    def _schedule_retry(self) -> None:
        self._next_retry = self._monotonic() + self._backoff
        self._backoff = min(2.0 * self._backoff, self.config.retry_max_s)

    def _ready(self) -> bool:
        """Connected, or reconnected now if the backoff allows; never raises."""
        if self.connected:
            return True
        if self._session is not None:
            self._message = "connection lost"
            logger.warning("NAOqi connection to %s lost; retrying", self.config.url)
            self._session = None
            self._schedule_retry()
            return False
        if not self._attempted or self._monotonic() < self._next_retry:
            return False
        return self.connect().ok

    def _failed(self, what: str, exc: Exception) -> CommandResult:
        self.errors += 1
        self._message = f"{what} failed: {exc}"
        logger.warning(self._message)
        if self._session is not None and not self._session.isConnected():
            self._session = None
            self._schedule_retry()
        return CommandResult(False, self._message)

    def _send(self, future: Any) -> Any:
        self._reap()
        self._pending.append(future)
        return future

    def _reap(self) -> None:
        while self._pending and self._pending[0].isFinished():
            future = self._pending.popleft()
            if future.hasError():
                self.errors += 1
                self._message = f"NAOqi call failed: {future.error().splitlines()[0]}"
                logger.warning(self._message)

    def wait(self, timeout_s: float = 2.0) -> None:
        """Block until the asynchronous calls sent so far have finished (for tests and rest)."""
        for future in list(self._pending):
            future.wait(int(timeout_s * 1000))
        self._reap()

    # ---------------------------------------------------------------------------------------
    # Commands
    # ---------------------------------------------------------------------------------------

    def _clamp(self, joint: str, angle: float) -> float:
        low, high, _ = self._limits[joint]
        return min(max(angle, low), high)

    def _head_command(self, yaw: float | None, pitch: float) -> tuple[list[str], list[float]]:
        offset = head_pitch_for_level(self._behavior.head, self.config.head_pitch_by_level_rad)
        names = ["HeadPitch"]
        angles = [self._clamp("HeadPitch", pitch + offset)]
        if yaw is not None:
            names.insert(0, "HeadYaw")
            angles.insert(0, self._clamp("HeadYaw", yaw))
        return names, angles

    def apply_motor_frame(self, frame: MotorFrame) -> CommandResult:
        """Send the head DOFs of ``frame`` (NaN and unknown DOFs are skipped)."""
        if not self._ready():
            return CommandResult(False, self._message)
        targets: dict[str, float] = {}
        for dof, joint, sign in self.config.joints:
            value = frame.positions.get(dof)
            if value is not None and math.isfinite(value):
                targets[joint] = sign * float(value)
        if not targets:
            return CommandResult(True, "no Pepper DOF in frame")
        yaw = targets.get("HeadYaw")
        if "HeadPitch" in targets:
            self._frame_pitch = targets["HeadPitch"]
        names, angles = self._head_command(yaw, self._frame_pitch)
        if all(
            abs(angle - self._positions.get(name, math.inf)) < self.config.head_deadband_rad
            for name, angle in zip(names, angles, strict=True)
        ):
            return CommandResult(True, "head already there")
        try:
            self._send(
                self._motion.setAngles(names, angles, self.config.head_speed_fraction, _async=True)
            )
        except RuntimeError as exc:
            return self._failed("setAngles", exc)
        self._positions.update(zip(names, angles, strict=True))
        return CommandResult(True)

    def apply_behavior(self, levels: BehaviorLevels) -> CommandResult:
        """Realise 000's four levels: head pitch, base offset, gesture and voice."""
        if not self._ready():
            self._behavior = levels
            return CommandResult(False, self._message)
        previous, self._behavior = self._behavior, levels
        band = self.config.navigation_band_m
        target = min(max(levels.navigation_m, -band), band)
        try:
            if levels.head != previous.head or self._resend_head:
                self._resend_head = False
                names, angles = self._head_command(None, self._frame_pitch)
                self._send(
                    self._motion.setAngles(
                        names, angles, self.config.head_speed_fraction, _async=True
                    )
                )
                self._positions.update(zip(names, angles, strict=True))
            if not math.isclose(target, self._base_offset_m, abs_tol=1e-9):
                self._send(self._motion.moveTo(target - self._base_offset_m, 0.0, 0.0, _async=True))
                self._base_offset_m = target
            self._set_output_volume(self._speech_floor() if self._holding_voice() else 0)
            gesture = gesture_for_level(levels.gesture)
            if gesture.animation is not None and _idle(self._gesture_future):
                self._gesture_future = self._send(
                    self._animation.run(gesture.animation, _async=True)
                )
            utterance = None if self._ladder_muted else utterance_for_level(levels.volume)
            if utterance is not None and _idle(self._speech_future):
                self._speaking = utterance
                self._speech_future = self._send(self._tts.say(utterance, _async=True))
        except RuntimeError as exc:
            return self._failed("apply_behavior", exc)
        return CommandResult(True)

    def mute_ladder(self, muted: bool) -> None:
        """While ``muted``, take the four levels as usual but say no ladder line, and keep the
        loudspeaker at least at ``speech_output_volume_percent`` (one voice: the session's
        arbiter, :mod:`regard.runtime.voice`, mutes it while 002's dialogue holds a
        conversation)."""
        self._ladder_muted = bool(muted)
        if self._ready():
            try:
                self._set_output_volume(self._speech_floor() if self._ladder_muted else 0)
            except RuntimeError as exc:
                self._failed("mute_ladder", exc)

    def _speech_floor(self) -> int:
        return self.config.speech_output_volume_percent

    def _holding_voice(self) -> bool:
        """A conversation holds the voice, or a line of :meth:`say` is still being spoken."""
        return self._ladder_muted or not _idle(self._line_future)

    def _set_output_volume(self, floor_percent: int) -> None:
        """Set the loudspeaker to the volume level's output, at least ``floor_percent``; send
        nothing when that is what it already is."""
        percent = max(
            output_volume_percent(self._behavior.volume, self.config.max_output_volume_percent),
            floor_percent,
        )
        if percent != self._output_percent:
            self._send(self._audio.setOutputVolume(percent, _async=True))
            self._output_percent = percent

    def say(self, text: str, volume: float) -> CommandResult:
        """Say ``text`` at text-to-speech volume ``volume`` in [0, 1] (clamped), with the
        loudspeaker at least at ``speech_output_volume_percent`` so the line is heard."""
        if not self._ready():
            return CommandResult(False, self._message)
        try:
            self._set_output_volume(self._speech_floor())
            self._send(self._tts.setVolume(min(max(float(volume), 0.0), 1.0), _async=True))
            self._speaking = text
            self._speech_future = self._send(self._tts.say(text, _async=True))
            self._line_future = self._speech_future
        except RuntimeError as exc:
            return self._failed("say", exc)
        return CommandResult(True)

    def navigate_to(self, location: str) -> CommandResult:
        """Guide to a named place of the site map: each leg of its route goes to
        ``ALNavigation.navigateTo`` (:class:`regard.robots.navigation.NaoqiNavigator`)."""
        if not self._ready():
            return CommandResult(False, self._message)
        try:
            service = self._session.service("ALNavigation")
        except RuntimeError as exc:
            return self._failed("ALNavigation", exc)
        return self.navigation.navigate_to(location, service)

    def navigation_status(self) -> NavigationStatus:
        """Where the current trip stands (sends the next leg when one has ended)."""
        return self.navigation.status()

    def rest(self) -> CommandResult:
        """Return to the start position, rest, and restore life, awareness and volume.

        After a lost connection one reconnection is tried at once, so that the robot is not
        left with its autonomous life switched off.
        """
        if not self.connected and self._saved is not None:
            self.connect()
        if not self.connected:
            return CommandResult(False, f"not connected: nothing restored ({self._message})")
        try:
            self.navigation.stop()  # a guided trip under way ends here (stopNavigateTo)
            self.wait()
            self._tts.stopAll()
            if not math.isclose(self._base_offset_m, 0.0, abs_tol=1e-9):
                self._motion.moveTo(-self._base_offset_m, 0.0, 0.0)
                self._base_offset_m = 0.0
            self._motion.rest()
            saved = self._saved or {}
            if saved.get("volume") is not None:
                self._audio.setOutputVolume(int(saved["volume"]))
            if self._awareness is not None and saved.get("awareness") is not None:
                self._awareness.setEnabled(bool(saved["awareness"]))
            if self._life is not None and saved.get("life") is not None:
                self._life.setState(str(saved["life"]))
        except RuntimeError as exc:
            return self._failed("rest", exc)
        finally:
            self._speaking = None
        session, self._session = self._session, None
        self._saved = None
        self._output_percent = None
        session.close()
        self._message = "rested and restored"
        return CommandResult(True, self._message)

    def state(self) -> RobotState:
        """Connection, current levels, last commanded head angles and health message."""
        self._reap()
        speaking = self._speaking if not _idle(self._speech_future) else None
        return RobotState(
            connected=self.connected,
            behavior=self._behavior,
            positions=dict(self._positions),
            speaking=speaking,
            message=f"{self._message}; {self.errors} failed command(s)",
        )


def _idle(future: Any) -> bool:
    return future is None or bool(future.isFinished())
