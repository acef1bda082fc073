"""Personalisation: fine-tune a population policy online on one new person (000's point).

000 §III-B-3 trained its policy online "over 7.5 hours with human participants". Here the
policy is first trained on a simulated population; :func:`personalize` then continues training
on one new participant only, with a small constant exploration rate (each exploratory step is
still a -1/0/+1 delta per dimension), and measures after how many steps, and simulated minutes,
the policy reaches the target time-in-band on that person.

A snapshot ensemble (the shipped default) is fine-tuned as one network, the members' weight
average (:meth:`~regard.behavior.modulation.ensemble.QEnsemblePolicy.averaged`): fine-tuning
every member online would multiply the updates of each real step by the ensemble's size. Its
starting score on the person is measured, like any policy's, and so is the ensemble's own.

A policy acting through a calm decision rule (:class:`CalmPolicy`, the shipped default) keeps
its rule (:mod:`~regard.behavior.modulation.calm_learning`): the network inside is fine-tuned,
every evaluation scores it through the rule, the result is the tuned network in the same rule,
and (``calm_while_learning``) the robot acts through the rule while it learns too.
"""

from __future__ import annotations

import copy
import dataclasses
import logging
from dataclasses import dataclass

import numpy as np

from regard.behavior.modulation.calm_learning import act_through_rule, keep_rule
from regard.behavior.modulation.calm_policy import CalmPolicy
from regard.behavior.modulation.dqn_policy import DQNPolicy
from regard.behavior.modulation.ensemble import QEnsemblePolicy
from regard.behavior.modulation.goals import Goal
from regard.behavior.modulation.policy import Policy
from regard.behavior.modulation.sb3_dqn import (
    build_dqn,
    export_policy,
    freeze_hidden_layers,
    import_policy,
)
from regard.behavior.modulation.training import TrainConfig, evaluate_time_in_band
from regard.errors import ConfigError
from regard.types import Participant

__all__ = ["PAPER_ONLINE_MINUTES", "PersonalizationResult", "fine_tunable", "personalize"]

logger = logging.getLogger(__name__)

PAPER_ONLINE_MINUTES = 7.5 * 60.0
"""000 §III-B-3: 7.5 hours of online training with people."""


@dataclass(frozen=True)
class PersonalizationResult:
    """The outcome of :func:`personalize`."""

    target: float
    """Mean time-in-band over the three goals that counts as reached, 0-1."""
    steps_to_target: int | None
    """Fine-tuning steps until the target was reached (0: already at start), ``None``: never."""
    minutes_to_target: float | None
    """The same in simulated minutes (steps x step_s / 60)."""
    initial: dict[Goal, float]
    """Time-in-band per goal of the population policy on this person."""
    final: dict[Goal, float]
    """Time-in-band per goal after fine-tuning."""
    curve: list[tuple[int, float]]
    """(step, mean time-in-band) at every evaluation."""
    policy: DQNPolicy | CalmPolicy
    """The fine-tuned policy (in the calm rule it started from, if any)."""
    given: dict[Goal, float] | None = None
    """Time-in-band per goal of the policy as given, on the same episodes, where fine-tuning
    starts from another network (an ensemble's weight average); ``None`` otherwise."""

    @property
    def paper_ratio(self) -> float | None:
        """Simulated minutes to target / 000's 450 minutes of online training."""
        if self.minutes_to_target is None:
            return None
        return self.minutes_to_target / PAPER_ONLINE_MINUTES


def fine_tunable(policy: Policy) -> DQNPolicy:
    """The network to fine-tune for ``policy``: the Q-policy inside a calm rule, an ensemble as
    its members' weight average (:meth:`QEnsemblePolicy.averaged`).

    Raises
    ------
    ConfigError
        If ``policy`` holds no DQN (the rules, a tabular policy).
    """
    network = policy.inner if isinstance(policy, CalmPolicy) else policy
    if isinstance(network, QEnsemblePolicy):
        network = network.averaged()
    if not isinstance(network, DQNPolicy):
        raise ConfigError(f"only a DQN policy can be fine-tuned, not {type(network).__name__}")
    return network


def personalize(
    policy: DQNPolicy | QEnsemblePolicy | CalmPolicy,
    participant: Participant,
    config: TrainConfig,
    *,
    target: float = 0.8,
    max_steps: int = 3_000,
    eval_every: int = 300,
    eval_sessions: int = 3,
    epsilon: float = 0.05,
    seed: int = 0,
    learning_rate: float | None = None,
    eval_participant: Participant | None = None,
    calm_while_learning: bool = True,
    last_layer_only: bool = False,
) -> PersonalizationResult:
    """Fine-tune ``policy`` online on ``participant`` until it reaches ``target``.

    Parameters
    ----------
    policy
        The population policy (for example ``load_policy("default")``); an ensemble starts
        from its weight average.
    participant
        The new person; training and evaluation sessions are all theirs.
    config
        The training configuration (hyperparameters, episode length, observation mode); its
        exploration schedule is replaced by a constant ``epsilon``.
    target
        Mean time-in-band over the goals to reach, 0-1.
    max_steps
        Fine-tuning budget, steps.
    eval_every
        Steps between evaluations.
    eval_sessions
        Evaluation episodes per goal. Every evaluation plays the same episodes (common random
        numbers), so the curve shows what fine-tuning changed, not which episodes were drawn:
        on one person a 6-episode score swings by up to 0.05 between episode draws alone.
    epsilon
        Constant exploration rate while fine-tuning, 0-1.
    seed
        Seeds the model, the sessions and the evaluations.
    learning_rate
        Adam step size while fine-tuning; default a fifth of the config's, so that the first
        few hundred transitions of one person do not wash out what the population taught.
    eval_participant
        The same person for the evaluation sessions, as a separate object (a participant's
        session time only runs forwards, and training and evaluation interleave); default a
        deep copy of ``participant``.
    calm_while_learning
        For a policy in a calm rule: act through the rule while fine-tuning
        (:func:`~regard.behavior.modulation.calm_learning.act_through_rule`); false acts as
        SB3's DQN does (epsilon-greedy on the network, at random before the first update).
    last_layer_only
        Fine-tune the output layer alone (the hidden layers keep the population's features).
    """
    if not 0.0 < target <= 1.0:
        raise ConfigError(f"personalize target={target} is outside (0, 1]")
    if max_steps < 1 or eval_every < 1 or eval_sessions < 1:
        raise ConfigError(
            f"personalize needs max_steps, eval_every and eval_sessions >= 1, got "
            f"{max_steps}, {eval_every}, {eval_sessions}"
        )
    evaluated = eval_participant
    if evaluated is None:
        try:
            evaluated = copy.deepcopy(participant)
        except TypeError as exc:
            raise ConfigError(
                "personalize could not copy the participant for evaluation; pass "
                "eval_participant (the same person as a separate object)"
            ) from exc
    start: Policy = policy
    policy = fine_tunable(policy)
    if policy.observation_mode != config.observation:
        config = dataclasses.replace(config, observation=policy.observation_mode)
    dqn_config = dataclasses.replace(
        config.dqn,
        exploration_initial_eps=epsilon,
        exploration_final_eps=epsilon,
        learning_rate=config.dqn.learning_rate / 5.0 if learning_rate is None else learning_rate,
        learning_rate_final=None,
        learning_starts=min(config.dqn.learning_starts, max(config.episode_steps * 5, 1)),
        net_arch=tuple(w.shape[0] for w, _ in policy.layers[:-1]),
    )
    env = config.make_env(participant)
    env.reset(seed=seed)
    model = build_dqn(env, dqn_config, seed=seed, skip_invalid=True)
    import_policy(model, policy)
    if last_layer_only:
        freeze_hidden_layers(model)
    callback = None
    if calm_while_learning and isinstance(start, CalmPolicy):
        callback = act_through_rule(model, start, config.observation)

    def score(current: Policy) -> dict[Goal, float]:
        return evaluate_time_in_band(
            current, evaluated, config, sessions=eval_sessions, seed=seed + 7_919
        )

    inner = start.inner if isinstance(start, CalmPolicy) else start
    given = score(start) if isinstance(inner, QEnsemblePolicy) else None
    current: DQNPolicy | CalmPolicy = keep_rule(start, policy)
    initial = score(current)
    curve = [(0, float(np.mean(list(initial.values()))))]
    final, reached = initial, None
    if curve[0][1] >= target:
        reached = 0
    steps = 0
    while reached is None and steps < max_steps:
        chunk = min(eval_every, max_steps - steps)
        model.learn(total_timesteps=chunk, reset_num_timesteps=False, callback=callback)
        steps += chunk
        tuned = export_policy(model, config.observation, {"personalized_steps": steps})
        current = keep_rule(start, tuned)
        final = score(current)
        curve.append((steps, float(np.mean(list(final.values())))))
        logger.info("personalisation step %d: mean time in band %.2f", steps, curve[-1][1])
        if curve[-1][1] >= target:
            reached = steps
    minutes = None if reached is None else reached * config.step_s / 60.0
    return PersonalizationResult(target, reached, minutes, initial, final, curve, current, given)
