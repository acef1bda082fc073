"""What the robot's lines say: a prompt or an answer put into words from the domain (002 §4.4).

:class:`Wording` draws a variant of each prompt and response from the seeded generator (never
the same variant of one key twice in a row), fills in the place, the time of day and the
catalogue entry an answer names, and adds the apology or the follow-up the feedback asks for.
The turn taking (whom, when, how loud) is :class:`regard.dialogue.manager.DialogueManager`'s.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping

import numpy as np

from regard.dialogue.domain import FALLBACK, CatalogueEntry, Domain
from regard.dialogue.intents import IntentMatch

__all__ = ["Wording"]

logger = logging.getLogger(__name__)


class Wording:
    """Puts prompts and answers into words.

    Parameters
    ----------
    domain
        Prompts, intents and catalogues.
    rng
        Draws the variants.
    day_start_s
        Time of day at session time 0 (s after midnight), for ``{time}``.
    """

    def __init__(self, domain: Domain, rng: np.random.Generator, day_start_s: float) -> None:
        self.domain = domain
        self.rng = rng
        self.day_start_s = float(day_start_s)
        self._last_variant: dict[str, int] = {}

    def reset(self) -> None:
        """Forget which variant each key said last."""
        self._last_variant.clear()

    def words(
        self,
        kind: str,
        match: IntentMatch | None,
        t: float,
        *,
        apology: bool = False,
        go_on: bool = False,
    ) -> tuple[str, str]:
        """``(text, intent)`` of the prompt ``kind``, or of the answer to ``match`` when given,
        said at session time ``t`` (s), with an apology before or a follow-up after."""
        fields = {"place": self.domain.place, "time": self.time_of_day(t)}
        if match is None:
            return self.prompt(kind, fields), kind
        if match.response is not None:
            text = match.response
        else:
            intent = self.domain.intents.get(match.intent) or self.domain.intents[FALLBACK]
            entry = self._entry(intent.slot, match.slots)
            if entry is not None:
                fields.update(entry.template_fields())
                text = self._variant(intent.name, intent.responses).format(**fields)
            elif intent.slot is not None:
                key = f"{intent.name}.missing_slot"
                text = self._variant(key, intent.missing_slot).format(**fields)
            else:
                text = self._variant(intent.name, intent.responses).format(**fields)
        if apology:
            text = f"{self.prompt('apology', fields)} {text}"
        if go_on:
            text = f"{text} {self.prompt('go_on', fields)}"
        return text, match.intent

    def prompt(self, key: str, fields: Mapping[str, str]) -> str:
        """A variant of the prompt ``key`` with ``fields`` filled in."""
        return self._variant(key, self.domain.prompts[key]).format(**fields)

    def time_of_day(self, t: float) -> str:
        """``HH:MM`` at session time ``t`` (s)."""
        seconds = int(self.day_start_s + t) % 86_400
        return f"{seconds // 3600:02d}:{seconds % 3600 // 60:02d}"

    def _variant(self, key: str, variants: tuple[str, ...]) -> str:
        n = len(variants)
        index = int(self.rng.integers(n))
        last = self._last_variant.get(key)
        if n > 1 and index == last:
            index = (index + 1 + int(self.rng.integers(n - 1))) % n
        self._last_variant[key] = index
        return variants[index]

    def _entry(self, slot: str | None, slots: Mapping[str, str]) -> CatalogueEntry | None:
        """The catalogue entry a match names for ``slot``; ``None`` if it names none (or one the
        catalogue lacks, as a plugged-in matcher might)."""
        if slot is None or slot not in slots:
            return None
        try:
            return self.domain.entry(slot, slots[slot])
        except KeyError:
            logger.warning("no %s entry %r in %s", slot, slots[slot], self.domain.source)
            return None
