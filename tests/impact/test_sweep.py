"""Velocity sweeps: the bonding window, parallel executors (a real Dask LocalCluster), resume after
an interruption, a failed run recorded while the others go on, bad input."""
import csv
import json

import pytest

from bcpmat.errors import InputError
from impact.sweep import bonding_window, parse_velocities, run_sweep

# a coarse, cheap model: the Table 2 particle at D_p/12 with the Table 3 adhesion
FAST = dict(adhesion="table3", divisions=12, max_time_ns=200.0, figures=False, progress=None)


def test_parse_velocities():
    assert parse_velocities("50:600:25")[:3] == [50.0, 75.0, 100.0]
    assert len(parse_velocities("50:600:25")) == 23 and parse_velocities("50:600:25")[-1] == 600.0
    assert parse_velocities("300, 100,500") == [100.0, 300.0, 500.0]
    for bad, match in (("", "empty"), ("600:50:25", "START <= STOP"), ("50:600:0", "STEP > 0"),
                       ("a:b:c", "not START:STOP:STEP"), ("100,-5", "positive"), ("1:2", "not START")):
        with pytest.raises(InputError, match=match):
            parse_velocities(bad)


def test_bonding_window_from_rows():
    rows = {v: {"status": "ok", "bonded": b} for v, b in
            ((100, False), (150, False), (200, True), (400, True), (500, False))}
    w = bonding_window(rows)
    assert w["v_c1_m_per_s"] == 175.0 and w["v_c1_uncertainty_m_per_s"] == 25.0
    assert w["v_c2_m_per_s"] == 450.0 and w["v_c2_uncertainty_m_per_s"] == 50.0
    assert w["bonded_velocities_m_per_s"] == [200, 400]
    assert bonding_window({100: {"status": "ok", "bonded": False}})["notes"][0].startswith("no velocity bonded")


@pytest.fixture(scope="module")
def sweep(tmp_path_factory):
    out = tmp_path_factory.mktemp("sweep")
    res = run_sweep([150.0, 450.0], out, workers=1, refine_steps=1, **FAST)
    return out, res


def test_sweep_outputs_and_refinement(sweep):
    out, res = sweep
    rows = list(csv.DictReader(open(out / "sweep.csv")))
    assert [float(r["velocity_m_per_s"]) for r in rows] == sorted(res["rows"])
    w = json.loads((out / "bonding_window.json").read_text())
    for r in rows:
        assert r["status"] == "ok" and r["outcome"] in ("rebound", "bonded")
        assert float(r["wall_time_s"]) > 0 and float(r["max_temperature_K"]) > 293.0
    outcomes = {float(r["velocity_m_per_s"]): r["outcome"] for r in rows}
    if outcomes[150.0] != outcomes[450.0]:
        # one bisection step between the bracketing velocities
        assert 300.0 in outcomes and len(w["transitions"]) >= 1
        t = w["transitions"][0]
        assert t["high_m_per_s"] - t["low_m_per_s"] == 150.0
    for v in res["rows"]:
        d = out / "runs" / f"v{v:07.2f}"
        assert (d / "summary.json").exists() and (d / "panel_final.npz").exists()
        assert not (d / "checkpoint.npz").exists()


def test_sweep_resumes_without_recomputing(sweep):
    out, res = sweep
    said = []
    again = run_sweep([150.0, 450.0], out, workers=1, refine_steps=1, **dict(FAST, progress=said.append))
    runs = [s for s in said if "m/s:" in s]
    assert runs and all("already done" in s for s in runs)
    assert {v: r["outcome"] for v, r in again["rows"].items()} == {v: r["outcome"] for v, r in res["rows"].items()}


def test_a_failed_run_is_recorded_and_the_rest_go_on(tmp_path, monkeypatch):
    import impact.runs as runs
    real = runs.run_impact_case

    def flaky(velocity, *a, **k):
        if velocity == 250.0:
            raise RuntimeError("simulated crash of one run")
        return real(velocity, *a, **k)

    monkeypatch.setattr(runs, "run_impact_case", flaky)
    res = run_sweep([150.0, 250.0], tmp_path, workers=1, refine_steps=0, **FAST)
    assert res["rows"][250.0]["status"] == "failed" and "simulated crash" in res["rows"][250.0]["error"]
    assert res["rows"][150.0]["status"] == "ok"
    f = json.loads((tmp_path / "runs" / "v0250.00" / "failed.json").read_text())
    assert "RuntimeError: simulated crash" in f["error"] and "Traceback" in f["traceback"]
    assert res["window"]["failed_velocities_m_per_s"] == [250.0]
    rows = list(csv.DictReader(open(tmp_path / "sweep.csv")))
    assert [r["status"] for r in rows] == ["ok", "failed"]


def test_sweep_on_a_real_dask_local_cluster(tmp_path):
    distributed = pytest.importorskip("distributed")   # the optional 'dask' extra
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as client:
        res = run_sweep([150.0, 450.0], tmp_path, executor=client.get_executor(), refine_steps=0, **FAST)
    assert all(r["status"] == "ok" for r in res["rows"].values())
    assert (tmp_path / "sweep.csv").exists()
    # the same answers as the local run of the same model
    local = run_sweep([150.0, 450.0], tmp_path / "local", workers=1, refine_steps=0, **FAST)
    for v in (150.0, 450.0):
        assert res["rows"][v]["outcome"] == local["rows"][v]["outcome"]
        assert res["rows"][v]["coefficient_of_restitution"] == pytest.approx(
            local["rows"][v]["coefficient_of_restitution"], rel=1e-9)


def test_sweep_bad_input(tmp_path):
    with pytest.raises(InputError, match="at least one velocity"):
        run_sweep([], tmp_path, **FAST)
    with pytest.raises(InputError, match="positive"):
        run_sweep([-1.0], tmp_path, **FAST)


def test_cli_sweep_is_one_line_on_bad_input(tmp_path, capsys):
    from bcp_cli import main
    assert main(["sweep", "--velocities", "600:50:25", "--out", str(tmp_path)]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "START <= STOP" in err
    assert main(["sweep", "--velocities", "100", "--adhesion", "nope.json", "--out", str(tmp_path)]) == 1
    assert "not found" in capsys.readouterr().err
