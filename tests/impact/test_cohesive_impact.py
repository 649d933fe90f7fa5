"""The cohesive zone inside the explicit solver: a flat punch pulled off an elastic base (mode I),
the energy account with the fracture energy from the law and the bulk viscosity kept apart, the
cohesive springs in the stable time step, and a bonded 300 m/s BCP impact."""
import numpy as np
import pytest

from impact.cohesive import AdhesionModel, Region
from impact.energy import independent_energy
from impact.materials import LinearElastic
from impact.mesh import cylinder_mesh, substrate_mesh
from impact.solver import Body, ContactSpec, Simulation

R, H = 5e-6, 4e-6
G = 2.0
SOFT = LinearElastic(E=3e9, nu=0.35, rho=1000.0, cp=1350.0)
SILICON = LinearElastic(E=73.1e9, nu=0.17, rho=2200.0)


def punch(velocity, delta_f=0.2e-6, t_end=80e-9, mode="cohesive"):
    adh = AdhesionModel(regions={"I": Region(G, 0.0, 0.0, delta_f), "III": Region(G, 0.0, 0.0, delta_f)},
                        region_rule="I", mode=mode)
    body = cylinder_mesh(R, H, 10, 8, z0=1e-10)
    base = substrate_mesh(R / 10, width=20e-6, height=15e-6, fine_width=8e-6, fine_depth=3e-6, growth=1.3)
    sim = Simulation([Body("particle", body, SOFT, velocity=(0, -velocity)), Body("substrate", base, SILICON)],
                     [ContactSpec("particle", "substrate", friction=0.3, adhesion=adh)], history_every=5)
    sim.run(t_end)
    return sim


@pytest.fixture(scope="module")
def pulled():
    return punch(80.0)


def test_punch_dissipates_gc_times_its_face_area(pulled):
    """The punch bonds on impact, rebounds and tears its whole face off: the fracture energy is G_c
    times the face area pi R^2 (the tributary ring areas of the face nodes sum to it)."""
    sim = pulled
    en = sim.energy()
    h = sim.history_arrays()
    assert h["contact0_failed_nodes"][-1] == 11 and h["contact0_holding_nodes"][-1] == 0
    assert h["particle_vcm_z_m_per_s"][-1] > 0                      # flies off
    assert en.cohesive_dissipated == pytest.approx(G * np.pi * R ** 2, rel=1e-9)
    assert en.cohesive_stored == 0.0
    assert abs(en.cohesive_law_change) < 1e-4 * en.cohesive_dissipated   # constant G_c: measured 2e-5 (trapezoid work)
    assert abs(en.balance_error) < 1e-3                               # measured 2.3e-4
    assert abs(independent_energy(sim).closure_error) < 5e-4          # measured 1.1e-4


def test_bulk_viscosity_is_kept_out_of_the_fracture_energy(pulled):
    """A fracture energy read off the global balance (initial energy - kinetic - elastic -
    hourglass) would include the bulk-viscosity dissipation of the waves the debond releases:
    here it would overstate G_c by > 100 %; the law's own account does not."""
    sim = pulled
    en = sim.energy()
    ie = independent_energy(sim)
    naive = sim.E0 - en.kinetic - ie.elastic - en.hourglass - ie.contact_stored + en.cohesive_dissipated
    assert naive - en.cohesive_dissipated == pytest.approx(en.bulk_viscosity, rel=0.02)
    assert en.bulk_viscosity / en.cohesive_dissipated > 1.0        # measured 1.18


def test_cohesive_springs_enter_the_stable_time_step(monkeypatch):
    """A very stiff bond (perfect bonding, delta_f = 2 nm: K = 4 G_c/delta_f^2 = 2e18 Pa/m) that holds
    the vibrating punch for 20 ns: the solver shortens the step (Gershgorin bound of the springs on
    the slave and master masses) and the run stays stable; at the elements' step it blows up."""
    import impact.solver as solver
    from impact.solver import MeshInversionError
    stiff = punch(20.0, delta_f=2e-9, t_end=20e-9, mode="perfect")
    dt_elem = stiff.dt_safety * float(stiff.dt_elem.min())
    assert stiff.dt < 0.5 * dt_elem                                          # measured 0.23
    assert np.max(np.abs(stiff.history["energy_balance_error"])) < 1e-2      # measured 4.6e-3
    assert stiff.history["contact0_holding_nodes"][-1] == 11
    # negative control: the same run with the cohesive limit ignored
    real = solver.cohesive_contact_kernel

    def no_limit(*args):
        d, n, lim, ncl = real(*args)
        return d, n, 1e300, ncl

    monkeypatch.setattr(solver, "cohesive_contact_kernel", no_limit)
    with pytest.raises(MeshInversionError), pytest.warns(solver.EnergyBalanceWarning):
        punch(20.0, delta_f=2e-9, t_end=20e-9, mode="perfect")   # the balance breaks before the mesh inverts


def test_bonded_300_ms_impact_energy_balance_and_summary():
    """Table 2 particle, Table 3 adhesion, 300 m/s, D_p/30: bonded, the energy balance within 1 %
    (measured 1.7e-5), a positive fracture energy from the law, the interface histories in the
    summary."""
    from impact.runs import run_impact_case
    s = run_impact_case(300.0, None, divisions=30, adhesion="table3")
    sim = s.pop("_sim")
    assert s["outcome"] == "bonded" and s["bonded"] and s["settled_at_s"] < 400e-9
    assert s["max_abs_energy_balance_error"] < 1e-2
    assert abs(sim.energy().balance_error) < 1e-3
    en = s["energy"]
    assert en["cohesive_dissipated"] > 0 and abs(en["cohesive_law_change"]) < 0.05 * en["cohesive_dissipated"]
    assert 0 < s["bonded_area_fraction"] <= 1 and s["bonded_nodes_end"] > 0
    ih = s["interface_history"]
    assert len(ih["time_s"]) == len(ih["mean_T_s_K"]) == len(ih["mean_sep_rate_m_per_s"])
    assert np.nanmax(ih["mean_T_s_K"]) > 300.0
    assert s["gc_latched_J_per_m2"]["nodes"] > 0
