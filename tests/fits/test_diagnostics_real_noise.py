"""Issue 12's three cases, part 1: a correct model must read ``adequate`` on data from an independent
implementation of the Table 2 model (the benchmark's reference simulator, scipy ``solve_ivp``, no
bcpmat code) with the exact generating parameters handed in, under the noise of real laboratories:

* white noise only, 0.4 % of each curve's peak;
* errors correlated along the curve over 0.1 in strain, 1 % amplitude (ringing, drift, friction);
* specimen-to-specimen scale scatter of 5 % (the upper end of real campaigns: 1-5 %).

And part 2: base-model effects that are switched off are effects.  A model with q = 0 (eq. 9 off)
on data at two temperatures: the default baseline does not free q; ``temperature_dependent_flow`` is
tested, named, and the report says what value the data need.
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

import bcpmat
sys.path.insert(0, str(Path(__file__).parent))  # the test helpers (diag_data)
from diag_data import add_noise
from fits.diagnostics import default_free, diagnose
from fits.synthetic import TestDesign, make_testset
from fits.testset import Curve, TestSet

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "benchmarks" / "diagnosis_benchmark"))
import refsim  # noqa: E402

RATES = (1e-3, 1e-2, 1e-1, 1e1, 1e3, 8e3)


@pytest.fixture(scope="module")
def clean_set():
    """Six compression curves from the reference simulator (Table 2, 293 K; adiabatic from 1 1/s)."""
    mat = refsim.RefMaterial({})
    curves = []
    for r in RATES:
        x = np.linspace(0.005, 0.6 if r < 1e2 else 0.4, 40)
        s, _, _ = refsim.simulate(mat, "compression", r, x, 293.0, r >= 1.0)
        curves.append(Curve(f"c_{r:g}", "compression", r, 293.0, "adiabatic" if r >= 1.0 else "isothermal", x, s))
    return TestSet("independent", None, curves)


def _noisy(clean, kind, seed=4):
    rng = np.random.default_rng(seed)
    if kind == "white":       # 0.4 % of the peak, absolute per curve
        return TestSet(clean.name, None, [Curve(c.test_id, c.mode, c.strain_rate_1_per_s, c.temperature_K, c.thermal,
                                                c.true_strain, c.true_stress_Pa + 0.004 * c.true_stress_Pa.max()
                                                * rng.normal(size=c.true_strain.size)) for c in clean])
    if kind == "correlated":
        return add_noise(clean, 0.001, 0.01, 0.1, seed)
    return add_noise(clean, 0.002, 0.0, 0.05, seed, scatter=0.05)


@pytest.mark.parametrize("kind", ["white", "correlated", "scatter"])
def test_correct_model_reads_adequate(clean_set, kind):
    d = diagnose(_noisy(clean_set, kind), bcpmat.presets.table2(), progress=None, suggest=False)
    assert d.verdict == "adequate", (kind, d.to_dict()["evidence"])
    nz = d.steps[0].noise
    if kind == "scatter":      # the scatter is found (5 % drawn on six curves)
        assert 1.5 < nz["scatter_percent"] < 10
    if kind == "correlated":
        assert nz["correlated_percent"] > 0.4


def test_switched_off_temperature_dependence_is_an_effect():
    truth = bcpmat.presets.table2()                         # q = -0.62
    design = [TestDesign("compression", r, T, 0.6, 20, "isothermal") for T in (293.0, 333.0) for r in (1e-3, 1e-1)]
    ts = add_noise(make_testset(truth, design, noise=0.0, name="two temperatures"), 0.004, 0.004, 0.05, 8)
    model = truth.replace(q=0.0)
    free = default_free(model, ts)
    assert "q" not in free
    d = diagnose(ts, model, progress=None, suggest=False)
    assert d.verdict == "missing_effect" and d.top_effect == "temperature_dependent_flow", d.to_dict()["evidence"]
    found = [f for f in d.steps[0].findings if f.startswith("the data need q = ")]
    assert found and "your model had 0" in found[0], d.steps[0].findings
    q = d.steps[0].confirmations["temperature_dependent_flow"]["values"]["q"]
    assert q == pytest.approx(-0.62, abs=0.15)
