"""The impact test-set loader and the adhesion (G_c) calibration: eq. 19 fit, the root search on
a constant G_c, the least holding G_c of a bonded impact, the CLI."""
import json

import numpy as np
import pytest

from fits.adhesion import SearchSettings, find_gc, fit_eq19, required_gc
from fits.impact_testset import ImpactTarget, ImpactTestSet, load_impact_testset, save_impact_testset
from fits.testset import TestSetError
from impact.cohesive import table3

CHEAP = {"material": "table2", "divisions": 12, "max_time_ns": 200.0}


def _write(tmp_path, text, name="impacts.csv"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_loader_reads_regions_and_optional_columns(tmp_path):
    p = _write(tmp_path, "test_id,velocity_m_per_s,e,bonded,diameter_um,temperature_K,e_std\n"
                         "a,100,0.6,false,15,,0.02\nb,250,,true,,,\nc,400,0.0,yes,,,\nd,550,0.1,0,,313,\n")
    ts = load_impact_testset(p)
    assert [t.region for t in ts] == ["I", "II", "II", "III"]
    assert ts.targets[0].diameter == pytest.approx(15e-6) and ts.targets[0].e_std == 0.02
    assert ts.targets[3].temperature == 313.0 and ts.targets[1].e is None
    back = load_impact_testset(save_impact_testset(ts, tmp_path / "again.csv"))
    assert [(t.test_id, t.velocity, t.e, t.bonded, t.region, t.temperature) for t in back] == \
           [(t.test_id, t.velocity, t.e, t.bonded, t.region, t.temperature) for t in ts]


@pytest.mark.parametrize("body, match", [
    ("velocity_m_per_s,e,bonded\n-5,0.5,false\n", r"row 2, column 'velocity_m_per_s': velocity -5"),
    ("velocity_m_per_s,e,bonded\n100,1.5,false\n", r"row 2, column 'e': value '1.5' outside \[0.0, 1.0\]"),
    ("velocity_m_per_s,e,bonded\n100,0.5,maybe\n", r"row 2, column 'bonded': bonded must be true/false"),
    ("velocity_m_per_s,e,bonded\n100,,false\n", r"row 2, column 'e': a rebound .* needs"),
    ("velocity_m_per_s,bonded\n100,false\n", r"row 1, column 'e': missing column"),
    ("velocity_m_per_s,e,bonded,region\n100,0.5,false,II\n", r"region II contradicts bonded = False"),
    ("velocity_m_per_s,e,bonded\n100,0.5,false\n300,,true\n400,0.3,false\n500,,true\n",
     r"row 4, column 'region': a rebound at 400 m/s lies inside the bonded range"),
    ("test_id,velocity_m_per_s,e,bonded\na,100,0.5,false\na,200,0.4,false\n", r"row 3, column 'test_id': duplicate"),
    ("velocity_m_per_s,e,bonded,diameter_um\n100,0.5,false,0\n", r"column 'diameter_um': value '0' outside"),
    ("velocity_m_per_s,e,bonded\n", "no data rows"),
])
def test_loader_rejects_bad_cells_naming_row_and_column(tmp_path, body, match):
    with pytest.raises(TestSetError, match=match):
        load_impact_testset(_write(tmp_path, body))


def test_fit_eq19_recovers_an_exact_plane_and_reports_the_statistics():
    rng = np.random.default_rng(1)
    T = rng.uniform(295, 340, 8)
    r = rng.uniform(10, 80, 8)
    c = (-40.0, 0.15, 0.6)
    cases = [{"status": "ok", "G_c": c[0] + c[1] * t + c[2] * q + rng.normal(0, 0.2), "T_s_K": t,
              "sep_rate_m_per_s": q, "G_c_std": 0.2} for t, q in zip(T, r)]
    f = fit_eq19(cases)
    assert f["n"] == 8 and f["dof"] == 5 and f["R2"] > 0.99 and f["p_value"] < 1e-3
    for k, truth in zip(("c1", "c2", "c3"), c):
        assert abs(f[k] - truth) < 4 * f[f"{k}_stderr"]
    exact = fit_eq19(cases[:3])
    assert exact["dof"] == 0 and exact["c1_stderr"] is None
    assert "needs at least 3" in fit_eq19(cases[:2])["note"]


def test_root_search_finds_the_generating_constant_gc():
    """A rebound simulated with a constant G_c = 30 J/m^2 (region I, D_p/12): the search returns it."""
    from fits.adhesion import _simulate
    probe = ImpactTarget("p", 150.0, 0.5, False, "I")
    e30 = _simulate(probe, 30.0, "I", table3(), CHEAP)["e"]
    target = ImpactTarget("t", 150.0, e30, False, "I")
    res = find_gc(target, table3(), CHEAP, SearchSettings(e_tol=1e-4))
    assert res["status"] == "ok" and res["G_c"] == pytest.approx(30.0, rel=0.02)
    assert res["G_c_std"] > 0 and res["de_dG"] < 0 and res["T_s_K"] > 290
    assert res["n_simulations"] <= SearchSettings().max_evals


def test_target_above_the_frictional_rebound_is_reported():
    res = find_gc(ImpactTarget("t", 150.0, 0.99, False, "I"), table3(), CHEAP)
    assert res["status"] == "e_above_no_adhesion" and "recalibrate the material" in res["note"]


def test_least_holding_gc_of_a_bonded_impact():
    res = required_gc(ImpactTarget("b", 300.0, None, True, "II"), table3(), CHEAP, SearchSettings(rel_tol=0.05))
    assert res["status"] == "ok" and res["G_c"] > 0
    lo, hi = res["bracket_J_per_m2"]
    assert hi - lo <= 0.05 * hi
    outcomes = {round(ev["G_c"], 6): ev["outcome"] for ev in res["evaluations"]}
    assert outcomes[round(hi, 6)] == "bonded" and outcomes[round(lo, 6)] == "rebound"


def test_cli_fit_adhesion_two_stage(tmp_path, capsys):
    """Three region-I rebounds simulated with a constant G_c (exact plane in T_s, rate) and two
    region-III ones: the CLI writes the table, the fitted law and the per-target CSV."""
    from bcp_cli import main
    from fits.adhesion import _simulate
    rows = ["test_id,velocity_m_per_s,e,bonded,temperature_K"]
    for i, (v, T0) in enumerate(((120.0, 293.0), (160.0, 313.0), (200.0, 333.0))):
        e = _simulate(ImpactTarget("p", v, 0.5, False, "I", temperature=T0), 25.0, "I", table3(), CHEAP)["e"]
        rows.append(f"a{i},{v},{e},false,{T0}")
    rows.append("b,300,,true,")
    p = _write(tmp_path, "\n".join(rows) + "\n")
    rc = main(["fit-adhesion", str(p), "--out", str(tmp_path / "fit"), "--mesh-divisions", "12", "--workers", "1",
               "--max-time-ns", "200", "--no-direct"])
    out = capsys.readouterr().out
    assert rc == 0 and "Region-I" in out and "region II b (300 m/s)" in out
    s = json.loads((tmp_path / "fit" / "eq19_fit.json").read_text())
    gcs = [t["G_c"] for t in s["targets"] if t["region"] == "I"]
    assert np.allclose(gcs, 25.0, rtol=0.03)
    assert (tmp_path / "fit" / "gc_targets.csv").exists() and (tmp_path / "fit" / "report.md").exists()


def test_cli_fit_adhesion_bad_input_is_one_line(tmp_path, capsys):
    from bcp_cli import main
    p = _write(tmp_path, "velocity_m_per_s,e,bonded\n100,2,false\n")
    assert main(["fit-adhesion", str(p), "--out", str(tmp_path / "o")]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "row 2, column 'e'" in err


def test_recovery_of_a_known_region_I_law():
    """Synthetic impacts from a known eq. 19 law (not Table 3; per-node G_c(T_s, rate)) at three
    velocities and two initial temperatures, D_p/12, e with N(0, 0.01) scatter: the direct fit recovers
    c1-c3 within 2.5 standard errors (the full two-region study at D_p/24:
    benchmarks/bench_adhesion.py, docs/calibration.md)."""
    from fits.adhesion import calibrate_adhesion
    from impact.cohesive import AdhesionModel, Region
    from impact.runs import run_impact_case
    truth = (-40.0, 0.15, 0.6)
    law = AdhesionModel(regions={"I": Region(*truth, 0.54e-6), "III": Region(150.0, -0.35, 0.1, 2.86e-6)},
                        region_rule="I")
    rng = np.random.default_rng(7)
    targets = []
    for T0 in (293.0, 333.0):
        for v in (90.0, 140.0, 190.0):
            s = run_impact_case(v, None, adhesion=law, temperature=T0, **{k: CHEAP[k] for k in ("material", "divisions",
                                                                                                  "max_time_ns")})
            s.pop("_sim")
            assert s["outcome"] == "rebound"
            targets.append(ImpactTarget(f"T{T0:.0f}v{v:.0f}", v, s["coefficient_of_restitution"] + rng.normal(0, 0.01),
                                        False, "I", temperature=T0, e_std=0.01))
    import tempfile
    with tempfile.TemporaryDirectory() as d:
        res = calibrate_adhesion(ImpactTestSet("synthetic", None, targets), "table2", d, adhesion=law,
                                 divisions=CHEAP["divisions"], max_time_ns=CHEAP["max_time_ns"], workers=1,
                                 direct_max_nfev=30, progress=None)
    f = res["fits"]["I"]
    assert f["method"] == "direct"
    for k, t in zip(("c1", "c2", "c3"), truth):
        assert f[f"{k}_stderr"] and abs(f[k] - t) < 2.5 * f[f"{k}_stderr"], (k, f[k], f[f"{k}_stderr"])
    assert res["direct"]["I"]["reduced_chi2"] < 5
