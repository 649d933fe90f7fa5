"""Cohesive-zone adhesion of the particle/substrate interface (paper eqs. 12-19, Table 3).

The traction-separation law acts per slave node of a contact pair (the particle surface nodes on
the substrate face), on the separations the contact kernel already computes: the normal gap
``delta_n`` (m, > 0 open) and the tangential relative displacement accumulated since the node
bonded, ``delta_s``.  Forces are traction x the node's tributary ring area, taken when the node bonds
(the bonded patch of the stiff substrate does not stretch; a fixed area also keeps the stored
energy a function of the separations alone).

Law (bilinear, one stiffness for both directions, ``t1^o = t2^o = tau_max``):

* elastic stiffness (eq. 12) ``K = tau_max / delta_c``; undamaged tractions ``t_bar = K delta``;
* ``delta_c = r delta_f`` with the damage-initiation ratio ``r = delta_c/delta_f`` (paper 0.5) and
  ``tau_max = 2 G_c / delta_f`` (9.3 J/m^2, 0.54 µm -> 34.4 MPa), so the area of the triangle is G_c;
* quadratic initiation (eq. 13) ``(<t_n>/tau_max)^2 + (t_s/tau_max)^2 = 1``, i.e. with equal
  stiffnesses the effective separation (eq. 14) ``delta_m = sqrt(<delta_n>^2 + delta_s^2)`` reaches
  ``delta_c``;
* scalar damage (eq. 15) ``D = delta_f (delta_max - delta_c) / (delta_max (delta_f - delta_c))`` from
  the largest effective separation so far, clipped to [0, 1] and never decreasing; with equal
  stiffness and strength in both directions every proportional mixed-mode path dissipates G_c;
* tractions (eqs. 16-18): ``t_s = (1 - D) K delta_s``; ``t_n = (1 - D) K delta_n`` in opening; in
  compression no cohesive normal traction and no damage from it: the hard (penalty) contact law
  carries the pressure;
* once ``D = 1`` the node is debonded for good and follows the frictional contact law.

Fracture energy G_c(T_s, delta_dot) = c1 + c2 T_s + c3 delta_dot (eq. 19), with the two rows of
Table 3 ("region I" and "region III", each with its own delta_f), clamped to >= 0 (every clamped
evaluation is counted and reported).  T_s is the node's interface temperature on the particle
side (mean of the particle elements around it), delta_dot = max(d delta_m/dt, 0) its effective
separation rate.

Which region a node uses is not said by the paper; :class:`AdhesionModel.region_rule` makes it
explicit (``temperature`` [default]: region III once T_s >= ``region_switch`` (330 K, midway
between the calibrated ranges 298-304 K and 356-381 K); ``rate``: once delta_dot >= the switch
(default 11 m/s, the geometric mean of 2.2 and 56 m/s); ``velocity``: by the impact velocity, for
the whole interface; ``I`` / ``III``: fixed).

When are G_c and the region decided?  In the paper each simulation had one constant G_c, so
``delta_c/delta_f = 0.5`` fixed the stiffness K = 2 G_c/(delta_f delta_c).  Applied per node and per
step, a G_c that rises with T_s or delta_dot while the node is stretched would raise K and with it
the stored energy without any work: the law itself would inject energy (measured: 7 nJ of a
104 nJ impact at 300 m/s when G_c is evaluated until damage starts).  So a node's G_c and region
follow its T_s and delta_dot while it is (nearly) unstressed and are *latched* once its effective
separation reaches ``latch_fraction`` (default 0.05) of delta_c (``gc_update = "latch"``,
default): the energy the law can inject is then at most latch_fraction^2 = 0.25 % of the node's
elastic energy at initiation, the separation rate is the one at which the node starts to open,
and the triangle that follows dissipates exactly the latched G_c.  ``"continuous"`` re-evaluates
them every step (for comparison; the law's own work is then reported, see below).

Energy of a node (per its area A): stored ``psi = (1 - D) K delta^2 A / 2`` (with
``delta^2 = <delta_n>^2 + delta_s^2``); fracture (damage) dissipation ``phi = K delta_c delta_max D A / 2`` (the area under
the loading path minus the elastic secant's, exact for the bilinear law; G_c A once D = 1); the cumulative traction work ``W = integral of F . d delta``.  Their
balance leaves ``W - psi - phi = -integral of (1 - D) delta^2 A / 2 dK``, the work of the *law
itself* when K = 2 G_c / (delta_f delta_c) follows a G_c that changes with T_s and delta_dot while
the node is still elastic (zero at constant G_c and after the latch): reported separately as
``cohesive_law_change``, so the fracture energy contains neither it nor any bulk-viscosity or
numerical dissipation.

Modes: ``cohesive`` (the law above), ``perfect`` (the paper's region-II treatment: bonded nodes
never damage; the report gives the energy the interface had to hold).  Bonding: ``immediate``
(the paper: a node bonds on first contact) or ``threshold``: it bonds only once its contact
pressure reaches ``bond_pressure`` and/or its temperature ``bond_temperature`` (section 5.2's
limitation: slip or stick-slip before bonding), sliding with friction and frictional heating
before.
"""
from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
from numba import njit

from bcpmat.errors import BcpError

__all__ = [
    "AdhesionError",
    "AdhesionModel",
    "Region",
    "table3",
    "CZ_STATE_NAMES",
    "N_CZ_STATE",
    "FORMAT",
    "gc_law",
    "damage_of",
]

FORMAT = "bcp-adhesion/1"


class AdhesionError(BcpError, ValueError):
    """A bad adhesion model or file; the message names the field and value."""


@dataclass(frozen=True)
class Region:
    """One row of Table 3: G_c = c1 + c2 T_s + c3 delta_dot [J/m^2] with terminal separation
    ``delta_f`` [m]; ``T_range``/``rate_range`` are the calibrated ranges (for the report)."""

    c1: float            #: J/m^2
    c2: float            #: J/(m^2 K)  (= kg/(s^2 K))
    c3: float            #: J s/m^3    (= kg/(m s))
    delta_f: float       #: m
    T_range: tuple = (float("nan"), float("nan"))      #: K
    rate_range: tuple = (float("nan"), float("nan"))   #: m/s

    def gc(self, T: float, rate: float) -> float:
        """Unclamped eq. 19 value [J/m^2]."""
        return self.c1 + self.c2 * T + self.c3 * rate


RULES = ("temperature", "rate", "velocity", "I", "III")
MODES = ("cohesive", "perfect")
BONDING = ("immediate", "threshold")
GC_UPDATE = ("latch", "continuous")
OUTSIDE_RANGE = ("extrapolate", "clamp")
#: default switch of each rule (K, m/s, m/s)
DEFAULT_SWITCH = {"temperature": 330.0, "rate": 11.0, "velocity": 500.0}


@dataclass
class AdhesionModel:
    """A cohesive-zone adhesion model (see the module docstring).

    Parameters
    ----------
    regions : {"I": Region, "III": Region}
    ratio : damage-initiation ratio delta_c / delta_f, in (0, 1) (paper 0.5)
    region_rule : "temperature" | "rate" | "velocity" | "I" | "III"
    region_switch : threshold of the rule (K, m/s or m/s); default per rule
    mode : "cohesive" | "perfect"
    bonding : "immediate" | "threshold"
    bond_pressure : Pa, threshold bonding: contact pressure a node needs to bond (0: none)
    bond_temperature : K, threshold bonding: temperature a node needs to bond (0: none)
    gc_update : "latch" | "continuous"
    latch_fraction : latch G_c and the region once delta_m >= latch_fraction * delta_c, in [0, 1]
    outside_range : "extrapolate" (default: eq. 19 as written for any T_s, delta_dot) or "clamp"
        (T_s and delta_dot limited to the region's calibrated ranges ``Region.T_range``,
        ``Region.rate_range`` before eq. 19 is evaluated; an unknown range does not clamp)
    name, notes : free text
    """

    regions: dict
    ratio: float = 0.5
    region_rule: str = "temperature"
    region_switch: float | None = None
    mode: str = "cohesive"
    bonding: str = "immediate"
    bond_pressure: float = 0.0
    bond_temperature: float = 0.0
    gc_update: str = "latch"
    latch_fraction: float = 0.05
    outside_range: str = "extrapolate"
    name: str = "adhesion"
    notes: str = ""

    def __post_init__(self):
        if set(self.regions) != {"I", "III"}:
            raise AdhesionError(f"adhesion model {self.name!r}: regions must be 'I' and 'III', got {sorted(self.regions)}")
        for key, r in self.regions.items():
            if not isinstance(r, Region):
                raise AdhesionError(f"adhesion model {self.name!r}: region {key} must be a Region")
            for f in ("c1", "c2", "c3", "delta_f"):
                v = getattr(r, f)
                if not (isinstance(v, (int, float)) and math.isfinite(v)):
                    raise AdhesionError(f"adhesion model {self.name!r}: region {key} {f} = {v!r} is not a finite number")
            for rng_name in ("T_range", "rate_range"):
                lo, hi = getattr(r, rng_name)
                if math.isfinite(lo) and math.isfinite(hi) and lo > hi:
                    raise AdhesionError(f"adhesion model {self.name!r}: region {key} {rng_name} = ({lo}, {hi}): low > high")
            if not r.delta_f > 0:
                raise AdhesionError(f"adhesion model {self.name!r}: region {key} delta_f = {r.delta_f!r} m must be > 0")
            if r.c1 < 0 and r.c2 <= 0 and r.c3 <= 0:
                raise AdhesionError(
                    f"adhesion model {self.name!r}: region {key} G_c = {r.c1:g} + {r.c2:g} T_s + {r.c3:g} rate is "
                    f"negative for every temperature and separation rate >= 0 (clamped to 0 everywhere: no adhesion)")
        if not (isinstance(self.ratio, (int, float)) and 0.0 < self.ratio < 1.0):
            raise AdhesionError(f"adhesion model {self.name!r}: delta_c/delta_f = {self.ratio!r} must be in (0, 1)")
        for attr, allowed in (("region_rule", RULES), ("mode", MODES), ("bonding", BONDING), ("gc_update", GC_UPDATE),
                              ("outside_range", OUTSIDE_RANGE)):
            if getattr(self, attr) not in allowed:
                raise AdhesionError(f"adhesion model {self.name!r}: {attr} = {getattr(self, attr)!r}; choose one of {allowed}")
        if self.region_switch is None:
            self.region_switch = DEFAULT_SWITCH.get(self.region_rule, 0.0)
        if not math.isfinite(self.region_switch):
            raise AdhesionError(f"adhesion model {self.name!r}: region_switch = {self.region_switch!r} is not finite")
        if not (isinstance(self.latch_fraction, (int, float)) and 0.0 <= self.latch_fraction <= 1.0):
            raise AdhesionError(f"adhesion model {self.name!r}: latch_fraction = {self.latch_fraction!r} must be in [0, 1]")
        for attr in ("bond_pressure", "bond_temperature"):
            v = getattr(self, attr)
            if not (math.isfinite(v) and v >= 0):
                raise AdhesionError(f"adhesion model {self.name!r}: {attr} = {v!r} must be a finite number >= 0")
        if self.bonding == "threshold" and self.bond_pressure == 0 and self.bond_temperature == 0:
            raise AdhesionError(f"adhesion model {self.name!r}: threshold bonding needs bond_pressure and/or "
                                f"bond_temperature > 0")

    # ------------------------------------------------------------------ derived
    def tau_max(self, gc: float, region: str) -> float:
        """Peak traction 2 G_c / delta_f [Pa]."""
        return 2.0 * gc / self.regions[region].delta_f

    def region_at(self, T: float, rate: float, velocity: float = 0.0) -> str:
        """The region the rule picks for a node at (T_s, delta_dot) in an impact at ``velocity``."""
        rule = self.region_rule
        if rule in ("I", "III"):
            return rule
        x = {"temperature": T, "rate": rate, "velocity": velocity}[rule]
        return "III" if x >= self.region_switch else "I"

    def gc(self, T: float, rate: float, velocity: float = 0.0) -> float:
        """Clamped eq. 19 value [J/m^2] of the region the rule picks."""
        return max(self.regions[self.region_at(T, rate, velocity)].gc(T, rate), 0.0)

    def for_velocity(self, velocity: float) -> "AdhesionModel":
        """The model a run at ``velocity`` uses: the ``velocity`` rule becomes a fixed region."""
        if self.region_rule != "velocity":
            return self
        d = asdict(self)
        d["regions"] = dict(self.regions)
        d["region_rule"] = "III" if velocity >= self.region_switch else "I"
        d["region_switch"] = None
        return AdhesionModel(**d)

    def kernel_params(self, velocity: float = 0.0) -> np.ndarray:
        """The float vector the contact kernel reads (layout ``P_*`` below)."""
        m = self.for_velocity(velocity)
        rule = {"temperature": 0.0, "rate": 1.0, "I": 2.0, "III": 3.0}[m.region_rule]
        head = [1.0 if m.mode == "perfect" else 0.0, 1.0 if m.bonding == "threshold" else 0.0,
                m.bond_pressure, m.bond_temperature, rule, float(m.region_switch), m.ratio,
                m.latch_fraction if m.gc_update == "latch" else -1.0, 1.0 if m.outside_range == "clamp" else 0.0]

        def lim(x, default):
            return default if not math.isfinite(x) else x

        for key in ("I", "III"):
            r = m.regions[key]
            head += [r.c1, r.c2, r.c3, r.delta_f, lim(r.T_range[0], -1e300), lim(r.T_range[1], 1e300),
                     lim(r.rate_range[0], -1e300), lim(r.rate_range[1], 1e300)]
        return np.array(head)

    # ------------------------------------------------------------------ JSON
    def to_dict(self) -> dict:
        def reg(r: Region):
            return {"c1": {"value": r.c1, "unit": "J/m^2"}, "c2": {"value": r.c2, "unit": "J/(m^2 K)"},
                    "c3": {"value": r.c3, "unit": "J s/m^3"}, "delta_f": {"value": r.delta_f * 1e6, "unit": "um"},
                    "T_range_K": [None if not math.isfinite(x) else x for x in r.T_range],
                    "rate_range_m_per_s": [None if not math.isfinite(x) else x for x in r.rate_range]}
        return {"format": FORMAT, "name": self.name, "notes": self.notes,
                "regions": {k: reg(v) for k, v in self.regions.items()},
                "ratio_delta_c_over_delta_f": self.ratio, "region_rule": self.region_rule,
                "region_switch": self.region_switch, "mode": self.mode, "bonding": self.bonding,
                "bond_pressure_Pa": self.bond_pressure, "bond_temperature_K": self.bond_temperature,
                "gc_update": self.gc_update, "latch_fraction": self.latch_fraction,
                "outside_range": self.outside_range}

    def to_json(self, path) -> Path:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(self.to_dict(), indent=2, allow_nan=False) + "\n")
        return path

    @classmethod
    def from_dict(cls, d, where: str = "") -> "AdhesionModel":
        if not isinstance(d, dict):
            raise AdhesionError(f"{where}an adhesion file holds a JSON object, got {type(d).__name__}")
        if d.get("format", FORMAT) != FORMAT:
            raise AdhesionError(f"{where}format {d.get('format')!r} is not {FORMAT!r}")
        regs = d.get("regions")
        if not isinstance(regs, dict) or set(regs) != {"I", "III"}:
            raise AdhesionError(f"{where}'regions' must be an object with the keys 'I' and 'III', got {regs!r}")
        regions = {k: _region_from(v, f"{where}region {k}: ") for k, v in regs.items()}
        known = {"format", "name", "notes", "regions", "ratio_delta_c_over_delta_f", "region_rule", "region_switch",
                 "mode", "bonding", "bond_pressure_Pa", "bond_temperature_K", "gc_update", "latch_fraction",
                 "outside_range"}
        unknown = set(d) - known
        if unknown:
            raise AdhesionError(f"{where}unknown field(s) {sorted(unknown)}; known: {sorted(known)}")
        kw = {"regions": regions, "name": str(d.get("name", "adhesion")), "notes": str(d.get("notes", ""))}
        for key, attr, conv in (("ratio_delta_c_over_delta_f", "ratio", _number), ("region_rule", "region_rule", str),
                                ("region_switch", "region_switch", _number), ("mode", "mode", str),
                                ("bonding", "bonding", str), ("bond_pressure_Pa", "bond_pressure", _number),
                                ("bond_temperature_K", "bond_temperature", _number), ("gc_update", "gc_update", str),
                                ("latch_fraction", "latch_fraction", _number), ("outside_range", "outside_range", str)):
            if key in d and d[key] is not None:
                try:
                    kw[attr] = conv(d[key])
                except (TypeError, ValueError):
                    raise AdhesionError(f"{where}{key} = {d[key]!r} is not a valid value") from None
        try:
            return cls(**kw)
        except AdhesionError as exc:
            raise AdhesionError(f"{where}{exc}") from None

    @classmethod
    def from_json(cls, path) -> "AdhesionModel":
        path = Path(path)
        if not path.is_file():
            raise FileNotFoundError(f"adhesion file {path} does not exist")
        try:
            d = json.loads(path.read_text())
        except (json.JSONDecodeError, UnicodeDecodeError) as exc:
            raise AdhesionError(f"{path}: not valid JSON ({exc})") from None
        return cls.from_dict(d, where=f"{path}: ")


_UNITS = {"c1": {"J/m^2": 1.0, "J/m2": 1.0, "N/m": 1.0},
          "c2": {"J/(m^2 K)": 1.0, "kg/(s^2 K)": 1.0, "J/m^2/K": 1.0},
          "c3": {"J s/m^3": 1.0, "kg/(m s)": 1.0, "Pa s": 1.0},
          "delta_f": {"m": 1.0, "um": 1e-6, "µm": 1e-6}}


def _number(v) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise ValueError(v)
    return float(v)


def _region_from(d, where) -> Region:
    if not isinstance(d, dict):
        raise AdhesionError(f"{where}must be an object with c1, c2, c3, delta_f, got {d!r}")
    vals = {}
    for key, units in _UNITS.items():
        if key not in d:
            raise AdhesionError(f"{where}missing {key!r}")
        raw = d[key]
        if isinstance(raw, dict):
            unit = raw.get("unit")
            if not isinstance(unit, str) or unit not in units:
                raise AdhesionError(f"{where}{key}: unit {unit!r} is not one of {list(units)}")
            raw, scale = raw.get("value"), units[unit]
        else:
            if key == "delta_f":
                raise AdhesionError(f"{where}delta_f needs a unit: {{'value': 0.54, 'unit': 'um'}}")
            scale = 1.0
        try:
            v = _number(raw) * scale
        except (TypeError, ValueError):
            raise AdhesionError(f"{where}{key} = {raw!r} is not a number") from None
        if not math.isfinite(v):
            raise AdhesionError(f"{where}{key} = {raw!r} is not finite")
        vals[key] = v
    for key in ("T_range_K", "rate_range_m_per_s"):
        if key in d and d[key] is not None:
            rng = d[key]
            if not (isinstance(rng, (list, tuple)) and len(rng) == 2):
                raise AdhesionError(f"{where}{key} must be [low, high], got {rng!r}")
            try:
                vals["T_range" if key == "T_range_K" else "rate_range"] = tuple(
                    float("nan") if x is None else _number(x) for x in rng)
            except (TypeError, ValueError):
                raise AdhesionError(f"{where}{key} must be two numbers (or null), got {rng!r}") from None
    return Region(**vals)


def table3() -> AdhesionModel:
    """The paper's Table 3 with delta_f = 0.54 µm (region I) and 2.86 µm (region III), delta_c/delta_f
    = 0.5, immediate bonding, G_c latched once a node opens by 5 % of delta_c, regions by interface temperature
    (switch 330 K: an assumption, the paper states no rule)."""
    return AdhesionModel(
        regions={"I": Region(-81.0, 0.292, 0.702, 0.54e-6, (298.0, 304.0), (1.9, 2.2)),
                 "III": Region(-251.7, -1.23, 13.22, 2.86e-6, (356.0, 381.0), (56.0, 66.0))},
        name="PS-b-PDMS on silicon, paper Table 3",
        notes="eq. 19 rows of Table 3; delta_f of section 5.1 (0.54 and 2.86 um); delta_c/delta_f = 0.5. "
              "Assumptions (not in the paper): the region rule (interface temperature, switch 330 K), "
              "G_c and region latched once a node opens by 5 % of delta_c, equal normal and shear stiffness "
              "and strength.")


PRESETS = {"table3": table3}


# ------------------------------------------------------------------------------ compiled law
#: per-slave cohesive state (columns of ContactPair.extra_state)
CZ_STATE_NAMES = ("bond", "damage", "delta_max", "delta_s", "delta_m_prev", "gc", "region", "latched",
                  "tn", "ts", "dn_prev", "work", "stored", "t_bond", "clamped", "rate", "area", "phi",
                  "T_latch", "rate_latch")
N_CZ_STATE = len(CZ_STATE_NAMES)
C_BOND, C_D, C_DMAX, C_DS, C_DMP, C_GC, C_REG, C_LATCH, C_TN, C_TS, C_DNP, C_WORK, C_STORED, C_TBOND, \
    C_CLAMP, C_RATE, C_AREA, C_PHI, C_TLATCH, C_RLATCH = (CZ_STATE_NAMES.index(n) for n in CZ_STATE_NAMES)
#: bond states
B_NONE, B_BONDED, B_FAILED = 0.0, 1.0, 2.0
#: kernel parameter vector (AdhesionModel.kernel_params)
P_PERFECT, P_THRESH, P_PBOND, P_TBOND, P_RULE, P_SWITCH, P_RATIO, P_LATCH, P_CLAMP = range(9)
#: P_LATCH holds latch_fraction (>= 0) or -1 for gc_update = "continuous"
P_REG0 = 9   #: per region (I, then III) N_REG values: c1, c2, c3, delta_f, T_lo, T_hi, rate_lo, rate_hi
N_REG = 8


@njit(cache=True, inline="always")
def gc_law(p, T, rate):
    """(G_c clamped to >= 0 [J/m^2], region index 0 = I / 1 = III, clamped flag, delta_f [m]) by
    eq. 19 and the region rule encoded in ``p``."""
    rule = p[P_RULE]
    if rule == 2.0:
        reg = 0
    elif rule == 3.0:
        reg = 1
    elif rule == 0.0:
        reg = 1 if T >= p[P_SWITCH] else 0
    else:
        reg = 1 if rate >= p[P_SWITCH] else 0
    o = P_REG0 + N_REG * reg
    if p[P_CLAMP] > 0.0:   # eq. 19 evaluated inside the region's calibrated ranges only
        T = min(max(T, p[o + 4]), p[o + 5])
        rate = min(max(rate, p[o + 6]), p[o + 7])
    g = p[o] + p[o + 1] * T + p[o + 2] * rate
    clamped = g < 0.0
    return (0.0 if clamped else g), reg, clamped, p[o + 3]


@njit(cache=True, inline="always")
def damage_of(dmax, dc, df):
    """Scalar damage of eq. 15 for the largest effective separation ``dmax`` (clipped to [0, 1])."""
    if dmax <= dc:
        return 0.0
    if dmax >= df:
        return 1.0
    return df * (dmax - dc) / (dmax * (df - dc))
