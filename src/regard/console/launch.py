"""Putting a console on a live session or a recording: what ``regard run --ui`` and
``regard ui`` call."""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING, Any

from regard.animation.model import RobotModel, load_robot_model
from regard.console.feed import ConsoleFeed
from regard.console.playback import Playback, PlaybackControls
from regard.console.server import ConsoleServer
from regard.runtime.control import SessionControls

if TYPE_CHECKING:
    from regard.runtime.session import Session

__all__ = ["model_roles", "serve_recording", "serve_session"]


def model_roles(model: RobotModel) -> dict[str, list[Any]]:
    """DOF name -> ``[role, sign]`` for every DOF that plays a show role (001 §IV-D): what the
    page's virtual head needs to move eyes, lids, brows and neck from motor frames."""
    return {dof.name: [dof.role, dof.role_sign] for dof in model.dofs if dof.role is not None}


def serve_session(
    session: Session,
    *,
    host: str = "127.0.0.1",
    port: int = 8765,
    token: str | None = None,
    rate_hz: float = 10.0,
) -> ConsoleServer:
    """Start a console on a session that is about to run (or running); returns it started."""
    controls = SessionControls(session, source="console")
    cfg = session.config
    info = {
        "source": cfg.source,
        "robot": cfg.robot,
        "policy": cfg.policy,
        "model": session.animation.model.name,
        "roles": model_roles(session.animation.model),
        "recorded": False,
    }
    feed = ConsoleFeed(
        session.bus,
        person_id=session.person_id,
        info=info,
        facts=controls.facts,
        layers=controls.active_layers,
        positions=lambda: session.robot.state().positions,
    )
    _preview_camera(session, feed)
    server = ConsoleServer(
        feed, controls, host=host, port=port, token=token, rate_hz=rate_hz, slack=session.slack
    )
    return server.start()


def _preview_camera(session: Session, feed: ConsoleFeed) -> None:
    """Show a camera source's frames, with their overlay, in the console (memory only)."""
    from regard.runtime.camera_stage import CameraSourceStage

    for stage in session.stages:
        if isinstance(stage, CameraSourceStage):
            from regard.console.camera import CameraPreview

            stage.on_frame = CameraPreview(feed, stage.perception.intrinsics_for)


def _recorded_model(metadata: dict[str, dict[str, str]]) -> RobotModel:
    """The robot model a recording was made with (its session config's robot), or Pepper's."""
    try:
        robot = str(json.loads(metadata["session"]["config"]).get("robot", "sim"))
    except (KeyError, ValueError, AttributeError):
        robot = "sim"
    kind, _, name = robot.partition(":")
    return load_robot_model(name if kind in ("sim", "browser") and name else "pepper")


def serve_recording(
    path: str | Path,
    *,
    speed: float = 1.0,
    host: str = "127.0.0.1",
    port: int = 8765,
    token: str | None = None,
    rate_hz: float = 10.0,
) -> tuple[ConsoleServer, Playback]:
    """Start a console on a recording and play it at ``speed``; returns both, started."""
    playback = Playback(path, speed=speed)
    controls = PlaybackControls(playback)
    feed = ConsoleFeed(
        playback.bus, info={"source": str(path), "recorded": True}, facts=controls.facts
    )
    server = ConsoleServer(feed, controls, host=host, port=port, token=token, rate_hz=rate_hz)
    model = _recorded_model(playback.metadata)
    feed.info.update(model=model.name, roles=model_roles(model))
    session = playback.metadata.get("session", {})
    try:
        config = json.loads(session.get("config", "{}"))
        feed.info.update(robot=config.get("robot"), policy=config.get("policy"))
    except ValueError:
        pass
    server.start()
    playback.start()
    return server, playback
