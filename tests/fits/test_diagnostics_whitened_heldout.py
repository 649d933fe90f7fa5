"""The held-out error in the fitted noise's metric (``ranking.Analysis.heldout_whitened``,
``core._whitened_heldout_ratio``; docs/diagnostics.md, section 9): checked against a direct
re-derivation r^T Sigma^-1 r, and on the property it is for: a held-out error that is a whole-curve
scale (what specimen scatter does) weighs little, one of the same size in a shape the noise does not
have weighs much, while their NMADs are the same."""
from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

from fits.diagnostics.core import _whitened_heldout_ratio
from fits.diagnostics.noise import NoiseStructure
from fits.diagnostics.ranking import Analysis
from fits.objective import nmad
sys.path.insert(0, str(Path(__file__).parent))  # the test helpers (noise_harness)
from noise_harness import TRUE  # noqa: E402
from noise_harness import curves as _curves
from noise_harness import problem as _problem
from noise_harness import theta as _theta


def _analysis(n_curves=6):
    P, pred, _J = _problem(_curves(n_curves, 40))
    ns = NoiseStructure(P, pred)
    th = _theta(ns, TRUE)
    return P, pred, ns, th, Analysis([], {}, {}, ns, ns.cholesky(th), None, {}, {})


def test_heldout_whitened_is_r_sigma_inverse_r_per_curve():
    P, pred, ns, th, an = _analysis()
    rng = np.random.default_rng(7)
    held = pred * (1 + 0.01 * rng.standard_normal(pred.size))
    held[P.slices[2]] = np.nan                       # a curve without a prediction
    out = an.heldout_whitened(P, held)
    r = P.relres(held)[P.rows]
    for b, S in zip(ns.blocks, ns.sigma_blocks(th)):
        tid = P.curves[b["curve"]].test_id
        rb = r[b["idx"]]
        if b["curve"] == 2:
            assert out[tid] == (math.inf, rb.size)
            continue
        assert out[tid][1] == rb.size
        assert out[tid][0] == pytest.approx(float(rb @ np.linalg.solve(S, rb)), rel=1e-8)


def test_a_scale_error_weighs_little_and_a_shape_error_of_the_same_nmad_much():
    P, pred, ns, th, an = _analysis()
    k = 3
    sl = P.slices[k]
    x = P.curves[k].true_strain
    scale = pred.copy()
    scale[sl] = pred[sl] * 1.02                       # 2 % whole-curve scale: the specimen scatter is 2 %
    shape = pred.copy()
    shape[sl] = pred[sl] * (1 + 0.02 * np.sign(np.sin(2 * math.pi * x / 0.3)))   # +-2 %, period 0.3 strain
    y = P.curves[k].true_stress_Pa
    assert nmad(y, scale[sl]) == pytest.approx(nmad(y, shape[sl]), rel=0.05)
    tid = P.curves[k].test_id
    q_scale = an.heldout_whitened(P, scale)[tid][0]
    q_shape = an.heldout_whitened(P, shape)[tid][0]
    # along u the variance is v_s = 0.02^2: the scale error is one standard deviation, q ~ 1 (measured 0.95)
    assert q_scale == pytest.approx(0.95, abs=0.02)
    # the square wave against 0.8 % correlated over 0.15 and 0.3 % white: q = 223 measured
    assert q_shape == pytest.approx(223.4, rel=0.02) and q_shape > 200 * q_scale


def test_whitened_ratio_of_a_candidate_that_removes_a_shape_error_in_most_groups():
    P, pred, ns, th, an = _analysis()
    groups = {f"g{k}": [c.test_id] for k, c in enumerate(P.curves)}
    base = pred.copy()
    for k in range(len(P.curves)):                      # the baseline misses a shape on every curve
        x = P.curves[k].true_strain
        base[P.slices[k]] = pred[P.slices[k]] * (1 + 0.01 * np.sin(2 * math.pi * x / 0.3))
    cand = pred.copy()                                # the candidate predicts every held-out curve exactly
    ratio, per_group = _whitened_heldout_ratio(P, an, {"groups": groups, "pred": base}, {"pred": cand})
    assert ratio == 0.0 and per_group == [0.0] * 6
    # the candidate halves the shape error: every group ratio is 0.5, and so is the trimmed ratio
    half = pred + 0.5 * (base - pred)
    ratio, per_group = _whitened_heldout_ratio(P, an, {"groups": groups, "pred": base}, {"pred": half})
    assert ratio == pytest.approx(0.5, rel=1e-9) and per_group == pytest.approx([0.5] * 6, rel=1e-9)
