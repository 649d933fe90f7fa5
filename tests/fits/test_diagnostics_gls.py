"""The tests are at the generalised-least-squares baseline (``ranking.whitened_baseline``,
docs/diagnostics.md section 2), on the null of the second final run that exposed the need: seed
70068 of the diagnosis benchmark (five curves from the independent reference simulator, specimen
scatter 1.0 %, nothing hidden).

The unwhitened calibration fit takes the locking stretch lambda_L_N from the user's 2.99 to its
bound 20 (the truth is 3.00); the misfit that leaves read as lack of fit (p = 7e-9, verdict
``unexplained``).  The whitened fit from the user's values stays near the truth."""
from __future__ import annotations

import sys
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parents[2] / "benchmarks" / "diagnosis_benchmark"


@pytest.fixture(scope="module")
def trial():
    sys.path.insert(0, str(BENCH))
    try:
        import generator as g
    finally:
        sys.path.remove(str(BENCH))
    tr = g.draw_trial(70068, "null", None)
    return tr, g.make_testset(tr, noisy=True), g.baseline_params(tr)


@pytest.fixture(scope="module")
def diagnosis(trial):
    from fits.diagnostics import diagnose
    _tr, ts, start = trial
    return diagnose(ts, start, progress=None, suggest=False)


def test_the_calibration_fit_goes_to_the_flat_bound(diagnosis, trial):
    tr, _ts, start = trial
    assert start.all_values()["lambda_L_N"] == pytest.approx(2.99, abs=0.01)
    assert tr.truth_values["lambda_L_N"] == pytest.approx(3.00, abs=0.01)
    assert diagnosis.baseline.params.all_values()["lambda_L_N"] > 19.9       # its fit bound is 20


def test_the_tests_are_at_the_whitened_optimum_near_the_truth(diagnosis):
    st = diagnosis.steps[0]
    lam = st.gls.params.all_values()["lambda_L_N"]
    assert 2.5 < lam < 4.0, lam
    assert st.gls.fit_info.get("gls_start") == "your parameters"
    assert diagnosis.verdict == "adequate"
    assert st.lof["p_value"] > 0.05                                          # 0.72 measured; 7e-9 before
    assert any("lambda_L_N" in f and "not the one to keep" in f for f in st.findings), st.findings
    gls = diagnosis.to_dict()["baseline"]["gls"]
    assert gls["values"]["lambda_L_N"] == pytest.approx(lam)
