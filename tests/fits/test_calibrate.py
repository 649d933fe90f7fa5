"""Calibration: objective, recovery on synthetic data, errors, checkpoints, parallel evaluation, LORO."""
import json
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pytest

import bcpmat
from fits.calibrate import Calibration, CalibrationError
from fits.objective import curve_residual, nmad, set_score
from fits.synthetic import TestDesign, make_testset
from fits.validation import leave_one_rate_out, rate_groups

FREE = ["tau_hat", "m", "mu_I"]


@pytest.fixture(scope="module")
def truth():
    return bcpmat.presets.table2()


@pytest.fixture(scope="module")
def noisy(truth):
    design = [TestDesign("compression", r, 293.0, 0.6, 40, "isothermal") for r in (1e-3, 1e0, 1e3)]
    return make_testset(truth, design, noise=0.01, seed=3)


def test_nmad_eq23_hand_values():
    y = np.array([1.0, 2.0, 3.0])
    p = np.array([1.5, 2.0, 2.0])
    # mean|y-p| = 0.5, mean|y| = 2, mean|p| = 11/6 -> 0.5 / 2
    assert nmad(y, p) == pytest.approx(25.0)
    assert nmad(p, y) == pytest.approx(25.0)  # symmetric denominator (max of the two means)
    # per-point weights drop the second point
    assert nmad(y, p, [1, 0, 1]) == pytest.approx(100 * 0.75 / 2.0)
    assert set_score([10.0, 20.0], [1.0, 3.0]) == pytest.approx(17.5)


def test_residual_is_independent_of_point_count():
    y = np.linspace(1, 2, 10)
    y2 = np.linspace(1, 2, 1000)
    r = curve_residual(y, 1.01 * y)
    r2 = curve_residual(y2, 1.01 * y2)
    assert r @ r == pytest.approx(r2 @ r2, rel=1e-2)


def test_parameter_recovery_within_uncertainty(truth, noisy):
    start = truth.replace(tau_hat=0.8 * truth.tau_hat, m=1.25 * truth.m, mu_I=1.2 * truth.mu_I)
    res = Calibration(noisy, start, FREE).fit()
    for name in FREE:
        p = res.minimizer_result.params[name]
        assert p.stderr is not None and p.stderr > 0
        assert abs(p.value - truth.all_values()[name]) < 4 * p.stderr, (name, p.value, p.stderr)
    # at the noise floor: E|N(0, 1 %)| = 0.80 %
    assert 0.6 < res.set_nmad < 1.0
    assert res.minimizer_result.success


def test_setup_errors_name_the_culprit(truth, noisy):
    with pytest.raises(CalibrationError, match="free parameter 'tau'"):
        Calibration(noisy, truth, ["tau"])
    with pytest.raises(CalibrationError, match="unknown curve 'nope'"):
        Calibration(noisy, truth, FREE, weights={"nope": 1.0})
    with pytest.raises(CalibrationError, match="bounds of 'm'"):
        Calibration(noisy, truth, FREE, bounds={"m": (5.0, 2.0)}).parameters()


def test_checkpoint_and_resume(truth, noisy, tmp_path):
    ck = tmp_path / "ck.json"
    start = truth.replace(tau_hat=0.7 * truth.tau_hat)
    cal = Calibration(noisy, start, ["tau_hat"], checkpoint=ck)
    cal.fit(max_nfev=4)
    saved = json.loads(ck.read_text())
    assert saved["nfev"] >= 1 and "tau_hat" in saved["values"]
    resumed = Calibration(noisy, start, ["tau_hat"], checkpoint=ck, resume=True).parameters()
    assert resumed["tau_hat"].value == pytest.approx(saved["values"]["tau_hat"])


def test_process_pool_gives_the_same_residual(truth, noisy):
    cal = Calibration(noisy, truth, FREE)
    lmp = cal.parameters()
    serial = cal.residual(lmp)
    with ProcessPoolExecutor(max_workers=2) as ex:
        par = Calibration(noisy, truth, FREE, executor=ex).residual(lmp)
    assert np.array_equal(serial, par)


def test_leave_one_rate_out(truth, noisy):
    groups = rate_groups(noisy)
    assert len(groups) == 3
    res = Calibration(noisy, truth, ["tau_hat", "m"]).fit()
    table = leave_one_rate_out(Calibration(noisy, res.params, ["tau_hat", "m"]), res.params, progress=False)
    assert len(table) == 3
    # the model is right: held-out error stays near the noise floor (extrapolated rates included)
    assert table["heldout_nmad_percent"].max() < 2.0


def test_fit_outputs_and_cli(truth, noisy, tmp_path):
    from bcpmat.params import MaterialParameters
    from bcp_cli import main
    from fits.testset import save_testset

    folder = tmp_path / "ts"
    save_testset(noisy, folder)
    out = tmp_path / "fit"
    assert main(["fit", str(folder), "--free", "tau_hat", "m", "--bound", "m=2:20", "--out", str(out)]) == 0
    for f in ("parameters.json", "fit_report.md", "fit_summary.json", "curves_nmad.csv", "fit_curves.png"):
        assert (out / f).exists(), f
    p = MaterialParameters.from_json(out / "parameters.json")
    assert p.m == pytest.approx(truth.m, rel=0.02)
    summary = json.loads((out / "fit_summary.json").read_text())
    assert summary["set_nmad_percent"] < 1.2


def test_at_bound_and_correlation_warnings(truth, noisy):
    # m bounded far below its true value: the fit ends at the bound and says so
    res = Calibration(noisy, truth, ["tau_hat", "m"], bounds={"m": (2.0, 3.0)}).fit()
    assert any("m = " in w and "upper bound" in w for w in res.warnings)
