"""The impact-based material calibration (fits.impact_calibration, bcp fit-impact): the new impact
test-set columns, the simulation of one experiment (launch with the ball-velocity cache, sphere),
sensitivities, a recovery of tau_hat and m from four synthetic impacts, the combined fit with
curves, checkpoint/resume, the command line.  Coarse meshes (D_p/12) keep the file under ~60 s."""
import json

import numpy as np
import pytest

import bcpmat
from bcp_cli import main as bcp
from fits.impact_calibration import (ImpactCalibration, ImpactModel, _base_task, sensitivities, simulate_experiment,
                                     synthetic_experiments)
from fits.impact_testset import ImpactTarget, ImpactTestSet, load_impact_testset, save_impact_testset
from fits.testset import TestSetError

P0 = bcpmat.presets.table2()
TRUE = P0.replace(tau_hat=P0.tau_hat * 1.10, m=P0.m * 0.90)
SPHERE = ImpactModel(simulate="sphere", divisions=12)
G = 3e7
AUX = {"S": (P0.tau_hat * G ** (1 / P0.m), 1e7, 1e10)}
EXPR = {"tau_hat": f"S / {G:g}**(1/m)"}


def _write(tmp_path, text, name="impacts.csv"):
    p = tmp_path / name
    p.write_text(text)
    return p


# ----------------------------------------------------------------------------- test-set columns
def test_loader_reads_the_calibration_columns_and_a_profile(tmp_path):
    _write(tmp_path, "r_um,z_um\n4,12\n0,14\n8,7\n", "prof.csv")
    p = _write(tmp_path, "test_id,velocity_m_per_s,e,bonded,R_D_flight,R_D_flight_std,height_um,height_std_um,"
                         "width_um,D_c_um,D_c_std_um,R_D,R_D_std,profile_file,profile_std_um,simulate\n"
                         "a,300,0.3,false,-0.002,0.01,14.1,0.3,16.9,12.8,0.5,0.16,0.02,prof.csv,0.2,sphere\n"
                         "b,400,0.2,false,,,,,,,,,,,,\n")
    ts = load_impact_testset(p)
    a, b = ts.targets
    assert a.R_D_flight == -0.002 and a.R_D_flight_std == 0.01 and a.R_D_std == 0.02
    assert a.height == pytest.approx(14.1e-6) and a.height_std == pytest.approx(0.3e-6)
    assert a.width == pytest.approx(16.9e-6) and a.D_c_std == pytest.approx(0.5e-6) and a.simulate == "sphere"
    assert a.profile_std == pytest.approx(0.2e-6)
    np.testing.assert_allclose(a.profile, [[0, 14e-6], [4e-6, 12e-6], [8e-6, 7e-6]])   # sorted by r
    assert b.height is None and b.profile is None and b.simulate is None and b.extra == {}
    back = load_impact_testset(save_impact_testset(ts, tmp_path / "out" / "again.csv"))
    for f in ("R_D_flight", "R_D_flight_std", "height", "height_std", "width", "D_c_std", "R_D_std", "profile_std",
              "simulate"):
        assert getattr(back.targets[0], f) == pytest.approx(getattr(a, f)) if isinstance(getattr(a, f), float) \
            else getattr(back.targets[0], f) == getattr(a, f)
    np.testing.assert_allclose(back.targets[0].profile, a.profile)


@pytest.mark.parametrize("body, match", [
    ("velocity_m_per_s,e,bonded,height_um\n100,0.5,false,-3\n", r"row 2, column 'height_um': value '-3' outside"),
    ("velocity_m_per_s,e,bonded,width_um,width_std_um\n100,0.5,false,,0.3\n",
     r"row 2, column 'width_std_um': an uncertainty without its value"),
    ("velocity_m_per_s,e,bonded,R_D_flight\n100,0.5,false,1.2\n", r"column 'R_D_flight': value '1.2' outside"),
    ("velocity_m_per_s,e,bonded,simulate\n100,0.5,false,rocket\n", r"row 2, column 'simulate': simulate must be"),
    ("velocity_m_per_s,e,bonded,profile_file\n100,0.5,false,nope.csv\n",
     r"row 2, column 'profile_file': profile file .*nope.csv' not found"),
    ("velocity_m_per_s,e,bonded,D_c_um,D_c_std_um\n100,0.5,false,10,x\n", r"column 'D_c_std_um': not a number"),
])
def test_loader_rejects_bad_calibration_cells(tmp_path, body, match):
    with pytest.raises(TestSetError, match=match):
        load_impact_testset(_write(tmp_path, body))


def test_bad_profile_file_names_its_row_and_column(tmp_path):
    _write(tmp_path, "r_um,z_um\n0,14\n-1,12\n", "prof.csv")
    with pytest.raises(TestSetError, match=r"prof.csv, row 3, column 'r_um': r -1 µm must be >= 0"):
        load_impact_testset(_write(tmp_path, "velocity_m_per_s,e,bonded,profile_file\n100,0.5,false,prof.csv\n"))


# ----------------------------------------------------------------------------- one experiment
def test_launch_model_caches_the_ball_velocity_and_impacts_at_the_measured_velocity():
    """First evaluation: the ball-velocity search (>= 2 launches); second, at another tau_hat, with
    the cached ball velocity: one launch, and the impact at exactly the measured velocity."""
    model = ImpactModel(simulate="launch", divisions=12, ball_tol=0.005)
    t = ImpactTarget("a", 300.0, None, False, "I")
    first = simulate_experiment(_base_task(t, P0, model))
    assert first["error"] is None and first["launches"] >= 2
    assert abs(first["terminal_velocity"] - 300.0) <= 0.005 * 300.0
    second = simulate_experiment(_base_task(t, P0.replace(tau_hat=1.05 * P0.tau_hat), model,
                                            ball_guess=first["ball_velocity"]))
    assert second["launches"] == 1 and second["ball_velocity"] == first["ball_velocity"]
    assert second["impact_velocity"] == pytest.approx(300.0, rel=1e-9)
    # the launch hardly deforms the particle (docs: |R_D| in flight 0.001-0.006 at D_p/12, below the
    # paper's scatter 0.02) and a stiffer flow resistance rebounds more (D_p/12: e 0.325 -> 0.345)
    assert abs(first["R_D_flight"]) < 0.02 and abs(second["R_D_flight"]) < 0.02
    assert 0.30 < first["e"] < 0.35 and 0.01 < second["e"] - first["e"] < 0.03
    sphere = simulate_experiment(_base_task(t, P0, ImpactModel(simulate="sphere", divisions=12)))
    assert sphere["R_D_flight"] is None and abs(sphere["e"] - first["e"]) < 0.005


def test_sensitivities_of_an_undeformed_sphere_impact():
    t = [ImpactTarget("a", 300.0, None, False, "I")]
    s = sensitivities(t, P0, ["tau_hat", "m"], SPHERE, rel_step=0.05).set_index(["target", "parameter"])
    # measured at D_p/12, 300 m/s: de/dln(tau_hat) = 0.40, dlnH/dln(tau_hat) = 0.16, both negative in m
    assert s.loc[("e", "tau_hat"), "d_dlnp"] == pytest.approx(0.40, rel=0.25)
    assert s.loc[("height", "tau_hat"), "relative"] == pytest.approx(0.16, rel=0.3)
    assert s.loc[("e", "m"), "d_dlnp"] < 0 and s.loc[("width", "tau_hat"), "d_dlnp"] < 0


# ----------------------------------------------------------------------------- recovery
@pytest.fixture(scope="module")
def four_impacts():
    return synthetic_experiments(TRUE, [100, 200, 300, 400], SPHERE, seed=4)


def test_recovery_of_tau_hat_and_m_from_four_impacts(four_impacts):
    """tau_hat x 1.1 and m x 0.9 from Table 2, e/D_c/H/W with specimen scatter (seed 4; tolerance
    frozen at 2 standard errors): recovered from the Table 2 start (sphere model, D_p/12)."""
    exps, _ = four_impacts
    cal = ImpactCalibration(exps, P0, ["m"], model=SPHERE, targets=["e", "D_c", "height", "width"], aux=AUX,
                            expr=EXPR, progress=0)
    res = cal.fit()
    P = res.minimizer_result.params
    truth = {"tau_hat": TRUE.tau_hat, "m": TRUE.m, "S": TRUE.tau_hat * G ** (1 / TRUE.m)}
    for n, v in truth.items():
        assert abs(P[n].value - v) <= 2.0 * P[n].stderr, (n, P[n].value, P[n].stderr, v)
    # what four impacts determine: S to ~2 %, m to ~8 %, tau_hat only to ~25 %
    assert P["S"].stderr / P["S"].value < 0.04 and P["m"].stderr / P["m"].value < 0.15
    assert res.nfev <= 40 and res.n_simulations["impacts"] == 4 * res.nfev
    assert set(res.nmad) == {"e", "D_c", "height", "width"} and res.nmad["e"] < 3.0
    assert res.table["z"].abs().max() < 3.5


def test_combined_fit_with_curves_pins_tau_hat(four_impacts, tmp_path):
    """Two synthetic compression curves (1e-3, 1e3 1/s) with the four impacts: tau_hat and m are
    both determined (the impacts alone leave them correlated); outputs written, checkpoint resumes."""
    from fits.synthetic import TestDesign, make_testset
    exps, _ = four_impacts
    curves = make_testset(TRUE, [TestDesign("compression", r, 293.0, 0.5, 40) for r in (1e-3, 1e3)], noise=0.01,
                          seed=4)
    ck = tmp_path / "ck.json"
    cal = ImpactCalibration(exps, P0, ["tau_hat", "m"], model=SPHERE, targets=["e", "D_c", "height", "width"],
                            curves=curves, checkpoint=ck, progress=0)
    res = cal.fit()
    P = res.minimizer_result.params
    for n in ("tau_hat", "m"):
        v = TRUE.all_values()[n]
        assert abs(P[n].value - v) <= 2.0 * P[n].stderr and P[n].stderr / v < 0.05, (n, P[n].value, P[n].stderr)
    assert res.curves is not None and res.curves.set_nmad < 1.5
    res.save(tmp_path / "out", curves)
    summary = json.loads((tmp_path / "out" / "impact_fit_summary.json").read_text())
    assert summary["parameters"]["m"]["value"] == pytest.approx(P["m"].value)
    assert (tmp_path / "out" / "curves" / "fit_summary.json").is_file()
    saved = json.loads(ck.read_text())
    assert saved["values"]["m"] == pytest.approx(P["m"].value, rel=1e-3)
    again = ImpactCalibration(exps, P0, ["tau_hat", "m"], model=SPHERE, targets=["e"], checkpoint=ck, resume=True,
                              progress=0, say=None)
    lp = again.parameters()
    assert lp["m"].value == pytest.approx(saved["values"]["m"]) and lp["tau_hat"].value == pytest.approx(
        saved["values"]["tau_hat"])


def test_profile_target_is_zero_at_the_generating_parameters(tmp_path):
    """A profile simulated with Table 2 is reproduced point by point (residual 0) at Table 2 and
    not at tau_hat x 1.3."""
    t = ImpactTarget("p", 300.0, None, False, "I")
    r = np.linspace(0.0, 9e-6, 7)
    out = simulate_experiment(_base_task(t, P0, SPHERE, profile_r=r))
    z = np.asarray(out["profile_z"])
    assert z[0] == pytest.approx(out["height"]) and np.all(np.diff(z) <= 1e-9)
    t.profile = np.column_stack([r, z])
    cal = ImpactCalibration(ImpactTestSet("p", None, [t]), P0, ["tau_hat"], model=SPHERE, targets=["profile"],
                            progress=0)
    lp = cal.parameters()
    assert np.abs(cal.residual(lp)).max() < 1e-9
    lp["tau_hat"].value = 1.3 * P0.tau_hat
    assert np.abs(cal.residual(lp)).max() > 0.5


# ----------------------------------------------------------------------------- command line
def test_cli_fit_impact_runs_and_reports_bad_input_in_one_line(tmp_path, capsys, four_impacts):
    exps, _ = four_impacts
    f = save_impact_testset(exps, tmp_path / "impacts.csv")
    rc = bcp(["fit-impact", str(f), "--params", "tau_hat", "--simulate", "sphere", "--mesh-divisions", "12",
              "--targets", "e", "height", "--max-nfev", "4", "--out", str(tmp_path / "o")])
    assert rc == 0
    assert (tmp_path / "o" / "parameters.json").is_file() and (tmp_path / "o" / "checkpoint.json").is_file()
    assert "NMAD (eq. 23) per target: e" in capsys.readouterr().out
    bad = _write(tmp_path, "velocity_m_per_s,e,bonded,height_um\n100,0.5,false,abc\n", "bad.csv")
    for argv, match in [
        ([str(bad), "--params", "m"], "bad.csv, row 2, column 'height_um': not a number: 'abc'"),
        ([str(f), "--params", "nope"], "parameter 'nope' is not a parameter of"),
        ([str(f), "--params", "m", "--material", str(tmp_path / "missing.json")], "--material: file"),
        ([str(f), "--params", "m", "--targets", "colour"], "unknown target 'colour'"),
        ([str(f), "--params", "m", "--mesh-divisions", "4"], "--mesh-divisions must be >= 8"),
    ]:
        assert bcp(["fit-impact", *argv, "--out", str(tmp_path / "x")]) == 1
        err = capsys.readouterr().err.strip()
        assert err.startswith("bcp fit-impact: error:") and match in err and "\n" not in err, err


def test_r_d_flight_needs_the_launch_model(four_impacts):
    exps, _ = four_impacts
    exps.targets[0].R_D_flight = 0.001
    try:
        with pytest.raises(ValueError, match="R_D_flight targets need the launch model"):
            ImpactCalibration(exps, P0, ["m"], model=SPHERE)
    finally:
        exps.targets[0].R_D_flight = None
