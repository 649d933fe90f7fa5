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


def test_driver_failure_is_one_line_with_step_time_and_values(tmp_path, capsys):
    """Network N locks (lambda_L_N = 2.8) in tension to strain 3: a DriverError, one line, exit 1."""
    rc = main(["drive", "uniaxial", "--rate", "1e3", "--strain", "3", "--mode", "tension",
               "--out", str(tmp_path / "x.csv")])
    err = capsys.readouterr().err
    assert rc == 1 and err.count("\n") == 1
    assert "bcp drive: error:" in err and "locking stretch" in err
    assert "increment" in err and "t = " in err and "theta = " in err and "Traceback" not in err


def test_debug_flag_shows_the_traceback(tmp_path):
    import pytest
    from bcpmat.drivers import DriverError
    with pytest.raises(DriverError):
        main(["--debug", "drive", "uniaxial", "--rate", "1e3", "--strain", "3", "--mode", "tension",
              "--out", str(tmp_path / "x.csv")])


def test_bad_unit_in_parameter_file_is_one_line(tmp_path, capsys):
    import json
    import bcpmat
    p = bcpmat.presets.table2().to_dict()
    p["parameters"]["mu_I"] = {"value": 1148, "unit": "Mpa"}
    (tmp_path / "p.json").write_text(json.dumps(p))
    assert main(["params", "--check", str(tmp_path / "p.json")]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "parameter 'mu_I': unit 'Mpa'" in err and str(tmp_path / "p.json") in err


def test_bcpmat_names_no_layer_above_it():
    """bcpmat stands alone: none of its modules imports fits, impact or the CLI root."""
    import pathlib
    import re
    import bcpmat
    for f in pathlib.Path(bcpmat.__file__).parent.glob("*.py"):
        src = f.read_text()
        assert not re.search(r"^\s*(from|import)\s+(fits|impact)\b", src, re.M), f.name
        if f.name != "cli_drive.py":  # its __main__ guard calls the root
            assert "bcp_cli" not in src, f.name
