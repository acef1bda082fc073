"""How a finished session is told on the terminal: its summary table, the guided trips, and
the exit status when it did not run as configured (``regard run``, ``demo``, ``replay``,
``export``)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import typer
from rich.console import Console
from rich.table import Table

from regard.cli.console import err_console, escape, print_error
from regard.errors import RegardError

__all__ = [
    "conversations_line",
    "exit_unless_healthy",
    "print_routes",
    "print_summary",
    "recorded_routes",
]

_KIND_ORDER = (
    "greeted", "answered", "guided", "offered more", "apologised to", "wrapped up",
    "welcomed back", "farewelled",
)  # fmt: skip
"""The dialogue's line kinds in the order of a conversation, for the table."""


def _kind_order(item: tuple[str, int]) -> int:
    return _KIND_ORDER.index(item[0]) if item[0] in _KIND_ORDER else len(_KIND_ORDER)


def conversations_line(summary: object) -> str:
    """``2 (lines said: greeted 2, answered 1, farewelled 2)``: 002's dialogue, by kind."""
    from regard.runtime.dialogue_stage import line_kind
    from regard.runtime.summary import SessionSummary

    assert isinstance(summary, SessionSummary)
    if not summary.conversations and not summary.dialogue:
        return "-"
    kinds: dict[str, int] = {}
    for intent, count in summary.dialogue.items():
        kinds[line_kind(intent)] = kinds.get(line_kind(intent), 0) + count
    said = ", ".join(f"{kind} {n}" for kind, n in sorted(kinds.items(), key=_kind_order))
    dropped = summary.speech.get("dropped", 0) + summary.speech.get("failed", 0)
    lost = f"; {dropped} lines not said" if dropped else ""
    return f"{summary.conversations} (lines said: {said or 'none'}{lost})"


def print_summary(console: Console, summary: object, report: Path | None = None) -> None:
    from regard.runtime.summary import SessionSummary

    assert isinstance(summary, SessionSummary)
    table = Table(title="regard session", show_header=True, header_style="bold")
    table.add_column("goal")
    table.add_column("time (s)", justify="right")
    table.add_column("DGEI in band", justify="right")
    for goal in ("low", "medium", "high"):
        if goal in summary.goal_time_s:
            share = summary.time_in_band.get(goal)
            table.add_row(
                goal,
                f"{summary.goal_time_s[goal]:.0f}",
                "-" if share is None else f"{100 * share:.0f} %",
            )
    console.print(table)
    rows = [
        (
            "session time",
            f"{summary.duration_s:.0f} s in {summary.wall_s:.1f} s wall "
            f"({summary.duration_s / max(summary.wall_s, 1e-9):.0f}x real time)",
        ),
        ("states visited", ", ".join(f"{s} {t:.0f} s" for s, t in summary.states.items()) or "-"),
        ("people seen", f"{len(summary.people)} ({len(summary.engaged)} judged engaged)"),
        ("robot said", f"{summary.utterances} utterances"),
        ("conversations", conversations_line(summary)),
        ("stalls", f"{len(summary.stalls)}"),
        ("deadline misses", f"{summary.deadline_misses} animation ticks (wall clock only)"),
        ("stage failures", ", ".join(f"{k}: {v}" for k, v in summary.failures.items()) or "none"),
        ("recording", str(summary.recording) if summary.recording else "not recorded"),
    ]
    if report is not None:
        rows.append(("report", str(report)))
    info = Table(show_header=False, box=None)
    info.add_column(style="bold")
    info.add_column()
    for key, value in rows:
        info.add_row(key, escape(value))
    console.print(info)
    if summary.routes:
        print_routes(console, summary.routes)


def print_routes(console: Console, routes: list[Any]) -> None:
    """The guided trips (``regard.runtime.guiding_stage.GuidedRoute``) as a table."""
    table = Table(title="guided trips", show_header=True, header_style="bold")
    for column in ("t (s)", "person", "from", "to", "waypoints (m)", "length (m)",
                   "duration (s)", "followed", "lag mean / max (m)"):  # fmt: skip
        table.add_column(column, justify="right" if "(" in column else "left")
    for r in routes:
        lag = "-"
        if r.lag_mean_m is not None and r.lag_max_m is not None:
            lag = f"{r.lag_mean_m:.1f} / {r.lag_max_m:.1f}"
        table.add_row(
            f"{r.start_t:.1f}", escape(r.person_id), escape(r.origin), escape(r.location),
            " -> ".join(f"({x:.1f}, {y:.1f})" for x, y in r.waypoints),
            f"{r.length_m:.1f}", f"{r.duration_s:.1f}",
            "yes" if r.followed else f"no ({r.outcome})", lag,
        )  # fmt: skip
    console.print(table)


def recorded_routes(session: Path) -> list[Any]:
    """The guided trips recorded in ``session`` (``/guiding/route``)."""
    from regard.runtime.guiding_stage import route_from_json
    from regard.runtime.recorder import read_recording

    try:
        recording = read_recording(session, {"/guiding/route"})
    except RegardError:
        return []
    return [route_from_json(m.data) for m in recording.of("/guiding/route")]


def exit_unless_healthy(summary: object) -> None:
    """Exit 1, saying why, when a stage was disabled or recorded inputs were skipped."""
    from regard.runtime.summary import SessionSummary

    assert isinstance(summary, SessionSummary)
    errors = err_console()
    if summary.invalid_inputs:
        errors.print(
            f"[yellow]{summary.invalid_inputs} malformed recorded input messages were skipped",
            highlight=False,
        )
    if summary.disabled:
        print_error(
            f"stage(s) {', '.join(summary.disabled)} disabled after repeated failures: the "
            "session did not run as configured (run with -v for the errors)"
        )
        raise typer.Exit(1)
