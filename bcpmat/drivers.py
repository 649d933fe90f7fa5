"""Material-point drivers: produce F(t) for a load case and solve the free components.

Every driver runs a compiled loop in the kernel module (``drive_uniaxial_adaptive`` /
``drive_mixed_adaptive``, or with ``rtol=None`` the fixed-increment ``drive_uniaxial`` /
``drive_mixed``) that calls the same ``point_update`` as the FE module, and returns a
:class:`pandas.DataFrame` with one row per output time (see :func:`to_frame` for the columns).

Accuracy (error control, on by default): every row is within ``rtol`` (default
:data:`DEFAULT_RTOL` = 1e-3) of the largest stress of the curve from the converged answer of the
model, through yield and after it.  Each step is integrated with the kernel's backward-Euler update
over h and over two h/2 (step doubling); their difference is the error estimate, the accepted state
is their Richardson extrapolation (second order), the step size follows the estimate (small where
the flow switches on), and rows between steps come from a quadratic through the step's states
whose error is estimated and controlled too.  ``n_steps`` (and the record's samples of
:func:`strain_history`) set the output rows only, not the accuracy.  ``rtol=None`` runs the previous
scheme: one backward-Euler increment per row (first order; what the FE code does per time step).
Measured accuracy and cost: ``benchmarks/bench_drivers.py`` and docs/drivers.md.

Sign convention: tension positive (``true_strain`` and stresses are signed).  Compression tests
have negative ``true_strain`` and ``sigma_11``; the ``*_mag`` columns hold magnitudes as data files do.

Equilibrium tolerances (MTest style, stated): the free stress components of uniaxial stress satisfy
``|sigma_22| <= max(eq_rtol |sigma_11|, eq_atol)`` with ``eq_rtol = 1e-8``, ``eq_atol = 1e-3 Pa``
in every kernel solve (rows interpolated between steps: to a few times that); the mixed driver uses
``max(eq_rtol ||sigma||, eq_atol)`` on every stress-controlled component.  A failed kernel call or
free-component Newton shrinks the step (error control: 4x, up to 40 times in a row; fixed
increments: split into up to 32 sub-increments); if it still fails :class:`DriverError` names the
row, time and values.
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
    "breakpoints",
    "DEFAULT_RTOL",
    "CYCLIC",
]

#: default accuracy of every driver: each output row within this fraction of the curve's largest
#: stress from the converged answer (``rtol=None``: fixed increments, no error control)
DEFAULT_RTOL = 1e-3

#: driver-private statuses of the error-controlled loops (``ST_ERRCTL``, ``ST_NEAR_LOCK_N/I`` and
#: ``LOCK_GUARD`` = 0.999 in the kernel module)
_ST_ERRCTL = 100
_PRIVATE = {101: "network N reached its locking stretch (lambda/lambda_L >= 0.999, where the error-controlled "
                 "drivers stop)",
            102: "network I reached its locking stretch (lambda_e/lambda_L >= 0.999, where the error-controlled "
                 "drivers stop)"}

MODES = ("compression", "tension")
#: ``strain_history``'s mode for a signed (tension-positive) history that may change sign
CYCLIC = "cyclic"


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


def constant_rate_path(rate: float, strain: float, n_steps: int, mode: str = "compression", at=None):
    """Times [s] and signed axial true strain of a constant-true-strain-rate ramp to ``|strain|``:
    ``n_steps`` equal increments, plus rows at the strain magnitudes ``at`` (if given; values in
    (0, |strain|), merged and sorted)."""
    rate = _check_positive("strain rate", rate)
    strain = _check_positive("strain magnitude", strain)
    n_steps = int(n_steps)
    if n_steps < 1:
        raise DriverInputError(f"n_steps must be >= 1, got {n_steps}")
    sign = _mode_sign(mode)
    if at is None:
        t = np.linspace(0.0, strain / rate, n_steps + 1)
        return t, sign * rate * t
    x = _merge_rows(np.linspace(0.0, strain, n_steps + 1), at, strain, "output strains")
    return x / rate, sign * x


def _merge_rows(x, at, end: float, what: str):
    """``x`` with the values ``at`` (magnitudes in [0, end]) merged in, sorted, without duplicates."""
    a = np.asarray(at, dtype=float).ravel()
    bad = np.flatnonzero(~np.isfinite(a) | (a < 0.0) | (a > end * (1.0 + 1e-12)))
    if bad.size:
        raise DriverInputError(f"{what}: value {float(a[bad[0]])!r} at position {bad[0]} is outside [0, {end:g}]")
    x = np.unique(np.concatenate([x, np.minimum(a, end)]))
    # values closer than 1e-12 of the range are one row
    keep = np.concatenate([[True], np.diff(x) > 1e-12 * end])
    keep[-1] = True
    x = x[keep]
    if x.size > 2 and x[-1] - x[-2] <= 1e-12 * end:
        x = np.delete(x, -2)
    return x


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


def _check_rtol(rtol):
    """``rtol`` of the error control: None (fixed increments) or a number in [1e-7, 0.5]."""
    if rtol is None:
        return None
    r = float(rtol)
    if not (1e-7 <= r <= 0.5):
        raise DriverInputError(f"rtol must be None (fixed increments) or in [1e-7, 0.5], got {rtol!r}")
    return r


def breakpoints(t, path) -> np.ndarray:
    """Rows where a piecewise-linear path (``path``: (n,) or (n, k) values at the times ``t``)
    changes slope by more than 1e-9 relative, and the last row: the error-controlled loops stop a
    step there; between breakpoints a step may span several rows (dense output)."""
    t = np.asarray(t, dtype=float)
    path = np.asarray(path, dtype=float).reshape(t.size, -1)
    brk = np.zeros(t.size, dtype=np.bool_)
    brk[-1] = True
    if t.size > 2:
        s = np.diff(path, axis=0) / np.diff(t)[:, None]
        jump = np.abs(s[1:] - s[:-1])
        scale = np.maximum(np.abs(s[1:]), np.abs(s[:-1]))
        brk[1:-1] = np.any(jump > 1e-9 * scale, axis=1)
    return brk


def _check_path(t, eps, what: str = "strain history"):
    t = np.ascontiguousarray(t, dtype=float)
    eps = np.ascontiguousarray(eps, dtype=float)
    if t.ndim != 1 or t.shape != eps.shape or t.size < 2:
        raise DriverInputError(f"{what}: time and strain must be 1-D arrays of equal length >= 2")
    for name, a in (("time", t), ("strain", eps)):
        bad = np.flatnonzero(~np.isfinite(a))
        if bad.size:
            raise DriverInputError(f"{what}: {name} at row {bad[0]} is {float(a[bad[0]])!r} (not finite)")
    dt = np.diff(t)
    bad = np.flatnonzero(dt <= 0.0)
    if bad.size:
        i = bad[0] + 1
        raise DriverInputError(f"{what}: time must increase strictly; row {i} has t = {float(t[i])!r} after {float(t[i - 1])!r}")
    return t, eps


# ----------------------------------------------------------------------------- outputs
def to_frame(material: Material, t, F, sig, theta, state, diss, iters, substeps=None,
             rtol: float | None = None) -> pd.DataFrame:
    """DataFrame of a driver run.

    Columns: ``time_s``; ``true_strain`` (axial log strain ln F_11, signed) and ``true_stress_MPa``
    (sigma_11, signed); ``*_mag`` magnitudes; ``F_ij``; ``sigma_ij_MPa`` (6 components);
    ``temperature_K``; ``eps_p`` (eq. 8); ``gdot_p_1_per_s`` (eq. 6); ``plastic_work_J_per_m3``
    (integral of sigma_I : Dp); ``dissipation_J_per_m3`` (per increment); ``pressure_MPa``;
    ``chain_ratio_N``/``chain_ratio_I`` (chain stretch / locking stretch of each network);
    ``iterations`` (kernel calls spent on the row's interval: those of the integration steps that
    end in it, rejected attempts included); ``substeps`` (accepted integration steps ending in the
    row's interval: 0 for a row inside a longer step, 1 per row with fixed increments).
    ``attrs``: ``material``, ``rtol`` (None: fixed increments), ``kernel_calls`` and ``steps``
    (totals of the two counters).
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
    if substeps is None:
        substeps = np.ones(len(t), dtype=np.int64)
        substeps[0] = 0
    d["substeps"] = substeps
    df = pd.DataFrame(d)
    df.attrs["material"] = material.params.name
    df.attrs["rtol"] = rtol
    df.attrs["kernel_calls"] = int(np.sum(iters))
    df.attrs["steps"] = int(np.sum(substeps))
    return df


def _raise(status: int, step: int, t, F, theta, what: str, rtol: float | None = None):
    if rtol is not None and int(status) == _ST_ERRCTL:
        msg = (f"the error control could not meet rtol = {rtol:g} (40 step reductions in a row, a step below "
               f"1e-14 of the run, or more than 10000 + 20 x rows steps)")
    elif int(status) in _PRIVATE:
        msg = _PRIVATE[int(status)]
    elif rtol is not None and int(status) == 8:
        msg = ("Newton on the free (stress-controlled) components did not converge, also after reducing the "
               "step (h / 4, up to 40 times)")
    else:
        msg = STATUS_MESSAGES.get(int(status), f"status {status}")
    Fk = F[step - 1] if step > 0 else F[0]
    raise DriverError(
        f"{what}: increment {step} (t = {t[step]:.6g} s) failed: {msg}; "
        f"last converged F diag = ({Fk[0, 0]:.6g}, {Fk[1, 1]:.6g}, {Fk[2, 2]:.6g}), "
        f"theta = {theta[max(step - 1, 0)]:.6g} K"
    )


# ----------------------------------------------------------------------------- drivers
def uniaxial(material: Material, t, eps_axial, lateral_free: bool = True, temperature: float = 293.0,
             adiabatic: bool = True, rtol: float | None = DEFAULT_RTOL, eq_rtol: float = 1e-8,
             eq_atol: float = 1e-3, max_iter: int = 30, what: str = "uniaxial") -> pd.DataFrame:
    """Uniaxial stress (``lateral_free``) or uniaxial strain along any axial true-strain history
    (piecewise linear in time between the given rows; one output row per given time).

    ``rtol``: accuracy of the error control (every row within ``rtol`` of the largest stress from
    the converged answer); None: one fixed backward-Euler increment per row.  ``eq_rtol``,
    ``eq_atol`` [Pa]: tolerance of the lateral equilibrium ``|sigma_22| <= max(eq_rtol |sigma_11|,
    eq_atol)``; ``max_iter``: kernel calls per lateral solve.
    """
    t, eps = _check_path(t, eps_axial)
    temperature = _check_positive("temperature [K]", temperature)
    rtol = _check_rtol(rtol)
    n = t.size
    ns = material.n_state
    out_F = np.empty((n, 3, 3)); out_sig = np.empty((n, 3, 3)); out_th = np.empty(n)
    out_st = np.empty((n, ns)); out_d = np.empty(n); out_it = np.empty(n, dtype=np.int64)
    st0 = material.init_state(1, temperature)[0]
    if rtol is None:
        out_ns = None
        status, step = material.compiled.drive_uniaxial(
            t, eps, bool(lateral_free), temperature, st0, material.vector, bool(adiabatic), float(eq_rtol),
            float(eq_atol), int(max_iter), out_F, out_sig, out_th, out_st, out_d, out_it)
    else:
        out_ns = np.empty(n, dtype=np.int64)
        status, step = material.compiled.drive_uniaxial_adaptive(
            t, eps, breakpoints(t, eps), bool(lateral_free), temperature, st0, material.vector, bool(adiabatic),
            float(eq_rtol), float(eq_atol), int(max_iter), rtol, out_F, out_sig, out_th, out_st, out_d, out_it,
            out_ns)
    if status != 0:
        _raise(status, step, t, out_F, out_th, what, rtol)
    return to_frame(material, t, out_F, out_sig, out_th, out_st, out_d, out_it, out_ns, rtol)


def uniaxial_stress(material: Material, rate: float, strain: float, mode: str = "compression",
                    n_steps: int = 1000, temperature: float = 293.0, thermal: str = "adiabatic",
                    at=None, **kw) -> pd.DataFrame:
    """Uniaxial stress at constant true strain rate ``rate`` [1/s] to true strain ``|strain|``.

    ``mode``: ``compression`` or ``tension``; ``thermal``: ``adiabatic``, ``isothermal`` or ``auto``
    (see :mod:`bcpmat.thermal`).  Output rows: ``n_steps`` equal strain increments, plus rows at the
    strain magnitudes ``at`` if given (e.g. a measured curve's points).  Accuracy: ``rtol`` (default
    :data:`DEFAULT_RTOL`; see :func:`uniaxial` for the other keywords), independent of ``n_steps``,
    at the rows: interpolating between rows adds its own error (~3e-3 of the peak at the yield kink
    with 1000 rows), so put rows where values are needed (``at``; rows cost almost nothing).
    """
    t, eps = constant_rate_path(rate, strain, n_steps, mode, at)
    adi = _adiabatic(thermal, strain, rate)
    return uniaxial(material, t, eps, True, temperature, adi,
                    what=f"uniaxial-stress {mode} at {rate:g} 1/s", **kw)


def uniaxial_strain(material: Material, rate: float, strain: float, mode: str = "compression",
                    n_steps: int = 1000, temperature: float = 293.0, thermal: str = "adiabatic",
                    at=None, **kw) -> pd.DataFrame:
    """Uniaxial strain (lateral stretches held at 1) at constant axial true strain rate; rows and
    accuracy as :func:`uniaxial_stress`."""
    t, eps = constant_rate_path(rate, strain, n_steps, mode, at)
    adi = _adiabatic(thermal, strain, rate)
    return uniaxial(material, t, eps, False, temperature, adi,
                    what=f"uniaxial-strain {mode} at {rate:g} 1/s", **kw)


def strain_history(material: Material, time_s, true_strain, mode: str = "compression",
                   temperature: float = 293.0, thermal: str = "adiabatic", max_increment: float | None = None,
                   min_substeps: int | None = None, rtol: float | None = DEFAULT_RTOL, **kw) -> pd.DataFrame:
    """Uniaxial stress following a measured true-strain history (e.g. a Hopkinson-bar record).

    ``true_strain`` are magnitudes for ``mode`` (as in data files; signed values are accepted too
    when they carry the mode's sign); with ``mode="cyclic"`` they are signed, tension positive, and
    may change sign (load reversals, cyclic tests).  The strain is linear in time between samples.  Output rows:
    the record's times (and a row at strain 0 first when the record does not start there, at the time
    the record's initial rate would have needed to reach its first strain); with
    ``max_increment`` / ``min_substeps`` each interval is also cut into rows of at most
    ``max_increment`` strain and at least ``min_substeps`` rows.  Accuracy: ``rtol`` as for
    :func:`uniaxial`, independent of the record's sampling.  With ``rtol=None`` (fixed increments)
    the defaults are the previous ones, ``max_increment = 5e-4``, ``min_substeps = 4``, and those
    rows are the increments.
    """
    rtol = _check_rtol(rtol)
    if rtol is None:
        max_increment = 5e-4 if max_increment is None else max_increment
        min_substeps = 4 if min_substeps is None else min_substeps
    max_increment = np.inf if max_increment is None else _check_positive("max_increment", max_increment)
    min_substeps = 1 if min_substeps is None else int(min_substeps)
    t, e = _check_path(time_s, true_strain, "strain history")
    if mode != CYCLIC:            # a cyclic history is signed as given
        sign = _mode_sign(mode)
        if np.all(e >= 0.0):
            e = sign * e
        elif not np.all(sign * e >= 0.0):
            # the first row of the other sign than the largest strain (a zero strain has neither); when
            # every strain has the largest one's sign, that sign is the mode's opposite: its first row
            bad = np.flatnonzero(np.sign(e) == -np.sign(e[np.argmax(np.abs(e))]))
            what = "strains change sign" if bad.size else "strains carry the other sign than the mode's"
            k = int(bad[0]) if bad.size else int(np.flatnonzero(sign * e < 0.0)[0])
            raise DriverInputError(f"strain history: {what} (row {k}: {float(e[k])!r}); give magnitudes for mode {mode!r}")
    if e[0] != 0.0:
        # the record starts from an undeformed specimen, loaded to its first strain at the record's
        # initial rate (its first interval's; the mean rate when it starts with a hold): a jump at
        # ~infinite rate gave a rate-dependent model a spurious first-point stress (a viscous network
        # 138 MPa instead of 37 MPa on a constant 2e3 1/s record starting at strain 0.005)
        rate0 = 0.0
        if e.size > 1:
            d0 = (e[1] - e[0]) / (t[1] - t[0])
            dm = (e[-1] - e[0]) / (t[-1] - t[0])
            rate0 = d0 if d0 * e[0] > 0 else (dm if dm * e[0] > 0 else 0.0)
        lead = abs(e[0] / rate0) if rate0 != 0.0 else max(1e-12, 1e-6 * (t[-1] - t[0]))
        t = np.concatenate([[t[0] - lead], t])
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
    return uniaxial(material, t2, e2, True, temperature, adi, rtol=rtol, what="strain-history uniaxial stress", **kw)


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
          adiabatic: bool = True, rtol: float | None = DEFAULT_RTOL, eq_rtol: float = 1e-8, eq_atol: float = 1e-3,
          max_iter: int = 25, max_increment: float | None = None, what: str = "mixed driver") -> pd.DataFrame:
    """General mixed driver (MTest / matmodlab style).

    Parameters
    ----------
    time_s : (n,) increasing times [s] (the output rows).
    prescribed : mapping ``component -> ("F", values)`` or ``("stress", values_Pa)``; components
        are ``"11" ... "33"``.  Components not named are F-controlled at their identity value
        (``F_ij = delta_ij``).  A stress-controlled off-diagonal ``ij`` needs ``ji`` F-controlled.
        ``values`` are arrays of length n or scalars, linear in time between rows.
    rtol : accuracy of the error control (see :func:`uniaxial`); None: one fixed backward-Euler
        increment per row.
    eq_rtol, eq_atol : tolerance ``|sigma_c - target| <= max(eq_rtol ||sigma||, eq_atol)`` [Pa] of
        the stress-controlled components; ``max_iter``: Newton iterations per solve.
    max_increment : if given, rows are added so that no F-controlled component moves more than this
        between rows.

    Returns the driver DataFrame (see :func:`to_frame`).
    """
    rtol = _check_rtol(rtol)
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
            raise DriverInputError(f"mixed driver: F_{c // 3 + 1}{c % 3 + 1} must stay > 0; row {k} has {float(targets[k, c])!r}")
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
    if rtol is None:
        out_ns = None
        status, step = material.compiled.drive_mixed(t, targets, ctrl, temperature, st0, material.vector,
                                                     bool(adiabatic), float(eq_rtol), float(eq_atol), int(max_iter),
                                                     out_F, out_sig, out_th, out_st, out_d, out_it)
    else:
        out_ns = np.empty(n, dtype=np.int64)
        status, step = material.compiled.drive_mixed_adaptive(
            t, targets, ctrl, breakpoints(t, targets), temperature, st0, material.vector, bool(adiabatic),
            float(eq_rtol), float(eq_atol), int(max_iter), rtol, out_F, out_sig, out_th, out_st, out_d, out_it, out_ns)
    if status != 0:
        _raise(status, step, t, out_F, out_th, what, rtol)
    return to_frame(material, t, out_F, out_sig, out_th, out_st, out_d, out_it, out_ns, rtol)


def simple_shear(material: Material, rate: float, gamma: float, n_steps: int = 500,
                 temperature: float = 293.0, thermal: str = "adiabatic", at=None,
                 rtol: float | None = DEFAULT_RTOL) -> pd.DataFrame:
    """Simple shear ``F = I + gamma(t) e1 x e2`` at constant shear rate ``rate`` [1/s] (all of F
    prescribed; normal stresses develop freely).  ``F_12`` is the ``gamma`` column.  Rows:
    ``n_steps`` equal increments plus the shear strains ``at`` if given; accuracy ``rtol``."""
    rate = _check_positive("shear rate", rate)
    gamma = _check_positive("shear strain", gamma)
    n_steps = int(n_steps)
    if n_steps < 1:
        raise DriverInputError(f"n_steps must be >= 1, got {n_steps}")
    if at is None:
        t = np.linspace(0.0, gamma / rate, n_steps + 1)
        x = rate * t
    else:
        x = _merge_rows(np.linspace(0.0, gamma, n_steps + 1), at, gamma, "output shear strains")
        t = x / rate
    adi = _adiabatic(thermal, gamma, rate)
    return mixed(material, t, {"12": ("F", x)}, temperature, adi, rtol=rtol,
                 what=f"simple shear at {rate:g} 1/s")
