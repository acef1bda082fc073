"""The HTML report of a session: what each stage did, one plot per stage, in one file.

:func:`write_report` reads a recording and writes a self-contained HTML page (plots embedded as
PNG) next to it, for a newcomer to see in a minute what regard does:

1. **Engagement modulation (000)**: the seated participant's DGEI 2.0 score against the goal
   band in force, with source stalls shaded; the four behaviour levels the policy chose; the
   reward of eq. (4) at each step.
2. **Attention and selection (001)**: the curiosity score Φ of everyone who passed, and the
   selection machine's state (Read, Glance, Engage, Acknowledge) with the person of interest.
3. **Engagement detection (002)**: each person's filtered P(engaged) from the engagement HMM.
4. **Conversation (002)**: the comfort index E of everyone the robot spoke to, with each of
   its lines marked (greeted, answered, wrapped up, farewelled, ...), and the lines as a table.
5. **Guiding (002)**: each guided trip on the site map, and the trips as a table (from, to,
   waypoints, length, duration, whether the person followed, how far they trailed;
   :mod:`regard.study.guiding_report`).

Stages that did not run in the session (no scene: no attention plot) are left out.
"""

from __future__ import annotations

import base64
import html
import io
from collections import defaultdict, deque
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
from matplotlib.figure import Figure

from regard.runtime.dialogue_stage import line_kind
from regard.runtime.recorder import Recording, read_recording
from regard.study.guiding_report import GUIDING_CAPTION, guiding_plot, guiding_table

__all__ = ["write_report"]

_BANDS = {"low": (0.0, 33.0), "medium": (34.0, 66.0), "high": (67.0, 100.0)}
_GOAL_COLOURS = {"low": "#4c72b0", "medium": "#dd8452", "high": "#55a868"}
_STATES = ("read", "glance", "engage", "acknowledge")


def _png(fig: Figure) -> str:
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=100, bbox_inches="tight")
    plt.close(fig)
    return base64.b64encode(buffer.getvalue()).decode("ascii")


def _goal_spans(rec: Recording, end: float) -> list[tuple[float, float, str]]:
    goals = [(m.t, m.data["goal"]) for m in rec.of("/goal")]
    return [
        (t, goals[i + 1][0] if i + 1 < len(goals) else end, goal)
        for i, (t, goal) in enumerate(goals)
    ]


def _stalls(rec: Recording, end: float) -> list[tuple[float, float]]:
    spans, start = [], None
    for m in rec.of("/runtime/health"):
        if m.data["kind"] == "stall":
            start = m.t
        elif m.data["kind"] == "resume" and start is not None:
            spans.append((start, m.t))
            start = None
    if start is not None:
        spans.append((start, end))
    return spans


def _modulation_plot(rec: Recording, end: float) -> str | None:
    actions = rec.of("/action")
    if not actions:
        return None
    person = actions[0].data["person_id"]
    scores = [
        (m.data["t"], m.data["score"]) for m in rec.of("/dgei") if m.data["person_id"] == person
    ]
    fig, axes = plt.subplots(
        3, 1, figsize=(10, 7.5), sharex=True, gridspec_kw={"height_ratios": [3, 2, 1.3]}
    )
    ax = axes[0]
    for start, stop, goal in _goal_spans(rec, end):
        low, high = _BANDS.get(goal, (0.0, 100.0))
        ax.axvspan(
            start,
            stop,
            ymin=low / 100,
            ymax=high / 100,
            color=_GOAL_COLOURS.get(goal),
            alpha=0.18,
            lw=0,
        )
        ax.text(start + 1, 96, f"goal: {goal}", va="top", fontsize=9)
    for start, stop in _stalls(rec, end):
        ax.axvspan(start, stop, color="grey", alpha=0.35, lw=0)
    if scores:
        ax.plot(*zip(*scores, strict=True), color="black", lw=1.2, label=f"DGEI 2.0 of {person}")
    ax.set_ylim(0, 100)
    ax.set_ylabel("engagement (0-100)")
    ax.legend(loc="lower right", fontsize=8)
    ax.set_title("000: the policy drives the participant's gaze engagement into the goal band")
    levels = rec.of("/levels")
    times = [m.t for m in levels]
    for name, colour in zip(
        ("head", "navigation", "gesture", "volume"),
        ("#8172b3", "#937860", "#da8bc3", "#c44e52"),
        strict=True,
    ):
        axes[1].step(times, [m.data[name] for m in levels], where="post", label=name, color=colour)
    axes[1].set_ylabel("behaviour level")
    axes[1].legend(ncol=4, fontsize=8, loc="upper left")
    axes[2].bar(
        [m.t for m in actions],
        [m.data["reward"] for m in actions],
        width=0.8 * (actions[1].t - actions[0].t if len(actions) > 1 else 1.0),
        color=["#55a868" if m.data["reward"] > 0 else "#c44e52" for m in actions],
    )
    axes[2].set_ylabel("reward eq. (4)")
    axes[2].set_xlabel("session time (s)")
    return _png(fig)


def _attention_plot(rec: Recording) -> str | None:
    snapshots = rec.of("/attention")
    selection = rec.of("/selection")
    if not snapshots:
        return None
    phi: dict[str, list[tuple[float, float]]] = defaultdict(list)
    for m in snapshots:
        for person in m.data["people"]:
            if person["present"]:
                phi[person["person_id"]].append((m.data["t"], person["phi"]))
    fig, axes = plt.subplots(
        2, 1, figsize=(10, 5.5), sharex=True, gridspec_kw={"height_ratios": [3, 1.2]}
    )
    for pid, series in sorted(phi.items()):
        axes[0].plot(*zip(*series, strict=True), lw=1, label=pid)
    axes[0].set_ylabel("curiosity Φ (eq. 1)")
    axes[0].set_title("001: who catches the robot's attention, and what it does about it")
    if 0 < len(phi) <= 12:
        axes[0].legend(ncol=4, fontsize=7, loc="upper left")
    states = [
        _STATES.index(m.data["state"]) if m.data["state"] in _STATES else 0 for m in selection
    ]
    axes[1].step([m.data["t"] for m in selection], states, where="post", color="black")
    axes[1].set_yticks(range(len(_STATES)), [s.capitalize() for s in _STATES], fontsize=8)
    axes[1].set_xlabel("session time (s)")
    return _png(fig)


def _detection_plot(rec: Recording) -> str | None:
    snapshots = rec.of("/engagement")
    if not snapshots:
        return None
    series: dict[str, list[tuple[float, float]]] = defaultdict(list)
    for m in snapshots:
        for person in m.data["people"]:
            series[person["person_id"]].append((m.data["t"], person["p_engaged"]))
    fig, ax = plt.subplots(figsize=(10, 3.2))
    for pid, points in sorted(series.items()):
        ax.plot(*zip(*points, strict=True), lw=1, label=pid)
    ax.axhline(0.5, color="grey", lw=0.8, ls="--")
    ax.set_ylim(0, 1)
    ax.set_ylabel("P(engaged)")
    ax.set_xlabel("session time (s)")
    ax.set_title("002: engagement HMM of everyone in view (look, face, action)")
    return _png(fig)


_KIND_MARKERS = {
    "greeted": ("^", "#55a868"),
    "answered": ("o", "#4c72b0"),
    "offered more": ("P", "#4c72b0"),
    "apologised to": ("X", "#c44e52"),
    "wrapped up": ("s", "#dd8452"),
    "farewelled": ("v", "#8172b3"),
    "welcomed back": ("D", "#937860"),
}
_POINT_OF_ENGAGEMENT, _ANXIETY = -0.231, -0.83  # 002 §3.3.1


def _dialogue_plot(rec: Recording) -> str | None:
    lines = rec.of("/dialogue")
    if not lines:
        return None
    addressed = {m.data["person_id"] for m in lines}
    series: dict[str, list[tuple[float, float]]] = defaultdict(list)
    for m in rec.of("/comfort"):
        for person in m.data["people"]:
            if person["person_id"] in addressed:
                series[person["person_id"]].append((m.data["t"], person["reading"]["index"]))
    fig, ax = plt.subplots(figsize=(10, 3.4))
    for pid, points in sorted(series.items()):
        ax.plot(*zip(*points, strict=True), lw=1, label=pid)
    index_at = {pid: dict(points) for pid, points in series.items()}
    shown: set[str] = set()
    for m in lines:
        kind = line_kind(m.data["intent"])
        marker, colour = _KIND_MARKERS.get(kind, ("o", "black"))
        y = index_at.get(m.data["person_id"], {}).get(m.data["t"], 0.0)
        ax.scatter(
            m.data["t"], y, marker=marker, s=60, color=colour, edgecolor="black", zorder=3,
            label=None if kind in shown else kind,
        )  # fmt: skip
        shown.add(kind)
    for level, name in ((_POINT_OF_ENGAGEMENT, "point of engagement"), (_ANXIETY, "anxiety")):
        ax.axhline(level, color="grey", lw=0.8, ls="--")
        ax.annotate(name, (0, level), xycoords=("axes fraction", "data"), fontsize=7,
                    color="grey", va="bottom")  # fmt: skip
    ax.set_ylim(-1.0, 0.05)
    ax.set_ylabel("comfort index E")
    ax.set_xlabel("session time (s)")
    ax.set_title("002: conversation, the robot's lines on each person's comfort index")
    ax.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=7)
    return _png(fig)


def _dialogue_table(rec: Recording) -> str:
    # each line gets one /speech record, in the order the lines were queued
    outcomes: dict[tuple[str, str], deque[str]] = defaultdict(deque)
    for m in rec.of("/speech"):
        outcomes[(m.data["person_id"], m.data["text"])].append(m.data["status"])
    rows = []
    for m in rec.of("/dialogue"):
        d = m.data
        waiting = outcomes.get((d["person_id"], d["text"]))
        status = waiting.popleft() if waiting else "-"
        rows.append(
            f"<tr><td>{d['t']:.1f}</td><td>{html.escape(d['person_id'])}</td>"
            f"<td>{html.escape(line_kind(d['intent']))} ({html.escape(d['intent'])})</td>"
            f"<td>{html.escape(d['text'])}</td><td>{html.escape(status)}</td></tr>"
        )
    return (
        "<table class='lines'><tr><th>t (s)</th><th>to</th><th>what</th><th>said</th>"
        f"<th>voice</th></tr>{''.join(rows)}</table>"
    )


def _summary_rows(rec: Recording, summary: Any | None) -> list[tuple[str, str]]:
    rows = [("recording", str(rec.path)), ("complete", "yes" if rec.complete else "no (crash)")]
    if summary is not None:
        rows.append(("session time", f"{summary.duration_s:.0f} s in {summary.wall_s:.1f} s"))
        for goal, share in summary.time_in_band.items():
            rows.append((f"DGEI in band, goal {goal}", f"{100 * share:.0f} %"))
        if summary.states:
            rows.append(
                ("selection states", ", ".join(f"{k} {v:.0f} s" for k, v in summary.states.items()))
            )
        rows.append(("people seen", str(len(summary.people))))
        conversations = getattr(summary, "conversations", 0)
        if conversations:
            lines = ", ".join(f"{k} {v}" for k, v in sorted(summary.dialogue.items()))
            rows.append(("conversations", f"{conversations} ({lines or 'nothing said'})"))
        for route in getattr(summary, "routes", ()):
            rows.append(("guided", route.describe()))
        rows.append(
            ("stalls / stage failures", f"{len(summary.stalls)} / {sum(summary.failures.values())}")
        )
    rows.append(("messages", ", ".join(f"{k} {v}" for k, v in sorted(rec.topics().items()))))
    return rows


_INTRO = (
    "regard gives a robot social attention. In this session a simulated robot sat with a "
    "participant whose gaze responds to it, in a room where people walk by. "
    "The <b>goal-conditioned policy</b> of paper 000 changed the robot's head, position, "
    "gestures and voice every few seconds to drive the participant's gaze engagement "
    "(DGEI 2.0) to a low, then a medium, then a high goal. Meanwhile the <b>attention "
    "engine</b> of paper 001 scored everyone who passed by their motion and closeness, and "
    "its state machine decided whether to keep reading, glance or engage; the <b>engagement "
    "HMM</b> of paper 002 tracked who wanted to interact, and its <b>dialogue</b> greeted "
    "each person at their point of engagement, answered them, closed the topic before "
    "eye-contact anxiety and said goodbye when they left."
)


_CAPTIONS = (
    "Top: the participant's DGEI 2.0 score (black) and the band of the goal in force "
    "(shaded; grey spans are source stalls, when the robot fell back to idle). Middle: the "
    "four behaviour levels the policy set every step. Bottom: the reward of eq. (4): 50 in "
    "the band, positive when the score moved towards it, negative when away.",
    "Top: the curiosity score of everyone in view; motion, closeness and waving raise it, "
    "habituation lowers it while the robot looks at them. Bottom: the selection machine's "
    "state; a familiar guest gets an Acknowledge nod.",
    "The filtered probability that each person in view is engaged, from whether they look "
    "at the robot, face it and act towards it (002 §3.1; the dashed line marks 0.5).",
    "The comfort index E of each person the robot spoke to (002 §3.3.1: it falls from 0 while "
    "they stay engaged; dashed: the point of engagement, E = -0.231, and eye-contact anxiety, "
    "E = -0.83) with the robot's lines marked; below, every line, whom it was for, what it did "
    "and whether the voice said it (while the robot holds a conversation, the policy's "
    "volume ladder is muted).",
)


def write_report(
    recording: str | Path, out: str | Path | None = None, *, summary: Any | None = None
) -> Path:
    """Write the HTML report of ``recording``; returns its path.

    Parameters
    ----------
    recording
        The session's ``.mcap`` file.
    out
        The HTML file; default the recording's path with ``.html``.
    summary
        The :class:`regard.runtime.summary.SessionSummary`, for the headline figures.

    Raises
    ------
    DataFormatError
        If the recording cannot be read.
    """
    rec = read_recording(recording)
    target = Path(out) if out is not None else Path(recording).with_suffix(".html")
    end = max((m.t for m in rec.messages), default=0.0)
    sections = [
        ("Engagement modulation (000)", _modulation_plot(rec, end), _CAPTIONS[0]),
        ("Attention and selection (001)", _attention_plot(rec), _CAPTIONS[1]),
        ("Engagement detection (002)", _detection_plot(rec), _CAPTIONS[2]),
        ("Conversation (002)", _dialogue_plot(rec), _CAPTIONS[3]),
        ("Guiding (002)", guiding_plot(rec), GUIDING_CAPTION),
    ]
    extra = {
        "Conversation (002)": _dialogue_table(rec) if rec.of("/dialogue") else "",
        "Guiding (002)": guiding_table(rec),
    }
    rows = "".join(
        f"<tr><th>{html.escape(k)}</th><td>{html.escape(v)}</td></tr>"
        for k, v in _summary_rows(rec, summary)
    )
    body = "".join(
        f"<h2>{html.escape(title)}</h2><p>{caption}</p><img alt='{html.escape(title)}' "
        f"src='data:image/png;base64,{png}'>{extra.get(title, '')}"
        for title, png, caption in sections
        if png is not None
    )
    target.parent.mkdir(parents=True, exist_ok=True)
    target.write_text(
        "<!doctype html><html><head><meta charset='utf-8'><title>regard session report</title>"
        "<style>body{font-family:sans-serif;max-width:1050px;margin:2em auto;color:#222}"
        "th{text-align:left;padding-right:1em}img{max-width:100%}"
        "table.lines td{padding:0 1em 0 0;vertical-align:top;font-size:90%}</style></head><body>"
        f"<h1>regard session report</h1><p>{_INTRO}</p><table>{rows}</table>{body}"
        "</body></html>",
        encoding="utf-8",
    )
    return target
