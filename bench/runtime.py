"""Runtime benchmark: a 10-minute simulated session with 10 people, and the loop on a wall clock.

Run as ``python -m bench.runtime [--minutes M] [--wall-seconds S] [--speed K]``; the default
run (4 minutes of session, about a minute on the shared 2-core machine) keeps within the
benchmark budget, ``--minutes 10`` gives the issue's 10-minute figure.

1. **Simulated clock**: the whole system (``sim:crowd``: ten people walking through the
   camera's view at all times, plus the seated participant the policy modulates) for
   ``--minutes`` of session time, recorded. Figures: wall time, simulated-to-wall ratio, wall
   time per stage, peak memory (RSS) and recording size. Baselines measured in the same run:
   real time (ratio 1), the simulator's own stages (the cost of making the world, which a
   real camera would not have), and the resident memory before the session. 002's dialogue
   stage (comfort, intention, dialogue manager) is set against the engagement HMM's stage
   (``detection``), which sees the same frames.
2. **Wall clock**: ``--wall-seconds`` of the same session on a wall clock running ``--speed``
   times real time, so every 10 ms animation tick has 10/speed ms of wall time: animation
   deadline misses (ticks that started more than one period late), against the ticks run;
   baseline: the same wall-clock run without 002's dialogue stage.
"""

from __future__ import annotations

import argparse
import logging
import resource
import tempfile
import time
from pathlib import Path

from regard.runtime.config import SessionConfig
from regard.runtime.session import Session


def _rss_mib() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def simulated(minutes: float, out: Path) -> None:
    """The simulated session of ``minutes`` with ten people in view."""
    baseline_rss = _rss_mib()
    cfg = SessionConfig(
        source="sim:crowd",
        policy="heuristic",
        duration_s=60.0 * minutes,
        goals=((0.0, "low"), (20.0 * minutes, "medium"), (40.0 * minutes, "high")),
        out_dir=str(out),
    )
    session = Session(cfg)
    start = time.perf_counter()
    summary = session.run()
    wall = time.perf_counter() - start
    peak = _rss_mib()
    health = session.supervisor.health
    world = health["scene"].busy_s + health["source"].busy_s
    ratio = summary.duration_s / wall
    size = summary.recording.stat().st_size / 2**20 if summary.recording else 0.0
    print(
        f"simulated session: {summary.duration_s:.0f} s, {len(summary.people)} people seen, "
        f"{sum(summary.messages.values())} messages"
    )
    print(f"  wall time            {wall:8.1f} s")
    print(f"  sim-to-wall ratio    {ratio:8.1f} x  (baseline real time 1.0 x: {ratio:.1f}x)")
    print(
        f"  simulator stages     {world:8.1f} s  (baseline: the world; whole system "
        f"{wall / max(world, 1e-9):.2f}x the world's cost)"
    )
    for name, h in health.items():
        print(
            f"    {name:<12} {h.busy_s:7.2f} s in {h.steps:6d} steps, "
            f"mean {1e3 * h.busy_s / max(h.steps, 1):6.3f} ms, max {1e3 * h.max_step_s:6.1f} ms"
        )
    print(
        f"  peak memory (RSS)    {peak:8.0f} MiB (baseline before the session "
        f"{baseline_rss:.0f} MiB: {peak / baseline_rss:.2f}x)"
    )
    if "dialogue" in health:
        dialogue, hmm = health["dialogue"].busy_s, health["detection"].busy_s
        print(
            f"  002 dialogue stage   {dialogue:8.2f} s  (baseline the engagement HMM "
            f"{hmm:.2f} s on the same frames: {dialogue / max(hmm, 1e-9):.2f}x); "
            f"{summary.conversations} conversations, "
            f"{sum(summary.dialogue.values())} lines said, "
            f"{summary.speech.get('dropped', 0)} dropped"
        )
    print(f"  recording            {size:8.1f} MiB, dropped messages {summary.dropped}")


def wall(seconds: float, speed: float, *, dialogue: bool = True) -> float:
    """The same loop on a wall clock, deadlines ``speed`` times tighter than real time; returns
    the share of animation ticks missed."""
    cfg = SessionConfig(
        source="sim:crowd",
        policy="heuristic",
        duration_s=seconds,
        clock="wall",
        speed=speed,
        record=False,
        dialogue=dialogue,
    )
    session = Session(cfg)
    start = time.perf_counter()
    summary = session.run()
    elapsed = time.perf_counter() - start
    ticks = summary.ticks.get("robot", 0)
    misses = summary.deadline_misses
    period_ms = 1e3 / cfg.animation_hz / speed
    share = misses / max(ticks + misses, 1)
    print(
        f"wall clock at {speed:g}x real time ({period_ms:.2f} ms per animation tick), "
        f"dialogue {'on' if dialogue else 'off'}: "
        f"{summary.duration_s:.0f} s of session in {elapsed:.1f} s"
    )
    print(f"  animation deadline misses {misses} of {ticks + misses} ticks ({100 * share:.2f} %)")
    return share


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--minutes", type=float, default=4.0, help="simulated session length")
    parser.add_argument("--wall-seconds", type=float, default=20.0, help="wall-clock run length")
    parser.add_argument("--speed", type=float, default=4.0, help="wall-clock speed-up")
    args = parser.parse_args()
    logging.basicConfig(level=logging.ERROR)
    with tempfile.TemporaryDirectory() as out:
        simulated(args.minutes, Path(out))
    print(flush=True)
    baseline = wall(args.wall_seconds, args.speed, dialogue=False)
    share = wall(args.wall_seconds, args.speed)
    print(
        f"  misses with the dialogue {100 * share:.2f} % against {100 * baseline:.2f} % "
        f"without it (baseline): {share / baseline if baseline else float('inf'):.2f}x"
    )


if __name__ == "__main__":
    main()
