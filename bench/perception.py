"""Benchmark of the camera perception stage against MediaPipe alone, on the same frames.

Run ``python -m bench.perception`` (``--quick`` for fewer frames, ``--repeat 3`` for the spread
over runs). Frames are 640x480, made from scikit-image's ``astronaut`` photograph (a real face),
moving a little every frame as in a video; rendering them is not timed. Every figure is
measured in this run against its baseline on the same frames, the runs taking turns frame by
frame so that other programs' load falls on all of them alike. Rates are per wall second and
per CPU second (all threads of this process: the cost, free of the machine's other users);
ratios are of median frame times (wall) and of total CPU time.

1. **Faces** (faces, head pose by PnP, eye gaze, confidence, expression and tracking): the stage
   with 1 face against MediaPipe face mesh with iris alone (``max_num_faces=1``, through its
   ``solutions`` API as HRI code calls it) and against that graph called directly, as the stage
   calls it (without the wrapper's per-call namedtuple class: MediaPipe's graph and models
   alone, the stricter baseline); with room for 4 faces and 1 present against the stage's own
   1-face rate and against MediaPipe's multi-face mode (``max_num_faces=4``, which runs its
   detector every frame while it tracks fewer faces than its maximum); with 4 faces against
   face mesh alone with 4.
2. **Bodies**: 4 people with a body each, from a 15 fps camera (002's rate: keeping up with it
   is 15 fps out, and a refresh every second frame 7.5 Hz), pose per person on the schedule of
   :mod:`regard.perception.pose_schedule` (the tracker carries each skeleton in between), with
   the pose runs after the face pass and on two worker threads alongside it, against pose on
   every person every frame. The refresh rate is given in camera time and, where the stage
   falls behind the camera, in wall time and per CPU second (camera time x output rate / 15).
3. **regard's share**: regard's own time on the caller's thread (crops, PnP, gaze, tracking,
   scheduling, conversion: everything but MediaPipe's graph calls and the wait for the pose
   workers) over the whole frame.
4. **Range**: the smallest face (px between the outer eye corners, and metres from a 60-degree
   camera for an adult's 8.9 cm) found and tracked by the stage and by face mesh alone, at
   640x480 and at 1280x960 (where the stage also searches 2x2 tiles of the full resolution).

Aims (ratios, since these machines vary 2x from day to day): faces >= 0.8x face mesh alone with
1 and 4 faces; room for 4 with 1 present >= 0.8x the 1-face rate and faster than MediaPipe's
multi-face mode; 4 bodies >= 15 fps with every skeleton refreshed at >= 7.5 Hz; regard's own
code less than the models it wraps. The summary gives each figure's median and range over the
``--repeat`` runs.
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from regard.perception.camera_model import Intrinsics
from regard.perception.faces import FaceDetectorConfig, FaceMeshOnly
from regard.perception.frames import Frame
from regard.perception.pipeline import CameraPerception, PerceptionConfig
from regard.perception.synthetic import Placement, astronaut_bgr, photo_frame

SIZE = (640, 480)
FPS = 30.0
BODY_FPS = 15.0
"""The body runs' camera rate: 002's 15 fps, so that keeping up with the camera is 15 fps out
and a refresh every second camera frame is 7.5 Hz."""
WARMUP = 10
EYE_SPAN_M = 0.0889
"""Outer eye-corner distance of MediaPipe's canonical face (an average adult), m."""


@dataclass
class Timing:
    """Per-frame wall and CPU times of one run, s, and what was found."""

    name: str
    seconds: list[float] = field(default_factory=list)
    cpu: list[float] = field(default_factory=list)
    found: list[int] = field(default_factory=list)
    own_s: list[float] = field(default_factory=list)

    @property
    def fps(self) -> float:
        return len(self.seconds) / sum(self.seconds)

    @property
    def cpu_fps(self) -> float:
        """Frames per second of CPU time (all threads): the cost, free of other users' load."""
        return len(self.cpu) / sum(self.cpu)

    @property
    def median_ms(self) -> float:
        return 1e3 * float(np.median(self.seconds))

    @property
    def p95_ms(self) -> float:
        return 1e3 * float(np.percentile(self.seconds, 95))

    @property
    def faces(self) -> float:
        return float(np.mean(self.found))

    @property
    def own_share(self) -> float:
        """Fraction of the frame's wall time in regard's own code (outside the vendor models'
        calls and the wait for the pose workers)."""
        if not self.own_s:
            return math.nan
        return sum(self.own_s) / sum(self.seconds)


Runner = Callable[[int, np.ndarray], tuple[int, float | None]]
"""(frame index, image) -> (faces found, seconds in regard's own code or None)."""


def interleaved(frames: list, runners: dict[str, Runner]) -> dict[str, Timing]:
    """Every runner on every frame, taking turns frame by frame, so that the load other programs
    put on the machine falls on all of them alike."""
    timings = {name: Timing(name) for name in runners}
    for i, image in enumerate(frames):
        for name, run in runners.items():
            wall, cpu = time.perf_counter(), time.process_time()
            found, own = run(i, image)
            wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
            if i >= WARMUP:
                t = timings[name]
                t.seconds.append(wall)
                t.cpu.append(cpu)
                t.found.append(found)
                if own is not None:
                    t.own_s.append(own)
    return timings


def mesh_runner(max_faces: int, direct: bool = False) -> tuple[Runner, Callable[[], None]]:
    """MediaPipe face mesh with iris alone (``direct``: its graph called as the stage calls it,
    without the solutions wrapper's per-call namedtuple class)."""
    mesh = FaceMeshOnly(max_faces, direct=direct)

    def run(i: int, image: np.ndarray) -> tuple[int, float | None]:
        return len(mesh.detect(image)), None

    return run, mesh.close


def stage_runner(config: PerceptionConfig, fps: float = FPS) -> tuple[Runner, CameraPerception]:
    """The whole stage, frames stamped at ``fps``."""
    stage = CameraPerception(Intrinsics.from_fov(*SIZE), config=config)

    def run(i: int, image: np.ndarray) -> tuple[int, float | None]:
        result = stage.process(Frame(image, i / fps, i))
        return sum(1 for p in result.people if p.face is not None), result.own_s

    return run, stage


def face_frames(n: int, layout: Sequence[tuple[float, float, float]], whole: bool = False) -> list:
    """``n`` frames of faces at ``(cx, cy, scale)``, each drifting a few px per frame."""
    photo = astronaut_bgr()
    frames = []
    for i in range(n):
        dx = 12.0 * math.sin(2 * math.pi * i / 90.0)
        dy = 6.0 * math.cos(2 * math.pi * i / 70.0)
        places = [Placement(cx + dx, cy + dy, s * (1 + 0.03 * math.sin(i / 15.0)), 0.0)
                  for cx, cy, s in layout]  # fmt: skip
        frames.append(photo_frame(photo, places, size=SIZE, whole=whole))
    return frames


ONE = [(320.0, 240.0, 1.0)]
FOUR = [(165.0, 125.0, 0.7), (475.0, 125.0, 0.7), (165.0, 360.0, 0.7), (475.0, 360.0, 0.7)]
FOUR_BODIES = [(120.0, 130.0, 0.45), (280.0, 130.0, 0.45), (440.0, 130.0, 0.45),
               (600.0, 130.0, 0.45)]  # fmt: skip


def smallest_face(
    make: Callable[[], object],
    scales: Sequence[float],
    frames: int = 6,
    size: tuple[int, int] = SIZE,
) -> float:
    """The smallest eye span (px) at which a detector still finds the face on every frame."""
    photo = astronaut_bgr()
    smallest = math.nan
    for scale in scales:
        centre = (size[0] / 2.0, size[1] / 2.0)
        image = photo_frame(photo, [Placement(*centre, scale)], size=size, whole=True)
        detector = make()
        try:
            spans = [detector.detect(image) for _ in range(frames)]  # type: ignore[attr-defined]
        finally:
            detector.close()  # type: ignore[attr-defined]
        if not all(spans):
            break
        smallest = float(spans[-1][0].eye_span_px)
    return smallest


def _row(t: Timing, base: Timing | None = None, label: str = "") -> str:
    ratio = ""
    if base is not None:
        wall, cpu = _ratio(t, base)
        ratio = f"  {wall:4.2f}x wall, {cpu:4.2f}x CPU {label}"
    return (
        f"  {t.name:<40} {t.fps:5.1f} fps ({t.cpu_fps:5.1f} per CPU s)  median "
        f"{t.median_ms:5.1f} ms  p95 {t.p95_ms:5.1f} ms  faces {t.faces:.1f}{ratio}"
    )


Ratios = dict[str, tuple[float, float]]
"""Aim name -> (wall ratio or figure, CPU ratio or figure) of one run."""


def faces_section(n: int) -> Ratios:
    """Section 1 and 3: the stage against face mesh alone, 1 face, room for 4, 4 faces."""
    one, four = face_frames(n + WARMUP, ONE), face_frames(n + WARMUP, FOUR)
    faces1 = PerceptionConfig(faces=FaceDetectorConfig(max_faces=1))
    faces4 = PerceptionConfig(faces=FaceDetectorConfig(max_faces=4))
    print("\n1. faces, head pose, gaze, confidence, expression, tracking")
    names = ["face mesh alone, max_num_faces=1", "face mesh graph alone, max_num_faces=1",
             "regard stage, max_faces=1", "face mesh alone, max_num_faces=4",
             "regard stage, max_faces=4"]  # fmt: skip
    parts: list[tuple[Runner, Any]] = [
        mesh_runner(1), mesh_runner(1, direct=True), stage_runner(faces1), mesh_runner(4),
        stage_runner(faces4),
    ]  # fmt: skip
    r1 = interleaved(one, dict(zip(names, (p[0] for p in parts), strict=True)))
    _close(parts)
    names4 = ["face mesh alone, max_num_faces=4", "face mesh graph alone, max_num_faces=4",
              "regard stage, max_faces=4"]  # fmt: skip
    parts = [mesh_runner(4), mesh_runner(4, direct=True), stage_runner(faces4)]
    r4 = interleaved(four, dict(zip(names4, (p[0] for p in parts), strict=True)))
    _close(parts)
    mesh1, graph1, ours1, mesh41, ours41 = (r1[k] for k in names)
    mesh4, graph4, ours4 = (r4[k] for k in names4)
    print("  1 face")
    print(_row(mesh1))
    print(_row(graph1, mesh1, "of face mesh alone (its solutions wrapper skipped)"))
    print(_row(ours1, mesh1, "of face mesh alone (aim >= 0.8)"))
    print(f"  {'':<40} {_ratio(ours1, graph1)[0]:4.2f}x wall, "
          f"{_ratio(ours1, graph1)[1]:4.2f}x CPU of the face mesh graph alone")  # fmt: skip
    print("  room for 4 faces, 1 present")
    print(_row(mesh41, mesh1, "of face mesh alone, 1 face"))
    print(_row(ours41, ours1, "of the stage's 1-face rate (aim >= 0.8)"))
    print(
        f"  {'':<40} {_ratio(ours41, mesh41)[0]:4.2f}x wall, "
        f"{_ratio(ours41, mesh41)[1]:4.2f}x CPU of MediaPipe's multi-face mode (aim > 1)"
    )
    print("  4 faces")
    print(_row(mesh4))
    print(_row(graph4, mesh4, "of face mesh alone (its solutions wrapper skipped)"))
    print(_row(ours4, mesh4, "of face mesh alone (aim >= 0.8)"))
    print(f"  {'':<40} {_ratio(ours4, graph4)[0]:4.2f}x wall, "
          f"{_ratio(ours4, graph4)[1]:4.2f}x CPU of the face mesh graph alone")  # fmt: skip
    print("\n3. regard's own share of the frame time (outside MediaPipe's graph calls)")
    for t, label in ((ours1, "1 face"), (ours41, "room for 4, 1 present"), (ours4, "4 faces")):
        print(f"  {t.name + ', ' + label:<40} {100 * t.own_share:5.1f} %  (aim < 50 %)")
    return {
        "1 face / face mesh alone (>= 0.8)": _ratio(ours1, mesh1),
        "1 face / face mesh graph alone": _ratio(ours1, graph1),
        "room for 4, 1 present / stage 1-face (>= 0.8)": _ratio(ours41, ours1),
        "room for 4, 1 present / MediaPipe multi-face (> 1)": _ratio(ours41, mesh41),
        "4 faces / face mesh alone (>= 0.8)": _ratio(ours4, mesh4),
        "4 faces / face mesh graph alone": _ratio(ours4, graph4),
        "own share, 1 face (< 50 %)": (100 * ours1.own_share, math.nan),
        "own share, 4 faces (< 50 %)": (100 * ours4.own_share, math.nan),
    }


def bodies_section(n: int) -> Ratios:
    """Section 2: four people with a body each, from a camera at ``BODY_FPS``."""
    print(
        f"\n2. four people with a body each (pose per person), frames from a {BODY_FPS:.0f} fps "
        "camera"
    )
    bodies = face_frames(n + WARMUP, FOUR_BODIES, whole=True)
    every_run, every_stage = stage_runner(
        PerceptionConfig(bodies=True, pose_schedule="every_frame"), fps=BODY_FPS
    )
    serial_run, serial_stage = stage_runner(
        PerceptionConfig(bodies=True, pose_workers=0), fps=BODY_FPS
    )
    sched_run, sched_stage = stage_runner(PerceptionConfig(bodies=True), fps=BODY_FPS)
    rb = interleaved(
        bodies,
        {"pose on every person every frame": every_run,
         "schedule, pose after the faces": serial_run,
         "schedule, pose alongside (2 workers)": sched_run},
    )  # fmt: skip
    every, serial, scheduled = rb.values()
    rates = {}
    for name, stage in (("every", every_stage), ("serial", serial_stage),
                        ("schedule", sched_stage)):  # fmt: skip
        assert stage.schedule is not None
        rates[name] = stage.schedule.monitor.stats().min_rate_hz
        stage.close()
    print(_row(every))
    print(_row(serial, every, "of pose every frame"))
    print(_row(scheduled, every, "of pose every frame"))
    out: Ratios = {}
    for name, t in (("every", every), ("serial", serial), ("schedule", scheduled)):
        # camera time runs at most as fast as the stage keeps up: a refresh every k camera
        # frames is one every k output frames
        wall_hz = rates[name] * min(1.0, t.fps / BODY_FPS)
        cpu_hz = rates[name] * min(1.0, t.cpu_fps / BODY_FPS)
        print(
            f"  {t.name:<40} output {t.fps:.1f} fps wall, {t.cpu_fps:.1f} per CPU s; every "
            f"skeleton refreshed at >= {rates[name]:.1f} Hz camera time, {wall_hz:.1f} Hz wall, "
            f"{cpu_hz:.1f} Hz per CPU s (aims >= 15 fps, >= 7.5 Hz)"
        )
        if name == "schedule":
            out["4 bodies: output fps (>= 15)"] = (t.fps, t.cpu_fps)
            out["4 bodies: refresh Hz (>= 7.5)"] = (wall_hz, cpu_hz)
            out["4 bodies: schedule / every frame"] = _ratio(t, every)
            out["4 bodies: workers / after the faces"] = _ratio(t, serial)
    for t in (serial, scheduled):
        print(f"  {'regard share, ' + t.name:<40} {100 * t.own_share:5.1f} %  (aim < 50 %)")
    out["own share, 4 bodies (< 50 %)"] = (100 * scheduled.own_share, math.nan)
    return out


def range_section() -> None:
    """Section 4: the smallest face found and tracked."""
    print("\n4. range: smallest face found and tracked on every frame (60-degree camera)")
    for size, first in ((SIZE, 1.0), ((2 * SIZE[0], 2 * SIZE[1]), 2.0)):
        scales = [first * 0.9**k for k in range(22)]
        f_px = Intrinsics.from_fov(*size).fx
        ours_px = smallest_face(lambda: _detector(4), scales, size=size)
        mesh_px = smallest_face(lambda: FaceMeshOnly(1), scales, size=size)
        for name, px in (("regard (full-range + mesh on window)", ours_px),
                         ("face mesh alone", mesh_px)):  # fmt: skip
            metres = f_px * EYE_SPAN_M / px if math.isfinite(px) else math.nan
            print(
                f"  {size[0]}x{size[1]} {name:<36} {px:5.1f} px between the eye corners "
                f"= {metres:.2f} m"
            )


def _ratio(t: Timing, base: Timing) -> tuple[float, float]:
    """Speed of ``t`` over ``base``: by median frame time (wall; a burst of another program's
    load on one frame moves a mean, not a median) and by total CPU time."""
    return base.median_ms / t.median_ms, t.cpu_fps / base.cpu_fps


def summary(runs: Sequence[Ratios]) -> None:
    """Median and spread of every figure over the runs."""
    print(f"\nsummary over {len(runs)} runs: median [min - max], wall | per CPU second")
    for key in runs[0]:
        lines = []
        for column in (0, 1):
            values = np.array([r[key][column] for r in runs])
            if np.isnan(values).all():
                continue
            lines.append(f"{np.median(values):5.2f} [{values.min():5.2f} - {values.max():5.2f}]")
        print(f"  {key:<52} " + " | ".join(lines))


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="60 frames per run instead of 240")
    parser.add_argument("--frames", type=int, default=None, help="frames per run")
    parser.add_argument("--no-bodies", action="store_true", help="skip the body runs")
    parser.add_argument("--no-range", action="store_true", help="skip the range search")
    parser.add_argument(
        "--repeat", type=int, default=1, help="run the speed sections this many times"
    )
    args = parser.parse_args()
    n = args.frames or (60 if args.quick else 240)
    print(
        f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, "
        f"python {platform.python_version()}; {n} frames per run ({WARMUP} warm-up), "
        f"{SIZE[0]}x{SIZE[1]}; runs on the same frames take turns frame by frame"
    )
    runs: list[Ratios] = []
    for k in range(max(1, args.repeat)):
        if args.repeat > 1:
            print(f"\n=== run {k + 1} of {args.repeat}")
        ratios = faces_section(n)
        if not args.no_bodies:
            ratios.update(bodies_section(n))
        runs.append(ratios)
    if not args.no_range:
        range_section()
    summary(runs)


def _close(parts: Sequence[tuple[Runner, Any]]) -> None:
    for _, handle in parts:
        (handle if callable(handle) else handle.close)()


def _detector(max_faces: int) -> object:
    from regard.perception.faces import FaceDetector

    return FaceDetector(FaceDetectorConfig(max_faces=max_faces))


if __name__ == "__main__":
    main()
