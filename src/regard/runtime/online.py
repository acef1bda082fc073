"""Online personalisation with a real person: 000's online training (§III-B-3), made safe.

:func:`run_online` fine-tunes a policy (the shipped ``default`` by default) on the person behind
a :class:`regard.perception.participant.CameraParticipant`, the way
:func:`regard.behavior.modulation.personalize.personalize` does on a simulated one: a DQN
initialised with the policy's weights (an ensemble's weight average), a constant small
exploration rate and a fifth of the learning rate; a policy in a calm decision rule (the shipped
default) keeps its rule, and acts through it while it learns
(:mod:`regard.behavior.modulation.calm_learning`). It differs where a person is involved:

- no evaluation sessions: the report gives the time in band of the training steps themselves;
- a step the camera participant marks invalid (the person left, the camera stalled) is not
  stored (:mod:`regard.behavior.modulation.valid_replay`), and the robot holds meanwhile;
- hard caps (:class:`SafetyCaps`): the robot never gets a volume or navigation level above the
  caps (:class:`CappedRobot`), and the session ends after ``max_minutes`` of session time or
  wall time, whichever comes first;
- a checkpoint (model, replay buffer, state) every ``checkpoint_every_s`` of session time and on
  exit; ``stop()`` returning true (Ctrl-C, SIGTERM in the CLI) ends the run after the current
  step, saves, and ``resume=True`` continues from the checkpoint.

Files in ``out_dir``: ``checkpoint/`` (``arrays.npz`` and ``state.json``, data only:
:mod:`regard.behavior.modulation.checkpoint`),
``policy.npz`` (the fine-tuned greedy policy, in the calm rule it started from, if any),
``steps.csv`` (one row per step: time, goal, score, levels, valid) and ``report.json``.
"""

from __future__ import annotations

import csv
import dataclasses
import json
import logging
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from regard.errors import ConfigError
from regard.robots.wrapper import RobotWrapper
from regard.runtime.progress import ProgressEvent
from regard.types import BehaviorLevels, CommandResult, Robot

__all__ = ["CappedRobot", "OnlineConfig", "OnlineResult", "SafetyCaps", "run_online"]

logger = logging.getLogger(__name__)


@dataclass(frozen=True, slots=True)
class SafetyCaps:
    """Hard limits of a session with a person.

    Attributes
    ----------
    max_volume
        Highest volume level the robot is given, 0-10 (000's ladder goes to 10, "look at me!"
        at full volume; 6 keeps it conversational).
    max_navigation
        Highest navigation level, 0-4 (how far the robot may approach).
    max_minutes
        Longest session, minutes (session time and wall time alike).
    """

    max_volume: int = 6
    max_navigation: int = 4
    max_minutes: float = 30.0

    def __post_init__(self) -> None:
        if not 0 <= self.max_volume <= 10:
            raise ConfigError(f"SafetyCaps.max_volume={self.max_volume} is outside 0..10")
        if not 0 <= self.max_navigation <= 4:
            raise ConfigError(f"SafetyCaps.max_navigation={self.max_navigation} is outside 0..4")
        if not 0.0 < self.max_minutes <= 120.0:
            raise ConfigError(f"SafetyCaps.max_minutes={self.max_minutes} is outside (0, 120]")


class CappedRobot(RobotWrapper):
    """A :class:`regard.types.Robot` whose behaviour levels are clipped to :class:`SafetyCaps`."""

    def __init__(self, robot: Robot, caps: SafetyCaps) -> None:
        super().__init__(robot)
        self.caps = caps
        self.clipped = 0
        """Level commands that were clipped."""

    def apply_behavior(self, levels: BehaviorLevels) -> CommandResult:
        capped = dataclasses.replace(
            levels,
            volume=min(levels.volume, self.caps.max_volume),
            navigation=min(levels.navigation, self.caps.max_navigation),
        )
        if capped != levels:
            self.clipped += 1
        return self.robot.apply_behavior(capped)

    def say(self, text: str, volume: float) -> CommandResult:
        return self.robot.say(text, min(volume, self.caps.max_volume / 10.0))


@dataclass(frozen=True, slots=True)
class OnlineConfig:
    """One online personalisation session.

    Attributes
    ----------
    minutes
        Session length, minutes of session time (capped by ``caps.max_minutes``).
    caps
        The hard limits.
    checkpoint_every_s
        Session time between checkpoints, s.
    epsilon
        Constant exploration rate, 0-1.
    learning_rate
        Adam step size; ``None``: a fifth of the training config's (as personalisation).
    learning_starts
        Stored steps before the first update.
    seed
        Seeds the DQN.
    calm_while_learning
        For a policy in a calm rule: act through the rule while learning, from the first step
        (no random warm-up); false acts as SB3's DQN does.
    """

    minutes: float = 10.0
    caps: SafetyCaps = dataclasses.field(default_factory=SafetyCaps)
    checkpoint_every_s: float = 120.0
    epsilon: float = 0.05
    learning_rate: float | None = None
    learning_starts: int = 20
    seed: int = 0
    calm_while_learning: bool = True

    def __post_init__(self) -> None:
        if not self.minutes > 0:
            raise ConfigError(f"OnlineConfig.minutes={self.minutes} must be > 0")
        if self.minutes > self.caps.max_minutes:
            raise ConfigError(
                f"OnlineConfig.minutes={self.minutes} is above the cap of "
                f"{self.caps.max_minutes} minutes"
            )
        if not self.checkpoint_every_s > 0:
            raise ConfigError(f"checkpoint_every_s={self.checkpoint_every_s} must be > 0 s")
        if not 0.0 <= self.epsilon <= 1.0:
            raise ConfigError(f"epsilon={self.epsilon} is outside 0..1")
        if self.learning_starts < 1:
            raise ConfigError(f"learning_starts={self.learning_starts} must be >= 1")


@dataclass(frozen=True)
class OnlineResult:
    """The outcome of :func:`run_online`."""

    steps: int
    """Steps taken in this run and the runs it resumed."""
    valid_steps: int
    """Steps that were valid (stored for learning)."""
    skipped: int
    """Invalid steps, not stored."""
    session_s: float
    """Session time covered, s."""
    time_in_band: float | None
    """Share of valid steps whose score was in the goal's band (``None``: no valid step)."""
    stopped_by: str
    """``minutes``, ``cap``, ``stop`` (Ctrl-C / SIGTERM) or ``source`` (the camera ended)."""
    policy_path: Path
    report_path: Path


def run_online(
    policy: Any,
    participant: Any,
    out_dir: str | Path,
    config: OnlineConfig | None = None,
    *,
    train_config: Any = None,
    resume: bool = False,
    stop: Callable[[], bool] = lambda: False,
    on_step: Callable[[dict[str, Any]], None] | None = None,
    monotonic: Callable[[], float] = time.monotonic,
    progress: Callable[[ProgressEvent], None] | None = None,
) -> OnlineResult:
    """Fine-tune ``policy`` on ``participant`` online (see the module docstring).

    Parameters
    ----------
    policy
        An :class:`~regard.behavior.modulation.dqn_policy.DQNPolicy`, an ensemble, or either in
        a :class:`~regard.behavior.modulation.calm_policy.CalmPolicy` (its rule is kept).
    participant
        The person (a camera participant; any :class:`regard.types.Participant` works).
    out_dir
        Checkpoints, the policy, the per-step log and the report.
    config
        Length, caps, checkpoints, exploration.
    train_config
        The :class:`~regard.behavior.modulation.training.TrainConfig` (episodes, step, DQN);
        the shipped one by default.
    resume
        Continue from ``out_dir/checkpoint`` when it exists.
    stop
        Polled after each step; true ends the run cleanly.
    on_step
        Called after each step with a row of the per-step log (the live view), plus the
        step's ``reward`` (as the environment gave it) and ``action``.
    progress
        Told the run's start, every step (with its reward and goal band), every checkpoint
        and the end (:mod:`regard.runtime.progress`: what the terminal and the console show).
    """
    from regard.behavior.modulation.calm_learning import act_through_rule, keep_rule
    from regard.behavior.modulation.calm_policy import CalmPolicy
    from regard.behavior.modulation.checkpoint import (
        has_checkpoint,
        load_checkpoint,
        save_checkpoint,
    )
    from regard.behavior.modulation.personalize import fine_tunable
    from regard.behavior.modulation.sb3_dqn import (
        build_dqn,
        export_policy,
        import_policy,
    )
    from regard.behavior.modulation.training import load_train_config

    cfg = config or OnlineConfig()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    checkpoint = out / "checkpoint"
    train = train_config or load_train_config()
    start = policy
    policy = fine_tunable(policy)
    train = dataclasses.replace(train, observation=policy.observation_mode)
    dqn_config = dataclasses.replace(
        train.dqn,
        exploration_initial_eps=cfg.epsilon,
        exploration_final_eps=cfg.epsilon,
        learning_rate=train.dqn.learning_rate / 5.0
        if cfg.learning_rate is None
        else cfg.learning_rate,
        learning_rate_final=None,
        # hindsight replay samples whole episodes: none before the first one ends
        learning_starts=max(cfg.learning_starts, train.episode_steps + 1 if train.dqn.her else 1),
        net_arch=tuple(w.shape[0] for w, _ in policy.layers[:-1]),
    )
    env = train.make_env(participant)
    model = build_dqn(env, dqn_config, seed=cfg.seed, skip_invalid=True)
    import_policy(model, policy)
    calm_callbacks = []
    if cfg.calm_while_learning and isinstance(start, CalmPolicy):
        calm_callbacks.append(act_through_rule(model, start, policy.observation_mode))
    state: dict[str, Any] = {"steps": 0, "valid_steps": 0, "skipped": 0, "session_s": 0.0,
                             "in_band": 0}  # fmt: skip
    if resume and has_checkpoint(checkpoint):
        # data only (arrays and JSON); a pickled or foreign checkpoint is refused
        saved = load_checkpoint(model, checkpoint)
        state = {key: saved[key] for key in state if key in saved}
        logger.info("resumed at step %d", state["steps"])
    limit_s = min(cfg.minutes, cfg.caps.max_minutes) * 60.0
    wall_start = monotonic()
    log_path = out / "steps.csv"
    new_log = not (resume and log_path.is_file())
    stopped_by = ["minutes"]
    next_checkpoint = [state["session_s"] + cfg.checkpoint_every_s]

    def tell(kind: str, **data: Any) -> None:
        if progress is not None:
            progress(ProgressEvent(kind, data, monotonic()))

    def save() -> None:
        save_checkpoint(model, checkpoint, {**state, "wall_s": round(monotonic() - wall_start, 3)})
        tell("online.checkpoint", step=state["steps"], t_s=state["session_s"], path=str(checkpoint))

    from stable_baselines3.common.callbacks import BaseCallback

    with log_path.open("w" if new_log else "a", newline="", encoding="utf-8") as handle:
        writer = csv.writer(handle)
        if new_log:
            writer.writerow(["step", "t_s", "goal", "score", "in_band", "head", "navigation",
                             "gesture", "volume", "valid"])  # fmt: skip

        class _Hook(BaseCallback):
            def _on_step(self) -> bool:
                info = self.locals["infos"][0]
                valid = bool(info.get("valid", True))
                state["steps"] += 1
                state["session_s"] += train.step_s
                if valid:
                    state["valid_steps"] += 1
                    state["in_band"] += int(bool(info["in_band"]))
                else:
                    state["skipped"] += 1
                levels = info["levels"]
                row = {"step": state["steps"], "t_s": round(state["session_s"], 3),
                       "goal": info["goal"].name.lower(), "score": round(info["score"], 2),
                       "in_band": bool(info["in_band"]), "head": levels.head,
                       "navigation": levels.navigation, "gesture": levels.gesture,
                       "volume": levels.volume, "valid": valid}  # fmt: skip
                writer.writerow(list(row.values()))
                reward = float(self.locals["rewards"][0])
                action = int(self.locals["actions"][0])
                if on_step is not None:  # the log's row, with the step's reward and action
                    on_step({**row, "reward": reward, "action": action})
                tell("online.step", **row, limit_s=limit_s, levels=dataclasses.asdict(levels),
                     band=list(getattr(env.unwrapped, "bands").band(info["goal"])),  # noqa: B009
                     action=action, reward=reward)  # fmt: skip
                if state["session_s"] >= next_checkpoint[0]:
                    save()
                    next_checkpoint[0] = state["session_s"] + cfg.checkpoint_every_s
                if stop():
                    stopped_by[0] = "stop"
                    return False
                if monotonic() - wall_start >= cfg.caps.max_minutes * 60.0:
                    stopped_by[0] = "cap"
                    return False
                source = getattr(participant, "source", None)
                if source is not None and source.finished:
                    stopped_by[0] = "source"
                    return False
                return bool(state["session_s"] < limit_s)

        remaining = max(1, round((limit_s - state["session_s"]) / train.step_s))
        tell("online.start", limit_s=limit_s, steps=state["steps"], t_s=state["session_s"],
             out=str(out))  # fmt: skip
        try:
            if state["session_s"] < limit_s:
                model.learn(total_timesteps=remaining, reset_num_timesteps=not resume,
                            callback=[_Hook(), *calm_callbacks])  # fmt: skip
        finally:
            save()
    current = keep_rule(
        start, export_policy(model, policy.observation_mode, {"online_steps": state["steps"]})
    )
    policy_path = current.save(out / "policy.npz")
    valid_steps = int(state["valid_steps"])
    result = OnlineResult(
        steps=int(state["steps"]),
        valid_steps=valid_steps,
        skipped=int(state["skipped"]),
        session_s=float(state["session_s"]),
        time_in_band=state["in_band"] / valid_steps if valid_steps else None,
        stopped_by=stopped_by[0],
        policy_path=policy_path,
        report_path=out / "report.json",
    )
    report = {k: (str(v) if isinstance(v, Path) else v)
              for k, v in dataclasses.asdict(result).items()}  # fmt: skip
    report["minutes"] = cfg.minutes
    report["caps"] = dataclasses.asdict(cfg.caps)
    report["replay_buffer_skipped"] = int(getattr(model.replay_buffer, "skipped", 0))
    result.report_path.write_text(json.dumps(report, indent=2) + "\n", encoding="utf-8")
    tell("online.end", stopped_by=result.stopped_by, steps=result.steps, skipped=result.skipped,
         time_in_band=result.time_in_band, policy=str(policy_path))  # fmt: skip
    return result
