"""The session configuration: one frozen dataclass, loadable from a TOML ``[session]`` table.

Every field has a documented default, so an empty file (or none) runs the default simulated
session; ``regard run --config FILE`` reads the table and the CLI flags override single fields.

Example ``session.toml``::

    [session]
    source = "sim:seated"
    robot = "sim"
    duration_s = 120.0
    policy = "default"
    goals = [[0.0, "low"], [40.0, "medium"], [80.0, "high"]]
    dialogue = true          # 002's conversation on scene sources (the default)

    [dialogue]               # regard.dialogue.DialogueConfig; every field optional
    domain = "shop"           # a bundled domain or a domain TOML file
    min_gap_s = 1.0
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

from regard.behavior.modulation.goals import parse_goal
from regard.config import from_mapping, load_toml
from regard.dialogue.config import DialogueConfig
from regard.errors import ConfigError
from regard.transport.zenoh_transport import ZenohConfig

__all__ = ["SessionConfig", "load_session_config"]

ClockKind = Literal["simulated", "wall"]

SESSION_TABLES = ("session", "dialogue")
"""The tables a session file may have; any other (a typo such as ``[sesion]``) is an error."""


def _range(name: str, value: float, low: float, high: float, unit: str = "") -> None:
    if not (math.isfinite(value) and low <= value <= high):
        raise ConfigError(f"SessionConfig.{name}={value!r} is outside {low}..{high}{unit}")


@dataclass(frozen=True, slots=True)
class SessionConfig:
    """What a session runs, on what, for how long.

    Attributes
    ----------
    source
        Where perception comes from: ``sim:seated`` (only the simulated seated participants of
        000, the default), ``sim:SCENE`` (a scene of :mod:`regard.sim.scenes`, ``reading``,
        ``shop`` or ``crowd``, seen through the robot's camera, plus the seated participants),
        the path of a recording (``.mcap``) whose gaze is replayed, or ``zenoh``: the people
        (and gaze) another process publishes on Zenoh (``/regard/observations``).
    robot
        The robot adapter spec (:func:`regard.robots.base.make_robot`): ``sim``,
        ``sim:MODEL``, ``pepper:URL``.
    duration_s
        Session length, s of session time (0 < value <= 86400).
    seed
        Seeds every random draw: the same seed gives the same session.
    clock
        ``simulated`` (as fast as the CPU allows, deterministic) or ``wall`` (real time).
    speed
        Wall-clock speed-up (1 = real time); only with ``clock = "wall"``.
    participants
        Number of simulated seated participants, 0-100 (the first is the one modulated).
    policy
        The modulation policy: ``default``, ``heuristic``, ``random`` or a policy file path.
    goals
        ``(start s, goal)`` schedule of the engagement goal (low, medium, high).
    step_s
        Seconds between two policy actions (000 §III-B; the GCRL environment's default).
    camera_hz
        Source polling rate, Hz (frames per second of the camera or scene).
    animation_hz
        Rate of the animation and robot loop, Hz (001 §III-A: 100 Hz).
    stall_timeout_s
        Seconds without source data before the robot falls back to idle (default 0.5 s).
    outages
        ``(start s, end s)`` windows in which the source delivers nothing (fault injection).
    out_dir
        Folder of the recordings.
    record
        Whether to write a recording.
    flush_interval_s
        Most wall time between recording flushes, s (a SIGKILL loses at most this much).
    dialogue
        Whether 002's conversation runs (comfort, intention, dialogue manager) on the people of
        a scene source (``sim:SCENE`` or a recording with camera frames); on by default. The
        seated-only source has no camera, so no dialogue.
    dialogue_config
        The dialogue manager's configuration; the file's ``[dialogue]`` table. On a wall clock
        a ``day_start_s`` left at its default becomes the local time of day at the start.
    voice_wait_s
        Longest a dialogue line waits for the robot's voice (a ladder line still being
        spoken) before it is dropped, s, 0-60 (:class:`regard.runtime.voice.VoiceConfig`).
    voice
        Who says the robot's lines aloud: ``robot`` (its own voice: Pepper's text-to-speech;
        the simulated robot's is inaudible), ``pepper`` (the same, for a Pepper robot),
        ``espeak`` or ``espeak:VOICE`` (espeak-ng on this machine's loudspeaker, besides the
        robot's own), or ``silent`` (logged and recorded only); see
        :func:`regard.runtime.voice.with_voice`.
    publish
        ``none`` (default) or ``zenoh``: also send the session's streams on Zenoh, as REP-155
        topics and under ``/regard/`` (:class:`regard.runtime.remote.Bridge`).
    zenoh
        How to join Zenoh (the file's ``[session.zenoh]`` table,
        :class:`regard.transport.zenoh_transport.ZenohConfig`): peer on loopback by default.
    share_guestbase
        Share the people this robot meets with the other robots' sessions on Zenoh, so that a
        guest met by one is familiar to all (:class:`regard.transport.guestbase.
        SharedGuestbase`, named after ``zenoh.node_name``).
    listen
        What the dialogue listens to: ``""`` (nothing but the source's own utterances),
        ``mic`` (the microphone, wall clock only) or a ``.wav`` file; its voice activity keeps
        the robot from talking over a person (``regard.dialogue.speech.listening.make_recognizer``).
    vosk_model
        The Vosk model folder for the words of what is heard (``""``: voice activity only).
    guide
        Whether an answered "where is X" makes the robot lead the way there on its site map
        (``regard.runtime.guiding_stage``; robots that can ``navigate_to``, with the dialogue).
    """

    source: str = "sim:seated"
    robot: str = "sim"
    duration_s: float = 180.0
    seed: int = 0
    clock: ClockKind = "simulated"
    speed: float = 1.0
    participants: int = 1
    policy: str = "default"
    goals: tuple[tuple[float, str], ...] = ((0.0, "low"), (60.0, "medium"), (120.0, "high"))
    step_s: float = 3.0
    camera_hz: float = 15.0
    animation_hz: float = 100.0
    stall_timeout_s: float = 0.5
    outages: tuple[tuple[float, float], ...] = ()
    out_dir: str = "runs"
    record: bool = True
    flush_interval_s: float = 0.5
    dialogue: bool = True
    dialogue_config: DialogueConfig = field(default_factory=DialogueConfig)
    voice_wait_s: float = 2.0
    voice: str = "robot"
    publish: str = "none"
    zenoh: ZenohConfig = field(default_factory=ZenohConfig)
    share_guestbase: bool = False
    listen: str = ""
    vosk_model: str = ""
    guide: bool = True

    def __post_init__(self) -> None:
        _range("duration_s", self.duration_s, 1e-3, 86400.0, " s")
        _range("speed", self.speed, 0.01, 1000.0)
        _range("step_s", self.step_s, 0.05, 600.0, " s")
        _range("camera_hz", self.camera_hz, 1.0, 240.0, " Hz")
        _range("animation_hz", self.animation_hz, 1.0, 1000.0, " Hz")
        _range("stall_timeout_s", self.stall_timeout_s, 0.01, 60.0, " s")
        _range("flush_interval_s", self.flush_interval_s, 0.01, 1.0, " s")
        _range("voice_wait_s", self.voice_wait_s, 0.0, 60.0, " s")
        if self.voice.partition(":")[0] not in ("robot", "pepper", "espeak", "silent"):
            raise ConfigError(
                f"SessionConfig.voice={self.voice!r} is not robot, pepper, silent, espeak or "
                "espeak:VOICE"
            )
        if self.listen == "mic" and self.clock != "wall":
            raise ConfigError(
                "SessionConfig: listen='mic' needs clock='wall' (a person talks in real time)"
            )
        if self.clock not in ("simulated", "wall"):
            raise ConfigError(f"SessionConfig.clock={self.clock!r} is not 'simulated' or 'wall'")
        if not 0 <= self.participants <= 100:
            raise ConfigError(f"SessionConfig.participants={self.participants} is outside 0..100")
        if self.participants == 0 and self.source == "sim:seated":
            raise ConfigError("SessionConfig: source 'sim:seated' needs participants >= 1")
        if self.publish not in ("none", "zenoh"):
            raise ConfigError(f"SessionConfig.publish={self.publish!r} is not 'none' or 'zenoh'")
        if self.seed < 0:
            raise ConfigError(f"SessionConfig.seed={self.seed} must be >= 0")
        if not self.goals:
            raise ConfigError("SessionConfig.goals needs at least one (start s, goal) pair")
        for start, goal in self.goals:
            if not (math.isfinite(start) and start >= 0.0):
                raise ConfigError(
                    f"SessionConfig.goals has start {start!r} for {goal!r}; a start is a finite "
                    "time >= 0 s"
                )
            try:
                parse_goal(goal)
            except ConfigError as exc:
                raise ConfigError(f"SessionConfig.goals at {start:g} s: {exc}") from None
        for start, end in self.outages:
            if not 0.0 <= start < end:
                raise ConfigError(
                    f"SessionConfig.outages has ({start}, {end}); each needs 0 <= start < end"
                )

    def replace(self, **changes: Any) -> SessionConfig:
        """A copy with ``changes`` (``None`` values are ignored, for CLI flags left unset)."""
        return dataclasses.replace(self, **{k: v for k, v in changes.items() if v is not None})


def load_session_config(path: str | Path | None) -> SessionConfig:
    """The ``[session]`` table of ``path``, with its ``[dialogue]`` table as
    ``dialogue_config`` (the defaults when ``path`` is ``None``).

    Raises
    ------
    ConfigError
        If the file is missing, is not TOML, or has a bad or unknown field.
    """
    if path is None:
        return SessionConfig()
    data = load_toml(path)
    unknown = sorted(set(data) - set(SESSION_TABLES))
    if unknown:
        raise ConfigError(
            f"{path}: unknown table(s) or key(s) {', '.join(repr(k) for k in unknown)}; a session "
            f"file has {', '.join(f'[{t}]' for t in SESSION_TABLES)}"
        )
    table = data.get("session", {})
    if not isinstance(table, dict):
        raise ConfigError(f"{path}: [session] must be a table")
    dialogue = data.get("dialogue", {})
    if not isinstance(dialogue, dict):
        raise ConfigError(f"{path}: [dialogue] must be a table")
    config = from_mapping(SessionConfig, table, source=f"{path} [session]")
    if dialogue:
        config = config.replace(
            dialogue_config=from_mapping(DialogueConfig, dialogue, source=f"{path} [dialogue]")
        )
    return config
