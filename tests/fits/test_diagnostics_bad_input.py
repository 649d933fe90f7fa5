"""Data the diagnosis cannot judge get the verdict ``insufficient_data`` with a reason that says why
(never a silent zero sensitivity or a dropped candidate), in the API, the report and the CLI."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import bcpmat
from fits.diagnostics import check_data, diagnose, load_thresholds
from fits.testset import Curve, TestSet, save_testset

ROOT = Path(__file__).resolve().parents[2]


def _curve(tid, rate, lo=0.01, hi=0.5, n=15, group=""):
    x = np.linspace(lo, hi, n)
    return Curve(tid, "compression", rate, 293.0, "isothermal", x, 20e6 * (1 - np.exp(-x / 0.02)) + 10e6 * x,
                 replicate_group=group)


def _verdict(ts, **kw):
    d = diagnose(ts, bcpmat.presets.table2(), progress=None, suggest=False, **kw)
    return d, d.to_dict()


def test_single_curve():
    d, j = _verdict(TestSet("one", None, [_curve("a", 1e-3)]))
    assert d.verdict == j["verdict"] == "insufficient_data"
    assert "1 curve(s) with positive weight" in j["evidence"] and "at least two" in j["evidence"]
    assert d.top_effect is None and d.ranking() == []


def test_curves_without_strain_overlap():
    ts = TestSet("apart", None, [_curve("a", 1e-3, 0.01, 0.1), _curve("b", 1e-1, 0.3, 0.6)])
    d, j = _verdict(ts)
    assert d.verdict == "insufficient_data"
    assert "no two curves overlap in strain" in j["evidence"] and "a 0.01-0.1" in j["evidence"]


def test_replicate_group_of_one(tmp_path):
    ts = TestSet("reps", None, [_curve("a", 1e-3, group="g1"), _curve("b", 1e-1)])
    d, j = _verdict(ts)
    assert d.verdict == "insufficient_data"
    assert "replicate group 'g1' holds a single curve (a)" in j["evidence"]
    out = d.save(tmp_path / "d")
    rep = (out / "report.md").read_text()
    assert "insufficient_data" in rep and "replicate group 'g1'" in rep
    assert json.loads((out / "diagnosis.json").read_text())["insufficient_data"]


def test_replicate_group_with_one_weighted_member():
    """A group of two whose second member carries no weight has no pure error (the replicate basis
    counts weighted curves only): refused like a group of one, naming the members."""
    b = _curve("b", 1e-3, group="g1")
    b.weight = 0.0
    ts = TestSet("reps", None, [_curve("a", 1e-3, group="g1"), b, _curve("c", 1e-1)])
    r = check_data(ts, load_thresholds())
    assert r == ["replicate group 'g1' has 1 curve(s) with positive weight (a, b): a replicate group needs two "
                 "or more weighted curves at one condition"]


def test_zero_weight_curves_do_not_count():
    c = _curve("b", 1e-1)
    c.weight = 0.0
    assert check_data(TestSet("w", None, [_curve("a", 1e-3), c]), load_thresholds())


def test_baseline_that_does_not_converge():
    """Three model evaluations are not enough for a 5-parameter fit from a start 3x off: the fit stops at
    its limit far from its optimum, and the diagnosis says so instead of ranking from it."""
    ts = TestSet("ok", None, [_curve("a", 1e-3), _curve("b", 1e-1), _curve("c", 1e1)])
    start = bcpmat.presets.table2().replace(tau_hat=45e6, mu_N=20e6)
    d = diagnose(ts, start, progress=None, suggest=False, thresholds={"baseline_max_nfev": 3})
    assert d.verdict == "insufficient_data"
    assert "the baseline fit did not converge" in d.insufficient[0] and "Gauss-Newton" in d.insufficient[0]


def test_model_that_cannot_run():
    """A model whose simulation fails on a curve: insufficient_data naming the curve, not a zero sensitivity."""
    ts = TestSet("ok", None, [_curve("a", 1e-3), _curve("b", 1e-1)])
    bad = bcpmat.presets.table2().replace(lambda_L_N=1.05)   # the network locks below 0.5 compression
    d = diagnose(ts, bad, free=["tau_hat"], refit_baseline=False, progress=None, suggest=False)
    assert d.verdict == "insufficient_data"
    assert "cannot be fitted" in d.insufficient[0] and "curve" in d.insufficient[0]


def test_cli_insufficient_data_is_one_verdict_line(tmp_path):
    ts = TestSet("one", None, [_curve("a", 1e-3)])
    save_testset(ts, tmp_path / "set")
    model = bcpmat.presets.table2().to_json(tmp_path / "m.json")
    res = subprocess.run([sys.executable, "-m", "bcp_cli", "diagnose", str(tmp_path / "set"), "--model", str(model),
                          "--out", str(tmp_path / "out")], capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert res.returncode == 0, res.stderr[-2000:]
    assert "verdict: insufficient_data" in res.stdout.splitlines()
    assert json.loads((tmp_path / "out" / "diagnosis.json").read_text())["verdict"] == "insufficient_data"


def test_singular_noise_estimate_is_named(monkeypatch):
    """A singular solve while the noise model is estimated is `insufficient_data` naming that step (not
    a traceback, and not mislabelled when it happens elsewhere)."""
    import fits.diagnostics.core as core

    def singular(*a, **k):
        raise np.linalg.LinAlgError("Matrix is not positive definite")

    monkeypatch.setattr(core, "analyse", singular)
    ts = TestSet("ok", None, [_curve("a", 1e-3), _curve("b", 1e-1)])
    d = diagnose(ts, bcpmat.presets.table2(), free=["tau_hat"], refit_baseline=False, progress=None, suggest=False)
    assert d.verdict == "insufficient_data"
    assert d.insufficient == ["the noise model and the score tests cannot be computed from the residuals of "
                              "'baseline' (Matrix is not positive definite): too few points for the fitted parameters"]


def test_sensitivity_at_the_edge_of_a_physical_range_steps_inward():
    """A refit that ends at the upper end of a parameter's physical range (final3 trial 80202: the
    viscous network's n_V = 1.5) gets a backward difference there, close to the central difference
    just inside, not a ParameterError out of the forward step."""
    from fits.diagnostics.catalogue import get_entry
    from fits.diagnostics.problem import Problem

    ts = TestSet("two", None, [_curve("a", 1e3, n=12), _curve("b", 5e3, n=12)])
    P = Problem(ts)
    vn = get_entry("viscous_network")
    with_n = lambda n: vn.apply(bcpmat.presets.table2(), eta_V=3e3, n_V=n)  # noqa: E731
    J = P.jacobian(with_n(1.5), ["n_V"])[:, 0]
    central = (P.simulate(with_n(1.4985))[0] - P.simulate(with_n(1.4955))[0]) / 0.003
    assert np.all(np.isfinite(J)) and np.max(np.abs(J)) > 0
    assert np.linalg.norm(J - central) < 0.03 * np.linalg.norm(central)
