"""The PMMA tutorial's rerun after the pressure form changed (docs/tutorial_diagnostics.md, the note
at its top): the committed diagnosis.json files of both models (benchmarks/results/tutorial_pmma_5d026da,
written by the tutorial's commands at 5d026da) hold the figures the note quotes."""
import json
from pathlib import Path

import pytest

RES = Path(__file__).resolve().parents[2] / "benchmarks" / "results" / "tutorial_pmma_5d026da"


def _load(name):
    return json.loads((RES / f"{name}_diagnosis.json").read_text())


def test_minimal_model_reads_yield_evolution_as_a_partial_explanation():
    d = _load("minimal")
    assert d["verdict"] == "unexplained" and d["top_effect"] is None and d["partial_effect"] == "yield_evolution"
    ye = next(r for r in d["ranking"] if r["effect"] == "yield_evolution")
    assert f"{ye['p_value']:.1e}" == "5.8e-56" and f"{ye['p_refit']:.1e}" == "1.5e-62"
    assert round(ye["cv_error_ratio"], 2) == 0.48 and "CV NMAD 3.82 % vs 7.90 %" in d["evidence"]
    rem = d["remainder"]
    assert rem["model"] == "+yield_evolution" and rem["verdict"] == "unexplained"
    assert f"{rem['lack_of_fit_p']:.1e}" == "6.6e-22" and round(rem["excess_left"], 2) == 0.68 > 0.5


def test_full_model_reads_adequate():
    d = _load("full")
    assert d["verdict"] == "adequate"
    assert d["lack_of_fit"]["p_value"] == pytest.approx(0.065, abs=5e-4)
