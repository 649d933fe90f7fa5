"""Pochhammer-Chree dispersion of a round elastic bar and wave propagation along a bar.

* :func:`rayleigh_wave_speed`: ``c_R / c_S``, root in (0, 1) of
  ``(2 - x^2)^2 - 4 sqrt(1 - x^2) sqrt(1 - k x^2) = 0``, ``k = (1 - 2 nu) / (2 (1 - nu))``;
* :func:`pochhammer_chree_velocity`: first longitudinal mode phase speed ``c / c0`` at
  ``ka = 2 pi a / Lambda``, the lowest root of the Pochhammer frequency equation
  (``alpha^2 = k^2 (c^2/c_L^2 - 1)``, ``beta^2 = k^2 (c^2/c_S^2 - 1)``)::

      (2/a)(beta^2 + k^2) alpha J1(alpha a) J1(beta a) - (beta^2 - k^2)^2 J0(alpha a) J1(beta a)
          - 4 k^2 alpha beta J1(alpha a) J0(beta a) = 0

  tabulated on 400 points of ``0 < ka <= 40``; small-ka limit (Rayleigh-Love)
  ``c/c0 = 1 - nu^2 (ka)^2 / 4``;
* :func:`propagate`: a signal after travelling a distance d along a bar,
  ``Y(f) = X(f) exp(-i 2 pi f d / c(f))`` (or the pure delay ``x(t - d/c0)``), and
  :func:`dispersion_residual`, the part of that phase that is not the bulk delay
  (also used by :mod:`fits.shpb.reduction` to move the gauge waves to the specimen faces).

Units: SI (m, s, Hz, m/s).  Phase only: the radial non-uniformity of strain (amplitude factor)
is neglected.  See ``docs/shpb.md`` section 3.
"""
from __future__ import annotations

import functools
import math
from typing import TYPE_CHECKING

import numpy as np

from .errors import ShpbError

if TYPE_CHECKING:
    from .records import BarProperties

__all__ = ["pochhammer_chree_velocity", "rayleigh_wave_speed", "propagate",
           "dispersion_residual"]


def rayleigh_wave_speed(nu: float) -> float:
    """Rayleigh surface-wave speed / shear speed ``c_R / c_S`` for Poisson's ratio ``nu``.

    Root in (0, 1) of ``(2 - x^2)^2 - 4 sqrt(1 - x^2) sqrt(1 - k x^2) = 0`` with
    ``k = c_S^2 / c_L^2 = (1 - 2 nu) / (2 (1 - nu))``.
    """
    from scipy.optimize import brentq

    k = (1 - 2 * nu) / (2 * (1 - nu))
    f = lambda x: (2 - x * x) ** 2 - 4 * math.sqrt(1 - x * x) * math.sqrt(1 - k * x * x)
    return brentq(f, 0.5, 0.9999999)


def _pc_function(c, xi, nu):
    """Pochhammer frequency equation (first family, longitudinal), divided by beta, real.

    With wavenumber k, radius a, ``xi = k a``, phase speed c (in units of c0) and
    ``alpha^2 = k^2 (c^2/c_L^2 - 1)``, ``beta^2 = k^2 (c^2/c_S^2 - 1)``::

        (2/a)(beta^2 + k^2) [alpha J1(alpha a)] [J1(beta a)/beta]
            - (beta^2 - k^2)^2 J0(alpha a) [J1(beta a)/beta] - 4 k^2 [alpha J1(alpha a)] J0(beta a)

    Imaginary alpha = i p or beta = i q use J0(i z) = I0(z), z J1(z) -> -p I1(p a) and
    J1(i q a)/(i q) = I1(q a)/q, so the function is real.  Units: a = 1.
    """
    from scipy.special import i0, i1, j0, j1

    cl2 = (1 - nu) / ((1 + nu) * (1 - 2 * nu))  # (c_L/c0)^2
    cs2 = 1 / (2 * (1 + nu))  # (c_S/c0)^2
    k = xi
    a2 = k * k * (c * c / cl2 - 1)
    b2 = k * k * (c * c / cs2 - 1)

    def zj1_j0(s2):  # (s J1(s), J0(s)) for s^2 = s2, a = 1
        s = np.sqrt(np.abs(s2))
        return np.where(s2 >= 0, s * j1(s), -s * i1(s)), np.where(s2 >= 0, j0(s), i0(s))

    A1, A0 = zj1_j0(a2)
    b = np.sqrt(np.abs(b2))
    with np.errstate(invalid="ignore", divide="ignore"):
        C1 = np.where(b2 >= 0, j1(b) / b, i1(b) / b)
    C1 = np.where(b < 1e-8, 0.5, C1)
    B0 = np.where(b2 >= 0, j0(b), i0(b))
    return 2 * (b2 + k * k) * A1 * C1 - (b2 - k * k) ** 2 * A0 * C1 - 4 * k * k * A1 * B0


@functools.lru_cache(maxsize=16)
def _pc_table(nu: float, xi_max: float = 40.0, n: int = 400):
    """First-mode phase speed c/c0 on a grid of xi = k a (cached per nu)."""
    from scipy.optimize import brentq

    cr = rayleigh_wave_speed(nu) / math.sqrt(2 * (1 + nu))  # c_R / c0
    xis = np.concatenate([[0.0], np.geomspace(1e-3, xi_max, n)])
    cs = np.empty_like(xis)
    cs[0] = 1.0
    grid = np.linspace(cr * 0.9, 1.0, 2001)  # the first mode dips ~0.3 % below c_R
    for m, xi in enumerate(xis[1:], start=1):
        f = _pc_function(grid, xi, nu)
        sc = np.flatnonzero(np.sign(f[:-1]) * np.sign(f[1:]) <= 0)
        if sc.size == 0:
            raise ShpbError(f"Pochhammer-Chree: no first-mode root at ka = {xi:g}, nu = {nu}")
        i = sc[0]  # the lowest root is the first mode
        cs[m] = brentq(lambda c: float(_pc_function(np.array(c), xi, nu)), grid[i], grid[i + 1],
                       xtol=1e-13)
    return xis, cs


def pochhammer_chree_velocity(ka, nu: float) -> np.ndarray:
    """First longitudinal mode phase speed ``c / c0`` of a round elastic bar.

    Solves the Pochhammer-Chree frequency equation (see :func:`_pc_function`) for the lowest
    root at each dimensionless wavenumber ``ka = 2 pi a / Lambda`` (a bar radius, Lambda
    wavelength); tabulated on 400 points of ``0 < ka <= 40`` and interpolated. Beyond 40 the
    value at 40 is used (within 0.1 % of the Rayleigh speed, the asymptote).
    Small ``ka`` limit (Rayleigh-Love): ``c/c0 = 1 - nu^2 (ka)^2 / 4``.
    """
    xis, cs = _pc_table(round(float(nu), 6))
    return np.interp(np.asarray(ka, float), xis, cs)


def _speed_of_frequency(f, bar: BarProperties) -> np.ndarray:
    """Phase speed [m/s] of the first mode at frequency f [Hz] (omega a / c0 = xi c/c0)."""
    xis, cs = _pc_table(round(float(bar.nu), 6))
    wa = xis * cs  # omega a / c0, increasing
    if np.any(np.diff(wa) <= 0):
        raise ShpbError("Pochhammer-Chree table: omega(k) not increasing")
    w = 2 * np.pi * np.asarray(f, float) * bar.radius_m / bar.c0_m_per_s
    ratio = np.interp(w, wa, cs, right=cs[-1])
    return ratio * bar.c0_m_per_s


def dispersion_residual(x, dt: float, distance_m: float, bar: BarProperties,
                         pad_factor: int = 2, bulk_delay_s: float | None = None) -> np.ndarray:
    """Apply the part of a dispersive propagation over ``distance_m`` that is not the bulk
    delay ``bulk_delay_s`` (default d/c0), keeping the time base:
    ``Y(f) = X(f) exp(-i 2 pi f (d/c(f) - bulk_delay))`` on a zero-padded FFT."""
    x = np.asarray(x, float)
    n = x.size
    bulk = distance_m / bar.c0_m_per_s if bulk_delay_s is None else bulk_delay_s
    m = int(2 ** math.ceil(math.log2(max(2, pad_factor * n))))
    f = np.fft.rfftfreq(m, dt)
    c = _speed_of_frequency(f, bar)
    phase = np.exp(-2j * np.pi * f * (distance_m / c - bulk))
    lead = (m - n) // 2  # pad on both sides so that neither a delay nor an advance wraps
    buf = np.zeros(m)
    buf[lead:lead + n] = x
    return np.fft.irfft(np.fft.rfft(buf) * phase, m)[lead:lead + n]


def _shift_samples(x, k: int) -> np.ndarray:
    """``y[j] = x[j - k]`` with zeros shifted in (exact integer delay)."""
    y = np.zeros_like(x)
    if k >= 0:
        y[k:] = x[:x.size - k] if k < x.size else 0.0
    else:
        y[:k] = x[-k:]
    return y


def propagate(x, dt: float, distance_m: float, bar: BarProperties, *,
              dispersion: bool = True, pad_factor: int = 2) -> np.ndarray:
    """The signal ``x`` (sampled at ``dt``, same time base) after travelling ``distance_m``.

    Without dispersion this is the pure delay ``y(t) = x(t - d / c0)`` (negative d: an
    advance), by linear interpolation (zero outside the record).  With dispersion each
    Fourier component is delayed by ``d / c(f)``, c(f) the first Pochhammer-Chree mode of the
    equal-area round bar::

        Y(f) = X(f) exp(-i 2 pi f d / c(f))

    implemented as an exact delay by the whole number of samples nearest to d/c0 followed by
    the remaining phase ``exp(-i 2 pi f (d/c(f) - k dt))`` on a zero-padded FFT
    (``pad_factor`` x length).  Only the phase is corrected: the radial non-uniformity of
    strain over the section (amplitude factor) is neglected, as in most Kolsky-bar codes.
    ``x`` must be quiet (about zero) at both ends and long enough to hold the shifted pulse.
    """
    x = np.asarray(x, float)
    shift = distance_m / bar.c0_m_per_s
    if not dispersion:
        t = np.arange(x.size) * dt
        return np.interp(t - shift, t, x, left=0.0, right=0.0)
    k = int(round(shift / dt))
    return dispersion_residual(_shift_samples(x, k), dt, distance_m, bar, pad_factor,
                                bulk_delay_s=k * dt)
