"""Accuracy of the error-controlled drivers at their defaults, through yield: every row of a curve
against a 10^4-increment reference (the same driver with fixed increments at 1e4 and 2e4
increments, Richardson-extrapolated: R = 2 y_2e4 - y_1e4), over the whole curve including the
elastic-plastic transition.  Tolerances are ~2-3x what ``benchmarks/bench_drivers.py`` measures
(docs/drivers.md, accuracy table), below the stated accuracy ``drivers.DEFAULT_RTOL`` = 1e-3 of the
peak stress.  The previous default (fixed increments, 1000 per curve) fails the same check, so the
check sees the yield error."""
import numpy as np
import pytest

import bcpmat
from bcpmat import drivers

N_REF = 10000


def _hopkinson(n=60, t_end=100e-6, ramp=10e-6, rate=3e3, unload_from=80e-6):
    t = np.linspace(0.0, t_end, n)
    r = rate * np.clip(t / ramp, 0, 1) * np.clip((unload_from + ramp - t) / ramp, -1, 1)
    return t, np.concatenate([[0.0], np.cumsum(0.5 * (r[1:] + r[:-1]) * np.diff(t))])


SETS = {
    "table2": {},
    "m14": dict(m=14.0),
    "m2_q0_beta0": dict(m=2.0, tau_hat=2e6, q=0.0, beta=0.0),
    "stiff_m8": dict(mu_I=3e9, kappa_I=7e9, tau_hat=30e6, m=8.0),
}

# (set, kind, mode, rate, thermal, strain): measured error of the default (bench_drivers) -> asserted
CASES = {
    ("table2", "uniaxial_stress", "compression", 1e-1, "adiabatic", 1.0): 2.5e-4,   # measured 9.4e-5
    ("table2", "uniaxial_stress", "compression", 1e3, "adiabatic", 1.0): 3.0e-4,    # 1.3e-4
    ("table2", "uniaxial_stress", "compression", 1e5, "isothermal", 1.0): 3.0e-4,   # 1.4e-4
    ("table2", "uniaxial_stress", "tension", 1e-3, "isothermal", 0.6): 3.0e-4,      # 1.1e-4
    ("table2", "uniaxial_strain", "compression", 1e3, "adiabatic", 0.3): 1.0e-4,    # 2.4e-5
    ("table2", "shear", None, 1e-1, "adiabatic", 1.0): 2.5e-4,                      # 8.9e-5
    ("m14", "uniaxial_stress", "compression", 1e-1, "adiabatic", 1.0): 3.0e-4,      # 1.2e-4
    ("m2_q0_beta0", "uniaxial_stress", "compression", 1e3, "adiabatic", 1.0): 4.0e-4,  # 1.5e-4
    ("stiff_m8", "uniaxial_stress", "tension", 1e1, "adiabatic", 0.6): 4.0e-4,      # 1.3e-4
}


def _material(name):
    p = bcpmat.presets.table2()
    return bcpmat.Material(p.replace(**SETS[name]) if SETS[name] else p)


def _run(mat, kind, mode, rate, thermal, strain, **kw):
    if kind == "uniaxial_stress":
        df = drivers.uniaxial_stress(mat, rate, strain, mode, thermal=thermal, **kw)
    elif kind == "uniaxial_strain":
        df = drivers.uniaxial_strain(mat, rate, strain, mode, thermal=thermal, **kw)
    else:
        df = drivers.simple_shear(mat, rate, strain, thermal=thermal, **kw)
        return df["F_12"].to_numpy(), df["sigma_12_MPa"].to_numpy(), df
    return df["true_strain_mag"].to_numpy(), df["true_stress_MPa"].to_numpy(), df


def _reference(mat, case):
    _, kind, mode, rate, thermal, strain = case
    ys = [_run(mat, kind, mode, rate, thermal, strain, n_steps=n, rtol=None)[1] for n in (N_REF, 2 * N_REF)]
    return 2 * ys[1][::2] - ys[0]


@pytest.fixture(scope="module")
def references():
    cache = {}

    def get(case):
        if case not in cache:
            cache[case] = _reference(_material(case[0]), case)
        return cache[case]
    return get


@pytest.mark.parametrize("case", sorted(CASES, key=str), ids=lambda c: f"{c[0]}-{c[1]}-{c[2]}-{c[3]:g}-{c[4][:3]}")
def test_default_within_tolerance_through_yield(case, references):
    """Every row, through the elastic-plastic transition, within the asserted fraction of the peak
    stress of the 1e4-increment reference; the yield region (strain <= 0.1) is where the
    previous scheme was worst."""
    mat = _material(case[0])
    ref = references(case)
    peak = np.max(np.abs(ref))
    # 1000 output rows (the drivers' default for uniaxial; shear's default is 500): every 10th
    # reference row, and 1e4 rows: every reference row, i.e. the dense output between steps too
    for n_rows in (1000, N_REF):
        x, s, df = _run(mat, *case[1:], n_steps=n_rows)
        err = np.abs(s - ref[:: N_REF // n_rows]) / peak
        assert err.max() < CASES[case], (n_rows, err.max(), x[np.argmax(err)])
        assert err[x <= 0.1].max() < CASES[case]
    assert df.attrs["rtol"] == drivers.DEFAULT_RTOL


def test_previous_default_fails_the_same_check(references):
    """Negative control: fixed increments (1000 per curve, the previous default) are 2.3 % off at yield."""
    case = ("table2", "uniaxial_stress", "compression", 1e-1, "adiabatic", 1.0)
    ref = references(case)
    x, s, _ = _run(_material("table2"), *case[1:], n_steps=1000, rtol=None)
    err = np.abs(s - ref[::10]) / np.max(np.abs(ref))
    assert err.max() > 0.02 and x[np.argmax(err)] < 0.02
    assert err[x >= 0.1].max() < 3e-4       # what the tests used to look at


def test_strain_history_against_a_fine_reference():
    """Hopkinson-like record (ramp, plateau at 3e3 1/s, unloading; 60 samples): rows at the record's
    times, within 6e-4 of the peak of a 12000-increment reference (measured 2.65e-4)."""
    mat = _material("table2")
    t, e = _hopkinson()
    df = drivers.strain_history(mat, t, e, "compression")
    assert np.array_equal(df["time_s"].to_numpy(), t)
    ys = [drivers.strain_history(mat, t, e, "compression", rtol=None, max_increment=1.0, min_substeps=m)
          ["true_stress_MPa"].to_numpy()[::m] for m in (200, 400)]
    ref = 2 * ys[1] - ys[0]
    err = np.abs(df["true_stress_MPa"].to_numpy() - ref) / np.max(np.abs(ref))
    assert err.max() < 6e-4, err.max()
    # the previous default (fixed increments, each interval cut to <= 5e-4 strain and >= 4) was 0.57 % off
    old = drivers.strain_history(mat, t, e, "compression", rtol=None)
    err_old = np.abs(np.interp(t, old["time_s"], old["true_stress_MPa"]) - ref) / np.max(np.abs(ref))
    assert err_old.max() > 4e-3
    # unloading at the end: stress magnitude falls from its peak
    assert df["true_stress_MPa_mag"].iloc[-1] < 0.8 * df["true_stress_MPa_mag"].max()


def test_rtol_sets_the_accuracy(references):
    """Tighter rtol, smaller error (roughly proportional), more steps; every error below its rtol."""
    case = ("table2", "uniaxial_stress", "compression", 1e3, "adiabatic", 1.0)
    ref = references(case)
    mat = _material("table2")
    errs, steps = [], []
    for rtol in (1e-2, 1e-3, 1e-4):
        _, s, df = _run(mat, *case[1:], n_steps=1000, rtol=rtol)
        errs.append(np.max(np.abs(s - ref[::10])) / np.max(np.abs(ref)))
        steps.append(df.attrs["steps"])
    assert errs[0] < 1e-2 and errs[1] < 1e-3 and errs[2] < 2e-4, errs   # the 1e-4 run meets the reference's own error
    assert errs[0] > 3 * errs[1] and steps[0] < steps[1] < steps[2], (errs, steps)


def test_output_rows_do_not_set_the_accuracy():
    """n_steps is the output resolution: 20, 400 and 5000 rows give the same curve (to the dense
    output's accuracy) for about the same number of kernel calls."""
    mat = _material("table2")
    runs = {n: drivers.uniaxial_stress(mat, 1e-1, 1.0, n_steps=n) for n in (20, 400, 5000)}
    s = {n: df["true_stress_MPa"].to_numpy() for n, df in runs.items()}
    peak = np.max(np.abs(s[5000]))
    assert np.max(np.abs(s[400][::20] - s[20])) / peak < 2e-4
    assert np.max(np.abs(s[5000][::250] - s[20])) / peak < 2e-4
    calls = [df.attrs["kernel_calls"] for df in runs.values()]
    assert max(calls) < 1.3 * min(calls), calls
    assert all(len(df) == n + 1 for n, df in runs.items())


def test_state_consistency_of_rows(mat):
    """Every row, at step ends and interpolated between them: det Fp = 1, eps_p, w_p and theta
    non-decreasing in monotonic loading, dissipation >= 0, sigma_22 = sigma_33 = 0 to a few
    times the lateral tolerance (1e-8 |sigma_11|), sigma_11 at the prescribed strain."""
    df = drivers.uniaxial_stress(mat, 1e3, 1.0, n_steps=3000, thermal="adiabatic")
    st = np.stack([df[c].to_numpy() for c in ("eps_p", "plastic_work_J_per_m3", "temperature_K")], axis=1)
    assert np.all(np.diff(st, axis=0) >= -1e-12 * np.abs(st).max(axis=0)), np.diff(st, axis=0).min(axis=0)
    assert np.all(df["dissipation_J_per_m3"].to_numpy() >= 0.0)
    assert np.max(np.abs(df["sigma_22_MPa"]) / np.maximum(np.abs(df["sigma_11_MPa"]), 1e-3)) < 1e-7
    assert np.max(np.abs(df["sigma_33_MPa"] - df["sigma_22_MPa"])) < 1e-9
    assert np.allclose(df["true_strain"], -1e3 * df["time_s"], rtol=1e-12, atol=1e-15)
    # Fp is not a frame column: read it from a run of the compiled driver
    t, eps = drivers.constant_rate_path(1e3, 1.0, 3000, "compression")
    n, ns = t.size, mat.n_state
    out = [np.empty((n, 3, 3)), np.empty((n, 3, 3)), np.empty(n), np.empty((n, ns)), np.empty(n),
           np.empty(n, dtype=np.int64), np.empty(n, dtype=np.int64)]
    status, _ = mat.compiled.drive_uniaxial_adaptive(t, eps, drivers.breakpoints(t, eps), True, 293.0,
                                                     mat.init_state(1)[0], mat.vector, True, 1e-8, 1e-3, 30, 1e-3, *out)
    assert status == 0
    fp = out[3][:, [mat.state_index(f"Fp_{i}{j}") for i in (1, 2, 3) for j in (1, 2, 3)]].reshape(n, 3, 3)
    assert np.max(np.abs(np.linalg.det(fp) - 1.0)) < 1e-12
    assert np.array_equal(out[1][:, 0, 0] / 1e6, df["true_stress_MPa"].to_numpy())
    assert out[6].sum() == df["substeps"].sum() == df.attrs["steps"] < 150   # steps span many rows


def test_fixed_increments_are_the_previous_scheme(mat):
    """rtol=None: one backward-Euler increment per row, the compiled drive_uniaxial as before."""
    df = drivers.uniaxial_stress(mat, 1e3, 0.5, n_steps=200, rtol=None)
    t, eps = drivers.constant_rate_path(1e3, 0.5, 200, "compression")
    n, ns = t.size, mat.n_state
    out = [np.empty((n, 3, 3)), np.empty((n, 3, 3)), np.empty(n), np.empty((n, ns)), np.empty(n),
           np.empty(n, dtype=np.int64)]
    mat.compiled.drive_uniaxial(t, eps, True, 293.0, mat.init_state(1)[0], mat.vector, True, 1e-8, 1e-3, 30, *out)
    assert np.array_equal(df["true_stress_MPa"].to_numpy(), out[1][:, 0, 0] / 1e6)
    assert df.attrs["rtol"] is None and np.all(df["substeps"].iloc[1:] == 1)


def test_mixed_driver_error_controlled(mat):
    """The error-controlled mixed driver with sigma_22 = sigma_33 = 0 follows the uniaxial-stress
    driver to 2e-4 of the peak (each within its accuracy; their paths differ between rows: F_11
    linear in time vs exp(rate t)); the stress-controlled components stay at zero."""
    a = drivers.uniaxial_stress(mat, 1e3, 0.5, n_steps=200)
    t = a["time_s"].to_numpy()
    pres = {"11": ("F", a["F_11"].to_numpy()), "22": ("stress", 0.0), "33": ("stress", 0.0)}
    b = drivers.mixed(mat, t, pres)
    peak = np.max(np.abs(a["true_stress_MPa"]))
    assert np.max(np.abs(a["true_stress_MPa"] - b["true_stress_MPa"])) / peak < 2e-4
    assert np.max(np.abs(b["sigma_22_MPa"])) < 1e-6 * peak


def test_failures_are_reported_with_row_time_and_values(table2):
    """Material failure (network N locks) and a lateral Newton that cannot converge (max_iter=1):
    the step is reduced, then a DriverError names the row, its time, F and theta."""
    m = bcpmat.Material(table2.replace(lambda_L_N=1.3))
    with pytest.raises(drivers.DriverError, match="network N reached its locking stretch") as e:
        drivers.uniaxial_stress(m, 1e3, 1.5, n_steps=300)
    assert "increment" in str(e.value) and "t =" in str(e.value) and "theta =" in str(e.value)
    mat = bcpmat.Material(table2)
    with pytest.raises(drivers.DriverError, match="did not converge, also after reducing the step"):
        drivers.uniaxial_stress(mat, 1e3, 0.5, max_iter=1)
    with pytest.raises(drivers.DriverInputError, match="rtol must be None"):
        drivers.uniaxial_stress(mat, 1e3, 0.5, rtol=0.0)


def test_output_strains_are_rows(mat):
    """``at=``: rows exactly at given strains (a measured curve's points), merged with the grid."""
    at = np.array([0.0031, 0.0123, 0.25, 0.5])
    df = drivers.uniaxial_stress(mat, 1e2, 0.5, n_steps=10, at=at)
    x = df["true_strain_mag"].to_numpy()
    assert len(df) == 11 + 2 and np.all(np.diff(x) > 0)
    assert np.all(np.min(np.abs(x[:, None] - at[None, :]), axis=0) < 1e-15)
    with pytest.raises(drivers.DriverInputError, match="outside"):
        drivers.uniaxial_stress(mat, 1e2, 0.5, at=[0.6])


@pytest.mark.parametrize("kind, rate", [("compression", 1e-3), ("compression", 1e3), ("tension", 1e-1),
                                        ("uniaxial_strain", 1e3), ("shear", 1e-1), ("history", 2e3)])
def test_a_first_row_at_a_tiny_strain(mat, kind, rate):
    """A row at strain 1e-12 (stresses ~1e-3 Pa, the size of the Newton solves' absolute tolerance)
    used to make the error control reject every step ("could not meet rtol"); with the local
    tolerance floored at EQ_FLOOR x eq_atol it runs, and every other row is the run without it
    (measured <= 1.0e-4 of the peak; both are within rtol = 1e-3 of the converged answer)."""
    x = np.linspace(0.01, 0.5 if kind != "uniaxial_strain" else 0.3, 20)

    def run(at):
        if kind in ("compression", "tension"):
            return drivers.uniaxial_stress(mat, rate, 0.5, kind, 1, 293.0, "isothermal", at=at)["true_stress_MPa"]
        if kind == "uniaxial_strain":
            return drivers.uniaxial_strain(mat, rate, 0.3, "compression", 1, 293.0, "adiabatic", at=at)["true_stress_MPa"]
        if kind == "shear":
            return drivers.simple_shear(mat, rate, 0.5, 1, 293.0, "adiabatic", at=at)["sigma_12_MPa"]
        return drivers.strain_history(mat, at / rate, at, "compression", 293.0, "adiabatic")["true_stress_MPa"]

    tiny = run(np.concatenate([[1e-12], x])).to_numpy()
    ref = run(x).to_numpy()
    n = x.size
    assert tiny.size == ref.size + 1
    assert np.max(np.abs(tiny[-n:] - ref[-n:])) / np.max(np.abs(ref)) < 3e-4
    # the tiny row itself: linear elastic, |sigma| ~ E 1e-12 with E of order GPa
    assert 1e-10 < abs(tiny[-n - 1]) < 1e-8


def test_a_load_reversal_costs_first_order_steps(mat):
    """docs/drivers.md "Load reversals cost more steps": inside the implicit flow solve eps_p grows
    with the increment, while under reverse flow eq. 8 makes it fall, so the step-doubling estimate
    sees a first-order error on the reversed branch.  Compression to -0.3 then tension to +0.1 at
    1e-3 1/s against a monotonic compression over the same path length (0.7) and rows: measured
    6517 / 542 kernel calls (12x) at the default rtol and 26469 / 1346 (20x) at 1e-4; the ratio
    grows as the tolerance shrinks, the signature of a first-order error (cost ~ 1/rtol instead of
    1/sqrt(rtol)).  When the kernel linearises eps_p consistently this test should fail: then
    update the docs."""
    e = np.concatenate([np.linspace(0.0, -0.3, 31), np.linspace(-0.3, 0.1, 41)[1:]])
    t = np.concatenate([[0.0], np.cumsum(np.abs(np.diff(e))) / 1e-3])
    x = np.linspace(0.0, 0.7, 71)
    ratio = {}
    for r in (1e-3, 1e-4):
        rev = drivers.strain_history(mat, t, e, drivers.CYCLIC, 293.0, "isothermal", rtol=r).attrs["kernel_calls"]
        mono = drivers.strain_history(mat, x / 1e-3, -x, drivers.CYCLIC, 293.0, "isothermal", rtol=r).attrs["kernel_calls"]
        ratio[r] = rev / mono
    assert 8 < ratio[1e-3] < 18 and ratio[1e-4] > 1.3 * ratio[1e-3], ratio
