"""000 §III-B: a goal-conditioned policy that drives a person's gaze engagement to a goal.

The pieces, each in its own module:

- :mod:`~regard.behavior.modulation.actions`: the 81 delta actions and their effect on the
  behaviour levels (000 §III-B-1).
- :mod:`~regard.behavior.modulation.goals`: goals low/medium/high, bands, eq. (2).
- :mod:`~regard.behavior.modulation.reward`: eq. (3)-(4), vectorised, and the HER goal vectors.
- :mod:`~regard.behavior.modulation.loop` and :mod:`~regard.behavior.modulation.env`: hold levels,
  collect gaze, score with DGEI 2.0; the Gymnasium environment.
- :mod:`~regard.behavior.modulation.policy`: the :class:`Policy` interface, policy files and
  :func:`load_policy`; the policies in ``random_policy``, ``heuristic``, ``qlearning``,
  ``dqn_policy`` and ``ensemble`` (a training run's snapshot ensemble); ``calm_policy`` (a calm
  decision rule around a Q-policy: the shipped default is the ensemble acting through it),
  ``calm_selection`` (the rule chosen per goal on selection people, after training).
- :mod:`~regard.behavior.modulation.sb3_dqn`, ``training``, ``personalize``: Stable-Baselines3 DQN
  (+HER) training, checkpoints, pause/resume, fine-tuning on one person (torch imported lazily);
  ``calm_learning``: a fine-tuned calm policy keeps its rule and acts through it while learning.

Participants come from the caller (``regard.sim`` or a live camera pipeline), never from here.
"""

from __future__ import annotations

from regard.behavior.modulation.actions import (
    KEEP,
    N_ACTIONS,
    action_label,
    action_to_delta,
    apply_action,
    delta_to_action,
)
from regard.behavior.modulation.env import GazeModulationEnv, build_observation, make_env
from regard.behavior.modulation.goals import Goal, GoalBands, parse_goal
from regard.behavior.modulation.loading import load_policy
from regard.behavior.modulation.policy import Policy
from regard.behavior.modulation.reward import gcrl_reward

__all__ = [
    "KEEP",
    "N_ACTIONS",
    "GazeModulationEnv",
    "Goal",
    "GoalBands",
    "Policy",
    "action_label",
    "action_to_delta",
    "apply_action",
    "build_observation",
    "delta_to_action",
    "gcrl_reward",
    "load_policy",
    "make_env",
    "parse_goal",
]
