"""Independent energy check (impact.energy.independent_energy): kinetic energy + stored elastic
energy computed from the deformation (St Venant-Kirchhoff for the linear elastic bodies, the
eight-chain networks on F and on Fe = F Fp^-1 for the bcpmat particle) + the dissipations,
against the initial kinetic energy.  Unlike the solver's balance (work of the nodal forces) it
sees a stress that is not the derivative of the material's stored energy: the negative controls
evaluate the stored energy with moduli 5 % off and must fail the closure.

Measured (numbers in docs/impact.md, Verification): elastic steel sphere on the silicon block,
D/40, delta/R = 0.01: |closure| <= 9.9e-5 during contact, 2.9e-6 after separation; substrate
(particle) moduli x 1.05: 3.4e-2 (1.1e-2) at the largest compression.  BCP 300 m/s, D/20:
closure -3.8e-3 after separation (D/30: -2.4e-3, first order in h: the kernel's end-of-step
dissipation and the contact's friction/penalty bookkeeping), moduli x 1.05: up to +1.1e-2.
"""
import numpy as np
import pytest
from scipy.integrate import quad

import bcpmat
from impact.element import svk_stress
from impact.energy import eight_chain_energy, full_F, independent_energy, stored_energy_density, \
    svk_energy
from impact.materials import BCPMaterial, LinearElastic, silicon_table1
from impact.models import particle_impact

E, NU, RHO, D = 200e9, 0.3, 7800.0, 16.4e-6
TOL_ELASTIC = 2.5e-4        # measured 9.9e-5 (largest, at the largest compression)
TOL_BCP = 6e-3              # measured 3.8e-3 (after separation, D/20)


def _cauchy_from_energy(W, F5, h):
    """Compact Cauchy stress s4 from a stored-energy function of compact F5 by central
    differences: P = dW/dF, sigma = P F^T / J."""
    n = F5.shape[0]
    P5 = np.zeros((n, 5))
    for j in range(5):
        Fp, Fm = F5.copy(), F5.copy()
        Fp[:, j] += h
        Fm[:, j] -= h
        P5[:, j] = (W(Fp) - W(Fm)) / (2 * h)
    F = full_F(F5)
    S = full_F(P5) @ np.transpose(F, (0, 2, 1)) / np.linalg.det(F)[:, None, None]
    return np.stack([S[:, 0, 0], S[:, 1, 1], 0.5 * (S[:, 0, 1] + S[:, 1, 0]), S[:, 2, 2]], 1)


def test_eight_chain_energy_derivative_is_the_kernel_stress():
    """dW/dF of network N + network I reproduces bcpmat's stress with the flow switched off
    (tau_hat = 1e15 Pa) on random 3-D F: measured 1.1e-8 relative (finite differences)."""
    p = bcpmat.presets.table2().replace(tau_hat=1e15)
    mat = bcpmat.Material(p)
    v = p.values
    rng = np.random.default_rng(1)
    F = np.eye(3) + rng.normal(0, 0.15, (50, 3, 3))
    F = F[np.linalg.det(F) > 0.5]
    n = F.shape[0]

    def W(F):
        return (eight_chain_energy(F, v["mu_N"], v["lambda_L_N"], v["kappa_N"])
                + eight_chain_energy(F, v["mu_I"], v["lambda_L_I"], v["kappa_I"]))

    P = np.zeros((n, 3, 3))
    h = 1e-6
    for i in range(3):
        for j in range(3):
            Fp, Fm = F.copy(), F.copy()
            Fp[:, i, j] += h
            Fm[:, i, j] -= h
            P[:, i, j] = (W(Fp) - W(Fm)) / (2 * h)
    sig_w = P @ np.transpose(F, (0, 2, 1)) / np.linalg.det(F)[:, None, None]
    out = mat.update(np.broadcast_to(np.eye(3), (n, 3, 3)), F, 1e-6, np.full(n, 293.0),
                     mat.init_state(n))
    err = np.max(np.abs(sig_w - out.sigma), axis=(1, 2)) / np.max(np.abs(out.sigma), axis=(1, 2))
    assert err.max() < 3e-8
    assert W(np.eye(3)[None])[0] == 0.0


def test_stored_energy_derivative_at_plastic_states():
    """With flow: after a 30-increment axisymmetric path (eps_p up to 0.72), d/dF of
    W_N(F) + W_I(F Fp^-1) at the stored Fp is the kernel's stress: measured 1.1e-7."""
    mat = BCPMaterial()
    rng = np.random.default_rng(2)
    n = 40
    G = rng.normal(0, 0.25, (n, 5)) * np.array([1, 1, 1, 1, 0.5])
    F0 = np.tile([1.0, 0.0, 0.0, 1.0, 1.0], (n, 1))
    st, th = mat.init_state(n), np.full(n, 293.0)
    for k in range(30):
        r = mat.update(F0 + G * k / 30, F0 + G * (k + 1) / 30, 1e-9, th, st)
        st, th = r.state, r.theta
    assert r.eps_p.max() > 0.5
    s4 = _cauchy_from_energy(lambda F5: stored_energy_density(mat, F5, st), F0 + G, 1e-7)
    err = np.max(np.abs(s4 - r.sigma), 1) / np.max(np.abs(r.sigma), 1)
    assert err.max() < 3e-7


def test_svk_energy_derivative_is_the_element_stress():
    lam, mu = 1e11, 8e10
    rng = np.random.default_rng(4)
    F5 = np.array([1.0, 0.0, 0.0, 1.0, 1.0]) + rng.normal(0, 0.05, (30, 5))
    s4 = _cauchy_from_energy(lambda F: svk_energy(full_F(F), lam, mu), F5, 1e-7)
    ref = np.array([svk_stress(*f, lam, mu) for f in F5])      # (s_rr, s_zz, s_rz, s_tt)
    assert np.max(np.abs(s4 - ref)) < 1e-6 * np.max(np.abs(ref))


def _run_sampled(sim, t_end, times, controls=None):
    """Run to ``t_end``; at the first history step past each of ``times`` record the independent
    energy (and the closure with each control's materials).  Sampled from ``stop_when``, which
    never stops the run: every step keeps the solver's own step size (a run ended at each time
    would shorten a step there)."""
    times = sorted(times)
    controls = controls or {}
    out = []

    def cb(sim):
        if times and sim.t >= times[0]:
            times.pop(0)
            out.append({"t": sim.t, "ie": independent_energy(sim), "solver": sim.energy(),
                        **{k: independent_energy(sim, m).closure_error
                           for k, m in controls.items()}})
        return False
    sim.run(t_end, stop_when=cb)
    return sim, out


def _closure_within(out, n, tol):
    """All ``n`` samples close within ``tol``; returns the last sample's energies."""
    assert len(out) == n
    closure = np.array([o["ie"].closure_error for o in out])
    assert np.all(np.abs(closure) < tol), closure
    return out[-1]["ie"]


@pytest.fixture(scope="module")
def hertz_silicon():
    """Elastic steel sphere on the Table 1 silicon block (mu = 0), D/40, delta/R = 0.01."""
    E2, nu2 = 73.1e9, 0.17
    Estar = 1 / ((1 - NU ** 2) / E + (1 - nu2 ** 2) / E2)
    v = np.sqrt(0.01 ** 2.5 * Estar / (RHO * 5 * np.pi / 4))
    m = RHO * np.pi / 6 * D ** 3
    dmax = (15 * m * v ** 2 / (16 * Estar * np.sqrt(D / 2))) ** 0.4
    tc = 2 * dmax / v * quad(lambda x: 1 / np.sqrt(1 - x ** 2.5), 0, 1)[0]
    sim = particle_impact(v, divisions=40, material={"kind": "linear_elastic", "E": E, "nu": NU,
                                                     "rho": RHO},
                          friction=0.0, history_every=2, gap_factor=0.001)
    si = silicon_table1()
    controls = {"substrate_x1.05": {"substrate": LinearElastic(E=1.05 * si.E, nu=si.nu,
                                                               rho=si.rho, cp=si.cp)},
                "particle_x1.05": {"particle": LinearElastic(E=1.05 * E, nu=NU, rho=RHO)}}
    return _run_sampled(sim, 1.3 * tc, [f * tc for f in (0.1, 0.25, 0.5, 0.75, 1.0, 1.29)],
                        controls)


def test_independent_energy_closes_elastic_hertz_on_silicon(hertz_silicon):
    sim, out = hertz_silicon
    last = _closure_within(out, 6, TOL_ELASTIC)
    # after separation: no plastic work, the springs are empty, almost all energy is kinetic
    assert sim.history["contact0_normal_force_N"][-1] == 0.0
    assert last.plastic == 0.0 and last.contact_stored == 0.0 and last.kinetic > 0.99 * last.initial
    assert abs(last.closure_error) < 1e-5                         # measured 2.9e-6
    # largest compression: most of the energy is stored elastically, the check sees it
    mid = out[2]["ie"]
    assert mid.elastic > 0.85 * mid.initial and mid.kinetic < 0.02 * mid.initial


def test_negative_control_elastic_wrong_moduli_fail(hertz_silicon):
    """The same fields evaluated with 5 % stiffer moduli (as if the run's stress were 5 % off):
    the closure fails by far at the largest compression (measured 3.4e-2 / 1.1e-2)."""
    _, out = hertz_silicon
    for key in ("substrate_x1.05", "particle_x1.05"):
        worst = max(abs(o[key]) for o in out)
        assert worst > 10 * TOL_ELASTIC, (key, worst)


BCP_TIMES = [t * 1e-9 for t in (2, 5, 8, 12, 16, 20, 24, 30, 40, 59)]    # contact ends ~24 ns


@pytest.fixture(scope="module")
def bcp300():
    """BCP (Table 2) at 300 m/s on silicon, D/20, 60 ns (as in test_impact_bcp.py)."""
    sim = particle_impact(300.0, divisions=20, history_every=10)
    p = sim.blocks[0].material.params
    wrong = BCPMaterial(p.replace(**{k: 1.05 * p.values[k]
                                     for k in ("mu_I", "kappa_I", "mu_N", "kappa_N")}))
    return _run_sampled(sim, 60e-9, BCP_TIMES, {"moduli_x1.05": {"particle": wrong}})


def test_independent_energy_closes_bcp_300(bcp300):
    sim, out = bcp300
    last = _closure_within(out, 10, TOL_BCP)
    assert last.plastic > 0.8 * last.initial and last.contact_stored == 0.0    # separated
    # the part of the closure error that is not discretisation would not shrink with h:
    # D/30 has 0.63 of D/20's (h ratio 0.67; measured -2.38e-3 against -3.78e-3)
    _, out30 = _run_sampled(particle_impact(300.0, divisions=30, history_every=10), 60e-9,
                            BCP_TIMES)
    ratio = out30[-1]["ie"].closure_error / last.closure_error
    assert 0.5 < ratio < 0.75, ratio


def test_negative_control_bcp_wrong_moduli_fail(bcp300):
    """Network moduli x 1.05 in the energy (= a stress 5 % off the stored energy's derivative):
    the closure leaves the tolerance during contact (measured up to +1.1e-2)."""
    _, out = bcp300
    worst = max(abs(o["moduli_x1.05"]) for o in out)
    assert worst > TOL_BCP, worst
