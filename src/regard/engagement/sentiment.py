"""Sentiment from the face and from speech: 002 §3.2.1-§3.2.2, Table 4 and eq. (10).

- A facial-expression class (the seven FER-2013 classes, :class:`regard.types.Emotion`) maps to
  an emotion score ``s_e`` and a sentiment index by 002 Table 4.
- An utterance maps to a sentiment ``score`` in [-1, 1] and a ``magnitude`` >= 0, and eq. (10)
  turns them into positive / neutral / negative. 002 uses Google Cloud NLP; regard uses VADER
  (vaderSentiment, which runs offline): the score is VADER's compound score, and the magnitude is
  the summed absolute valence of the sentiment-bearing words, each divided by VADER's valence
  range of 4, which is how Google defines magnitude ("each expression of emotion within the text
  contributes to the text's magnitude", unbounded above). Silence counts as neutral (002 §3.2.3).
"""

from __future__ import annotations

import enum
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

from regard.errors import ConfigError
from regard.types import Emotion

__all__ = [
    "EMOTION_SCORES",
    "EMOTION_SENTIMENT",
    "SILENCE",
    "Sentiment",
    "SpeechAnalyzer",
    "SpeechConfig",
    "SpeechScore",
    "emotion_score",
    "emotion_sentiment",
    "speech_sentiment",
]


class Sentiment(enum.Enum):
    """The three sentiment indices of 002 Table 2, valued -1, 0, +1 as eq. (10) writes them."""

    NEGATIVE = -1
    NEUTRAL = 0
    POSITIVE = 1

    @property
    def index(self) -> int:
        """0, 1, 2 for negative, neutral, positive (the symbol order of the intention HMM)."""
        return self.value + 1


EMOTION_SCORES: Mapping[Emotion, float] = MappingProxyType(
    {
        Emotion.HAPPY: 0.9,
        Emotion.NEUTRAL: -0.1,
        Emotion.SURPRISE: 0.3,
        Emotion.DISGUST: -0.9,
        Emotion.ANGRY: -0.9,
        Emotion.FEAR: -0.8,
        Emotion.SAD: -0.9,
    }
)
"""The emotion score ``s_e`` of each facial-expression class, 002 Table 4."""

EMOTION_SENTIMENT: Mapping[Emotion, Sentiment] = MappingProxyType(
    {
        Emotion.HAPPY: Sentiment.POSITIVE,
        Emotion.NEUTRAL: Sentiment.NEUTRAL,
        Emotion.SURPRISE: Sentiment.NEUTRAL,
        Emotion.DISGUST: Sentiment.NEGATIVE,
        Emotion.ANGRY: Sentiment.NEGATIVE,
        Emotion.FEAR: Sentiment.NEGATIVE,
        Emotion.SAD: Sentiment.NEGATIVE,
    }
)
"""The sentiment index of each facial-expression class, 002 Table 4."""


def emotion_score(emotion: Emotion | None) -> float:
    """``s_e`` of 002 Table 4; 0 when no expression was classified (no evidence either way)."""
    return 0.0 if emotion is None else EMOTION_SCORES[emotion]


def emotion_sentiment(emotion: Emotion | None) -> Sentiment:
    """The sentiment index of 002 Table 4; neutral when no expression was classified."""
    return Sentiment.NEUTRAL if emotion is None else EMOTION_SENTIMENT[emotion]


def speech_sentiment(
    score: float, magnitude: float, threshold: float = 0.4, bound: float = 0.3
) -> Sentiment:
    """002 §3.2.2 eq. (10): positive if bound <= s <= 1 and m >= threshold, negative if
    -1 <= s <= -bound and m >= threshold, else neutral.

    Parameters
    ----------
    score
        Sentiment score ``s`` in [-1, 1]; outside it (or NaN) reads as neutral.
    magnitude
        Magnitude ``m`` >= 0.
    threshold
        The magnitude threshold (002 leaves it unstated; see :class:`SpeechConfig`).
    bound
        The score bound of the neutral band, 0.3 in 002.
    """
    if magnitude >= threshold:
        if bound <= score <= 1.0:
            return Sentiment.POSITIVE
        if -1.0 <= score <= -bound:
            return Sentiment.NEGATIVE
    return Sentiment.NEUTRAL


@dataclass(frozen=True, slots=True)
class SpeechConfig:
    """Parameters of eq. (10) and of the VADER stand-in for Google NLP."""

    threshold: float = 0.4
    """Magnitude at or above which a score outside the neutral band counts (eq. (10)); >= 0.
    002 leaves it unstated. With magnitude = Σ|valence| / 4, 0.4 is one clearly emotional word
    ("thanks" 0.475, "great" 0.775) while a lukewarm "ok" (0.3) stays neutral."""
    bound: float = 0.3
    """Half-width of the neutral score band, 0.3 in 002 eq. (10); in (0, 1]."""
    valence_scale: float = 4.0
    """VADER's valence range (-4..+4), divided out so each word contributes at most 1; > 0."""

    def __post_init__(self) -> None:
        if not self.threshold >= 0.0:
            raise ConfigError(f"SpeechConfig.threshold={self.threshold!r} must be >= 0")
        if not 0.0 < self.bound <= 1.0:
            raise ConfigError(f"SpeechConfig.bound={self.bound!r} is outside (0, 1]")
        if not self.valence_scale > 0.0:
            raise ConfigError(f"SpeechConfig.valence_scale={self.valence_scale!r} must be > 0")


@dataclass(frozen=True, slots=True)
class SpeechScore:
    """The sentiment of an utterance: ``score`` in [-1, 1] and ``magnitude`` >= 0."""

    score: float
    magnitude: float


SILENCE = SpeechScore(0.0, 0.0)
"""What silence scores: neutral (002 §3.2.3)."""


class SpeechAnalyzer:
    """Text -> (score, magnitude) -> sentiment, with VADER (002 §3.2.2, eq. (10)).

    Examples
    --------
    >>> analyzer = SpeechAnalyzer()
    >>> analyzer.sentiment("Thank you, that is great!").name
    'POSITIVE'
    >>> analyzer.sentiment("Where is the milk?").name
    'NEUTRAL'
    """

    def __init__(self, config: SpeechConfig | None = None) -> None:
        from vaderSentiment.vaderSentiment import SentimentIntensityAnalyzer

        self.config = config if config is not None else SpeechConfig()
        self._vader: Any = SentimentIntensityAnalyzer()

    def analyze(self, text: str | None) -> SpeechScore:
        """Score and magnitude of ``text``; silence (``None`` or blank) scores 0, 0."""
        if text is None or not text.strip():
            return SILENCE
        from vaderSentiment.vaderSentiment import SentiText

        score = float(self._vader.polarity_scores(text)["compound"])
        lexicon: Mapping[str, float] = self._vader.lexicon
        words: list[str] = SentiText(text).words_and_emoticons
        magnitude = sum(abs(float(lexicon.get(w.lower(), 0.0))) for w in words)
        return SpeechScore(score, magnitude / self.config.valence_scale)

    def sentiment(self, text: str | None) -> Sentiment:
        """eq. (10) applied to :meth:`analyze`."""
        scored = self.analyze(text)
        return speech_sentiment(
            scored.score, scored.magnitude, self.config.threshold, self.config.bound
        )
