"""Plot of DGEI 2.0 over time with the engagement category bands (000 §III-A, Fig. 3-8 style).

Uses matplotlib's object API (a :class:`matplotlib.figure.Figure` rendered by Agg), so it needs
no display and touches no global pyplot state.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

from regard.engagement.dgei import DEFAULT_CATEGORY_BOUNDS
from regard.engagement.dgei_series import DGEISeries

__all__ = ["BAND_COLOURS", "plot_dgei"]

BAND_COLOURS: Mapping[str, str] = {"low": "#d9e6f2", "medium": "#fdf1c7", "high": "#dcefd8"}
"""Background colour of each category band."""


def plot_dgei(
    series: Mapping[str, DGEISeries],
    path: str | Path,
    *,
    title: str = "DGEI 2.0",
    bounds: tuple[float, float] = DEFAULT_CATEGORY_BOUNDS,
    show_raw: bool = True,
    dpi: int = 120,
) -> Path:
    """Save a PNG of each person's smoothed score over time on the low/medium/high bands.

    Parameters
    ----------
    series
        Person id -> that person's :class:`DGEISeries`.
    path
        The PNG to write.
    title
        The plot's title.
    bounds
        Where medium and high start on the 0-100 scale (000 §III-B-1).
    show_raw
        Also draw each window's unsmoothed score, thin and dotted.
    dpi
        Resolution.

    Returns
    -------
    Path
        ``path``.
    """
    from matplotlib.figure import Figure

    path = Path(path)
    figure = Figure(figsize=(10, 4), layout="constrained")
    axes = figure.subplots()
    edges = (0.0, bounds[0], bounds[1], 100.0)
    for (name, colour), low, high in zip(BAND_COLOURS.items(), edges[:-1], edges[1:], strict=True):
        axes.axhspan(low, high, color=colour, zorder=0)
        axes.text(
            1.005,
            (low + high) / 200.0,
            name,
            transform=axes.transAxes,
            va="center",
            fontsize=9,
            color="#555555",
        )
    for person, s in series.items():
        (line,) = axes.plot(s.t, s.score, lw=1.8, label=f"{person} (EMA, eq. 1)", zorder=3)
        if show_raw:
            axes.plot(
                s.t, s.raw, lw=0.8, ls=":", color=line.get_color(), zorder=2, label=f"{person} raw"
            )
    axes.set_ylim(0, 100)
    if any(len(s) for s in series.values()):
        axes.set_xlim(
            min(float(s.t[0]) for s in series.values() if len(s)),
            max(float(s.t[-1]) for s in series.values() if len(s)),
        )
    axes.set_xlabel("time (s)")
    axes.set_ylabel("gaze score (0-100)")
    axes.set_title(title)
    if series:
        axes.legend(loc="upper right", fontsize=8, framealpha=0.9)
    figure.savefig(path, dpi=dpi)
    return path
