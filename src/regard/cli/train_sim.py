"""``regard train`` on simulated people: one run, or several pooled into one ensemble.

``regard train --population 0 --out runs/default`` trains the runs of the config (the shipped
``default.toml``: five, seeds 0-4, in ``runs/default/run_K``; ``--jobs 2`` trains two at once)
on participants 0..``population_size - 1`` of the simulated population, evaluates each run on
held-out participants ``eval_offset``.., pools every run's snapshots into
``ensemble_policy.npz`` (:mod:`regard.behavior.modulation.multi_run`) and, with a
``[calm_rule]`` table, chooses the calm rule per goal for it and writes ``calm_policy.npz``. A
config of one run trains in ``--out`` itself, as before.

Ctrl-C (or SIGTERM) pauses every run at its current step, with its checkpoint, and the same
command resumes them; a second one aborts at once (what was trained since the last checkpoint
is then lost).
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any

from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    TaskID,
    TextColumn,
    TimeRemainingColumn,
)
from rich.table import Table

from regard.cli.console import escape

if TYPE_CHECKING:
    from regard.behavior.modulation.calm_policy import CalmConfig
    from regard.behavior.modulation.goals import Goal
    from regard.behavior.modulation.training import TrainConfig, TrainProgress, TrainResult
    from regard.types import Participant

__all__ = ["simulated_people", "train_simulated"]


def simulated_people(
    population: int, config: TrainConfig
) -> tuple[Participant, Participant | None]:
    """(trainees, evaluation people) of simulated population ``population`` for ``config``:
    participants ``0..population_size - 1`` and ``eval_offset``.. (drawn with the config's
    ``latent_share``). Module level, so that runs in other processes can build them."""
    from regard.behavior.modulation.participants import SampledParticipant
    from regard.sim import ParticipantPopulation, PopulationConfig

    people = ParticipantPopulation(population, PopulationConfig(latent_share=config.latent_share))
    trainee = SampledParticipant(people, config.population_size)
    held_out = SampledParticipant(people, config.eval_participants * 10, offset=config.eval_offset)
    return trainee, held_out


def selection_people(population: int, config: TrainConfig) -> Participant | None:
    """The people the calm rule is chosen on (``[calm_rule]``), ``None`` without the table."""
    from regard.behavior.modulation.participants import SampledParticipant
    from regard.sim import ParticipantPopulation, PopulationConfig

    rule = config.calm_rule
    if rule is None:
        return None
    choosing = ParticipantPopulation(population, PopulationConfig(latent_share=rule.latent_share))
    return SampledParticipant(choosing, rule.people, offset=rule.offset)


@contextlib.contextmanager
def pause_on_signals(console: Console) -> Iterator[list[str]]:
    """While inside: the first SIGINT or SIGTERM is noted (the names, in the list yielded) and
    told on ``console``; the next one raises ``KeyboardInterrupt``. Off the main thread,
    where no handler can be set, the list stays empty."""
    stopping: list[str] = []
    if threading.current_thread() is not threading.main_thread():
        yield stopping
        return

    def on_signal(signum: int, _frame: Any) -> None:
        if stopping:
            raise KeyboardInterrupt
        stopping.append(signal.Signals(signum).name)
        console.print("[yellow]pausing every run at its current step (again to abort)...[/yellow]")

    previous = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield stopping
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def train_simulated(
    console: Console, config: TrainConfig, population: int, out: Path, *, resume: bool, jobs: int
) -> bool:
    """Train ``config`` on simulated population ``population`` into ``out`` and report it;
    ``False`` when a signal paused it (module doc)."""
    import functools

    from regard.behavior.modulation.calm_selection import choose_after_training
    from regard.behavior.modulation.checkpoint import has_checkpoint
    from regard.behavior.modulation.multi_run import run_dir, train_runs
    from regard.behavior.modulation.training import Trainer

    several = config.runs > 1
    with (
        pause_on_signals(console) as stopping,
        Progress(
            TextColumn("[bold]{task.description}"),
            BarColumn(),
            MofNCompleteColumn(),
            TextColumn("eps {task.fields[eps]:.2f}  in band {task.fields[tib]}"),
            TimeRemainingColumn(),
            console=console,
        ) as bar,
    ):
        names = [f"run {k}" if several else "training" for k in range(config.runs)]
        tasks = [bar.add_task(name, total=config.steps, eps=1.0, tib="-") for name in names]

        def on_step(k: int, progress: TrainProgress) -> None:
            _show(bar, tasks[k], progress)

        if several:
            resumable = [
                k for k in range(config.runs) if has_checkpoint(run_dir(out, k) / "checkpoint")
            ]
            if resume and resumable:
                console.print(f"resuming runs {resumable} in {escape(out)}", highlight=False)
            pooled = train_runs(
                config,
                functools.partial(simulated_people, population),
                out,
                resume=resume,
                jobs=jobs,
                progress=on_step,
                stop=lambda: bool(stopping),
            )
            results, ensemble_path, ensemble_score = (
                pooled.runs,
                pooled.ensemble_policy_path,
                pooled.ensemble_score,
            )
        else:
            trainee, held_out = simulated_people(population, config)
            trainer = Trainer(
                config,
                trainee,
                out,
                eval_participant=held_out,
                progress=functools.partial(on_step, 0),
                stop=lambda: bool(stopping),
            )
            if resume and trainer.has_checkpoint():
                console.print(f"resuming the checkpoint in {escape(out)}", highlight=False)
            result = trainer.train(resume=resume)
            results = [result]
            ensemble_path, ensemble_score = result.ensemble_policy_path, result.ensemble_score
        selection = selection_people(population, config)
        calm_path, calm_rules = None, None
        if selection is not None and ensemble_path is not None and not stopping:
            calm_task = bar.add_task("calm rule", total=None, eps=0.0, tib="-")

            def on_rule(done: int, total: int) -> None:
                bar.update(calm_task, completed=done, total=total)

            calm_path, calm_rules = choose_after_training(
                config, ensemble_path, selection, progress=on_rule
            )
    for k, result in enumerate(results):
        folder = run_dir(out, k) if several else out
        _print_run(console, result, folder / "metrics.csv", f"run {k}: " if several else "")
    if ensemble_path is not None:
        scored = "" if ensemble_score is None else f" ({ensemble_score:.2f} mean time in band)"
        what = f"ensemble of {config.runs} runs" if several else "snapshot ensemble"
        console.print(f"{what}{scored}: {escape(ensemble_path)}", highlight=False)
    if calm_path is not None and calm_rules is not None:
        _print_rules(console, calm_path, calm_rules)
    if stopping:
        waiting = config.runs - len(results)
        unstarted = f"; {waiting} run(s) not begun" if waiting else ""
        console.print(
            f"{stopping[0]}: paused with a checkpoint{unstarted}; the same command resumes "
            f"({escape(out)})",
            highlight=False,
        )
    return not stopping


def _show(bar: Progress, task: TaskID, progress: TrainProgress) -> None:
    if progress.metrics is not None:
        bar.update(task, tib=f"{progress.metrics['tib_mean']:.2f}")
    bar.update(task, completed=progress.step, eps=progress.epsilon)


def _print_run(console: Console, result: TrainResult, metrics: Path, prefix: str) -> None:
    columns = ("step", "wall_s", "epsilon", "tib_low", "tib_medium", "tib_high")
    table = Table(title=f"{prefix}time in band on held-out participants ({escape(metrics)})")
    for column in columns:
        table.add_column(column, justify="right")
    for row in result.metrics:
        table.add_row(*(f"{row[c]:g}" for c in columns))
    console.print(table)
    state = "paused" if result.paused else "done"
    console.print(
        f"{prefix}{state}: {result.steps} steps ({result.wall_s:.0f} s in this call); "
        f"policy {escape(result.policy_path)}",
        highlight=False,
    )
    if result.best_policy_path is not None and result.best_score is not None:
        console.print(
            f"{prefix}best evaluated policy ({result.best_score:.2f} mean time in band): "
            f"{escape(result.best_policy_path)}",
            highlight=False,
        )


def _print_rules(console: Console, path: Path, rules: dict[Goal, CalmConfig]) -> None:
    from regard.behavior.modulation.calm_selection import rule_label

    kept = ", ".join(f"{goal.name.lower()} {rule_label(rule)}" for goal, rule in rules.items())
    console.print(f"calm rule per goal ({kept}): {escape(path)}", highlight=False)
