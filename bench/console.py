"""Console benchmark: the 100 Hz tick with and without a connected operator console.

Run as ``python -m bench.console [--cycles C --segment S] [--blocks B --seconds S]``, and
``python -m bench.console --connections N [--hold S]`` for the memory check. The load is the
same wall-clock session throughout (``sim:crowd``: ten people in view plus the seated
participant, the animation and robot loop at 100 Hz on its own thread). The figure is the tick's
wall duration (animation + robot step), its median and p99; the aim is within 5 % of the same
tick without a page, and no memory growth with a stalled page (a frozen browser tab: a socket
that completed the WebSocket handshake and never reads, its receive buffer kept small so the
server's sends block). A reading page is a WebSocket client in a process of its own, as a
browser is, decoding every update.

On a shared machine the tick itself drifts by more than the 5 % aimed at between runs, so one
pair of runs cannot judge it. Two designs, each with a bootstrap interval (seeded):

1. **Segmented** (the finer one): one session with the console served, whose page comes and
   goes: each cycle has a segment without a page, one with a page reading every update (10 Hz),
   one with a stalled page, and one with a reading page while the console works whenever its
   period is up instead of in the tick's slack (``anytime``: how the console worked before
   :class:`regard.runtime.slack.TickSlack`), in turn forwards and backwards (ABCD DCBA ...),
   so a drift slower than a cycle falls on every arm alike. The ratio of the pooled median
   (and p99) of the ticks with a page to those without, with a percentile-bootstrap interval
   that resamples whole cycles; how late the ticks started (p99, and the share later than
   1 ms: what working in the slack avoids); the resident memory over each arm's segments.
2. **Blocks**: separate sessions without a console (baseline), with a page and with a stalled
   page, interleaved the same way (block 1: baseline, console, stalled; block 2: backwards...),
   each paired with the baseline of its block: the geometric mean of the per-block ratios with
   a percentile-bootstrap interval over the blocks. This one also prices the console's server
   being there at all, and reports the tick's CPU time on its own thread, its start lateness,
   the updates sent and missed, the console's CPU time per update (sampling the bus, the scene
   view, JSON) and each run's resident memory at start and end.
3. **Memory** (``--connections``): pages that come and go, then one stalled page held for
   ``--hold`` seconds, with Python's own allocations (``tracemalloc``) beside the resident
   memory, which tells a leak from the allocator keeping freed pages.

A verdict reads each interval against 0.95-1.05: ``within`` (wholly inside), ``not slower``
(the upper bound inside), ``slower`` or ``faster`` (wholly outside, on that side) or
``undecided`` (more cycles or blocks narrow it).
"""

from __future__ import annotations

import argparse
import base64
import logging
import math
import os
import signal
import socket
import statistics
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from typing import Any

import numpy as np
import numpy.typing as npt

from regard.console.launch import serve_session
from regard.runtime.config import SessionConfig
from regard.runtime.session import Session


def _rss_mib() -> float:
    with open("/proc/self/status", encoding="ascii") as status:
        for line in status:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    return float("nan")


def _quantile(values: list[float], q: int) -> float:
    """The ``q``-th percentile of ``values``; NaN with fewer than two."""
    if len(values) < 2:
        return float("nan")
    return statistics.quantiles(values, n=100)[q - 1]


def _timed(
    step: Callable[[float], None], durations: list[float], cpu: list[float]
) -> Callable[[float], None]:
    def run(t: float) -> None:
        start, start_cpu = time.perf_counter(), time.thread_time()
        step(t)
        durations.append(time.perf_counter() - start)
        cpu.append(time.thread_time() - start_cpu)

    return run


class Reader:
    """A page that reads every update: a WebSocket client in a process of its own, as a
    browser is (in the session's process its frame parsing and JSON decoding would share the
    interpreter with the tick it is meant to measure)."""

    def __init__(self, port: int) -> None:
        self._process = subprocess.Popen(
            [sys.executable, "-m", "bench.console_page", str(port)],
            stdout=subprocess.PIPE,
            text=True,
            cwd=os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
        )
        assert self._process.stdout is not None
        line = self._process.stdout.readline()  # "connected" once the history has arrived
        if line.strip() != "connected":
            self._process.kill()
            raise RuntimeError(f"the page did not connect: {line!r}")
        self.received = 0

    def close(self) -> None:
        """Close the page; :attr:`received` is then the updates it read."""
        self._process.send_signal(signal.SIGTERM)
        out, _ = self._process.communicate(timeout=10.0)
        self.received = int(out.split()[-1]) if out.split() else 0


class StalledPage:
    """A page that completes the WebSocket handshake and never reads again."""

    def __init__(self, port: int) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
        self.sock.connect(("127.0.0.1", port))
        key = base64.b64encode(os.urandom(16)).decode()
        self.sock.sendall(
            (
                f"GET /ws HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nUpgrade: websocket\r\n"
                f"Connection: Upgrade\r\nSec-WebSocket-Key: {key}\r\n"
                "Sec-WebSocket-Version: 13\r\n\r\n"
            ).encode()
        )
        reply = b""
        while b"\r\n\r\n" not in reply:
            reply += self.sock.recv(1)
        if b" 101 " not in reply.split(b"\r\n", 1)[0]:
            raise RuntimeError(f"handshake refused: {reply[:80]!r}")

    def close(self) -> None:
        self.sock.close()


def run(kind: str, seconds: float) -> dict[str, Any]:
    """One wall-clock session with ``kind`` of console: its tick figures."""
    config = SessionConfig(
        source="sim:crowd", policy="heuristic", duration_s=seconds, clock="wall", record=False
    )
    session = Session(config)
    durations: list[float] = []
    cpu: list[float] = []
    starts: list[float] = []
    animation_step = session.animation.step
    robot_step = session.robot_stage.step

    def animation(t: float) -> None:
        starts.append(session.clock.now() - t)
        animation_step(t)

    session.animation.step = _timed(animation, durations, cpu)  # type: ignore[method-assign,assignment]
    session.robot_stage.step = _timed(robot_step, durations, cpu)  # type: ignore[method-assign,assignment]
    server: Any = None
    client: Reader | StalledPage | None = None
    update_cpu: list[float] = []
    try:
        if kind != "baseline":
            server = serve_session(session, port=0, rate_hz=10.0)
            broadcast = server.app._broadcast

            def timed_broadcast() -> None:
                start = time.thread_time()
                broadcast()
                update_cpu.append(time.thread_time() - start)

            server.app._broadcast = timed_broadcast
            client = Reader(server.port) if kind == "console" else StalledPage(server.port)
        rss_start = _rss_mib()
        summary = session.run()
        rss_end = _rss_mib()
    finally:
        if client is not None:
            client.close()
        if server is not None:
            server.stop()
    ticks = [a + b for a, b in zip(durations[0::2], durations[1::2], strict=False)]
    ticks_cpu = [a + b for a, b in zip(cpu[0::2], cpu[1::2], strict=False)]
    result = {
        "kind": kind,
        "ticks": len(ticks),
        "median_ms": 1e3 * _quantile(ticks, 50),
        "p99_ms": 1e3 * _quantile(ticks, 99),
        "cpu_median_ms": 1e3 * _quantile(ticks_cpu, 50),
        "late_p99_ms": 1e3 * _quantile(starts, 99),
        "misses": summary.deadline_misses,
        "rss_start": rss_start,
        "rss_end": rss_end,
        "sent": server.app.feed.samples if server else 0,
        "missed": server.app.dropped if server else 0,
        "received": getattr(client, "received", 0),
        "update_cpu_ms": 1e3 * statistics.median(update_cpu) if update_cpu else float("nan"),
    }
    return result


def block_order(block: int) -> tuple[str, ...]:
    """The runs of block ``block`` (0-based), in order: forwards, then backwards, in turn.

    Examples
    --------
    >>> block_order(0), block_order(1)
    (('baseline', 'console', 'stalled'), ('stalled', 'console', 'baseline'))
    """
    kinds = KINDS if block % 2 == 0 else KINDS[::-1]
    return tuple(kinds)


KINDS = ("baseline", "console", "stalled")


def geometric_mean(values: npt.NDArray[np.float64]) -> float:
    """exp of the mean log: the mean of ratios that treats 0.9x and 1/0.9x alike."""
    return float(np.exp(np.mean(np.log(values))))


def bootstrap_interval(
    ratios: list[float], rng: np.random.Generator, resamples: int = 10_000, level: float = 0.95
) -> tuple[float, float, float]:
    """The geometric mean of paired ratios and its percentile-bootstrap interval over blocks.

    Returns ``(mean, low, high)``; with one block the interval is that block's ratio.

    Examples
    --------
    >>> bootstrap_interval([1.0, 1.0, 1.0], np.random.default_rng(0))
    (1.0, 1.0, 1.0)
    """
    values = np.asarray(ratios, dtype=float)
    if values.size == 0 or not np.all(np.isfinite(values) & (values > 0)):
        return math.nan, math.nan, math.nan
    mean = geometric_mean(values)
    picks = rng.integers(0, values.size, size=(resamples, values.size))
    means = np.exp(np.log(values)[picks].mean(axis=1))
    tail = (1.0 - level) / 2.0
    low, high = np.quantile(means, [tail, 1.0 - tail])
    return mean, float(low), float(high)


def verdict(low: float, high: float, tolerance: float = 0.05) -> str:
    """Where the interval lies against 1 ± ``tolerance``: ``within`` (both bounds inside),
    ``not slower`` (the upper bound inside, the lower below: no slowdown beyond the tolerance,
    though the drift hides how much faster it may be), ``slower`` or ``faster`` (wholly beyond
    the tolerance on that side) or ``undecided``.

    Examples
    --------
    >>> verdict(0.97, 1.04), verdict(0.9, 1.02), verdict(1.06, 1.2), verdict(0.8, 0.9)
    ('within', 'not slower', 'slower', 'faster')
    >>> verdict(0.99, 1.08)
    'undecided'
    """
    if 1.0 - tolerance <= low and high <= 1.0 + tolerance:
        return "within"
    if low > 1.0 + tolerance:
        return "slower"
    if high < 1.0 - tolerance:
        return "faster"
    if high <= 1.0 + tolerance:
        return "not slower"
    return "undecided"


ARMS = ("none", "page", "stalled", "anytime")
"""The arms of a segmented run: no page, a page reading every update, a stalled page, and a
reading page with the console working whenever its period is up rather than in the tick's
slack (how it worked before; what the slack buys)."""


def run_memory(connections: int, hold_s: float, every: int = 10) -> dict[str, Any]:
    """Whether pages that come and go, or one that stalls for long, grow the session's memory.

    One wall-clock session with the console served, its plot history cut to 10 s and full
    before the first reading (a history still filling would grow memory whatever the pages
    do): ``connections`` reading pages connect, read for 0.5 s and leave, one after the other,
    then as many stalled pages; then ``hold_s`` with no page, and ``hold_s`` with one stalled
    page held. Python's own allocations (``tracemalloc``, after a collection) and the
    resident memory are read every ``every`` connections and every 10 s of the holds: memory
    held by Python objects tells a leak from the allocator keeping pages it has freed (the
    resident figure alone cannot).

    Returns ``{"page": [...], "stalled": [...], "none": [...], "hold": [...]}``, each a list
    of ``(connections or seconds, traced MiB, resident MiB)``.
    """
    import gc
    import tracemalloc

    config = SessionConfig(source="sim:crowd", policy="heuristic",
                           duration_s=3600.0, clock="wall", record=False)  # fmt: skip
    session = Session(config)
    server = serve_session(session, port=0, rate_hz=10.0)
    thread = threading.Thread(target=session.run, daemon=True)
    server.app.feed.history_s = 10.0
    readings: dict[str, list[tuple[float, float, float]]] = {
        kind: [] for kind in ("page", "stalled", "none", "hold")
    }

    def read(kind: str, at: float) -> None:
        gc.collect()
        traced = tracemalloc.get_traced_memory()[0] / 2**20
        readings[kind].append((at, traced, _rss_mib()))

    def hold(kind: str) -> None:
        start = time.perf_counter()
        read(kind, 0.0)
        while (elapsed := time.perf_counter() - start) < hold_s:
            time.sleep(min(10.0, hold_s - elapsed))
            read(kind, time.perf_counter() - start)

    try:
        thread.start()
        time.sleep(12.0)  # the 10-s history full
        Reader(server.port).close()  # the first page's one-off allocations (imports, caches)
        StalledPage(server.port).close()
        tracemalloc.start()
        for kind in ("page", "stalled"):
            read(kind, 0)
            for k in range(1, connections + 1):
                page = Reader(server.port) if kind == "page" else StalledPage(server.port)
                time.sleep(0.5)
                page.close()
                if k % every == 0 or k == connections:
                    read(kind, k)
        hold("none")
        stalled = StalledPage(server.port)
        hold("hold")
        stalled.close()
    finally:
        tracemalloc.stop()
        session.stop()
        thread.join(10.0)
        server.stop()
    return readings


def run_segments(cycles: int, segment_s: float, skip_s: float = 0.25) -> dict[str, Any]:
    """One wall-clock session with the console served, whose page comes and goes: each cycle
    has a segment of ``segment_s`` with no page, one with a reading page and one with a stalled
    page (in turn forwards and backwards), so that the machine's drift, slower than a cycle,
    falls on every arm alike. Ticks are assigned to the segment they start in; the first
    ``skip_s`` of a segment (the page connecting) is left out.

    Returns the tick durations per arm and cycle (``ticks[arm][cycle]``, s), their CPU time on
    the tick's thread (``cpu[arm][cycle]``, s), how late each tick started after it was due
    (``late[arm][cycle]``, s) and, per arm, the
    growth of the resident memory over its segments, from just before its page connected to
    just after it left, summed (``growth_mib[arm]``, MiB).
    """
    config = SessionConfig(  # stopped when the segments are done, however long pages take
        source="sim:crowd", policy="heuristic", duration_s=3600.0, clock="wall", record=False
    )
    session = Session(config)
    stamped: list[tuple[float, float, float, float]] = []
    pending: list[float] = []
    animation_step = session.animation.step
    robot_step = session.robot_stage.step

    def animation(t: float) -> None:
        late = session.clock.now() - t
        start, start_cpu = time.perf_counter(), time.thread_time()
        animation_step(t)
        pending.extend((start, start_cpu, late))

    def robot(t: float) -> None:
        robot_step(t)
        if len(pending) == 3:
            start, start_cpu, lag = pending
            cpu = time.thread_time() - start_cpu
            stamped.append((start, time.perf_counter() - start, lag, cpu))
        pending.clear()

    session.animation.step = animation  # type: ignore[method-assign]
    session.robot_stage.step = robot  # type: ignore[method-assign]
    server = serve_session(session, port=0, rate_hz=10.0)
    thread = threading.Thread(target=session.run, daemon=True)
    segments: list[tuple[str, int, float, float]] = []
    growth = dict.fromkeys(ARMS, 0.0)
    try:
        thread.start()
        time.sleep(2.0)  # the session and the console under way
        for cycle in range(cycles):
            for arm in ARMS if cycle % 2 == 0 else ARMS[::-1]:
                before = _rss_mib()
                client: Reader | StalledPage | None = None
                server.app.slack = None if arm == "anytime" else session.slack
                if arm in ("page", "anytime"):
                    client = Reader(server.port)
                elif arm == "stalled":
                    client = StalledPage(server.port)
                start = time.perf_counter()
                time.sleep(segment_s)
                segments.append((arm, cycle, start + skip_s, time.perf_counter()))
                if client is not None:
                    client.close()
                growth[arm] += _rss_mib() - before
    finally:
        session.stop()
        thread.join(10.0)
        server.stop()
    ticks: dict[str, list[list[float]]] = {arm: [[] for _ in range(cycles)] for arm in ARMS}
    late: dict[str, list[list[float]]] = {arm: [[] for _ in range(cycles)] for arm in ARMS}
    cpu: dict[str, list[list[float]]] = {arm: [[] for _ in range(cycles)] for arm in ARMS}
    for arm, cycle, begin, end in segments:
        ticks[arm][cycle] = [d for t, d, _, _ in stamped if begin <= t < end]
        late[arm][cycle] = [lag for t, _, lag, _ in stamped if begin <= t < end]
        cpu[arm][cycle] = [c for t, _, _, c in stamped if begin <= t < end]
    return {"ticks": ticks, "late": late, "cpu": cpu, "growth_mib": growth,
            "sent": server.app.feed.samples, "missed": server.app.dropped}  # fmt: skip


def _pooled(ticks: list[list[float]], picks: npt.NDArray[np.intp]) -> npt.NDArray[np.float64]:
    return np.concatenate([np.asarray(ticks[k], dtype=float) for k in picks])


def cluster_ratio(
    arm: list[list[float]],
    base: list[list[float]],
    q: float,
    rng: np.random.Generator,
    resamples: int = 2000,
    level: float = 0.95,
) -> tuple[float, float, float]:
    """The ratio of the ``q`` quantile of ``arm``'s ticks to ``base``'s, pooled over cycles,
    with a percentile-bootstrap interval that resamples whole cycles (a cycle's two arms
    together, so the pairing is kept). Returns ``(ratio, low, high)``.

    Examples
    --------
    >>> same = [[1.0, 2.0, 3.0]] * 4
    >>> cluster_ratio(same, same, 0.5, np.random.default_rng(0), resamples=50)
    (1.0, 1.0, 1.0)
    """
    cycles = len(base)
    everything = np.arange(cycles)
    ratio = float(
        np.quantile(_pooled(arm, everything), q) / np.quantile(_pooled(base, everything), q)
    )
    ratios = np.empty(resamples)
    for i in range(resamples):
        picks = rng.integers(0, cycles, size=cycles)
        ratios[i] = np.quantile(_pooled(arm, picks), q) / np.quantile(_pooled(base, picks), q)
    tail = (1.0 - level) / 2.0
    low, high = np.quantile(ratios, [tail, 1.0 - tail])
    return ratio, float(low), float(high)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--cycles", type=int, default=120, help="cycles of the segmented run")
    parser.add_argument("--segment", type=float, default=1.5, help="seconds per segment")
    parser.add_argument("--seconds", type=float, default=6.0, help="wall seconds per block run")
    parser.add_argument("--blocks", type=int, default=6, help="blocks of the three runs")
    parser.add_argument("--seed", type=int, default=0, help="seed of the bootstraps")
    parser.add_argument(
        "--connections",
        type=int,
        default=0,
        help="pages of each kind that come and go for the memory check (0: none)",
    )
    parser.add_argument(
        "--hold",
        type=float,
        default=60.0,
        help="seconds one stalled page is held in the memory check",
    )
    args = parser.parse_args()
    logging.basicConfig(level=logging.ERROR)
    rng = np.random.default_rng(args.seed)
    if args.connections > 0:
        memory = run_memory(args.connections, args.hold)
        print(
            f"3. memory: {args.connections} reading pages, then as many stalled pages, coming "
            f"and going; then {args.hold:g} s without a page ('none') and {args.hold:g} s with "
            "one stalled page held ('hold') (MiB: Python's own allocations, tracemalloc | "
            "resident)"
        )
        for kind, unit in (("page", "pages"), ("stalled", "pages"), ("none", "s"), ("hold", "s")):
            print(f"  {kind:<8} " + "  ".join(
                f"{at:g} {unit}: {traced:.2f} | {rss:.1f}" for at, traced, rss in memory[kind]
            ))  # fmt: skip
        return
    segmented = run_segments(args.cycles, args.segment)
    ticks = segmented["ticks"]
    late = segmented["late"]
    print(
        f"1. one session, the console served, its page coming and going: {args.cycles} cycles "
        f"of {args.segment:g} s without a page, with a page (another process), with a stalled "
        "page, and with a page while the console works whenever its period is up ('anytime')"
    )
    for arm in ARMS:
        pooled = _pooled(ticks[arm], np.arange(args.cycles))
        lags = _pooled(late[arm], np.arange(args.cycles))
        print(
            f"  {arm:<8} {pooled.size:>6} ticks  median {1e3 * np.median(pooled):.4f} ms  "
            f"p99 {1e3 * np.quantile(pooled, 0.99):.4f} ms  started late: p99 "
            f"{1e3 * np.quantile(lags, 0.99):.3f} ms, over 1 ms {np.mean(lags > 1e-3):.4f}"
        )
    cpu = segmented["cpu"]
    for arm in ARMS[1:]:
        for label, q, figure in (("median", 0.5, ticks), ("p99", 0.99, ticks),
                                 ("cpu med", 0.5, cpu)):  # fmt: skip
            ratio, low, high = cluster_ratio(figure[arm], figure["none"], q, rng)
            print(
                f"  {arm:<8} tick {label:<7} {ratio:.3f}x the no-page segments  "
                f"[{low:.3f}, {high:.3f}] (95 %, cycles resampled)  {verdict(low, high)}"
            )
    growth = segmented["growth_mib"]
    print(
        "  resident memory grown over all the segments of an arm: "
        + ", ".join(f"{arm} {growth[arm]:+.1f} MiB" for arm in ARMS)
        + f"; updates sent {segmented['sent']}, missed by slow pages {segmented['missed']}"
    )
    print()
    if args.blocks < 1:
        return
    run("console", min(args.seconds, 2.0))  # warm-up (imports, caches, first server): not kept
    blocks: list[dict[str, dict[str, Any]]] = []
    for block in range(args.blocks):
        blocks.append({kind: run(kind, args.seconds) for kind in block_order(block)})
    print(
        f"2. separate sessions without a console, with a page, with a stalled page: "
        f"{args.blocks} interleaved blocks of {args.seconds:g} s runs"
    )
    print(
        f"{'block':<6}{'run':<10}{'ticks':>7}{'median ms':>11}{'p99 ms':>9}{'x base':>8}"
        f"{'x base p99':>11}{'cpu med ms':>11}{'late p99 ms':>12}{'misses':>7}"
        f"{'RSS MiB start/end':>19}{'sent/missed/read':>18}{'CPU ms/update':>14}"
    )
    for k, runs in enumerate(blocks):
        b = runs["baseline"]
        for kind in block_order(k):
            r = runs[kind]
            print(
                f"{k + 1:<6}{kind:<10}{r['ticks']:>7}{r['median_ms']:>11.4f}{r['p99_ms']:>9.4f}"
                f"{r['median_ms'] / b['median_ms']:>8.3f}{r['p99_ms'] / b['p99_ms']:>11.3f}"
                f"{r['cpu_median_ms']:>11.4f}{r['late_p99_ms']:>12.3f}{r['misses']:>7}"
                f"{r['rss_start']:>10.1f}/{r['rss_end']:<8.1f}"
                f"{r['sent']:>8}/{r['missed']}/{r['received']}{r['update_cpu_ms']:>14.3f}"
            )
    base_growth = max(r["baseline"]["rss_end"] - r["baseline"]["rss_start"] for r in blocks)
    print("geometric mean of the per-block ratios to the baseline, 95 % bootstrap interval:")
    for kind in ("console", "stalled"):
        for figure in ("median_ms", "p99_ms", "cpu_median_ms"):
            ratios = [r[kind][figure] / r["baseline"][figure] for r in blocks]
            mean, low, high = bootstrap_interval(ratios, rng)
            print(
                f"  {kind:<8} tick {figure[:-3].replace('_', ' '):<10} {mean:.3f}x  "
                f"[{low:.3f}, {high:.3f}]  {verdict(low, high)}"
            )
        growth = max(r[kind]["rss_end"] - r[kind]["rss_start"] for r in blocks)
        cpu = statistics.median(r[kind]["update_cpu_ms"] for r in blocks)
        print(
            f"  {kind:<8} largest RSS growth in a run {growth:+.1f} MiB (baseline's "
            f"{base_growth:+.1f} MiB); console CPU {cpu:.3f} ms per update"
        )


if __name__ == "__main__":
    main()
