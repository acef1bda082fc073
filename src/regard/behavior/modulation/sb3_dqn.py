"""The goal-conditioned DQN of 000 §III-B with Stable-Baselines3, with or without HER.

One Q-network for all goals takes the observation and the desired goal (``MultiInputPolicy``
over the env's Dict observation) and outputs 81 Q-values (000 §III-B-1). Hindsight experience
replay (``HerReplayBuffer``, SB3 docs) relabels stored transitions with goals reached
later in the episode and rewards them with the env's vectorised ``compute_reward`` (eq. (4)).

PyTorch and Stable-Baselines3 are imported here only, lazily; a missing install raises
:class:`regard.errors.DependencyNotInstalled` naming the ``rl`` extra. SB3 seeds torch, NumPy
and the action space from the run's seed; with :func:`configure_torch` (one torch thread,
deterministic algorithms), which the command that trains calls once, a run is reproducible on
the same software stack. Importing or checking for the library changes no process-wide state.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from regard.behavior.modulation.dqn_policy import DQNPolicy
from regard.errors import ConfigError, DependencyNotInstalled

if TYPE_CHECKING:
    import gymnasium as gym

__all__ = [
    "DQNConfig",
    "LinearSchedule",
    "build_dqn",
    "configure_torch",
    "dqn_class",
    "export_policy",
    "freeze_hidden_layers",
    "import_policy",
    "require_sb3",
]


@dataclass(frozen=True)
class DQNConfig:
    """Hyperparameters of the goal-conditioned DQN. 000 publishes none; these are SB3's DQN
    defaults scaled to a 3-s step budget (tens of thousands of steps, not millions)."""

    learning_rate: float = 5e-4
    """Adam step size at the start of training, > 0."""
    learning_rate_final: float | None = None
    """Adam step size at the end of training, > 0: the step size falls linearly from
    ``learning_rate`` to it over the run (steadier late Q-values); ``None`` keeps it constant."""
    buffer_size: int = 100_000
    """Replay buffer capacity, transitions (>= 1)."""
    learning_starts: int = 1_000
    """Steps of random actions before the first update (>= 0; more than one episode for HER)."""
    batch_size: int = 128
    """Minibatch size (>= 1)."""
    gamma: float = 0.9
    """Discount per 3-s step, 0-1: ~10 steps (30 s) of look-ahead, enough to cross a band."""
    train_freq: int = 1
    """Environment steps between updates (>= 1)."""
    gradient_steps: int = 1
    """Gradient steps per update (>= 1)."""
    target_update_interval: int = 500
    """Steps between target-network updates (>= 1)."""
    tau: float = 1.0
    """Target update coefficient, 0-1: 1 copies the online network (DQN's hard update), a
    small value with ``target_update_interval = 1`` is a Polyak average (steadier targets)."""
    exploration_fraction: float = 0.3
    """Fraction of training over which epsilon decays linearly, 0-1."""
    exploration_initial_eps: float = 1.0
    """Initial epsilon, 0-1."""
    exploration_final_eps: float = 0.05
    """Final epsilon, 0-1."""
    net_arch: tuple[int, ...] = (64, 64)
    """Hidden layer sizes of the Q-network (ReLU)."""
    max_grad_norm: float = 10.0
    """Gradient clipping norm, > 0."""
    her: bool = True
    """Use hindsight experience replay."""
    n_sampled_goal: int = 4
    """HER: relabelled goals per real transition (>= 1)."""
    goal_selection_strategy: str = "future"
    """HER: ``"future"``, ``"final"`` or ``"episode"``."""
    double: bool = False
    """Double DQN targets (van Hasselt et al. 2016): the online network picks the next action,
    the target network values it, which removes the max operator's upward bias under noisy
    rewards (one 3-s DGEI score is a noisy reading)."""

    def __post_init__(self) -> None:
        for name in (
            "gamma",
            "tau",
            "exploration_fraction",
            "exploration_initial_eps",
            "exploration_final_eps",
        ):
            value = getattr(self, name)
            if not 0.0 <= value <= 1.0:
                raise ConfigError(f"DQNConfig.{name}={value} is outside 0..1")
        for name in (
            "buffer_size",
            "batch_size",
            "train_freq",
            "gradient_steps",
            "target_update_interval",
            "n_sampled_goal",
        ):
            value = getattr(self, name)
            if value < 1:
                raise ConfigError(f"DQNConfig.{name}={value} must be >= 1")
        if self.learning_starts < 0:
            raise ConfigError(f"DQNConfig.learning_starts={self.learning_starts} must be >= 0")
        if not self.learning_rate > 0 or not self.max_grad_norm > 0:
            raise ConfigError(
                f"DQNConfig.learning_rate={self.learning_rate} and max_grad_norm="
                f"{self.max_grad_norm} must be > 0"
            )
        if self.learning_rate_final is not None and not self.learning_rate_final > 0:
            raise ConfigError(
                f"DQNConfig.learning_rate_final={self.learning_rate_final} must be > 0 (or unset)"
            )
        if not self.net_arch or any(n < 1 for n in self.net_arch):
            raise ConfigError(f"DQNConfig.net_arch={self.net_arch} needs positive layer sizes")
        if self.goal_selection_strategy not in ("future", "final", "episode"):
            raise ConfigError(
                f"DQNConfig.goal_selection_strategy={self.goal_selection_strategy!r} is not "
                f"one of 'future', 'final', 'episode'"
            )


@dataclass(frozen=True)
class LinearSchedule:
    """SB3 learning-rate schedule: ``start`` at progress 1 (the first step), ``end`` at 0."""

    start: float
    end: float

    def __call__(self, progress_remaining: float) -> float:
        return self.end + (self.start - self.end) * progress_remaining


def dqn_class(double: bool = False) -> Any:
    """SB3's ``DQN``, or with ``double`` its Double-DQN variant (:func:`_double_dqn_class`)."""
    sb3 = require_sb3()
    return _double_dqn_class() if double else sb3.DQN


@functools.cache
def _double_dqn_class() -> Any:
    """``DQN`` with Double-DQN targets. SB3 and sb3-contrib ship none, so this overrides
    ``DQN.train``: SB3 2.x's update with ``max_a Q_target(s', a)`` replaced by
    ``Q_target(s', argmax_a Q_online(s', a))``; everything else (Huber loss, clipping, n-step
    discounts, the counters it logs) as SB3 does it."""
    sb3 = require_sb3()
    import torch
    from torch.nn import functional

    class DoubleDQN(sb3.DQN):  # type: ignore[name-defined,misc]  # SB3 is imported lazily
        def train(self, gradient_steps: int, batch_size: int = 100) -> None:
            self.policy.set_training_mode(True)
            self._update_learning_rate(self.policy.optimizer)
            losses = []
            for _ in range(gradient_steps):
                data = self.replay_buffer.sample(batch_size, env=self._vec_normalize_env)
                discounts = data.discounts if data.discounts is not None else self.gamma
                with torch.no_grad():
                    best = self.q_net(data.next_observations).argmax(dim=1, keepdim=True)
                    next_q = torch.gather(self.q_net_target(data.next_observations), 1, best)
                    target = data.rewards + (1 - data.dones) * discounts * next_q
                current = torch.gather(self.q_net(data.observations), 1, data.actions.long())
                loss = functional.smooth_l1_loss(current, target)
                losses.append(loss.item())
                self.policy.optimizer.zero_grad()
                loss.backward()  # type: ignore[no-untyped-call]
                torch.nn.utils.clip_grad_norm_(self.policy.parameters(), self.max_grad_norm)
                self.policy.optimizer.step()
            self._n_updates += gradient_steps
            self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
            self.logger.record("train/loss", np.mean(losses))

    return DoubleDQN


def require_sb3(feature: str = "training the goal-conditioned DQN") -> Any:
    """Import Stable-Baselines3 (and so torch) or raise a clear error; returns the module.

    It changes no process-wide setting; :func:`configure_torch` does that, visibly.
    """
    try:
        import stable_baselines3
    except ImportError as exc:
        raise DependencyNotInstalled("stable-baselines3", "rl", feature) from exc
    return stable_baselines3


def configure_torch(threads: int = 1, *, deterministic: bool = True) -> None:
    """Set torch up for reproducible training, for the whole process.

    Call it once, from the command that trains (``regard train``, the training benchmark),
    before the first network is built: a run is then a function of its config, seed and
    population (``regard train`` twice gives the same Q-weights).

    Parameters
    ----------
    threads
        Torch's intra-op threads (>= 1); one by default, since the machines regard trains on are
        shared and the network is small.
    deterministic
        Use deterministic algorithms only (``torch.use_deterministic_algorithms``).

    Raises
    ------
    ConfigError
        If ``threads`` < 1.
    DependencyNotInstalled
        If torch is not installed (the ``rl`` extra).
    """
    if threads < 1:
        raise ConfigError(f"configure_torch threads={threads!r} must be >= 1")
    try:
        import torch
    except ImportError as exc:
        raise DependencyNotInstalled("torch", "rl", "training the goal-conditioned DQN") from exc
    torch.set_num_threads(threads)
    torch.use_deterministic_algorithms(deterministic)


def build_dqn(
    env: gym.Env[Any, Any],
    config: DQNConfig | None = None,
    *,
    seed: int = 0,
    tensorboard_log: str | None = None,
    skip_invalid: bool = False,
) -> Any:
    """A Stable-Baselines3 ``DQN`` on ``env`` (a wrapped :class:`GazeModulationEnv`).

    With ``skip_invalid`` the replay buffer stores no step whose ``info["valid"]`` is false
    (online training with a camera, :mod:`regard.behavior.modulation.valid_replay`).

    Returns
    -------
    stable_baselines3.DQN
        Untrained, seeded with ``seed``.
    """
    config = DQNConfig() if config is None else config
    require_sb3()
    from stable_baselines3 import HerReplayBuffer

    kwargs: dict[str, Any] = {}
    if config.her:
        kwargs["replay_buffer_class"] = HerReplayBuffer
        kwargs["replay_buffer_kwargs"] = {
            "n_sampled_goal": config.n_sampled_goal,
            "goal_selection_strategy": config.goal_selection_strategy,
        }
        if float(getattr(env.unwrapped, "change_cost", 0.0)) > 0.0:
            # The cost of change is read back from each transition's info (compute_reward).
            kwargs["replay_buffer_kwargs"]["copy_info_dict"] = True
    if skip_invalid:
        from regard.behavior.modulation import valid_replay

        plain, her = valid_replay.valid_only_buffers()
        kwargs["replay_buffer_class"] = her if config.her else plain
    return dqn_class(config.double)(
        "MultiInputPolicy",
        env,
        learning_rate=(
            config.learning_rate
            if config.learning_rate_final is None
            else LinearSchedule(config.learning_rate, config.learning_rate_final)
        ),
        buffer_size=config.buffer_size,
        learning_starts=config.learning_starts,
        batch_size=config.batch_size,
        gamma=config.gamma,
        train_freq=config.train_freq,
        gradient_steps=config.gradient_steps,
        target_update_interval=config.target_update_interval,
        tau=config.tau,
        exploration_fraction=config.exploration_fraction,
        exploration_initial_eps=config.exploration_initial_eps,
        exploration_final_eps=config.exploration_final_eps,
        max_grad_norm=config.max_grad_norm,
        policy_kwargs={"net_arch": list(config.net_arch)},
        tensorboard_log=tensorboard_log,
        seed=seed,
        device="cpu",
        verbose=0,
        **kwargs,
    )


def _linear_layers(q_net: Any) -> list[Any]:
    import torch

    return [m for m in q_net.q_net.modules() if isinstance(m, torch.nn.Linear)]


def freeze_hidden_layers(model: Any) -> int:
    """Let only the output layer of the DQN's online network learn (the hidden layers keep
    their weights: no gradient reaches them); returns the layers frozen."""
    layers = _linear_layers(model.q_net)
    for layer in layers[:-1]:
        layer.requires_grad_(False)
    return len(layers) - 1


def export_policy(
    model: Any, observation_mode: str, meta: dict[str, Any] | None = None
) -> DQNPolicy:
    """The greedy policy of an SB3 DQN as a NumPy :class:`DQNPolicy`."""
    weights = [
        (layer.weight.detach().cpu().numpy(), layer.bias.detach().cpu().numpy())
        for layer in _linear_layers(model.q_net)
    ]
    return DQNPolicy(weights, observation_mode, meta)


def import_policy(model: Any, policy: DQNPolicy) -> None:
    """Load an :class:`DQNPolicy`'s weights into an SB3 DQN (online and target networks).

    Raises
    ------
    ConfigError
        If the architectures differ.
    """
    import torch

    for net in (model.q_net, model.q_net_target):
        layers = _linear_layers(net)
        if len(layers) != len(policy.layers):
            raise ConfigError(f"the DQN has {len(layers)} layers, the policy {len(policy.layers)}")
        with torch.no_grad():
            for layer, (w, b) in zip(layers, policy.layers, strict=True):
                if tuple(layer.weight.shape) != w.shape:
                    raise ConfigError(
                        f"layer shape {tuple(layer.weight.shape)} != policy's {w.shape}"
                    )
                layer.weight.copy_(torch.as_tensor(np.asarray(w, dtype=np.float32)))
                layer.bias.copy_(torch.as_tensor(np.asarray(b, dtype=np.float32)))
