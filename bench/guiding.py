"""Guided trips in ``sim:shop``: does the robot notice a person who stops following, and how fast?

For each seed a ``sim:shop`` session (75 s, the heuristic policy) in which the first customer the
robot greets asks "where are the batteries?" 3 s after the greeting (a recogniser that listens
for it); half the followers give up (``FollowConfig(give_up_prob=0.5)``, 3-12 s after setting
off). Truth: whether the follower gave up before the trip ended (the scene's
:class:`regard.sim.following.Follow`). Figures:

1. the guide's verdict (``GuidedRoute.followed``) against the truth: trips judged right, missed
   give-ups, false alarms (a wait for someone who was following);
2. detection latency: from the give-up to the robot's ``waiting``, s;
3. the followers' lag while followed, m;
4. baseline, measured on the same recordings: a distance-only check (not following once they are
   out of view or farther than 3 m for 3 s, the guide's thresholds without 002's engagement HMM);
   its latency and false alarms, and the ratio of the latencies.

Run: ``.venv/bin/python -m bench.guiding [SEEDS]`` (default 16 seeds).
"""

from __future__ import annotations

import math
import statistics
import sys
import time
from dataclasses import dataclass
from typing import Any

from regard.dialogue.speech.base import HeardUtterance
from regard.runtime.bus import Envelope
from regard.runtime.config import SessionConfig
from regard.runtime.dialogue_stage import DialogueStage
from regard.runtime.guiding_stage import GuidedRoute
from regard.runtime.session import Session
from regard.sim.following import Follow, FollowConfig

LOST_AFTER_S, MAX_DISTANCE_M = 3.0, 3.0  # GuideConfig's defaults


class AskAfterGreeting:
    """A recogniser that hears "where are the batteries" 3 s after the robot's first greeting
    (from ``/speech``), attributed by the session (to the person being engaged)."""

    def __init__(self, session: Session, text: str = "where are the batteries") -> None:
        self._speech = session.bus.subscribe("/speech", maxlen=256)
        self.text = text
        self._at: float | None = None
        self._done = False

    def poll(self, t: float) -> list[HeardUtterance]:
        for envelope in self._speech.drain():
            record = envelope.payload
            if self._at is None and record.intent.startswith("greeting"):
                self._at = record.t + 3.0
        if self._done or self._at is None or t < self._at:
            return []
        self._done = True
        return [HeardUtterance(self.text, self._at - 1.0, self._at, 1.0, None)]

    def voice_active(self, t: float) -> bool:
        return self._at is not None and not self._done and self._at - 1.0 <= t < self._at

    def close(self) -> None:
        """Nothing to release."""


@dataclass
class Trip:
    seed: int
    route: GuidedRoute
    gave_up_t: float | None
    waiting_t: float | None
    baseline_t: float | None


def _distance_only(distances: list[tuple[float, float | None]], start: float) -> float | None:
    """When a distance-only check first says "not following" after ``start``: out of view or
    beyond ``MAX_DISTANCE_M`` for ``LOST_AFTER_S``."""
    lost_since: float | None = None
    for t, d in distances:
        if t < start:
            continue
        if d is None or not math.isfinite(d) or d > MAX_DISTANCE_M:
            lost_since = t if lost_since is None else lost_since
            if t - lost_since >= LOST_AFTER_S:
                return t
        else:
            lost_since = None
    return None


def run_seed(seed: int, follow: FollowConfig) -> Trip | None:
    cfg = SessionConfig(
        source="sim:shop", policy="heuristic", duration_s=75.0, seed=seed, record=False
    )
    session = Session(cfg)
    dialogue = next(s for s in session.stages if isinstance(s, DialogueStage))
    dialogue.recognizer = AskAfterGreeting(session)
    scene: Any = next(s for s in session.stages if s.name == "scene").scene  # type: ignore[attr-defined]
    scene.follow_config = follow
    follows: list[Follow] = []
    original = scene.guide

    def guide(person_id: str) -> Follow | None:
        found: Follow | None = original(person_id)
        if found is not None:
            follows.append(found)
        return found

    scene.guide = guide
    distances: list[tuple[float, float | None]] = []
    waits: list[float] = []
    guided: list[str] = []

    def tap(envelope: Envelope) -> None:
        if envelope.topic == "/guiding":
            event = envelope.payload
            if event.state == "started":
                guided.append(event.person_id)
            elif event.state == "waiting":
                waits.append(event.t)
        elif envelope.topic == "/attention" and guided:
            seen = {p.person_id: p.distance_m for p in envelope.payload.people if p.present}
            distances.append((envelope.payload.t, seen.get(guided[-1])))

    session.bus.tap(tap)
    summary = session.run()
    if not summary.routes or not follows or summary.routes[0].outcome == "unfinished":
        return None  # nobody greeted, or the session ended before the trip did
    route = summary.routes[0]
    gave_up = follows[0].give_up_t if follows[0].give_up_t <= route.end_t else None
    after = gave_up if gave_up is not None else route.start_t
    waiting = next((t for t in waits if route.start_t <= t <= route.end_t), None)
    baseline = _distance_only(
        [(t, d) for t, d in distances if t <= route.end_t + LOST_AFTER_S], after
    )
    return Trip(seed, route, gave_up, waiting, baseline)


def main() -> None:
    seeds = int(sys.argv[1]) if len(sys.argv) > 1 else 16
    follow = FollowConfig(give_up_prob=0.5)
    started = time.perf_counter()
    trips = [trip for seed in range(seeds) if (trip := run_seed(seed, follow)) is not None]
    wall = time.perf_counter() - started
    print(f"guided trips in sim:shop: {len(trips)} of {seeds} seeds ({wall:.0f} s wall)")
    gave_up = [t for t in trips if t.gave_up_t is not None]
    kept = [t for t in trips if t.gave_up_t is None]
    right = sum((t.gave_up_t is None) == t.route.followed for t in trips)
    print(f"  followers who gave up: {len(gave_up)}, who followed: {len(kept)}")
    print(f"  guide's verdict right: {right} / {len(trips)}")
    detected = [t.waiting_t - t.gave_up_t for t in gave_up if t.waiting_t is not None]  # type: ignore[operator]
    false_alarms = sum(t.waiting_t is not None for t in kept)
    print(f"  give-ups detected: {len(detected)} / {len(gave_up)}; false alarms: {false_alarms}")
    base = [t.baseline_t - t.gave_up_t for t in gave_up if t.baseline_t is not None]  # type: ignore[operator]
    base_false = sum(t.baseline_t is not None and t.baseline_t <= t.route.end_t for t in kept)
    lags = [t.route.lag_mean_m for t in kept if t.route.lag_mean_m is not None]
    if detected:
        print(f"  detection latency (HMM + distance): median {statistics.median(detected):.1f} s")
    if base:
        print(
            f"  baseline, distance only:         median {statistics.median(base):.1f} s; "
            f"detected {len(base)} / {len(gave_up)}; false alarms {base_false}"
        )
    if detected and base:
        ratio = statistics.median(base) / max(statistics.median(detected), 1e-9)
        print(f"  ratio baseline / guide latency: {ratio:.2f}")
    if lags:
        print(f"  lag of those who followed: mean {statistics.mean(lags):.2f} m")
    for t in trips:
        print(f"    seed {t.seed:2d}: {t.route.describe()}")


if __name__ == "__main__":
    main()
