"""`bcp shpb` through the real command-line entry point."""
import sys
from pathlib import Path


from bcp_cli import main
from fits.testset import load_testset

REC = Path(__file__).resolve().parents[2] / "data" / "external" / "pmma_minikolsky_lanl_hoppybar"


def test_help_is_light():
    import subprocess

    code = ("import sys, argparse; import fits.cli as c; p = argparse.ArgumentParser(); "
            "c.register(p.add_subparsers()); "
            "print(sorted(m for m in ('numpy', 'pandas', 'matplotlib') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         cwd=Path(__file__).resolve().parents[2], check=True).stdout
    assert out.strip() == "[]"


def test_shpb_command(tmp_path, capsys):
    out = tmp_path / "ts"
    assert main(["shpb", str(REC), "--out", str(out), "--dispersion", "--test-id", "p13",
                 "--plot"]) == 0
    text = capsys.readouterr().out
    assert "peak engineering stress 164.8 MPa" in text
    assert (out / "p13_reduction.png").stat().st_size > 10000
    ts = load_testset(out)
    assert ts.ids == ["p13"] and ts["p13"].meta["analysis"] == "1-wave"
    # a second run with the same id is refused with a clear one-line error ...
    assert main(["shpb", str(REC), "--out", str(out), "--test-id", "p13"]) == 1
    assert "already in the manifest" in capsys.readouterr().err
    # ... and appended under another id
    assert main(["shpb", str(REC), "--out", str(out), "--analysis", "3", "--test-id",
                 "p13_3w"]) == 0
    assert load_testset(out).ids == ["p13", "p13_3w"]


def test_shpb_missing_record(tmp_path, capsys):
    assert main(["shpb", str(tmp_path / "none"), "--out", str(tmp_path / "o")]) == 1
    assert "not found" in capsys.readouterr().err
