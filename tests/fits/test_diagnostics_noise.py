"""The noise model (fits/diagnostics/noise.py) and the bootstrap calibration (ranking.py, bootstrap.py)
on residuals drawn from a known noise model: no material simulations, so the statistics alone are tested.

* REML recovers the components of a known noise (scatter, correlated amplitude and length, white,
  start transient) on a 12-curve set;
* under the null (residual = noise only: 2 % specimen scatter, 0.8 % correlated over 0.15 strain,
  0.3 % white) the bootstrap-calibrated lack-of-fit p-value is close to uniform;
* a smooth misfit shared by every curve is found (p < 1e-3) where the same amount of curve-to-curve
  independent structure is not.
"""
from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

from fits.diagnostics import load_thresholds
from fits.diagnostics.noise import NoiseStructure, orthonormal_span
from fits.diagnostics.ranking import analyse
sys.path.insert(0, str(Path(__file__).parent))  # the test helpers (noise_harness)
from noise_harness import TRUE  # noqa: E402
from noise_harness import curves as _curves
from noise_harness import noisy_eval as _noisy_eval
from noise_harness import problem as _problem
from noise_harness import theta as _theta

def test_reml_recovers_a_known_noise():
    ts = _curves(12, 60)
    P, pred, J = _problem(ts)
    ns = NoiseStructure(P, pred)
    truth = _theta(ns, TRUE)
    rng = np.random.default_rng(3)
    X = orthonormal_span((P.w / P.scale)[:, None] * J)
    est = []
    for b in range(6):
        r = ns.draw(ns.cholesky(truth), rng, 1)[:, 0]
        th, m, _ = ns.fit(r, X)
        assert m.converged
        est.append([math.sqrt(m.scatter_var), math.sqrt(m.corr_var), m.ell, math.sqrt(m.white_var["quasi-static"])])
    est = np.median(np.array(est), axis=0)
    # medians of six fits; measured: scatter 0.0206, corr 0.0078, ell 0.14, white 0.0030
    assert est[0] == pytest.approx(0.02, rel=0.3)
    assert est[1] == pytest.approx(0.008, rel=0.3)
    assert est[2] == pytest.approx(0.15, rel=0.5)
    assert est[3] == pytest.approx(0.003, rel=0.15)


def _lof_pvalues(n_rep, noise, shared_misfit=0.0, independent_misfit=0.0, seed=0):
    th = load_thresholds()
    ts = _curves(6, 30)
    P, pred, J = _problem(ts)
    ns = NoiseStructure(P, pred)
    L = ns.cholesky(_theta(ns, noise))
    rng = np.random.default_rng(seed)
    out = []
    for b in range(n_rep):
        r = ns.draw(L, rng, 1)[:, 0]
        if shared_misfit or independent_misfit:
            for k, c in enumerate(ts):
                x = np.asarray(c.true_strain)
                bump = np.sin(2 * math.pi * x / 0.6)          # the same shape on every curve ...
                sign = 1.0 if shared_misfit else rng.choice([-1.0, 1.0])   # ... or with a random sign
                r[P.slices[k]] += (shared_misfit or independent_misfit) * sign * bump
        M = _noisy_eval(P, pred, J, r)
        an = analyse(P, M, [], th, seed=b, gls_baseline=False, likelihood_ratio=False)   # a drawn residual
        out.append((an.lof["p_value"], an.lof["p_bootstrap"]))
    return np.array(out)


def test_null_lack_of_fit_is_calibrated_with_long_range_noise():
    p = _lof_pvalues(24, TRUE)
    # calibrated p-values: measured 1 of 24 below 0.01 (5.9e-4), 3 below 0.1, median 0.5 (another
    # seed, 60 draws: none below 0.05, 2 below 0.1, median 0.55)
    assert np.sum(p[:, 0] < 0.01) <= 1
    assert np.sum(p[:, 0] < 0.1) <= 6
    assert 0.3 < np.median(p[:, 0]) < 0.7


def test_shared_misfit_found_independent_structure_not():
    shared = _lof_pvalues(4, TRUE, shared_misfit=0.02, seed=1)
    indep = _lof_pvalues(8, TRUE, independent_misfit=0.02, seed=2)
    assert np.all(shared[:, 0] < 1e-3), shared[:, 0]
    # curve-to-curve independent bumps look like correlated noise: at most one of eight flagged
    assert np.sum(indep[:, 0] < 0.01) <= 1, indep[:, 0]
