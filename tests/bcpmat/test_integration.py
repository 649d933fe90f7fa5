"""Convergence order under dt refinement, stability over 1e-4..1e8 1/s, adiabatic heating check."""
import numpy as np
import pytest

from bcpmat import drivers


def _stress_at(df, eps):
    return np.interp(eps, df["true_strain_mag"], df["true_stress_MPa_mag"])


def test_convergence_order_backward_euler(mat):
    """Errors at strains that are grid points of every run (no interpolation error)."""
    probe = np.array([0.05, 0.1, 0.3, 0.6, 1.0])

    def at(n):
        df = drivers.uniaxial_stress(mat, 1e3, 1.0, n_steps=n, rtol=None)   # fixed increments: the kernel's order
        return df["true_stress_MPa_mag"].to_numpy()[(probe * n).round().astype(int)]

    ref = at(25600)
    errs = np.array([np.max(np.abs(at(n) - ref)) for n in (200, 400, 800, 1600)])
    orders = np.log2(errs[:-1] / errs[1:])
    # implicit (backward-Euler) exponential map: first order, approached from above as the
    # yield peak gets resolved (measured 1.54, 1.38, 1.26)
    assert np.all(np.diff(orders) < 0), orders
    assert 0.9 < orders[-1] < 1.4, orders
    assert errs[-2] / ref.max() < 5e-4  # 800 increments to strain 1.0 (measured 3.7e-4)


@pytest.mark.parametrize("rate", [1e-4, 1e0, 1e4, 1e6, 1e8])
def test_stable_and_accurate_over_rates(mat, rate):
    """Coarse (100 increments) vs fine (3200) runs agree everywhere: no instability at any rate."""
    coarse = drivers.uniaxial_stress(mat, rate, 1.0, n_steps=100)
    fine = drivers.uniaxial_stress(mat, rate, 1.0, n_steps=3200)
    probe = np.linspace(0.1, 1.0, 10)
    c, f = _stress_at(coarse, probe), _stress_at(fine, probe)
    assert np.all(np.isfinite(coarse["true_stress_MPa"]))
    assert np.max(np.abs(c - f) / f) < 0.03


def test_temperature_rise_equals_integrated_plastic_work(mat, table2, ref):
    """theta - theta0 = beta/(rho0 cp) * integral J sigma_I : Dp dt (eq. 11 per reference volume,
    rho = rho0/J), integrated independently from the output: sigma_I = sigma - sigma_N(F) (eq. 4
    re-derived), Dp_11 dt = d ln(lambda_p) = -d eps_p."""
    v = table2.values
    df = drivers.uniaxial_stress(mat, 5e3, 1.0, n_steps=4000)
    s11 = df["sigma_11_MPa"].to_numpy() * 1e6
    s22 = df["sigma_22_MPa"].to_numpy() * 1e6
    sN = np.array([ref.principal((a, b, b), v["mu_N"], v["lambda_L_N"], v["kappa_N"])
                   for a, b in zip(df["F_11"], df["F_22"])])
    J = df["F_11"].to_numpy() * df["F_22"].to_numpy() ** 2
    dsI = J * ((s11 - sN[:, 0]) - (s22 - sN[:, 1]))     # J (sigma_I,11 - sigma_I,22)
    dlnlp = -np.diff(df["eps_p"].to_numpy())          # compression: ln lambda_p = -eps_p
    wp = np.concatenate([[0.0], np.cumsum(0.5 * (dsI[1:] + dsI[:-1]) * dlnlp)])
    rise = v["beta"] * wp / (v["rho"] * v["cp"])
    got = df["temperature_K"].to_numpy() - 293.0
    assert got[-1] > 40.0
    assert np.max(np.abs(got - rise)) < 0.5
    # isothermal runs do not heat
    iso = drivers.uniaxial_stress(mat, 5e3, 1.0, n_steps=200, thermal="isothermal")
    assert np.all(iso["temperature_K"] == 293.0)
