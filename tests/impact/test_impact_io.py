"""Outputs (CSV, JSON, PNG, VTU/PVD), checkpoint/resume and the ``bcp impact`` command."""
import base64
import json
import xml.etree.ElementTree as ET

import numpy as np
import pandas as pd
import pytest

from impact.checkpoint import CheckpointError, resume, save_checkpoint
from impact.metrics import impact_summary
from impact.models import particle_impact
from impact.outputs import write_outputs, write_vtu

STEEL = {"kind": "johnson_cook", "E": 200e9, "nu": 0.3, "rho": 7800.0, "A": 300e6, "B": 500e6,
         "n": 0.3, "C": 0.01, "m": 1.0, "T_melt": 1700.0, "cp": 450.0}


def small_model(**kw):
    return particle_impact(300.0, divisions=12, material=STEEL, substrate_size=(30e-6, 30e-6),
                           growth=1.3, history_every=5, **kw)


def decode(el):
    raw = base64.b64decode(el.text)
    n = np.frombuffer(raw[:4], "<u4")[0]
    dt = {"Float64": "<f8", "Int64": "<i8", "Int32": "<i4", "UInt8": "u1"}[el.get("type")]
    return np.frombuffer(raw[4:4 + n], dt)


def test_outputs_written_and_readable(tmp_path):
    sim = small_model()
    sim.run(6e-9, snapshot_times=[2e-9, 4e-9])
    s = impact_summary(sim)
    files = write_outputs(sim, tmp_path, s)
    h = pd.read_csv(files["history"])
    assert {"time_s", "E_kinetic_J", "E_plastic_J", "E_frictional_J", "E_hourglass_J",
            "E_bulk_viscosity_J", "E_total_J", "particle_vcm_z_m_per_s",
            "contact0_radius_m"} <= set(h.columns)
    assert h["time_s"].is_monotonic_increasing
    js = json.loads(files["summary"].read_text())
    assert js["impact_velocity_m_per_s"] == 300.0 and "coefficient_of_restitution" in js
    for key in ("png_eps_p", "png_temperature", "png_temperature_Tg", "png_histories"):
        assert files[key].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    pvd = ET.parse(files["pvd"]).getroot()
    sets = pvd.findall(".//DataSet")
    assert len(sets) == 3
    grid = ET.parse(tmp_path / sets[-1].get("file")).getroot()
    piece = grid.find(".//Piece")
    npts, ncells = int(piece.get("NumberOfPoints")), int(piece.get("NumberOfCells"))
    assert ncells == sim.n_elem and npts == sim.n_nodes
    arrays = {a.get("Name"): a for a in grid.iter("DataArray")}
    pts = decode(arrays["Points"]).reshape(-1, 3)
    assert np.allclose(pts[:, :2], sim.x)
    assert np.array_equal(decode(arrays["types"]), np.full(ncells, 9))
    assert np.allclose(decode(arrays["eps_p"]), sim.eps_p)
    conn = decode(arrays["connectivity"]).reshape(-1, 4)
    assert conn.max() == npts - 1


def test_vtu_subset_of_bodies(tmp_path):
    sim = small_model()
    f = write_vtu(sim, sim.snapshot(), tmp_path / "p.vtu", bodies=["particle"])
    piece = ET.parse(f).getroot().find(".//Piece")
    assert int(piece.get("NumberOfCells")) == sim.blocks[0].e1


def test_checkpoint_resume_reproduces_uninterrupted_run(tmp_path):
    ref = small_model()
    ref.run(2e-9)          # same step sequence: the run to 2 ns ends with a shortened step
    ref.run(5e-9)
    part = small_model()
    part.run(2e-9)
    ck = save_checkpoint(part, tmp_path / "ck.npz")
    del part
    again = resume(ck)
    assert again.t == pytest.approx(2e-9)
    again.run(5e-9)
    assert again.step_count == ref.step_count
    assert np.allclose(again.x, ref.x, rtol=0, atol=1e-18)
    assert np.allclose(again.eps_p, ref.eps_p, rtol=1e-12, atol=1e-15)
    assert len(again.history["time_s"]) == len(ref.history["time_s"])
    assert again.energy().total == pytest.approx(ref.energy().total, rel=1e-12)


def test_checkpoint_of_other_model_rejected(tmp_path):
    a = small_model()
    ck = save_checkpoint(a, tmp_path / "a.npz")
    with pytest.raises(CheckpointError, match="another model"):
        resume(ck, builder=lambda cfg: particle_impact(300.0, divisions=14, material=STEEL,
                                                       substrate_size=(30e-6, 30e-6)))


def test_run_writes_periodic_checkpoints(tmp_path):
    sim = small_model()
    sim.run(3e-9, checkpoint_path=tmp_path / "c.npz", checkpoint_every_s=0.0)
    assert (tmp_path / "c.npz").exists()


def test_cli_register_only_builds_parser():
    import argparse
    import sys
    before = set(sys.modules)
    from impact import cli
    p = argparse.ArgumentParser()
    sub = p.add_subparsers()
    cli.register(sub)
    args = p.parse_args(["impact", "--velocity", "300", "--out", "x"])
    assert args.handler is cli.run_impact and args.mesh_divisions == 60
    assert args.diameter_um == 16.4 and args.time_ns is None and args.max_time_ns == 400.0
    assert args.friction == 0.3 and args.adhesion is None
    heavy = {"numba", "matplotlib", "bcpmat.material"} & (set(sys.modules) - before)
    assert not heavy


def test_cli_run_and_resume(tmp_path, capsys):
    from bcp_cli import main
    out = tmp_path / "run"
    spec = tmp_path / "steel.json"
    rc = main(["impact", "--velocity", "250", "--material", "copper", "--mesh-divisions", "12",
               "--time-ns", "4", "--out", str(out), "--no-progress", "--snapshots", "2"])
    assert rc == 0
    js = json.loads((out / "summary.json").read_text())
    assert js["impact_velocity_m_per_s"] == 250.0
    assert (out / "checkpoint.npz").exists() and (out / "fields.pvd").exists()
    rc = main(["impact", "--velocity", "250", "--material", "copper", "--mesh-divisions", "12",
               "--time-ns", "6", "--out", str(out), "--no-progress", "--resume", "--no-vtk"])
    assert rc == 0
    assert "resumed at t = 4.00 ns" in capsys.readouterr().out
    js = json.loads((out / "summary.json").read_text())
    assert js["end_time_s"] == pytest.approx(6e-9)
    del spec


def test_cli_bad_input_is_a_clear_error(tmp_path, capsys):
    from bcp_cli import main
    rc = main(["impact", "--velocity", "-3", "--out", str(tmp_path)])
    assert rc == 1 and "--velocity must be a positive number of m/s" in capsys.readouterr().err
    rc = main(["impact", "--velocity", "300", "--material", "nope.json", "--out", str(tmp_path)])
    assert rc == 1 and "not found" in capsys.readouterr().err


def test_interrupted_run_leaves_a_checkpoint(tmp_path):
    sim = small_model()
    calls = []

    def interrupt(s):
        calls.append(s.t)
        if len(calls) == 3:
            raise KeyboardInterrupt
        return False

    with pytest.raises(KeyboardInterrupt):
        sim.run(5e-9, checkpoint_path=tmp_path / "c.npz", checkpoint_every_s=1e9,
                stop_when=interrupt)
    again = resume(tmp_path / "c.npz")
    assert again.t == pytest.approx(calls[-1]) and again.step_count == sim.step_count


@pytest.mark.parametrize("t_end", [3e-9, 3.7e-9])
def test_progress_bar_never_passes_its_total(t_end, capsys):
    """The bar is moved to the simulated time, clamped to its total: the summed rounded
    increments used to overshoot it ("TqdmWarning: clamping frac to range [0, 1]" at 3 ns)."""
    import warnings
    sim = particle_impact(300.0, divisions=12, material=STEEL, substrate_size=(30e-6, 30e-6),
                          growth=1.3, history_every=1)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sim.run(t_end, progress=True)
        sim.run(t_end, progress=True)            # nothing left to do: bar starts at its total
    assert sim.t == pytest.approx(t_end)
    assert f"{t_end * 1e9:.1f}/{t_end * 1e9:.1f} ns" in capsys.readouterr().err


def test_missing_matplotlib_warns_and_records_skipped_pngs(tmp_path, monkeypatch):
    """Without matplotlib the PNGs cannot be written: a UserWarning names them, the returned
    dict and summary.json say so, and every other output is still written."""
    import sys
    sim = small_model()
    sim.run(2e-9)
    s = impact_summary(sim)
    monkeypatch.setitem(sys.modules, "matplotlib", None)      # makes `import matplotlib` fail
    with pytest.warns(UserWarning, match="matplotlib not importable.*fields_eps_p.png"):
        files = write_outputs(sim, tmp_path, s)
    assert files["png_skipped"].startswith("matplotlib not importable")
    assert "histories.png" in files["png_skipped"]
    assert not list(tmp_path.glob("*.png")) and not any(k.startswith("png_") and k != "png_skipped"
                                                         for k in files)
    assert json.loads(files["summary"].read_text())["png_skipped"] == files["png_skipped"]
    assert "png_skipped" not in s
    assert files["history"].exists() and files["pvd"].exists()
