"""The alpha-LIPIT launch (impact.launch, impact.launch_runs, impact.hyperelastic; docs/impact.md
"Launch"): the membrane's material against bcpmat's driver, the membrane's shock speed against
Rankine-Hugoniot, momentum and energy of a launch, mesh convergence, the hand-off to the impact,
and bad input."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.optimize import brentq

import bcpmat
from bcpmat import drivers
from bcpmat.errors import InputError
from impact.hyperelastic import ArrudaBoyce, pdms_table1
from impact.launch import LaunchError, find_ball_velocity, impact_after_launch, launch_model, launch_summary, run_launch
from impact.mesh import membrane_mesh
from impact.solver import Body, ContactSpec, MeshInversionError, Simulation


# ---------------------------------------------------------------- the membrane's material
@pytest.mark.parametrize("mode,strain", [("tension", 0.25), ("compression", 0.6)])
def test_membrane_material_matches_bcpmat_uniaxial_stress(mode, strain):
    """Table 1 PDMS, exact eight-chain form, against bcpmat's uniaxial-stress driver with the same
    Arruda-Boyce network (network N = PDMS, network I and the flow switched off): at the driver's
    deformation gradients the FE material gives the driver's axial stress and zero lateral stress.
    Two codes, one model: the stretches are the driver's (its own equilibrium iteration), the
    stresses are the FE material's (its own inverse Langevin and stress code)."""
    ab = ArrudaBoyce(2.5e6, 100e6, 1.28, 970.0, form="exact")
    p = bcpmat.presets.table2().replace(mu_N=2.5e6, kappa_N=100e6, lambda_L_N=1.28, mu_I=1e-6, kappa_I=1e-6,
                                        tau_hat=1e15, lambda_L_I=50.0)
    df = drivers.uniaxial_stress(bcpmat.Material(p), 1e-3, strain, mode, n_steps=60, thermal="isothermal")
    F5 = np.column_stack([df.F_22, np.zeros(len(df)), np.zeros(len(df)), df.F_11, df.F_33])
    sig, _, _ = ab.stress(F5)
    peak = np.abs(df.sigma_11_MPa).max() * 1e6
    assert peak > 1e6  # a real stretch: MPa-level stresses
    np.testing.assert_allclose(sig[:, 1], df.sigma_11_MPa * 1e6, atol=2e-3 * peak)
    assert np.abs(sig[:, 0]).max() < 2e-3 * peak and np.abs(sig[:, 3]).max() < 2e-3 * peak


def test_abaqus_form_initial_shear_modulus_by_finite_differences():
    """The Abaqus five-term form's small-strain shear modulus is 1.80 mu for lambda_L = 1.28 (the
    series' coefficients; docs/impact.md): measured by a 1e-5 simple shear."""
    mem = pdms_table1()
    g = 1e-5
    sig, _, _ = mem.stress(np.array([[1.0, g, 0.0, 1.0, 1.0]]))
    G = sig[0, 2] / g
    assert G == pytest.approx(mem.initial_shear_modulus(), rel=1e-4)
    assert G / mem.mu == pytest.approx(1.80, abs=0.01)
    exact = ArrudaBoyce(2.5e6, 100e6, 1.28, 970.0, form="exact")
    sig, _, _ = exact.stress(np.array([[1.0, g, 0.0, 1.0, 1.0]]))
    assert sig[0, 2] / g == pytest.approx(2.5e6, rel=1e-4)


# ---------------------------------------------------------------- the membrane's wave
def _rankine_hugoniot(mem, u):
    """Lagrangian shock speed U and compression J of a uniaxial-strain shock with particle
    velocity jump u: rho0 U u = P_zz(J), u = U (1 - J), P_zz from the material (lambda_r = 1)."""
    def p_zz(J):
        return -mem.stress(np.array([[1.0, 0.0, 0.0, J, 1.0]]))[0][0, 1]
    J = brentq(lambda J: p_zz(J) - mem.rho * u * u / (1.0 - J), 0.2, 1.0 - 1e-9)
    return u / (1.0 - J), J


def test_membrane_shock_speed_matches_rankine_hugoniot():
    """A 80 µm Table 1 membrane moving at 200 m/s onto a rigid wall: the plane shock crosses it at
    the Rankine-Hugoniot speed of the material (411 m/s, faster than the small-strain speed
    331 m/s: the Abaqus Arruda-Boyce bulk term stiffens under compression, J = 0.51 behind the
    front), measured from the arrival times on the axis at 20..79 µm; behind the front the
    material is at rest."""
    mem = pdms_table1()
    V, h = 200.0, 1e-6
    U, J = _rankine_hugoniot(mem, V)
    c0 = math.sqrt((mem.kappa + 4.0 / 3.0 * mem.initial_shear_modulus()) / mem.rho)
    assert U == pytest.approx(410.7, rel=2e-3) and J == pytest.approx(0.513, abs=2e-3)
    assert U > 1.2 * c0
    m = membrane_mesh(h, radius=100e-6, thickness=80e-6, fine_width=100e-6, fine_depth=80e-6, growth=1.0)
    sim = Simulation([Body("membrane", m, mem, velocity=(0.0, -V))],
                     [ContactSpec("membrane", None, z_wall=-0.01 * h)], history_every=5)
    axis = np.flatnonzero(m.nodes[:, 0] == 0.0)
    depths = np.array([20e-6, 40e-6, 60e-6, 79e-6])
    pick = [axis[np.argmin(abs(m.nodes[axis, 1] - z))] for z in depths]
    rec = []
    sim.run(200e-9, stop_when=lambda s: rec.append([s.t] + [s.v_full[p, 1] for p in pick]) and False)
    r = np.array(rec)
    arrival = np.array([r[np.argmax(r[:, k + 1] > -V / 2), 0] for k in range(len(pick))])  # half the jump
    slope = np.polyfit(depths, arrival, 1)[0]
    assert 1.0 / slope == pytest.approx(U, rel=0.01)
    # behind the front (5 ns after arrival at 40 µm, before the reflection) the material is at rest
    i = np.searchsorted(r[:, 0], arrival[1] + 5e-9)
    j = np.searchsorted(r[:, 0], arrival[1] + 25e-9)
    assert np.abs(r[i:j, 2]).max() < 0.1 * V


# ---------------------------------------------------------------- a launch
@pytest.fixture(scope="module")
def coarse_launch():
    sim = launch_model(150.0, divisions=12)
    p0 = float(np.sum(sim.mass * sim.v_full[:, 1]))
    mon = run_launch(sim, 800.0)
    return sim, mon, p0


def test_launch_momentum_and_energy_close(coarse_launch):
    """Ball + membrane + particle: the axial momentum is conserved (no body is held along z; the
    contacts are internal) and the energy account closes within 1 % of the ball's energy."""
    sim, mon, p0 = coarse_launch
    p1 = float(np.sum(sim.mass * sim.v_full[:, 1]))
    assert abs(p1 - p0) < 1e-3 * abs(p0)
    e = sim.energy()
    assert abs(e.balance_error) < 0.01
    h = sim.history_arrays()
    assert np.max(np.abs(h["energy_balance_error"])) < 0.01
    s = launch_summary(sim, mon)
    assert s["separated"] and s["terminal_velocity_m_per_s"] > 150.0
    # the particle's kinetic energy is what the launch gave it: 1/2 m v^2 of its centre of mass, and more
    blk = sim.blocks[sim.body_index("particle")]
    m = sim.mass[blk.n0:blk.n1].sum()
    assert h["particle_KE_J"][-1] >= 0.5 * m * s["terminal_velocity_m_per_s"] ** 2 * (1 - 1e-9)


def test_launch_timelines_and_outputs(coarse_launch):
    """t_ex < t_ac < separation; the wave needs at least the membrane thickness over its fastest
    (shock) speed; R_D is eq. 21 of the particle's extent."""
    sim, mon, _ = coarse_launch
    s = launch_summary(sim, mon)
    assert s["t_ball_contact_s"] < s["t_acceleration_start_s"] < s["t_separation_s"] < s["end_time_s"]
    U, _ = _rankine_hugoniot(pdms_table1(), 150.0 * 2)   # bounded above by a shock twice as strong
    assert s["wave_transit_s"] > 80e-6 / U
    blk = sim.blocks[sim.body_index("particle")]
    x = sim.x[blk.n0:blk.n1]
    assert s["deformation_ratio"] == pytest.approx(1 - (x[:, 1].max() - x[:, 1].min()) / (2 * x[:, 0].max()))
    assert s["launch_duration_s"] == pytest.approx(s["t_separation_s"] - s["t_acceleration_start_s"])


def test_terminal_velocity_converges_with_the_mesh():
    """At one ball velocity the terminal velocity converges under refinement (D_p/12, /18, /27,
    membrane graded from the particle's element size): successive differences shrink and the
    finest two agree within 2 %."""
    v = []
    for div in (12, 18, 27):
        sim = launch_model(150.0, divisions=div)
        s = launch_summary(sim, run_launch(sim, 800.0))
        v.append(s["terminal_velocity_m_per_s"])
    assert abs(v[2] - v[1]) < abs(v[1] - v[0]) + 0.005 * v[2]
    assert abs(v[2] - v[1]) < 0.02 * v[2]


def test_far_boundaries_do_not_reach_the_particle():
    """The membrane's radial edge is far enough: a pad of radius 300 µm instead of the Table 1
    500 µm gives the same launch (the waves reflected at its edge arrive after the particle has
    left: (300 + 300) µm at <= 600 m/s > 1 µs), so the 500 µm pad has margin."""
    out = {}
    for radius in (300e-6, 500e-6):
        sim = launch_model(150.0, divisions=12, membrane_radius=radius)
        s = launch_summary(sim, run_launch(sim))
        out[radius] = s
        assert s["end_time_s"] < 600e-6 / 600.0
    a, b = out[300e-6], out[500e-6]
    # 0.3 % measured: the graded cells outside the fine region differ with the radius
    assert a["terminal_velocity_m_per_s"] == pytest.approx(b["terminal_velocity_m_per_s"], rel=6e-3)


def test_find_ball_velocity_reaches_the_target():
    vb, s, _ = find_ball_velocity(180.0, divisions=12, tol=0.005)
    assert s["terminal_velocity_m_per_s"] == pytest.approx(180.0, rel=0.005)
    assert s["ball_velocity_m_per_s"] == vb


def _fake_launches(monkeypatch, v_of_vb):
    """Replace the launch by a function v_t(V_b) (the root finder's logic alone)."""
    import impact.launch as L
    calls = []
    monkeypatch.setattr(L, "launch_model", lambda vb, **kw: vb)
    monkeypatch.setattr(L, "run_launch", lambda sim, *a, **k: None)

    def summary(vb, mon):
        calls.append(vb)
        return {"separated": True, "terminal_velocity_m_per_s": v_of_vb(vb), "deformation_ratio": 0.0,
                "wall_time_s": 0.0, "ball_velocity_m_per_s": vb}
    monkeypatch.setattr(L, "launch_summary", summary)
    return calls


def test_root_finder_converges_on_a_non_monotone_map(monkeypatch):
    """v_t(V_b) with a dip (a second membrane contact that comes and goes): regula falsi on the
    narrowest sign change still reaches the target."""
    calls = _fake_launches(monkeypatch, lambda vb: 1.6 * vb + 60.0 * math.sin(vb / 7.0))
    vb, s, _ = find_ball_velocity(550.0, tol=0.002)
    assert s["terminal_velocity_m_per_s"] == pytest.approx(550.0, rel=0.002) and len(calls) <= 12


def test_root_finder_reports_a_jump_across_the_target(monkeypatch):
    """v_t jumps from 560 to 760 m/s at V_b = 322 m/s: no ball velocity gives 600 m/s; the error
    says so and names the jump."""
    _fake_launches(monkeypatch, lambda vb: 1.74 * vb if vb < 322.0 else 2.36 * vb)
    with pytest.raises(LaunchError, match=r"jumps from 56\d(\.\d+)? to 7\d\d(\.\d+)? m/s between ball velocities 32[12]"):
        find_ball_velocity(600.0, tol=0.005, max_evals=20)


def test_hand_off_carries_the_whole_state(coarse_launch):
    """The impact model starts with the launched particle: the same velocities, stresses, every
    kernel state variable, eps_p, temperature and plastic work; positions translated rigidly so
    that its lowest point is 0.01 elements above the substrate."""
    lsim, _, _ = coarse_launch
    sim = impact_after_launch(lsim)
    a, b = lsim.blocks[lsim.body_index("particle")], sim.blocks[sim.body_index("particle")]
    np.testing.assert_array_equal(sim.v_full[b.n0:b.n1], lsim.v_full[a.n0:a.n1])
    np.testing.assert_array_equal(b.state, a.state)
    for name in ("sigma", "eps_p", "theta", "plastic_work"):
        np.testing.assert_array_equal(getattr(sim, name)[b.e0:b.e1], getattr(lsim, name)[a.e0:a.e1])
    dx = sim.x[b.n0:b.n1] - lsim.x[a.n0:a.n1]
    np.testing.assert_allclose(dx - dx[0], 0.0, atol=1e-15)
    assert dx[0, 0] == 0.0
    h = a.body.mesh.size
    assert sim.x[b.n0:b.n1, 1].min() == pytest.approx(0.01 * h, rel=1e-9)
    assert sim.config["velocity"] == pytest.approx(-float(np.sum(lsim.mass[a.n0:a.n1] * lsim.v_full[a.n0:a.n1, 1])
                                                          / lsim.mass[a.n0:a.n1].sum()))
    assert sim.events["launch_plastic_work_J"] == pytest.approx(float(lsim.plastic_work[a.e0:a.e1].sum()))


# ---------------------------------------------------------------- bad input
def test_particle_larger_than_membrane_is_rejected():
    with pytest.raises(InputError, match=r"larger than the membrane"):
        launch_model(200.0, diameter=600e-6, divisions=12)
    with pytest.raises(InputError, match=r"thicker than the membrane"):
        launch_model(200.0, diameter=100e-6, divisions=12)
    with pytest.raises(InputError, match=r"membrane thickness must be a positive number"):
        launch_model(200.0, membrane_thickness=-1.0)


def test_unreachable_terminal_velocity_is_a_clear_error():
    """A bracket of ball velocities that cannot give the target: the error names the target, the
    bracket and what was tried."""
    with pytest.raises(LaunchError, match=r"terminal velocity 1500 m/s cannot be reached with a ball velocity in "
                                          r"\[150, 300\] m/s \(tried: "):
        find_ball_velocity(1500.0, divisions=12, bracket=(0.1, 0.2))


@pytest.mark.filterwarnings("ignore::impact.solver.EnergyBalanceWarning")
def test_membrane_inversion_names_body_and_element():
    with pytest.raises(MeshInversionError, match=r"element \d+ \(body 'membrane', local element \d+\)"):
        run_launch(launch_model(3000.0, divisions=12), 50.0)


# ---------------------------------------------------------------- the command line
def test_bcp_launch_writes_the_summary(tmp_path, capsys):
    from bcp_cli import main
    out = tmp_path / "l"
    assert main(["launch", "--ball-velocity", "150", "--mesh-divisions", "12", "--out", str(out)]) == 0
    s = json.loads((out / "summary.json").read_text())
    for key in ("terminal_velocity_m_per_s", "ball_velocity_m_per_s", "deformation_ratio",
                "plastic_dissipation_at_separation_J", "frictional_dissipation_J", "launch_duration_s"):
        assert s[key] is not None
    assert s["ball_velocity_m_per_s"] == 150.0 and s["terminal_velocity_m_per_s"] > 150.0
    for f in ("launch_history.csv", "history.csv", "fields_eps_p.png", "fields_temperature.png",
              "launch_histories.png"):
        assert (out / f).stat().st_size > 0
    assert "launch: ball 150.00 m/s -> particle" in capsys.readouterr().out


def test_bcp_impact_launch_compare_sphere(tmp_path):
    from bcp_cli import main
    out = tmp_path / "li"
    assert main(["impact", "--launch", "--compare-sphere", "--velocity", "200", "--mesh-divisions", "12",
                 "--adhesion", "table3", "--no-vtk", "--no-progress", "--out", str(out)]) == 0
    s = json.loads((out / "summary.json").read_text())
    # the paper's whole sequence: launch -> flight -> impact with the cohesive zone -> an outcome
    assert s["impact"]["outcome"] in ("bonded", "rebound") and s["sphere"]["outcome"] in ("bonded", "rebound")
    assert "cohesive_dissipation_J" in s["impact"]
    assert s["launch"]["terminal_velocity_m_per_s"] == pytest.approx(200.0, rel=0.005)
    assert s["impact"]["impact_velocity_m_per_s"] == pytest.approx(s["launch"]["terminal_velocity_m_per_s"], rel=1e-9)
    assert s["sphere"]["impact_velocity_m_per_s"] == pytest.approx(s["impact"]["impact_velocity_m_per_s"], rel=1e-9)
    for f in ("fig14_eps_p.png", "fig14_temperature.png", "launch/summary.json", "impact/summary.json",
              "sphere/summary.json"):
        assert (out / f).stat().st_size > 0


@pytest.mark.parametrize("argv,msg", [
    (["launch", "--velocity", "-3", "--out", "x"], "--velocity must be a positive number of m/s, got -3.0"),
    (["launch", "--velocity", "100", "--diameter-um", "700", "--out", "x"], "larger than the membrane"),
    (["impact", "--velocity", "100", "--compare-sphere", "--out", "x"], "--compare-sphere needs --launch"),
])
def test_cli_bad_launch_input_is_one_line(tmp_path, capsys, argv, msg, monkeypatch):
    from bcp_cli import main
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 1
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and msg in err
