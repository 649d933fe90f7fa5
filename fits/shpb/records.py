"""Reading a Kolsky-bar record: input sheet, scope CSVs, volts to strain, baseline.

* the set-up (:class:`BarProperties`, :class:`SpecimenGeometry`, :class:`ShpbSetup`) from a
  HopPyBar-style input sheet ``*Input*.dat`` (tab separated ``key<TAB>value<TAB>unit``,
  Latin-1), with sheet units converted to SI: moduli GPa -> Pa, density g/cm^3 -> kg/m^3,
  lengths mm -> m, temperature deg C -> K (+273.15) (:func:`read_input_sheet`);
* Tektronix-style scope files ``*_Ch<N>.csv``: column 4 time [s], column 5 signal [V]
  (:func:`read_scope_csv`);
* volts to bar strain (half bridge, two active arms),
  ``eps = polarity * V * (2 / GF) / (gain * V_exc)``, so that with ``polarity = +1`` a
  compressive wave gives a negative strain (tension positive) (:func:`volts_to_strain`);
* per-bar channel averaging and baseline = mean of a pre-trigger window (:func:`load_record`,
  which returns a :class:`ShpbRecord`).

Details and the fields used: ``docs/shpb.md`` sections 1 and 2.
"""
from __future__ import annotations

import math
import re
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import ShpbError
from .pulses import pulse_onset

__all__ = [
    "BarProperties",
    "SpecimenGeometry",
    "ShpbSetup",
    "ShpbRecord",
    "read_scope_csv",
    "read_input_sheet",
    "volts_to_strain",
    "load_record",
]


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


def _field(fields: dict[str, str], pattern: str, path: Path, *, required=True, scale: float = 1.0,
           lower: float | None = None, upper: float | None = None) -> float | None:
    """First sheet value whose key matches the regular expression ``pattern``, as a float times
    ``scale`` (the unit conversion); it must be finite and lie in the open interval
    (``lower``, ``upper``) where those are given."""
    rx = re.compile(pattern, re.IGNORECASE)
    for key, val in fields.items():
        if rx.fullmatch(key):
            try:
                v = float(val) * scale
            except ValueError:
                raise ShpbError(f"{path}: field {key!r} is not a number: {val!r}") from None
            if not (math.isfinite(v) and (lower is None or v > lower)
                    and (upper is None or v < upper)):
                rng = ("" if lower is None and upper is None else
                       f" > {lower / scale:g}" if upper is None else
                       f" in ({lower / scale:g}, {upper / scale:g})")
                raise ShpbError(f"{path}: field {key!r} must be a finite number{rng}, "
                                f"got {val!r}")
            return v
    if required:
        label = re.sub(r"\\(.)", r"\1", pattern)  # the regex without its escapes
        raise ShpbError(f"{path}: no field '{label}' in the input sheet")
    return None


def _area(area: float, what: str, path: Path) -> float:
    """``area`` [m^2] if it is finite and > 0 (a huge or tiny diameter can overflow it)."""
    if not (math.isfinite(area) and area > 0):
        raise ShpbError(f"{path}: {what}: cross-section area {area!r} m^2 is not a finite "
                        f"positive number")
    return area


def _bar_from_sheet(fields, prefix: str, gain_key: str, path: Path, notes: list) -> BarProperties:
    p = re.escape(prefix)
    E = _field(fields, p + r" Young's Modulus \(GPa\)", path, scale=1e9, lower=0.0)
    rho = _field(fields, p + r" Density \(g/cm\^3\)", path, scale=1e3, lower=0.0)
    c0 = _field(fields, p + r" Longitudinal Sound Speed \(m/s\)", path, lower=0.0)
    nu = _field(fields, p + r" Poisson Ratio", path, lower=-1.0, upper=0.5)
    d = _field(fields, p + r" Diameter \(mm\)", path, scale=1e-3, lower=0.0)
    dist = _field(fields, p + r" Strain Gage Location \(mm\)", path, scale=1e-3, lower=0.0)
    gf = _field(fields, p + r" Calibrated Gage Factor", path, lower=0.0)
    exc = _field(fields, p + r" Excitation Voltage \(V\)", path, lower=0.0)
    gain = _field(fields, gain_key, path, lower=0.0)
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
                         area_m2=_area(math.pi * d * d / 4, prefix, path),
                         gauge_distance_m=dist, gauge_factor=gf,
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
    length = _field(f, r"Initial Sample Length \(mm\)", path, scale=1e-3, lower=0.0)
    d1 = _field(f, r"d1", path, required=False, lower=0.0)
    d2 = _field(f, r"d2", path, required=False, lower=0.0)
    if d1 is not None and d2 is not None:
        area = _area(d1 * d2 * 1e-6, "specimen", path)
        notes.append(f"specimen: square section d1 x d2 = {d1:g} x {d2:g} mm")
    else:
        d = _field(f, r"Initial Sample Diameter \(mm\)", path, scale=1e-3, lower=0.0)
        area = _area(math.pi * d * d / 4, "specimen", path)
        notes.append(f"specimen: round, diameter {d * 1e3:g} mm")
    t_c = _field(f, r"Test Temperature.*", path, lower=-273.15)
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
    non-numeric or non-finite values, for a time that is not strictly increasing and for uneven
    sampling (intervals that differ by more than 0.1 %: the reduction uses one interval).
    """
    path = Path(path)
    if not path.is_file():
        raise ShpbError(f"scope file not found: {path}")
    try:
        with warnings.catch_warnings():  # an empty file is reported below, as an error
            warnings.filterwarnings("ignore", "loadtxt: input contained no data")
            data = np.loadtxt(path, delimiter=",", usecols=(3, 4), dtype=float, ndmin=2)
    except ValueError as exc:
        raise ShpbError(f"{path}: columns 4-5 must be numbers ({exc})") from None
    t, v = data[:, 0], data[:, 1]
    if t.size < 2:
        raise ShpbError(f"{path}: {t.size} sample(s) in columns 4-5; a record needs at least 2")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(v))):
        raise ShpbError(f"{path}: NaN/inf in time or signal")
    dts = np.diff(t)
    bad = np.flatnonzero(dts <= 0)
    if bad.size:
        raise ShpbError(f"{path}: time not increasing at row {bad[0] + 2}")
    # the reduction assumes one sampling interval (ShpbRecord.dt); allow print rounding only
    dt0 = float(np.median(dts))
    uneven = np.flatnonzero(np.abs(dts - dt0) > 1e-3 * dt0)
    if uneven.size:
        i = int(uneven[0])
        raise ShpbError(f"{path}: uneven sampling at row {i + 2}: interval {dts[i]:.6g} s against "
                        f"{dt0:.6g} s elsewhere (a scope record has one sampling interval)")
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
    for what, chs in (("incident", incident_channels), ("transmitted", transmitted_channels)):
        if len(chs) == 0:
            raise ShpbError(f"{folder}: no {what}-bar channel given ({what}_channels is empty)")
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
