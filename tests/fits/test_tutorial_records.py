"""The PMMA tutorial's recorded runs (docs/tutorial_diagnostics.md): the committed diagnosis.json files
of both models, written by the tutorial's commands, hold the figures the tutorial quotes.  The current
version is that of b4a6677 (benchmarks/results/tutorial_pmma_b4a6677); the records of 5d026da, quoted in
the tutorial's last section, are kept beside it."""
import json
from pathlib import Path

import pytest

RESULTS = Path(__file__).resolve().parents[2] / "benchmarks" / "results"


def _load(commit, name):
    return json.loads((RESULTS / f"tutorial_pmma_{commit}" / f"{name}_diagnosis.json").read_text())


def _row(d, effect):
    return next(r for r in d["ranking"] if r["effect"] == effect)


def test_minimal_model_names_yield_evolution_and_the_misfit_is_explained():
    d = _load("b4a6677", "minimal")
    assert d["verdict"] == "missing_effect" and d["top_effect"] == "yield_evolution" and d["partial_effect"] is None
    ye = _row(d, "yield_evolution")
    # underflowed p-values: the evidence says "< 1e-300", not "p = 0"
    assert ye["p_value"] == 0.0 and ye["p_refit"] == 0.0 and d["evidence"].startswith("score test p < 1e-300")
    assert round(ye["cv_error_ratio"], 2) == 0.27 and "CV NMAD 2.34 % vs 6.96 %" in d["evidence"]
    assert "falls to 0.07 x" in d["evidence"] and "median 0.22 x; pooled 0.34 x" in d["evidence"]
    assert len(d["baseline"]["cv_groups"]) == 7   # the test conditions
    lof = d["lack_of_fit"]
    assert (round(lof["T"]), lof["df"], f"{lof['p_value']:.1e}") == (3051, 12, "5.5e-17")
    n = d["noise"]
    assert (round(n["scatter_percent"], 2), round(n["correlated_percent"], 2), round(n["correlation_length_strain"], 3)) \
        == (1.46, 0.80, 0.186)
    assert round(n["classes"]["dynamic"]["start_transient_percent"], 1) == 13.9 and n["converged"] is False
    rem = d["remainder"]
    assert rem["model"] == "+yield_evolution" and rem["verdict"] == "unexplained"
    assert f"{rem['lack_of_fit_p']:.2e}" == "1.37e-05" and round(rem["lack_of_fit"]["T"], 1) == 57.8
    assert round(rem["excess_left"], 3) == 0.015 < 0.5
    assert (round(rem["noise"]["scatter_percent"], 2), round(rem["noise"]["correlated_percent"], 2)) == (1.59, 2.21)
    v = rem["model_values"]
    assert (round(v["f2"], 2), round(v["e1"], 3), round(v["e2"], 1)) == (9.98, 0.148, 10.3) and v["f1"] < 1e-4
    assert any("mu_N = 4.363 ± 0.23 MPa; your model had 3.135 MPa" in f for f in d["findings"])
    vn = _row(d, "viscous_network")
    assert vn["p_refit"] == 1.0 and round(vn["cv_error_ratio"], 2) == 0.98
    assert [round(w["cv_nmad"], 2) for w in d["waterfall"]] == [6.96, 2.34]
    assert [round(w["train_nmad"], 2) for w in d["waterfall"]] == [6.59, 2.09]


def test_full_model_reads_adequate():
    d = _load("b4a6677", "full")
    assert d["verdict"] == "adequate" and d["remainder"] is None
    lof = d["lack_of_fit"]
    assert lof["p_value"] == pytest.approx(0.106, abs=5e-4) and round(lof["T"], 1) == 93.6
    assert round(lof["p_bootstrap"], 3) == 0.119
    n = d["noise"]
    assert (round(n["scatter_percent"], 2), round(n["correlated_percent"], 2), n["converged"]) == (1.56, 2.21, True)
    assert any("tau_hat = 146.4 ± 10 MPa" in f for f in d["findings"])
    assert round(d["baseline"]["gls"]["values"]["m"], 1) == 21.7   # along the m-tau_hat ridge
    assert round(d["baseline"]["cv_nmad"], 1) == 12.0 and round(d["baseline"]["train_nmad"], 2) == 2.46
    pr = _row(d, "pressure_dependent_flow")
    assert round(pr["p_value"], 4) == 0.0018 and pr["p_adjusted"] == 1.0 and not pr["identifiable"]


def test_the_records_of_5d026da_as_the_tutorial_recalls_them():
    d = _load("5d026da", "minimal")
    assert d["verdict"] == "unexplained" and d["top_effect"] is None and d["partial_effect"] == "yield_evolution"
    ye = _row(d, "yield_evolution")
    assert f"{ye['p_value']:.1e}" == "5.8e-56" and f"{ye['p_refit']:.1e}" == "1.5e-62"
    assert round(ye["cv_error_ratio"], 2) == 0.48 and "CV NMAD 3.82 % vs 7.90 %" in d["evidence"]
    assert round(d["remainder"]["excess_left"], 2) == 0.68 > 0.5
    assert _load("5d026da", "full")["lack_of_fit"]["p_value"] == pytest.approx(0.065, abs=5e-4)
