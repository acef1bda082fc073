"""The base of a participant that wraps another (the live recording, the console's progress).

Every attribute the wrapper does not define is read from the wrapped participant, so a protocol
sees the inner one's ``last_step``, ``steps`` or ``resync``. The two attributes a caller *sets*
(``on_frame``, a camera participant's per-frame hook, and ``recorded``) are passed through to
it as well, so a stack of wrappers behaves as the participant at its bottom. Each wrapper
overrides only what it changes (``respond``, ``step_valid``...).
"""

from __future__ import annotations

from typing import Any

__all__ = ["ParticipantWrapper"]


class ParticipantWrapper:
    """A participant that passes ``reset``, ``respond`` and every attribute to ``inner``.

    Parameters
    ----------
    inner
        The participant wrapped (a :class:`regard.types.Participant`, often a camera one).
    """

    def __init__(self, inner: Any) -> None:
        self.inner = inner

    def __getattr__(self, name: str) -> Any:
        if name == "inner":  # not set yet (a copy being made): never recurse
            raise AttributeError(name)
        return getattr(self.inner, name)

    def reset(self, rng: Any) -> None:
        self.inner.reset(rng)

    def respond(self, behavior: Any, t: float, dt: float) -> Any:
        return self.inner.respond(behavior, t, dt)

    @property
    def step_valid(self) -> bool:
        """Whether the last step can be scored (the inner participant's; True without one)."""
        return bool(getattr(self.inner, "step_valid", True))

    @property
    def on_frame(self) -> Any:
        """The inner participant's per-frame hook (a live view, a latency probe)."""
        return getattr(self.inner, "on_frame", None)

    @on_frame.setter
    def on_frame(self, hook: Any) -> None:
        self.inner.on_frame = hook

    @property
    def recorded(self) -> Any:
        """The inner participant's recorded gaze, if it keeps one."""
        return getattr(self.inner, "recorded", None)

    @recorded.setter
    def recorded(self, value: Any) -> None:
        if hasattr(self.inner, "recorded"):
            self.inner.recorded = value
