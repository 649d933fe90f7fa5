import json

import numpy as np
import pytest

import bcpmat
from bcpmat.params import MaterialParameters


def test_table2_preset_values_and_assumptions(table2):
    assert table2.mu_I == 1148e6 and table2.lambda_L_N == 2.8 and table2.q == -0.62
    assert (table2.rho, table2.cp, table2.beta) == (1000.0, 1350.0, 0.9)
    assert "assumption" in bcpmat.presets.table2.__doc__.lower()


def test_json_round_trip_and_units(table2, tmp_path):
    path = table2.to_json(tmp_path / "p.json")
    back = MaterialParameters.from_json(path)
    assert back.values == table2.values and back.name == table2.name
    d = json.loads(path.read_text())
    d["parameters"]["mu_I"] = {"value": 1148, "unit": "MPa"}
    d["parameters"]["tau_hat"] = 15.43e6
    path.write_text(json.dumps(d))
    again = MaterialParameters.from_json(path)
    assert again.mu_I == pytest.approx(1148e6) and again.tau_hat == pytest.approx(15.43e6)


def test_kernel_vector_layout(table2):
    v = table2.kernel_vector()
    from bcpmat.params import BASE_NAMES
    assert np.allclose(v[: len(BASE_NAMES)], [table2.values[n] for n in BASE_NAMES])
    # L^-1(1/lambda_L) precomputed for both networks
    from bcpmat.langevin import langevin
    assert langevin(v[len(BASE_NAMES) + 1]) == pytest.approx(1 / table2.lambda_L_I, rel=1e-12)
    assert langevin(v[len(BASE_NAMES) + 2]) == pytest.approx(1 / table2.lambda_L_N, rel=1e-12)


@pytest.mark.parametrize("unit, match", [
    ("Mpa", "unit 'Mpa' is not a unit of 'Pa'.*did you mean 'MPa'"),
    ("psi", "unit 'psi' is not a unit of 'Pa'"),
    ("K", "unit 'K' is not a unit of 'Pa'"),
    (3, "unit 3 is not a unit of 'Pa'"),
])
def test_unknown_or_wrong_dimension_unit_is_an_error(table2, unit, match):
    d = table2.to_dict()
    d["parameters"]["mu_I"] = {"value": 1148, "unit": unit}
    with pytest.raises(bcpmat.ParameterError, match=match) as e:
        MaterialParameters.from_dict(d, where="p.json: ")
    assert "p.json: parameter 'mu_I'" in str(e.value)


@pytest.mark.parametrize("name, raw, value", [
    ("mu_I", {"value": 1.148, "unit": "GPa"}, 1.148e9),
    ("kappa_N", {"value": 246000, "unit": "kPa"}, 2.46e8),
    ("rho", {"value": 1.0, "unit": "g/cm^3"}, 1000.0),
    ("cp", {"value": 1350, "unit": "J/(kg K)"}, 1350.0),
    ("theta0", {"value": 293, "unit": "K"}, 293.0),
    ("m", {"value": 5.29, "unit": "-"}, 5.29),
    ("gdot0", {"value": 1.0, "unit": "1/s"}, 1.0),
])
def test_units_of_the_same_dimension_convert(table2, name, raw, value):
    d = table2.to_dict()
    d["parameters"][name] = raw
    assert MaterialParameters.from_dict(d).values[name] == pytest.approx(value, rel=1e-15)


def test_other_dimensions_are_rejected(table2):
    d = table2.to_dict()
    d["parameters"]["theta0"] = {"value": 20, "unit": "C"}       # no silent Celsius
    with pytest.raises(bcpmat.ParameterError, match="theta0.*unit 'C' is not a unit of 'K'"):
        MaterialParameters.from_dict(d)
    d = table2.to_dict()
    d["parameters"]["rho"] = {"value": 1000, "unit": "MPa"}
    with pytest.raises(bcpmat.ParameterError, match="rho.*not a unit of 'kg/m\\^3'"):
        MaterialParameters.from_dict(d)


def test_effect_parameter_units(table2):
    d = table2.with_effect("pressure_dependent_flow", alpha_bj=0.2).to_dict()
    d["effects"][0]["parameters"]["alpha_bj"] = {"value": 0.2, "unit": "-"}
    assert MaterialParameters.from_dict(d).all_values()["alpha_bj"] == 0.2
    d["effects"][0]["parameters"]["alpha_bj"] = {"value": 0.2, "unit": "1/MPa"}
    with pytest.raises(bcpmat.ParameterError, match="effect 'pressure_dependent_flow'.*alpha_bj.*'1/MPa'"):
        MaterialParameters.from_dict(d)
    # the parameter of the old multiplicative form is not read as the new one
    d["effects"][0]["parameters"] = {"alpha_p": 0.5}
    with pytest.raises(bcpmat.ParameterError, match="alpha_p"):
        MaterialParameters.from_dict(d)
    d["effects"] = [{"name": "no_such_effect"}]
    with pytest.raises(bcpmat.ParameterError, match="unknown effect 'no_such_effect'"):
        MaterialParameters.from_dict(d)


def test_unknown_parameter_name_in_file(table2):
    d = table2.to_dict()
    d["parameters"]["mu_1"] = 1.0
    with pytest.raises(bcpmat.ParameterError, match="unknown parameter 'mu_1'"):
        MaterialParameters.from_dict(d)


def test_an_effect_parameter_beside_parameters_is_refused_not_read_as_zero(table2):
    """A parameter written next to 'parameters' instead of inside it would otherwise leave the
    effect at its null value (switched off) without a word."""
    d = table2.to_dict()
    d["effects"] = [{"name": "pressure_dependent_flow", "alpha_bj": 0.2}]
    with pytest.raises(bcpmat.ParameterError, match="effect 'pressure_dependent_flow': unknown key.*'alpha_bj'"):
        MaterialParameters.from_dict(d)


def test_a_value_error_from_a_file_names_the_file(table2, tmp_path):
    d = table2.to_dict()
    d["parameters"]["mu_I"] = -5.0
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(d))
    with pytest.raises(bcpmat.ParameterError, match=r"bad\.json: .*parameter 'mu_I' = -5"):
        MaterialParameters.from_json(path)
