"""Training the goal-conditioned DQN: the loop, periodic evaluation, checkpoints, pause/resume.

One loop serves simulation and the real world (000 §III-B-3 trained online for 7.5 h with
people): the environment's :class:`~regard.behavior.modulation.loop.GazeLoop` waits for real time
when given a wall clock, and a step changes each behaviour level by at most one unit, also while
exploring (every action is a -1/0/+1 delta). Training can be paused (:meth:`Trainer.pause`,
honoured after the current step) and resumed from the last checkpoint with its replay buffer.

Files written under ``out_dir``:

``config.toml``
    The :class:`TrainConfig` of the run.
``metrics.csv``
    One row per evaluation: step, wall time, epsilon, mean training reward, and the greedy
    policy's time-in-band per goal on the evaluation participants.
``checkpoint/state.json``, ``checkpoint/arrays.npz``
    The Q-networks, optimizer, replay buffer and step count as data only (JSON and arrays, no
    pickle: :mod:`~regard.behavior.modulation.checkpoint`), every ``checkpoint_every`` steps,
    at a pause and at the end.
``policy.npz``
    The final greedy policy (:class:`~regard.behavior.modulation.dqn_policy.DQNPolicy`).
``best_policy.npz``
    The greedy policy of the evaluation with the highest mean time-in-band on the evaluation
    participants (model selection on people held out of training).
``snapshots/step_NNNNNNN.npz``
    The greedy policy every ``snapshot_every`` steps (unless ``ensemble_from`` is unset).
``ensemble_policy.npz``
    At the end of the run, the snapshot ensemble
    (:class:`~regard.behavior.modulation.ensemble.QEnsemblePolicy`) of the snapshots from
    ``ensemble_from`` of the steps on; it needs no model selection, and is steadier than any one
    snapshot (see :mod:`~regard.behavior.modulation.ensemble`).
``calm_policy.npz``, ``calm_selection.csv``
    With a ``[calm_rule]`` table in the config (:class:`CalmSelectionConfig`), after training,
    :func:`~regard.behavior.modulation.calm_selection.choose_after_training` (``regard train``
    calls it) writes the ensemble acting through the calm decision rule per goal chosen on the
    selection people, and the counts of every rule tried.
``tensorboard/``
    SB3's TensorBoard log, when ``tensorboard`` is installed.
"""

from __future__ import annotations

import csv
import importlib.util
import logging
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import numpy.typing as npt

from regard.behavior.modulation import checkpoint
from regard.behavior.modulation.dqn_policy import DQNPolicy
from regard.behavior.modulation.ensemble import QEnsemblePolicy
from regard.behavior.modulation.env import OBSERVATION_MODES, make_env
from regard.behavior.modulation.goals import Goal, GoalBands
from regard.behavior.modulation.loading import load_policy
from regard.behavior.modulation.policy import Policy
from regard.behavior.modulation.sb3_dqn import (
    DQNConfig,
    build_dqn,
    export_policy,
    require_sb3,
)
from regard.behavior.modulation.schedules import RandomGoals, goal_probabilities
from regard.config import from_mapping, load_toml, to_mapping
from regard.errors import ConfigError, DataFormatError
from regard.types import Clock, Participant, Robot

__all__ = [
    "CalmSelectionConfig",
    "TrainConfig",
    "TrainProgress",
    "TrainResult",
    "Trainer",
    "ensemble_snapshots",
    "episode_hits",
    "evaluate_time_in_band",
    "load_snapshot",
    "load_train_config",
    "note_evaluation",
    "run_evaluation",
    "scored_steps",
    "write_train_config",
]

logger = logging.getLogger(__name__)

METRIC_FIELDS: tuple[str, ...] = (
    "step",
    "wall_s",
    "episodes",
    "epsilon",
    "mean_reward",
    "tib_low",
    "tib_medium",
    "tib_high",
    "tib_mean",
)


@dataclass(frozen=True)
class CalmSelectionConfig:
    """The ``[calm_rule]`` table of a training config: after training, choose the calm decision
    rule per goal for the run's snapshot ensemble on selection people and write
    ``calm_policy.npz`` (:func:`~regard.behavior.modulation.calm_selection.choose_after_training`,
    which ``regard train`` calls). The defaults are those the shipped ``default.npz`` was chosen
    with."""

    people: int = 48
    """Selection people (>= 1): participants ``offset``.. of the training population's seed."""
    offset: int = 10_000
    """First index of the selection people (>= 0), clear of the training people."""
    latent_share: float = 0.5
    """Share of the selection people from the latent-interest family (0-1; read by ``regard
    train`` when it builds them): 0.5, both trained families alike."""
    episodes: int = 40
    """Episodes per goal and rule (>= 1), the same for every rule."""
    seed: int = 9_000
    """Seed of the first episode (>= 0); the episodes are seeds ``seed``.."""
    episode_steps: int = 20
    """Steps per episode (>= 2): 20 x 3 s, the one-minute episodes of figure 3b."""
    settle_steps: int = 7
    """Steps not scored at the start of each episode (>= 0, < ``episode_steps``): 20 s."""
    change_aim: float = 0.30
    """Largest share of steps that change the levels, pooled over the goals (0-1): the aim of
    0.35 with a margin (a rule chosen at 0.35 changed 0.36 of the latent family's held-out
    steps)."""
    settled_aim: float = 0.15
    """Largest share of the steps taken after 15 s in band that change the levels (0-1)."""
    towards_extreme: bool = True
    """Also try every rule moving only towards the extreme at the low and high goals
    (``CalmConfig.towards_extreme``): 81 rules instead of 41 (false: the 41 alone)."""

    def __post_init__(self) -> None:
        for name in ("people", "episodes"):
            if getattr(self, name) < 1:
                raise ConfigError(f"CalmSelectionConfig.{name}={getattr(self, name)} must be >= 1")
        for name in ("offset", "seed", "settle_steps"):
            if getattr(self, name) < 0:
                raise ConfigError(f"CalmSelectionConfig.{name}={getattr(self, name)} must be >= 0")
        if self.episode_steps < 2:
            raise ConfigError(
                f"CalmSelectionConfig.episode_steps={self.episode_steps} must be >= 2"
            )
        if self.settle_steps >= self.episode_steps:
            raise ConfigError(
                f"CalmSelectionConfig.settle_steps={self.settle_steps} must be below "
                f"episode_steps={self.episode_steps}"
            )
        for name in ("latent_share", "change_aim", "settled_aim"):
            value = getattr(self, name)
            if not 0.0 <= value <= 1.0:
                raise ConfigError(f"CalmSelectionConfig.{name}={value} is outside 0..1")


@dataclass(frozen=True)
class TrainConfig:
    """A training run of the goal-conditioned policy (the TOML file of ``regard train``)."""

    seed: int = 0
    """Seeds the model, the environment and the participants' sessions."""
    steps: int = 60_000
    """Environment steps to train for (each ``step_s`` of simulated time)."""
    observation: str = "rich"
    """Observation mode: ``"paper"``, ``"rich"`` or ``"history"`` (see ``env``)."""
    step_s: float = 3.0
    """Seconds each action is held (000 §III-A: W = 3 s), > 0."""
    episode_steps: int = 20
    """Steps per training episode (20 x 3 s = Experiment 01's 60 s per goal), >= 2."""
    initial_levels: str = "random"
    """``"random"`` (uniform, so the policy learns to start anywhere) or ``"inactive"``."""
    population_size: int = 200
    """Participants drawn from (index 0..size-1 of the population)."""
    eval_offset: int = 10_000
    """First index of the evaluation participants (not used in training)."""
    eval_participants: int = 6
    """Evaluation participants; each is evaluated on every goal."""
    eval_every: int = 5_000
    """Steps between evaluations (>= 1)."""
    eval_settle_steps: int = 7
    """Steps of each evaluation episode not scored (20 s settling at 3 s per step)."""
    checkpoint_every: int = 20_000
    """Steps between checkpoints (>= 1)."""
    snapshot_every: int = 2_500
    """Steps between the snapshots of the greedy policy that the ensemble averages (>= 1)."""
    ensemble_from: float | None = 0.5
    """The ensemble averages the snapshots from this fraction of the steps on (0-1: 0.5, the
    second half of the run, after exploration has decayed); ``None`` writes no snapshots and
    no ensemble."""
    goal_weights: tuple[float, float, float] = (1.0, 1.0, 1.0)
    """Relative frequency of the low, medium and high goals in training episodes (each >= 0);
    equal weights draw them uniformly."""
    reward_scale: float = 0.02
    """Factor on eq. (4) during training (> 0): 1/50 keeps the in-band reward at 1, so the
    Q-values stay near 1 where the DQN's Huber loss learns quickly; it does not change the
    optimal policy."""
    change_cost: float = 0.0
    """The cost of change ``kappa`` (DGEI points, >= 0) subtracted from eq. (4) on each step that
    changes the levels (:func:`~regard.behavior.modulation.reward.change_penalty`); 0 trains on
    eq. (4) alone."""
    latent_share: float = 0.0
    """Share of the simulated population drawn from the latent-interest family (0-1; read by
    ``regard train`` when it builds the population: ``PopulationConfig.latent_share``)."""
    bands: GoalBands = field(default_factory=GoalBands)
    """Goal bands (default: the engagement categories)."""
    dqn: DQNConfig = field(default_factory=DQNConfig)
    """The DQN's hyperparameters."""
    calm_rule: CalmSelectionConfig | None = None
    """Choose the calm decision rule per goal for the ensemble after training and write
    ``calm_policy.npz`` (:class:`CalmSelectionConfig`); ``None`` (no table): do not."""
    runs: int = 1
    """Independent training runs (>= 1), with seeds ``seed``, ``seed + 1``, ..; with more than
    one, ``regard train`` trains each in ``out/run_K`` and pools their snapshots into one
    ensemble (:mod:`~regard.behavior.modulation.multi_run`). A :class:`Trainer` trains one run,
    with ``seed``."""

    def __post_init__(self) -> None:
        if self.observation not in OBSERVATION_MODES:
            raise ConfigError(
                f"TrainConfig.observation={self.observation!r} is not one of {OBSERVATION_MODES}"
            )
        if self.initial_levels not in ("random", "inactive"):
            raise ConfigError(
                f"TrainConfig.initial_levels={self.initial_levels!r} is not 'random' or 'inactive'"
            )
        if not self.step_s > 0:
            raise ConfigError(f"TrainConfig.step_s={self.step_s} must be > 0 s")
        if not self.reward_scale > 0:
            raise ConfigError(f"TrainConfig.reward_scale={self.reward_scale} must be > 0")
        if not self.change_cost >= 0:
            raise ConfigError(f"TrainConfig.change_cost={self.change_cost} must be >= 0")
        if not 0.0 <= self.latent_share <= 1.0:
            raise ConfigError(f"TrainConfig.latent_share={self.latent_share} is outside 0..1")
        if self.episode_steps < 2:
            raise ConfigError(f"TrainConfig.episode_steps={self.episode_steps} must be >= 2")
        for name in ("steps", "eval_offset", "eval_settle_steps"):
            if getattr(self, name) < 0:
                raise ConfigError(f"TrainConfig.{name}={getattr(self, name)} must be >= 0")
        if self.ensemble_from is not None and not 0.0 <= self.ensemble_from <= 1.0:
            raise ConfigError(f"TrainConfig.ensemble_from={self.ensemble_from} is outside 0..1")
        for name in (
            "runs",
            "population_size",
            "eval_participants",
            "eval_every",
            "checkpoint_every",
            "snapshot_every",
        ):
            if getattr(self, name) < 1:
                raise ConfigError(f"TrainConfig.{name}={getattr(self, name)} must be >= 1")
        try:
            goal_probabilities(self.goal_weights)
        except ConfigError as exc:
            raise ConfigError(f"TrainConfig.goal_weights: {exc}") from None
        if self.eval_settle_steps >= self.episode_steps:
            raise ConfigError(
                f"TrainConfig.eval_settle_steps={self.eval_settle_steps} must be below "
                f"episode_steps={self.episode_steps}"
            )

    def make_env(
        self,
        participant: Participant,
        *,
        observation: str | None = None,
        clock: Clock | None = None,
        robot: Robot | None = None,
    ) -> gym.Env[dict[str, Any], int]:
        """The environment this run trains in: episodes, observation mode (``observation``
        overrides it), step, bands, start levels and reward scale of this config."""
        return make_env(
            participant,
            max_episode_steps=self.episode_steps,
            observation=self.observation if observation is None else observation,
            step_s=self.step_s,
            bands=self.bands,
            initial_levels="random" if self.initial_levels == "random" else None,
            reward_scale=self.reward_scale,
            change_cost=self.change_cost,
            goal_schedule=RandomGoals(weights=self.goal_weights),
            clock=clock,
            robot=robot,
        )


def load_train_config(path: str | Path | None = None) -> TrainConfig:
    """A :class:`TrainConfig` from a TOML file; ``None`` reads the shipped default."""
    if path is None:
        import importlib.resources

        path = Path(str(importlib.resources.files("regard") / "data" / "gcrl" / "default.toml"))
    return from_mapping(TrainConfig, load_toml(path), source=str(path))


def evaluate_time_in_band(
    policy: Policy,
    participant: Participant,
    config: TrainConfig,
    *,
    sessions: int,
    seed: int,
) -> dict[Goal, float]:
    """The greedy policy's time-in-band per goal, each goal for ``sessions`` episodes (seeds
    ``seed``, ``seed + 1``, ...), scored as :func:`episode_hits` scores them."""
    hits = episode_hits(policy, participant, config, seeds=range(seed, seed + sessions))
    return {
        goal: float(counts.sum()) / (len(counts) * scored_steps(config))
        for goal, counts in hits.items()
    }


EVAL_SEED_OFFSET = 1_000_003
"""A run's evaluation episodes are seeds ``config.seed + EVAL_SEED_OFFSET``.. (no training
episode's)."""


def run_evaluation(
    policy: Policy, participant: Participant, config: TrainConfig
) -> dict[Goal, float]:
    """Time in band per goal on a run's evaluation episodes (``eval_participants`` per goal,
    the same episodes at every evaluation of the run)."""
    return evaluate_time_in_band(
        policy,
        participant,
        config,
        sessions=config.eval_participants,
        seed=config.seed + EVAL_SEED_OFFSET,
    )


def note_evaluation(ensemble: QEnsemblePolicy, tib: dict[Goal, float]) -> float | None:
    """Keep ``tib`` in the ensemble's meta (``eval_time_in_band``) and return its mean (4
    decimals); ``None`` for no evaluation."""
    if not tib:
        return None
    ensemble.meta["eval_time_in_band"] = {g.name.lower(): round(v, 4) for g, v in tib.items()}
    return round(float(np.mean(list(tib.values()))), 4)


def scored_steps(config: TrainConfig) -> int:
    """Steps of an evaluation episode that count: those after ``eval_settle_steps``."""
    return config.episode_steps - config.eval_settle_steps


def episode_hits(
    policy: Policy,
    participant: Participant,
    config: TrainConfig,
    *,
    seeds: Iterable[int],
    goals: Iterable[Goal] = tuple(Goal),
) -> dict[Goal, npt.NDArray[np.int64]]:
    """In-band steps of each evaluation episode, per goal: one episode per seed.

    Each episode starts at random levels (as training does), runs ``episode_steps`` steps and
    counts the in-band steps after ``eval_settle_steps`` (:func:`scored_steps` of them). The
    same seed gives the same person and session to every policy, so two policies can be
    compared episode by episode. The policy sees the observation mode it was trained on (its
    ``observation_mode``), else the config's.
    """
    env = config.make_env(
        participant, observation=str(getattr(policy, "observation_mode", config.observation))
    )
    seeds = tuple(seeds)
    result: dict[Goal, npt.NDArray[np.int64]] = {}
    for goal in goals:
        counts = []
        for seed in seeds:
            policy.reset()
            obs, _ = env.reset(seed=seed, options={"goal": goal})
            hits = 0
            for k in range(config.episode_steps):
                obs, _, _, _, info = env.step(policy.act(obs))
                if k >= config.eval_settle_steps:
                    hits += bool(info["in_band"])
            counts.append(hits)
        result[goal] = np.asarray(counts, dtype=np.int64)
    return result


@dataclass(frozen=True)
class TrainProgress:
    """What the progress hook of :class:`Trainer` is told after every step."""

    step: int
    total: int
    episodes: int
    epsilon: float
    metrics: dict[str, float] | None
    """The latest evaluation row, when one was just written."""


@dataclass(frozen=True)
class TrainResult:
    """The outcome of :meth:`Trainer.train`."""

    steps: int
    """Environment steps trained in total (all sessions of this run)."""
    wall_s: float
    """Wall time of this call, seconds."""
    paused: bool
    """Whether training stopped at a pause rather than at the step budget."""
    policy_path: Path
    """Where the final greedy policy was written."""
    best_policy_path: Path | None
    """The best evaluated policy so far (``None`` without evaluations)."""
    best_score: float | None
    """Its mean time-in-band on the evaluation participants."""
    ensemble_policy_path: Path | None
    """The snapshot ensemble of a finished run (``None``: paused, no snapshots in its window,
    or ``ensemble_from`` unset)."""
    ensemble_score: float | None
    """Its mean time-in-band on the evaluation participants, on the same episodes as every
    evaluation (``None`` without evaluation participants or ensemble)."""
    metrics: list[dict[str, float]]
    """The evaluation rows of this call."""


class Trainer:
    """Train a goal-conditioned DQN on a participant (a population or one person).

    Parameters
    ----------
    config
        The run's configuration.
    participant
        Trained against; a :class:`~regard.behavior.modulation.participants.SampledParticipant`
        for a population.
    out_dir
        Where the metrics, checkpoints and policy go; an existing checkpoint there is resumed by
        :meth:`train` (``resume=True``).
    eval_participant
        Evaluated on every ``eval_every`` steps; ``None`` skips evaluation.
    clock, robot
        For online training against the real world (wall clock, live robot).
    progress
        Called after every step with a :class:`TrainProgress`.
    stop
        Asked after every step; ``True`` pauses there as :meth:`pause` does (how a signal
        handler, or another process, pauses a run it does not hold).
    """

    def __init__(
        self,
        config: TrainConfig,
        participant: Participant,
        out_dir: str | Path,
        *,
        eval_participant: Participant | None = None,
        clock: Clock | None = None,
        robot: Robot | None = None,
        progress: Callable[[TrainProgress], None] | None = None,
        stop: Callable[[], bool] | None = None,
    ) -> None:
        require_sb3()
        self.config = config
        self.out_dir = Path(out_dir)
        self.eval_participant = eval_participant
        self.progress = progress
        self.stop = stop
        self.env = config.make_env(participant, clock=clock, robot=robot)
        self.env.reset(seed=config.seed)
        tensorboard = (
            str(self.out_dir / "tensorboard")
            if importlib.util.find_spec("tensorboard") is not None
            else None
        )
        self.model = build_dqn(
            self.env, config.dqn, seed=config.seed, tensorboard_log=tensorboard, skip_invalid=True
        )
        self._pause_requested = False
        self.wall_s = 0.0
        """Wall time spent training so far, seconds (kept across resumes)."""
        self.best_score: float | None = None
        """Best mean time-in-band seen at an evaluation (kept across resumes)."""
        self._session_started: float | None = None

    # -- files -------------------------------------------------------------------------------

    @property
    def checkpoint_dir(self) -> Path:
        """``out_dir/checkpoint``."""
        return self.out_dir / "checkpoint"

    @property
    def snapshot_dir(self) -> Path:
        """``out_dir/snapshots``."""
        return self.out_dir / "snapshots"

    @property
    def steps_done(self) -> int:
        """Environment steps trained so far (including resumed ones)."""
        return int(self.model.num_timesteps)

    def has_checkpoint(self) -> bool:
        """Whether ``out_dir`` holds a checkpoint to resume (loading checks that it is one)."""
        return checkpoint.has_checkpoint(self.checkpoint_dir)

    def save_checkpoint(self) -> Path:
        """Write the model, its replay buffer and the step count, as data only."""
        state = {
            "steps": self.steps_done,
            "wall_s": round(self.wall_s, 3),
            "best_score": self.best_score,
            "config": to_mapping(self.config),
        }
        checkpoint.save_checkpoint(self.model, self.checkpoint_dir, state)
        logger.info("checkpoint at step %d in %s", self.steps_done, self.checkpoint_dir)
        return self.checkpoint_dir

    def load_checkpoint(self) -> int:
        """Resume from ``out_dir/checkpoint``; return the step count reached there.

        Raises
        ------
        CheckpointError
            If the folder holds a pickled checkpoint or anything but a data-only checkpoint
            of this configuration.
        """
        state = checkpoint.load_checkpoint(self.model, self.checkpoint_dir, to_mapping(self.config))
        self.wall_s = float(state.get("wall_s", 0.0))
        self.best_score = state.get("best_score")
        logger.info("resumed at step %d", state["steps"])
        return int(state["steps"])

    def policy(self) -> Policy:
        """The current greedy policy (NumPy)."""
        return export_policy(
            self.model,
            self.config.observation,
            {
                "steps": self.steps_done,
                "train_wall_s": round(self.wall_s + self._running_s(), 1),
                "seed": self.config.seed,
                "train_config": to_mapping(self.config),
            },
        )

    # -- the loop ----------------------------------------------------------------------------

    def pause(self) -> None:
        """Stop at the current step, writing a checkpoint (resume with :meth:`train`).

        Stable-Baselines3 stops before it stores the transition of that step, so the one
        transition is not in the saved replay buffer; everything before it is.
        """
        self._pause_requested = True

    def evaluate(self, policy: Policy | None = None) -> dict[Goal, float]:
        """Time-in-band per goal of ``policy`` (default: the current greedy policy) on the
        evaluation participants; every call plays the same episodes."""
        if self.eval_participant is None:
            return {}
        return run_evaluation(
            self.policy() if policy is None else policy, self.eval_participant, self.config
        )

    def train(self, steps: int | None = None, *, resume: bool = True) -> TrainResult:
        """Train until ``steps`` in total (default ``config.steps``) or a pause.

        With ``resume`` and a checkpoint in ``out_dir``, training continues from it (model and
        replay buffer); the step budget counts the resumed steps.
        """
        from stable_baselines3.common.callbacks import BaseCallback

        total = self.config.steps if steps is None else steps
        if total < 0:
            raise ConfigError(f"steps must be >= 0, got {total}")
        if resume and self.has_checkpoint():
            self.load_checkpoint()
        if self.steps_done == 0:
            self._forget_snapshots()
        self.out_dir.mkdir(parents=True, exist_ok=True)
        self._write_config()
        metrics_path = self.out_dir / "metrics.csv"
        new_file = not metrics_path.exists()
        rows: list[dict[str, float]] = []
        trainer = self
        started = time.perf_counter()
        self._session_started = started
        self._pause_requested = False
        rewards: list[float] = []
        episodes = [0]
        snapshots = self.config.ensemble_from is not None

        class _Hook(BaseCallback):
            def _on_step(self) -> bool:
                step = int(self.num_timesteps)
                rewards.extend(float(r) for r in self.locals.get("rewards", ()))
                episodes[0] += int(np.sum(self.locals.get("dones", ())))
                row = None
                if step % trainer.config.eval_every == 0 or step == total:
                    row = trainer._metrics_row(step, started, episodes[0], rewards)
                    rewards.clear()
                    rows.append(row)
                    trainer._keep_best(row)
                    trainer._append_metrics(metrics_path, row)
                if snapshots and step % trainer.config.snapshot_every == 0:
                    trainer.policy().save(trainer.snapshot_dir / f"step_{step:07d}.npz")
                if step % trainer.config.checkpoint_every == 0:
                    trainer.save_checkpoint()
                if trainer.progress is not None:
                    trainer.progress(
                        TrainProgress(step, total, episodes[0], trainer._epsilon(), row)
                    )
                if trainer.stop is not None and trainer.stop():
                    trainer._pause_requested = True
                return not trainer._pause_requested

        if new_file:
            with metrics_path.open("w", newline="") as handle:
                csv.writer(handle).writerow(METRIC_FIELDS)
        remaining = max(0, total - self.steps_done)
        if remaining:
            self.model.learn(
                total_timesteps=remaining,
                callback=_Hook(),
                reset_num_timesteps=False,
                tb_log_name="dqn",
            )
        paused = self._pause_requested
        self.wall_s += time.perf_counter() - started
        self._session_started = None
        self.save_checkpoint()
        policy_path = self.policy().save(self.out_dir / "policy.npz")
        best = self.out_dir / "best_policy.npz"
        ensemble_path, ensemble_score = None, None
        if not paused and self.steps_done >= total:
            ensemble = self.ensemble(total)
            if ensemble is not None:
                ensemble_score = note_evaluation(ensemble, self.evaluate(ensemble))
                ensemble_path = ensemble.save(self.out_dir / "ensemble_policy.npz")
                logger.info("snapshot ensemble of %d: %s", ensemble.size, ensemble_score)
        return TrainResult(
            self.steps_done,
            time.perf_counter() - started,
            paused,
            policy_path,
            best if best.is_file() else None,
            self.best_score,
            ensemble_path,
            ensemble_score,
            rows,
        )

    def ensemble(self, total: int | None = None) -> QEnsemblePolicy | None:
        """The snapshot ensemble of a run of ``total`` steps (default ``config.steps``): the
        snapshots in ``out_dir/snapshots`` from ``ensemble_from * total`` to ``total`` steps;
        ``None`` if there are none or ``ensemble_from`` is unset."""
        total = self.config.steps if total is None else total
        chosen = ensemble_snapshots(self.snapshot_dir, self.config.ensemble_from, total)
        if not chosen:
            return None
        members = [load_snapshot(path) for _, path in chosen]
        return QEnsemblePolicy(
            members,
            {
                "steps": total,
                "member_steps": [step for step, _ in chosen],
                "train_wall_s": round(self.wall_s, 1),
                "seed": self.config.seed,
                "train_config": to_mapping(self.config),
            },
        )

    # -- internals ---------------------------------------------------------------------------

    def _keep_best(self, row: dict[str, float]) -> None:
        score = row["tib_mean"]
        if np.isnan(score) or (self.best_score is not None and score <= self.best_score):
            return
        self.best_score = float(score)
        self.policy().save(self.out_dir / "best_policy.npz")
        logger.info("new best policy at step %d: %.3f", row["step"], score)

    def _forget_snapshots(self) -> None:
        """A run starting from step 0 drops the snapshots another run left in ``out_dir``, so
        that its ensemble holds its own networks only (its checkpoint is overwritten too)."""
        stale = _snapshots(self.snapshot_dir)
        for _, path in stale:
            path.unlink()
        if stale:
            logger.warning("removed %d snapshots of an earlier run in %s", len(stale), self.out_dir)

    def _running_s(self) -> float:
        started = self._session_started
        return 0.0 if started is None else time.perf_counter() - started

    def _epsilon(self) -> float:
        return float(getattr(self.model, "exploration_rate", 0.0))

    def _metrics_row(
        self, step: int, started: float, episodes: int, rewards: list[float]
    ) -> dict[str, float]:
        tib = self.evaluate()
        row: dict[str, float] = {
            "step": step,
            "wall_s": round(time.perf_counter() - started, 3),
            "episodes": episodes,
            "epsilon": round(self._epsilon(), 4),
            "mean_reward": round(float(np.mean(rewards)), 3) if rewards else float("nan"),
        }
        for goal in Goal:
            row[f"tib_{goal.name.lower()}"] = round(tib.get(goal, float("nan")), 4)
        row["tib_mean"] = round(float(np.mean(list(tib.values()))), 4) if tib else float("nan")
        return row

    @staticmethod
    def _append_metrics(path: Path, row: dict[str, Any]) -> None:
        with path.open("a", newline="") as handle:
            csv.writer(handle).writerow([row[k] for k in METRIC_FIELDS])

    def _write_config(self) -> None:
        write_train_config(self.config, self.out_dir / "config.toml")


def write_train_config(config: TrainConfig, path: Path) -> Path:
    """``config`` as the TOML that :func:`load_train_config` reads back (the same config)."""
    import tomli_w

    # TOML has no null: an unset optional field is left out (and reads back as unset).
    path.write_text(tomli_w.dumps(_without_none(to_mapping(config))))
    return path


def ensemble_snapshots(
    directory: Path, ensemble_from: float | None, total: int
) -> list[tuple[int, Path]]:
    """(step, path) of the snapshots in ``directory`` that a run of ``total`` steps averages:
    those from ``ensemble_from * total`` to ``total`` steps, in step order (none when
    ``ensemble_from`` is unset)."""
    if ensemble_from is None:
        return []
    return sorted(
        (step, path)
        for step, path in _snapshots(directory)
        if ensemble_from * total <= step <= total
    )


def _snapshots(directory: Path) -> list[tuple[int, Path]]:
    """(step, path) of the snapshot files ``step_NNNNNNN.npz`` in ``directory``."""
    found = []
    for path in directory.glob("step_*.npz"):
        digits = path.stem.removeprefix("step_")
        if digits.isdigit():
            found.append((int(digits), path))
    return found


def load_snapshot(path: Path) -> DQNPolicy:
    """The greedy network of a snapshot file (a DQN policy, else :class:`DataFormatError`)."""
    policy = load_policy(path)
    if not isinstance(policy, DQNPolicy):
        raise DataFormatError(f"a snapshot must be a DQN policy, not {policy.kind!r}", path=path)
    return policy


def _without_none(mapping: dict[str, Any]) -> dict[str, Any]:
    return {
        key: _without_none(value) if isinstance(value, dict) else value
        for key, value in mapping.items()
        if value is not None
    }
