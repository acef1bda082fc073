"""The figures of 000 §IV from :class:`~regard.study.evaluation.Results`.

- Fig. 3: mean and standard deviation of DGEI 2.0 over time during Experiment 01, with the
  reference line (0 in LGM, 50 in MGM, 100 in HGM); the random baseline in a second panel.
- Figs. 4, 6, 8: mean and standard deviation of DGEI 2.0 over time in LGM, MGM and HGM, with
  the most frequent action deltas ("The four digit vectors are action deltas").

matplotlib runs on the Agg backend (files only, no display).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

from matplotlib import pyplot as plt
from matplotlib.axes import Axes

from regard.behavior.modulation.goals import Goal
from regard.study.evaluation import Results
from regard.study.protocols import REFERENCE_LEVELS

__all__ = ["FIGURE_NUMBERS", "plot_mode", "plot_score_over_time", "write_figures"]

FIGURE_NUMBERS: dict[Goal, int] = {Goal.LOW: 4, Goal.MEDIUM: 6, Goal.HIGH: 8}
"""000's figure number of each mode's plot."""


def _draw_phases(ax: Axes, results: Results, phases: Sequence[str], label: str) -> float:
    offset = 0.0
    for k, name in enumerate(phases):
        trace = results.traces[name]
        t = trace.times + offset
        ax.plot(t, trace.mean, color="C0", label=label if k == 0 else None)
        ax.fill_between(
            t, trace.mean - trace.std, trace.mean + trace.std, color="C0", alpha=0.25, lw=0
        )
        ref = REFERENCE_LEVELS[trace.phase.goal]
        end = offset + trace.phase.duration_s
        ax.hlines(
            ref, offset, end, colors="k", linestyles="--", label="reference" if k == 0 else ""
        )
        ax.axvline(offset, color="0.7", lw=0.8)
        ax.text(
            offset + 2,
            103,
            trace.phase.goal.mode if trace.phase.controller.value != "inactive" else "inactive",
            fontsize=8,
        )
        offset = end
    ax.set_ylim(-5, 110)
    ax.set_ylabel("DGEI 2.0")
    ax.legend(loc="lower right", fontsize=8)
    return offset


def plot_score_over_time(
    results: Results, rows: Sequence[tuple[str, Sequence[str]]], path: str | Path, title: str
) -> Path:
    """One panel per ``(label, phase names)`` row: the phases back to back, mean +- std."""
    fig, axes = plt.subplots(len(rows), 1, figsize=(8, 2.8 * len(rows)), squeeze=False)
    for ax, (label, phases) in zip(axes[:, 0], rows, strict=True):
        _draw_phases(ax, results, phases, label)
        ax.set_title(label, fontsize=9)
    axes[-1, 0].set_xlabel("time (s)")
    fig.suptitle(title)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_mode(
    results: Results,
    phases: Sequence[str],
    action_phase: str,
    path: str | Path,
    title: str,
    top: int = 6,
) -> Path:
    """A mode's score over time (left) and its most frequent action deltas (right)."""
    fig, (ax, bar) = plt.subplots(1, 2, figsize=(10, 3.2), gridspec_kw={"width_ratios": [3, 1]})
    _draw_phases(ax, results, phases, "mean +- std")
    ax.set_xlabel("time (s)")
    frequencies = results.action_frequencies(action_phase)[:top]
    labels = [label for label, _ in frequencies][::-1]
    values = [value for _, value in frequencies][::-1]
    bar.barh(labels, values, color="C1")
    bar.set_xlabel("frequency")
    bar.set_title("action deltas (HM N G V)", fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def write_figures(results: Results, out_dir: str | Path) -> list[Path]:
    """The protocol's figures as PNG files in ``out_dir``."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    who = f"{results.policy}, n = {results.n}"
    if results.protocol == "01":
        dynamic = [f"dynamic/{g.mode}" for g in Goal]
        baseline = [f"baseline/{g.mode}" for g in Goal]
        written.append(
            plot_score_over_time(
                results,
                [("dynamic mode (GCRL)", dynamic), ("baseline mode (random)", baseline)],
                out / "fig3_experiment01.png",
                f"Experiment 01: DGEI 2.0 over time ({who})",
            )
        )
        for goal, number in FIGURE_NUMBERS.items():
            name = f"dynamic/{goal.mode}"
            written.append(
                plot_mode(
                    results,
                    [name],
                    name,
                    out / f"fig{number}_{goal.mode}.png",
                    f"Experiment 01, {goal.mode} ({who})",
                )
            )
    else:
        for goal, number in FIGURE_NUMBERS.items():
            phases = [f"{goal.mode}/inactive", f"{goal.mode}/active"]
            if not all(p in results.traces for p in phases):
                continue
            written.append(
                plot_mode(
                    results,
                    phases,
                    phases[1],
                    out / f"fig{number}_{goal.mode}.png",
                    f"Experiment 02, {goal.mode} ({results.policy}, "
                    f"n = {results.traces[phases[1]].scores.shape[0]})",
                )
            )
    return written
