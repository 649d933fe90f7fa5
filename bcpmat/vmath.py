"""Elementary functions written in plain arithmetic, so that LLVM can vectorise loops that call them.

numba compiles ``math.exp``, ``math.log``, ``math.acos`` ... to calls into the C library, one
value at a time; a loop containing such a call is not vectorised (numba's SVML path needs an
SVML-patched LLVM, which the PyPI llvmlite is not).  The functions here use only +, *, /, sqrt,
min/max, comparisons and bit casts between float64 and int64 (an LLVM ``bitcast``, see ``f2i`` and
``i2f``), all of which have SIMD forms, so a loop over points that calls them runs 4 or 8 points
per instruction (AVX2 / AVX-512).  They are used by the block kernel (``bcpmat._kernel_block``)
and by the eigen-solvers of ``bcpmat.tensor3``.

Accuracy (``tests/bcpmat/test_vmath.py``, against NumPy/libm): ``vexp``, ``vlog``, ``vacos``,
``vsincos_third`` within 4 ulp on their domains; ``vpow(x, a) = vexp(a vlog(x))`` within
``(|a ln x| + 4)`` ulp.  Domains and special values:

* ``vexp(x)``: exact-to-round-off for -708 <= x <= 709.78; 0 below -708 (instead of the subnormal
  result, an absolute difference below 2.3e-308); +inf above; NaN -> NaN.
* ``vlog(x)``: x > 0 including subnormals; 0 -> -inf; x < 0 or NaN -> NaN; +inf -> +inf.
* ``vacos(r)``: -1 <= r <= 1 (the caller clamps); NaN -> NaN.
* ``vsincos_third(phi)``: 0 <= phi <= pi/3 only (the angle of the trigonometric cubic solution);
  a Taylor series without range reduction.

All series are Taylor series of the function (coefficients are exact rationals: no fitted
constants), evaluated by Horner's rule; the number of terms is set so that the truncation error
is below 1e-17 relative on the domain.
"""
from __future__ import annotations

import math

import numba as nb
from llvmlite import ir
from numba import types
from numba.extending import intrinsic

__all__ = ["f2i", "i2f", "vsqrt", "prefer_wide_vectors", "vexp", "vlog", "vpow", "vacos", "vsincos_third"]

_OPTS = dict(cache=True, error_model="numpy", forceinline=True)


@intrinsic
def f2i(typingctx, x):
    """The bits of a float64 as an int64 (LLVM bitcast, no conversion)."""
    if x != types.float64:
        return None

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.IntType(64))

    return types.int64(types.float64), codegen


@intrinsic
def i2f(typingctx, x):
    """The float64 whose bits are the int64 ``x`` (LLVM bitcast, no conversion)."""
    if x != types.int64:
        return None

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.DoubleType())

    return types.float64(types.int64), codegen


@intrinsic
def vsqrt(typingctx, x):
    """Square root as the LLVM intrinsic (one vsqrtpd; NaN for x < 0).  numba's ``math.sqrt`` calls
    the C library's ``sqrt``, which may set errno and so is not vectorised."""
    if x != types.float64:
        return None

    def codegen(context, builder, signature, args):
        fn = builder.module.declare_intrinsic("llvm.sqrt", [ir.DoubleType()])
        return builder.call(fn, args)

    return types.float64(types.float64), codegen


@intrinsic
def prefer_wide_vectors(typingctx):
    """Ask LLVM to vectorise the calling function with the widest vectors the CPU has (512-bit
    with AVX-512; LLVM's default for recent Intel CPUs is 256-bit).  Emits no code: it sets the
    function attribute ``"prefer-vector-width"="512"`` on the function being compiled.  llvmlite
    only lets known enum attributes through ``attributes.add``, so the string attribute goes in
    with ``set.add``; if a future llvmlite refuses it, this does nothing (256-bit vectors)."""
    def codegen(context, builder, signature, args):
        try:
            set.add(builder.function.attributes, '"prefer-vector-width"="512"')
        except Exception:  # noqa: BLE001  (an optimisation hint only)
            pass
        return context.get_dummy_value()

    return types.none(), codegen


_LOG2E = 1.4426950408889634
# ln 2 split so that k * _LN2_HI is exact for |k| < 2^11 (Cody-Waite range reduction)
_LN2_HI = 0.6931471803691238
_LN2_LO = 1.9082149292705877e-10
_ROUND = 6755399441055744.0  # 1.5 * 2^52: x + _ROUND rounds x to an integer in the low bits
_MANT = 0x000FFFFFFFFFFFFF
_ONE_BITS = 0x3FF0000000000000
_SQRT2 = 1.4142135623730951
_TINY = 2.2250738585072014e-308  # smallest normal float64
_TWO52 = 4503599627370496.0


@nb.njit(**_OPTS)
def vexp(x):
    """e^x (see the module doc for domain and accuracy).

    x = k ln2 + r with |r| <= ln2/2, e^r by its Taylor series to r^13/13! (truncation < 5e-18),
    2^k built from the exponent bits.
    """
    # (comparisons, not min/max: numba's min/max are calls that block vectorisation)
    xc = x if x > -708.0 else -708.0
    xc = xc if xc < 709.78 else 709.78
    t = xc * _LOG2E + _ROUND
    k = t - _ROUND
    r = (xc - k * _LN2_HI) - k * _LN2_LO
    p = 1.0 / 6227020800.0
    p = p * r + 1.0 / 479001600.0
    p = p * r + 1.0 / 39916800.0
    p = p * r + 1.0 / 3628800.0
    p = p * r + 1.0 / 362880.0
    p = p * r + 1.0 / 40320.0
    p = p * r + 1.0 / 5040.0
    p = p * r + 1.0 / 720.0
    p = p * r + 1.0 / 120.0
    p = p * r + 1.0 / 24.0
    p = p * r + 1.0 / 6.0
    p = p * r + 0.5
    p = p * r + 1.0
    p = p * r + 1.0
    ki = f2i(t) - f2i(_ROUND)
    # 2^k as 2 * 2^(k-1): k reaches 1024 near the overflow threshold, -1021 at x = -708
    res = (p * i2f((ki + 1022) << 52)) * 2.0
    res = 0.0 if x < -708.0 else res
    res = math.inf if x > 709.78 else res
    return x if x != x else res


@nb.njit(**_OPTS)
def vlog(x):
    """Natural logarithm (see the module doc for domain and accuracy).

    x = 2^e m with sqrt(1/2) < m <= sqrt(2); ln m = 2 atanh(s), s = (m - 1)/(m + 1), |s| < 0.1716,
    by the series 2 s (1 + s^2/3 + s^4/5 + ...) to s^24 (truncation < 1e-18).
    """
    sub = x < _TINY
    xs = x * _TWO52 if sub else x
    bits = f2i(xs)
    e = ((bits >> 52) & 0x7FF) - 1023
    e = e - 52 if sub else e
    m = i2f((bits & _MANT) | _ONE_BITS)
    big = m > _SQRT2
    m = 0.5 * m if big else m
    e = e + 1 if big else e
    s = (m - 1.0) / (m + 1.0)
    z = s * s
    q = 1.0 / 25.0
    q = q * z + 1.0 / 23.0
    q = q * z + 1.0 / 21.0
    q = q * z + 1.0 / 19.0
    q = q * z + 1.0 / 17.0
    q = q * z + 1.0 / 15.0
    q = q * z + 1.0 / 13.0
    q = q * z + 1.0 / 11.0
    q = q * z + 1.0 / 9.0
    q = q * z + 1.0 / 7.0
    q = q * z + 1.0 / 5.0
    q = q * z + 1.0 / 3.0
    s2 = 2.0 * s
    fe = float(e)
    res = fe * _LN2_HI + (s2 + s2 * z * q + fe * _LN2_LO)
    res = -math.inf if x == 0.0 else res
    res = math.inf if x == math.inf else res
    return res if x >= 0.0 else math.nan


@nb.njit(**_OPTS)
def vpow(x, a):
    """x^a for x > 0 as vexp(a vlog(x)); 0 for x == 0 and a > 0."""
    res = vexp(a * vlog(x))
    return 0.0 if x == 0.0 and a > 0.0 else res


@nb.njit(**_OPTS)
def _asin_half(z):
    """asin(z) for 0 <= z <= 1/2: Taylor series sum_k (2k)!/(4^k k!^2 (2k+1)) z^(2k+1) to k = 24
    (truncation < 1e-18 relative at z = 1/2); the coefficients are the exact rationals."""
    u = z * z
    q = 8061900920775.0 / 3448068464705536.0
    q = q * u + 514589420475.0 / 206708186021888.0
    q = q * u + 17534158031.0 / 6597069766656.0
    q = q * u + 67282234305.0 / 23639499997184.0
    q = q * u + 34461632205.0 / 11269994184704.0
    q = q * u + 1472719325.0 / 446676598784.0
    q = q * u + 2268783825.0 / 635655159808.0
    q = q * u + 116680311.0 / 30064771072.0
    q = q * u + 100180065.0 / 23622320128.0
    q = q * u + 9694845.0 / 2080374784.0
    q = q * u + 5014575.0 / 973078528.0
    q = q * u + 1300075.0 / 226492416.0
    q = q * u + 676039.0 / 104857600.0
    q = q * u + 88179.0 / 12058624.0
    q = q * u + 46189.0 / 5505024.0
    q = q * u + 12155.0 / 1245184.0
    q = q * u + 6435.0 / 557056.0
    q = q * u + 143.0 / 10240.0
    q = q * u + 231.0 / 13312.0
    q = q * u + 63.0 / 2816.0
    q = q * u + 35.0 / 1152.0
    q = q * u + 5.0 / 112.0
    q = q * u + 3.0 / 40.0
    q = q * u + 1.0 / 6.0
    q = q * u + 1.0
    return z * q


_HALF_PI = 1.5707963267948966
_PI = 3.141592653589793


@nb.njit(**_OPTS)
def vacos(r):
    """arccos(r) for -1 <= r <= 1 (see the module doc).

    |r| <= 1/2: pi/2 - asin(r); |r| > 1/2: acos(|r|) = 2 asin(sqrt((1 - |r|)/2)) (accurate near
    |r| = 1, where acos is small), acos(-|r|) = pi - acos(|r|).
    """
    t = abs(r)
    small = t <= 0.5
    z = t if small else vsqrt(0.5 * (1.0 - t))
    a = _asin_half(z)
    res_small = _HALF_PI - (a if r >= 0.0 else -a)
    res_big = 2.0 * a if r >= 0.0 else _PI - 2.0 * a
    res = res_small if small else res_big
    return r if r != r else res


@nb.njit(**_OPTS)
def vsincos_third(phi):
    """(sin phi, cos phi) for 0 <= phi <= pi/3 by Taylor series (to phi^21/21! and phi^20/20!,
    truncation < 1e-18); no range reduction, so only for that domain."""
    z = phi * phi
    c = 1.0 / 2432902008176640000.0
    c = c * z - 1.0 / 6402373705728000.0
    c = c * z + 1.0 / 20922789888000.0
    c = c * z - 1.0 / 87178291200.0
    c = c * z + 1.0 / 479001600.0
    c = c * z - 1.0 / 3628800.0
    c = c * z + 1.0 / 40320.0
    c = c * z - 1.0 / 720.0
    c = c * z + 1.0 / 24.0
    c = c * z - 0.5
    c = c * z + 1.0
    s = 1.0 / 51090942171709440000.0
    s = s * z - 1.0 / 121645100408832000.0
    s = s * z + 1.0 / 355687428096000.0
    s = s * z - 1.0 / 1307674368000.0
    s = s * z + 1.0 / 6227020800.0
    s = s * z - 1.0 / 39916800.0
    s = s * z + 1.0 / 362880.0
    s = s * z - 1.0 / 5040.0
    s = s * z + 1.0 / 120.0
    s = s * z - 1.0 / 6.0
    s = s * z + 1.0
    return phi * s, c
