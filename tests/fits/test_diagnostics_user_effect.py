"""A user-defined effect (examples/user_effect/crazing.py, not in the library) is added, ranked,
refitted and shown in the waterfall; and the ``bcp diagnose`` command writes its outputs."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

import bcpmat
sys.path.insert(0, str(Path(__file__).parent))  # the test helpers (diag_data)
from diag_data import add_noise
from fits.diagnostics import catalogue, diagnose
from fits.synthetic import TestDesign, make_testset
from fits.testset import save_testset

ROOT = Path(__file__).resolve().parents[2]
EFFECT_FILE = ROOT / "examples" / "user_effect" / "crazing.py"
FREE = ["mu_I", "tau_hat", "m", "q", "mu_N", "lambda_L_N", "f2"]


def _design(n=15):
    d = [TestDesign(m, r, 293.0, 0.3 if m == "tension" else 0.6, n) for m in ("compression", "tension") for r in (1e-3, 1e-1)]
    return d + [TestDesign("compression", 1e-3, 323.0, 0.6, n), TestDesign("compression", 2e3, 293.0, 0.5, n, "adiabatic")]


@pytest.fixture(scope="module")
def crazing_set():
    bcpmat.load_effects_file(EFFECT_FILE)
    truth = bcpmat.presets.table2().with_effect("tension_crazing", file=str(EFFECT_FILE), a_cz=0.8)
    clean = make_testset(truth, _design(), noise=0.0, name="crazing")
    return add_noise(clean, 0.008, 0.004, 0.04, 5)


def test_user_effect_joins_catalogue():
    bcpmat.load_effects_file(EFFECT_FILE)
    ent = {e.name: e for e in catalogue()}["tension_crazing"]
    assert ent.sort == "hook" and ent.parameters[0].typical == 0.3 and ent.source_file


def test_user_effect_ranked_refitted_waterfall(crazing_set):
    start = bcpmat.presets.table2().replace(tau_hat=14.6e6)
    d = diagnose(crazing_set, start, free=FREE, candidates=["tension_crazing", "pressure_dependent_flow"],
                 add=["tension_crazing"], progress=None)
    r = {x["effect"]: x for x in d.ranking()}
    assert r["tension_crazing"]["p_adjusted"] < 1e-3
    assert r["tension_crazing"]["cv_error_ratio"] is not None and r["tension_crazing"]["cv_error_ratio"] < 0.9
    assert [w["model"] for w in d.waterfall] == ["baseline", "+tension_crazing"]
    assert d.waterfall[1]["train_nmad"] < d.waterfall[0]["train_nmad"]
    assert d.verdict == "missing_effect" and d.top_effect in ("tension_crazing", "pressure_dependent_flow")
    # the two tension/compression-asymmetry effects: either named apart or reported as hard to separate
    if d.top_effect != "tension_crazing":
        assert any(a["effect"] == "tension_crazing" for a in d.steps[0].verdict["ambiguous_with"])


def test_cli_diagnose(crazing_set, tmp_path):
    ts_dir = tmp_path / "set"
    save_testset(crazing_set, ts_dir)
    model = bcpmat.presets.table2().replace(tau_hat=14.6e6).to_json(tmp_path / "model.json")
    out = tmp_path / "diag"
    cmd = [sys.executable, "-m", "bcp_cli", "diagnose", str(ts_dir), "--model", str(model), "--out", str(out),
           "--effects-file", str(EFFECT_FILE), "--candidates", "tension_crazing", "--add", "tension_crazing",
           "--free", *FREE, "--no-figures"]
    res = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, timeout=400)
    assert res.returncode == 0, res.stderr[-2000:]
    d = json.loads((out / "diagnosis.json").read_text())
    assert d["verdict"] in ("missing_effect", "adequate", "unexplained")
    assert d["ranking"][0]["effect"] == "tension_crazing"
    assert [w["model"] for w in d["waterfall"]][:2] == ["baseline", "+tension_crazing"]
    assert (out / "report.md").is_file()
    assert "verdict:" in res.stdout
