"""The linear harness of the noise and lack-of-fit tests (test_diagnostics_noise.py,
test_diagnostics_lof.py): smooth synthetic curves whose "model" is the truth, so a residual drawn from
a known noise model tests the statistics alone (no material simulations)."""
from __future__ import annotations

import math

import numpy as np

from bcpmat.presets import table2
from fits.diagnostics.problem import ModelEval, Problem
from fits.testset import Curve, TestSet

TRUE = {"v_s": 0.02 ** 2, "v_cor": 0.008 ** 2, "ell": 0.15, "v_tr": 0.0, "v_w": 0.003 ** 2}


def curves(n_curves=6, n_pts=30, rates=None):
    rates = rates or [10 ** (-3 + 6 * k / max(n_curves - 1, 1)) for k in range(n_curves)]
    out = []
    for k, r in enumerate(rates):
        x = np.linspace(0.01, 0.6, n_pts)
        p = 50e6 * (1 - np.exp(-x / 0.03)) * (1 + 0.5 * x) * (1 + 0.1 * math.log10(r / 1e-3))
        out.append(Curve(f"c{k}", "compression", r, 293.0, "isothermal", x, p))
    return TestSet("noise", None, out)


def problem(ts):
    P = Problem(ts)
    pred = P.y.copy()            # the "model" is the truth; the data get the noise
    J = np.column_stack([pred, pred * np.concatenate([c.true_strain for c in ts])])  # scale, slope
    return P, pred, J


def theta(ns, d):
    th = [d["v_s"], d["v_cor"], math.log(d["ell"])]
    th += [d.get("v_tr", 0.0) or 1e-12 for _ in ns.classes]
    th += [d["v_w"] for _ in ns.wclasses]
    return ns.project(th)


def noisy_eval(P, pred, J, r_noise):
    """A ModelEval whose residual is r_noise (data = pred - r_noise * scale)."""
    P.y = pred - r_noise * P.scale
    r = P.relres(pred)
    return ModelEval("truth", table2(), ["mu_I", "tau_hat"], pred, r, J, 0.0)
