"""The held-out confirmation: leave-one-condition-out groups and the trimmed held-out error ratio
(``fits.diagnostics.confirm``; docs/diagnostics.md, section 9)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from fits.diagnostics.confirm import cv_groups, trimmed_ratio
from fits.diagnostics.problem import Problem
from fits.testset import Curve, TestSet


def _curve(tid, rate, T=293.0, mode="compression", thermal="isothermal", group=""):
    x = np.linspace(0.01, 0.3, 12)
    return Curve(tid, mode, rate, T, thermal, x, 20e6 * (1 - np.exp(-x / 0.02)) + 10e6 * x, replicate_group=group)


def test_trimmed_ratio_by_hand():
    # seven groups: the effect lowers the error in two (0.3, 0.4 x), leaves four, loses 5 % in one
    b = [2.0, 1.0, 1.0, 1.0, 6.0, 10.0, 1.0]
    a = [2.0, 1.0, 1.0, 1.0, 2.4, 3.0, 1.05]
    # best (group 5, 0.3 x) and worst (group 6, 1.05 x) set aside: (2+1+1+1+2.4) / (2+1+1+1+6) = 7.4 / 11
    assert trimmed_ratio(a, b) == pytest.approx(7.4 / 11, rel=1e-12)
    # the median of the group ratios is 1: the two groups the effect helps are outvoted
    assert np.median(np.array(a) / np.array(b)) == 1.0
    # three groups: the middle group's ratio (the median)
    assert trimmed_ratio([0.5, 3.0, 0.9], [1.0, 1.0, 1.0]) == pytest.approx(0.9)
    # one group only the full fit constrains (a leak, 0.2 x) is set aside: nothing else gains
    assert trimmed_ratio([0.2, 1.0, 1.01, 0.99, 1.0], [1.0] * 5) == pytest.approx(3.0 / 3.0, rel=1e-2)
    # fewer than three groups: over all
    assert trimmed_ratio([1.0, 3.0], [2.0, 4.0]) == pytest.approx(4.0 / 6.0)


def test_trimmed_ratio_unpredictable_and_empty_groups():
    # one group the candidate cannot predict is the worst one and set aside; two make it infinite
    assert trimmed_ratio([math.inf, 0.5, 0.5, 0.8], [1.0] * 4) == pytest.approx(1.3 / 2.0)
    assert trimmed_ratio([math.inf, math.inf, 0.5, 0.8], [1.0] * 4) == math.inf
    # groups without a finite positive baseline error are skipped; none left -> NaN
    assert trimmed_ratio([0.5, 0.7, 0.9], [0.0, math.nan, 1.0]) == pytest.approx(0.9)
    assert math.isnan(trimmed_ratio([], []))


def test_condition_groups_split_a_temperature_series_at_one_rate():
    """Leave-one-rate-out left out every test of a temperature series run at one rate (the Arrhenius
    trials 120012 and 120146 of the seventh final run); conditions keep the other temperatures."""
    ts = TestSet("t", None, [
        _curve("a", 1e-3), _curve("b", 1e-2), _curve("c", 1e-2, 273.0), _curve("d", 1e-2, 333.0),
        _curve("e", 2e3, thermal="adiabatic", group="hop"), _curve("f", 2.2e3, thermal="adiabatic", group="hop"),
        _curve("g", 1e-2, mode="tension")])
    P = Problem(ts)
    g = cv_groups(P)
    assert len(g) == 6 and len(P.groups("rate")) == 3
    members = sorted(sorted(v) for v in g.values())
    # replicates together (2e3 and 2.2e3 1/s round to different 0.1 decades but are one group)
    assert members == [[0], [1], [2], [3], [4, 5], [6]]
    assert "compression 0.01 1/s 273 K isothermal" in g
    with pytest.raises(ValueError, match="unknown cross-validation grouping 'temperature'"):
        P.groups("temperature")


def test_fewer_than_three_conditions_fall_back_to_tests():
    ts = TestSet("t", None, [_curve("a", 1e-3, group="r"), _curve("b", 1e-3, group="r"), _curve("c", 1e-1)])
    P = Problem(ts)
    assert sorted(cv_groups(P)) == ["a", "b", "c"]
