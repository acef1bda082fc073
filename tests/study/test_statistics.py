"""000 §IV-B-2's questionnaire statistics, pinned by values computed by hand."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from regard.errors import DataFormatError
from regard.study.statistics import (
    analyse_between_subjects,
    cronbach_alpha,
    eta_squared,
    one_way_anova,
)

LOW, HIGH = [1.0, 2.0, 3.0], [4.0, 5.0, 6.0]


def test_eta_squared_by_hand() -> None:
    """Grand mean 3.5; SS_total = 17.5, SS_between = 3 (1.5^2) + 3 (1.5^2) = 13.5."""
    assert eta_squared([LOW, HIGH]) == pytest.approx(13.5 / 17.5)


def test_anova_by_hand() -> None:
    """SS_within = 17.5 - 13.5 = 4 on 4 df, so F(1, 4) = 13.5 / 1 = 13.5."""
    result = one_way_anova([LOW, HIGH])
    assert (result.df_between, result.df_within) == (1, 4)
    assert result.f == pytest.approx(13.5)
    assert result.p == pytest.approx(stats.f.sf(13.5, 1, 4))
    assert result.eta_squared == pytest.approx(13.5 / 17.5)


def test_anova_of_the_papers_shape_has_df_2_27() -> None:
    """000: three conditions of 10 participants give F(2, 27)."""
    rng = np.random.default_rng(0)
    result = one_way_anova([rng.normal(m, 1, 10) for m in (3.2, 4.0, 4.4)])
    assert (result.df_between, result.df_within) == (2, 27)


def test_cronbach_alpha_by_hand() -> None:
    """Items [1,2,3] and [2,3,5]: item variances 1 and 7/3, total (3,5,8) variance 19/3,
    alpha = 2 (1 - (10/3) / (19/3)) = 18/19."""
    assert cronbach_alpha([[1, 2], [2, 3], [3, 5]]) == pytest.approx(18 / 19)


def test_cronbach_alpha_of_identical_items_is_one() -> None:
    assert cronbach_alpha([[1, 1, 1], [3, 3, 3], [4, 4, 4]]) == pytest.approx(1.0)


@pytest.mark.parametrize(
    "items",
    [pytest.param([[1, 2]], id="one-participant"), pytest.param([[1], [2]], id="one-item")],
)
def test_cronbach_alpha_needs_two_items_and_two_people(items: list[list[int]]) -> None:
    with pytest.raises(DataFormatError, match="at least two participants and two items"):
        cronbach_alpha(items)


def test_analysis_reports_every_step_of_the_paper() -> None:
    responses = {"q1": [1, 2, 3, 4, 5, 6], "q2": [1, 2, 3, 4, 5, 6]}
    conditions = ["LGM", "LGM", "LGM", "HGM", "HGM", "HGM"]
    (analysis,) = analyse_between_subjects(responses, conditions, {"attention": ["q1", "q2"]})
    low, high = analysis.conditions
    assert (low.condition, low.n, low.mean, low.sd) == ("LGM", 3, 2.0, 1.0)
    assert high.mean == 5.0
    assert analysis.anova.f == pytest.approx(13.5)
    (pair,) = analysis.pairwise
    # every LGM score is below every HGM score: U of LGM = 0, exact two-sided p = 2 / C(6, 3)
    assert (pair.a, pair.b, pair.u) == ("LGM", "HGM", 0.0)
    assert pair.p == pytest.approx(2 / 20)
    assert analysis.cronbach_alpha == pytest.approx(1.0)
    assert 0.0 < low.shapiro_p <= 1.0


def test_unknown_items_and_ragged_answers_raise() -> None:
    with pytest.raises(DataFormatError, match="subscale 'a' names unknown item.s. q9"):
        analyse_between_subjects({"q1": [1, 2]}, ["x", "y"], {"a": ["q9"]})
    with pytest.raises(DataFormatError, match="item 'q1' has 1 answers for 2 participants"):
        analyse_between_subjects({"q1": [1]}, ["x", "y"], {"a": ["q1"]})
