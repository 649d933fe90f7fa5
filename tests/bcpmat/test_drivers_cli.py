"""``bcp drive``: --steps are output rows, --rtol the accuracy, --fixed-increments the previous scheme."""
import pandas as pd

from bcp_cli import main
from bcpmat import cli_drive, drivers


def test_cli_default_rtol_is_the_drivers():
    assert cli_drive.DEFAULT_RTOL == drivers.DEFAULT_RTOL


def test_drive_rows_rtol_and_fixed_increments(tmp_path):
    runs = {}
    for name, extra in (("default", []), ("tight", ["--rtol", "1e-4"]), ("fixed", ["--fixed-increments"])):
        out = tmp_path / f"{name}.csv"
        assert main(["drive", "uniaxial", "--rate", "1e3", "--strain", "0.3", "--steps", "60", "--out", str(out),
                     *extra]) == 0
        runs[name] = pd.read_csv(out)
    assert all(len(df) == 61 for df in runs.values())
    # the tighter tolerance takes more steps; fixed increments take one per row
    assert runs["tight"]["substeps"].sum() > runs["default"]["substeps"].sum()
    assert runs["fixed"]["substeps"].sum() == 60
    peak = runs["tight"]["true_stress_MPa_mag"].max()
    d_default = (runs["default"]["true_stress_MPa"] - runs["tight"]["true_stress_MPa"]).abs().max() / peak
    d_fixed = (runs["fixed"]["true_stress_MPa"] - runs["tight"]["true_stress_MPa"]).abs().max() / peak
    assert d_default < 1e-3 < d_fixed
