"""Bad input gets a clear error naming the parameter, point, step or value."""
import json

import numpy as np
import pytest

import bcpmat
from bcpmat import drivers
from bcpmat.drivers import DriverError
from bcpmat.params import MaterialParameters, ParameterError


@pytest.mark.parametrize("name,value", [
    ("mu_I", 0.0), ("mu_N", -1.0), ("lambda_L_I", 1.0), ("lambda_L_N", 0.5), ("m", 0.0),
    ("beta", 1.2), ("beta", -0.1), ("tau_hat", -5.0), ("kappa_I", float("nan")),
])
def test_non_physical_parameters_rejected(table2, name, value):
    with pytest.raises(ParameterError, match=name):
        table2.replace(**{name: value})


def test_unknown_and_missing_parameters(table2):
    with pytest.raises(ParameterError, match="unknown parameter 'mu_X'"):
        MaterialParameters("x", dict(table2.values, mu_X=1.0))
    vals = dict(table2.values)
    del vals["tau_hat"]
    with pytest.raises(ParameterError, match="missing tau_hat"):
        MaterialParameters("x", vals)


def test_locking_stretch_reached_in_driver(table2):
    m = bcpmat.Material(table2.replace(lambda_L_N=1.3))
    with pytest.raises(DriverError, match="network N reached its locking stretch") as e:
        drivers.uniaxial_stress(m, 1e3, 1.5, n_steps=300)
    assert "increment" in str(e.value) and "t =" in str(e.value)


def test_nan_and_inverted_F_named_by_point(mat):
    n = 3
    F0 = np.tile(np.eye(3), (n, 1, 1))
    F1 = F0.copy()
    F1[2, 0, 0] = np.nan
    with pytest.raises(bcpmat.MaterialPointError, match="material point 2 .*invalid deformation gradient"):
        mat.update(F0, F1, 1e-6, np.full(n, 293.0), mat.init_state(n))
    F1 = F0.copy()
    F1[1, 2, 2] = -1.0
    with pytest.raises(bcpmat.MaterialPointError, match=r"material point 1 .*det F = -1"):
        mat.update(F0, F1, 1e-6, np.full(n, 293.0), mat.init_state(n))


def test_bad_time_step_and_temperature(mat):
    F0 = np.eye(3)[None]
    with pytest.raises(bcpmat.MaterialPointError, match="invalid time step"):
        mat.update(F0, F0, 0.0, 293.0, mat.init_state(1))
    with pytest.raises(bcpmat.MaterialPointError, match="invalid temperature"):
        mat.update(F0, F0, 1e-3, -5.0, mat.init_state(1))


@pytest.mark.parametrize("rate", [0.0, -1e3, float("nan")])
def test_zero_or_negative_rate(mat, rate):
    with pytest.raises(ValueError, match="strain rate must be a positive"):
        drivers.uniaxial_stress(mat, rate, 0.5)


def test_bad_paths(mat):
    with pytest.raises(ValueError, match=r"time must increase strictly; row 2 has t = 1.0 after 1.0$"):
        drivers.strain_history(mat, np.array([0.0, 1.0, 1.0]), [0.0, 0.01, 0.02])
    with pytest.raises(ValueError, match="mode must be one of"):
        drivers.uniaxial_stress(mat, 1.0, 0.5, mode="bending")
    # the row named is the first of the other sign (a zero strain at the start has neither)
    with pytest.raises(ValueError, match=r"strains change sign \(row 2: -0.01\)"):
        drivers.strain_history(mat, [0.0, 1e-5, 2e-5], [0.0, 0.01, -0.01], "compression")
    with pytest.raises(ValueError, match=r"strains carry the other sign than the mode's \(row 0: -0.01\)"):
        drivers.strain_history(mat, [0.0, 1e-5], [-0.01, -0.02], "tension")
    with pytest.raises(ValueError, match="sigma_12 and sigma_21 cannot both"):
        drivers.mixed(mat, [0, 1], {"12": ("stress", 0.0), "21": ("stress", 0.0)})


def test_parameter_file_errors(tmp_path):
    p = tmp_path / "bad.json"
    p.write_text("{not json")
    with pytest.raises(ParameterError, match="bad.json: not valid JSON"):
        MaterialParameters.from_json(p)
    p.write_text(json.dumps({"parameters": {"mu_I": {"value": "abc"}}}))
    with pytest.raises(ParameterError, match="bad.json: parameter 'mu_I': value 'abc'"):
        MaterialParameters.from_json(p)
    with pytest.raises(FileNotFoundError, match="does not exist"):
        MaterialParameters.from_json(tmp_path / "missing.json")


@pytest.mark.parametrize("rows, what", [
    ("0,0\n1,abc\n", "row 1 (line 3), column 'true_strain': 'abc' is not a finite number"),
    ("0,0\n1,\n", "row 1 (line 3), column 'true_strain': an empty cell is not a finite number"),
    ("0,0\n1,0.01\n1,0.02\n", "time must increase strictly; row 2 has t = 1.0 after 1.0 (rows counted from 0"),
])
def test_bcp_drive_history_names_the_file_and_row(tmp_path, capsys, rows, what):
    """``bcp drive history`` on a bad table: one line naming the file, the row and the value
    (before: "could not convert string to float: 'abc'", or the time as ``np.float64(1.0)``)."""
    from bcp_cli import main

    f = tmp_path / "h.csv"
    f.write_text("time_s,true_strain\n" + rows)
    assert main(["drive", "history", str(f), "--out", str(tmp_path / "o.csv")]) != 0
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and str(f) in err and what in err
