"""Intent accuracy on the held-out shop paraphrases (the figure ``bench.intents`` reports)."""

from __future__ import annotations

from pathlib import Path

import pytest
from bench.intents import run

from regard.dialogue import IntentMatch, PatternMatcher, load_domain
from regard.dialogue.heldout import Paraphrase, evaluate_matcher, load_heldout
from regard.dialogue.intents import normalize
from regard.errors import ConfigError


def test_the_set_is_held_out_from_the_patterns() -> None:
    """No request is just one of the domain's patterns or entry names: each is a paraphrase."""
    domain = load_domain("shop")
    phrases = {normalize(p) for i in domain.intents.values() for p in i.patterns}
    phrases |= {normalize(n) for es in domain.catalogues.values() for e in es for n in e.names}
    rows = load_heldout("shop")
    assert len(rows) == 70
    assert not [r.text for r in rows if normalize(r.text) in phrases]
    assert {r.intent for r in rows} == set(domain.intents)
    for row in rows:
        if row.entry:
            intent = domain.intents[row.intent]
            assert intent.slot is not None
            domain.entry(intent.slot, row.entry)


def test_pattern_matcher_accuracy_on_the_shop_paraphrases() -> None:
    """Measured 65 / 70 = 92.9 % for intent and for intent + slot (python -m bench.intents);
    the floor leaves room for one more miss when the matcher changes."""
    result = evaluate_matcher(PatternMatcher(load_domain("shop")), load_heldout("shop"))
    print(f"intent accuracy {result.intent_accuracy:.3f}, intent+slot {result.slot_accuracy:.3f}")
    assert result.n == 70
    assert result.intent_accuracy >= 64 / 70 and result.slot_accuracy >= 64 / 70
    assert result.per_intent["product_location"] == (28, 28)


def test_evaluate_by_hand() -> None:
    """A matcher that always answers product_location/milk: 2 of 3 intents right, 1 of 3 with the
    right entry too."""

    class Milk:
        def match(self, text: str) -> IntentMatch:
            return IntentMatch("product_location", 1.0, {"product": "milk"}, text)

    rows = [
        Paraphrase("a", "product_location", "milk"),
        Paraphrase("b", "product_location", "bread"),
        Paraphrase("c", "time"),
    ]
    result = evaluate_matcher(Milk(), rows)
    assert result.intent_accuracy == pytest.approx(2 / 3)
    assert result.slot_accuracy == pytest.approx(1 / 3)
    assert result.per_intent == {"product_location": (1, 2), "time": (0, 1)}
    assert [m[0].text for m in result.misses] == ["b", "c"]


def test_bad_sets(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="no bundled held-out set for domain 'zoo'"):
        load_heldout("zoo")
    path = tmp_path / "x.toml"
    path.write_text('rows = [["where is it", "product_location"]]\n')
    with pytest.raises(ConfigError, match=r"rows #1: expected \[text, intent, entry\]"):
        load_heldout(path)


def test_bench_smoke() -> None:
    default, exact, majority = run()
    assert default.n == exact.n == 70
    assert 0.0 < majority < default.intent_accuracy
