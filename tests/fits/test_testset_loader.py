"""Loader, writer and checks of fits.testset (round trip and every bad-input case)."""
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from fits.testset import (Curve, EngineeringConversionWarning, TestSet, TestSetError, add_curve,
                          eng_to_true, load_testset, resolve_thermal, save_testset)

MANIFEST = ("test_id,file,mode,strain_rate_1_per_s,temperature_K,thermal,weight,source\n"
            "c1,c1.csv,compression,0.001,296,isothermal,1,paper\n"
            "t1,t1.csv,tension,1000,323,adiabatic,,lab\n")
C1 = "true_strain,true_stress_MPa,note\n0.0,0.0,a\n0.1,50.5,b\n0.2,60.25,c\n"
T1 = "time_s,true_strain,true_stress_MPa,point_weight\n0,0,0,0\n1e-5,0.01,20,0.5\n2e-5,0.02,30,1\n"


def write_set(folder: Path, manifest=MANIFEST, files=None):
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "tests.csv").write_text(manifest)
    for name, text in (files or {"c1.csv": C1, "t1.csv": T1}).items():
        (folder / name).write_text(text)
    return folder


def test_load_values_and_types(tmp_path):
    ts = load_testset(write_set(tmp_path / "s"))
    assert isinstance(ts, TestSet) and ts.name == "s" and ts.ids == ["c1", "t1"]
    c1, t1 = ts["c1"], ts["t1"]
    assert c1.mode == "compression" and c1.thermal == "isothermal" and c1.source == "paper"
    np.testing.assert_allclose(c1.true_stress_Pa, [0.0, 50.5e6, 60.25e6])
    assert c1.time_s is None and c1.point_weight is None
    assert list(c1.extra.columns) == ["note"] and c1.extra["note"].tolist() == ["a", "b", "c"]
    assert t1.weight == 1.0  # empty cell -> default
    np.testing.assert_allclose(t1.time_s, [0, 1e-5, 2e-5])
    np.testing.assert_allclose(t1.point_weight, [0, 0.5, 1])
    # tension-positive helpers
    np.testing.assert_allclose(c1.signed_strain(), [-0.0, -0.1, -0.2])
    np.testing.assert_allclose(c1.signed_stress(), [-0.0, -50.5e6, -60.25e6])
    np.testing.assert_allclose(t1.signed_stress(), [0, 20e6, 30e6])


def test_round_trip(tmp_path):
    ts = load_testset(write_set(tmp_path / "a"))
    save_testset(ts, tmp_path / "b")
    ts2 = load_testset(tmp_path / "b")
    assert ts2.ids == ts.ids
    for c, d in zip(ts, ts2):
        for attr in ("mode", "thermal", "weight", "source", "strain_rate_1_per_s",
                     "temperature_K", "file"):
            assert getattr(c, attr) == getattr(d, attr)
        np.testing.assert_array_equal(c.true_strain, d.true_strain)
        np.testing.assert_array_equal(c.true_stress_Pa, d.true_stress_Pa)
        for attr in ("time_s", "point_weight"):
            a, b = getattr(c, attr), getattr(d, attr)
            assert (a is None) == (b is None)
            if a is not None:
                np.testing.assert_array_equal(a, b)
        pd.testing.assert_frame_equal(c.extra, d.extra)
    with pytest.raises(FileExistsError):
        save_testset(ts, tmp_path / "b")


def test_add_curve_creates_and_appends(tmp_path):
    folder = tmp_path / "new"
    c = Curve("x", "compression", 5e3, 293.15, "adiabatic", [0, 0.01, 0.02], [0, 1e8, 1.5e8],
              time_s=[0, 1e-6, 2e-6], source="syn")
    add_curve(folder, c)
    d = Curve("y", "tension", 1.0, 300, "auto", [0, 0.1], [0, 1e6])
    add_curve(folder, d)
    ts = load_testset(folder)
    assert ts.ids == ["x", "y"]
    np.testing.assert_allclose(ts["x"].true_stress_Pa, [0, 1e8, 1.5e8])
    with pytest.raises(TestSetError, match="already"):
        add_curve(folder, c)
    add_curve(folder, c, replace=True)
    assert sorted(load_testset(folder).ids) == ["x", "y"]


# ----------------------------------------------------------------- engineering -> true
def test_eng_to_true_hand_values():
    # tension e = 0.1, s = 100 -> eps = ln 1.1 = 0.0953102, sigma = 110
    eps, sig = eng_to_true([0.1], [100.0], "tension")
    assert eps[0] == pytest.approx(0.09531018, rel=1e-7) and sig[0] == pytest.approx(110.0)
    # compression e = 0.2, s = 100 -> eps = -ln 0.8 = 0.2231436, sigma = 80
    eps, sig = eng_to_true([0.2], [100.0], "compression")
    assert eps[0] == pytest.approx(0.22314355, rel=1e-7) and sig[0] == pytest.approx(80.0)
    eps, sig = eng_to_true([0.2], [100.0], "uniaxial_strain")
    assert eps[0] == pytest.approx(0.22314355, rel=1e-7) and sig[0] == pytest.approx(100.0)
    with pytest.raises(ValueError):
        eng_to_true([1.0], [1.0], "compression")
    with pytest.raises(ValueError):
        eng_to_true([0.1], [1.0], "shear")


def test_loader_converts_engineering_with_warning(tmp_path):
    man = ("test_id,file,mode,strain_rate_1_per_s,temperature_K,thermal\n"
           "e,e.csv,compression,1,296,isothermal\n")
    folder = write_set(tmp_path / "e", man, {"e.csv": "eng_strain,eng_stress_MPa\n0,0\n0.5,100\n"})
    with pytest.warns(EngineeringConversionWarning, match="incompressib"):
        ts = load_testset(folder)
    c = ts["e"]
    assert c.converted_from_engineering
    np.testing.assert_allclose(c.true_strain, [0, np.log(2.0)])
    np.testing.assert_allclose(c.true_stress_Pa, [0, 50e6])


# ----------------------------------------------------------------- bad inputs
def _err(folder) -> TestSetError:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", EngineeringConversionWarning)
        with pytest.raises(TestSetError) as ei:
            load_testset(folder)
    return ei.value


def _man_with(row_c1: str) -> str:
    head, _, t1 = MANIFEST.splitlines()
    return "\n".join([head, row_c1, t1]) + "\n"


def test_missing_manifest(tmp_path):
    (tmp_path / "empty").mkdir()
    e = _err(tmp_path / "empty")
    assert "tests.csv" in str(e) and "not found" in str(e)
    e = _err(tmp_path / "nofolder")
    assert "not found" in str(e)


def test_missing_curve_file(tmp_path):
    folder = write_set(tmp_path / "s", files={"c1.csv": C1})
    e = _err(folder)
    assert e.file.endswith("tests.csv") and e.row == 3 and e.column == "file"
    assert "t1.csv" in str(e) and "row 3" in str(e) and "'file'" in str(e)


@pytest.mark.parametrize("drop", ["mode", "thermal", "temperature_K", "strain_rate_1_per_s",
                                  "test_id", "file"])
def test_missing_manifest_column(tmp_path, drop):
    df = pd.read_csv(pd.io.common.StringIO(MANIFEST), dtype=str, keep_default_na=False)
    folder = write_set(tmp_path / "s", df.drop(columns=drop).to_csv(index=False))
    e = _err(folder)
    assert e.column == drop and e.row == 1 and "missing column" in str(e)


@pytest.mark.parametrize("text, row, col", [
    ("true_strain\n0\n0.1\n", 1, "true_stress_MPa"),
    ("strain,stress\n0,0\n", 1, "true_strain"),
    ("eng_strain\n0\n", 1, "eng_stress_MPa"),
])
def test_missing_curve_column(tmp_path, text, row, col):
    folder = write_set(tmp_path / "s", files={"c1.csv": text, "t1.csv": T1})
    e = _err(folder)
    assert e.file.endswith("c1.csv") and e.row == row and e.column == col


@pytest.mark.parametrize("text, row, col, word", [
    ("true_strain,true_stress_MPa\n0,0\n0.1,nan\n", 3, "true_stress_MPa", "NaN"),
    ("true_strain,true_stress_MPa\n0,0\n0.1,\n", 3, "true_stress_MPa", "not a number"),
    ("true_strain,true_stress_MPa\n0,0\nabc,5\n", 3, "true_strain", "not a number"),
    ("true_strain,true_stress_MPa\n0,0\n\n0.2,5\n", 3, "true_strain", "not a number"),
    ("true_strain,true_stress_MPa\n0,0\n-0.1,5\n", 3, "true_strain", "negative"),
    ("true_strain,true_stress_MPa\n0,0\n5.5,5\n", 3, "true_strain", "exceeds"),
    ("eng_strain,eng_stress_MPa\n0,0\n0.5,1\n1.0,5\n", 4, "eng_strain", ">= 1"),
    ("time_s,true_strain,true_stress_MPa\n0,0,0\n2,0.1,1\n1,0.2,2\n", 4, "time_s", "increasing"),
    ("time_s,true_strain,true_stress_MPa\n0,0,0\n0,0.1,1\n", 3, "time_s", "increasing"),
    ("true_strain,true_stress_MPa,point_weight\n0,0,1\n0.1,1,-1\n", 3, "point_weight", "negative"),
])
def test_bad_curve_values(tmp_path, text, row, col, word):
    folder = write_set(tmp_path / "s", files={"c1.csv": text, "t1.csv": T1})
    e = _err(folder)
    assert e.file.endswith("c1.csv"), str(e)
    assert (e.row, e.column) == (row, col), str(e)
    assert word in str(e) and f"row {row}" in str(e) and f"'{col}'" in str(e)


@pytest.mark.parametrize("row_c1, col, word", [
    ("c1,c1.csv,compresion,0.001,296,isothermal,1,paper", "mode", "unknown mode"),
    ("c1,c1.csv,compression,0.001,296,hot,1,paper", "thermal", "unknown thermal"),
    ("c1,c1.csv,compression,0,296,isothermal,1,paper", "strain_rate_1_per_s", "non-positive"),
    ("c1,c1.csv,compression,-1,296,isothermal,1,paper", "strain_rate_1_per_s", "non-positive"),
    ("c1,c1.csv,compression,0.001,0,isothermal,1,paper", "temperature_K", "non-positive"),
    ("c1,c1.csv,compression,0.001,296,isothermal,-1,paper", "weight", "negative"),
    ("c1,c1.csv,compression,fast,296,isothermal,1,paper", "strain_rate_1_per_s", "not a number"),
    ("t1,c1.csv,compression,0.001,296,isothermal,1,paper", "test_id", "duplicate"),
    (",c1.csv,compression,0.001,296,isothermal,1,paper", "test_id", "empty"),
])
def test_bad_manifest_values(tmp_path, row_c1, col, word):
    man = _man_with(row_c1)
    if word == "duplicate":  # duplicate is detected on the second occurrence (row 3)
        man = MANIFEST.splitlines()[0] + "\n" + MANIFEST.splitlines()[2] + "\n" + row_c1 + "\n"
    folder = write_set(tmp_path / "s", man)
    e = _err(folder)
    assert e.file.endswith("tests.csv") and e.column == col, str(e)
    assert e.row == (3 if word == "duplicate" else 2), str(e)
    assert word in str(e)


def test_duplicate_column(tmp_path):
    dup = "true_strain,true_stress_MPa,true_strain\n0,0,0\n"
    folder = write_set(tmp_path / "s", files={"c1.csv": dup, "t1.csv": T1})
    e = _err(folder)
    assert e.file.endswith("c1.csv") and e.row == 1 and e.column == "true_strain"
    assert "duplicate column" in str(e)


def test_shear_rejects_engineering(tmp_path):
    man = ("test_id,file,mode,strain_rate_1_per_s,temperature_K,thermal\n"
           "s,s.csv,shear,1,296,isothermal\n")
    folder = write_set(tmp_path / "s", man, {"s.csv": "eng_strain,eng_stress_MPa\n0,0\n0.1,1\n"})
    e = _err(folder)
    assert e.column == "eng_strain" and "shear" in str(e)


def test_curve_object_checks():
    with pytest.raises(TestSetError, match="unknown mode"):
        Curve("a", "bend", 1, 300, "isothermal", [0], [0])
    with pytest.raises(TestSetError, match="equal length"):
        Curve("a", "tension", 1, 300, "isothermal", [0, 1], [0])


# ----------------------------------------------------------------- thermal auto
def test_resolve_thermal_rule():
    # defaults: t_d = (5e-3)^2 / 1e-7 = 250 s
    shpb = resolve_thermal(strain=0.05, strain_rate_1_per_s=5e3)
    assert shpb.regime == "adiabatic" and shpb.t_diffusion_s == pytest.approx(250.0)
    assert resolve_thermal(strain=1.0, strain_rate_1_per_s=1e-3).regime == "partial"  # 1000 s
    assert resolve_thermal(strain=1.0, strain_rate_1_per_s=1e-4).regime == "isothermal"
    # just either side of the thresholds (ratio 0.1 and 10)
    assert resolve_thermal(duration_s=25.1).regime == "partial"
    assert resolve_thermal(duration_s=24.9).regime == "adiabatic"
    assert resolve_thermal(duration_s=2501.0).regime == "isothermal"
    # a smaller specimen diffuses faster
    assert resolve_thermal(duration_s=2.0, length_m=1e-4).regime == "isothermal"
    with pytest.raises(ValueError):
        resolve_thermal(strain=1.0, strain_rate_1_per_s=0.0)


def test_curve_resolved_thermal():
    c = Curve("a", "compression", 1e-4, 296, "auto", [0, 1.0], [0, 1e8])
    assert c.resolved_thermal().regime == "isothermal"
    c = Curve("b", "compression", 1e3, 296, "auto", [0, 0.05], [0, 1e8], time_s=[0, 5e-5])
    d = c.resolved_thermal()
    assert d.regime == "adiabatic" and d.t_test_s == pytest.approx(5e-5)
    assert Curve("c", "tension", 1, 296, "isothermal", [0], [0]).resolved_thermal().regime \
        == "isothermal"


# ----------------------------------------------------------------------------- replicates
REP_HEAD = "test_id,file,mode,strain_rate_1_per_s,temperature_K,thermal,replicate_group\n"


def _rep_set(folder, rows):
    files = {f"r{i}.csv": C1 for i in range(len(rows))}
    man = REP_HEAD + "".join(f"r{i},r{i}.csv,{r}\n" for i, r in enumerate(rows))
    return write_set(folder, man, files)


def test_replicate_groups_loaded_and_round_trip(tmp_path):
    rows = ["compression,0.001,296,isothermal,A", "compression,0.00105,296.5,isothermal,A",
            "compression,1,296,isothermal,", "tension,0.001,296,isothermal,B"]
    ts = load_testset(_rep_set(tmp_path / "s", rows))
    assert [c.replicate_group for c in ts] == ["A", "A", "", "B"]
    assert ts.replicate_groups() == {"A": ["r0", "r1"], "B": ["r3"]}  # a group of one loads
    assert all("replicate_group" not in c.meta for c in ts)
    save_testset(ts, tmp_path / "b")
    assert load_testset(tmp_path / "b").replicate_groups() == ts.replicate_groups()


@pytest.mark.parametrize("second,col,word", [
    ("tension,0.001,296,isothermal,A", "mode", "mode 'tension' differs"),
    ("compression,0.001,296,adiabatic,A", "thermal", "thermal 'adiabatic' differs"),
    ("compression,0.001,298,isothermal,A", "temperature_K", "differs by more than 1 K"),
    ("compression,0.0013,296,isothermal,A", "strain_rate_1_per_s", "differs by more than a factor 1.26"),
])
def test_replicate_group_must_share_the_condition(tmp_path, second, col, word):
    folder = _rep_set(tmp_path / "s", ["compression,0.001,296,isothermal,A", second])
    e = _err(folder)
    assert e.row == 3 and e.column == col and word in str(e) and "first curve at row 2" in str(e), str(e)
    assert "\n" not in str(e)
