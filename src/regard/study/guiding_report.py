"""The guiding section of a session's HTML report: each guided trip on the site map, and a table.

A session that guided people (``regard.runtime.guiding_stage``) recorded each trip on
``/guiding/route``; :func:`guiding_plot` draws the site map (its obstacles and places) with
each route driven, and :func:`guiding_table` lists the trips: from, to, the waypoints, the length
driven (m), the duration (s), whether the person followed and how far they trailed.
"""

from __future__ import annotations

import base64
import html
import io

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle

from regard.errors import RegardError
from regard.robots.navigation import SiteMap, load_site_map
from regard.runtime.guiding_stage import GuidedRoute, route_from_json
from regard.runtime.recorder import Recording

__all__ = ["GUIDING_CAPTION", "guiding_plot", "guiding_table", "recorded_routes"]

GUIDING_CAPTION = (
    "Each guided trip on the shop's site map (002 §4.4: the robot answered where something "
    "was and led the way): the shelves and counters in grey, the places as dots, each route "
    "driven from its start (circle) to where it ended (square). Below, every trip: whether the "
    "person followed to the end (their engagement from the HMM and their distance, checked on "
    "every frame) and how far they trailed the robot while it led."
)


def _png(fig: Figure) -> str:
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=100, bbox_inches="tight")
    plt.close(fig)
    return base64.b64encode(buffer.getvalue()).decode("ascii")


def recorded_routes(rec: Recording) -> list[GuidedRoute]:
    """The trips recorded on ``/guiding/route``, oldest first."""
    return [route_from_json(m.data) for m in rec.of("/guiding/route")]


def _site() -> SiteMap | None:
    try:
        return load_site_map("shop")
    except RegardError:
        return None


def guiding_plot(rec: Recording, site: SiteMap | None = None) -> str | None:
    """The trips on the site map as a base64 PNG; ``None`` when the session guided nobody."""
    routes = recorded_routes(rec)
    if not routes:
        return None
    site = site if site is not None else _site()
    fig: Figure
    fig, ax = plt.subplots(figsize=(10, 6.5))
    if site is not None:
        ax.add_patch(Rectangle((0, 0), site.width_m, site.height_m, fill=False, color="black"))
        for name, (x0, y0, x1, y1) in site.obstacles.items():
            ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, color="#bbbbbb"))
            ax.text((x0 + x1) / 2, (y0 + y1) / 2, name, fontsize=6, ha="center", va="center",
                    rotation=90 if y1 - y0 > x1 - x0 else 0)  # fmt: skip
        for name, (x, y) in site.places.items():
            ax.plot(x, y, "o", color="#4c72b0", ms=4)
            ax.annotate(name, (x, y), fontsize=7, xytext=(3, 3), textcoords="offset points")
        ax.plot(*site.home, "*", color="black", ms=10)
        ax.annotate("home", site.home, fontsize=7, xytext=(3, -9), textcoords="offset points")
        ax.set_xlim(-0.2, site.width_m + 0.2)
        ax.set_ylim(-0.2, site.height_m + 0.2)
    colours = plt.get_cmap("tab10")
    for i, route in enumerate(routes):
        xs = [p[0] for p in route.waypoints]
        ys = [p[1] for p in route.waypoints]
        colour = colours(i % 10)
        style = "-" if route.followed else "--"
        ax.plot(
            xs, ys, style, color=colour, lw=2, label=f"{route.start_t:.0f} s: {route.describe()}"
        )
        ax.plot(xs[0], ys[0], "o", color=colour, ms=7)
        ax.plot(xs[-1], ys[-1], "s", color=colour, ms=7)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title("002: guided trips (dashed: the person did not follow to the end)")
    ax.legend(loc="upper left", bbox_to_anchor=(0.0, -0.1), fontsize=7)
    return _png(fig)


def _metres(value: float | None) -> str:
    return "-" if value is None else f"{value:.2f}"


def guiding_table(rec: Recording) -> str:
    """The trips as an HTML table (``""`` when there are none)."""
    rows = []
    for r in recorded_routes(rec):
        path = " &rarr; ".join(f"({x:.1f}, {y:.1f})" for x, y in r.waypoints)
        followed = "yes" if r.followed else f"no ({r.outcome})"
        rows.append(
            f"<tr><td>{r.start_t:.1f}</td><td>{html.escape(r.person_id)}</td>"
            f"<td>{html.escape(r.origin)}</td><td>{html.escape(r.location)}</td>"
            f"<td>{path}</td><td>{r.length_m:.1f}</td><td>{r.duration_s:.1f}</td>"
            f"<td>{html.escape(followed)}</td><td>{_metres(r.lag_mean_m)}</td>"
            f"<td>{_metres(r.lag_max_m)}</td><td>{r.lost_s:.1f}</td><td>{r.waits}</td></tr>"
        )
    if not rows:
        return ""
    return (
        "<table class='lines'><tr><th>t (s)</th><th>person</th><th>from</th><th>to</th>"
        "<th>waypoints (m)</th><th>length (m)</th><th>duration (s)</th><th>followed</th>"
        "<th>lag mean (m)</th><th>lag max (m)</th><th>not following (s)</th><th>waits</th></tr>"
        f"{''.join(rows)}</table>"
    )
