"""Progress of a guided procedure (calibration, online training), told once to every view.

A long procedure with a person in front of the camera tells what it is doing through one small
interface: it calls ``progress(event)`` with a :class:`ProgressEvent` at each prompt, phase,
step, checkpoint and result. The terminal (``regard calibrate``, ``regard train --online``) and
the operator console (``--ui``) are both views of the same events, so they cannot disagree.
:class:`ProgressHub` hands each event to every view that subscribed; a view that fails is
logged and never stops the procedure. :class:`ProgressBoard` folds the events into the state a
view shows now (the current prompt, the per-target report, the latest step...), from any thread.

Event kinds (``kind``, then the keys of ``data``):

``calibration.start``
    ``mode`` (``fit`` or ``check``), ``targets``, ``rounds``, ``settle_s``, ``fixation_s``.
``calibration.prompt``
    ``target``, ``text`` (what the person is asked), ``visit`` and ``visits`` (1-based count of
    all target visits), ``round`` and ``rounds``.
``calibration.phase``
    ``target``, ``phase`` (``settle``: discarded; ``fixation``: collected), ``duration_s``.
``calibration.countdown``
    ``target``, ``phase``, ``remaining_s`` (source time left in the phase, s).
``calibration.collected``
    ``target``, ``round``, ``frames``, ``seen`` (frames with the gaze seen).
``calibration.result``
    ``ok``, ``targets`` (one row per target: accuracy, precision, share, problem), ``refusal``
    (the reason, ``None`` when accepted).
``online.start``
    ``limit_s`` (session time allowed, s), ``steps`` (already taken, when resumed), ``out``.
``online.step``
    ``step``, ``t_s`` (session time, s), ``limit_s``, ``goal``, ``band`` (the goal's score band
    ``[low, high]``, 000 §III-B-1), ``score`` (DGEI 2.0, 0-100), ``in_band``, ``levels``
    (head, navigation, gesture, volume), ``action``, ``reward``, ``valid``.
``online.checkpoint``
    ``step``, ``t_s``, ``path``.
``online.end``
    ``stopped_by``, ``steps``, ``skipped``, ``time_in_band``, ``policy``.
``experiment.say``
    ``text``: a line the live experiment tells (its condition and phases, the countdown, the end).
``experiment.step``
    ``step``, ``t_s`` (the protocol's time, s), ``levels`` (sent to the robot), ``valid`` and
    ``reason`` (why the step cannot be scored: the person lost, the camera stalled), ``frames``.
``experiment.end``
    ``folder`` (where the session was written), ``steps``, ``invalid_steps``.
``operator``
    ``command`` (``pause``, ``resume``, ``stop``, ``robot_stop``, ``robot_release``, ``mark``),
    ``detail``.
"""

from __future__ import annotations

import csv
import logging
import threading
import time
from collections import deque
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from regard.runtime.participant_wrapper import ParticipantWrapper

__all__ = [
    "KINDS",
    "MarkLog",
    "ProgressBoard",
    "ProgressEvent",
    "ProgressHub",
    "ProgressSink",
    "TellingParticipant",
]

logger = logging.getLogger(__name__)

KINDS = (
    "calibration.start",
    "calibration.prompt",
    "calibration.phase",
    "calibration.countdown",
    "calibration.collected",
    "calibration.result",
    "online.start",
    "online.step",
    "online.checkpoint",
    "online.end",
    "experiment.say",
    "experiment.step",
    "experiment.end",
    "operator",
)
"""The event kinds (see the module docstring for their data)."""


@dataclass(frozen=True, slots=True)
class ProgressEvent:
    """One thing a procedure tells its views.

    Attributes
    ----------
    kind
        One of :data:`KINDS`.
    data
        The event's facts (JSON-ready: numbers, text, lists, dicts).
    wall_s
        When it happened, s on the monotonic clock.
    """

    kind: str
    data: Mapping[str, Any] = field(default_factory=dict)
    wall_s: float = 0.0

    def to_json(self) -> dict[str, Any]:
        """The event as a JSON-ready dictionary."""
        return {"kind": self.kind, "data": dict(self.data), "wall_s": self.wall_s}


HOLD_POINTS = ("calibration.prompt", "online.step", "experiment.step")
"""The events after which an operator's pause holds the procedure."""

ProgressSink = Callable[[ProgressEvent], None]
"""What a procedure calls with each event (a view, or a hub that feeds several)."""


class ProgressHub:
    """Hands each event to every subscribed view, in subscription order.

    Parameters
    ----------
    monotonic
        The clock that stamps :attr:`ProgressEvent.wall_s` (injected for tests).
    hold
        Called after each event of :data:`HOLD_POINTS` has been shown: where an operator's
        pause holds the procedure (:meth:`regard.runtime.operator.RunControl.hold`).
    """

    def __init__(
        self,
        *,
        monotonic: Callable[[], float] = time.monotonic,
        hold: Callable[[], None] | None = None,
    ) -> None:
        self._sinks: list[ProgressSink] = []
        self._monotonic = monotonic
        self.hold = hold
        self.failures = 0
        """Events a view failed to take (logged, never raised)."""

    def subscribe(self, sink: ProgressSink) -> ProgressSink:
        """Give ``sink`` every later event; returns it."""
        self._sinks.append(sink)
        return sink

    def emit(self, kind: str, **data: Any) -> ProgressEvent:
        """Build an event of ``kind`` stamped now and publish it."""
        event = ProgressEvent(kind, data, self._monotonic())
        self(event)
        return event

    def __call__(self, event: ProgressEvent) -> None:
        if event.kind not in KINDS:
            raise ValueError(f"unknown progress event kind {event.kind!r}")
        if not event.wall_s:
            event = ProgressEvent(event.kind, event.data, self._monotonic())
        for sink in list(self._sinks):
            try:
                sink(event)
            except Exception:  # a broken view must not end a calibration with a person
                self.failures += 1
                logger.exception("a progress view failed on %s", event.kind)
        if self.hold is not None and event.kind in HOLD_POINTS:
            self.hold()


class ProgressBoard:
    """What a view shows now, folded from the events (thread-safe).

    :meth:`snapshot` gives a JSON-ready dictionary: ``procedure`` (``calibration``,
    ``online``, ``experiment`` or ``None``), ``calibration`` (mode, targets, current prompt,
    phase and countdown, per-target rows, result), ``online`` (limit, latest step, checkpoints,
    end), ``experiment`` (its lines, latest step, invalid steps) and ``log``, the recent events
    (at most ``keep``).
    """

    def __init__(self, keep: int = 200) -> None:
        self._lock = threading.Lock()
        self._procedure: str | None = None
        self._calibration: dict[str, Any] = {}
        self._online: dict[str, Any] = {}
        self._experiment: dict[str, Any] = {}
        self._log: deque[dict[str, Any]] = deque(maxlen=keep)
        self._seq = 0
        self.version = 0
        """Events folded so far (a view redraws when it changes)."""

    def __call__(self, event: ProgressEvent) -> None:
        with self._lock:
            self.version += 1
            kind, data = event.kind, dict(event.data)
            if kind != "calibration.countdown":
                self._seq += 1
                self._log.append({"seq": self._seq, "kind": kind, "data": data,
                                  "wall_s": event.wall_s})  # fmt: skip
            if kind.startswith("calibration."):
                self._procedure = "calibration"
                self._fold_calibration(kind[len("calibration.") :], data)
            elif kind.startswith("online."):
                self._procedure = "online"
                self._fold_online(kind[len("online.") :], data)
            elif kind.startswith("experiment."):
                self._procedure = "experiment"
                e = self._experiment
                if kind == "experiment.say":
                    lines = e.setdefault("lines", [])
                    lines.append(str(data["text"]))
                    del lines[:-50]
                elif kind == "experiment.end":
                    e["end"] = data
                else:
                    e["step"] = data
                    e["invalid"] = e.get("invalid", 0) + (0 if data.get("valid", True) else 1)

    def _fold_calibration(self, kind: str, data: dict[str, Any]) -> None:
        c = self._calibration
        if kind == "start":
            c.clear()
            c.update(data, rows={t: {"target": t, "collected": []} for t in data["targets"]})
            c.update(prompt=None, phase=None, remaining_s=None, result=None)
        elif kind == "prompt":
            c.update(prompt=data, phase=None, remaining_s=None)
        elif kind == "phase":
            c.update(phase=data["phase"], remaining_s=data["duration_s"])
        elif kind == "countdown":
            c.update(phase=data["phase"], remaining_s=data["remaining_s"])
        elif kind == "collected":
            row = c.setdefault("rows", {}).setdefault(
                data["target"], {"target": data["target"], "collected": []}
            )
            row["collected"].append({k: data[k] for k in ("round", "frames", "seen")})
        elif kind == "result":
            c.update(result=data, prompt=None, phase=None, remaining_s=None)

    def _fold_online(self, kind: str, data: dict[str, Any]) -> None:
        o = self._online
        if kind == "start":
            o.clear()
            o.update(data, step=None, checkpoints=[], end=None, invalid=0)
        elif kind == "step":
            o["step"] = data
            o["limit_s"] = data.get("limit_s", o.get("limit_s"))
            o["invalid"] = o.get("invalid", 0) + (0 if data.get("valid", True) else 1)
        elif kind == "checkpoint":
            checkpoints = o.setdefault("checkpoints", [])
            checkpoints.append(data)
            del checkpoints[:-20]
        elif kind == "end":
            o["end"] = data

    def snapshot(self) -> dict[str, Any]:
        """The state now (a copy: the caller may keep or encode it)."""
        with self._lock:
            calibration = dict(self._calibration)
            if "rows" in calibration:
                calibration["rows"] = [
                    {"target": r["target"], "collected": list(r["collected"])}
                    for r in calibration["rows"].values()
                ]
            online = dict(self._online)
            if "checkpoints" in online:
                online["checkpoints"] = list(online["checkpoints"])
            experiment = dict(self._experiment)
            if "lines" in experiment:
                experiment["lines"] = list(experiment["lines"])
            return {
                "procedure": self._procedure,
                "calibration": calibration or None,
                "online": online or None,
                "experiment": experiment or None,
                "log": list(self._log),
            }

    def events_since(self, seq: int) -> list[dict[str, Any]]:
        """The logged events after sequence number ``seq`` (those still kept)."""
        with self._lock:
            return [e for e in self._log if e["seq"] > seq]


class Countdown:
    """The time left in each calibration phase, from the frames the camera delivers.

    Subscribed to a hub it learns each phase's length (``calibration.phase``); called with each
    processed frame's source time (``participant.on_frame = lambda f, r: countdown(f.t)``) it
    emits ``calibration.countdown`` whenever the time left has dropped by ``step_s`` since the
    last one. The phase's first frame is its start: a video runs by its own timestamps, so
    the countdown is in source time whether the source is a live camera or a file.

    Parameters
    ----------
    hub
        Where the countdown goes (and whose phases it follows).
    step_s
        Source time between countdown events, s.
    """

    def __init__(self, hub: ProgressHub, step_s: float = 0.25) -> None:
        if not step_s > 0:
            raise ValueError(f"Countdown.step_s={step_s!r} must be > 0 s")
        self.hub = hub
        self.step_s = float(step_s)
        self._phase: dict[str, Any] | None = None
        self._start: float | None = None
        self._told: float | None = None
        hub.subscribe(self._follow)

    def _follow(self, event: ProgressEvent) -> None:
        if event.kind == "calibration.phase":
            self._phase = dict(event.data)
            self._start = self._told = None
        elif event.kind in ("calibration.collected", "calibration.result"):
            self._phase = None

    def __call__(self, t: float) -> None:
        phase = self._phase
        if phase is None:
            return
        if self._start is None:
            self._start = t
        remaining = max(0.0, float(phase["duration_s"]) - (t - self._start))
        if self._told is not None and self._told - remaining < self.step_s:
            return
        self._told = remaining
        self.hub.emit(
            "calibration.countdown",
            target=phase["target"],
            phase=phase["phase"],
            remaining_s=round(remaining, 2),
        )


class TellingParticipant(ParticipantWrapper):
    """A participant that tells each of its steps (``experiment.step``) to a hub.

    It is the participant a protocol runs (:func:`regard.study.live.run_live_session`): every
    ``respond`` goes to ``inner`` and is then told with the levels sent and, for a camera
    participant, whether the step can be scored and why not; the hub's hold point (a pause)
    comes after it. The attributes a protocol reads or sets (``recorded``, ``steps``,
    ``invalid_steps``, ``step_valid``) are the inner participant's, and so is every other
    attribute (``last_step``, a recorder's ``live``...).
    """

    def __init__(self, inner: Any, hub: ProgressHub) -> None:
        super().__init__(inner)
        self.hub = hub
        self._steps = 0

    def respond(self, behavior: Any, t: float, dt: float) -> Any:
        samples = self.inner.respond(behavior, t, dt)
        self._steps += 1
        report = getattr(self.inner, "last_step", None)
        self.hub.emit(
            "experiment.step",
            step=self._steps,
            t_s=round(t + dt, 3),
            levels={k: getattr(behavior, k) for k in ("head", "navigation", "gesture", "volume")},
            valid=bool(getattr(self.inner, "step_valid", True)),
            reason=getattr(report, "reason", ""),
            frames=getattr(report, "frames", len(samples)),
        )
        return samples

    @property
    def steps(self) -> int:
        return int(getattr(self.inner, "steps", self._steps))

    @property
    def invalid_steps(self) -> int:
        return int(getattr(self.inner, "invalid_steps", 0))


class MarkLog:
    """Writes the operator's marks to a CSV file (``t_s``, ``wall_s``, ``note``), one row each,
    as they come (subscribe it to the hub): the record of a procedure that has no recording.

    ``t_s`` is the procedure's time at its latest step (s; empty before the first), ``wall_s``
    the monotonic time of the mark. The file and its folder are made at the first mark.
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self._t: float | None = None
        self.marks = 0
        """Marks written."""

    def __call__(self, event: ProgressEvent) -> None:
        if event.kind in ("online.step", "experiment.step"):
            self._t = float(event.data["t_s"])
        elif event.kind == "operator" and event.data.get("command") == "mark":
            self.path.parent.mkdir(parents=True, exist_ok=True)
            new = not self.path.is_file()
            with self.path.open("a", newline="", encoding="utf-8") as handle:
                writer = csv.writer(handle)
                if new:
                    writer.writerow(["t_s", "wall_s", "note"])
                t = "" if self._t is None else f"{self._t:.3f}"
                writer.writerow([t, f"{event.wall_s:.3f}", str(event.data.get("detail", ""))])
            self.marks += 1
