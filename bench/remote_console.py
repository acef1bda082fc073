"""Remote console benchmark: how long a robot stop takes from a console on another process.

Run as ``python -m bench.remote_console [--commands N]``. A session process (the simulated
seated scene with its :class:`~regard.console.relay.ConsoleRelay`, on loopback Zenoh) answers
``N`` robot stops and releases (default 200) sent by this process as a remote console does
(:class:`~regard.console.remote_feed.RemoteControls`: one query each, answered once the session
has carried it out). Each is timed from the call to the acknowledgement. **Baseline, same
run**: the same commands on a session in this process through
:class:`~regard.runtime.control.SessionControls`, as the local console calls them. Printed: the
median and p99 of each, the time the hop adds, and the ratio.
"""

from __future__ import annotations

import argparse
import logging
import socket
import subprocess
import sys
import time

import numpy as np


def _session() -> object:
    from regard.runtime.config import SessionConfig
    from regard.runtime.session import Session

    return Session(SessionConfig(source="sim:seated", record=False, policy="heuristic", seed=0))


def serve(endpoint: str) -> None:
    """The session process: a session and its relay, answering until stdin closes."""
    from regard.console.relay import ConsoleRelay
    from regard.transport.zenoh_transport import ZenohConfig, ZenohTransport

    session = _session()
    transport = ZenohTransport(ZenohConfig(listen=(endpoint,), node_name="bench_session"))
    relay = ConsoleRelay(session, transport, node="bench")  # type: ignore[arg-type]
    print("ready", flush=True)
    sys.stdin.read()
    relay.close()
    transport.close()


def _timed(calls: list[object], n: int) -> dict[str, list[float]]:
    """Latency (µs) of each of ``n`` rounds of robot stop and release."""
    stop, release = calls
    out: dict[str, list[float]] = {"robot_stop": [], "robot_release": []}
    for _ in range(n):
        for name, call in (("robot_stop", stop), ("robot_release", release)):
            before = time.perf_counter_ns()
            call()  # type: ignore[operator]
            out[name].append((time.perf_counter_ns() - before) / 1e3)
    return out


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--commands", type=int, default=200, help="robot stops (and releases)")
    parser.add_argument("--serve", metavar="ENDPOINT", help=argparse.SUPPRESS)
    args = parser.parse_args()
    logging.basicConfig(level=logging.ERROR)
    if args.serve:
        serve(args.serve)
        return
    from regard.console.remote_feed import RemoteControls
    from regard.runtime.control import SessionControls
    from regard.transport.zenoh_transport import ZenohConfig, ZenohTransport

    local = SessionControls(_session())  # type: ignore[arg-type]
    base = _timed([local.robot_stop, local.robot_release], args.commands)
    endpoint = f"tcp/127.0.0.1:{_free_port()}"
    child = subprocess.Popen(
        [sys.executable, "-m", "bench.remote_console", "--serve", endpoint],
        stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        assert child.stdout is not None and child.stdin is not None
        if child.stdout.readline().strip() != "ready":
            raise RuntimeError("the session process did not start")
        with ZenohTransport(ZenohConfig(connect=(endpoint,), node_name="bench_console")) as zt:
            remote = RemoteControls(zt, "bench", timeout_s=5.0)
            deadline = time.monotonic() + 30
            while True:  # until the session's queryable is reachable
                try:
                    remote.robot_release()
                    break
                except Exception:
                    if time.monotonic() > deadline:
                        raise
                    time.sleep(0.1)
            hop = _timed([remote.robot_stop, remote.robot_release], args.commands)
        child.stdin.close()
        child.wait(timeout=30)
    finally:
        if child.poll() is None:
            child.kill()
            child.wait()
    print(f"console commands, {args.commands} of each (µs: median / p99)")
    for name in ("robot_stop", "robot_release"):
        b50, b99 = float(np.median(base[name])), float(np.percentile(base[name], 99))
        z50, z99 = float(np.median(hop[name])), float(np.percentile(hop[name], 99))
        print(f"  {name}")
        print(f"    local console (baseline)   {b50:8.1f} / {b99:8.1f}")
        print(
            f"    remote console, Zenoh      {z50:8.1f} / {z99:8.1f}  ({z50 / max(b50, 1e-9):.0f}x)"
        )
        print(f"    added by the hop           {z50 - b50:8.1f} / {z99 - b99:8.1f}")


if __name__ == "__main__":
    main()
