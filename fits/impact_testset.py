"""Impact test sets: measured outcomes of single-particle impacts (LIPIT), one row per impact.

One CSV file (UTF-8, header row), documented in ``docs/data.md`` ("Impact test sets"):

| column | meaning |
|---|---|
| ``velocity_m_per_s`` | impact velocity v_i (> 0) [required] |
| ``e`` | coefficient of restitution v_r / v_i (eq. 22) in [0, 1]; may be empty for a bonded impact [required column] |
| ``bonded`` | ``true``/``false`` (also ``1``/``0``, ``yes``/``no``) [required] |
| ``e_std`` | measurement uncertainty of e (> 0; default: the calibration's, 0.01) |
| ``test_id`` | unique name (default ``row<N>``) |
| ``diameter_um`` | particle diameter of this impact (> 0; default: the calibration's) |
| ``temperature_K`` | initial temperature of particle and substrate (> 0; default: the calibration's) |
| ``R_D`` | deformation ratio 1 - H/W (eq. 21) after the impact, in (-1, 1) (a measured R_D of a barely deformed particle may be slightly negative) |
| ``D_c_um`` | contact diameter (>= 0) |
| ``region`` | ``I``, ``II`` or ``III`` (paper Fig. 6b); default: from the bonded flags (rebounds below the lowest bonded velocity are I, above the highest III, bonded ones II) |
| ``weight`` | >= 0, default 1 |
| ``source`` | free text |

Targets of the impact-based material calibration (``fits.impact_calibration``), all optional:

| column | meaning |
|---|---|
| ``R_D_std`` | uncertainty of ``R_D`` (post-impact deformation ratio, eq. 21) (> 0) |
| ``R_D_flight``, ``R_D_flight_std`` | deformation ratio in free flight, after the launch (in (-1, 1): negative = elongated along the flight) and its uncertainty |
| ``D_c_std_um`` | uncertainty of ``D_c_um`` (> 0) |
| ``height_um``, ``height_std_um`` | post-impact particle height H (along the impact axis) and its uncertainty (> 0) |
| ``width_um``, ``width_std_um`` | post-impact particle width W (diameter across the axis) and its uncertainty (> 0) |
| ``profile_file``, ``profile_std_um`` | a digitised post-impact profile: CSV (relative to this file) with ``r_um`` (>= 0, from the axis) and ``z_um`` (height of the particle's upper surface above its lowest point), >= 2 rows; the uncertainty of each point (> 0) |
| ``simulate`` | ``launch`` (launch + flight + impact, the paper's way) or ``sphere`` (an undeformed sphere hits); empty: the calibration's choice |

An uncertainty without its value is an error.  Extra columns are kept in ``ImpactTarget.extra``.  Every bad cell is a
:class:`fits.testset.TestSetError` naming the file, the spreadsheet row (header = 1) and the column.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from fits.testset import TestSetError, numeric_column, read_csv_checked, require_columns

__all__ = ["ImpactTarget", "ImpactTestSet", "load_impact_testset", "save_impact_testset", "load_profile", "REQUIRED",
           "TARGET_COLUMNS", "SIMULATE"]

REQUIRED = ("velocity_m_per_s", "e", "bonded")
_TRUE = {"true", "1", "yes", "y", "t"}
_FALSE = {"false", "0", "no", "n", "f"}
#: optional target columns of the impact-based material calibration: (value column, its uncertainty column)
TARGET_COLUMNS = (("R_D", "R_D_std"), ("R_D_flight", "R_D_flight_std"), ("D_c_um", "D_c_std_um"),
                  ("height_um", "height_std_um"), ("width_um", "width_std_um"), ("profile_file", "profile_std_um"))
SIMULATE = ("launch", "sphere")
_KNOWN = (set(REQUIRED) | {"test_id", "e_std", "diameter_um", "temperature_K", "region", "weight", "source", "simulate"}
          | {c for pair in TARGET_COLUMNS for c in pair})


@dataclass
class ImpactTarget:
    """One measured impact (SI units)."""

    test_id: str
    velocity: float                    #: m/s
    e: float | None                    #: coefficient of restitution (None for a bonded impact without one)
    bonded: bool
    region: str                        #: "I", "II" or "III"
    diameter: float | None = None      #: m
    temperature: float | None = None   #: K, initial
    R_D: float | None = None
    D_c: float | None = None           #: m
    weight: float = 1.0
    source: str = ""
    extra: dict = field(default_factory=dict)
    e_std: float | None = None         #: uncertainty of e
    R_D_std: float | None = None       #: uncertainty of R_D (post-impact)
    R_D_flight: float | None = None    #: R_D in free flight (after the launch)
    R_D_flight_std: float | None = None
    D_c_std: float | None = None       #: m, uncertainty of D_c
    height: float | None = None        #: m, post-impact height H
    height_std: float | None = None    #: m
    width: float | None = None         #: m, post-impact width W
    width_std: float | None = None     #: m
    profile: np.ndarray | None = None  #: (n, 2) m: r, z of the post-impact upper surface above the lowest point
    profile_file: str | None = None    #: the profile's file as written in the test set
    profile_std: float | None = None   #: m, uncertainty of each profile point
    simulate: str | None = None        #: "launch", "sphere" or None (the calibration's choice)


@dataclass
class ImpactTestSet:
    name: str
    path: Path | None
    targets: list

    def __iter__(self):
        return iter(self.targets)

    def __len__(self):
        return len(self.targets)

    def region(self, name: str) -> list:
        return [t for t in self.targets if t.region == name]


def _optional(df, col, path, *, lo=None, hi=None, lo_open=False, hi_open=False, scale=1.0):
    if col not in df.columns:
        return [None] * len(df)
    out = []
    for i, cell in enumerate(df[col].tolist()):
        text = cell.strip()
        if not text:
            out.append(None)
            continue
        try:
            v = float(text)
        except ValueError:
            raise TestSetError(f"not a number: {cell!r}", file=path, row=i + 2, column=col) from None
        bad = (not math.isfinite(v) or (lo is not None and (v <= lo if lo_open else v < lo))
               or (hi is not None and (v >= hi if hi_open else v > hi)))
        if bad:
            rng = f"{'(' if lo_open else '['}{lo if lo is not None else '-inf'}, {hi if hi is not None else 'inf'}{')' if hi_open else ']'}"
            raise TestSetError(f"value {cell!r} outside {rng}", file=path, row=i + 2, column=col)
        out.append(v * scale)
    return out


def load_impact_testset(path, *, name: str | None = None) -> ImpactTestSet:
    """Load an impact test set (see the module docstring for the format and the checks)."""
    path = Path(path)
    df = read_csv_checked(path)
    require_columns(df, REQUIRED, path)
    if len(df) == 0:
        raise TestSetError("no data rows", file=path)
    v = numeric_column(df, "velocity_m_per_s", path)
    bad = np.flatnonzero(v <= 0)
    if bad.size:
        raise TestSetError(f"velocity {v[bad[0]]:g} m/s must be > 0", file=path, row=int(bad[0]) + 2,
                           column="velocity_m_per_s")
    bonded = []
    for i, cell in enumerate(df["bonded"].tolist()):
        t = cell.strip().lower()
        if t in _TRUE:
            bonded.append(True)
        elif t in _FALSE:
            bonded.append(False)
        else:
            raise TestSetError(f"bonded must be true/false (or 1/0, yes/no), got {cell!r}", file=path,
                               row=i + 2, column="bonded")
    e = _optional(df, "e", path, lo=0.0, hi=1.0)
    e_std = _optional(df, "e_std", path, lo=0.0, lo_open=True)
    for i, (ei, bi) in enumerate(zip(e, bonded)):
        if ei is None and not bi:
            raise TestSetError("a rebound (bonded = false) needs its coefficient of restitution e", file=path,
                               row=i + 2, column="e")
    diam = _optional(df, "diameter_um", path, lo=0.0, lo_open=True, scale=1e-6)
    temp = _optional(df, "temperature_K", path, lo=0.0, lo_open=True)
    rd = _optional(df, "R_D", path, lo=-1.0, hi=1.0, lo_open=True, hi_open=True)
    dc = _optional(df, "D_c_um", path, lo=0.0, scale=1e-6)
    w = _optional(df, "weight", path, lo=0.0)
    ids = ([c.strip() for c in df["test_id"]] if "test_id" in df.columns else [""] * len(df))
    ids = [tid or f"row{i + 2}" for i, tid in enumerate(ids)]
    seen = {}
    for i, tid in enumerate(ids):
        if tid in seen:
            raise TestSetError(f"duplicate test_id {tid!r} (first at row {seen[tid]})", file=path, row=i + 2,
                               column="test_id")
        seen[tid] = i + 2
    regions = ([c.strip() for c in df["region"]] if "region" in df.columns else [""] * len(df))
    for i, r in enumerate(regions):
        if r not in ("", "I", "II", "III"):
            raise TestSetError(f"region must be I, II or III (or empty), got {r!r}", file=path, row=i + 2,
                               column="region")
        if r == "II" and not bonded[i] or r in ("I", "III") and bonded[i]:
            raise TestSetError(f"region {r} contradicts bonded = {bonded[i]} (region II is the bonding window)",
                               file=path, row=i + 2, column="region")
    vb = [vi for vi, bi in zip(v, bonded) if bi]
    lo_b, hi_b = (min(vb), max(vb)) if vb else (math.inf, math.inf)
    for i, r in enumerate(regions):
        if not r:
            if bonded[i]:
                regions[i] = "II"
            elif v[i] < lo_b:
                regions[i] = "I"
            elif v[i] > hi_b:
                regions[i] = "III"
            else:
                raise TestSetError(f"a rebound at {v[i]:g} m/s lies inside the bonded range {lo_b:g}-{hi_b:g} m/s: "
                                   "give its region (I or III) explicitly", file=path, row=i + 2, column="region")
    sources = [c.strip() for c in df["source"]] if "source" in df.columns else [""] * len(df)
    extra_cols = [c for c in df.columns if c not in _KNOWN]
    new = _calibration_targets(df, path)
    targets = [ImpactTarget(ids[i], float(v[i]), e[i], bonded[i], regions[i], diam[i], temp[i], rd[i], dc[i],
                            1.0 if w[i] is None else w[i], sources[i], {c: df[c].iloc[i] for c in extra_cols},
                            e_std[i], **{k: col[i] for k, col in new.items()})
               for i in range(len(df))]
    return ImpactTestSet(name or path.stem, path, targets)


def _calibration_targets(df, path) -> dict:
    """The optional columns of the impact-based material calibration, as ImpactTarget fields."""
    pos = dict(lo=0.0, lo_open=True)
    out = {"R_D_std": _optional(df, "R_D_std", path, **pos),
           "R_D_flight": _optional(df, "R_D_flight", path, lo=-1.0, hi=1.0, lo_open=True, hi_open=True),
           "R_D_flight_std": _optional(df, "R_D_flight_std", path, **pos),
           "D_c_std": _optional(df, "D_c_std_um", path, scale=1e-6, **pos),
           "height": _optional(df, "height_um", path, scale=1e-6, **pos),
           "height_std": _optional(df, "height_std_um", path, scale=1e-6, **pos),
           "width": _optional(df, "width_um", path, scale=1e-6, **pos),
           "width_std": _optional(df, "width_std_um", path, scale=1e-6, **pos),
           "profile_std": _optional(df, "profile_std_um", path, scale=1e-6, **pos)}
    files = [c.strip() for c in df["profile_file"]] if "profile_file" in df.columns else [""] * len(df)
    out["profile_file"] = [f or None for f in files]
    out["profile"] = [None if not f else load_profile(path.parent / f, where=(path, i + 2)) for i, f in enumerate(files)]
    for value, std in TARGET_COLUMNS:
        if std not in df.columns:
            continue
        vals = df[value].tolist() if value in df.columns else [""] * len(df)
        for i, (a, b) in enumerate(zip(vals, df[std].tolist())):
            if b.strip() and not a.strip():
                raise TestSetError(f"an uncertainty without its value (column {value!r} is empty)", file=path,
                                   row=i + 2, column=std)
    sim = [c.strip().lower() for c in df["simulate"]] if "simulate" in df.columns else [""] * len(df)
    for i, s in enumerate(sim):
        if s not in ("",) + SIMULATE:
            raise TestSetError(f"simulate must be {' or '.join(SIMULATE)} (or empty), got {df['simulate'].iloc[i]!r}",
                               file=path, row=i + 2, column="simulate")
    out["simulate"] = [s or None for s in sim]
    return out


def load_profile(path, *, where=None) -> np.ndarray:
    """A digitised post-impact profile (CSV ``r_um``, ``z_um``; see the module docstring) as an
    (n, 2) array in m, sorted by r.  ``where`` = (test-set file, row) names the referring cell in
    the error of a missing file."""
    path = Path(path)
    if where is not None and not path.is_file():
        raise TestSetError(f"profile file {str(path)!r} not found", file=where[0], row=where[1], column="profile_file")
    df = read_csv_checked(path)
    require_columns(df, ("r_um", "z_um"), path)
    if len(df) < 2:
        raise TestSetError(f"a profile needs at least 2 points, the file has {len(df)}", file=path)
    r = numeric_column(df, "r_um", path)
    z = numeric_column(df, "z_um", path)
    bad = np.flatnonzero(r < 0)
    if bad.size:
        raise TestSetError(f"r {r[bad[0]]:g} µm must be >= 0 (distance from the axis)", file=path,
                           row=int(bad[0]) + 2, column="r_um")
    order = np.argsort(r, kind="stable")
    return np.column_stack([r[order], z[order]]) * 1e-6


#: calibration-target columns written by :func:`save_impact_testset` when a target has them:
#: (column, ImpactTarget field, scale from SI to the column's unit)
_SAVED_TARGETS = (("R_D_std", "R_D_std", 1.0), ("R_D_flight", "R_D_flight", 1.0),
                  ("R_D_flight_std", "R_D_flight_std", 1.0), ("D_c_std_um", "D_c_std", 1e6),
                  ("height_um", "height", 1e6), ("height_std_um", "height_std", 1e6), ("width_um", "width", 1e6),
                  ("width_std_um", "width_std", 1e6), ("profile_std_um", "profile_std", 1e6))


def save_impact_testset(ts: ImpactTestSet, path) -> Path:
    """Write ``ts`` in the format :func:`load_impact_testset` reads (the calibration-target columns
    only when some target has them; profiles are written next to the file as
    ``<stem>_profiles/<test_id>.csv``)."""
    import csv  # noqa: PLC0415
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    cols = ["test_id", "velocity_m_per_s", "e", "e_std", "bonded", "region", "diameter_um", "temperature_K", "R_D",
            "D_c_um", "weight", "source"]
    extra = [(c, f, k) for c, f, k in _SAVED_TARGETS if any(getattr(t, f) is not None for t in ts.targets)]
    with_profiles = any(t.profile is not None for t in ts.targets)
    with_sim = any(t.simulate for t in ts.targets)
    cols += [c for c, _, _ in extra] + (["profile_file"] if with_profiles else []) + (["simulate"] if with_sim else [])
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(cols)
        for t in ts.targets:
            row = [t.test_id, repr(t.velocity), "" if t.e is None else repr(t.e),
                   "" if t.e_std is None else repr(t.e_std), str(t.bonded).lower(), t.region,
                   "" if t.diameter is None else repr(t.diameter * 1e6),
                   "" if t.temperature is None else repr(t.temperature), "" if t.R_D is None else repr(t.R_D),
                   "" if t.D_c is None else repr(t.D_c * 1e6), repr(t.weight), t.source]
            row += ["" if getattr(t, f) is None else repr(getattr(t, f) * k) for _, f, k in extra]
            if with_profiles:
                row.append("" if t.profile is None else _save_profile(t, path))
            if with_sim:
                row.append(t.simulate or "")
            w.writerow(row)
    return path


def _save_profile(t, path) -> str:
    rel = Path(f"{path.stem}_profiles") / f"{t.test_id}.csv"
    (path.parent / rel).parent.mkdir(parents=True, exist_ok=True)
    np.savetxt(path.parent / rel, np.asarray(t.profile) * 1e6, delimiter=",", header="r_um,z_um", comments="",
               fmt="%.9g")
    return rel.as_posix()
