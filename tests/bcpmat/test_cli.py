import subprocess
import sys
import time

import pandas as pd

from bcp_cli import main


def test_drive_uniaxial_writes_csv(tmp_path):
    out = tmp_path / "c.csv"
    assert main(["drive", "uniaxial", "--rate", "1e3", "--strain", "0.3", "--steps", "100", "--out", str(out),
                 "--plot", str(tmp_path / "c.png")]) == 0
    df = pd.read_csv(out)
    assert len(df) == 101 and df["true_strain"].iloc[-1] < -0.29
    assert (tmp_path / "c.png").stat().st_size > 1000


def test_demo_writes_csv_png_and_material(tmp_path):
    assert main(["demo", "--out", str(tmp_path), "--steps", "50", "--rates", "1e-3", "1e3"]) == 0
    for f in ("compression_all.csv", "compression_rates.png", "material.json", "compression_1000_per_s.csv"):
        assert (tmp_path / f).exists()


def test_user_error_is_one_line(tmp_path, capsys):
    assert main(["drive", "uniaxial", "--rate", "-5", "--out", str(tmp_path / "x.csv")]) == 1
    assert "strain rate must be a positive" in capsys.readouterr().err


def test_cli_starts_fast():
    t = time.perf_counter()
    subprocess.run([sys.executable, "-m", "bcp_cli", "--help"], check=True, capture_output=True)
    assert time.perf_counter() - t < 5.0  # the 2 s goal is measured by benchmarks/bench_bcpmat.py
