"""The menu of extra tests (fits.diagnostics.suggest): every entry simulates, the load reversal
(mode ``cyclic``) follows its signed path, and the ranking measures a real model difference."""
from __future__ import annotations

import numpy as np
import pytest

from bcpmat.presets import table2
from fits.diagnostics import suggest
from fits.testset import Curve, TestSet


@pytest.fixture(scope="module")
def testset():
    x = np.linspace(0.01, 0.5, 20)
    return TestSet("t", None, [Curve(f"c{r:g}", "compression", r, 293.0, "auto", x, np.full_like(x, 5e7))
                               for r in (1e-3, 1e-1, 2e3)])


def test_the_reversal_follows_its_signed_path(testset):
    rev = [t for t in suggest.menu(testset) if t["mode"] == "cyclic"]
    assert len(rev) == 1 and rev[0]["rate"] == 1e-3 and rev[0]["T"] == 293.0
    s = suggest._run(table2(), rev[0])
    down, up = s[:30], s[30:]
    # loading: minus the compression probe at the same strains (error-controlled simulations)
    comp = suggest._run(table2(), {"mode": "compression", "rate": 1e-3, "T": 293.0, "emax": 0.3})
    np.testing.assert_allclose(-down, np.interp(np.linspace(0.01, 0.3, 30), np.linspace(0.01, 0.3, 40), comp),
                               rtol=1e-3)
    # reversal: the stress turns tensile and ends as a tensile flow stress of the same order
    assert down.max() < 0 and up[-1] > 0.5 * abs(down[-1])
    assert np.all(np.diff(up[:20]) > 0)


def test_identical_models_are_separated_by_nothing_and_a_rate_change_by_the_fast_tests(testset):
    same = suggest.separating_tests(table2(), table2(), testset)
    assert len(same) == len(suggest.menu(testset)) == 9
    assert all(r["difference_percent"] == 0.0 for r in same)
    m = table2().all_values()["m"]
    rows = suggest.separating_tests(table2(), table2().replace(m=1.3 * m), testset)
    assert all(np.isfinite(r["difference_percent"]) for r in rows)
    # a rate exponent shows most at the highest rates (a decade above 2e3 1/s, then Hopkinson)
    assert rows[0]["test"].startswith("compression at 2e+04") and "Hopkinson" in rows[1]["test"]
    rev = [r for r in rows if r["test"].startswith("load reversal")][0]
    assert 0.5 < rev["difference_percent"] < 10
