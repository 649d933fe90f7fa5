"""Material-point drivers: produce F(t) for a load case and solve the free components.

Every driver runs a compiled loop (``drive_uniaxial`` / ``drive_mixed`` in the kernel module) that
calls the same ``point_update`` as the FE module, and returns a :class:`pandas.DataFrame` with one
row per increment (see :func:`to_frame` for the columns).

Sign convention: tension positive (``true_strain`` and stresses are signed).  Compression tests
have negative ``true_strain`` and ``sigma_11``; the ``*_mag`` columns hold magnitudes as data files do.

Tolerances (MTest style, stated): the free stress components of uniaxial stress satisfy
``|sigma_22| <= max(rtol |sigma_11|, atol)`` with ``rtol = 1e-8``, ``atol = 1e-3 Pa``; the mixed
driver uses ``max(rtol ||sigma||, atol)`` on every stress-controlled component.  On failure an
increment is split into up to 32 sub-increments; if it still fails :class:`DriverError` names the
step, time and values.
"""
from __future__ import annotations

import math
from typing import Mapping, Sequence

import numpy as np
import pandas as pd

from bcpmat._kernel_layout import (S_CHAIN_I, S_CHAIN_N, S_EPSP, S_GDOT, S_PRESS, S_WP, STATUS_MESSAGES)
from bcpmat.errors import BcpError
from bcpmat.material import Material
from bcpmat.thermal import resolve_thermal

__all__ = [
    "DriverError",
    "DriverInputError",
    "uniaxial",
    "uniaxial_stress",
    "uniaxial_strain",
    "strain_history",
    "load_unload_relax",
    "simple_shear",
    "mixed",
    "constant_rate_path",
    "segments_path",
]

MODES = ("compression", "tension")


class DriverError(BcpError, RuntimeError):
    """A driver increment failed; the message names the step, the time and the values."""


class DriverInputError(BcpError, ValueError):
    """Bad input to a driver (rate, strain, path, component); the message names it and its value."""


# ----------------------------------------------------------------------------- inputs
def _check_positive(name: str, value: float) -> float:
    v = float(value)
    if not math.isfinite(v) or v <= 0.0:
        raise DriverInputError(f"{name} must be a positive finite number, got {value!r}")
    return v


def _adiabatic(thermal: str, strain: float, rate: float) -> bool:
    """The limit a driver run takes: :func:`bcpmat.thermal.resolve_thermal` (``auto``: from the test
    duration ``|strain| / rate`` against the heat-diffusion time of a 5 mm polymer specimen)."""
    return resolve_thermal(thermal, strain=strain, strain_rate_1_per_s=rate).adiabatic


def constant_rate_path(rate: float, strain: float, n_steps: int, mode: str = "compression"):
    """Times [s] and signed axial true strain of a constant-true-strain-rate ramp to ``|strain|``."""
    rate = _check_positive("strain rate", rate)
    strain = _check_positive("strain magnitude", strain)
    n_steps = int(n_steps)
    if n_steps < 1:
        raise DriverInputError(f"n_steps must be >= 1, got {n_steps}")
    sign = _mode_sign(mode)
    t = np.linspace(0.0, strain / rate, n_steps + 1)
    return t, sign * rate * t


def segments_path(segments: Sequence[Mapping], max_increment: float = 2e-3, hold_steps: int = 50):
    """Times and signed axial true strain of a load-unload-relax sequence.

    Each segment is ``{"to": eps, "rate": r}`` (ramp at true strain rate ``r`` > 0 to the signed
    strain ``eps``) or ``{"hold": seconds}`` (strain held: relaxation).  Ramps are cut into
    increments of at most ``max_increment``; holds into ``hold_steps`` geometrically growing steps.
    """
    t = [0.0]
    e = [0.0]
    for k, seg in enumerate(segments):
        if "hold" in seg:
            dur = _check_positive(f"segment {k} hold time", seg["hold"])
            steps = np.geomspace(dur * 1e-4, dur, hold_steps)
            t.extend(t[-1] + steps)
            e.extend([e[-1]] * hold_steps)
            continue
        if "to" not in seg or "rate" not in seg:
            raise DriverInputError(f"segment {k} must have 'to' and 'rate' (ramp) or 'hold' (relaxation), got {dict(seg)!r}")
        rate = _check_positive(f"segment {k} rate", seg["rate"])
        target = float(seg["to"])
        span = target - e[-1]
        if span == 0.0:
            raise DriverInputError(f"segment {k} ramps to the strain it starts from ({target})")
        n = max(1, int(math.ceil(abs(span) / max_increment)))
        frac = np.arange(1, n + 1) / n
        t.extend(t[-1] + frac * abs(span) / rate)
        e.extend(e[-1] + frac * span)
    return np.asarray(t), np.asarray(e)


def _mode_sign(mode: str) -> float:
    if mode not in MODES:
        raise DriverInputError(f"mode must be one of {MODES}, got {mode!r}")
    return -1.0 if mode == "compression" else 1.0


def _check_path(t, eps, what: str = "strain history"):
    t = np.ascontiguousarray(t, dtype=float)
    eps = np.ascontiguousarray(eps, dtype=float)
    if t.ndim != 1 or t.shape != eps.shape or t.size < 2:
        raise DriverInputError(f"{what}: time and strain must be 1-D arrays of equal length >= 2")
    for name, a in (("time", t), ("strain", eps)):
        bad = np.flatnonzero(~np.isfinite(a))
        if bad.size:
            raise DriverInputError(f"{what}: {name} at row {bad[0]} is {a[bad[0]]!r} (not finite)")
    dt = np.diff(t)
    bad = np.flatnonzero(dt <= 0.0)
    if bad.size:
        i = bad[0] + 1
        raise DriverInputError(f"{what}: time must increase strictly; row {i} has t = {t[i]!r} after {t[i - 1]!r}")
    return t, eps


# ----------------------------------------------------------------------------- outputs
def to_frame(material: Material, t, F, sig, theta, state, diss, iters) -> pd.DataFrame:
    """DataFrame of a driver run.

    Columns: ``time_s``; ``true_strain`` (axial log strain ln F_11, signed) and ``true_stress_MPa``
    (sigma_11, signed); ``*_mag`` magnitudes; ``F_ij``; ``sigma_ij_MPa`` (6 components);
    ``temperature_K``; ``eps_p`` (eq. 8); ``gdot_p_1_per_s`` (eq. 6); ``plastic_work_J_per_m3``
    (integral of sigma_I : Dp); ``dissipation_J_per_m3`` (per increment); ``pressure_MPa``;
    ``chain_ratio_N``/``chain_ratio_I`` (chain stretch / locking stretch of each network);
    ``iterations`` (kernel calls in the increment).
    """
    d = {"time_s": t}
    with np.errstate(invalid="ignore"):
        d["true_strain"] = np.log(F[:, 0, 0])
    d["true_stress_MPa"] = sig[:, 0, 0] / 1e6
    d["true_strain_mag"] = np.abs(d["true_strain"])
    d["true_stress_MPa_mag"] = np.abs(d["true_stress_MPa"])
    for i in range(3):
        for j in range(3):
            d[f"F_{i + 1}{j + 1}"] = F[:, i, j]
    for i, j in ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)):
        d[f"sigma_{i + 1}{j + 1}_MPa"] = sig[:, i, j] / 1e6
    d["temperature_K"] = theta
    d["eps_p"] = state[:, S_EPSP]
    d["gdot_p_1_per_s"] = state[:, S_GDOT]
    d["plastic_work_J_per_m3"] = state[:, S_WP]
    d["dissipation_J_per_m3"] = diss
    d["pressure_MPa"] = state[:, S_PRESS] / 1e6
    d["chain_ratio_N"] = state[:, S_CHAIN_N]
    d["chain_ratio_I"] = state[:, S_CHAIN_I]
    d["iterations"] = iters
    df = pd.DataFrame(d)
    df.attrs["material"] = material.params.name
    return df


def _raise(status: int, step: int, t, F, theta, what: str):
    msg = STATUS_MESSAGES.get(int(status), f"status {status}")
    Fk = F[step - 1] if step > 0 else F[0]
    raise DriverError(
        f"{what}: increment {step} (t = {t[step]:.6g} s) failed: {msg}; "
        f"last converged F diag = ({Fk[0, 0]:.6g}, {Fk[1, 1]:.6g}, {Fk[2, 2]:.6g}), "
        f"theta = {theta[max(step - 1, 0)]:.6g} K"
    )


# ----------------------------------------------------------------------------- drivers
def uniaxial(material: Material, t, eps_axial, lateral_free: bool = True, temperature: float = 293.0,
             adiabatic: bool = True, rtol: float = 1e-8, atol: float = 1e-3, max_iter: int = 30,
             what: str = "uniaxial") -> pd.DataFrame:
    """Uniaxial stress (``lateral_free``) or uniaxial strain along any axial true-strain history."""
    t, eps = _check_path(t, eps_axial)
    temperature = _check_positive("temperature [K]", temperature)
    n = t.size
    ns = material.n_state
    out_F = np.empty((n, 3, 3)); out_sig = np.empty((n, 3, 3)); out_th = np.empty(n)
    out_st = np.empty((n, ns)); out_d = np.empty(n); out_it = np.empty(n, dtype=np.int64)
    st0 = material.init_state(1, temperature)[0]
    status, step = material.compiled.drive_uniaxial(
        t, eps, bool(lateral_free), temperature, st0, material.vector, bool(adiabatic), float(rtol), float(atol),
        int(max_iter), out_F, out_sig, out_th, out_st, out_d, out_it)
    if status != 0:
        _raise(status, step, t, out_F, out_th, what)
    return to_frame(material, t, out_F, out_sig, out_th, out_st, out_d, out_it)


def uniaxial_stress(material: Material, rate: float, strain: float, mode: str = "compression",
                    n_steps: int = 1000, temperature: float = 293.0, thermal: str = "adiabatic",
                    **kw) -> pd.DataFrame:
    """Uniaxial stress at constant true strain rate ``rate`` [1/s] to true strain ``|strain|``.

    ``mode``: ``compression`` or ``tension``; ``thermal``: ``adiabatic``, ``isothermal`` or ``auto``
    (see :mod:`bcpmat.thermal`).
    """
    t, eps = constant_rate_path(rate, strain, n_steps, mode)
    adi = _adiabatic(thermal, strain, rate)
    return uniaxial(material, t, eps, True, temperature, adi,
                    what=f"uniaxial-stress {mode} at {rate:g} 1/s", **kw)


def uniaxial_strain(material: Material, rate: float, strain: float, mode: str = "compression",
                    n_steps: int = 1000, temperature: float = 293.0, thermal: str = "adiabatic",
                    **kw) -> pd.DataFrame:
    """Uniaxial strain (lateral stretches held at 1) at constant axial true strain rate."""
    t, eps = constant_rate_path(rate, strain, n_steps, mode)
    adi = _adiabatic(thermal, strain, rate)
    return uniaxial(material, t, eps, False, temperature, adi,
                    what=f"uniaxial-strain {mode} at {rate:g} 1/s", **kw)


def strain_history(material: Material, time_s, true_strain, mode: str = "compression",
                   temperature: float = 293.0, thermal: str = "adiabatic", max_increment: float = 5e-4,
                   min_substeps: int = 4, **kw) -> pd.DataFrame:
    """Uniaxial stress following a measured true-strain history (e.g. a Hopkinson-bar record).

    ``true_strain`` are magnitudes for ``mode`` (as in data files; signed values are accepted too
    when they carry the mode's sign).  Intervals whose strain change exceeds ``max_increment`` are
    subdivided linearly so that accuracy does not depend on the record's sampling.
    """
    t, e = _check_path(time_s, true_strain, "strain history")
    sign = _mode_sign(mode)
    if np.all(e >= 0.0):
        e = sign * e
    elif not np.all(sign * e >= 0.0):
        k = int(np.flatnonzero(np.sign(e) != np.sign(e[np.argmax(np.abs(e))]))[0])
        raise DriverInputError(f"strain history: strains change sign (row {k}: {e[k]!r}); give magnitudes for mode {mode!r}")
    if e[0] != 0.0:
        # the record starts from an undeformed specimen at its first time
        t = np.concatenate([[t[0] - max(1e-12, 1e-6 * (t[-1] - t[0]))], t])
        e = np.concatenate([[0.0], e])
    de = np.abs(np.diff(e))
    nsub = np.maximum(max(1, int(min_substeps)), np.ceil(de / max_increment).astype(int))
    tt = [t[:1]]
    ee = [e[:1]]
    for k in range(de.size):
        f = np.arange(1, nsub[k] + 1) / nsub[k]
        tt.append(t[k] + f * (t[k + 1] - t[k]))
        ee.append(e[k] + f * (e[k + 1] - e[k]))
    t2 = np.concatenate(tt)
    e2 = np.concatenate(ee)
    rate = np.max(np.abs(np.diff(e2) / np.diff(t2)))
    adi = _adiabatic(thermal, float(np.max(np.abs(e2))), float(rate))
    return uniaxial(material, t2, e2, True, temperature, adi, what="strain-history uniaxial stress", **kw)


def load_unload_relax(material: Material, segments: Sequence[Mapping], temperature: float = 293.0,
                      thermal: str = "adiabatic", max_increment: float = 2e-3, lateral_free: bool = True,
                      **kw) -> pd.DataFrame:
    """Uniaxial stress (or strain) through ramps and holds, see :func:`segments_path`."""
    t, e = segments_path(segments, max_increment)
    if thermal == "auto":
        raise DriverInputError("thermal='auto' is ambiguous for a multi-segment path; choose adiabatic or isothermal")
    return uniaxial(material, t, e, lateral_free, temperature, _adiabatic(thermal, 0, 1),
                    what="load-unload-relax", **kw)


_COMPS = {f"{i + 1}{j + 1}": 3 * i + j for i in range(3) for j in range(3)}


def mixed(material: Material, time_s, prescribed: Mapping[str, object], temperature: float = 293.0,
          adiabatic: bool = True, rtol: float = 1e-8, atol: float = 1e-3, max_iter: int = 25,
          max_increment: float | None = None) -> pd.DataFrame:
    """General mixed driver (MTest / matmodlab style).

    Parameters
    ----------
    time_s : (n,) increasing times [s].
    prescribed : mapping ``component -> ("F", values)`` or ``("stress", values_Pa)``; components
        are ``"11" ... "33"``.  Components not named are F-controlled at their identity value
        (``F_ij = delta_ij``).  A stress-controlled off-diagonal ``ij`` needs ``ji`` F-controlled.
        ``values`` are arrays of length n or scalars.

    Returns the driver DataFrame (see :func:`to_frame`).
    """
    t = np.ascontiguousarray(time_s, dtype=float)
    _check_path(t, np.zeros_like(t), "mixed driver")
    n = t.size
    targets = np.zeros((n, 9))
    ctrl = np.zeros(9, dtype=np.int64)
    for c in (0, 4, 8):
        targets[:, c] = 1.0
    for comp, spec in prescribed.items():
        if comp not in _COMPS:
            raise DriverInputError(f"mixed driver: unknown component {comp!r}; use one of {sorted(_COMPS)}")
        try:
            kind, vals = spec
        except (TypeError, ValueError):
            raise DriverInputError(f"mixed driver: component {comp} must be ('F', values) or ('stress', values)") from None
        if kind not in ("F", "stress"):
            raise DriverInputError(f"mixed driver: component {comp} control must be 'F' or 'stress', got {kind!r}")
        v = np.broadcast_to(np.asarray(vals, dtype=float), (n,))
        bad = np.flatnonzero(~np.isfinite(v))
        if bad.size:
            raise DriverInputError(f"mixed driver: component {comp} value at row {bad[0]} is not finite")
        c = _COMPS[comp]
        targets[:, c] = v
        ctrl[c] = 1 if kind == "stress" else 0
    for i in range(3):
        for j in range(i + 1, 3):
            if ctrl[3 * i + j] and ctrl[3 * j + i]:
                raise DriverInputError(f"mixed driver: sigma_{i + 1}{j + 1} and sigma_{j + 1}{i + 1} cannot both be "
                                 "controlled (sigma is symmetric); prescribe one of F_ij/F_ji")
    for c in np.flatnonzero(ctrl == 0):
        if c in (0, 4, 8) and np.any(targets[:, c] <= 0):
            k = int(np.flatnonzero(targets[:, c] <= 0)[0])
            raise DriverInputError(f"mixed driver: F_{c // 3 + 1}{c % 3 + 1} must stay > 0; row {k} has {targets[k, c]!r}")
    if max_increment is not None:
        # subdivide so that no F-controlled component moves more than max_increment per increment
        dF = np.abs(np.diff(targets[:, ctrl == 0], axis=0)).max(axis=1) if np.any(ctrl == 0) else np.zeros(n - 1)
        nsub = np.maximum(1, np.ceil(dF / max_increment).astype(int))
        rows_t = [t[:1]]
        rows_g = [targets[:1]]
        for k in range(n - 1):
            f = (np.arange(1, nsub[k] + 1) / nsub[k])[:, None]
            rows_t.append(t[k] + f[:, 0] * (t[k + 1] - t[k]))
            rows_g.append(targets[k] + f * (targets[k + 1] - targets[k]))
        t = np.concatenate(rows_t)
        targets = np.ascontiguousarray(np.concatenate(rows_g))
        n = t.size
    temperature = _check_positive("temperature [K]", temperature)
    ns = material.n_state
    out_F = np.empty((n, 3, 3)); out_sig = np.empty((n, 3, 3)); out_th = np.empty(n)
    out_st = np.empty((n, ns)); out_d = np.empty(n); out_it = np.empty(n, dtype=np.int64)
    st0 = material.init_state(1, temperature)[0]
    status, step = material.compiled.drive_mixed(t, targets, ctrl, temperature, st0, material.vector, bool(adiabatic),
                                             float(rtol), float(atol), int(max_iter), out_F, out_sig, out_th,
                                             out_st, out_d, out_it)
    if status != 0:
        _raise(status, step, t, out_F, out_th, "mixed driver")
    return to_frame(material, t, out_F, out_sig, out_th, out_st, out_d, out_it)


def simple_shear(material: Material, rate: float, gamma: float, n_steps: int = 500,
                 temperature: float = 293.0, thermal: str = "adiabatic") -> pd.DataFrame:
    """Simple shear ``F = I + gamma(t) e1 x e2`` at constant shear rate ``rate`` [1/s] (all of F
    prescribed; normal stresses develop freely).  ``F_12`` is the ``gamma`` column."""
    rate = _check_positive("shear rate", rate)
    gamma = _check_positive("shear strain", gamma)
    t = np.linspace(0.0, gamma / rate, int(n_steps) + 1)
    adi = _adiabatic(thermal, gamma, rate)
    return mixed(material, t, {"12": ("F", rate * t)}, temperature, adi)
