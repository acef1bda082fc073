"""Transport benchmark: the latency a Zenoh hop adds to regard's streams, against the bus.

Run as ``python -m bench.transport [--seconds S]``. Two streams run together for ``S`` seconds
of wall time (default 10), paced in real time:

- camera frames of **10 people at 30 fps** (full 3-D skeleton, head pose, gaze, actions) as
  ``regard_msgs/ObservationFrame`` on ``/regard/observations``;
- **motor frames at 100 Hz** (every DOF of the Pepper model) on ``/regard/motor``.

**Zenoh hop**: a publisher (this process) and a subscriber process on loopback, both streams
keep-all as regard publishes its own ``/regard/`` streams
(``tcp/127.0.0.1``, a free port), peer to peer as deployed; latency is from before the CDR
encoding to after the subscriber decoded the message back into regard's types, both ends read
the same ``CLOCK_MONOTONIC``. **Baseline, same run**: the same objects published on the
in-process bus, from before ``publish`` to the subscriber's tap. Printed: median and p99 of
each, the added latency (Zenoh minus bus), how much of it Zenoh alone takes (after the encoding
to before the decoding), the ratio to the bus, and the messages lost (sent minus received; the
aim is none).

The hop encodes and decodes as a session does, with the hot-path CDR of
:mod:`regard.transport.fastcdr`; ``--codec rosbags`` measures rosbags' general path instead
(message objects and its typestore, the same bytes), ``--codec both`` one after the other.
"""

from __future__ import annotations

import argparse
import json
import logging
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from regard.runtime.bus import Bus
from regard.runtime.messages import ObservationFrame
from regard.types import (
    JOINTS,
    GazeAngles,
    HeadPose,
    MotorFrame,
    PersonObservation,
    Skeleton,
)

FPS, MOTOR_HZ, PEOPLE = 30.0, 100.0, 10
FRAME_TYPE, MOTOR_TYPE = "regard_msgs/msg/ObservationFrame", "regard_msgs/msg/MotorFrame"


def _frame(rng: np.random.Generator, t: float) -> ObservationFrame:
    people = []
    for i in range(PEOPLE):
        positions = rng.normal([2.0 + i * 0.3, 0.0, 1.0], 0.3, size=(len(JOINTS), 3))
        people.append(
            PersonObservation(
                t,
                f"p{i}",
                skeleton=Skeleton(positions),
                head_pose=HeadPose(*rng.normal(0, 0.2, 3)),
                gaze=GazeAngles(*rng.normal(0, 0.1, 2)),
                actions=frozenset({"wave"}) if i % 3 == 0 else frozenset(),
            )
        )
    return ObservationFrame(t, tuple(people))


def _motor(names: tuple[str, ...], rng: np.random.Generator, t: float) -> MotorFrame:
    return MotorFrame(t, dict(zip(names, rng.normal(0, 0.1, len(names)).tolist(), strict=True)))


def _schedule(seconds: float) -> list[tuple[float, str]]:
    times = [(k / FPS, "frame") for k in range(int(seconds * FPS))]
    times += [(k / MOTOR_HZ, "motor") for k in range(int(seconds * MOTOR_HZ))]
    return sorted(times)


def _stats(latencies_us: list[float]) -> tuple[float, float]:
    array = np.asarray(latencies_us)
    return float(np.median(array)), float(np.percentile(array, 99))


def subscriber(endpoint: str, expected: int, out: str, codec: str = "fast") -> None:
    """The subscriber process: decode every message, note when; write them when all came (or
    after 60 s without news)."""
    import threading

    from regard.transport.base import Sample
    from regard.transport.codecs import frame_from_msg, motor_from_msg
    from regard.transport.fastcdr import FrameDecoder, decode_motor
    from regard.transport.zenoh_transport import ZenohConfig, ZenohTransport

    transport = ZenohTransport(ZenohConfig(connect=(endpoint,), node_name="bench_sub"))
    types = transport.types
    decode_frame = FrameDecoder()  # as a session's remote source decodes its stream
    got: list[tuple[str, int, int, int]] = []
    lock = threading.Lock()
    done = threading.Event()

    def on(sample: Sample) -> None:
        arrived = time.monotonic_ns()
        if codec == "fast":  # regard's hot path (regard.transport.fastcdr)
            if sample.type_name == FRAME_TYPE:
                decode_frame(sample.data)
            else:
                decode_motor(sample.data)
        else:  # the general path: rosbags' message objects
            message = types.deserialize(sample.data, sample.type_name)
            if sample.type_name == FRAME_TYPE:
                frame_from_msg(message)
            else:
                motor_from_msg(message)
        now = time.monotonic_ns()
        with lock:
            got.append((sample.topic, sample.sequence, arrived, now))
            if len(got) >= expected:
                done.set()

    transport.subscribe("/regard/observations", FRAME_TYPE, on)
    transport.subscribe("/regard/motor", MOTOR_TYPE, on)
    done.wait(timeout=60 + expected / 50)
    with lock:
        Path(out).write_text(json.dumps(got))
    transport.close()


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def zenoh_hop(seconds: float, out_dir: Path, codec: str = "fast") -> dict[str, list[float]]:
    """Latencies (µs) per stream through a Zenoh hop to another process; also lost counts.

    ``codec`` is ``fast`` (:mod:`regard.transport.fastcdr`, regard's hot path) or ``rosbags``
    (message objects and rosbags' typestore, the general path)."""
    from regard.animation.model import load_robot_model
    from regard.transport.base import COMPLETE
    from regard.transport.codecs import frame_to_msg, motor_to_msg
    from regard.transport.fastcdr import encode_frame, encode_motor
    from regard.transport.zenoh_transport import ZenohConfig, ZenohTransport

    port = _free_port()
    transport = ZenohTransport(
        ZenohConfig(listen=(f"tcp/127.0.0.1:{port}",), node_name="bench_pub")
    )
    types = transport.types
    schedule = _schedule(seconds)
    result = out_dir / "received.json"
    child = subprocess.Popen(
        [sys.executable, "-m", "bench.transport", "--subscriber", f"tcp/127.0.0.1:{port}",
         str(len(schedule)), str(result), codec],
    )  # fmt: skip
    try:
        listeners = [
            transport.publisher_tokens(topic, kind, "MS")
            for topic, kind in (("/regard/observations", FRAME_TYPE), ("/regard/motor", MOTOR_TYPE))
        ]
        deadline = time.monotonic() + 60
        while not all(transport.alive(p, timeout_s=0.5) for p in listeners):
            if time.monotonic() > deadline or child.poll() is not None:
                raise RuntimeError("the subscriber process did not subscribe")
            time.sleep(0.05)
        # as regard publishes its own streams: complete (a recording needs every message)
        frames = transport.publisher("/regard/observations", FRAME_TYPE, COMPLETE)
        motors = transport.publisher("/regard/motor", MOTOR_TYPE, COMPLETE)
        names = load_robot_model("pepper").names
        rng = np.random.default_rng(0)
        sent: dict[tuple[str, int], tuple[int, int]] = {}
        counters = {"/regard/observations": 0, "/regard/motor": 0}
        start = time.monotonic()
        for t, kind in schedule:
            delay = start + t - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            if kind == "frame":
                frame = _frame(rng, t)
                before = time.monotonic_ns()
                if codec == "fast":
                    data = encode_frame(frame.t, frame.observations, time.time_ns())
                else:
                    message = frame_to_msg(types, frame.t, frame.observations, time.time_ns())
                    data = types.serialize(message, FRAME_TYPE)
                encoded = time.monotonic_ns()
                frames.put(data)
                topic = "/regard/observations"
            else:
                motor = _motor(names, rng, t)
                before = time.monotonic_ns()
                if codec == "fast":
                    data = encode_motor(motor, time.time_ns())
                else:
                    data = types.serialize(motor_to_msg(types, motor, time.time_ns()), MOTOR_TYPE)
                encoded = time.monotonic_ns()
                motors.put(data)
                topic = "/regard/motor"
            counters[topic] += 1
            sent[(topic, counters[topic])] = (before, encoded)
        child.wait(timeout=120)
    finally:
        if child.poll() is None:
            child.kill()
            child.wait()
        transport.close()
    received: list[Any] = json.loads(result.read_text()) if result.exists() else []
    latencies: dict[str, list[float]] = {}
    for topic in ("/regard/observations", "/regard/motor"):
        latencies[topic], latencies[f"{topic} wire"] = [], []
    for topic, sequence, arrived, decoded in received:
        before, encoded = sent[(topic, sequence)]
        latencies[topic].append((decoded - before) / 1e3)
        latencies[f"{topic} wire"].append((arrived - encoded) / 1e3)
    lost = {t: counters[t] - len(latencies[t]) for t in ("/regard/observations", "/regard/motor")}
    seen = {(topic, sequence) for topic, sequence, _, _ in received}
    missing = sorted(k for k in sent if k not in seen)
    if missing:
        print(f"  lost (topic, sequence): {missing[:12]}{' ...' if len(missing) > 12 else ''}")
    latencies["lost"] = [float(lost["/regard/observations"]), float(lost["/regard/motor"])]
    return latencies


def in_process(seconds: float) -> dict[str, list[float]]:
    """Latencies (µs) of the same streams on the in-process bus (publish -> tap)."""
    from regard.animation.model import load_robot_model

    bus = Bus()
    arrived: list[tuple[str, int]] = []
    bus.tap(lambda e: arrived.append((e.topic, time.monotonic_ns())))
    names = load_robot_model("pepper").names
    rng = np.random.default_rng(0)
    latencies: dict[str, list[float]] = {"/regard/observations": [], "/regard/motor": []}
    start = time.monotonic()
    for t, kind in _schedule(seconds):
        delay = start + t - time.monotonic()
        if delay > 0:
            time.sleep(delay)
        payload: Any = _frame(rng, t) if kind == "frame" else _motor(names, rng, t)
        topic = "/regard/observations" if kind == "frame" else "/regard/motor"
        before = time.monotonic_ns()
        bus.publish(topic, t, payload)
        latencies[topic].append((arrived[-1][1] - before) / 1e3)
    return latencies


def _report(label: str, base: dict[str, list[float]], hop: dict[str, list[float]]) -> None:
    lost_frames, lost_motor = (int(v) for v in hop["lost"])
    print(f"  Zenoh hop with the {label}")
    for topic, name, lost in (
        ("/regard/observations", f"observations ({PEOPLE} people, {FPS:g} fps)", lost_frames),
        ("/regard/motor", f"motor frames ({MOTOR_HZ:g} Hz)", lost_motor),
    ):
        b50, b99 = _stats(base[topic])
        z50, z99 = _stats(hop[topic])
        sent = len(base[topic])
        print(f"    {name}")
        print(f"      in-process bus (baseline)  {b50:8.1f} / {b99:8.1f}")
        print(
            f"      Zenoh hop, other process   {z50:8.1f} / {z99:8.1f}  "
            f"({z50 / max(b50, 1e-9):.0f}x)"
        )
        w50, w99 = _stats(hop[f"{topic} wire"])
        print(f"      added by the hop           {z50 - b50:8.1f} / {z99 - b99:8.1f}")
        print(f"        of which Zenoh alone     {w50:8.1f} / {w99:8.1f}  (rest: CDR both ways)")
        print(f"      messages lost              {lost} of {sent}")


CODECS = {
    "fast": "hot-path CDR (regard.transport.fastcdr)",
    "rosbags": "general path (rosbags message objects and typestore)",
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seconds", type=float, default=10.0, help="wall seconds per run")
    parser.add_argument(
        "--codec",
        choices=("fast", "rosbags", "both"),
        default="fast",
        help="CDR on the hop: regard's hot path (default), rosbags' general path, or both in turn",
    )
    parser.add_argument(
        "--subscriber", nargs=4, metavar=("ENDPOINT", "N", "OUT", "CODEC"), help=argparse.SUPPRESS
    )
    args = parser.parse_args()
    logging.basicConfig(level=logging.ERROR)
    if args.subscriber:
        endpoint, n, out, codec = args.subscriber
        subscriber(endpoint, int(n), out, codec)
        return
    base = in_process(args.seconds)
    codecs = ("fast", "rosbags") if args.codec == "both" else (args.codec,)
    hops = {}
    for codec in codecs:
        with tempfile.TemporaryDirectory() as out:
            hops[codec] = zenoh_hop(args.seconds, Path(out), codec)
    print(
        f"transport latency, {args.seconds:g} s: {PEOPLE} people at {FPS:g} fps and motor frames "
        f"at {MOTOR_HZ:g} Hz together (µs: median / p99)"
    )
    for codec in codecs:
        _report(CODECS[codec], base, hops[codec])


if __name__ == "__main__":
    main()
