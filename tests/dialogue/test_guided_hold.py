"""The conversation while the robot guides its interlocutor (DialogueManager.hold, robot_said)."""

from __future__ import annotations

import numpy as np

from regard.dialogue import DialogueConfig, DialogueManager, DialogueState

from .scripts import World

FAST = DialogueConfig(words_per_s=1e6, min_gap_s=0.0)


def _greeted(config: DialogueConfig = FAST) -> World:
    """Greeted at 3.0 s (002's point of engagement), conversing at 4 s."""
    w = World(DialogueManager(config, rng=np.random.default_rng(0)))
    w.run(4.0, {"a": True})
    assert [u.intent for u in w.said] == ["greeting"]
    return w


def test_out_of_view_while_guided_is_not_a_goodbye() -> None:
    """Without the hold, out of view parts at once and says goodbye 1.5 s later; guided, the
    conversation stays open for the 10 s they are out of the camera's view."""
    w = _greeted()
    w.run(4.0, {})
    assert w.manager.state is DialogueState.PARTED and w.said[-1].intent == "goodbye"
    guided = _greeted()
    guided.manager.hold("a", guided.t)
    guided.run(10.0, {})
    assert guided.manager.state is DialogueState.CONVERSING
    assert [u.intent for u in guided.said] == ["greeting"]


def test_disengaged_at_the_end_of_the_trip_parts_then() -> None:
    w = _greeted()
    w.manager.hold("a", w.t)
    w.run(5.0, {"a": False})  # glancing away all the walk: no disengagement acted on
    assert w.manager.state is DialogueState.CONVERSING
    end = w.t
    w.manager.hold(None, end)
    assert w.manager.state is DialogueState.PARTED
    assert w.manager.transitions[-1].reason == "disengaged while guided"
    w.run(2.0, {"a": False})
    assert w.said[-1].intent == "goodbye" and w.said[-1].t >= end + 1.5


def test_engaged_at_the_end_of_the_trip_goes_on() -> None:
    w = _greeted()
    w.manager.hold("a", w.t)
    w.run(2.0, {"a": True})
    w.manager.hold(None, w.t)
    assert w.manager.state is DialogueState.CONVERSING


def test_no_wrap_up_while_guided() -> None:
    """Engaged from 0 s, anxiety (E = -0.83) comes at 7.64 s: unguided the topic is wrapped up,
    guided it is not."""
    w = _greeted()
    w.run(6.0, {"a": True})
    assert "wrap_up" in [u.intent for u in w.said]
    w = _greeted()
    w.manager.hold("a", w.t)
    w.run(6.0, {"a": True})
    assert "wrap_up" not in [u.intent for u in w.said]
    assert w.manager.state is DialogueState.CONVERSING


def test_the_guide_s_line_delays_the_next_one() -> None:
    """Guided from 4 s (no wrap-up at anxiety), a request heard at 10 s is answered at once;
    after a guide's line of 5 words said at 10 s (2.5 words/s, then the 0.6 s gap) it waits
    until 10 + 2 + 0.6 = 12.6 s."""
    config = DialogueConfig(words_per_s=2.5, min_gap_s=0.6)

    def answered(guide_line: str | None) -> float:
        w = World(DialogueManager(config, rng=np.random.default_rng(0)))
        w.run(4.0, {"a": True})
        w.manager.hold("a", w.t)
        w.run(6.0, {"a": True})
        if guide_line is not None:
            w.manager.robot_said(guide_line, 10.0)
        out = w.run(4.0, {"a": True}, say={"a": "where is the milk?"})
        return next(u.t for u in out if u.intent == "product_location")

    assert answered(None) == 10.0
    assert 12.6 - 1e-9 <= answered("Follow me, this way please.") < 12.6 + 1 / 15
