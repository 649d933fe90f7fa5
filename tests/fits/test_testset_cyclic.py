"""Signed curves (mode ``cyclic``): uniaxial stress along a strain history that may reverse, e.g.
compression then tension.  The loader and writer (fits.testset), the simulation on the curve's path
(fits.simulate, bcpmat.drivers.strain_history), the calibration and the parts of the diagnosis that
read the stress state (fits.diagnostics)."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from bcpmat import Material, drivers
from bcpmat.presets import table2
from fits.calibrate import Calibration
from fits.diagnostics import load_thresholds
from fits.diagnostics.catalogue import DATA_REQUIREMENTS
from fits.diagnostics.core import check_data
from fits.diagnostics.problem import Problem
from fits.diagnostics.ranking import shared_basis
from fits.simulate import simulate_curve
from fits.testset import Curve, TestSet, TestSetError, load_testset, save_testset

MANIFEST = ("test_id,file,mode,strain_rate_1_per_s,temperature_K,thermal\n"
            "cy,cy.csv,cyclic,0.01,293,isothermal\n")


def _write(folder: Path, curve_text: str, manifest: str = MANIFEST) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "tests.csv").write_text(manifest)
    (folder / "cy.csv").write_text(curve_text)
    return folder


def _reversal(n=41):
    """Compression to -0.3, then back into tension to +0.1 (signed true strain)."""
    return np.concatenate([np.linspace(0.0, -0.3, n), np.linspace(-0.3, 0.1, n)[1:]])


def test_a_cyclic_curve_loads_signed_and_round_trips(tmp_path):
    text = "true_strain,true_stress_MPa\n0,0\n-0.1,-50\n-0.3,-70\n-0.25,-10\n0.1,40\n"
    c = load_testset(_write(tmp_path / "s", text))["cy"]
    assert c.signed and c.sign == 1.0
    np.testing.assert_array_equal(c.true_strain, [0, -0.1, -0.3, -0.25, 0.1])
    np.testing.assert_array_equal(c.true_stress_Pa, np.array([0, -50, -70, -10, 40]) * 1e6)
    np.testing.assert_array_equal(c.signed_stress(), c.true_stress_Pa)
    # path at the nominal rate: 0.3 down, 0.05 up, 0.35 up = 0.7 strain at 0.01 1/s
    np.testing.assert_allclose(c.path_time_s(), [0, 10, 30, 35, 70])
    assert c.test_duration_s() == pytest.approx(70.0)
    save_testset(TestSet("s", None, [c]), tmp_path / "copy")
    back = load_testset(tmp_path / "copy")["cy"]
    assert back.mode == "cyclic"
    np.testing.assert_array_equal(back.true_strain, c.true_strain)
    np.testing.assert_array_equal(back.true_stress_Pa, c.true_stress_Pa)


def test_cyclic_engineering_columns_convert_with_their_sign(tmp_path):
    with pytest.warns(UserWarning, match="converted eng_strain"):
        c = load_testset(_write(tmp_path / "s", "eng_strain,eng_stress_MPa\n-0.2,-10\n0.1,5\n"))["cy"]
    np.testing.assert_allclose(c.true_strain, [np.log(0.8), np.log(1.1)], rtol=1e-15)
    np.testing.assert_allclose(c.true_stress_Pa, [-8e6, 5.5e6], rtol=1e-15)


@pytest.mark.parametrize("text, row, column, what", [
    ("eng_strain,eng_stress_MPa\n-0.5,-10\n-1.0,-5\n", 3, "eng_strain", "<= -1 is impossible"),
    ("true_strain,true_stress_MPa\n0,0\n-5.5,-80\n", 3, "true_strain", "exceeds 5"),
    ("true_strain,true_stress_MPa\n0,0\n-0.1,-50\n-0.1,-48\n", 4, "true_strain", "needs a time_s column"),
])
def test_bad_cyclic_files_name_the_file_row_and_column(tmp_path, text, row, column, what):
    with pytest.raises(TestSetError, match=what) as e:
        load_testset(_write(tmp_path / "s", text))
    assert e.value.row == row and e.value.column == column and e.value.file.endswith("cy.csv")
    assert "\n" not in str(e.value)


def test_a_hold_with_time_is_accepted(tmp_path):
    text = "time_s,true_strain,true_stress_MPa\n0,0,0\n10,-0.1,-50\n20,-0.1,-45\n30,0.0,0\n"
    c = load_testset(_write(tmp_path / "s", text))["cy"]
    np.testing.assert_array_equal(c.path_time_s(), [0, 10, 20, 30])


def test_a_cyclic_compression_curve_predicts_minus_the_compression_mode():
    """Two code paths: constant-rate uniaxial_stress on magnitudes, strain_history on signed strains."""
    mat = Material(table2())
    x = np.linspace(0.005, 0.6, 60)
    for rate in (1e-3, 1e3):
        comp = Curve("c", "compression", rate, 293.0, "isothermal", x, np.ones_like(x))
        cyc = Curve("y", "cyclic", rate, 293.0, "isothermal", -x, -np.ones_like(x))
        pc, py = simulate_curve(mat, comp).stress_Pa, simulate_curve(mat, cyc).stress_Pa
        assert np.all(py < 0)
        # both error-controlled to 1e-3 of the peak
        assert np.max(np.abs(py + pc)) < 2e-3 * np.max(pc), rate


def test_a_load_reversal_against_a_converged_driver_run():
    """Compression to 0.3, reversal into tension: the prediction at the curve's points against
    drivers.uniaxial on the same history at a hundred times the accuracy; on the way back the stress
    changes sign long before the strain does (elastic unloading), and it ends in tension."""
    mat = Material(table2())
    e = _reversal()
    cyc = Curve("y", "cyclic", 0.01, 293.0, "isothermal", e, np.ones_like(e))
    pred = simulate_curve(mat, cyc).stress_Pa
    t = np.concatenate([[0.0], np.cumsum(np.abs(np.diff(e)))]) / 0.01
    ref = drivers.uniaxial(mat, t, e, True, 293.0, False, rtol=1e-5)["true_stress_MPa"].to_numpy() * 1e6
    peak = np.max(np.abs(ref))
    assert np.max(np.abs(pred - ref)) < 2e-3 * peak
    back = slice(40, None)
    k = np.flatnonzero(pred[back] > 0)[0]
    e_zero = e[back][k]
    assert -0.3 < e_zero < -0.28, e_zero    # measured -0.29: the first point back (8.4 MPa unload elastically)
    assert pred[-1] > 0 and pred[40] < -0.5 * peak


def test_calibration_recovers_the_flow_and_network_parameters_from_a_cyclic_curve():
    true = table2()
    e = _reversal(31)
    y = simulate_curve(Material(true), Curve("y", "cyclic", 0.01, 293.0, "isothermal", e, np.ones_like(e))).stress_Pa
    ts = TestSet("cyc", None, [Curve("y", "cyclic", 0.01, 293.0, "isothermal", e, y)])
    v = true.all_values()
    fit = Calibration(ts, true.replace(tau_hat=1.2 * v["tau_hat"], mu_N=0.8 * v["mu_N"]), ["tau_hat", "mu_N"]).fit()
    got = fit.params.all_values()
    # measured: both within 3e-8, set NMAD 1.3e-6 %
    assert got["tau_hat"] == pytest.approx(v["tau_hat"], rel=1e-6)
    assert got["mu_N"] == pytest.approx(v["mu_N"], rel=1e-6)
    assert fit.set_nmad < 1e-4


def _pair(cyclic_strain):
    x = np.linspace(0.01, 0.4, 30)
    comp = Curve("c", "compression", 1e-3, 293.0, "isothermal", x, 50e6 * (1 - np.exp(-x / 0.03)))
    e = np.asarray(cyclic_strain, float)
    cyc = Curve("y", "cyclic", 1e-1, 293.0, "isothermal", e, 50e6 * np.tanh(e / 0.03))
    return TestSet("pair", None, [comp, cyc])


def test_the_diagnosis_reads_the_stress_states_of_a_cyclic_curve():
    pressure = DATA_REQUIREMENTS["pressure_dependent_flow"][0]
    both = _pair(_reversal(21))
    only_compression = _pair(-np.linspace(0.01, 0.4, 30))
    assert pressure(both) and not pressure(only_compression)
    # strain ranges overlap by magnitude: the pair can be judged
    assert check_data(only_compression, load_thresholds()) == []
    # the tension indicator of the shared lack-of-fit basis is per point on the cyclic curve
    P = Problem(both)
    B, names = shared_basis(P, 0)
    z = B[:, names.index("P0(strain)*z_mode")] / P.w
    cy = P.slices[1]
    tensile = both["y"].true_stress_Pa > 0
    assert tensile.any() and (~tensile).any()
    assert np.ptp(z[cy][tensile]) == 0 and np.ptp(z[cy][~tensile]) == 0 and z[cy][tensile][0] > z[cy][~tensile][0]
    np.testing.assert_allclose(z[P.slices[0]], z[cy][~tensile][0])       # compression = the compressive points
    # the strain path of the diagnosis starts at the first strain's magnitude and never falls
    path = P.path[1]
    assert path[0] == 0.0 and np.all(np.diff(path) > 0) and path[-1] == pytest.approx(0.3 + 0.4)
