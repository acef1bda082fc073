"""The console during a guided procedure: live calibration, online training, live experiments.

``regard calibrate ... --ui`` and ``regard train --online ... --ui`` serve the same page as
``regard run --ui``, fed by the procedure's progress events (:mod:`regard.runtime.progress`),
the very events the terminal prints. :class:`ProgressFeed` is a :class:`ConsoleFeed` over a
bus of its own: each training step is published there as a DGEI 2.0 score, behaviour levels
and an action with its reward, so the page's plots (score with the goal band, levels, rewards)
work unchanged, and every ``update`` carries a ``progress`` entry, the
:class:`~regard.runtime.progress.ProgressBoard` now (the calibration prompt and countdown, the
per-target progress and result or refusal; the training's elapsed time and limit, steps,
checkpoints). :class:`ProgressControls` are the page's buttons: pause and resume (the
procedure holds at its next prompt or step), stop, robot stop (the robot rests at once and the
procedure holds until it is released) and marks; the goal is refused, since a calibration has
none and online training's episodes choose theirs (000 §III-B-3).

:func:`serve_progress` wires it all and starts the server.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from typing import Any

from regard.console.commands import CommandError
from regard.console.feed import ConsoleFeed, _finite
from regard.console.server import ConsoleServer
from regard.runtime.bus import Bus
from regard.runtime.operator import HaltableRobot, RunControl
from regard.runtime.progress import ProgressBoard, ProgressEvent, ProgressHub

__all__ = ["ProgressControls", "ProgressFeed", "serve_progress", "watch_participant"]

Json = dict[str, Any]


class ProgressFeed(ConsoleFeed):
    """The console's messages during a procedure (see the module docstring).

    Subscribe it to the procedure's :class:`ProgressHub` (:meth:`ProgressHub.subscribe`).

    Parameters
    ----------
    control
        The procedure's pause and stop (for the facts the page shows).
    robot
        The robot, when one is driven (robot stop).
    info
        Fixed facts for the page (``procedure``, source, robot...).
    person_id
        The id the training's score is plotted under.
    """

    def __init__(
        self,
        control: RunControl,
        robot: HaltableRobot | None = None,
        *,
        info: Mapping[str, Any] | None = None,
        person_id: str = "participant",
    ) -> None:
        self.board = ProgressBoard()
        self.control = control
        self.robot = robot
        self._wall_start = time.monotonic()
        self._t = 0.0
        self._limit_s: float | None = None
        self._goal: str | None = None
        self._finished = False
        super().__init__(Bus(), person_id=person_id, info=info, facts=self._live_facts)

    def __call__(self, event: ProgressEvent) -> None:
        """Take one progress event (the hub's subscriber)."""
        self.board(event)
        data = event.data
        if event.kind == "online.start":
            self._limit_s = float(data["limit_s"])
            self._t = float(data.get("t_s", 0.0))
        elif event.kind == "online.step":
            t = self._t = float(data["t_s"])
            self.bus.publish("/dgei", t, {"person_id": self.person_id, "score": data["score"],
                                          "components": {}})  # fmt: skip
            self.bus.publish("/levels", t, dict(data["levels"]))
            self.bus.publish(
                "/action", t, {"action": data["action"], "reward": data["reward"], "delta": None}
            )
            if data["goal"] != self._goal:
                self._goal = str(data["goal"])
                self.bus.publish("/goal", t, {"goal": self._goal, "source": "episode"})
        elif event.kind == "experiment.step":
            self._t = float(data["t_s"])
            self.bus.publish("/levels", self._t, dict(data["levels"]))
        elif event.kind in ("online.end", "calibration.result", "experiment.end"):
            self._finished = True
        elif event.kind == "operator":
            command, detail = data.get("command"), data.get("detail", "")
            if command == "mark":
                self.bus.publish("/events/mark", self._t, {"note": detail, "source": "console"})
            else:
                self.bus.publish(
                    "/runtime/control",
                    self._t,
                    {"command": command, "detail": detail, "source": "console"},
                )

    def _live_facts(self) -> dict[str, Any]:
        return {
            "t": self._t,
            "duration_s": self._limit_s,
            "wall_s": time.monotonic() - self._wall_start,
            "paused": self.control.paused,
            "robot_stopped": bool(self.robot is not None and self.robot.halted),
            "stopping": self.control.stopping,
            "finished": self._finished,
        }

    def sample(self) -> Json:
        """The base ``update`` with the procedure's progress added (``progress``)."""
        update = super().sample()
        progress = self.board.snapshot()
        progress.pop("log")
        update["progress"] = _finite(progress)
        if self.robot is not None:
            update["motor"] = dict(self.robot.state().positions)
        return update

    def _history_extra(self) -> Json:
        """The progress log, for a page that connects late."""
        progress: Json = _finite(self.board.snapshot())
        return {"progress": progress}


class ProgressControls:
    """The console's commands during a procedure (see the module docstring).

    Parameters
    ----------
    hub
        Where each command is told (the terminal prints it, the page lists it).
    control
        The procedure's pause and stop.
    robot
        The robot driven, or ``None`` (robot stop is then refused).
    procedure
        ``calibration``, ``online`` or ``experiment``: what the goal's refusal says.
    """

    def __init__(
        self,
        hub: ProgressHub,
        control: RunControl,
        robot: HaltableRobot | None = None,
        *,
        procedure: str = "calibration",
    ) -> None:
        self.hub = hub
        self.control = control
        self.robot = robot
        self.procedure = procedure
        self._held_by_stop = False

    def _tell(self, command: str, detail: str = "") -> None:
        self.hub.emit("operator", command=command, detail=detail)

    def set_goal(self, goal: str) -> None:
        if self.procedure == "online":
            raise CommandError(
                "online training chooses each episode's goal itself; the goal cannot be set"
            )
        if self.procedure == "experiment":
            raise CommandError("the protocol sets each phase's goal; the goal cannot be set")
        raise CommandError("a calibration has no goal to set")

    def pause(self) -> None:
        self.control.pause()
        self._tell("pause", f"holds at the next {self._hold_point}")

    def resume(self) -> None:
        if self.robot is not None and self.robot.halted:
            raise CommandError("the robot is stopped: release it first")
        self._held_by_stop = False
        self.control.resume()
        self._tell("resume")

    def stop(self) -> None:
        self.control.stop()
        self._tell("stop", f"ends after this {self._hold_point}")

    def robot_stop(self) -> None:
        if self.robot is None:
            raise CommandError("no robot is driven by this procedure")
        result = self.robot.halt()
        if not self.control.paused:
            self._held_by_stop = True
            self.control.pause()
        self._tell("robot_stop", result.message or "robot at rest; the procedure holds")

    def robot_release(self) -> None:
        if self.robot is None:
            raise CommandError("no robot is driven by this procedure")
        self.robot.release()
        if self._held_by_stop:
            self._held_by_stop = False
            self.control.resume()
        self._tell("robot_release")

    def mark(self, note: str) -> None:
        self._tell("mark", note)

    @property
    def _hold_point(self) -> str:
        return "prompt" if self.procedure == "calibration" else "step"


def serve_progress(
    hub: ProgressHub,
    control: RunControl,
    robot: HaltableRobot | None = None,
    *,
    procedure: str,
    info: Mapping[str, Any] | None = None,
    host: str = "127.0.0.1",
    port: int = 8765,
    token: str | None = None,
    rate_hz: float = 10.0,
) -> tuple[ConsoleServer, ProgressFeed]:
    """Start a console on a procedure's progress; returns the started server and its feed.

    The feed is subscribed to ``hub`` (subscribe it before the procedure starts, so the page
    sees every event). ``procedure`` is ``calibration``, ``online`` or ``experiment``.
    """
    if procedure not in ("calibration", "online", "experiment"):
        raise ValueError(f"procedure must be calibration, online or experiment, got {procedure!r}")
    feed = ProgressFeed(control, robot, info={"procedure": procedure, **dict(info or {})})
    hub.subscribe(feed)
    controls = ProgressControls(hub, control, robot, procedure=procedure)
    server = ConsoleServer(feed, controls, host=host, port=port, token=token, rate_hz=rate_hz)
    return server.start(), feed


def watch_participant(feed: ProgressFeed, hub: ProgressHub, participant: Any) -> None:
    """Show a camera participant's frames on the console (with the perception overlay, in
    memory only) and count each calibration phase down by their source time."""
    from regard.console.camera import CameraPreview
    from regard.runtime.progress import Countdown

    countdown = Countdown(hub)
    preview = CameraPreview(feed, participant.perception.intrinsics_for)
    previous = participant.on_frame

    def on_frame(frame: Any, result: Any) -> None:
        if previous is not None:
            previous(frame, result)
        countdown(frame.t)
        preview(frame, result)

    participant.on_frame = on_frame
