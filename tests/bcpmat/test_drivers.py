import numpy as np
import pytest

from bcpmat import drivers


def test_mixed_driver_reproduces_uniaxial_stress(mat):
    """Fixed increments (rtol=None) on the same rows: the same increments, so to the Newton tolerances
    (error-controlled: tests/bcpmat/test_drivers_accuracy.py)."""
    ref = drivers.uniaxial_stress(mat, 1e3, 0.5, n_steps=200, rtol=None)
    t = ref["time_s"].to_numpy()
    mix = drivers.mixed(mat, t, {"11": ("F", ref["F_11"].to_numpy()), "22": ("stress", 0.0), "33": ("stress", 0.0)},
                        rtol=None)
    assert np.allclose(mix["true_stress_MPa"], ref["true_stress_MPa"], rtol=1e-6, atol=1e-6)
    assert np.allclose(mix["F_22"], ref["F_22"], rtol=1e-9)
    assert np.max(np.abs(mix["sigma_22_MPa"])) < 1e-6


def test_strain_history_follows_a_measured_record(mat):
    """A Hopkinson-like record: ramp-up of the rate, plateau, unloading; sampled coarsely.  Rows at
    the record's times (error-controlled default; its accuracy: test_drivers_accuracy.py)."""
    t = np.linspace(0, 100e-6, 60)
    rate = 3e3 * np.clip(t / 10e-6, 0, 1) * np.clip((90e-6 - t) / 10e-6, -1, 1)
    eps = np.concatenate([[0], np.cumsum(0.5 * (rate[1:] + rate[:-1]) * np.diff(t))])
    df = drivers.strain_history(mat, t, eps, "compression")
    assert np.array_equal(df["time_s"].to_numpy(), t)
    assert df["true_strain_mag"].iloc[-1] == pytest.approx(eps[-1], rel=1e-12)
    assert df["substeps"].sum() >= len(t) - 1       # every sample where the rate changes ends a step
    # unloading at the end: stress magnitude falls from its peak
    assert df["true_stress_MPa_mag"].iloc[-1] < 0.8 * df["true_stress_MPa_mag"].max()
    # fixed increments (rtol=None): the record is subdivided, first order in the subdivision
    fine = drivers.strain_history(mat, t, eps, "compression", rtol=None, max_increment=5e-5, min_substeps=40)
    coarse = drivers.strain_history(mat, t, eps, "compression", rtol=None, max_increment=2e-3, min_substeps=1)
    dflt = drivers.strain_history(mat, t, eps, "compression", rtol=None)     # <= 5e-4 strain, >= 4 per interval
    s_f = np.interp(t, fine["time_s"], fine["true_stress_MPa"])
    err = [np.max(np.abs(np.interp(t, d["time_s"], d["true_stress_MPa"]) - s_f)) for d in (coarse, dflt)]
    # measured 1.65, 0.48 MPa (0.56 % of the peak)
    assert err[1] < 0.4 * err[0]
    assert err[1] < 0.008 * np.max(np.abs(s_f))


def test_load_unload_relax(mat):
    segs = [{"to": -0.4, "rate": 1e-2}, {"hold": 200.0}, {"to": -0.2, "rate": 1e-2}]
    df = drivers.load_unload_relax(mat, segs, thermal="isothermal")
    hold = df[np.isclose(df["true_strain"], -0.4, rtol=0, atol=1e-12)]
    s = hold["true_stress_MPa_mag"].to_numpy()
    assert np.all(np.diff(s) <= 1e-9)          # relaxation: stress magnitude decreases at fixed strain
    assert s[-1] < 0.9 * s[0]
    assert np.all(np.diff(hold["eps_p"]) >= -1e-12)  # and plastic strain keeps growing
    end = df.iloc[-1]
    assert end["true_stress_MPa"] > hold["true_stress_MPa"].iloc[-1]  # unloading reduces compression


def test_uniaxial_strain_lateral_stress(mat, table2):
    df = drivers.uniaxial_strain(mat, 1e3, 0.3, n_steps=300, thermal="isothermal")
    assert np.allclose(df["F_22"], 1.0) and np.allclose(df["F_33"], 1.0)
    # deviatoric stress limited by flow: lateral stresses are compressive and close to sigma_11
    last = df.iloc[-1]
    assert last["sigma_22_MPa"] < 0 and abs(last["sigma_11_MPa"] - last["sigma_22_MPa"]) < 0.2 * abs(last["sigma_11_MPa"])


def test_tension_and_compression_symmetric_without_pressure_effects(mat):
    c = drivers.uniaxial_stress(mat, 1e2, 0.3, "compression", 300)
    t = drivers.uniaxial_stress(mat, 1e2, 0.3, "tension", 300)
    # small strains: the same magnitude; the eight-chain law makes them differ at large strain
    assert c["true_stress_MPa_mag"].iloc[5] == pytest.approx(t["true_stress_MPa_mag"].iloc[5], rel=3e-3)
    assert c["true_stress_MPa_mag"].iloc[-1] != pytest.approx(t["true_stress_MPa_mag"].iloc[-1], rel=1e-2)
    assert t["true_stress_MPa"].iloc[-1] > 0 > c["true_stress_MPa"].iloc[-1]


def test_strain_history_starting_above_zero_strain_is_loaded_at_its_initial_rate(mat):
    """A record whose first sample is at strain 0.005 (time offset arbitrary, 3 s here): the specimen
    is loaded from 0 at the record's initial rate, so a constant-rate record gives the constant-rate
    curve at every sample, the first included.  Before, the first 0.005 was applied in 1e-6 of the
    record's duration: a viscous network (stress ~ rate) read 138 MPa instead of 37 MPa at the first
    sample (0.93 of the peak off)."""
    from fits.diagnostics.catalogue import get_entry

    visc = type(mat)(get_entry("viscous_network").apply(mat.params, eta_V=3.5e3, n_V=1.5))
    rate = 2e3
    eps = np.linspace(0.005, 0.2, 40)
    t = 3.0 + eps / rate
    for m in (mat, visc):
        rec = drivers.strain_history(m, t, eps, "compression", thermal="adiabatic")
        ref = drivers.uniaxial_stress(m, rate, 0.2, "compression", thermal="adiabatic")
        s_ref = np.interp(eps, ref["true_strain_mag"], ref["true_stress_MPa_mag"])
        s_rec = rec["true_stress_MPa_mag"].to_numpy()[1:]   # the row at strain 0 first
        assert rec["true_strain_mag"].iloc[0] == 0.0
        assert rec["time_s"].iloc[0] == pytest.approx(3.0, abs=1e-12)
        # measured 5.6e-11 (Table 2) and 1.4e-6 (with the viscous network) of the peak
        assert np.max(np.abs(s_rec - s_ref)) < 1e-5 * np.max(s_ref)
    # the old start, written out by hand (zero row 1e-6 of the duration before the first sample)
    t_old = np.concatenate([[t[0] - 1e-6 * (t[-1] - t[0])], t])
    jump = drivers.strain_history(visc, t_old, np.concatenate([[0.0], eps]), "compression", thermal="adiabatic")
    assert jump["true_stress_MPa_mag"].iloc[1] == pytest.approx(138.0, rel=0.01)
    assert s_ref[0] == pytest.approx(37.1, rel=0.01)
