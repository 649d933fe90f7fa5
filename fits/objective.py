"""Error metrics and residual vectors (paper eq. 23, MCalibration's convention).

NMAD of one curve (eq. 23): ``mean|y - p| / max(mean|y|, mean|p|)``, in percent; with per-point
weights (e.g. the Hopkinson-bar equilibrium mask) the means are weighted means.  A set's score is
the weighted mean of its curves' NMAD (curve weights from the manifest).

The least-squares residual of a curve is ``sqrt(w_c / sum(pw)) * sqrt(pw) * (p - y) / mean|y|``:
each curve counts by its weight, independently of how many points it has, and the denominator is
fixed by the data so that the objective is smooth in the parameters.
"""
from __future__ import annotations

import numpy as np

from bcpmat.errors import InputError

__all__ = ["nmad", "rmse", "curve_residual", "set_score"]


def _weights(y, w):
    return np.ones_like(y) if w is None else np.asarray(w, dtype=float)


def nmad(y, p, point_weight=None) -> float:
    """Normalised mean absolute difference (eq. 23) in percent."""
    y = np.asarray(y, float)
    p = np.asarray(p, float)
    w = _weights(y, point_weight)
    sw = w.sum()
    if not sw > 0:
        raise InputError("NMAD needs at least one point with positive weight")
    num = np.sum(w * np.abs(y - p)) / sw
    den = max(np.sum(w * np.abs(y)) / sw, np.sum(w * np.abs(p)) / sw)
    return 100.0 * num / den if den > 0 else 0.0


def rmse(y, p, point_weight=None) -> float:
    """Weighted root-mean-square error, in the units of y."""
    w = _weights(np.asarray(y, float), point_weight)
    return float(np.sqrt(np.sum(w * (np.asarray(y) - np.asarray(p)) ** 2) / w.sum()))


def curve_residual(y, p, weight=1.0, point_weight=None) -> np.ndarray:
    """Least-squares residual vector of one curve (see module docstring)."""
    y = np.asarray(y, float)
    w = _weights(y, point_weight)
    scale = np.sum(w * np.abs(y)) / w.sum()
    if not scale > 0:
        raise InputError("curve has no positive-weight stress: cannot scale its residual")
    return np.sqrt(weight / w.sum()) * np.sqrt(w) * (np.asarray(p, float) - y) / scale


def set_score(nmads, weights) -> float:
    """Weighted mean NMAD of a set (percent)."""
    nm = np.asarray(nmads, float)
    ws = np.asarray(weights, float)
    if not ws.sum() > 0:
        raise InputError("the curve weights of the set sum to zero")
    return float(np.sum(ws * nm) / ws.sum())
