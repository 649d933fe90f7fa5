"""Split-Hopkinson (Kolsky) pressure-bar reduction from raw strain-gauge voltages.

Method, equations and the choices made for the LANL PMMA mini-Kolsky record are in
``docs/shpb.md``.  In short:

1. read the oscilloscope CSVs (column 4 time [s], column 5 signal [V]) and the input sheet;
2. volts to bar strain, ``eps = polarity * V * (2 / GF) / (gain * V_exc)`` (half bridge), so that
   with ``polarity = +1`` a compressive wave gives a negative strain (tension positive);
3. per-bar channel averaging, baseline = mean of a pre-trigger window;
4. detect the incident pulse, shift the three waves to the specimen faces by gauge distance / c0
   (optionally with a Pochhammer-Chree phase correction, and optionally refining the reflected
   wave by its onset);
5. 1-, 2- or 3-wave analysis -> engineering strain rate, strain and stress (compressive
   magnitudes), then true values (incompressible specimen);
6. stress-equilibrium ratio ``R = 2|F1 - F2| / |F1 + F2|`` and a per-point weight mask.

Sign conventions
----------------
Bar strains ``eps_i``, ``eps_r``, ``eps_t`` are **tension positive** (the incident wave of a
compression test is negative).  Specimen quantities returned by :func:`reduce_record` are
**compressive magnitudes** (positive in compression), as stored in test-set files.  With the
incident bar on the left and x pointing towards the transmitted bar, the particle velocities of
the bar faces are ``v1 = -c_i (eps_i - eps_r)`` and ``v2 = -c_t eps_t``, the face forces
(compression positive) are ``F1 = -E_i A_i (eps_i + eps_r)`` and ``F2 = -E_t A_t eps_t``.
"""
from __future__ import annotations

import functools
import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from bcpmat.errors import BcpError

__all__ = [
    "ShpbError",
    "BarProperties",
    "SpecimenGeometry",
    "ShpbSetup",
    "ShpbRecord",
    "ShpbResult",
    "read_scope_csv",
    "read_input_sheet",
    "volts_to_strain",
    "load_record",
    "PulseTimes",
    "pulse_times",
    "pulse_onset",
    "pochhammer_chree_velocity",
    "rayleigh_wave_speed",
    "propagate",
    "equilibrium_ratio",
    "equilibrium_weights",
    "reduce_record",
    "append_to_testset",
    "plot_reduction",
]


class ShpbError(BcpError, ValueError):
    """A Hopkinson-bar record that cannot be reduced (the message says why and where)."""


# =========================================================================== set-up
@dataclass(frozen=True)
class BarProperties:
    """One elastic bar and its gauge.

    Attributes
    ----------
    E_Pa : float            Young's modulus [Pa].
    rho_kg_per_m3 : float   density [kg/m^3].
    c0_m_per_s : float      bar (rod) wave speed [m/s] used for the wave shifts.
    nu : float              Poisson's ratio (dispersion correction only).
    area_m2 : float         cross-section area [m^2].
    gauge_distance_m : float  distance gauge -> specimen face [m].
    gauge_factor : float    strain-gauge factor GF.
    gain : float            amplifier gain.
    excitation_V : float    bridge excitation [V].
    """

    E_Pa: float
    rho_kg_per_m3: float
    c0_m_per_s: float
    nu: float
    area_m2: float
    gauge_distance_m: float
    gauge_factor: float
    gain: float
    excitation_V: float

    @property
    def radius_m(self) -> float:
        """Radius of the round bar of equal area [m] (square bars: equivalent radius)."""
        return math.sqrt(self.area_m2 / math.pi)

    @property
    def impedance_N_s_per_m(self) -> float:
        """Mechanical impedance ``E A / c0`` [N s/m]."""
        return self.E_Pa * self.area_m2 / self.c0_m_per_s


@dataclass(frozen=True)
class SpecimenGeometry:
    """Initial specimen length [m] and cross-section area [m^2]."""

    length_m: float
    area_m2: float
    description: str = ""


@dataclass(frozen=True)
class ShpbSetup:
    """Everything from the input sheet that the reduction needs."""

    incident: BarProperties
    transmitted: BarProperties
    specimen: SpecimenGeometry
    temperature_K: float
    loading: str = "compression"
    sample: str = ""
    notes: tuple[str, ...] = ()


def _sheet_fields(path: Path) -> dict[str, str]:
    """Tab-separated ``key<TAB>value[<TAB>unit<TAB>comment]`` lines -> {key: value}."""
    out: dict[str, str] = {}
    text = path.read_bytes().decode("latin-1")
    for line in text.splitlines():
        parts = line.split("\t")
        if len(parts) >= 2 and parts[0].strip() and parts[1].strip():
            out.setdefault(parts[0].strip(), parts[1].strip())
    return out


def _field(fields: dict[str, str], pattern: str, path: Path, *, required=True) -> float | None:
    """First sheet value whose key matches the regular expression ``pattern`` (as float)."""
    rx = re.compile(pattern, re.IGNORECASE)
    for key, val in fields.items():
        if rx.fullmatch(key):
            try:
                return float(val)
            except ValueError:
                raise ShpbError(f"{path}: field {key!r} is not a number: {val!r}") from None
    if required:
        label = re.sub(r"\\(.)", r"\1", pattern)  # the regex without its escapes
        raise ShpbError(f"{path}: no field '{label}' in the input sheet")
    return None


def _bar_from_sheet(fields, prefix: str, gain_key: str, path: Path, notes: list) -> BarProperties:
    p = re.escape(prefix)
    E = _field(fields, p + r" Young's Modulus \(GPa\)", path) * 1e9
    rho = _field(fields, p + r" Density \(g/cm\^3\)", path) * 1e3
    c0 = _field(fields, p + r" Longitudinal Sound Speed \(m/s\)", path)
    nu = _field(fields, p + r" Poisson Ratio", path)
    d = _field(fields, p + r" Diameter \(mm\)", path) * 1e-3
    dist = _field(fields, p + r" Strain Gage Location \(mm\)", path) * 1e-3
    gf = _field(fields, p + r" Calibrated Gage Factor", path)
    exc = _field(fields, p + r" Excitation Voltage \(V\)", path)
    gain = _field(fields, gain_key, path)
    gain_cal = _field(fields, p + r" Calibrated Gain", path, required=False)
    if gain_cal is not None and gain_cal != gain:
        raise ShpbError(f"{path}: {prefix} gain {gain} differs from its calibrated gain {gain_cal}")
    c_elastic = math.sqrt(E / rho)
    if abs(c_elastic / c0 - 1) > 0.01:
        raise ShpbError(f"{path}: {prefix}: c0 = {c0} m/s but sqrt(E/rho) = {c_elastic:.0f} m/s")
    notes.append(f"{prefix}: c0 = {c0:g} m/s (sheet 'Longitudinal Sound Speed'; "
                 f"sqrt(E/rho) = {c_elastic:.1f} m/s); area from the equivalent diameter "
                 f"{d * 1e3:.4g} mm")
    return BarProperties(E_Pa=E, rho_kg_per_m3=rho, c0_m_per_s=c0, nu=nu,
                         area_m2=math.pi * d * d / 4, gauge_distance_m=dist, gauge_factor=gf,
                         gain=gain, excitation_V=exc)


def read_input_sheet(path: str | Path) -> ShpbSetup:
    """Parse a HopPyBar-style test sheet (``*_Input.dat``, tab separated).

    Fields used (keys as in the sheet; see ``docs/shpb.md``):

    * ``Initial Sample Length (mm)``; sample area ``d1 * d2`` from "Square Sample Dimensions"
      when both are present, otherwise ``pi d^2 / 4`` with ``Initial Sample Diameter (mm)``;
    * ``Test Temperature`` [deg C] -> K (+273.15); ``Test Loading``; ``Sample Description``;
    * per bar (``Incident Bar ...``, ``Transmitted Bar ...``): Young's modulus, density,
      Poisson ratio, ``Longitudinal Sound Speed`` (taken as the rod speed c0; it must agree
      with sqrt(E/rho) to 1 %), ``Diameter`` (equal-area diameter; area = pi d^2/4),
      ``Strain Gage Location`` (distance gauge -> specimen face), ``Calibrated Gage Factor``,
      ``Excitation Voltage``; gains from ``Incident/Reflected Bar Gain`` and
      ``Transmitted Bar Gain`` (checked against ``... Calibrated Gain``).
    """
    path = Path(path)
    if not path.is_file():
        raise ShpbError(f"input sheet not found: {path}")
    f = _sheet_fields(path)
    notes: list[str] = []
    inc = _bar_from_sheet(f, "Incident Bar", r"Incident/Reflected Bar Gain", path, notes)
    tra = _bar_from_sheet(f, "Transmitted Bar", r"Transmitted Bar Gain", path, notes)
    length = _field(f, r"Initial Sample Length \(mm\)", path) * 1e-3
    d1 = _field(f, r"d1", path, required=False)
    d2 = _field(f, r"d2", path, required=False)
    if d1 is not None and d2 is not None:
        area = d1 * d2 * 1e-6
        notes.append(f"specimen: square section d1 x d2 = {d1:g} x {d2:g} mm")
    else:
        d = _field(f, r"Initial Sample Diameter \(mm\)", path) * 1e-3
        area = math.pi * d * d / 4
        notes.append(f"specimen: round, diameter {d * 1e3:g} mm")
    t_c = _field(f, r"Test Temperature.*", path)
    loading = next((v for k, v in f.items() if k.lower() == "test loading"), "compression")
    sample = next((v for k, v in f.items() if k.lower() == "sample description"), "")
    if loading.lower() != "compression":
        raise ShpbError(f"{path}: only compression tests are supported, sheet says {loading!r}")
    return ShpbSetup(incident=inc, transmitted=tra,
                     specimen=SpecimenGeometry(length, area, sample),
                     temperature_K=t_c + 273.15, loading="compression", sample=sample,
                     notes=tuple(notes))


# =========================================================================== raw signals
def read_scope_csv(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """Tektronix-style CSV: column 4 = time [s], column 5 = signal [V] (1-based columns).

    The first columns hold header fields and are ignored. Raises :class:`ShpbError` for
    non-numeric or non-finite values and for a time that is not strictly increasing.
    """
    path = Path(path)
    if not path.is_file():
        raise ShpbError(f"scope file not found: {path}")
    try:
        data = np.loadtxt(path, delimiter=",", usecols=(3, 4), dtype=float, ndmin=2)
    except ValueError as exc:
        raise ShpbError(f"{path}: columns 4-5 must be numbers ({exc})") from None
    t, v = data[:, 0], data[:, 1]
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(v))):
        raise ShpbError(f"{path}: NaN/inf in time or signal")
    bad = np.flatnonzero(np.diff(t) <= 0)
    if bad.size:
        raise ShpbError(f"{path}: time not increasing at row {bad[0] + 2}")
    return t, v


def volts_to_strain(volts, bar: BarProperties, polarity: float = 1.0) -> np.ndarray:
    """Bridge voltage [V] to bar strain (half bridge, two active arms).

    .. math::  \\varepsilon = p \\, V \\, \\frac{2}{GF} \\, \\frac{1}{G \\, V_{exc}}

    With GF = 2.1, G = 100 and V_exc = 10 V this is 9.524e-4 strain per volt.  ``polarity``
    ``p = +1`` keeps the recorded sign (in the PMMA record a compressive wave is negative).
    """
    return polarity * np.asarray(volts, float) * (2.0 / bar.gauge_factor) / (
        bar.gain * bar.excitation_V)


@dataclass
class ShpbRecord:
    """Baseline-corrected, channel-averaged bar strains on one time base (tension positive)."""

    time_s: np.ndarray
    incident_bar: np.ndarray
    transmitted_bar: np.ndarray
    setup: ShpbSetup
    baseline_window_s: tuple[float, float]
    noise_incident: float
    noise_transmitted: float
    files: tuple[str, ...] = ()

    @property
    def dt(self) -> float:
        return float(self.time_s[1] - self.time_s[0])


def _find(folder: Path, pattern: str, what: str) -> list[Path]:
    found = sorted(folder.glob(pattern))
    if not found:
        raise ShpbError(f"{folder}: no {what} ({pattern})")
    return found


def load_record(record_dir: str | Path, *, sheet: str | Path | None = None,
                incident_channels=(1, 2), transmitted_channels=(3, 4),
                polarity: float = 1.0, baseline_window_s: tuple[float, float] | None = None,
                baseline_guard_s: float = 5e-6) -> ShpbRecord:
    """Read a record folder: ``*_Ch<N>.csv`` scope files and one ``*Input*.dat`` sheet.

    Parameters
    ----------
    incident_channels, transmitted_channels : tuple of int
        Channels averaged per bar (mini-Kolsky: Ch1+Ch2 incident, Ch3+Ch4 transmitted).
    baseline_window_s : (t_start, t_end), optional
        Window [s] whose mean is subtracted from every channel.  Default: from the record start
        to ``baseline_guard_s`` before the onset of the incident pulse (detected on the
        averaged incident-bar signal after a provisional baseline over the first 10 % of the
        record).
    """
    folder = Path(record_dir)
    if not folder.is_dir():
        raise ShpbError(f"record folder not found: {folder}")
    sheet_path = Path(sheet) if sheet else _find(folder, "*Input*.dat", "input sheet")[0]
    setup = read_input_sheet(sheet_path)

    def chan(n):
        files = _find(folder, f"*Ch{n}.csv", f"channel {n} file")
        if len(files) > 1:
            raise ShpbError(f"{folder}: several files for channel {n}: {files}")
        return files[0], *read_scope_csv(files[0])

    chans = {n: chan(n) for n in (*incident_channels, *transmitted_channels)}
    t = chans[incident_channels[0]][1]
    for n, (p, tn, _) in chans.items():
        if tn.shape != t.shape or np.max(np.abs(tn - t)) > 1e-3 * (t[1] - t[0]):
            raise ShpbError(f"{p}: time base differs from channel {incident_channels[0]}")
    inc_raw = [volts_to_strain(chans[n][2], setup.incident, polarity) for n in incident_channels]
    tra_raw = [volts_to_strain(chans[n][2], setup.transmitted, polarity)
               for n in transmitted_channels]
    if baseline_window_s is None:
        n10 = max(10, t.size // 10)
        provisional = np.mean(inc_raw, axis=0)
        provisional = provisional - provisional[:n10].mean()
        sgn = -1.0 if abs(provisional.min()) >= abs(provisional.max()) else 1.0
        t_on = pulse_onset(t, provisional, noise=np.std(provisional[:n10]), sign=sgn)
        baseline_window_s = (float(t[0]), float(t_on - baseline_guard_s))
    a, b = baseline_window_s
    win = (t >= a) & (t <= b)
    if win.sum() < 10:
        raise ShpbError(f"baseline window {baseline_window_s} s holds {win.sum()} samples")
    inc = np.mean([x - x[win].mean() for x in inc_raw], axis=0)
    tra = np.mean([x - x[win].mean() for x in tra_raw], axis=0)
    return ShpbRecord(time_s=t, incident_bar=inc, transmitted_bar=tra, setup=setup,
                      baseline_window_s=(float(a), float(b)),
                      noise_incident=float(inc[win].std()),
                      noise_transmitted=float(tra[win].std()),
                      files=tuple(str(chans[n][0]) for n in chans) + (str(sheet_path),))


# =========================================================================== pulses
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


# =========================================================================== dispersion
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


def _dispersion_residual(x, dt: float, distance_m: float, bar: BarProperties,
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
    return _dispersion_residual(_shift_samples(x, k), dt, distance_m, bar, pad_factor,
                                bulk_delay_s=k * dt)


# =========================================================================== equilibrium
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


# =========================================================================== reduction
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
        seg = _dispersion_residual(seg, record.dt, distance, bar)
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


# =========================================================================== figure
def plot_reduction(result: ShpbResult, path, *, title: str = ""):
    """PNG of a reduction: face waves, equilibrium ratio with the weight mask, stress-strain
    (engineering and true, full-weight part marked) and strain rate vs time."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    r = result
    us = r.time_s * 1e6
    fig, ax = plt.subplots(2, 2, figsize=(11, 8))
    a = ax[0, 0]
    a.plot(us, r.eps_i * 1e3, label="incident")
    a.plot(us, r.eps_r * 1e3, label="reflected")
    a.plot(us, r.eps_t * 1e3, label="transmitted")
    a.plot(us, (r.eps_i + r.eps_r) * 1e3, "k:", lw=1, label="incident + reflected")
    a.set(xlabel="time at specimen faces [us]", ylabel="bar strain [1e-3] (tension +)",
          title="waves at the specimen faces")
    a.legend(fontsize=8)
    a = ax[0, 1]
    a.plot(us, np.clip(r.equilibrium_ratio, 0, 1), label="R = 2|F1-F2|/|F1+F2| (clipped at 1)")
    a.plot(us, r.point_weight, "k--", label="point weight")
    a.axhline(r.info.get("r_equilibrium", 0.1), color="r", lw=0.8, ls=":",
              label="equilibrium threshold")
    a2 = a.twinx()
    a2.plot(us, r.F1_N, "C2", lw=0.8, label="F1 (front)")
    a2.plot(us, r.F2_N, "C3", lw=0.8, label="F2 (back)")
    a2.set_ylabel("face force [N] (compression +)")
    a.set(xlabel="time [us]", ylabel="R, weight", ylim=(0, 1.05), title="stress equilibrium")
    a.legend(fontsize=7, loc="upper left")
    a2.legend(fontsize=7, loc="lower right")
    keep = (r.time_s >= 0) & (r.time_s <= r.t_end_s)
    full = keep & (r.point_weight >= 1)
    a = ax[1, 0]
    a.plot(r.eng_strain[keep], r.eng_stress_Pa[keep] / 1e6, "C0", lw=0.8, label="engineering")
    a.plot(r.true_strain[keep], r.true_stress_Pa[keep] / 1e6, "C1", lw=0.8, label="true")
    a.plot(r.true_strain[full], r.true_stress_Pa[full] / 1e6, "C1", lw=2.5,
           label="true, weight 1")
    a.set(xlabel="strain (compression +)", ylabel="stress [MPa]",
          title=f"{r.analysis}-wave" + (", dispersion corrected" if r.dispersion else ""))
    a.legend(fontsize=8)
    a = ax[1, 1]
    a.plot(us, r.variants["rate_12"], label="2 c0 eps_r / L (1-, 2-wave)")
    a.plot(us, r.variants["rate_3"], label="3-wave")
    for tv, name in ((r.t_equilibrium_s, "equilibrium"), (r.t_unload_s, "unloading")):
        a.axvline(tv * 1e6, color="k", lw=0.8, ls=":")
        a.text(tv * 1e6, a.get_ylim()[1] * 0.9, " " + name, fontsize=7)
    a.set(xlabel="time [us]", ylabel="engineering strain rate [1/s]", title="strain rate")
    a.legend(fontsize=8)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)
