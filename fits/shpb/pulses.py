"""Pulse detection on a bar-strain signal: :class:`PulseTimes`, :func:`pulse_times`,
:func:`pulse_onset`.

A pulse of polarity ``sign`` begins at the first sample with ``sign * x > n_sigma * noise``
and ends when the signal stays below that threshold for ``quiet_s``.  Its times [s]:
``half_rise`` (first crossing of peak/2, linear interpolation between samples), ``foot`` (zero
of the line through the 10 % and 50 % crossings: ``foot = t10 - 0.1 (t50 - t10) / 0.4``, an
extrapolated onset), ``half_fall`` and ``end`` (last sample above 10 % of the peak); ``peak``
is a strain.  See ``docs/shpb.md`` section 2.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import ShpbError

__all__ = ["PulseTimes", "pulse_times", "pulse_onset"]


@dataclass(frozen=True)
class PulseTimes:
    """Characteristic times [s] of one pulse (see :func:`pulse_times`); ``peak`` is the
    pulse extreme as a positive number (strain)."""

    foot: float
    half_rise: float
    half_fall: float
    end: float
    peak: float


def _crossing(t, y, k, level, rising: bool) -> float:
    """Linear-interpolated time where y crosses ``level`` between samples k-1 and k."""
    y0, y1 = y[k - 1], y[k]
    frac = 0.0 if y1 == y0 else (level - y0) / (y1 - y0)
    return float(t[k - 1] + frac * (t[k] - t[k - 1]))


def pulse_times(t, x, *, noise: float, sign: float, start: float | None = None,
                stop: float | None = None, n_sigma: float = 10.0,
                quiet_s: float = 0.5e-6) -> PulseTimes:
    """Find the first pulse of polarity ``sign`` in ``x`` between ``start`` and ``stop``.

    The pulse begins at the first sample with ``sign * x > n_sigma * noise`` and ends when the
    signal stays below that threshold for ``quiet_s``; ``peak`` is its extreme.  Times:

    * ``half_rise``: first crossing of ``peak / 2`` (linear interpolation between samples);
    * ``foot``: zero of the straight line through the first crossings of 10 % and 50 % of the
      peak (an extrapolated onset, robust to noise);
    * ``half_fall``: last downward crossing of ``peak / 2`` inside the pulse;
    * ``end``: last sample above 10 % of the peak inside the pulse.
    """
    t = np.asarray(t, float)
    x = np.asarray(x, float)
    i0 = 0 if start is None else int(np.searchsorted(t, start))
    i1 = t.size if stop is None else int(np.searchsorted(t, stop))
    tt, y = t[i0:i1], sign * x[i0:i1]
    thr = n_sigma * noise
    hit = np.flatnonzero(y > thr)
    if hit.size == 0:
        raise ShpbError(f"no pulse of sign {sign:+g} above {n_sigma:g} x noise ({thr:.3g}) "
                        f"between t = {tt[0]:.6g} s and {tt[-1]:.6g} s")
    j = int(hit[0])
    if j == 0:
        raise ShpbError(f"the signal is already above threshold at the window start "
                        f"t = {tt[0]:.6g} s")
    run = max(1, int(round(quiet_s / (t[1] - t[0]))))
    below = (y < thr).astype(int)
    cb = np.concatenate([[0], np.cumsum(below)])
    end = y.size
    for k in np.flatnonzero(below[j:]) + j:
        if cb[min(k + run, y.size)] - cb[k] == min(run, y.size - k):
            end = int(k)
            break
    peak = float(y[j:end].max())
    crossings = []
    for lev in (0.1, 0.5):
        k = j + int(np.flatnonzero(y[j:end] >= lev * peak)[0])
        while k > 1 and y[k - 1] >= lev * peak:
            k -= 1
        crossings.append(_crossing(tt, y, k, lev * peak, True))
    t10, t50 = crossings
    foot = t10 - 0.1 * (t50 - t10) / 0.4
    above = np.flatnonzero(y[j:end] >= 0.5 * peak) + j
    kf = int(above[-1]) + 1
    half_fall = _crossing(tt, y, kf, 0.5 * peak, False) if kf < y.size else float(tt[-1])
    last10 = int((np.flatnonzero(y[j:end] >= 0.1 * peak) + j)[-1])
    return PulseTimes(foot=float(foot), half_rise=t50, half_fall=half_fall,
                      end=float(tt[last10]), peak=peak)


def pulse_onset(t, x, *, noise: float, sign: float = -1.0, **kwargs) -> float:
    """Foot time [s] of the first pulse (:func:`pulse_times` ``.foot``)."""
    return pulse_times(t, x, noise=noise, sign=sign, **kwargs).foot
