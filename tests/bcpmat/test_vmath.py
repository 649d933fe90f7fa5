"""Accuracy and special values of the vectorisable elementary functions (bcpmat.vmath) against
NumPy's (libm's) implementations, in units in the last place (ulp) of the reference."""
import math

import numba as nb
import numpy as np
import pytest

from bcpmat.vmath import vacos, vexp, vlog, vpow, vsincos_third, vsqrt


@nb.njit
def _apply(x, which, out):
    for i in range(x.size):
        if which == 0:
            out[i] = vexp(x[i])
        elif which == 1:
            out[i] = vlog(x[i])
        elif which == 2:
            out[i] = vacos(x[i])
        elif which == 3:
            out[i] = vsincos_third(x[i])[0]
        elif which == 4:
            out[i] = vsincos_third(x[i])[1]
        elif which == 5:
            out[i] = vsqrt(x[i])
        else:
            out[i] = vpow(x[i], 5.29)


def _f(x, which):
    x = np.asarray(x, dtype=float)
    out = np.empty_like(x)
    _apply(x, which, out)
    return out


def _ulp(got, ref):
    return np.max(np.abs(got - ref) / np.spacing(np.abs(ref)))


_rng = np.random.default_rng(7)
CASES = [
    ("exp wide", 0, _rng.uniform(-708.0, 709.7, 200_000), np.exp, 2.0),
    ("exp near 0", 0, _rng.uniform(-1e-3, 1e-3, 50_000), np.exp, 2.0),
    ("exp moderate", 0, _rng.uniform(-5.0, 5.0, 200_000), np.exp, 2.0),
    ("log wide", 1, np.exp(_rng.uniform(-700.0, 700.0, 200_000)), np.log, 3.0),
    ("log near 1", 1, 1.0 + _rng.uniform(-1e-6, 1e-6, 50_000), np.log, 3.0),
    ("log [0.5, 2]", 1, _rng.uniform(0.5, 2.0, 200_000), np.log, 3.0),
    ("log subnormal", 1, _rng.uniform(5e-324, 2.2e-308, 50_000), np.log, 3.0),
    ("acos", 2, _rng.uniform(-1.0, 1.0, 200_000), np.arccos, 3.0),
    ("acos near 1", 2, 1.0 - _rng.uniform(0.0, 1e-8, 50_000), np.arccos, 3.0),
    ("acos near -1", 2, -1.0 + _rng.uniform(0.0, 1e-8, 50_000), np.arccos, 3.0),
    ("sin [0, pi/3]", 3, _rng.uniform(1e-6, np.pi / 3, 200_000), np.sin, 2.0),
    ("cos [0, pi/3]", 4, _rng.uniform(0.0, np.pi / 3, 200_000), np.cos, 2.0),
    ("sqrt", 5, np.exp(_rng.uniform(-700.0, 700.0, 50_000)), np.sqrt, 0.5),
]


@pytest.mark.parametrize("name, which, x, ref, max_ulp", CASES, ids=[c[0] for c in CASES])
def test_accuracy_in_ulp(name, which, x, ref, max_ulp):
    assert _ulp(_f(x, which), ref(x)) <= max_ulp


def test_pow_relative_error_bound():
    """vpow = vexp(a vlog x): relative error within (|a ln x| + 4) ulp, as documented."""
    x = np.exp(_rng.uniform(-30.0, 30.0, 100_000))
    got = _f(x, 6)
    ref = x ** 5.29
    bound = (np.abs(5.29 * np.log(x)) + 4.0) * np.finfo(float).eps
    assert np.all(np.abs(got / ref - 1.0) <= bound)


def test_special_values():
    e = _f([0.0, -800.0, 800.0, math.nan, -math.inf, math.inf], 0)
    assert e[0] == 1.0 and e[1] == 0.0 and e[2] == math.inf and math.isnan(e[3])
    assert e[4] == 0.0 and e[5] == math.inf
    g = _f([0.0, -1.0, math.inf, math.nan, 1.0, 5e-324], 1)
    assert g[0] == -math.inf and math.isnan(g[1]) and g[2] == math.inf and math.isnan(g[3])
    assert g[4] == 0.0 and g[5] == pytest.approx(math.log(5e-324), rel=1e-15)
    a = _f([1.0, -1.0, 0.0, 0.5, -0.5, math.nan], 2)
    assert a[0] == 0.0 and a[1] == pytest.approx(math.pi, rel=1e-16) and a[2] == pytest.approx(math.pi / 2, rel=1e-16)
    assert a[3] == pytest.approx(math.pi / 3, rel=2e-16) and a[4] == pytest.approx(2 * math.pi / 3, rel=2e-16)
    assert math.isnan(a[5])
    assert math.isnan(_f([-1.0], 5)[0])
    assert _f([0.0], 6)[0] == 0.0


def test_loops_over_them_are_vectorised():
    """The point of the module: a loop calling them compiles to SIMD code (packed double vectors
    in the optimised LLVM IR), unlike the same loop with math.exp."""
    @nb.njit(error_model="numpy")
    def loop(x, out):
        for i in range(x.size):
            out[i] = vexp(vlog(x[i]) * 0.5) + vacos(0.5 * vsincos_third(x[i] * 1e-3)[1])

    x = np.linspace(0.5, 2.0, 64)
    out = np.empty_like(x)
    loop(x, out)
    ir = loop.inspect_llvm(loop.signatures[0])
    assert "x double>" in ir
    np.testing.assert_allclose(out, np.sqrt(x) + np.arccos(0.5 * np.cos(x * 1e-3)), rtol=1e-15)
