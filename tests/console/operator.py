"""A session stage that does what an operator would, at given session times."""

from __future__ import annotations

from collections.abc import Callable


class Operator:
    """A stage that acts at given session times (deterministic: the session's own clock)."""

    name = "operator"
    period_s = 0.5

    def __init__(self, actions: dict[float, Callable[[float], None]]) -> None:
        self.actions = actions

    def reset(self) -> None:
        pass

    def step(self, t: float) -> None:
        action = self.actions.get(round(t, 3))
        if action is not None:
            action(t)
