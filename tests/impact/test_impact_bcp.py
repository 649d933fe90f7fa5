"""BCP particle (bcpmat Table 2 preset, same compiled kernel as the drivers) on the Table 1
silicon substrate at 300 m/s, coarse mesh: energy account, plastic dissipation and heating
(eq. 11), friction heat shared by the bodies (eq. 20), outcome measures; mesh convergence."""
import numpy as np
import pytest

import bcpmat  # noqa: F401  (a broken bcpmat must fail these tests, not skip them)
from impact.materials import BCPMaterial, LinearElastic
from impact.metrics import impact_summary
from impact.models import particle_impact, sphere_on_wall


@pytest.fixture(scope="module")
def bcp300():
    sim = particle_impact(300.0, divisions=20, history_every=10)
    sim.run(60e-9)
    return sim, impact_summary(sim)


def test_bcp_energy_account_closes(bcp300):
    sim, s = bcp300
    en = s["energy"]
    assert s["max_abs_energy_balance_error"] < 5e-4                 # measured 2.3e-4
    # the kinetic energy of the particle went into plastic work, elastic waves and rebound
    assert 0.5 < en["plastic"] / en["initial"] < 0.98               # measured 0.820
    assert en["hourglass"] < 1.5e-3 * en["initial"]                 # measured 6.6e-4
    assert en["bulk_viscosity"] < 0.02 * en["initial"]              # measured 9.3e-3
    assert en["frictional"] > 0
    # separated, so the springs are empty (the field value is 0, test_impact_energy_independent);
    # what remains is contact work held neither by the springs nor by the friction measure
    # mu f_n |slip| (first order in h): measured 8.5e-4
    assert abs(en["contact_stored"]) < 1.5e-3 * en["initial"]


def test_bcp_adiabatic_heating_matches_plastic_work(bcp300):
    """eq. 11: rho cp dT = beta w_p inside the particle (+ half the friction heat)."""
    sim, s = bcp300
    blk = sim.blocks[0]
    sl = slice(blk.e0, blk.e1)
    p = blk.material.params
    heat = np.sum(sim.elem_mass[sl] * p.cp * (sim.theta[sl] - 293.0))
    expected = p.beta * sim.plastic_work[sl].sum() + 0.5 * s["frictional_dissipation_J"]
    # bcpmat heats per reference volume (rho0 cp dT = beta J sigma:Dp dt) and the solver sums the
    # dissipation per current volume times V0 J: the balance closes to round-off (measured 1 - 6e-16)
    assert heat == pytest.approx(expected, rel=1e-9)
    assert s["max_temperature_K"] > 330


def test_substrate_receives_half_the_friction_heat(bcp300):
    """eq. 20 with equal partition: the elastic substrate's heat is exactly half the friction."""
    sim, s = bcp300
    sub = sim.blocks[1]
    sl = slice(sub.e0, sub.e1)
    heat = np.sum(sim.elem_mass[sl] * sim.cp[sl] * (sim.theta[sl] - 293.0))
    assert s["frictional_dissipation_J"] > 0
    assert heat == pytest.approx(0.5 * s["frictional_dissipation_J"], rel=1e-9)


def test_bcp_outcomes_are_physical(bcp300):
    sim, s = bcp300
    assert s["separated"]                                   # no adhesion model: it rebounds
    assert 0.05 < s["coefficient_of_restitution"] < 0.8
    assert s["rebound_velocity_m_per_s"] > 0
    assert 0.4 < s["contact_diameter_over_Dp"] < 1.2
    assert 0.05 < s["deformation_ratio"] < 0.5
    assert 0.1 < s["max_eps_p_history"] < 3
    # paper Fig. 9: average strain rate of order 1e7 1/s during impact
    assert 3e6 < s["mean_strain_rate_during_contact_1_per_s"] < 2e8
    # substrate stays elastic and nearly cold
    sub = sim.blocks[1]
    assert sim.plastic_work[sub.e0:sub.e1].sum() == 0.0


def test_friction_heat_split_equally():
    """Elastic sphere with friction on a rigid wall: the sphere receives half the frictional
    dissipation as heat (eq. 20, eta = 1, equal partition)."""
    mat = LinearElastic(E=3e9, nu=0.35, rho=1000.0, cp=1350.0)
    sim = sphere_on_wall(100.0, 16.4e-6, 20, mat, friction=0.3, history_every=5)
    sim.run(25e-9)
    heat = np.sum(sim.elem_mass * mat.cp * (sim.theta - 293.0))
    assert sim.friction_work > 0
    assert heat == pytest.approx(0.5 * sim.friction_work, rel=1e-9)


@pytest.mark.parametrize("n", [7, 1100])
def test_same_kernel_as_bcpmat_drivers(n):
    """The adapter's parallel loop gives bit-identical results to bcpmat.Material.update: 7 points
    (point kernel only) and 1100 (chunks of 512, a multiple of the block kernel's 32, so every
    point takes the same path as in one serial call)."""
    mat = BCPMaterial()
    rng = np.random.default_rng(3)
    F0 = np.zeros((n, 5))
    F0[:, [0, 3, 4]] = 1.0
    F1 = F0 + rng.normal(0, 0.02, (n, 5)) * np.array([1, 1, 1, 1, 0.3])
    F1[:, 1] = 0.0
    theta = np.full(n, 293.0)
    st = mat.init_state(n)
    a = mat.update(F0, F1, 1e-9, theta, st)
    mat.parallel = False
    b = mat.update(F0, F1, 1e-9, theta, st)
    assert np.array_equal(a.sigma, b.sigma) and np.array_equal(a.state, b.state)
    ref = mat._mat.update(np.stack([np.diag([1.0, 1.0, 1.0])] * n), None or
                          np.array([[[f[0], f[1], 0], [f[2], f[3], 0], [0, 0, f[4]]] for f in F1]),
                          1e-9, theta, st)
    assert np.allclose(a.sigma[:, 0], ref.sigma[:, 0, 0], rtol=0, atol=1e-6)
    assert np.allclose(a.sigma[:, 3], ref.sigma[:, 2, 2], rtol=0, atol=1e-6)


@pytest.fixture(scope="module")
def convergence_runs():
    out = {}
    for divisions in (30, 45, 60):
        sim = particle_impact(300.0, divisions=divisions, history_every=20)
        sim.run(60e-9)
        out[divisions] = impact_summary(sim)
    return out


def test_mesh_convergence_bcp_300(convergence_runs):
    """D_p/30, /45, /60 at 300 m/s, 60 ns (the configuration of ``bench_impact.py --study
    convergence``, whose table docs/impact.md quotes from benchmarks/results/
    impact_convergence.json).  Measured: COR spread 1.29 %, D_c spread 1.19 %, COR changes
    0.0026 then 0.0014, energy balance errors 1.2e-4 / 1.1e-4 / 6.7e-5.  Runs in ~7 s."""
    cor = np.array([convergence_runs[d]["coefficient_of_restitution"] for d in (30, 45, 60)])
    dc = np.array([convergence_runs[d]["contact_diameter_m"] for d in (30, 45, 60)])
    assert np.ptp(cor) / cor[-1] < 0.02
    assert np.ptp(dc) / dc[-1] < 0.02
    assert abs(cor[2] - cor[1]) < 0.75 * abs(cor[1] - cor[0])      # converging (ratio 0.54)
    for s in convergence_runs.values():
        assert s["separated"] and s["max_abs_energy_balance_error"] < 3e-4


def test_mesh_convergence_table_is_the_committed_study(convergence_runs):
    """The table docs/impact.md quotes is benchmarks/results/impact_convergence.json: these runs
    reproduce it (deterministic; the tolerance, 0.3 %, is below the mesh changes of 0.4-0.8 %).
    A change of the results fails here: rerun the study, commit the file and the table."""
    import json
    from pathlib import Path
    path = Path(__file__).resolve().parents[2] / "benchmarks/results/impact_convergence.json"
    rows = {r["divisions"]: r for r in json.loads(path.read_text())["rows"]}
    keys = {"cor": "coefficient_of_restitution", "deformation_ratio": "deformation_ratio",
            "max_eps_p": "max_eps_p_history", "max_T_K": "max_temperature_K",
            "mean_rate_1_per_s": "mean_strain_rate_during_contact_1_per_s"}
    for d, s in convergence_runs.items():
        ref = rows[d]
        for k, sk in keys.items():
            assert s[sk] == pytest.approx(ref[k], rel=3e-3), (d, k)
        assert s["contact_diameter_m"] * 1e6 == pytest.approx(ref["contact_diameter_um"], rel=3e-3)
        assert s["plastic_dissipation_J"] * 1e9 == pytest.approx(ref["plastic_nJ"], rel=3e-3)
        assert s["frictional_dissipation_J"] * 1e9 == pytest.approx(ref["friction_nJ"], rel=0.02)
        assert s["contact_time_s"] * 1e9 == pytest.approx(ref["contact_time_ns"], rel=3e-3)
