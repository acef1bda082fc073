"""002's HRI model: engagement-timed turn taking, offline intents, speech in and out.

- :mod:`regard.dialogue.domain`: intents, prompts and catalogues from TOML (bundled: ``shop``).
- :mod:`regard.dialogue.intents`: the offline intent matcher and its replaceable protocol.
- :mod:`regard.dialogue.manager`: the turn-taking state machine, :class:`DialogueManager`.
- :mod:`regard.dialogue.wording`: the lines put into words (variants, places, catalogue entries).
- :mod:`regard.dialogue.inputs`: :class:`DialogueInputs`, built from the engagement stage.
- :mod:`regard.dialogue.speech`: speech in (typed, scripted, WAV or microphone through a VAD and
  Vosk) and out (espeak-ng, silent, the robot's own voice), speaker attribution.
- :mod:`regard.dialogue.guiding`: leading a person to what they asked for.
- :mod:`regard.dialogue.chat`: a camera-less conversation (``regard chat``).
- :mod:`regard.dialogue.heldout`: intent accuracy on held-out paraphrases.
"""

from regard.dialogue.config import DialogueConfig
from regard.dialogue.domain import CatalogueEntry, Domain, Intent, load_domain
from regard.dialogue.inputs import DialogueInputs, inputs_from_engagement
from regard.dialogue.intents import IntentMatch, IntentMatcher, MatcherConfig, PatternMatcher
from regard.dialogue.manager import (
    TRANSITIONS,
    DialogueManager,
    DialogueState,
    Transition,
    Utterance,
)

__all__ = [
    "TRANSITIONS",
    "CatalogueEntry",
    "DialogueConfig",
    "DialogueInputs",
    "DialogueManager",
    "DialogueState",
    "Domain",
    "Intent",
    "IntentMatch",
    "IntentMatcher",
    "MatcherConfig",
    "PatternMatcher",
    "Transition",
    "Utterance",
    "inputs_from_engagement",
    "load_domain",
]
