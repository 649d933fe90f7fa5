"""The verdict rule (``fits.diagnostics.verdict.decide``) on hand-made scores and refits: which
evidence makes ``unexplained``, which makes ``missing_effect``, and which a refit overrules.

No model runs: the inputs are what ``core._round`` hands to ``decide``."""
from __future__ import annotations

import numpy as np
import pytest

from fits.diagnostics import load_thresholds
from fits.diagnostics.ranking import CandidateScore
from fits.diagnostics.verdict import decide

TH = load_thresholds()
NO_LOF = {"significant": False, "p_value": 0.4}


def _score(name, p_adj, direction=(1.0, 0.0)):
    s = CandidateScore(name, 1, p_value=p_adj / 2, p_adjusted=p_adj)
    s.direction = np.asarray(direction, float)
    return s


def _refit(p, cv=1.0, valid=True, rss=0.9):
    c = {"p_refit": p, "cv_error_ratio": cv, "cv_median_ratio": cv, "cv_nmad_ratio": cv, "rss_ratio_refit": rss,
         "cv_nmad": 1.0, "cv_nmad_baseline": 1.0}
    if not valid:
        c["refit_valid"] = False
    return c


def test_a_valid_refit_that_is_not_significant_overrules_its_significant_score():
    s = _score("rate_dependent_modulus", 3.4e-6)
    v = decide([s], {"rate_dependent_modulus": _refit(0.37)}, NO_LOF, TH)
    assert v["verdict"] == "adequate"
    assert v["overruled"] == ["rate_dependent_modulus"]
    assert "rate_dependent_modulus was significant" in v["evidence"] and "p = 0.37" in v["evidence"]


@pytest.mark.parametrize("confirmations", [{}, {"rate_dependent_modulus": _refit(1.0, valid=False)}],
                         ids=["not refitted", "refit did not converge"])
def test_a_significant_score_stands_without_a_valid_refit(confirmations):
    v = decide([_score("rate_dependent_modulus", 3.4e-6)], confirmations, NO_LOF, TH)
    assert v["verdict"] == "unexplained" and v["overruled"] == []


def test_lack_of_fit_is_not_overruled_by_refits():
    v = decide([_score("x", 0.5)], {"x": _refit(0.37)}, {"significant": True, "p_value": 1e-4}, TH)
    assert v["verdict"] == "unexplained"
    # the reasons as a list (read by the remainder round), and the evidence is their sentence
    assert v["reasons"][0] == "lack-of-fit test p = 0.0001" and v["reasons"][1].startswith("refitted but not confirmed")
    assert v["evidence"] == "significant misfit that no catalogue effect explains: " + "; ".join(v["reasons"])


def test_a_significant_refit_that_the_held_out_error_does_not_confirm_reads_unexplained():
    # a held-out gain short of confirmation (0.95: below refit_evidence_cv_ratio = 1, above cv_confirm_ratio = 0.9)
    # Bonferroni over the refitted: 0.004 < alpha = 0.005 alone, but not < alpha / 2 with two refitted
    one = decide([_score("x", 0.5)], {"x": _refit(0.004, cv=0.95)}, NO_LOF, TH)
    assert one["verdict"] == "unexplained" and one["refit_without_heldout_gain"] == []
    two = decide([_score("x", 0.5), _score("y", 0.5, (0.0, 1.0))],
                 {"x": _refit(0.004, cv=0.95), "y": _refit(0.5)}, NO_LOF, TH)
    assert two["verdict"] == "adequate"


@pytest.mark.parametrize("cv", [1.0, 1.32, None, float("nan")])
def test_h1_a_significant_refit_without_held_out_gain_is_no_evidence(cv):
    """(H1): the refit's likelihood ratio is significant but the held-out error does not fall (ratio >= 1,
    or not computed): no evidence of misfit; its significant score is overruled and the report says why."""
    v = decide([_score("x", 1e-4)], {"x": _refit(1e-6, cv=cv)}, NO_LOF, TH)
    assert v["verdict"] == "adequate" and v["overruled"] == ["x"] and v["refit_without_heldout_gain"] == ["x"]
    assert "the refit of x was significant (likelihood-ratio p = 1e-06) but did not lower the held-out error" in v["evidence"]
    assert "score test of x was significant" not in v["evidence"]
    # the lack-of-fit test still reads unexplained on its own
    assert decide([_score("x", 1e-4)], {"x": _refit(1e-6, cv=cv)}, {"significant": True, "p_value": 1e-4},
                  TH)["verdict"] == "unexplained"
    # just below 1 it is evidence again
    assert decide([_score("x", 1e-4)], {"x": _refit(1e-6, cv=0.99)}, NO_LOF, TH)["verdict"] == "unexplained"


def test_missing_effect_is_the_confirmed_refit_with_the_lowest_whitened_rss():
    scores = [_score("x", 1e-4), _score("y", 1e-3, (0.0, 1.0))]
    conf = {"x": _refit(1e-6, cv=0.8, rss=0.7), "y": _refit(1e-8, cv=0.7, rss=0.5)}
    v = decide(scores, conf, NO_LOF, TH)
    assert v["verdict"] == "missing_effect" and v["top_effect"] == "y"
    assert [a["effect"] for a in v["ambiguous_with"]] == []          # 0.7 vs 0.5: not within 5 %
    conf["x"]["rss_ratio_refit"] = 0.52
    assert [a["effect"] for a in decide(scores, conf, NO_LOF, TH)["ambiguous_with"]] == ["x"]
    conf["x"]["cv_error_ratio"] = 0.95                                # above cv_confirm_ratio = 0.9
    v = decide(scores, conf, NO_LOF, TH)
    assert v["confirmed"] == ["y"] and v["ambiguous_with"] == []


FIRST = {"verdict": "missing_effect", "top_effect": "x", "evidence": "score test p = 1e-9", "ambiguous_with": []}
LEFT = {"verdict": "unexplained", "top_effect": None, "reasons": ["lack-of-fit test p = 1e-6"],
        "evidence": "significant misfit that no catalogue effect explains: lack-of-fit test p = 1e-6"}


LOF1 = {"T": 112.0, "df": 12}   #: the first round's lack of fit: an excess of 100 over its 12 degrees of freedom


@pytest.mark.parametrize("second,T2,verdict,left", [
    ({"verdict": "adequate", "top_effect": None, "evidence": ""}, 99.0, "missing_effect", 0.87),
    ({"verdict": "missing_effect", "top_effect": "y", "evidence": ""}, 99.0, "missing_effect", 0.87),
    (LEFT, 30.0, "missing_effect", 0.18),
    (LEFT, 62.0, "missing_effect", 0.5),
    (LEFT, 63.0, "unexplained", 0.51),
    (LEFT, 99.0, "unexplained", 0.87),
    (LEFT, 5.0, "missing_effect", 0.0),
], ids=["nothing left", "a second effect", "most removed", "at the ratio", "just above", "little removed",
        "below its df"])
def test_a_named_effect_must_explain_the_misfit(second, T2, verdict, left):
    from fits.diagnostics.verdict import with_remainder

    v = with_remainder(FIRST, second, LOF1, {"T": T2, "df": 12}, 0.42, TH)
    assert v["verdict"] == verdict
    assert v["remainder"]["verdict"] == second["verdict"] and v["remainder"]["model"] == "+x"
    assert v["remainder"]["excess_left"] == pytest.approx(left, abs=1e-12)
    if verdict == "unexplained":
        assert v["top_effect"] is None and v["partial_effect"] == "x"
        assert "x explains part of it" in v["evidence"] and "lack-of-fit test p = 1e-6" in v["evidence"]
        assert f"{100 * left:.0f} % of it remains" in v["evidence"] and "held-out error 0.42 x" in v["evidence"]
        assert "First round: score test p = 1e-9" in v["evidence"] and v["reasons"] == LEFT["reasons"]
    else:
        assert v["top_effect"] == "x" and "partial_effect" not in v
    assert FIRST["verdict"] == "missing_effect"   # the first round's verdict is not changed in place


def test_an_effect_named_without_a_first_round_excess_is_partial_when_a_misfit_appears():
    """(V1) is infinite when the first round's lack-of-fit statistic is at or below its degrees of
    freedom: nothing says the named effect explains the misfit the second round finds."""
    from fits.diagnostics.verdict import excess_left, with_remainder

    assert excess_left({"T": 10.0, "df": 12}, {"T": 40.0, "df": 12}) == float("inf")
    assert excess_left({"T": 52.0, "df": 12}, {"T": 22.0, "df": 12}) == pytest.approx(0.25)
    v = with_remainder(FIRST, LEFT, {"T": 10.0, "df": 12}, {"T": 40.0, "df": 12}, 0.3, TH)
    assert v["verdict"] == "unexplained" and v["remainder"]["excess_left"] is None
    assert "showed no excess over the noise" in v["evidence"]


def test_a_p_value_that_underflowed_reads_below_1e_300_not_zero():
    # the PMMA tutorial's yield evolution at the eighth final run's method: score and refit p both 0.0
    # (the fitted chi-square tail is below double precision); a sentence must not say "p = 0"
    s = _score("yield_evolution", 0.0)
    s.p_value = 0.0
    v = decide([s], {"yield_evolution": _refit(0.0, cv=0.27, rss=0.07)}, NO_LOF, TH)
    assert v["verdict"] == "missing_effect"
    assert v["evidence"].startswith("score test p < 1e-300 (Holm-adjusted < 1e-300); refitted, likelihood-ratio p < 1e-300;")
    assert "p = 0 " not in v["evidence"] and "p = 0;" not in v["evidence"] and "= <" not in v["evidence"]
    from fits.diagnostics.verdict import p_text
    assert [p_text(x) for x in (0.0, 3.21e-54, 0.0885, None)] == ["< 1e-300", "3.21e-54", "0.0885", "-"]

