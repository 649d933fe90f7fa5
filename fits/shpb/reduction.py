"""The Kolsky-bar reduction: :func:`reduce_record` -> :class:`ShpbResult`, and
:func:`append_to_testset`.

The gauge waves are moved to the specimen faces (``eps_i(t) = x_i(t - d_i/c_i)``,
``eps_r(t) = x_i(t + d_i/c_i)``, ``eps_t(t) = x_t(t + d_t/c_t)``, optionally with the
Pochhammer-Chree phase correction of :mod:`fits.shpb.dispersion` and the onset refinement of the
reflected wave), then 1-, 2- or 3-wave analysis (compressive magnitudes; L_s, A_s specimen
length [m] and area [m^2])::

    rate_12 = 2 c_i eps_r / L_s                          (1- and 2-wave)      [1/s]
    rate_3  = (c_i (eps_r - eps_i) + c_t eps_t) / L_s    (3-wave)             [1/s]
    stress_1 = -E_t A_t eps_t / A_s,  stress_2 = -E_i A_i (eps_i + eps_r) / A_s,
    stress_3 = (stress_1 + stress_2) / 2                                      [Pa]
    eng_strain = int_0^t rate dt;  true_strain = -ln(1 - e);
    true_stress = s (1 - e);  true_rate = eng_rate / (1 - e)   (incompressible specimen)

with face forces (compression positive) ``F1 = -E_i A_i (eps_i + eps_r)``,
``F2 = -E_t A_t eps_t`` [N], the equilibrium ratio and weight mask of
:mod:`fits.shpb.equilibrium`, and the test-set curve (MPa columns, ``docs/data.md``).
See ``docs/shpb.md`` sections 3 to 5.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .dispersion import dispersion_residual
from .equilibrium import equilibrium_ratio, equilibrium_weights
from .errors import ShpbError
from .pulses import pulse_times
from .records import ShpbRecord, ShpbSetup

__all__ = ["ShpbResult", "reduce_record", "append_to_testset"]


@dataclass
class ShpbResult:
    """Reduced Kolsky-bar test. Time base: the specimen faces, t = 0 at loading onset.

    Bar strains ``eps_i``, ``eps_r``, ``eps_t`` are tension positive; specimen quantities are
    compressive magnitudes; forces F1 (front, incident side) and F2 (back) in N, compression
    positive.  ``eng_strain_rate`` [1/s], ``eng_strain`` [-], ``eng_stress_Pa`` [Pa] are those
    of the chosen ``analysis``; the ``rate_*``/``stress_*`` arrays hold every variant.
    """

    time_s: np.ndarray
    eps_i: np.ndarray
    eps_r: np.ndarray
    eps_t: np.ndarray
    F1_N: np.ndarray
    F2_N: np.ndarray
    eng_strain_rate: np.ndarray
    eng_strain: np.ndarray
    eng_stress_Pa: np.ndarray
    true_strain: np.ndarray
    true_stress_Pa: np.ndarray
    true_strain_rate: np.ndarray
    equilibrium_ratio: np.ndarray
    point_weight: np.ndarray
    variants: dict
    analysis: int
    dispersion: bool
    setup: ShpbSetup
    t_ramp_s: float
    t_equilibrium_s: float
    t_unload_s: float
    t_end_s: float
    shifts_s: dict
    info: dict = field(default_factory=dict)

    def summary(self) -> dict:
        """Key numbers (SI) of the reduction."""
        ip = int(np.argmax(self.eng_stress_Pa))
        w1 = self.point_weight >= 1.0
        return dict(
            analysis=self.analysis, dispersion=self.dispersion,
            peak_eng_stress_Pa=float(self.eng_stress_Pa[ip]),
            eng_strain_at_peak=float(self.eng_strain[ip]),
            time_at_peak_s=float(self.time_s[ip]),
            peak_true_stress_Pa=float(self.true_stress_Pa.max()),
            peak_eng_strain_rate=float(self.eng_strain_rate.max()),
            max_eng_strain=float(self.eng_strain.max()),
            mean_true_rate_equilibrated=float(self.true_strain_rate[w1].mean()),
            mean_eng_rate_equilibrated=float(self.eng_strain_rate[w1].mean()),
            t_ramp_s=self.t_ramp_s, t_equilibrium_s=self.t_equilibrium_s,
            t_unload_s=self.t_unload_s, t_end_s=self.t_end_s,
            eng_strain_at_equilibrium=float(np.interp(self.t_equilibrium_s, self.time_s,
                                                      self.eng_strain)),
            eng_strain_at_unload=float(np.interp(self.t_unload_s, self.time_s,
                                                 self.eng_strain)),
            **{f"shift_{k}_s": v for k, v in self.shifts_s.items()},
        )

    def curve_columns(self, stride: int = 1) -> dict[str, np.ndarray]:
        """Columns of the test-set curve file (magnitudes, MPa), from loading onset to
        ``t_end``.  ``stride > 1`` keeps every stride-th point after a centred moving
        average over ``stride`` samples (a boxcar low-pass against aliasing of gauge noise)
        of the engineering strain, stress and rate; the true columns are computed from those
        (``-ln(1-e)``, ``s (1-e)``, ``rate/(1-e)``); ``point_weight`` and
        ``equilibrium_ratio`` are sampled, not averaged."""
        keep = (self.time_s >= 0.0) & (self.time_s <= self.t_end_s)
        idx = np.flatnonzero(keep)

        def sm(x):
            if stride <= 1:
                return x[idx]
            k = np.ones(stride) / stride
            return np.convolve(x, k, mode="same")[idx][::stride]

        pick = (lambda x: x[idx]) if stride <= 1 else (lambda x: x[idx][::stride])
        t = pick(self.time_s)
        e = sm(self.eng_strain)
        e[0] = 0.0  # the first kept sample is the loading onset, where e = 0 by definition
        s = sm(self.eng_stress_Pa)
        rate = sm(self.eng_strain_rate)
        # true values from the (smoothed) engineering ones, so the columns stay consistent
        cols = dict(
            time_s=t - t[0],
            true_strain=-np.log1p(-e),
            true_stress_MPa=s * (1 - e) / 1e6,
            point_weight=pick(self.point_weight),
            eng_strain=e,
            eng_stress_MPa=s / 1e6,
            strain_rate_1_per_s=rate / (1 - e),
            eng_strain_rate_1_per_s=rate,
            equilibrium_ratio=pick(self.equilibrium_ratio),
        )
        if np.any(cols["true_strain"] < 0):
            i = int(np.flatnonzero(cols["true_strain"] < 0)[0])
            raise ShpbError(f"negative specimen strain {cols['true_strain'][i]:.3g} at "
                            f"t = {cols['time_s'][i] * 1e6:.3f} us after onset")
        return cols

    def to_curve(self, test_id: str, *, stride: int = 5, source: str = "", file: str = ""):
        """A :class:`fits.testset.Curve` (mode compression, thermal adiabatic, nominal rate =
        mean true strain rate where ``point_weight == 1``, temperature from the sheet)."""
        import pandas as pd

        from ..testset import Curve

        cols = self.curve_columns(stride)
        w = cols["point_weight"] >= 1.0
        if not np.any(w):
            raise ShpbError("no point with full weight; cannot define a nominal rate")
        rate = float(np.mean(cols["strain_rate_1_per_s"][w]))
        extra = pd.DataFrame({k: cols[k] for k in ("eng_strain", "eng_stress_MPa",
                                                   "strain_rate_1_per_s",
                                                   "eng_strain_rate_1_per_s",
                                                   "equilibrium_ratio")})
        return Curve(test_id=test_id, mode="compression", strain_rate_1_per_s=rate,
                     temperature_K=self.setup.temperature_K, thermal="adiabatic",
                     true_strain=cols["true_strain"],
                     true_stress_Pa=cols["true_stress_MPa"] * 1e6, time_s=cols["time_s"],
                     point_weight=cols["point_weight"], extra=extra, source=source,
                     file=file or f"{test_id}.csv",
                     meta={"analysis": f"{self.analysis}-wave",
                           "dispersion": "yes" if self.dispersion else "no"})


def _segment(record: ShpbRecord, x, t_lo: float, t_hi: float):
    i = int(np.searchsorted(record.time_s, t_lo))
    j = int(np.searchsorted(record.time_s, t_hi))
    if t_lo < record.time_s[0] or t_hi > record.time_s[-1] or j - i < 10:
        raise ShpbError(f"wave window {t_lo * 1e6:.2f}..{t_hi * 1e6:.2f} us is outside the "
                        f"record ({record.time_s[0] * 1e6:.2f}..{record.time_s[-1] * 1e6:.2f} us)")
    return record.time_s[i:j], x[i:j]


def _to_face(record, x, bar, t_gauge_lo, t_gauge_hi, distance, offset, tau, dispersion):
    """Wave seen at the gauge on [t_gauge_lo, t_gauge_hi], moved to the specimen face: face
    time = gauge time + ``offset`` (the bulk shift, +d/c0 towards the specimen, -d/c0 back
    from it) and, with ``dispersion``, the residual Pochhammer-Chree phase over ``distance``
    (signed like ``offset``). Sampled at face times ``tau``."""
    tg, seg = _segment(record, x, t_gauge_lo, t_gauge_hi)
    if dispersion:
        seg = dispersion_residual(seg, record.dt, distance, bar)
    return np.interp(tau, tg + offset, seg, left=0.0, right=0.0)


def _moving_average(x, n: int) -> np.ndarray:
    """Centred moving average over n samples (edges: shorter windows, no zero bias)."""
    if n <= 1:
        return np.asarray(x, float).copy()
    k = np.ones(n)
    return np.convolve(x, k, mode="same") / np.convolve(np.ones_like(x), k, mode="same")


def reduce_record(record: ShpbRecord, *, analysis: int = 1, dispersion: bool = False,
                  refine: str | None = None, pre_s: float = 2e-6, post_s: float = 6e-6,
                  smooth_s: float = 0.5e-6, r_start: float = 0.3, r_equilibrium: float = 0.1,
                  hold_s: float = 1e-6, unload_fraction: float = 0.1,
                  end_fraction: float = 0.05) -> ShpbResult:
    """1-, 2- or 3-wave reduction of a Kolsky-bar compression record.

    Face waves (tension positive) ``eps_i(t) = x_i(t - d_i/c_i)``,
    ``eps_r(t) = x_i(t + d_i/c_i)``, ``eps_t(t) = x_t(t + d_t/c_t)`` (x: gauge signals,
    d: gauge distances; phase-velocity dispersion correction if ``dispersion``).
    Specimen (compressive magnitudes, L_s length, A_s area)::

        rate_12 = 2 c_i eps_r / L_s                                  (1- and 2-wave)
        rate_3  = (c_i (eps_r - eps_i) + c_t eps_t) / L_s            (3-wave)
        stress_1 = -E_t A_t eps_t / A_s                  (back face, transmitted only)
        stress_2 = -E_i A_i (eps_i + eps_r) / A_s        (front face, incident + reflected)
        stress_3 = (stress_1 + stress_2) / 2
        analysis 1: (rate_12, stress_1); 2: (rate_12, stress_2); 3: (rate_3, stress_3)
        eng_strain = int_0^t rate dt;  true_strain = -ln(1 - e);
        true_stress = s (1 - e);  true_rate = eng_rate / (1 - e)

    Times of the result (t = 0 is the foot of the incident pulse at the specimen face, the
    start of loading; strain is integrated from there):

    * ``t_unload``: the earlier of (a) the first time after the strain-rate peak at which the
      specimen strain rate (moving average over ``smooth_s``) has fallen to
      ``unload_fraction`` x its peak (the specimen stops straining: a strong specimen
      "stops" the incident pulse before it ends) and (b) the time
      the incident pulse has fallen to half its peak at the face (:func:`pulse_times`
      ``half_fall``), so that the rule also holds for a softening material;
    * ``t_end``: the curve ends where the specimen stress falls below ``end_fraction`` x its
      peak after the peak, or at the window end;
    * ``t_ramp``, ``t_equilibrium``: see :func:`equilibrium_weights`, applied to R computed
      from the face forces after a centred moving average over ``smooth_s``.

    Parameters
    ----------
    analysis : {1, 2, 3}
    dispersion : bool
        Pochhammer-Chree phase correction of each wave between gauge and face.
    refine : None or 'onset'
        ``'onset'`` shifts the reflected wave so that its half-rise time coincides with the
        half-rise of the incident wave at the face (a reflection starts the instant the
        incident wave arrives).  The transmitted wave is never refined: its onset lags
        physically (wave transit through the specimen and stress build-up).
    pre_s, post_s : float
        Analysis window at the faces: from ``pre_s`` before the incident foot to ``post_s``
        after the end of the incident pulse (last sample above 10 % of its peak).
    """
    if analysis not in (1, 2, 3):
        raise ShpbError(f"analysis must be 1, 2 or 3, got {analysis!r}")
    if refine not in (None, "onset"):
        raise ShpbError(f"refine must be None or 'onset', got {refine!r}")
    s = record.setup
    bi, bt, sp = s.incident, s.transmitted, s.specimen
    t, dt = record.time_s, record.dt
    ti, tt = bi.gauge_distance_m / bi.c0_m_per_s, bt.gauge_distance_m / bt.c0_m_per_s
    # incident pulse at the incident gauge (compressive: negative)
    pi_ = pulse_times(t, record.incident_bar, noise=record.noise_incident, sign=-1.0,
                      stop=t[0] + 0.5 * (t[-1] - t[0]))
    length = (pi_.end - pi_.foot) + pre_s + post_s
    if length > 2 * ti - pre_s:
        raise ShpbError(f"incident pulse ({(pi_.end - pi_.foot) * 1e6:.1f} us) + margins is "
                        f"longer than the gauge round trip 2 d/c0 = {2 * ti * 1e6:.1f} us: "
                        f"incident and reflected waves overlap at the gauge")
    # face time base: t_face = t_gauge + ti for the incident wave
    tau = (pi_.foot + ti - pre_s) + np.arange(int(round(length / dt))) * dt
    guard = 0.5 * (2 * ti - length)  # quiet time kept around each gauge window
    lo, hi = tau[0] - guard, tau[-1] + guard
    eps_i = _to_face(record, record.incident_bar, bi, lo - ti, hi - ti, bi.gauge_distance_m,
                     ti, tau, dispersion)
    shift_r = ti
    if refine == "onset":
        pr = pulse_times(t, record.incident_bar, noise=record.noise_incident, sign=+1.0,
                         start=pi_.end + ti, stop=hi + ti)
        shift_r = pr.half_rise - pi_.half_rise - ti
    eps_r = _to_face(record, record.incident_bar, bi, lo + shift_r, hi + shift_r,
                     -bi.gauge_distance_m, -shift_r, tau, dispersion)
    eps_t = _to_face(record, record.transmitted_bar, bt, lo + tt, hi + tt,
                     -bt.gauge_distance_m, -tt, tau, dispersion)
    # specimen
    L, As = sp.length_m, sp.area_m2
    rate_12 = 2 * bi.c0_m_per_s * eps_r / L
    rate_3 = (bi.c0_m_per_s * (eps_r - eps_i) + bt.c0_m_per_s * eps_t) / L
    F1 = -bi.E_Pa * bi.area_m2 * (eps_i + eps_r)
    F2 = -bt.E_Pa * bt.area_m2 * eps_t
    stress = {1: F2 / As, 2: F1 / As, 3: 0.5 * (F1 + F2) / As}
    rates = {1: rate_12, 2: rate_12, 3: rate_3}
    rate, sig = rates[analysis], stress[analysis]
    # t = 0 at the incident foot on the face; integrate the strain from there
    i0 = int(np.searchsorted(tau, pi_.foot + ti))
    time = tau - (pi_.foot + ti)
    e = np.zeros_like(rate)
    e[i0:] = np.concatenate([[0.0], np.cumsum(0.5 * (rate[i0 + 1:] + rate[i0:-1]) * dt)])
    if np.any(e >= 1):
        raise ShpbError("engineering strain reaches 1: check the specimen length/sheet")
    true_strain = -np.log1p(-e)
    true_stress = sig * (1 - e)
    true_rate = rate / (1 - e)
    # unloading and curve end
    t_unload = pi_.half_fall - pi_.foot
    n_s = max(1, int(round(smooth_s / dt)))
    rate_s = _moving_average(rate, n_s)
    ip_rate = int(np.argmax(np.where(time >= 0, rate_s, -np.inf)))
    slow = np.flatnonzero(rate_s[ip_rate:] <= unload_fraction * rate_s[ip_rate])
    if slow.size:
        t_unload = min(t_unload, float(time[ip_rate + int(slow[0])]))
    iu = int(np.searchsorted(time, t_unload))
    ip_sig = int(np.argmax(np.where(time >= 0, sig, -np.inf)))
    endi = np.flatnonzero(sig[ip_sig:] < end_fraction * sig[ip_sig])
    ie = ip_sig + int(endi[0]) if endi.size else sig.size - 1
    ie = max(ie, min(iu, sig.size - 1))
    R = equilibrium_ratio(_moving_average(F1, n_s), _moving_average(F2, n_s))
    w, ta, tb = equilibrium_weights(time, R, t_load=0.0, t_unload=t_unload,
                                    r_start=r_start, r_equilibrium=r_equilibrium,
                                    hold_s=hold_s)
    variants = {"rate_12": rate_12, "rate_3": rate_3, "stress_1": stress[1],
                "stress_2": stress[2], "stress_3": stress[3]}
    return ShpbResult(time_s=time, eps_i=eps_i, eps_r=eps_r, eps_t=eps_t, F1_N=F1, F2_N=F2,
                      eng_strain_rate=rate, eng_strain=e, eng_stress_Pa=sig,
                      true_strain=true_strain, true_stress_Pa=true_stress,
                      true_strain_rate=true_rate, equilibrium_ratio=R, point_weight=w,
                      variants=variants, analysis=analysis, dispersion=dispersion, setup=s,
                      t_ramp_s=ta, t_equilibrium_s=tb, t_unload_s=float(t_unload),
                      t_end_s=float(time[ie]),
                      shifts_s={"incident": ti, "reflected": shift_r, "transmitted": tt},
                      info={"incident_pulse_at_gauge": pi_, "refine": refine,
                            "smooth_s": smooth_s, "r_start": r_start,
                            "r_equilibrium": r_equilibrium, "hold_s": hold_s})


def append_to_testset(result: ShpbResult, folder, test_id: str, *, stride: int = 5,
                      source: str = "", replace: bool = False) -> Path:
    """Write the reduced curve into test-set ``folder`` (creating or appending ``tests.csv``);
    returns the curve-file path.  See :meth:`ShpbResult.to_curve`."""
    from ..testset import add_curve

    curve = result.to_curve(test_id, stride=stride, source=source)
    return add_curve(folder, curve, replace=replace)
