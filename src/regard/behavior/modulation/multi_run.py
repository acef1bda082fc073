"""Several independent training runs of one config, pooled into one snapshot ensemble.

A DQN run's greedy policy depends on its seed nearly as much as on its config: three runs of
the shipped config on the simulated mixture, seeds 0-2, each in the calm rule chosen for it,
hold the latent family's low goal 0.72, 0.86 and 0.93 of the time on the same held-out
episodes (``src/regard/data/policies/README.md``). A snapshot ensemble
(:class:`~regard.behavior.modulation.ensemble.QEnsemblePolicy`) averages one run's networks
over its second half, which removes the draw of the update but not that of the seed (the
exploration, the participants met, the initial weights). Averaging the Q-values over the
snapshots of several independent runs removes that too: an ensemble of independently trained
networks (Lakshminarayanan et al. 2017, "Simple and scalable predictive uncertainty
estimation using deep ensembles") whose members are snapshot ensembles (Huang et al. 2017,
"Snapshot ensembles: train 1, get M for free").

Layout under ``out``:

``config.toml``
    The base config (its ``seed`` is run 0's).
``run_K/``
    Run K (K = 0 .. ``runs - 1``): every file of a single run
    (:mod:`~regard.behavior.modulation.training`), trained with seed ``seed + K`` and
    otherwise the same config; a finished run is resumed and trains nothing.
``ensemble_policy.npz``
    The snapshots of every run from ``ensemble_from`` of its steps on, averaged as one
    ensemble (run 0's first, in step order).

Each run is deterministic and independent of the others, so ``jobs`` runs train at once in
processes of their own (spawned: each sets up torch as the parent did) and give the same
networks as one run after another. Stable-Baselines3 trains one model per process and has no
notion of independent seeds pooled; this module only orchestrates its runs.
"""

from __future__ import annotations

import dataclasses
import functools
import multiprocessing
import queue
from collections.abc import Callable
from concurrent.futures import Future, ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

from regard.behavior.modulation.ensemble import QEnsemblePolicy
from regard.behavior.modulation.training import (
    TrainConfig,
    Trainer,
    TrainProgress,
    TrainResult,
    ensemble_snapshots,
    load_snapshot,
    note_evaluation,
    run_evaluation,
    write_train_config,
)
from regard.config import to_mapping
from regard.errors import ConfigError
from regard.types import Participant

__all__ = ["PooledRuns", "RunPeople", "pooled_ensemble", "run_config", "run_dir", "train_runs"]

PROGRESS_EVERY = 250
"""Steps between the progress reports a run in another process sends."""


class RunPeople(Protocol):
    """Who a run trains on and is evaluated on: ``(trainee, eval_participant or None)`` for a
    run's config. Picklable (a module-level function, or a ``functools.partial`` of one) when
    runs train in processes of their own."""

    def __call__(self, config: TrainConfig) -> tuple[Participant, Participant | None]: ...


@dataclass(frozen=True)
class PooledRuns:
    """The outcome of :func:`train_runs`."""

    runs: list[TrainResult]
    """Each run's own result, run 0 first."""
    ensemble_policy_path: Path | None
    """The pooled ensemble (``None`` while a run is paused, or with ``ensemble_from`` unset)."""
    ensemble_score: float | None
    """Its mean time in band on the evaluation participants of the base config's seed
    (``None`` without them or without the ensemble)."""

    @property
    def paused(self) -> bool:
        """Whether any run stopped at a pause."""
        return any(run.paused for run in self.runs)


def run_config(config: TrainConfig, k: int) -> TrainConfig:
    """The config of run ``k``: seed ``config.seed + k``, one run."""
    if not 0 <= k < config.runs:
        raise ConfigError(f"run {k} is outside the {config.runs} runs of this config")
    return dataclasses.replace(config, seed=config.seed + k, runs=1)


def run_dir(out: str | Path, k: int) -> Path:
    """``out/run_K``: where run ``k`` trains."""
    return Path(out) / f"run_{k}"


def pooled_ensemble(config: TrainConfig, out: str | Path) -> QEnsemblePolicy | None:
    """The ensemble of every run's snapshots in ``out`` (``None`` if a run has none in its
    window, or ``ensemble_from`` is unset)."""
    members = []
    member_steps: list[int] = []
    member_seeds: list[int] = []
    wall_s = 0.0
    for k in range(config.runs):
        chosen = ensemble_snapshots(
            run_dir(out, k) / "snapshots", config.ensemble_from, config.steps
        )
        if not chosen:
            return None
        run_members = [load_snapshot(path) for _, path in chosen]
        members += run_members
        member_steps += [step for step, _ in chosen]
        member_seeds += [config.seed + k] * len(chosen)
        wall_s += float(run_members[-1].meta.get("train_wall_s", 0.0))
    return QEnsemblePolicy(
        members,
        {
            "steps": config.steps,
            "runs": config.runs,
            "member_steps": member_steps,
            "member_seeds": member_seeds,
            "train_wall_s": round(wall_s, 1),
            "seed": config.seed,
            "train_config": to_mapping(config),
        },
    )


def train_runs(
    config: TrainConfig,
    people: RunPeople,
    out: str | Path,
    *,
    resume: bool = True,
    jobs: int = 1,
    progress: Callable[[int, TrainProgress], None] | None = None,
) -> PooledRuns:
    """Train the ``config.runs`` runs of ``config`` in ``out/run_K`` and pool them (module doc).

    Parameters
    ----------
    config
        The base config; run K gets seed ``config.seed + K``.
    people
        Who each run trains and is evaluated on (:class:`RunPeople`).
    out
        The output folder.
    resume
        Resume each run's checkpoint (a finished run trains nothing).
    jobs
        Runs trained at once (>= 1): 1 trains them one after another in this process; more
        spawn processes, each set up with ``configure_torch`` as ``regard train`` sets up its own.
    progress
        Called with (run, progress) as runs go (from another process every
        :data:`PROGRESS_EVERY` steps and at each evaluation).
    """
    if jobs < 1:
        raise ConfigError(f"jobs must be >= 1, got {jobs}")
    out = Path(out)
    configs = [run_config(config, k) for k in range(config.runs)]
    out.mkdir(parents=True, exist_ok=True)
    write_train_config(config, out / "config.toml")
    if jobs == 1:
        results = [
            _train_one(
                cfg, people, run_dir(out, k), resume, progress and functools.partial(progress, k)
            )
            for k, cfg in enumerate(configs)
        ]
    else:
        results = _train_in_processes(configs, people, out, resume, jobs, progress)
    pooled = pooled_ensemble(config, out) if not any(r.paused for r in results) else None
    path, score = None, None
    if pooled is not None:
        _, held_out = people(config)
        if held_out is not None:
            score = note_evaluation(pooled, run_evaluation(pooled, held_out, config))
        path = pooled.save(out / "ensemble_policy.npz")
    return PooledRuns(results, path, score)


def _train_one(
    config: TrainConfig,
    people: RunPeople,
    directory: Path,
    resume: bool,
    progress: Callable[[TrainProgress], None] | None,
) -> TrainResult:
    trainee, held_out = people(config)
    trainer = Trainer(config, trainee, directory, eval_participant=held_out, progress=progress)
    return trainer.train(resume=resume)


def _train_in_process(
    config: TrainConfig,
    people: RunPeople,
    directory: Path,
    resume: bool,
    k: int,
    reports: Any,
) -> TrainResult:
    """One run in a spawned process: torch set up as ``regard train`` does, progress queued."""
    from regard.behavior.modulation.sb3_dqn import configure_torch

    configure_torch()

    def told(state: TrainProgress) -> None:
        last = state.step == state.total
        if state.metrics is not None or state.step % PROGRESS_EVERY == 0 or last:
            reports.put((k, state))

    return _train_one(config, people, directory, resume, told)


def _train_in_processes(
    configs: list[TrainConfig],
    people: RunPeople,
    out: Path,
    resume: bool,
    jobs: int,
    progress: Callable[[int, TrainProgress], None] | None,
) -> list[TrainResult]:
    context = multiprocessing.get_context("spawn")
    with context.Manager() as manager, ProcessPoolExecutor(jobs, mp_context=context) as pool:
        reports = manager.Queue()
        futures: list[Future[TrainResult]] = [
            pool.submit(_train_in_process, cfg, people, run_dir(out, k), resume, k, reports)
            for k, cfg in enumerate(configs)
        ]
        while not all(future.done() for future in futures):
            _relay(reports, progress, timeout=0.2)
        _relay(reports, progress, timeout=0.0)
        return [future.result() for future in futures]


def _relay(
    reports: Any, progress: Callable[[int, TrainProgress], None] | None, timeout: float
) -> None:
    """Pass the queued reports on to ``progress`` (waiting up to ``timeout`` s for the first)."""
    try:
        k, state = reports.get(timeout=timeout) if timeout > 0 else reports.get_nowait()
        while True:
            if progress is not None:
                progress(k, state)
            k, state = reports.get_nowait()
    except queue.Empty:
        return
