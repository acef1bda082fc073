"""Personality profiles: the weights of the curiosity score, as a character designer sets them.

001 §IV-A: "The weights of the function are customizable and can be tuned to be sensitive to
some features and not others. This design enables character creators to shape the interactive
personality of the character through modification of weights." 001 §V-B names two characters:
"a nervous character that responds to the slightest sound or movement, whereas a character
falling asleep may respond only to the most arousing stimuli."

A profile is a TOML file (top-level keys = the fields of :class:`PersonalityProfile`). regard
ships ``default``, ``nervous`` and ``drowsy`` under ``regard/data/personalities/``;
:func:`load_profile` takes one of those names or a path to a user's own file.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

from regard.config import from_mapping, load_toml
from regard.errors import ConfigError

__all__ = ["PersonalityProfile", "available_profiles", "load_profile"]

_PACKAGE = "regard"
_FOLDER = "personalities"


@dataclass(frozen=True)
class PersonalityProfile:
    """The weights of 001 §IV-A eq. (1) and the rates of eq. (2) for one character.

    The paper publishes the form of both equations but none of their values. The defaults are
    regard's ``default`` character, calibrated so that with the selection machine's default
    levels (glance 0.1, engage 0.3) a still person triggers Engage from about 1.1 m (near the outer
    edge of personal space), a person walking past at 3 m or waving from 3 m earns a glance,
    and anybody beyond 5 m is ignored.
    """

    name: str = "default"
    """The profile's name, as printed by the CLI."""

    description: str = ""
    """What the character is like, in a sentence."""

    w_distance: float = 1.0
    """:math:`w_{distance}`: weight of the proximity factor (it also scales the whole score)."""

    w_raised_hand: float = 0.3
    """:math:`w_{raised\\_hand}`: weight of each raised hand."""

    w_hand: float = 0.25
    """:math:`w_{hand}`: weight of each hand's normalised speed."""

    w_nose: float = 0.2
    """:math:`w_{nose}`: weight of the nose's normalised speed (the person moving)."""

    distance_decay_per_m: float = 0.5
    """:math:`a` in :math:`f(d) = e^{-a d}`, 1/m: larger = notices only people close by."""

    m_hab_per_s: float = -0.15
    """:math:`m_{hab}` of eq. (2), 1/s, <= 0: how fast a looked-at person becomes boring
    (a default glance of 2 s takes 30 % off that person's score)."""

    m_rest_per_s: float = 0.05
    """:math:`m_{rest}` of eq. (2), 1/s, >= 0: how fast an ignored person's score recovers
    (fully in 20 s from zero)."""

    extra_weights: dict[str, float] = field(default_factory=dict)
    """Weights of additional feature terms (001 §IV-A: "other salient environmental features
    [...] clothing colors, auditory cues, facial emotions"), by term name; the shipped terms are
    ``wave``, ``speech``, ``emotion`` and ``action`` (:mod:`regard.attention.curiosity`)."""

    def __post_init__(self) -> None:
        for name in ("w_distance", "w_raised_hand", "w_hand", "w_nose"):
            value = getattr(self, name)
            if not 0.0 <= value < math.inf:
                raise ConfigError(
                    f"PersonalityProfile.{name}={value!r} is outside its range [0, inf)"
                )
        if not 0.0 <= self.distance_decay_per_m < math.inf:
            raise ConfigError(
                f"PersonalityProfile.distance_decay_per_m={self.distance_decay_per_m!r} "
                "is outside its range [0, inf)"
            )
        if not -math.inf < self.m_hab_per_s <= 0.0:
            raise ConfigError(
                f"PersonalityProfile.m_hab_per_s={self.m_hab_per_s!r} is outside its range "
                "(-inf, 0] (001 eq. (2): a negative habituation rate)"
            )
        if not 0.0 <= self.m_rest_per_s < math.inf:
            raise ConfigError(
                f"PersonalityProfile.m_rest_per_s={self.m_rest_per_s!r} is outside its range "
                "[0, inf) (001 eq. (2): a positive restoration rate)"
            )
        for term, weight in self.extra_weights.items():
            if not 0.0 <= weight < math.inf:
                raise ConfigError(
                    f"PersonalityProfile.extra_weights[{term!r}]={weight!r} is outside its "
                    "range [0, inf)"
                )


def available_profiles() -> tuple[str, ...]:
    """Names of the shipped profiles."""
    folder = resources.files(_PACKAGE).joinpath("data").joinpath(_FOLDER)
    return tuple(
        sorted(p.name.removesuffix(".toml") for p in folder.iterdir() if p.name.endswith(".toml"))
    )


def load_profile(name_or_path: str | Path = "default") -> PersonalityProfile:
    """A shipped profile by name (``"default"``, ``"nervous"``, ``"drowsy"``) or a TOML file.

    Raises
    ------
    ConfigError
        The name is neither a shipped profile nor an existing file, or the file is invalid.
    """
    text = str(name_or_path)
    path = Path(text)
    if not (text.endswith(".toml") or path.exists()):
        if text not in available_profiles():
            raise ConfigError(
                f"unknown personality profile {text!r}; shipped: "
                f"{', '.join(available_profiles())}, or give the path of a .toml file"
            )
        folder = resources.files(_PACKAGE).joinpath("data").joinpath(_FOLDER)
        resource = folder.joinpath(f"{text}.toml")
        with resources.as_file(resource) as shipped:
            return from_mapping(PersonalityProfile, load_toml(shipped), source=str(shipped))
    return from_mapping(PersonalityProfile, load_toml(path), source=str(path))
