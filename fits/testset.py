"""Test sets: a manifest ``tests.csv`` plus one CSV per measured (or synthetic) curve.

The on-disk format is the one of ``CONVENTIONS.md`` ("Test-set directories"); ``docs/data.md``
describes it as implemented here, with every check the loader makes.

Conventions used in this module
-------------------------------
* SI inside: strain [-], stress [Pa], time [s], temperature [K].  Files store stress in MPa
  (column ``true_stress_MPa`` / ``eng_stress_MPa``).
* Files store **magnitudes**; the manifest ``mode`` gives the sign.  ``Curve.true_strain`` and
  ``Curve.true_stress_Pa`` are magnitudes too; ``Curve.signed_strain()`` /
  ``Curve.signed_stress()`` return tension-positive values (compression and uniaxial strain are
  taken as compressive, shear as positive).  The one exception is mode ``cyclic`` (uniaxial stress
  along a history that may reverse, e.g. compression then tension): its files and arrays hold
  **signed, tension-positive** values, the strain history is followed along its path (as measured
  with ``time_s``; without it at the constant nominal rate along the path, ``Curve.path_time_s``).
* Row numbers in error messages are **spreadsheet rows**: the header line is row 1, the first
  data line is row 2 (what a user sees when opening the CSV in a spreadsheet).  Blank lines are
  counted (and rejected, because they hold no numbers).

Engineering to true conversion (uniaxial stress, incompressible material, stretch ``lam``)::

    tension:      lam = 1 + e,  eps = ln(1 + e),   sigma = s (1 + e)
    compression:  lam = 1 - e,  eps = -ln(1 - e),  sigma = s (1 - e)     (e, s, eps, sigma >= 0)
    uniaxial_strain (compressive, lateral strains zero, area constant):
                  eps = -ln(1 - e),  sigma = s
    cyclic (signed, tension positive, e > -1):
                  lam = 1 + e,  eps = ln(1 + e),   sigma = s (1 + e)

Shear curves cannot be given as engineering columns (no unique conversion); they are rejected.
"""
from __future__ import annotations

import csv
import logging
import math
import re
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterator, Sequence

import numpy as np
import pandas as pd

from bcpmat.errors import BcpError
from bcpmat.thermal import (DEFAULT_SPECIMEN_LENGTH_M, DEFAULT_THERMAL_DIFFUSIVITY_M2_PER_S,  # noqa: F401
                            THERMAL_OPTIONS, ThermalDecision, resolve_thermal)

__all__ = [
    "TestSetError",
    "EngineeringConversionWarning",
    "Curve",
    "TestSet",
    "ThermalDecision",
    "MODES",
    "SIGNED_MODES",
    "THERMAL_OPTIONS",
    "MAX_TRUE_STRAIN",
    "MANIFEST_NAME",
    "MANIFEST_REQUIRED",
    "MANIFEST_OPTIONAL",
    "REPLICATE_TEMPERATURE_TOL_K",
    "REPLICATE_RATE_FACTOR",
    "load_testset",
    "read_csv_checked",
    "numeric_column",
    "require_columns",
    "load_curve_file",
    "save_testset",
    "add_curve",
    "eng_to_true",
    "resolve_thermal",
    "DEFAULT_SPECIMEN_LENGTH_M",
    "DEFAULT_THERMAL_DIFFUSIVITY_M2_PER_S",
]

log = logging.getLogger(__name__)

MANIFEST_NAME = "tests.csv"
#: manifest columns that must be present (``weight`` and ``source`` are optional)
MANIFEST_REQUIRED = ("test_id", "file", "mode", "strain_rate_1_per_s", "temperature_K", "thermal")
#: optional manifest columns the loader reads (others are kept as text in ``Curve.meta``)
MANIFEST_OPTIONAL = ("weight", "source", "replicate_group")
MODES = ("compression", "tension", "uniaxial_strain", "shear", "cyclic")
#: modes whose files and arrays hold signed (tension-positive) values instead of magnitudes
SIGNED_MODES = ("cyclic",)
#: sign of the stored magnitudes in the tension-positive convention (1 for the signed modes)
MODE_SIGN = {"compression": -1.0, "tension": 1.0, "uniaxial_strain": -1.0, "shear": 1.0, "cyclic": 1.0}
#: largest admissible true-strain magnitude per mode (compression 5 is a stretch of 0.0067;
#: shear is the shear strain gamma)
MAX_TRUE_STRAIN = {"compression": 5.0, "tension": 5.0, "uniaxial_strain": 5.0, "shear": 20.0, "cyclic": 5.0}
#: replicates of one condition: temperatures within this [K] and nominal rates within this factor
REPLICATE_TEMPERATURE_TOL_K = 1.0
REPLICATE_RATE_FACTOR = 10 ** 0.1

_MPA = 1e6


class TestSetError(BcpError, ValueError):
    """A bad test-set file. The message names the file, the spreadsheet row and the column.

    Attributes ``file``, ``row`` (spreadsheet row: header = 1, first data line = 2; ``None``
    when the problem is not row-specific) and ``column`` are kept for programs.
    """

    __test__ = False  # not a pytest test class

    def __init__(self, message: str, *, file: str | Path | None = None,
                 row: int | None = None, column: str | None = None):
        self.file = None if file is None else str(file)
        self.row = row
        self.column = column
        where = []
        if self.file is not None:
            where.append(self.file)
        if row is not None:
            where.append(f"row {row}")
        if column is not None:
            where.append(f"column '{column}'")
        super().__init__((", ".join(where) + ": " if where else "") + message)


class EngineeringConversionWarning(UserWarning):
    """Issued when a curve file gives engineering columns and the loader converts them."""


# --------------------------------------------------------------------------- objects
@dataclass
class Curve:
    """One measured curve with its test state.

    Parameters
    ----------
    test_id : str
        Unique name in its test set.
    mode : {'compression', 'tension', 'uniaxial_strain', 'shear', 'cyclic'}
    strain_rate_1_per_s : float
        Nominal true strain rate magnitude [1/s], > 0 (for ``cyclic`` without ``time_s``: the
        rate along the whole path, reversals included).
    temperature_K : float
        Initial temperature [K], > 0.
    thermal : {'isothermal', 'adiabatic', 'auto'}
        See :func:`resolve_thermal` for ``'auto'``.
    weight : float
        Weight of the curve in a set score, >= 0.
    source : str
        Where the data come from.
    true_strain : ndarray
        True (logarithmic) strain magnitude [-], >= 0; signed, tension positive, for ``cyclic``.
    true_stress_Pa : ndarray
        True stress magnitude [Pa]; signed, tension positive, for ``cyclic``.
    time_s : ndarray or None
        Time [s], strictly increasing, when the strain history is to be followed as measured.
    point_weight : ndarray or None
        Per-point weight (mask) >= 0, e.g. 0 before stress equilibrium in a Hopkinson test.
    extra : DataFrame
        Every other column of the curve file, unchanged.
    file : str
        Curve file name relative to the test-set folder.
    meta : dict
        Extra manifest columns of this row.
    converted_from_engineering : bool
        True when the true columns were computed from ``eng_strain``/``eng_stress_MPa``.
    replicate_group : str
        Name of the replicate group (several specimens tested at one condition: same mode,
        thermal condition, temperature within ``REPLICATE_TEMPERATURE_TOL_K`` and nominal rate
        within a factor ``REPLICATE_RATE_FACTOR``); empty when the curve is no replicate.
    """

    __test__ = False

    test_id: str
    mode: str
    strain_rate_1_per_s: float
    temperature_K: float
    thermal: str
    true_strain: np.ndarray
    true_stress_Pa: np.ndarray
    weight: float = 1.0
    source: str = ""
    time_s: np.ndarray | None = None
    point_weight: np.ndarray | None = None
    extra: pd.DataFrame = field(default_factory=pd.DataFrame)
    file: str = ""
    meta: dict = field(default_factory=dict)
    converted_from_engineering: bool = False
    replicate_group: str = ""

    def __post_init__(self):
        if self.mode not in MODES:
            raise TestSetError(f"unknown mode {self.mode!r}; expected one of {MODES}")
        if self.thermal not in THERMAL_OPTIONS:
            raise TestSetError(f"unknown thermal {self.thermal!r}; "
                               f"expected one of {THERMAL_OPTIONS}")
        self.true_strain = np.asarray(self.true_strain, dtype=float)
        self.true_stress_Pa = np.asarray(self.true_stress_Pa, dtype=float)
        if self.true_strain.shape != self.true_stress_Pa.shape or self.true_strain.ndim != 1:
            raise TestSetError(f"curve {self.test_id!r}: true_strain and true_stress_Pa must be "
                               f"1-D arrays of equal length")
        for name in ("time_s", "point_weight"):
            v = getattr(self, name)
            if v is not None:
                v = np.asarray(v, dtype=float)
                if v.shape != self.true_strain.shape:
                    raise TestSetError(f"curve {self.test_id!r}: {name} has {v.size} points, "
                                       f"strain has {self.true_strain.size}")
                setattr(self, name, v)
        if not self.file:
            self.file = f"{self.test_id}.csv"

    @property
    def n_points(self) -> int:
        return int(self.true_strain.size)

    @property
    def sign(self) -> float:
        """+1 for tension/shear, -1 for compression/uniaxial strain (tension-positive)."""
        return MODE_SIGN[self.mode]

    def signed_strain(self) -> np.ndarray:
        """True strain, tension positive [-]: ``sign * true_strain``."""
        return self.sign * self.true_strain

    def signed_stress(self) -> np.ndarray:
        """True stress, tension positive [Pa]: ``sign * true_stress_Pa``."""
        return self.sign * self.true_stress_Pa

    @property
    def signed(self) -> bool:
        """True when the arrays hold signed values (mode ``cyclic``), not magnitudes."""
        return self.mode in SIGNED_MODES

    def strain_path(self) -> np.ndarray:
        """Strain path [-] at the points from an undeformed specimen: |eps_0| + sum |d eps| (the
        strain itself for a monotonic curve of magnitudes)."""
        e = self.true_strain
        return abs(e[0]) + np.concatenate([[0.0], np.cumsum(np.abs(np.diff(e)))])

    def path_time_s(self) -> np.ndarray:
        """Time [s] at the points: ``time_s`` if given, else the time at the constant nominal rate
        along the strain path, ``strain_path() / strain_rate_1_per_s``."""
        if self.time_s is not None:
            return self.time_s
        return self.strain_path() / self.strain_rate_1_per_s

    def test_duration_s(self) -> float:
        """Test duration [s]: the time span if ``time_s`` is given, else the strain path at the
        nominal rate (``max(true_strain) / strain_rate_1_per_s`` for a monotonic curve)."""
        if self.time_s is not None:
            return float(self.time_s[-1] - self.time_s[0])
        if self.signed:
            return float(self.path_time_s()[-1])
        return float(np.max(self.true_strain) / self.strain_rate_1_per_s)

    def resolved_thermal(self, **kwargs) -> "ThermalDecision":
        """Thermal regime of this curve by the one rule :func:`bcpmat.thermal.resolve_thermal`:
        ``thermal`` itself unless it is ``'auto'``, in which case the test duration decides
        (keyword arguments are passed on)."""
        return resolve_thermal(self.thermal, duration_s=self.test_duration_s(), **kwargs)


@dataclass
class TestSet:
    """A named list of :class:`Curve` loaded from (or to be saved to) ``folder``."""

    __test__ = False

    name: str
    folder: Path | None
    curves: list[Curve] = field(default_factory=list)

    def __iter__(self) -> Iterator[Curve]:
        return iter(self.curves)

    def __len__(self) -> int:
        return len(self.curves)

    def __getitem__(self, key: int | str) -> Curve:
        if isinstance(key, str):
            for c in self.curves:
                if c.test_id == key:
                    return c
            raise KeyError(f"no curve {key!r} in test set {self.name!r}; have {self.ids}")
        return self.curves[key]

    @property
    def ids(self) -> list[str]:
        return [c.test_id for c in self.curves]

    def replicate_groups(self) -> dict[str, list[str]]:
        """Replicate groups: {group name: [test_id, ...]} in manifest order (curves without a
        ``replicate_group`` are in none).  A group may hold a single curve; the loader accepts
        that, the diagnostics refuse to judge it (``docs/diagnostics.md``)."""
        out: dict[str, list[str]] = {}
        for c in self.curves:
            if c.replicate_group:
                out.setdefault(c.replicate_group, []).append(c.test_id)
        return out


# --------------------------------------------------------------------------- conversions
def eng_to_true(eng_strain, eng_stress, mode: str):
    """Engineering to true strain/stress magnitudes, incompressible material.

    Parameters
    ----------
    eng_strain, eng_stress : array_like
        Engineering strain and stress **magnitudes** (stress in any unit; the result has the
        same unit).
    mode : {'tension', 'compression', 'uniaxial_strain'}

    Returns
    -------
    true_strain, true_stress : ndarray
        ``tension``: eps = ln(1 + e), sigma = s (1 + e).
        ``compression``: eps = -ln(1 - e), sigma = s (1 - e) (requires e < 1).
        ``uniaxial_strain``: eps = -ln(1 - e), sigma = s (area does not change).
    """
    e = np.asarray(eng_strain, dtype=float)
    s = np.asarray(eng_stress, dtype=float)
    if mode == "tension":
        return np.log1p(e), s * (1.0 + e)
    if mode in ("compression", "uniaxial_strain"):
        if np.any(e >= 1.0):
            raise TestSetError("engineering compressive strain must be < 1")
        eps = -np.log1p(-e)
        return eps, (s * (1.0 - e) if mode == "compression" else s.copy())
    if mode == "cyclic":   # signed: the tension formula holds on both sides
        if np.any(e <= -1.0):
            raise TestSetError("engineering strain must be > -1")
        return np.log1p(e), s * (1.0 + e)
    raise TestSetError(f"no engineering-to-true conversion for mode {mode!r}")


# --------------------------------------------------------------------------- reading helpers
def _is_file(path: Path) -> bool:
    """``path.is_file()``, but False where the OS refuses the name (e.g. too long: OSError)."""
    try:
        return path.is_file()
    except OSError:
        return False


def read_csv_checked(path: Path) -> pd.DataFrame:
    """Read a CSV file as text cells (every loader of ``fits`` uses it): a missing, empty,
    non-UTF-8 or malformed file, or a duplicated column, is a :class:`TestSetError` naming the file
    and the row."""
    if not _is_file(path):
        raise TestSetError("file not found", file=path)
    raw = path.read_bytes()
    try:
        raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:  # pandas and csv would raise it half-way through
        raise TestSetError(f"not UTF-8 text: byte 0x{raw[exc.start]:02x} at offset {exc.start}",
                           file=path, row=raw[:exc.start].count(b"\n") + 1) from None
    try:
        df = pd.read_csv(path, skip_blank_lines=False, dtype=str, keep_default_na=False,
                         encoding="utf-8-sig")
    except pd.errors.EmptyDataError:
        raise TestSetError("file is empty", file=path) from None
    except pd.errors.ParserError as exc:
        text = " ".join(str(exc).split())  # one line
        line = re.search(r"\bline (\d+)", text)
        raise TestSetError(f"not a valid CSV file ({text})", file=path,
                           row=int(line.group(1)) if line else None) from None
    try:
        with open(path, newline="", encoding="utf-8-sig") as fh:  # pandas renames duplicates
            reader = csv.reader(fh)
            header = [h.strip() for h in next(reader, [])]
            for fields in reader:  # pandas would take a first column without header as index
                if len(fields) > len(header):
                    raise TestSetError(f"{len(fields)} fields, the header has {len(header)}",
                                       file=path, row=reader.line_num)
    except csv.Error as exc:  # e.g. a field longer than csv.field_size_limit()
        raise TestSetError(f"not a valid CSV file ({exc})", file=path, row=reader.line_num) from None
    seen = set()
    for h in header:
        if h in seen:
            raise TestSetError("duplicate column", file=path, row=1, column=h)
        seen.add(h)
    df.columns = [str(c).strip() for c in df.columns]
    return df


def numeric_column(df: pd.DataFrame, col: str, path: Path) -> np.ndarray:
    """Parse a column as finite floats; error names the first bad cell."""
    out = np.empty(len(df))
    for i, cell in enumerate(df[col].tolist()):
        text = cell.strip() if isinstance(cell, str) else cell
        try:
            v = float(text)
        except (TypeError, ValueError):
            raise TestSetError(f"not a number: {cell!r}", file=path, row=i + 2,
                               column=col) from None
        if not math.isfinite(v):
            raise TestSetError(f"value is {cell!r} (NaN or infinite not allowed)", file=path,
                               row=i + 2, column=col)
        out[i] = v
    return out


def require_columns(df: pd.DataFrame, cols: Sequence[str], path: Path):
    for c in cols:
        if c not in df.columns:
            raise TestSetError(f"missing column; the file has {list(df.columns)}",
                               file=path, row=1, column=c)


# --------------------------------------------------------------------------- curve files
def load_curve_file(path: str | Path, mode: str, *, display_name: str | None = None) -> dict:
    """Read and check one curve file.

    Returns a dict with ``true_strain``, ``true_stress_Pa``, ``time_s`` (or None),
    ``point_weight`` (or None), ``extra`` (DataFrame of other columns) and
    ``converted_from_engineering``.  Raises :class:`TestSetError` naming file/row/column.
    """
    path = Path(path)
    name = display_name or str(path)
    df = read_csv_checked(path)
    if len(df) == 0:
        raise TestSetError("no data rows", file=name)
    cols = set(df.columns)
    has_true = {"true_strain", "true_stress_MPa"} & cols
    has_eng = {"eng_strain", "eng_stress_MPa"} & cols
    if has_true:
        require_columns(df, ["true_strain", "true_stress_MPa"], name)
        strain_col, stress_col, eng = "true_strain", "true_stress_MPa", False
    elif has_eng:
        require_columns(df, ["eng_strain", "eng_stress_MPa"], name)
        strain_col, stress_col, eng = "eng_strain", "eng_stress_MPa", True
    else:
        raise TestSetError("missing column: need true_strain and true_stress_MPa "
                           f"(or eng_strain and eng_stress_MPa); the file has {list(df.columns)}",
                           file=name, row=1, column="true_strain")
    strain = numeric_column(df, strain_col, name)
    stress = numeric_column(df, stress_col, name)
    neg = np.flatnonzero(strain < 0) if mode not in SIGNED_MODES else np.zeros(0, int)
    if neg.size:
        i = int(neg[0])
        raise TestSetError(f"negative strain {strain[i]:g}; files store magnitudes "
                           f"(the manifest mode gives the sign)", file=name, row=i + 2,
                           column=strain_col)
    if eng:
        if mode == "shear":
            raise TestSetError("engineering columns are not accepted for mode 'shear' "
                               "(no unique conversion); give true_strain/true_stress_MPa",
                               file=name, row=1, column=strain_col)
        if mode in ("compression", "uniaxial_strain"):
            bad = np.flatnonzero(strain >= 1.0)
            if bad.size:
                i = int(bad[0])
                raise TestSetError(f"engineering compressive strain {strain[i]:g} >= 1 "
                                   f"is impossible", file=name, row=i + 2, column=strain_col)
        if mode in SIGNED_MODES:
            bad = np.flatnonzero(strain <= -1.0)
            if bad.size:
                i = int(bad[0])
                raise TestSetError(f"engineering strain {strain[i]:g} <= -1 is impossible "
                                   f"(signed, tension positive, for mode '{mode}')", file=name, row=i + 2,
                                   column=strain_col)
        eps, sig = eng_to_true(strain, stress, mode)
        msg = (f"{name}: converted eng_strain/eng_stress_MPa to true strain/stress for mode "
               f"'{mode}' assuming incompressibility (see fits.testset.eng_to_true)")
        log.info(msg)
        warnings.warn(msg, EngineeringConversionWarning, stacklevel=3)
    else:
        eps, sig = strain, stress
    limit = MAX_TRUE_STRAIN[mode]
    over = np.flatnonzero(np.abs(eps) > limit)
    if over.size:
        i = int(over[0])
        raise TestSetError(f"true strain magnitude {eps[i]:g} exceeds {limit:g}, the most "
                           f"mode '{mode}' allows", file=name, row=i + 2, column=strain_col)
    with np.errstate(over="ignore"):
        sig_pa = sig * _MPA
    big = np.flatnonzero(~np.isfinite(sig_pa))
    if big.size:  # finite in MPa, but not once converted (to true stress and) to Pa
        i = int(big[0])
        raise TestSetError(f"stress {stress[i]:g} MPa is too large (overflows in Pa)", file=name,
                           row=i + 2, column=stress_col)
    time_s = None
    if "time_s" in cols:
        time_s = numeric_column(df, "time_s", name)
        bad = np.flatnonzero(np.diff(time_s) <= 0)
        if bad.size:
            i = int(bad[0]) + 1
            raise TestSetError(f"time is not strictly increasing ({time_s[i - 1]:g} then "
                               f"{time_s[i]:g})", file=name, row=i + 2, column="time_s")
    if mode in SIGNED_MODES and time_s is None:
        hold = np.flatnonzero(np.diff(eps) == 0.0)
        if hold.size:   # the path at the nominal rate has no time for a hold
            i = int(hold[0]) + 1
            raise TestSetError(f"strain {eps[i]:g} repeats the row before: a hold in a '{mode}' curve "
                               f"needs a time_s column", file=name, row=i + 2, column=strain_col)
    point_weight = None
    if "point_weight" in cols:
        point_weight = numeric_column(df, "point_weight", name)
        bad = np.flatnonzero(point_weight < 0)
        if bad.size:
            i = int(bad[0])
            raise TestSetError(f"negative point weight {point_weight[i]:g}", file=name,
                               row=i + 2, column="point_weight")
    used = {strain_col, stress_col, "time_s", "point_weight"}
    extra = df[[c for c in df.columns if c not in used]].copy()
    for c in extra.columns:  # numeric extras as floats, others kept as text
        conv = pd.to_numeric(extra[c], errors="coerce")
        if not conv.isna().any():
            extra[c] = conv
    return dict(true_strain=eps, true_stress_Pa=sig_pa, time_s=time_s,
                point_weight=point_weight, extra=extra.reset_index(drop=True),
                converted_from_engineering=eng)


# --------------------------------------------------------------------------- manifest
def _manifest_rows(folder: Path):
    path = folder / MANIFEST_NAME
    if not folder.is_dir():
        raise TestSetError("test-set folder not found", file=folder)
    df = read_csv_checked(path)
    require_columns(df, MANIFEST_REQUIRED, path)
    if len(df) == 0:
        raise TestSetError("manifest has no rows", file=path)
    return path, df


def _positive(df, col, path, *, allow_zero=False) -> np.ndarray:
    v = numeric_column(df, col, path)
    bad = np.flatnonzero(v < 0) if allow_zero else np.flatnonzero(v <= 0)
    if bad.size:
        i = int(bad[0])
        what = "negative" if allow_zero else "non-positive"
        raise TestSetError(f"{what} value {v[i]:g}", file=path, row=i + 2, column=col)
    return v


def _check_replicates(groups, modes, thermals, rates, temps, path):
    """Members of a replicate group share the test condition: the same mode and thermal
    condition, temperatures within ``REPLICATE_TEMPERATURE_TOL_K`` and nominal rates within a
    factor ``REPLICATE_RATE_FACTOR`` of the group's first curve (its row is named)."""
    first: dict[str, int] = {}
    for i, g in enumerate(groups):
        if not g:
            continue
        if g not in first:
            first[g] = i
            continue
        j = first[g]
        where = f"replicate group {g!r} (first curve at row {j + 2})"
        if modes[i] != modes[j]:
            raise TestSetError(f"mode {modes[i]!r} differs from {modes[j]!r} of {where}",
                               file=path, row=i + 2, column="mode")
        if thermals[i] != thermals[j]:
            raise TestSetError(f"thermal {thermals[i]!r} differs from {thermals[j]!r} of {where}",
                               file=path, row=i + 2, column="thermal")
        if abs(temps[i] - temps[j]) > REPLICATE_TEMPERATURE_TOL_K:
            raise TestSetError(f"temperature {temps[i]:g} K differs by more than "
                               f"{REPLICATE_TEMPERATURE_TOL_K:g} K from {temps[j]:g} K of {where}",
                               file=path, row=i + 2, column="temperature_K")
        if max(rates[i] / rates[j], rates[j] / rates[i]) > REPLICATE_RATE_FACTOR:
            raise TestSetError(f"strain rate {rates[i]:g} 1/s differs by more than a factor "
                               f"{REPLICATE_RATE_FACTOR:.3g} from {rates[j]:g} 1/s of {where}",
                               file=path, row=i + 2, column="strain_rate_1_per_s")


def load_testset(folder: str | Path, *, name: str | None = None) -> TestSet:
    """Load a test-set folder (manifest ``tests.csv`` + curve files).

    Parameters
    ----------
    folder : path
        The folder holding ``tests.csv``.
    name : str, optional
        Name of the set; default the folder name.

    Raises
    ------
    TestSetError
        For any bad input, naming the file, the spreadsheet row (header = 1) and the column.
    """
    folder = Path(folder)
    path, df = _manifest_rows(folder)
    for col in ("test_id", "file", "mode", "thermal"):
        for i, cell in enumerate(df[col].tolist()):
            if not cell.strip():
                raise TestSetError("empty cell", file=path, row=i + 2, column=col)
    ids = [s.strip() for s in df["test_id"]]
    seen: dict[str, int] = {}
    for i, tid in enumerate(ids):
        if tid in seen:
            raise TestSetError(f"duplicate test_id {tid!r} (first at row {seen[tid]})",
                               file=path, row=i + 2, column="test_id")
        seen[tid] = i + 2
    modes = [s.strip() for s in df["mode"]]
    for i, m in enumerate(modes):
        if m not in MODES:
            raise TestSetError(f"unknown mode {m!r}; expected one of {', '.join(MODES)}",
                               file=path, row=i + 2, column="mode")
    thermals = [s.strip() for s in df["thermal"]]
    for i, t in enumerate(thermals):
        if t not in THERMAL_OPTIONS:
            raise TestSetError(f"unknown thermal {t!r}; expected one of "
                               f"{', '.join(THERMAL_OPTIONS)}", file=path, row=i + 2,
                               column="thermal")
    rates = _positive(df, "strain_rate_1_per_s", path)
    temps = _positive(df, "temperature_K", path)
    if "weight" in df.columns:
        wcol = df["weight"].map(lambda s: s.strip() or "1")
        weights = _positive(pd.DataFrame({"weight": wcol}), "weight", path, allow_zero=True)
    else:
        weights = np.ones(len(df))
    sources = [s.strip() for s in df["source"]] if "source" in df.columns else [""] * len(df)
    groups = ([s.strip() for s in df["replicate_group"]] if "replicate_group" in df.columns
              else [""] * len(df))
    _check_replicates(groups, modes, thermals, rates, temps, path)
    known = set(MANIFEST_REQUIRED) | set(MANIFEST_OPTIONAL)
    extra_cols = [c for c in df.columns if c not in known]
    curves = []
    for i in range(len(df)):
        rel = df["file"].iloc[i].strip()
        cpath = folder / rel
        if not _is_file(cpath):
            raise TestSetError(f"curve file {rel!r} not found in {folder}", file=path,
                               row=i + 2, column="file")
        data = load_curve_file(cpath, modes[i], display_name=str(cpath))
        curves.append(Curve(test_id=ids[i], mode=modes[i], strain_rate_1_per_s=float(rates[i]),
                            temperature_K=float(temps[i]), thermal=thermals[i],
                            weight=float(weights[i]), source=sources[i], file=rel,
                            meta={c: df[c].iloc[i] for c in extra_cols},
                            replicate_group=groups[i], **data))
    return TestSet(name=name or folder.name, folder=folder, curves=curves)


# --------------------------------------------------------------------------- writing
def _curve_frame(curve: Curve) -> pd.DataFrame:
    cols = {}
    if curve.time_s is not None:
        cols["time_s"] = curve.time_s
    cols["true_strain"] = curve.true_strain
    cols["true_stress_MPa"] = curve.true_stress_Pa / _MPA
    if curve.point_weight is not None:
        cols["point_weight"] = curve.point_weight
    df = pd.DataFrame(cols)
    if len(curve.extra.columns):
        if len(curve.extra) != curve.n_points:
            raise TestSetError(f"curve {curve.test_id!r}: extra columns have {len(curve.extra)} "
                               f"rows, the curve {curve.n_points}")
        for c in curve.extra.columns:
            if c in df.columns:
                raise TestSetError(f"curve {curve.test_id!r}: extra column {c!r} clashes "
                                   f"with a standard column")
            df[c] = curve.extra[c].to_numpy()
    return df


def _manifest_row(curve: Curve) -> dict:
    row = {"test_id": curve.test_id, "file": curve.file, "mode": curve.mode,
           "strain_rate_1_per_s": repr(float(curve.strain_rate_1_per_s)),
           "temperature_K": repr(float(curve.temperature_K)), "thermal": curve.thermal,
           "weight": repr(float(curve.weight)), "source": curve.source}
    if curve.replicate_group:
        row["replicate_group"] = curve.replicate_group
    row.update({k: v for k, v in curve.meta.items() if k not in row})
    return row


def _check_curve_for_saving(curve: Curve):
    if np.any(~np.isfinite(curve.true_strain)) or np.any(~np.isfinite(curve.true_stress_Pa)):
        raise TestSetError(f"curve {curve.test_id!r} holds NaN/inf values; not saved")
    if not curve.signed and np.any(curve.true_strain < 0):
        raise TestSetError(f"curve {curve.test_id!r} has negative strain magnitudes; not saved")
    if not (curve.strain_rate_1_per_s > 0 and curve.temperature_K > 0 and curve.weight >= 0):
        raise TestSetError(f"curve {curve.test_id!r}: rate and temperature must be > 0 and "
                           f"weight >= 0")


def save_testset(testset: TestSet, folder: str | Path, *, overwrite: bool = False) -> Path:
    """Write ``testset`` to ``folder`` in the format :func:`load_testset` reads.

    Curve files get ``time_s`` (if any), ``true_strain``, ``true_stress_MPa``, ``point_weight``
    (if any) and the extra columns; floats are written with full (round-trip) precision.
    Refuses to overwrite an existing ``tests.csv`` unless ``overwrite=True``.
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    mpath = folder / MANIFEST_NAME
    if mpath.exists() and not overwrite:
        raise FileExistsError(f"{mpath} exists; pass overwrite=True to replace it")
    ids = [c.test_id for c in testset.curves]
    if len(set(ids)) != len(ids):
        raise TestSetError(f"duplicate test_id in {ids}")
    files = [c.file for c in testset.curves]
    if len(set(files)) != len(files):
        raise TestSetError(f"two curves share a file name: {files}")
    rows = []
    for c in testset.curves:
        _check_curve_for_saving(c)
        (folder / c.file).parent.mkdir(parents=True, exist_ok=True)
        _curve_frame(c).to_csv(folder / c.file, index=False)
        rows.append(_manifest_row(c))
    pd.DataFrame(rows).to_csv(mpath, index=False)
    return folder


def add_curve(folder: str | Path, curve: Curve, *, replace: bool = False) -> Path:
    """Append one curve to a test-set folder, creating ``tests.csv`` if needed.

    Writes ``folder/curve.file`` and adds (or, with ``replace=True``, replaces) the manifest row
    of ``curve.test_id``.  An existing manifest is checked first with :func:`load_testset`.
    Returns the path of the curve file.
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    _check_curve_for_saving(curve)
    mpath = folder / MANIFEST_NAME
    if mpath.exists():
        load_testset(folder)  # refuse to append to a broken set
        man = pd.read_csv(mpath, dtype=str, keep_default_na=False)
        present = man["test_id"].str.strip() == curve.test_id
        if present.any():
            if not replace:
                raise TestSetError(f"test_id {curve.test_id!r} already in the manifest "
                                   f"(use replace)", file=mpath,
                                   row=int(np.flatnonzero(present)[0]) + 2, column="test_id")
            man = man[~present]
        others = set(man["file"].str.strip())
        if curve.file in others:
            raise TestSetError(f"file {curve.file!r} is used by another manifest row",
                               file=mpath, column="file")
        man = pd.concat([man, pd.DataFrame([_manifest_row(curve)]).astype(str)],
                        ignore_index=True).fillna("")
    else:
        man = pd.DataFrame([_manifest_row(curve)])
    cpath = folder / curve.file
    cpath.parent.mkdir(parents=True, exist_ok=True)
    _curve_frame(curve).to_csv(cpath, index=False)
    man.to_csv(mpath, index=False)
    return cpath
