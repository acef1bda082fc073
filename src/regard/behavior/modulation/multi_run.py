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

Stopping: ``stop`` (asked between steps; ``regard train`` sets it on Ctrl-C) pauses every run
that is training at its current step, with its checkpoint, and starts no other. A run that
fails in its own process pauses the others the same way, and its error is raised once they
have stopped (:class:`RunFailed`, naming the run and its seed): the runs that did not fail
lose nothing, and the same call resumes them all.
"""

from __future__ import annotations

import dataclasses
import functools
import multiprocessing
import queue
import signal
from collections.abc import Callable
from concurrent.futures import Future, ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from multiprocessing.managers import SyncManager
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
from regard.errors import ConfigError, RegardError
from regard.types import Participant

__all__ = [
    "PooledRuns",
    "RunFailed",
    "RunPeople",
    "pooled_ensemble",
    "run_config",
    "run_dir",
    "train_runs",
]

PROGRESS_EVERY = 250
"""Steps between the progress reports a run in another process sends."""
STOP_EVERY = 20
"""Steps between the looks a run in another process takes at the shared stop request."""


class RunFailed(RegardError):
    """A run of :func:`train_runs` failed; the others had finished or were paused with their
    checkpoints (``error``: what the run raised)."""

    def __init__(self, run: int, seed: int, error: BaseException) -> None:
        self.run = run
        self.seed = seed
        self.error = error
        super().__init__(
            f"run {run} (seed {seed}) failed: {type(error).__name__}: {error}; the other runs "
            "were paused at their checkpoints, and the same command resumes every run"
        )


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

    total: int
    """The runs of the config (``runs`` is shorter when a pause came before some began)."""

    @property
    def paused(self) -> bool:
        """Whether any run stopped at a pause or never began."""
        return len(self.runs) < self.total or any(run.paused for run in self.runs)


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
    stop: Callable[[], bool] | None = None,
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
    stop
        Asked between steps (from this process); ``True`` pauses every run that is training
        at its current step and starts no other (module doc).

    Raises
    ------
    RunFailed
        A run failed, after the others paused.
    """
    if jobs < 1:
        raise ConfigError(f"jobs must be >= 1, got {jobs}")
    out = Path(out)
    configs = [run_config(config, k) for k in range(config.runs)]
    out.mkdir(parents=True, exist_ok=True)
    write_train_config(config, out / "config.toml")
    if jobs == 1:
        results = []
        for k, cfg in enumerate(configs):
            if stop is not None and stop():
                break
            told = progress and functools.partial(progress, k)
            try:
                results.append(_train_one(cfg, people, run_dir(out, k), resume, told, stop))
            except Exception as error:
                raise RunFailed(k, cfg.seed, error) from error
    else:
        results = _train_in_processes(configs, people, out, resume, jobs, progress, stop)
    done = len(results) == len(configs) and not any(r.paused for r in results)
    pooled = pooled_ensemble(config, out) if done else None
    path, score = None, None
    if pooled is not None:
        _, held_out = people(config)
        if held_out is not None:
            score = note_evaluation(pooled, run_evaluation(pooled, held_out, config))
        path = pooled.save(out / "ensemble_policy.npz")
    return PooledRuns(results, path, score, len(configs))


def _train_one(
    config: TrainConfig,
    people: RunPeople,
    directory: Path,
    resume: bool,
    progress: Callable[[TrainProgress], None] | None,
    stop: Callable[[], bool] | None,
) -> TrainResult:
    trainee, held_out = people(config)
    trainer = Trainer(
        config, trainee, directory, eval_participant=held_out, progress=progress, stop=stop
    )
    return trainer.train(resume=resume)


def _ignore_interrupts() -> None:
    """In a run's process and the queue's manager: Ctrl-C reaches the whole terminal's process
    group, and only the parent answers it (by setting the shared stop request)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _train_in_process(
    config: TrainConfig,
    people: RunPeople,
    directory: Path,
    resume: bool,
    k: int,
    reports: Any,
    stopping: Any,
) -> TrainResult | None:
    """One run in a spawned process: torch set up as ``regard train`` does, progress queued,
    the shared stop request looked at every :data:`STOP_EVERY` steps; ``None``, not begun, when
    the request came before it could start."""
    from regard.behavior.modulation.sb3_dqn import configure_torch

    if stopping.is_set():
        return None
    configure_torch()
    steps = [0]

    def told(state: TrainProgress) -> None:
        last = state.step == state.total
        if state.metrics is not None or state.step % PROGRESS_EVERY == 0 or last:
            reports.put((k, state))

    def asked() -> bool:
        steps[0] += 1
        return steps[0] % STOP_EVERY == 0 and bool(stopping.is_set())

    return _train_one(config, people, directory, resume, told, asked)


def _train_in_processes(
    configs: list[TrainConfig],
    people: RunPeople,
    out: Path,
    resume: bool,
    jobs: int,
    progress: Callable[[int, TrainProgress], None] | None,
    stop: Callable[[], bool] | None,
) -> list[TrainResult]:
    context = multiprocessing.get_context("spawn")
    manager = SyncManager(ctx=context)
    manager.start(_ignore_interrupts)
    with (
        manager,
        ProcessPoolExecutor(jobs, mp_context=context, initializer=_ignore_interrupts) as pool,
    ):
        reports = manager.Queue()
        stopping = manager.Event()
        futures: list[Future[TrainResult | None]] = [
            pool.submit(
                _train_in_process, cfg, people, run_dir(out, k), resume, k, reports, stopping
            )
            for k, cfg in enumerate(configs)
        ]
        while not all(future.done() for future in futures):
            _relay(reports, progress, timeout=0.2)
            failed = any(f.done() and not f.cancelled() and f.exception() for f in futures)
            if failed or (stop is not None and stop()):
                stopping.set()
                for future in futures:
                    future.cancel()  # those not begun
        _relay(reports, progress, timeout=0.0)
    for k, future in enumerate(futures):
        error = None if future.cancelled() else future.exception()
        if error is not None:
            if isinstance(error, BrokenProcessPool):
                error = RuntimeError("its process died (killed, or out of memory?)")
            raise RunFailed(k, configs[k].seed, error) from error
    begun = (future.result() for future in futures if not future.cancelled())
    return [result for result in begun if result is not None]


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
