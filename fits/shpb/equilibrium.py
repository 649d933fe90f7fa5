"""Stress equilibrium of the specimen: the ratio ``R = 2 |F1 - F2| / |F1 + F2|`` of the face
forces [N] (0 = perfect equilibrium, +inf where there is no load) and the per-point weight mask
built from it (0 before ``t_a``, a linear ramp to 1 at ``t_b``, 1 until unloading, times in s).
See ``docs/shpb.md`` section 5.
"""
from __future__ import annotations

import numpy as np

from .errors import ShpbError

__all__ = ["equilibrium_ratio", "equilibrium_weights"]


def equilibrium_ratio(F1, F2, *, floor: float | None = None) -> np.ndarray:
    """Stress-equilibrium ratio ``R = 2 |F1 - F2| / |F1 + F2|`` (0 = perfect equilibrium).

    Where ``|F1 + F2| <= floor`` (default 1e-9 x max |F1 + F2|) R is set to +inf (undefined,
    no load), never NaN.
    """
    F1 = np.asarray(F1, float)
    F2 = np.asarray(F2, float)
    s = np.abs(F1 + F2)
    floor = 1e-9 * (s.max() if s.size else 0.0) if floor is None else floor
    out = np.full(s.shape, np.inf)
    ok = s > floor
    out[ok] = 2 * np.abs(F1 - F2)[ok] / s[ok]
    return out


def _first_stable(t, ok, start_idx: int, hold_s: float) -> int | None:
    """First index >= start_idx from which ``ok`` holds for at least ``hold_s``."""
    dt = t[1] - t[0]
    run = max(1, int(round(hold_s / dt)))
    okc = np.concatenate([[0], np.cumsum(ok.astype(int))])
    for i in range(start_idx, ok.size - run + 1):
        if ok[i] and okc[i + run] - okc[i] == run:
            return i
    return None


def equilibrium_weights(t, R, *, t_load: float, t_unload: float, r_start: float = 0.2,
                        r_equilibrium: float = 0.05, hold_s: float = 1e-6):
    """Per-point weights from the equilibrium ratio.

    ``t_a`` = first time after ``t_load`` from which ``R <= r_start`` for ``hold_s``;
    ``t_b`` = same with ``r_equilibrium`` (stress equilibrium reached). Weights are 0 before
    ``t_a``, rise linearly to 1 at ``t_b``, stay 1 until ``t_unload`` and are 0 from there on.

    Returns
    -------
    weights : ndarray
    t_a, t_b : float
        Start of the ramp and equilibrium time [s].

    Raises :class:`ShpbError` when equilibrium is not reached before unloading.
    """
    t = np.asarray(t, float)
    R = np.asarray(R, float)
    i_load = int(np.searchsorted(t, t_load))
    ia = _first_stable(t, R <= r_start, i_load, hold_s)
    ib = _first_stable(t, R <= r_equilibrium, i_load, hold_s)
    if ia is None or ib is None or t[ib] >= t_unload:
        raise ShpbError(f"stress equilibrium (R <= {r_equilibrium:g} for {hold_s * 1e6:g} us) "
                        f"not reached before unloading at t = {t_unload * 1e6:.3f} us")
    ia = min(ia, ib)
    ta, tb = float(t[ia]), float(t[ib])
    w = np.zeros_like(t)
    if tb > ta:
        ramp = (t >= ta) & (t < tb)
        w[ramp] = (t[ramp] - ta) / (tb - ta)
    w[(t >= tb) & (t < t_unload)] = 1.0
    return w, ta, tb
