"""Fine-tuning a calm policy: the tuned network keeps its rule, and acts through it while learning.

A policy that acts through a calm decision rule
(:class:`~regard.behavior.modulation.calm_policy.CalmPolicy`, the shipped default) is fine-tuned
on one person (:func:`~regard.behavior.modulation.personalize.personalize`,
:func:`regard.runtime.online.run_online`) as one network: the Q-policy inside the rule (an
ensemble as its members' weight average). Two things keep it calm:

- :func:`keep_rule`: the tuned network comes back wrapped in the rule it started from (the same
  :class:`~regard.behavior.modulation.calm_policy.CalmConfig` per goal), so its file holds the
  rule in its meta and loads as a ``CalmPolicy`` again;
- :func:`act_through_rule`: while learning, Stable-Baselines3's DQN acts epsilon-greedily on the
  network, which changes the levels on most steps (the restlessness the rule removes). With it,
  the steps on which the DQN exploits go through the same rule on the live network's Q-values,
  so the person sees during the fine-tuning the robot they get after it; the exploring steps
  (probability epsilon) stay SB3's uniform random actions, drawn from the same random stream.
  DQN learns off-policy, so the updates are SB3's own: only which transitions are collected
  changes.

SB3 has no hook for the action choice while collecting (``_sample_action`` acts at random until
the first update, then ``DQN.predict`` draws the exploration and otherwise asks the network), so
:func:`act_through_rule` replaces the model's ``_sample_action`` with one that explores as
``DQN.predict`` does and otherwise takes the rule's action, from the first step on (fine-tuning
starts from a trained policy: no random warm-up in front of the person).
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
import numpy.typing as npt

from regard.behavior.modulation.calm_policy import CalmPolicy
from regard.behavior.modulation.dqn_policy import DQNPolicy
from regard.behavior.modulation.policy import Observation, Policy

__all__ = ["LiveQ", "act_through_rule", "keep_rule"]


def keep_rule(start: Policy, tuned: DQNPolicy) -> DQNPolicy | CalmPolicy:
    """``tuned`` acting through the rule of ``start`` when ``start`` is a :class:`CalmPolicy`
    (its rule for every goal), else ``tuned`` itself."""
    if isinstance(start, CalmPolicy):
        return CalmPolicy(
            tuned, start.config, per_goal={goal: rule for goal, rule in start.per_goal.items()}
        )
    return tuned


class LiveQ:
    """The Q-network of a Stable-Baselines3 DQN as it is now, as a Q-policy (one observation in,
    81 Q-values out); the rule reads it while the network learns."""

    kind: ClassVar[str] = "live-dqn"

    def __init__(self, model: Any, observation_mode: str) -> None:
        self.model = model
        self.observation_mode = observation_mode
        self.meta: dict[str, Any] = {}

    def q_values(self, observation: Observation) -> npt.NDArray[np.float64]:
        """Q(s, g, a) of the model's online network for one (unbatched) observation."""
        import torch

        tensor, _ = self.model.policy.obs_to_tensor(
            {key: np.asarray(value) for key, value in observation.items()}
        )
        with torch.no_grad():
            q = self.model.q_net(tensor)
        return np.asarray(q.cpu().numpy()[0], dtype=np.float64)

    def act(self, observation: Observation) -> int:
        """The greedy action."""
        return int(np.argmax(self.q_values(observation)))

    def reset(self) -> None:
        """Nothing to forget."""

    def save(self, path: Any) -> Any:
        """A live network is exported (``sb3_dqn.export_policy``), not saved."""
        raise TypeError("a live network is exported with sb3_dqn.export_policy, not saved")


def act_through_rule(model: Any, start: CalmPolicy, observation_mode: str) -> Any:
    """Make the SB3 DQN ``model`` act through ``start``'s rule on its live network while it
    learns (module docstring); returns the SB3 callback to pass to ``model.learn`` (it starts
    the rule afresh at every episode's end). The rule starts afresh now too.

    Parameters
    ----------
    model
        A Stable-Baselines3 ``DQN`` on one environment.
    start
        The calm policy fine-tuning started from; its rules are used, not its network.
    observation_mode
        The environment's observation mode.
    """
    from stable_baselines3.common.callbacks import BaseCallback

    behaviour = CalmPolicy(
        LiveQ(model, observation_mode),
        start.config,
        per_goal={goal: rule for goal, rule in start.per_goal.items()},
    )
    behaviour.reset()

    def sample_action(
        learning_starts: int, action_noise: Any = None, n_envs: int = 1
    ) -> tuple[npt.NDArray[np.int64], npt.NDArray[np.int64]]:
        # SB3's epsilon-greedy choice (DQN.predict) with the rule's action when exploiting,
        # from the first step: the warm-up before the first update (SB3 acts at random there)
        # acts so too, since fine-tuning starts from a trained policy. The rule sees every
        # step, exploring ones included, so it knows when the levels last changed.
        last = {key: np.asarray(value)[0] for key, value in model._last_obs.items()}
        action = behaviour.act(last)
        # SB3's own exploration draw, from the global generator SB3 seeds
        if np.random.rand() < model.exploration_rate:  # noqa: NPY002
            action = int(model.action_space.sample())
        chosen = np.array([action] * n_envs, dtype=np.int64)
        return chosen, chosen

    model._sample_action = sample_action

    class _NewEpisode(BaseCallback):
        def _on_step(self) -> bool:
            if bool(np.any(self.locals.get("dones", ()))):
                behaviour.reset()
            return True

    return _NewEpisode()
