"""Independent principal-stretch re-derivation of uniaxial stress (scipy solve_ivp + brentq),
compared with the compiled drivers for the Table 2 preset (uniaxial compression to true strain 1,
adiabatic):

* the error-controlled default (``rtol = 1e-3``) over the whole curve, through yield (reference
  points every 5e-4 strain up to 0.05, every 5e-3 after): the largest stress difference relative
  to the peak, and the largest temperature difference, each within about 2-3x of what it measures;
* the fixed-increment scheme (``rtol=None``: one backward-Euler increment per row, what the FE code
  does) with 1000 and 2000 increments after yield (strain >= 0.1): first order, the difference
  halves with the increment (the docs/constitutive.md table quotes these numbers).

The reference integrates y = (ln lambda_p, theta) with Radau:
  F = diag(l1, l2, l2), l1 = exp(-rate t); Fp = diag(lp, lp^-1/2, lp^-1/2); Fe = F Fp^-1;
  l2 solves sigma_22 = 0 (brentq); sigma = sigma_I(Fe) + sigma_N(F) (eqs. 4, 5, 10);
  tau = ||dev sigma_I||, gdot = (tau / (tau_hat f_eps f_theta))^m (eqs. 6-9);
  d ln lp / dt = gdot dev(sigma_I)_11 / tau; d theta / dt = beta/(rho0 cp) J tau gdot (eq. 11,
  per reference volume, J = l1 l2^2).
"""
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from bcpmat import drivers


def _reference(v, ref, rate, strain=1.0, theta0=293.0):
    def stresses(l1, l2, lp):
        sI = ref.principal((l1 / lp, l2 * math.sqrt(lp), l2 * math.sqrt(lp)), v["mu_I"], v["lambda_L_I"], v["kappa_I"])
        sN = ref.principal((l1, l2, l2), v["mu_N"], v["lambda_L_N"], v["kappa_N"])
        return sI, sN

    def lateral(l1, lp):
        f = lambda l2: sum(x[1] for x in stresses(l1, l2, lp))
        guess = l1 ** -0.5
        return brentq(f, 0.9 * guess, 1.1 * guess, xtol=1e-15, rtol=1e-14)

    def rhs(t, y):
        lnlp, th = y
        lp = math.exp(lnlp)
        l1 = math.exp(-rate * t)
        l2 = lateral(l1, lp)
        sI, _ = stresses(l1, l2, lp)
        dev = sI - sI.mean()
        tau = math.sqrt((dev ** 2).sum())
        eps = abs(lnlp)
        fe = 0.5 * (v["f1"] + (1 - v["f1"]) * math.exp(-eps / v["e1"]) + v["f2"] + (1 - v["f2"]) * math.exp(-eps / v["e2"]))
        ft = max(1 + v["q"] * (th - v["theta0"]) / v["theta0"], v["f_theta_min"])
        gd = v["gdot0"] * (tau / (v["tau_hat"] * fe * ft)) ** v["m"]
        J = l1 * l2 * l2
        return [gd * dev[0] / tau if tau > 0 else 0.0, v["beta"] * J / (v["rho"] * v["cp"]) * tau * gd]

    t_end = strain / rate
    # every 5e-3 strain, and every 5e-4 through yield (strain <= 0.05)
    ts = np.unique(np.concatenate([np.linspace(0, t_end, 201), np.linspace(0, 0.05 * t_end / strain, 101)]))
    sol = solve_ivp(rhs, (0, t_end), [0.0, theta0], method="Radau", t_eval=ts, rtol=1e-9,
                    atol=[1e-12, 1e-9], first_step=1e-7 * t_end, max_step=t_end / 100)
    assert sol.success
    out = []
    for t, (lnlp, th) in zip(sol.t, sol.y.T):
        l1 = math.exp(-rate * t)
        l2 = lateral(l1, math.exp(lnlp))
        sI, sN = stresses(l1, l2, math.exp(lnlp))
        out.append((rate * t, -(sI[0] + sN[0]) / 1e6, th))
    return np.array(out)


_CACHE = {}


def _ivp(table2, ref, rate):
    if rate not in _CACHE:
        _CACHE[rate] = _reference(table2.values, ref, rate)
    return _CACHE[rate]


# error-controlled default: rate -> (stress / peak, temperature K) asserted; measured over the
# whole curve (in the yield region, strain <= 0.05): 1e-3: 1.0e-4 (4.3e-5), 0.0026 K;
# 1e3: 1.3e-4 (1.3e-4), 0.0057 K; 5e3: 1.3e-4 (1.3e-4), 0.0062 K; 1e5: 1.4e-4 (4.0e-5), 0.0073 K
DEFAULT = {1e-3: (3e-4, 0.008), 1e3: (3e-4, 0.015), 5e3: (3e-4, 0.015), 1e5: (3e-4, 0.02)}


@pytest.mark.parametrize("rate", sorted(DEFAULT))
def test_default_matches_independent_ivp_through_yield(mat, table2, ref, rate):
    r = _ivp(table2, ref, rate)
    df = drivers.uniaxial_stress(mat, rate, 1.0, thermal="adiabatic", at=r[:, 0])
    s = np.interp(r[:, 0], df["true_strain_mag"], df["true_stress_MPa_mag"])   # rows at r[:, 0]
    th = np.interp(r[:, 0], df["true_strain_mag"], df["temperature_K"])
    peak = r[:, 1].max()
    err = np.abs(s - r[:, 1]) / peak
    tol_s, tol_T = DEFAULT[rate]
    assert err.max() < tol_s, (err.max(), r[np.argmax(err), 0])
    assert err[r[:, 0] <= 0.05].max() < tol_s           # the yield region, every 5e-4 strain
    assert np.max(np.abs(th - r[:, 2])) < tol_T, np.max(np.abs(th - r[:, 2]))


# fixed increments: rate (1/s): final temperature of the reference (K) and, per number of
# increments, the tolerances (relative stress after yield, temperature K); measured
# (docs/constitutive.md):
#   1e-3: 295.33 K; 1000: 2.7e-6, 0.0009 K; 2000: 1.4e-6, 0.0004 K
#   1e3:  323.23 K; 1000: 6.3e-5, 0.0126 K; 2000: 3.2e-5, 0.0063 K
#   5e3:  333.25 K; 1000: 9.5e-5, 0.0173 K; 2000: 4.8e-5, 0.0087 K
#   1e5:  360.51 K; 1000: 5.3e-4, 0.0315 K; 2000: 2.6e-4, 0.0158 K
CASES = {1e-3: (295.33, {1000: (6e-6, 0.002), 2000: (3e-6, 0.001)}),
         1e3: (323.23, {1000: (1.2e-4, 0.025), 2000: (6e-5, 0.012)}),
         5e3: (333.25, {1000: (1.8e-4, 0.035), 2000: (9e-5, 0.018)}),
         1e5: (360.51, {1000: (1.0e-3, 0.06), 2000: (5e-4, 0.03)})}


@pytest.mark.parametrize("rate", sorted(CASES))
def test_fixed_increments_match_independent_ivp(mat, table2, ref, rate):
    r = _ivp(table2, ref, rate)
    T_final, tolerances = CASES[rate]
    assert r[-1, 2] == pytest.approx(T_final, abs=0.02)
    errors = {}
    for n_steps, (tol_s, tol_T) in tolerances.items():
        df = drivers.uniaxial_stress(mat, rate, 1.0, n_steps=n_steps, thermal="adiabatic", rtol=None)
        s = np.interp(r[:, 0], df["true_strain_mag"], df["true_stress_MPa_mag"])
        th = np.interp(r[:, 0], df["true_strain_mag"], df["temperature_K"])
        after_yield = r[:, 0] >= 0.1
        rel = np.abs(s - r[:, 1])[after_yield] / r[after_yield, 1]
        errors[n_steps] = rel.max()
        assert rel.max() < tol_s, (n_steps, rel.max())
        assert np.max(np.abs(th - r[:, 2])) < tol_T, (n_steps, np.max(np.abs(th - r[:, 2])))
    # first order: twice the increments, half the difference (measured ratios 1.93-2.07)
    assert 1.7 < errors[1000] / errors[2000] < 2.3
