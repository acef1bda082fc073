"""Configuration of the dialogue manager (002 §3.3, §4.4), loadable from a ``[dialogue]`` table."""

from __future__ import annotations

import math
from dataclasses import dataclass

from regard.errors import ConfigError

__all__ = ["DialogueConfig"]


@dataclass(frozen=True, slots=True)
class DialogueConfig:
    """When and how loud the robot speaks.

    The point of engagement and eye-contact anxiety themselves come from the comfort stage
    (:class:`regard.engagement.comfort.ComfortConfig`: E = -0.231, about 3.0 s, and E = -0.83,
    about 7.5 s, in 002 §3.3.1; 002 §4.3's demonstration greets at -0.2); this configures what the
    dialogue does with them. Load with
    ``regard.config.load_toml_section(DialogueConfig, path, "dialogue")``.
    """

    domain: str = "shop"
    """The dialogue domain: a bundled name (``"shop"``, 002 §4.4's store) or the path of a domain
    TOML file (:func:`regard.dialogue.domain.load_domain`); used when the manager is given none."""
    min_gap_s: float = 1.0
    """Least silence between two robot utterances, s, counted from the estimated end of the
    first (see ``words_per_s``); >= 0. 002 gives none; 1 s is the long end of the gaps between
    turns in conversation (about 0.2-1 s), so the person has room to take the turn."""
    words_per_s: float = 2.5
    """Speaking rate used to estimate how long an utterance lasts, words/s; > 0. 2.5 words/s
    (150 words/min) is a typical text-to-speech rate."""
    wrap_up_index: float = -0.83
    """Comfort index E at or below which the robot wraps up the topic; in (-1, 0). The default is
    002 §3.3.1's anxiety level (-0.83, "the topic must be closed"); a higher value (say -0.7)
    wraps up a little before anxiety so the closing words end before it. The comfort stage's
    EYE_CONTACT_ANXIETY event wraps up too, whichever comes first."""
    goodbye_after_s: float = 1.5
    """The goodbye waits this long after the disengagement and is dropped if the person
    re-engages meanwhile (the conversation then goes on without a word), s; >= 0 (0: at the
    disengagement, as 002 §3.3.1 has it). The engagement HMM's disengagements dip for one to a few
    frames when a customer glances down (0.07-0.4 s in the simulated shop of 002 §4.1), and a
    goodbye and a welcome back for each would be absurd."""
    rejoin_hold_s: float = 5.0
    """After a goodbye the conversation stays open this long for a re-engagement (welcome back)
    before the robot may address someone else, s; >= 0. The comfort stage's default
    ``reengage_within_s`` (5 s, c2 of 002)."""
    request_hold_s: float = 8.0
    """A request the robot could not answer yet (asked before the point of engagement, or while
    the robot was with someone else) is answered if the person becomes the interlocutor within
    this long, s; >= 0. 002 gives none."""
    forget_after_s: float = 30.0
    """A person absent from the inputs for longer than this is forgotten (greeted-before and
    backed-off flags), s; >= 0."""
    negative_feedback: float = -0.15
    """Naturalness index N* (002 §3.3.2) at or below which a person's turn is negative feedback:
    the robot apologises and backs off (softer, no follow-ups); in [-1, 0). -0.15: "this is
    useless" with a neutral face scores about -0.18, a neutral "where is the milk" -0.03."""
    positive_feedback: float = 0.2
    """N* at or above which a turn is positive feedback: the robot goes on (offers more after an
    answer that allows it); in (0, 1]. 0.2: "that helps, thanks" scores about 0.29, a plain
    "thank you" with a neutral face 0.10."""
    volume: float = 0.7
    """Base voice volume in [0, 1] (``Robot.say``'s scale)."""
    gentle_volume_factor: float = 0.8
    """Volume factor for a person whose intention is Appealing or Empathy (002 Table 3:
    negative sentiment, "potentially needs help"): speak more softly; in (0, 1]."""
    backoff_volume_factor: float = 0.75
    """Volume factor after negative feedback, for the rest of the conversation; in (0, 1]."""
    volume_per_m: float = 0.1
    """Volume added per metre beyond ``reference_distance_m`` (subtracted when closer); >= 0."""
    reference_distance_m: float = 1.2
    """Distance at which the base volume applies, m; > 0. 1.2 m is the outer edge of Hall's
    personal distance, where a shop conversation usually takes place."""
    min_volume: float = 0.2
    """Volume floor, in [0, max_volume]."""
    max_volume: float = 1.0
    """Volume ceiling, in [min_volume, 1]."""
    day_start_s: float = 36_000.0
    """Time of day at session time 0, s after midnight, for the ``{time}`` of answers; in
    [0, 86400). A stage never reads the wall clock (so a session replays exactly); a live
    session passes the wall time it started at. Default 10:00."""
    history: int = 1000
    """How many utterances and state transitions the manager keeps for inspection; >= 1."""

    def __post_init__(self) -> None:
        def check(name: str, ok: bool, allowed: str) -> None:
            value = getattr(self, name)
            if not ok or (isinstance(value, float) and math.isnan(value)):
                raise ConfigError(f"DialogueConfig.{name}={value!r} is outside {allowed}")

        if not isinstance(self.domain, str) or not self.domain.strip():
            raise ConfigError(
                f"DialogueConfig.domain={self.domain!r} must name a bundled domain or a file"
            )
        check("min_gap_s", self.min_gap_s >= 0.0, "[0, inf) s")
        check("words_per_s", self.words_per_s > 0.0, "(0, inf) words/s")
        check("wrap_up_index", -1.0 < self.wrap_up_index < 0.0, "(-1, 0)")
        check("goodbye_after_s", self.goodbye_after_s >= 0.0, "[0, inf) s")
        check("rejoin_hold_s", self.rejoin_hold_s >= 0.0, "[0, inf) s")
        check("request_hold_s", self.request_hold_s >= 0.0, "[0, inf) s")
        check("forget_after_s", self.forget_after_s >= 0.0, "[0, inf) s")
        check("negative_feedback", -1.0 <= self.negative_feedback < 0.0, "[-1, 0)")
        check("positive_feedback", 0.0 < self.positive_feedback <= 1.0, "(0, 1]")
        check("volume", 0.0 <= self.volume <= 1.0, "[0, 1]")
        check("gentle_volume_factor", 0.0 < self.gentle_volume_factor <= 1.0, "(0, 1]")
        check("backoff_volume_factor", 0.0 < self.backoff_volume_factor <= 1.0, "(0, 1]")
        check("volume_per_m", self.volume_per_m >= 0.0, "[0, inf)")
        check("reference_distance_m", self.reference_distance_m > 0.0, "(0, inf) m")
        check("max_volume", 0.0 <= self.max_volume <= 1.0, "[0, 1]")
        check("min_volume", 0.0 <= self.min_volume <= self.max_volume, "[0, max_volume]")
        check("day_start_s", 0.0 <= self.day_start_s < 86_400.0, "[0, 86400) s")
        check("history", self.history >= 1, "[1, inf)")
