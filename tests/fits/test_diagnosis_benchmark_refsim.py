"""The diagnosis benchmark's reference simulator (benchmarks/diagnosis_benchmark/refsim.py: numpy/scipy
only, its own principal-stretch derivation of eqs. 4-11) against bcpmat's drivers, once: the two
independent implementations agree when bcpmat is run with fine fixed increments, and the drivers'
default (error-controlled) accuracy is what benchmarks/results/diagnostics_v2/crosscheck.json records.

Measured (crosscheck.py, largest stress difference over 60 points from strain 0.005, relative to the
curve's peak): 8000 fixed increments 7.4e-5 (1e-1 1/s, 253 K), 9.1e-5 (tension 1e-1 1/s), 1.3e-4
(5e3 1/s adiabatic, also 0.005 K); the drivers' default 2.7e-3, 7.1e-4, 1.3e-4.  Also: the reference's
inverse Langevin and its hidden effects behave as written.
"""
from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

import bcpmat
from bcpmat import drivers

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "benchmarks" / "diagnosis_benchmark"))
import refsim  # noqa: E402

CASES = {  # (mode, rate, T, adiabatic, strain): (fixed 8000 tol, default tol) relative to the peak
    ("compression", 1e-1, 253.0, False, 0.8): (2e-4, 5e-3),
    ("tension", 1e-1, 293.0, False, 0.35): (2e-4, 1.5e-3),
    ("compression", 5e3, 293.0, True, 0.5): (3e-4, 3e-4),
}


@pytest.fixture(scope="module")
def mat():
    return bcpmat.Material(bcpmat.presets.table2())


@pytest.mark.parametrize("case", sorted(CASES))
def test_reference_agrees_with_bcpmat(mat, case):
    mode, rate, T, adi, emax = case
    tol_fixed, tol_default = CASES[case]
    x = np.linspace(0.005, emax, 60)
    s_ref, th_ref, _ = refsim.simulate(refsim.RefMaterial({}), mode, rate, x, T, adi)
    thermal = "adiabatic" if adi else "isothermal"
    for kw, tol in (({"n_steps": 8000}, tol_fixed), ({}, tol_default)):
        df = drivers.uniaxial_stress(mat, rate, emax, mode, temperature=T, thermal=thermal, **kw)
        p = np.interp(x, df["true_strain_mag"], df["true_stress_MPa_mag"]) * 1e6
        diff = np.max(np.abs(p - s_ref)) / s_ref.max()
        assert diff < tol, (kw, diff)
        th = np.interp(x, df["true_strain_mag"], df["temperature_K"])
        assert np.max(np.abs(th - th_ref)) < 0.02


def _reversal(rate):
    """Compression to -0.3, then back into tension to +0.1, at ``rate`` along the path (signed)."""
    e = np.concatenate([np.linspace(0.0, -0.3, 31), np.linspace(-0.3, 0.1, 41)[1:]])
    return np.concatenate([[0.0], np.cumsum(np.abs(np.diff(e))) / rate]), e


@pytest.mark.parametrize("rate, adi, tol_default, tol_fine", [(1e-3, False, 4e-4, 4e-5), (1e3, True, 1e-3, 1e-4)])
def test_a_load_reversal_agrees_with_the_reference(mat, rate, adi, tol_default, tol_fine):
    """The test-set mode ``cyclic`` on a load reversal: ``drivers.strain_history(mode="cyclic")``
    against the reference's own piecewise integration (``refsim.simulate_path``), signed stress at the
    path's 71 points relative to the peak.  Measured: 1.3e-4 (1e-3 1/s, isothermal) and 3.4e-4 (1e3
    1/s, adiabatic, 0.003 K) at the default rtol 1e-3; 1.2e-5 and 3.0e-5 at rtol 1e-4, so the two
    converge to one answer: the reverse flow, the Bauschinger effect of network N and eps_p
    falling as Fp returns towards I (eq. 8) are the same in both."""
    t, e = _reversal(rate)
    s_ref, th_ref = refsim.simulate_path(refsim.RefMaterial({}), t, e, 293.0, adi)
    assert s_ref[30] < 0.0 < s_ref[-1] and s_ref[-1] > 0.5 * np.max(np.abs(s_ref))  # reversed into tensile flow
    thermal = "adiabatic" if adi else "isothermal"
    for kw, tol in (({}, tol_default), ({"rtol": 1e-4}, tol_fine)):
        df = drivers.strain_history(mat, t, e, drivers.CYCLIC, 293.0, thermal, **kw)
        assert np.array_equal(df["time_s"].to_numpy(), t)
        p = df["true_stress_MPa"].to_numpy() * 1e6
        assert np.max(np.abs(p - s_ref)) / np.max(np.abs(s_ref)) < tol, kw
        assert np.max(np.abs(df["temperature_K"].to_numpy() - th_ref)) < 10 * tol


def test_the_reference_path_integration_is_the_constant_rate_one_on_a_monotone_path():
    """``simulate_path`` (piecewise, signed) on a constant-rate compression equals ``simulate``."""
    x = np.linspace(0.0, 0.5, 26)
    for rate, adi in ((1e-3, False), (3e3, True)):
        a, tha = refsim.simulate_path(refsim.RefMaterial({}), x / rate, -x, 293.0, adi)
        b, thb, _ = refsim.simulate(refsim.RefMaterial({}), "compression", rate, x[1:], 293.0, adi)
        np.testing.assert_allclose(-a[1:], b, rtol=1e-6)
        np.testing.assert_allclose(tha[1:], thb, rtol=1e-8)


def test_inverse_langevin_inverts():
    # small argument: L(x) = x/3 - x^3/45 (direct evaluation of coth x - 1/x cancels there)
    assert refsim.inverse_langevin(1e-6) == pytest.approx(3e-6, rel=1e-12)
    for y in (0.01, 0.3, 0.9, 0.999999):
        x = refsim.inverse_langevin(y)
        assert 1 / math.tanh(x) - 1 / x == pytest.approx(y, rel=1e-12)
        assert refsim.inverse_langevin(-y) == -x
    with pytest.raises(ValueError):
        refsim.inverse_langevin(1.0)


def test_hidden_effects_act_where_they_should():
    """Each effect changes what its physics says and nothing else (0.6 strain, Table 2)."""
    x = np.linspace(0.005, 0.5, 20)
    base = refsim.RefMaterial({})

    def run(m, mode="compression", rate=1e-3, T=293.0, adi=False):
        return refsim.simulate(m, mode, rate, x, T, adi)[0]

    # additive pressure term: compression up, tension down, by about alpha * p / tau
    m = refsim.RefMaterial({}, {"pressure_additive": {"alpha_add": 0.2}})
    assert run(m)[-1] > 1.03 * run(base)[-1] and run(m, "tension")[-1] < 0.97 * run(base, "tension")[-1]
    # an Eyring beta process acts at Hopkinson rates only
    m = refsim.RefMaterial({}, {"eyring_beta": {"s_b": 3e6, "log10_gdot_b": 2.0}})
    assert run(m)[-1] == pytest.approx(run(base)[-1], rel=2e-3)
    assert run(m, rate=3e3, adi=True)[-1] > 1.1 * run(base, rate=3e3, adi=True)[-1]
    # network damage lowers the large-strain stress only
    m = refsim.RefMaterial({}, {"mullins_damage": {"D_m": 0.5, "lam_d": 0.2}})
    a, b = run(m), run(base)
    assert a[1] == pytest.approx(b[1], rel=1e-3) and a[-1] < 0.95 * b[-1]


@pytest.mark.parametrize("rate", [1e-4, 1e-1])
def test_rate_network_hardening_scales_network_N_by_its_rate_factor(rate):
    """The supplement's novel effect: mu_N x (1 + d/1e-4)^n_h.  Network N acts in parallel, so the
    uniaxial stress rises by (factor - 1) x network N's deviatoric stress (axial minus lateral) of the
    isochoric stretch, within 0.3 % (the lateral stretch is not exactly isochoric: 0.1 % found)."""
    x = np.array([0.2, 0.4, 0.6])
    n_h = 0.05
    base = refsim.RefMaterial({})
    m = refsim.RefMaterial({}, {"rate_network_hardening": {"n_h": n_h}})
    gain = refsim.simulate(m, "compression", rate, x)[0] - refsim.simulate(base, "compression", rate, x)[0]
    v = base.values
    sN = np.array([refsim.eight_chain((math.exp(-e), math.exp(e / 2), math.exp(e / 2)), v["mu_N"], v["lambda_L_N"],
                                      v["kappa_N"])[0] for e in x])
    expect = ((1.0 + rate / 1e-4) ** n_h - 1.0) * np.abs(sN[:, 0] - sN[:, 1])
    np.testing.assert_allclose(gain, expect, rtol=3e-3)


@pytest.mark.parametrize("mode,rate,adi,emax", [("compression", 1e-3, False, 0.8), ("tension", 1e-3, False, 0.35),
                                                ("compression", 3e3, True, 0.5)])
def test_bcpmat_bowden_jukes_agrees_with_the_reference_additive_pressure_term(mode, rate, adi, emax):
    """The kernel's ``flow_offset`` hook as ``pressure_dependent_flow`` (eq. 6 driven by tau - alpha p)
    against the reference simulator's independent ``pressure_additive`` (same form, alpha = 0.2):
    within the base model's fixed-increment agreement (measured 0.7-1.3e-4 of the peak at 8000
    increments), while the pressure term itself moves the curve by 5-10 % at every rate (measured at
    the end: +8.9 % at 1e-3 1/s and +8.5 % at 3e3 1/s in compression, -7.5 % in tension)."""
    alpha = 0.2
    x = np.linspace(0.005, emax, 60)
    ref = refsim.simulate(refsim.RefMaterial({}, {"pressure_additive": {"alpha_add": alpha}}), mode, rate, x,
                          293.0, adi)[0]
    ref0 = refsim.simulate(refsim.RefMaterial({}), mode, rate, x, 293.0, adi)[0]
    m = bcpmat.Material(bcpmat.presets.table2().with_effect("pressure_dependent_flow", alpha_bj=alpha))
    df = drivers.uniaxial_stress(m, rate, emax, mode, temperature=293.0,
                                 thermal="adiabatic" if adi else "isothermal", n_steps=8000)
    p = np.interp(x, df["true_strain_mag"], df["true_stress_MPa_mag"]) * 1e6
    assert np.max(np.abs(p - ref)) / ref.max() < 2e-4     # measured 0.7-1.3e-4
    shift = ref[-1] / ref0[-1] - 1.0
    assert (0.03 < shift < 0.12) if mode == "compression" else (-0.12 < shift < -0.03)


def test_saturating_pressure_term_is_linear_at_low_and_weaker_at_high_pressure():
    """``pressure_saturating`` (plan final6's hidden pressure form): alpha_s p / (1 + |p|/p_s) is the
    additive term alpha p while p << p_s, and a fraction of it at p ~ p_s."""
    x = np.linspace(0.005, 0.4, 12)
    base = refsim.simulate(refsim.RefMaterial({}), "compression", 1e-3, x)[0]
    lin = refsim.simulate(refsim.RefMaterial({}, {"pressure_additive": {"alpha_add": 0.2}}), "compression", 1e-3, x)[0]
    big = refsim.simulate(refsim.RefMaterial({}, {"pressure_saturating": {"alpha_s": 0.2, "p_s": 1e12}}),
                          "compression", 1e-3, x)[0]
    np.testing.assert_allclose(big, lin, rtol=1e-6)
    # at 1e-3 1/s the pressure is ~1-3 MPa: p_s = 1 MPa keeps a third to a half of the shift
    low = refsim.simulate(refsim.RefMaterial({}, {"pressure_saturating": {"alpha_s": 0.2, "p_s": 1e6}}),
                          "compression", 1e-3, x)[0]
    frac = (low[-1] - base[-1]) / (lin[-1] - base[-1])
    assert 0.2 < frac < 0.6


def test_rate_locking_is_small_where_the_plans_measure_it():
    """docs/diagnostics.md, the seventh final run, "Novel effects": the benchmark's rate locking acts on
    network N (mu_N = 4.2 MPa of Table 2) and on the rate's logarithm, and the plans' Hopkinson records
    end at strain 0.25-0.5: at the top of the plans' range (c_lock = 0.3) it moves a 3e3 1/s adiabatic
    compression curve by 0.6 % at strain 0.45 (1.6 % at 0.6, which no Hopkinson record of the plans
    reaches) and a 1e-3 1/s curve by 0.3 % at 0.6; c_lock = 1 would give 3.6 % at 0.45, 13 % at 0.6."""
    e = np.array([0.45, 0.6])

    def change(rate, c, adiabatic):
        s0 = refsim.simulate(refsim.RefMaterial({}), "compression", rate, e, adiabatic=adiabatic)[0]
        s = refsim.simulate(refsim.RefMaterial({}, {"rate_locking": {"c_lock": c}}), "compression", rate, e,
                            adiabatic=adiabatic)[0]
        return 100 * (s / s0 - 1)

    top = change(3e3, 0.3, True)
    assert 0.5 < top[0] < 0.8 and 1.3 < top[1] < 1.9
    assert 0.2 < change(1e-3, 0.3, False)[1] < 0.4
    far = change(3e3, 1.0, True)
    assert 3.0 < far[0] < 4.2 and 11 < far[1] < 15


def test_rate_hardening_acts_where_the_plans_measure_it():
    """docs/diagnostics.md, "Novel effects" (plan ``final8``): the rate hardening multiplies the flow
    resistance by 1 + H_r eps_p log10(1 + d/1e-4), so it vanishes at yield and at 1e-4 1/s and grows with
    the plastic strain and the log rate.  At the bottom of the plan's range (H_r = 0.03) it moves a Table 2
    compression curve (isothermal to strain 0.8) by 3.4 % at 0.1 1/s and 1.8 % at 1e-2 1/s, a 3e3 1/s
    adiabatic one (to 0.4) by 7.7 %, and a 1e-4 1/s one by 0.14 %; at the top (0.08) by 9.2, 4.8, 20 and
    0.4 %: a rate x strain interaction that no rate sensitivity m and no strain-only hardening can make
    at the quasi-static rates."""
    def change(rate, emax, adiabatic, H):
        e = np.linspace(0.005, emax, 30)
        s0 = refsim.simulate(refsim.RefMaterial({}), "compression", rate, e, adiabatic=adiabatic)[0]
        s = refsim.simulate(refsim.RefMaterial({}, {"rate_hardening": {"H_r": H}}), "compression", rate, e,
                            adiabatic=adiabatic)[0]
        d = 100 * (s / s0 - 1)
        assert abs(d[0]) < 0.05            # at yield (eps_p ~ 0) nothing
        return float(np.max(np.abs(d)))

    assert 3.0 < change(1e-1, 0.8, False, 0.03) < 4.0
    assert 1.5 < change(1e-2, 0.8, False, 0.03) < 2.1
    assert change(1e-4, 0.8, False, 0.03) < 0.3
    assert 6.5 < change(3e3, 0.4, True, 0.03) < 8.7
    assert 8.0 < change(1e-1, 0.8, False, 0.08) < 10.5
