"""Langevin function and its inverse (eight-chain model, paper eqs. 4-5).

The Langevin function is ``L(y) = coth(y) - 1/y``.  The eight-chain law needs its inverse
``L^-1(x)`` for ``0 <= x < 1``.  By default the inverse is *exact*: Kröger's approximant as
starting value, then two Newton steps on ``L(y) - x = 0`` (measured relative error < 4e-13 on
(0, 1); ``tests/bcpmat/test_langevin.py`` asserts 1e-12; docs/constitutive.md).  The classical approximants are selectable
for comparison with other codes; their maximum relative errors on (0, 1) are measured by
``tests/bcpmat/test_langevin.py`` and documented here:

============  =====================================================================  ==============
code          formula                                                                max rel. error
============  =====================================================================  ==============
``exact``     Kröger + two Newton steps (default)                                    < 4e-13
``cohen``     Cohen (1991) rounded Padé  x (3 - x^2) / (1 - x^2)                      4.94 %
``jedynak``   Jedynak (2015)  x (3 - 2.6 x + 0.7 x^2) / ((1 - x)(1 + 0.1 x))          1.52 %
``bergstrom`` Bergström (1999)  1.31446 tan(1.58986 x) + 0.91209 x  (|x| < 0.84136),  0.064 %
              1 / (sign(x) - x) otherwise
``kroger``    Kröger (2015)  x (3 - 1.00651 x^2 - 0.962251 x^4 + 1.47353 x^6         0.078 %
              - 0.48953 x^8) / ((1 - x)(1 + 1.01524 x))
============  =====================================================================  ==============

The error column is the bound the test asserts: the maximum over (0, 1) measured on a 2e5-point grid
with this implementation, rounded up (Cohen's 4.94 % and Jedynak's 1.5 % agree with the values the
authors publish).  Near x -> 1 the problem itself is ill-conditioned (dy/y ~ y dx): the exact method
reaches the precision of the double ``x``.
"""
from __future__ import annotations

import math

import numba as nb
import numpy as np

from bcpmat.errors import InputError

__all__ = [
    "METHODS",
    "langevin",
    "langevin_derivative",
    "inverse_langevin",
    "inv_langevin_scalar",
    "inv_langevin_deriv",
    "inv_langevin_deriv_near",
    "inv_langevin_derivative_scalar",
    "kroger",
    "langevin_series",
    "langevin_derivative_series",
    "newton_terms_exp",
]

#: approximant names -> integer code used inside compiled kernels
METHODS = {"exact": 0, "cohen": 1, "jedynak": 2, "bergstrom": 3, "kroger": 4}


_INLINE = dict(cache=True, error_model="numpy", inline="always")


@nb.njit(**_INLINE)
def langevin_series(y):
    """L(y) by its series y/3 - y^3/45 + 2y^5/945 - y^7/4725 + 2y^9/93555 (|y| < 0.1)."""
    y2 = y * y
    return y * (1.0 / 3.0 + y2 * (-1.0 / 45.0 + y2 * (2.0 / 945.0 + y2 * (-1.0 / 4725.0 + y2 * (2.0 / 93555.0)))))


@nb.njit(**_INLINE)
def langevin_derivative_series(y):
    """dL/dy by its series 1/3 - y^2/15 + 2y^4/189 - y^6/675 + 2y^8/10395 (|y| < 0.1)."""
    y2 = y * y
    return 1.0 / 3.0 + y2 * (-1.0 / 15.0 + y2 * (2.0 / 189.0 + y2 * (-1.0 / 675.0 + y2 * (2.0 / 10395.0))))


@nb.njit(**_INLINE)
def newton_terms_exp(y, x, ex):
    """Residual ``L(y) - x`` and slope ``L'(y)`` of the Newton step on L(y) = x, written with one
    exponential ``ex = exp(-2y)`` (the caller supplies it: libm's or ``bcpmat.vmath``'s); y > 0."""
    iom = 1.0 / (1.0 - ex)
    iy = 1.0 / y
    return (1.0 + ex) * iom - iy - x, iy * iy - 4.0 * ex * iom * iom


@nb.njit(**_INLINE)
def kroger(x, ax):
    """Kröger's (2015) approximant of L^-1(x), ``ax = |x|`` (also the exact method's start)."""
    x2 = x * x
    num = 3.0 - 1.00651 * x2 - 0.962251 * x2 * x2 + 1.47353 * x2 * x2 * x2 - 0.48953 * x2 * x2 * x2 * x2
    return x * num / ((1.0 - ax) * (1.0 + 1.01524 * ax))


@nb.njit(cache=True, fastmath=False)
def langevin_scalar(y):
    """Langevin function ``L(y) = coth(y) - 1/y`` (series near 0 to avoid cancellation)."""
    ay = abs(y)
    if ay < 0.1:
        return langevin_series(y)
    if ay > 20.0:
        return math.copysign(1.0, y) - 1.0 / y
    return 1.0 / math.tanh(y) - 1.0 / y


@nb.njit(cache=True, fastmath=False)
def langevin_derivative_scalar(y):
    """dL/dy = 1/y^2 - 1/sinh(y)^2 (series near 0)."""
    ay = abs(y)
    if ay < 0.1:
        return langevin_derivative_series(y)
    if ay > 20.0:
        return 1.0 / (y * y)
    s = math.sinh(y)
    return 1.0 / (y * y) - 1.0 / (s * s)


@nb.njit(cache=True)
def _approx(x, method):
    ax = abs(x)
    if method == 1:  # Cohen rounded Pade
        return x * (3.0 - x * x) / (1.0 - x * x)
    if method == 2:  # Jedynak 2015
        return x * (3.0 - 2.6 * ax + 0.7 * x * x) / ((1.0 - ax) * (1.0 + 0.1 * ax))
    if method == 4:  # Kroger 2015
        return kroger(x, ax)
    # Bergstrom piecewise (also the start value of the exact method)
    if ax < 0.84136:
        return 1.31446 * math.tan(1.58986 * x) + 0.91209 * x
    return 1.0 / (math.copysign(1.0, x) - x)


@nb.njit(cache=True, error_model="numpy")
def inv_langevin_deriv(x, method):
    """Inverse Langevin ``y = L^-1(x)`` and its derivative ``dy/dx = 1/L'(y)`` (|x| < 1).

    ``method``: 0 exact, 1 Cohen, 2 Jedynak, 3 Bergström, 4 Kröger (see module doc).  The exact
    method takes Kröger's approximant (max. rel. error 7.7e-4) and two Newton steps written with
    one exponential each (error squared twice: < 1e-12); for |x| < 1e-3 a 4-term series is used.
    The derivative of an approximant is the exact derivative of that approximant's y (through
    1/L'(y)), which is what a consistent Newton needs for the exact method.
    """
    ax = abs(x)
    if method == 0 and ax < 1e-3:
        x2 = x * x
        y = x * (3.0 + x2 * (1.8 + x2 * (297.0 / 175.0 + x2 * (1539.0 / 875.0))))
        return y, 3.0 + x2 * (5.4 + x2 * (297.0 / 35.0 + x2 * (1539.0 / 125.0)))
    if method != 0:
        y = _approx(x, method)
        return y, 1.0 / langevin_derivative_scalar(y)
    y = _approx(ax, 4)  # Kroger: rational (no tan), max rel. error 7.7e-4
    d = 1.0
    for _ in range(2):
        if y < 0.1:
            f = langevin_scalar(y) - ax
            d = langevin_derivative_scalar(y)
        else:
            f, d = newton_terms_exp(y, ax, math.exp(-2.0 * y))
        y -= f / d
    return math.copysign(y, x), 1.0 / d


@nb.njit(cache=True, error_model="numpy")
def inv_langevin_deriv_near(x, method, x_ref, y_ref, dy_ref):
    """``inv_langevin_deriv`` warm-started from a nearby known point ``(x_ref, y_ref = L^-1(x_ref),
    dy_ref = dy/dx(x_ref))`` (e.g. the previous Newton iterate of a kernel).

    Exact method only (other methods and far-away or tiny ``x`` go to ``inv_langevin_deriv``): the
    linear extrapolation ``y_ref + dy_ref (x - x_ref)`` is refined by Newton steps on
    ``L(y) - x = 0`` until a step is below 1e-8 relative (the relative error of a Newton step on
    L is at most the square of the previous one, so the result is exact to ~1e-16 relative).
    Returns (y, dy/dx).
    """
    ax = abs(x)
    axr = abs(x_ref)
    if method != 0 or ax < 0.01 or not (abs(ax - axr) <= 0.02 * axr * (1.0 - axr)) or not (y_ref > 0.1):
        return inv_langevin_deriv(x, method)
    y = y_ref + dy_ref * (ax - axr)
    for _ in range(4):
        if not (y > 0.1):
            break
        f, d = newton_terms_exp(y, ax, math.exp(-2.0 * y))
        idd = 1.0 / d
        dy = f * idd
        y -= dy
        if abs(dy) <= 1e-8 * y:
            return math.copysign(y, x), idd
    return inv_langevin_deriv(x, method)


@nb.njit(cache=True, error_model="numpy")
def inv_langevin_scalar(x, method):
    """Inverse Langevin function of ``x`` (|x| < 1) by the approximant ``method`` (integer code).

    Parameters
    ----------
    x : float
        normalised chain stretch, ``|x| < 1``.
    method : int
        0 exact (Newton-refined), 1 Cohen, 2 Jedynak, 3 Bergström, 4 Kröger (see module doc).
    """
    y, _ = inv_langevin_deriv(x, method)
    return y


@nb.njit(cache=True)
def inv_langevin_derivative_scalar(y):
    """d L^-1(x)/dx expressed through ``y = L^-1(x)``: 1 / L'(y)."""
    return 1.0 / langevin_derivative_scalar(y)


@nb.vectorize(["float64(float64)"], cache=True)
def langevin(y):
    """Vectorised Langevin function."""
    return langevin_scalar(y)


@nb.vectorize(["float64(float64)"], cache=True)
def langevin_derivative(y):
    """Vectorised derivative of the Langevin function."""
    return langevin_derivative_scalar(y)


@nb.njit(cache=True)
def _inv_array(x, method, out):
    for i in range(x.size):
        out[i] = inv_langevin_scalar(x[i], method)


def inverse_langevin(x, method: str = "exact"):
    """Inverse Langevin function (NumPy, vectorised).

    Parameters
    ----------
    x : array_like
        values with ``|x| < 1``.
    method : str
        one of ``exact`` (default), ``cohen``, ``jedynak``, ``bergstrom``, ``kroger``.

    Raises
    ------
    ValueError
        for an unknown method or ``|x| >= 1`` (the chain would be at or beyond its locking stretch).
    """
    if method not in METHODS:
        raise InputError(f"unknown inverse-Langevin method {method!r}; choose one of {sorted(METHODS)}")
    arr = np.asarray(x, dtype=float)
    bad = ~(np.abs(arr) < 1.0)
    if np.any(bad):
        v = arr[bad].ravel()[0]
        raise InputError(f"inverse Langevin needs |x| < 1 (chain below locking stretch); got x = {v!r}")
    flat = np.ascontiguousarray(arr.ravel())
    out = np.empty_like(flat)
    _inv_array(flat, METHODS[method], out)
    return out.reshape(arr.shape) if arr.ndim else float(out[0])
