"""Elastic verification: Hertz impact of a sphere on a rigid plane, 1-D bar on a rigid wall
(contact time 2L/c, rebound speed), energy conservation with deformable-deformable contact.

Tolerances are a small factor (1.3-3x) above the values these configurations measure, which
docs/impact.md quotes (Verification); the study tables there come from
``benchmarks/bench_impact.py --study hertz|bar`` (benchmarks/results/impact_hertz.json, ...)."""
import numpy as np
import pytest
from scipy.integrate import quad

from impact.materials import LinearElastic
from impact.metrics import impact_summary
from impact.models import bar_on_wall, particle_impact, sphere_on_wall

E, NU, RHO = 200e9, 0.3, 7800.0
D = 16.4e-6


def hertz(v, R, Estar, rho):
    m = rho * 4 / 3 * np.pi * R ** 3
    dmax = (15 * m * v ** 2 / (16 * Estar * np.sqrt(R))) ** 0.4
    Fmax = 4 / 3 * Estar * np.sqrt(R) * dmax ** 1.5
    amax = np.sqrt(R * dmax)
    tc = 2 * dmax / v * quad(lambda x: 1 / np.sqrt(1 - x ** 2.5), 0, 1)[0]
    return tc, Fmax, amax


@pytest.fixture(scope="module")
def hertz_run():
    R = D / 2
    Estar = E / (1 - NU ** 2)
    d_over_R = 0.01                                   # small strain, a/R = 0.1
    v = np.sqrt(d_over_R ** 2.5 * Estar / (RHO * 5 * np.pi / 4))
    tc, Fmax, amax = hertz(v, R, Estar, RHO)
    sim = sphere_on_wall(v, D, 80, LinearElastic(E=E, nu=NU, rho=RHO), history_every=2)
    sim.run(1.3 * tc)
    return sim, impact_summary(sim), (tc, Fmax, amax), v


def test_hertz_contact_time_force_radius(hertz_run):
    """Rigid plane, D/80, delta/R = 0.01; measured: contact time +0.32 %, peak force +1.66 %,
    contact radius +3.82 % (systematically above Hertz, see docs)."""
    sim, s, (tc, Fmax, amax), v = hertz_run
    assert s["separated"]
    assert s["contact_time_s"] == pytest.approx(tc, rel=0.01)
    assert s["peak_contact_force_N"] == pytest.approx(Fmax, rel=0.025)
    assert 0.0 < s["contact_diameter_m"] / 2 / amax - 1 < 0.05


def test_hertz_restitution_and_energy(hertz_run):
    """Measured: COR 0.9994, max energy balance error 1.9e-6."""
    sim, s, _, v = hertz_run
    assert 1 - s["coefficient_of_restitution"] < 1.5e-3
    assert s["max_abs_energy_balance_error"] < 5e-6
    assert s["plastic_dissipation_J"] == 0.0


def test_elastic_bar_contact_lasts_2L_over_c():
    """n_z = 160; measured: contact time 2L/c + 1.47 %, rebound speed -1.07 %, peak force
    rho c v A -0.07 %, energy error 2.2e-4."""
    L, a = 10e-3, 0.5e-3
    Eb, rho = 200e9, 8000.0
    mat = LinearElastic(E=Eb, nu=0.0, rho=rho)          # nu = 0: 1-D bar, c = sqrt(E/rho)
    c = np.sqrt(Eb / rho)
    sim = bar_on_wall(10.0, L, a, 2, 160, mat, history_every=1)
    sim.run(1.3 * 2 * L / c)
    s = impact_summary(sim)
    assert s["separated"]
    assert s["contact_time_s"] == pytest.approx(2 * L / c, rel=0.03)
    assert s["rebound_velocity_m_per_s"] == pytest.approx(10.0, rel=0.02)
    # peak force of the 1-D solution: rho c v A
    assert s["peak_contact_force_N"] == pytest.approx(rho * c * 10.0 * np.pi * a ** 2, rel=0.002)
    assert s["max_abs_energy_balance_error"] < 5e-4


def test_energy_conservation_elastic_sphere_on_elastic_substrate():
    """Deformable-deformable penalty contact, all elastic: measured energy balance error
    1.0e-4, hourglass energy 0.16 % of the total."""
    steel = {"kind": "linear_elastic", "E": E, "nu": NU, "rho": RHO}
    sim = particle_impact(30.0, divisions=20, material=steel, friction=0.0,
                          substrate_size=(40e-6, 40e-6), growth=1.25, history_every=5)
    sim.run(12e-9)
    s = impact_summary(sim)
    assert s["peak_contact_force_N"] > 0
    assert s["max_abs_energy_balance_error"] < 3e-4
    en = s["energy"]
    assert en["plastic"] == 0.0 and en["frictional"] == 0.0
    assert en["hourglass"] < 0.004 * en["total"]


def test_hertz_sphere_on_elastic_silicon_substrate():
    """Deformable-deformable contact: steel sphere on the Table 1 silicon block, Hertz with
    1/E* = (1-nu1^2)/E1 + (1-nu2^2)/E2 (the 500 µm block acts as a half-space).  D/60,
    delta/R = 0.01; measured: contact time +2.38 %, peak force -1.08 %, contact radius +2.60 %,
    COR 0.9910 (a little energy leaves as elastic waves), energy error 5.6e-7."""
    E2, nu2 = 73.1e9, 0.17
    R = D / 2
    Estar = 1 / ((1 - NU ** 2) / E + (1 - nu2 ** 2) / E2)
    v = np.sqrt(0.01 ** 2.5 * Estar / (RHO * 5 * np.pi / 4))
    tc, Fmax, amax = hertz(v, R, Estar, RHO)
    steel = {"kind": "linear_elastic", "E": E, "nu": NU, "rho": RHO}
    sim = particle_impact(v, divisions=60, material=steel, friction=0.0, history_every=2,
                          gap_factor=0.001)
    sim.run(1.3 * tc)
    s = impact_summary(sim)
    assert s["separated"]
    assert s["contact_time_s"] == pytest.approx(tc, rel=0.035)
    assert s["peak_contact_force_N"] == pytest.approx(Fmax, rel=0.02)
    assert s["contact_diameter_m"] / 2 == pytest.approx(amax, rel=0.04)
    assert 0.985 < s["coefficient_of_restitution"] < 1.0
    assert s["max_abs_energy_balance_error"] < 1.5e-6
