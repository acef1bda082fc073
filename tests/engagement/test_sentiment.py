"""002 Table 4 (emotion scores), eq. (10) (speech sentiment) and the VADER analyzer."""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

from regard.engagement.sentiment import (
    EMOTION_SCORES,
    Sentiment,
    SpeechAnalyzer,
    SpeechConfig,
    emotion_score,
    emotion_sentiment,
    speech_sentiment,
)
from regard.errors import ConfigError
from regard.types import Emotion


@pytest.mark.parametrize(
    ("emotion", "score", "sentiment"),
    [
        pytest.param(Emotion.HAPPY, 0.9, Sentiment.POSITIVE, id="happy"),
        pytest.param(Emotion.NEUTRAL, -0.1, Sentiment.NEUTRAL, id="neutral"),
        pytest.param(Emotion.SURPRISE, 0.3, Sentiment.NEUTRAL, id="surprise"),
        pytest.param(Emotion.DISGUST, -0.9, Sentiment.NEGATIVE, id="disgust"),
        pytest.param(Emotion.ANGRY, -0.9, Sentiment.NEGATIVE, id="angry"),
        pytest.param(Emotion.FEAR, -0.8, Sentiment.NEGATIVE, id="fear"),
        pytest.param(Emotion.SAD, -0.9, Sentiment.NEGATIVE, id="sad"),
    ],
)
def test_emotion_table_4(emotion: Emotion, score: float, sentiment: Sentiment) -> None:
    """002 Table 4: Positive Happy (0.9); Neutral Neutral (-0.1), Surprise (0.3); Negative
    Disgust (-0.9), Angry (-0.9), Fear (-0.8), Sad (-0.9)."""
    assert emotion_score(emotion) == score
    assert emotion_sentiment(emotion) is sentiment


def test_table_4_covers_the_seven_fer_classes() -> None:
    assert set(EMOTION_SCORES) == set(Emotion)
    assert emotion_score(None) == 0.0 and emotion_sentiment(None) is Sentiment.NEUTRAL


@pytest.mark.parametrize(
    ("score", "magnitude", "expected"),
    [
        pytest.param(0.3, 0.4, Sentiment.POSITIVE, id="positive-edge"),
        pytest.param(1.0, 5.0, Sentiment.POSITIVE, id="positive-max"),
        pytest.param(0.29, 3.0, Sentiment.NEUTRAL, id="inside-band"),
        pytest.param(0.9, 0.39, Sentiment.NEUTRAL, id="weak-magnitude"),
        pytest.param(-0.3, 0.4, Sentiment.NEGATIVE, id="negative-edge"),
        pytest.param(-1.0, 1.0, Sentiment.NEGATIVE, id="negative-max"),
        pytest.param(-0.9, 0.1, Sentiment.NEUTRAL, id="negative-weak"),
        pytest.param(1.5, 1.0, Sentiment.NEUTRAL, id="out-of-range"),
        pytest.param(float("nan"), 1.0, Sentiment.NEUTRAL, id="nan"),
    ],
)
def test_equation_10(score: float, magnitude: float, expected: Sentiment) -> None:
    """002 eq. (10): 1 if 0.3 <= s <= 1 and m >= threshold; -1 if -1 <= s <= -0.3 and
    m >= threshold; 0 else (threshold 0.4 by default)."""
    assert speech_sentiment(score, magnitude) is expected


@given(st.floats(-1, 1), st.floats(0, 10))
def test_equation_10_sign_agrees_with_the_score(score: float, magnitude: float) -> None:
    result = speech_sentiment(score, magnitude)
    assert result is Sentiment.NEUTRAL or (result.value > 0) == (score > 0)


@pytest.fixture(scope="module")
def analyzer() -> SpeechAnalyzer:
    return SpeechAnalyzer()


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        pytest.param("Thank you, that is great!", Sentiment.POSITIVE, id="thanks"),
        pytest.param("I hate this, it is terrible.", Sentiment.NEGATIVE, id="hate"),
        pytest.param("Where is the milk?", Sentiment.NEUTRAL, id="question"),
        pytest.param("ok", Sentiment.NEUTRAL, id="lukewarm"),
        pytest.param(None, Sentiment.NEUTRAL, id="silence"),
        pytest.param("   ", Sentiment.NEUTRAL, id="blank"),
    ],
)
def test_speech_sentiment(analyzer: SpeechAnalyzer, text: str | None, expected: Sentiment) -> None:
    assert analyzer.sentiment(text) is expected


def test_magnitude_is_the_summed_absolute_valence(analyzer: SpeechAnalyzer) -> None:
    """VADER valences: love 3.2, hate -2.7; magnitude = (3.2 + 2.7) / 4."""
    scored = analyzer.analyze("love hate")
    assert scored.magnitude == pytest.approx((3.2 + 2.7) / 4)
    assert -1.0 <= scored.score <= 1.0
    silent = analyzer.analyze(None)
    assert (silent.score, silent.magnitude) == (0.0, 0.0)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        pytest.param({"threshold": -0.1}, "threshold=-0.1 must be >= 0", id="threshold"),
        pytest.param({"bound": 0.0}, r"bound=0.0 is outside \(0, 1\]", id="bound"),
        pytest.param({"valence_scale": 0.0}, "valence_scale=0.0 must be > 0", id="scale"),
    ],
)
def test_speech_config_ranges(kwargs: dict[str, float], message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        SpeechConfig(**kwargs)
