"""The lack-of-fit likelihood-ratio test (fits/diagnostics/lof.py) and the profile likelihood (N5) it
rests on (fits/diagnostics/noise.py), on residuals drawn from a known noise: no material simulations.

* the gradient and the information of the ML and the REML likelihoods against finite differences and
  against each other (they coincide when the mean model is empty);
* the likelihood ratio of nested mean models is never negative, on the data and on every bootstrap
  replicate, and it is the sum of its parts;
* a misfit shared by every curve gives a likelihood ratio far in the tail, the same amount of
  curve-to-curve independent structure does not.
"""
from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

from fits.diagnostics.lof import lack_of_fit_lr
from fits.diagnostics.noise import NoiseStructure, orthonormal_span
from fits.diagnostics.ranking import replicate_basis, shared_basis, tail_pvalue
sys.path.insert(0, str(Path(__file__).parent))  # the test helpers (noise_harness)
from noise_harness import TRUE  # noqa: E402
from noise_harness import curves as _curves
from noise_harness import problem as _problem
from noise_harness import theta as _theta


def _setup(n_curves=6, n_pts=30, seed=0, groups=False):
    ts = _curves(n_curves, n_pts)
    if groups:
        for c in ts.curves[:2]:
            c.replicate_group = "g"
        ts.curves[1].strain_rate_1_per_s = ts.curves[0].strain_rate_1_per_s
    P, pred, J = _problem(ts)
    ns = NoiseStructure(P, pred)
    rows = P.rows
    Jr = ((P.w / P.scale)[:, None] * J)[rows]
    B = shared_basis(P, 3)[0][rows]
    G = replicate_basis(P, 4)[0][rows]
    r = ns.draw(ns.cholesky(_theta(ns, TRUE)), np.random.default_rng(seed), 1)[:, 0]
    return ts, P, ns, Jr, B, G, r


@pytest.mark.parametrize("ml", [False, True])
def test_likelihood_gradient_against_finite_differences(ml):
    ts, P, ns, J, B, G, r = _setup()
    X = orthonormal_span(np.column_stack([J, B]))
    th = _theta(ns, {"v_s": 0.015 ** 2, "v_cor": 0.01 ** 2, "ell": 0.1, "v_tr": 0.002 ** 2, "v_w": 0.004 ** 2})
    val, g, _parts, _dS = ns._gradient(th, r, X, ml)
    assert val == pytest.approx(ns.reml(th, r, X, ml))
    for k in range(th.size):
        h = 1e-5 * max(abs(th[k]), 1e-8)
        up, dn = th.copy(), th.copy()
        up[k] += h
        dn[k] -= h
        fd = (ns.reml(up, r, X, ml) - ns.reml(dn, r, X, ml)) / (2 * h)
        assert g[k] == pytest.approx(fd, rel=1e-4, abs=1e-6 * abs(fd) + 1e-3), ns.names[k]


def test_ml_and_reml_coincide_without_a_mean_model():
    ts, P, ns, J, B, G, r = _setup()
    X = np.zeros((r.size, 0))
    th = _theta(ns, TRUE)
    v_r, g_r, parts_r, dS = ns._gradient(th, r, X, False)
    v_m, g_m, parts_m, _ = ns._gradient(th, r, X, True)
    assert v_m == pytest.approx(v_r)
    np.testing.assert_allclose(g_m, g_r, rtol=1e-10)
    # the block-wise ML information equals the dense REML one when P = Sigma^-1
    np.testing.assert_allclose(ns._information(th, X, parts_m, dS, True),
                               ns._information(th, X, parts_r, dS, False), rtol=1e-9)
    # with a mean model ML is the larger (REML subtracts log|X^T Sigma^-1 X| > 0 for these scales)
    Xj = orthonormal_span(J)
    assert ns.reml(th, r, Xj, True) != pytest.approx(ns.reml(th, r, Xj, False))


def test_likelihood_ratio_nested_and_additive():
    ts, P, ns, J, B, G, r = _setup(groups=True)
    assert G.shape[1] > 0
    res = lack_of_fit_lr(ns, r, J, B, G, 40, 7, 5)
    assert res.lr["lof"] == pytest.approx(res.lr["lof_shared"] + res.lr["lof_pure"], rel=1e-9, abs=1e-9)
    assert res.df["lof"] == res.df["lof_shared"] + res.df["lof_pure"]
    for key in ("lof", "lof_shared", "lof_pure"):
        assert np.all(res.samples[key] >= 0.0)
    np.testing.assert_allclose(res.samples["lof"], res.samples["lof_shared"] + res.samples["lof_pure"], atol=1e-9)
    # under the null the bootstrap sample's mean is near the degrees of freedom (chi-square's mean):
    # measured 1.26 x df on this design
    assert 0.7 * res.df["lof"] < res.samples["lof"].mean() < 1.6 * res.df["lof"]


def _lr_p(r, ns, J, B, G, seed):
    res = lack_of_fit_lr(ns, r, J, B, G, 100, seed, 5)
    return tail_pvalue(res.lr["lof"], res.samples["lof"], res.df["lof"], 0.01)[0]


def test_shared_misfit_far_in_the_tail_independent_not():
    ts, P, ns, J, B, G, r = _setup(seed=11)
    L = ns.cholesky(_theta(ns, TRUE))
    rng = np.random.default_rng(5)
    p_shared, p_indep = [], []
    for b in range(3):
        base = ns.draw(L, rng, 1)[:, 0]
        shared, indep = base.copy(), base.copy()
        for k, c in enumerate(ts):
            x = np.asarray(c.true_strain)
            bump = 0.02 * np.sin(2 * math.pi * x / 0.6)
            shared[P.slices[k]] += bump
            indep[P.slices[k]] += rng.choice([-1.0, 1.0]) * bump
        p_shared.append(_lr_p(shared, ns, J, B, G, b))
        p_indep.append(_lr_p(indep, ns, J, B, G, b))
    # measured: shared 1e-14 .. 1e-5 (test_diagnostics_noise draws), independent 0.003 .. 0.93
    assert max(p_shared) < 1e-3, p_shared
    assert sum(p < 1e-3 for p in p_indep) == 0, p_indep
