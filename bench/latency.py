"""End-to-end latency: from a frame's capture to the motor command it causes, at wall clock.

Run ``python -m bench.latency`` (``--quick`` for fewer frames; ``--robot pepper-standin`` sends
the commands through the Pepper adapter over qi to the stand-in NAOqi on loopback). A video of
scikit-image's ``astronaut`` face moving side to side is made at 30 fps (640x480) and played at
wall clock: each frame is "captured" (released) at its own time, and, as a live camera does, a
frame that is already late when the loop gets to it is dropped for the newest one (counted).
Per frame the loop runs the camera stage (:class:`regard.perception.pipeline.CameraPerception`),
points the robot's gaze at the followed person's head (:meth:`RobotModel.look_at`: the motor
command a person's movement causes) and sends it (``Robot.apply_motor_frame``).

Printed: end-to-end latency (capture to command sent) median and p95, ms; where the time goes
(waiting in the queue, the vendor models, regard's own perception code, the command); frames
dropped; and the ratio of end-to-end latency to the baseline measured in the same run, the
vendor models alone on the same frames (what no pipeline can go below). The aim is under 100 ms
at 30 fps.
"""

from __future__ import annotations

import argparse
import platform
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from regard.perception.camera_model import Intrinsics
from regard.perception.frames import Frame
from regard.perception.pipeline import CameraPerception, PerceptionConfig
from regard.perception.synthetic import Placement, astronaut_bgr, photo_frame
from regard.types import MotorFrame

FPS = 30.0
SIZE = (640, 480)
AIM_MS = 100.0


def moving_frames(n: int) -> list[np.ndarray]:
    """``n`` frames: the face sways 120 px side to side over two seconds."""
    photo = astronaut_bgr()
    return [
        photo_frame(photo, [Placement(320 + 120 * np.sin(2 * np.pi * i / (2 * FPS)), 240, 0.8)])
        for i in range(n)
    ]


@dataclass
class Latency:
    """Per-command times, s."""

    total: list[float] = field(default_factory=list)
    queue: list[float] = field(default_factory=list)
    models: list[float] = field(default_factory=list)
    perception: list[float] = field(default_factory=list)
    command: list[float] = field(default_factory=list)
    dropped: int = 0
    frames: int = 0

    @staticmethod
    def ms(values: list[float], q: float = 50.0) -> float:
        """Percentile ``q`` of ``values``, ms (NaN when empty)."""
        return 1e3 * float(np.percentile(values, q)) if values else float("nan")


def run(frames: list[np.ndarray], robot: Any, *, fps: float = FPS, warmup: int = 10) -> Latency:
    """Play ``frames`` at wall clock through perception to ``robot``'s motor commands, after
    ``warmup`` frames processed untimed."""
    from regard.animation.model import load_robot_model

    model = load_robot_model("pepper")
    camera = Intrinsics.from_fov(SIZE[0], SIZE[1], np.radians(60.0))
    perception = CameraPerception(camera, config=PerceptionConfig(emotion=False))
    for k in range(min(warmup, len(frames))):  # load the models, confirm the track: not timed
        perception.process(Frame(frames[k], (k - warmup) / fps, -1))
    out = Latency()
    start = time.perf_counter() + 0.05
    i = 0
    while i < len(frames):
        now = time.perf_counter()
        due = int((now - start) * fps)  # the newest frame captured by now
        if due < i:
            time.sleep(max(0.0, start + i / fps - now))
            continue
        if due > i:  # skip to the newest frame; the ones passed over are dropped
            newest = min(due, len(frames) - 1)
            out.dropped += newest - i
            i = newest
        captured = start + i / fps
        picked = time.perf_counter()
        result = perception.process(Frame(frames[i], i / fps, i))
        processed = time.perf_counter()
        out.frames += 1
        target = next((p.position_m for p in result.people if p.position_m is not None), None)
        if target is not None:
            positions = model.look_at((float(target[0]), float(target[1]), float(target[2])))
            robot.apply_motor_frame(MotorFrame(i / fps, positions))
            sent = time.perf_counter()
            out.total.append(sent - captured)
            out.queue.append(picked - captured)
            out.models.append(result.model_s)
            out.perception.append(processed - picked - result.model_s)
            out.command.append(sent - processed)
        i += 1
    perception.close()
    return out


def models_alone(frames: list[np.ndarray]) -> list[float]:
    """The vendor models' time per frame on the same frames, s (the baseline)."""
    camera = Intrinsics.from_fov(SIZE[0], SIZE[1], np.radians(60.0))
    perception = CameraPerception(camera, config=PerceptionConfig(emotion=False))
    times = [perception.process(Frame(f, i / FPS, i)).model_s for i, f in enumerate(frames)]
    perception.close()
    return times[5:]


def _robot(kind: str) -> tuple[Any, Any]:
    if kind == "sim":
        from regard.robots.simulated import SimulatedRobot

        return SimulatedRobot(), None
    from regard.robots.naoqi_standin import StandInNaoqi
    from regard.robots.pepper import PepperConfig, PepperRobot

    server = StandInNaoqi().__enter__()
    robot = PepperRobot(PepperConfig(url=server.url))
    robot.connect()
    return robot, server


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="60 frames instead of 300")
    parser.add_argument("--robot", choices=("sim", "pepper-standin"), default="sim")
    args = parser.parse_args(argv)
    n = 60 if args.quick else 300
    frames = moving_frames(n)
    robot, server = _robot(args.robot)
    try:
        lat = run(frames, robot)
        baseline = models_alone(frames[: min(n, 60)])
    finally:
        if server is not None:
            robot.rest()
            server.close()
    print(f"latency, capture to motor command ({platform.processor() or platform.machine()}, "
          f"{args.robot} robot, {n} frames at {FPS:.0f} fps, 640x480)")  # fmt: skip
    print(f"  commands: {len(lat.total)} of {lat.frames} processed frames; "
          f"{lat.dropped} frames dropped (late)")  # fmt: skip
    median, p95 = Latency.ms(lat.total), Latency.ms(lat.total, 95)
    print(f"  end to end: median {median:.1f} ms, p95 {p95:.1f} ms (aim < {AIM_MS:.0f} ms)")
    for name in ("queue", "models", "perception", "command"):
        values = getattr(lat, name)
        print(f"    {name:<11} median {Latency.ms(values):6.1f} ms  p95 "
              f"{Latency.ms(values, 95):6.1f} ms")  # fmt: skip
    base = Latency.ms(baseline)
    print(f"  baseline, the vendor models alone: median {base:.1f} ms")
    print(f"  ratio end to end / models alone: {median / base:.2f}x")


if __name__ == "__main__":
    main()
