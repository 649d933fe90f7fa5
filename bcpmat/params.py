"""Named, unit-annotated, validated parameter sets of the two-network BCP model (paper Table 2).

A :class:`MaterialParameters` holds the base-model values (SI units) plus the values of any
additional effects (``bcpmat.effects``).  It validates on construction, saves to and loads from
JSON, and packs itself into the flat vector the compiled kernel reads.

JSON format (``MaterialParameters.to_json``)::

    {"format": "bcpmat-parameters/1", "name": "...", "notes": "...",
     "parameters": {"mu_I": {"value": 1.148e9, "unit": "Pa"}, ...},
     "effects": [{"name": "network_temperature", "parameters": {"alpha_N": 1.0}},
                 {"name": "my_effect", "file": "my_effects.py", "parameters": {...}}]}

A parameter may also be given as a bare number (read in the parameter's SI unit) or as
``{"value": v, "unit": u}`` with any unit of the same dimension listed in :data:`UNITS` (``kPa``,
``MPa``, ``GPa`` for a modulus, ``g/cm^3`` for a density, ...).  Units are case-sensitive; an unknown
unit, or one of another dimension (a modulus in ``K``), is a :class:`ParameterError` naming the
parameter, never silently read as SI.  Effect parameters take the same forms.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from bcpmat._kernel_layout import BASE_PARAMETER_NAMES, N_BASE, N_DERIVED, PARAMETER_NAMES
from bcpmat.errors import BcpError

__all__ = [
    "ParameterSpec",
    "BASE_PARAMETERS",
    "MaterialParameters",
    "ParameterError",
    "UNITS",
]

FORMAT = "bcpmat-parameters/1"


class ParameterError(BcpError, ValueError):
    """A parameter value is missing, unknown or non-physical (the message names it)."""


@dataclass(frozen=True)
class ParameterSpec:
    """The one description of a model parameter, base or effect (used by the loader, the kernel
    vector, the calibration and the diagnostics' effect catalogue).

    Attributes
    ----------
    name, unit, doc : the parameter's name, its SI unit (what the kernel reads) and what it is.
    lower, upper : physical validity limits (``lower_open``/``upper_open``: strict inequality).
    fit_bounds : default calibration bounds; ``None``: see :meth:`fit_range`.
    null : the value that switches an effect off (``None`` for a parameter that is no switch).
    typical : a plausible, clearly visible magnitude of an effect parameter (the diagnostics'
        secant step of the score test); ``None``: ``null`` plus 10 % of the fit range.
    """

    name: str
    unit: str
    doc: str
    lower: float = -math.inf
    upper: float = math.inf
    lower_open: bool = False
    upper_open: bool = False
    fit_bounds: tuple[float, float] | None = None
    null: float | None = None
    typical: float | None = None

    def check(self, value: float, where: str = "") -> None:
        """Raise :class:`ParameterError` unless ``value`` is finite and within the physical range."""
        v = float(value)
        tag = f"{where}parameter {self.name!r}"
        if not math.isfinite(v):
            raise ParameterError(f"{tag} must be finite, got {value!r}")
        lo_bad = v <= self.lower if self.lower_open else v < self.lower
        hi_bad = v >= self.upper if self.upper_open else v > self.upper
        if lo_bad or hi_bad:
            lo = "(" if self.lower_open else "["
            hi = ")" if self.upper_open else "]"
            raise ParameterError(
                f"{tag} = {v!r} {self.unit} is outside its physical range {lo}{self.lower}, {self.upper}{hi}: {self.doc}"
            )

    def fit_range(self, value: float) -> tuple[float, float]:
        """Default calibration bounds: ``fit_bounds``; else the physical range when both limits are
        finite (effect parameters); else [value/10, value*10] (sign-aware; [-1, 1] at zero)."""
        if self.fit_bounds is not None:
            return tuple(self.fit_bounds)
        if math.isfinite(self.lower) and math.isfinite(self.upper):
            return (self.lower, self.upper)
        if value == 0:
            return (-1.0, 1.0)
        lo, hi = sorted((value / 10.0, value * 10.0))
        return lo, hi

    @property
    def one_sided(self) -> bool:
        """The null sits on a bound of the fit range: only one side of it is feasible."""
        return self.null is not None and self.null in self.fit_range(self.null)

    def typical_value(self) -> float:
        """``typical``, else ``null`` moved by 10 % of the fit range into the feasible side."""
        if self.typical is not None:
            return self.typical
        if self.null is None:
            raise ParameterError(f"parameter {self.name!r} has no null value (it switches no effect)")
        lo, hi = self.fit_range(self.null)
        span = hi - lo
        return self.null + (0.1 * span if self.null < hi else -0.1 * span)

    def parse(self, raw: Any, where: str = "") -> float:
        """The value of a JSON entry in this parameter's SI unit: a bare number (taken as ``unit``) or
        ``{"value": v, "unit": u}`` with a unit of the same dimension (:data:`UNITS`); any other unit,
        or one of another dimension, is an error naming the parameter."""
        tag = f"{where}parameter {self.name!r}"
        if isinstance(raw, Mapping):
            if "value" not in raw:
                raise ParameterError(f"{tag}: object needs a 'value' field, got {dict(raw)!r}")
            val = raw["value"]
            unit = raw.get("unit", self.unit)
            accepted = UNITS.get(self.unit, {self.unit: 1.0})
            if not isinstance(unit, str) or unit not in accepted:
                hint = [u for u in accepted if isinstance(unit, str) and u.lower() == unit.lower()]
                raise ParameterError(
                    f"{tag}: unit {unit!r} is not a unit of {self.unit!r}; accepted: "
                    f"{', '.join(repr(u) for u in accepted)}" + (f" (did you mean {hint[0]!r}?)" if hint else ""))
            scale = accepted[unit]
        else:
            val, scale = raw, 1.0
        if isinstance(val, bool) or not isinstance(val, (int, float, str)):
            raise ParameterError(f"{tag}: value {val!r} is not a number")
        try:
            return float(val) * scale
        except (TypeError, ValueError):
            raise ParameterError(f"{tag}: value {val!r} is not a number") from None


#: accepted units per SI unit of a parameter spec, with the factor to the SI unit; a parameter
#: whose SI unit is not listed accepts exactly its own unit
UNITS = {
    "Pa": {"Pa": 1.0, "kPa": 1e3, "MPa": 1e6, "GPa": 1e9},
    "-": {"-": 1.0, "": 1.0, "1": 1.0},
    "K": {"K": 1.0},
    "kg/m^3": {"kg/m^3": 1.0, "kg/m3": 1.0, "g/cm^3": 1e3, "g/cm3": 1e3},
    "J/(kg K)": {"J/(kg K)": 1.0, "J/kg/K": 1.0, "J/(kg*K)": 1.0},
    "1/s": {"1/s": 1.0, "s^-1": 1.0},
}


_P = ParameterSpec
#: base-model parameters, in kernel-vector order (``bcpmat._kernel_layout.BASE_PARAMETER_NAMES``)
BASE_PARAMETERS: tuple[ParameterSpec, ...] = (
    _P("mu_I", "Pa", "shear modulus of the elastic-viscoplastic network I (eq. 5)", 0, lower_open=True, fit_bounds=(1e7, 1e10)),
    _P("lambda_L_I", "-", "locking chain stretch of network I (eq. 5)", 1, lower_open=True, fit_bounds=(1.05, 20.0)),
    _P("kappa_I", "Pa", "bulk modulus of network I (eq. 5)", 0, lower_open=True, fit_bounds=(1e7, 1e11)),
    _P("mu_N", "Pa", "shear modulus of the hyperelastic network N (eq. 4)", 0, lower_open=True, fit_bounds=(1e4, 1e9)),
    _P("lambda_L_N", "-", "locking chain stretch of network N (eq. 4)", 1, lower_open=True, fit_bounds=(1.05, 20.0)),
    _P("kappa_N", "Pa", "bulk modulus of network N (eq. 4)", 0, lower_open=True, fit_bounds=(1e6, 1e11)),
    _P("tau_hat", "Pa", "shear flow resistance of network I (eq. 6)", 0, lower_open=True, fit_bounds=(1e5, 1e9)),
    _P("m", "-", "shear flow exponent (eq. 6)", 0, lower_open=True, fit_bounds=(1.0, 60.0)),
    _P("f1", "-", "yield evolution factor, first term: f_eps -> (f1+f2)/2 at large eps_p (eq. 7)", 0, lower_open=True, fit_bounds=(1e-6, 5.0), null=1.0, typical=0.6),
    _P("e1", "-", "yield evolution strain scale, first term (eq. 7)", 0, lower_open=True, fit_bounds=(1e-3, 10.0)),
    _P("f2", "-", "yield evolution factor, second term (eq. 7)", 0, lower_open=True, fit_bounds=(1e-6, 10.0), null=1.0, typical=1.5),
    _P("e2", "-", "yield evolution strain scale, second term (eq. 7)", 0, lower_open=True, fit_bounds=(1e-3, 50.0)),
    _P("q", "-", "temperature scaling factor of the flow resistance (eq. 9)", fit_bounds=(-5.0, 2.0)),
    _P("theta0", "K", "reference temperature of eq. 9", 0, lower_open=True),
    _P("f_theta_min", "-", "floor of the temperature factor f_theta (eq. 9) (keeps the flow resistance positive)", 0, 1, lower_open=True),
    _P("rho", "kg/m^3", "mass density (eq. 11)", 0, lower_open=True),
    _P("cp", "J/(kg K)", "specific heat (eq. 11)", 0, lower_open=True),
    _P("beta", "-", "Taylor-Quinney coefficient: fraction of plastic work turned into heat (eq. 11)", 0, 1, fit_bounds=(0.0, 1.0), null=0.0, typical=0.9),
    _P("gdot0", "1/s", "reference flow rate of eq. 6 (the paper's is 1 1/s)", 0, lower_open=True),
)
BASE_NAMES = tuple(s.name for s in BASE_PARAMETERS)
if BASE_NAMES != BASE_PARAMETER_NAMES:  # pragma: no cover - a programming error, caught at import
    raise ImportError("bcpmat.params.BASE_PARAMETERS must describe bcpmat._kernel_layout.BASE_PARAMETER_NAMES "
                      f"in that order; got {BASE_NAMES}")
_SPEC = {s.name: s for s in BASE_PARAMETERS}

DEFAULTS = {"theta0": 293.0, "f_theta_min": 0.01, "gdot0": 1.0}


@dataclass
class MaterialParameters:
    """A validated, named parameter set of the two-network model (SI units).

    Parameters
    ----------
    name : str
        a human-readable name (e.g. ``"PS-b-PDMS, paper Table 2"``).
    values : mapping
        base parameters by name (see :data:`BASE_PARAMETERS`); ``theta0`` (293 K), ``f_theta_min``
        (0.01) and ``gdot0`` (1 1/s) default when absent.
    effects : list of (effect name, {parameter: value}) or effect dicts
        additional effects (``bcpmat.effects``) with their parameter values.
    notes : str
        free text (assumptions, provenance).
    """

    name: str
    values: dict[str, float]
    effects: list[dict] = field(default_factory=list)
    notes: str = ""

    def __post_init__(self) -> None:
        vals = dict(DEFAULTS)
        for k, v in self.values.items():
            if k not in _SPEC:
                raise ParameterError(f"unknown parameter {k!r} in {self.name!r}; known: {', '.join(BASE_NAMES)}")
            vals[k] = float(v)
        missing = [n for n in BASE_NAMES if n not in vals]
        if missing:
            raise ParameterError(f"parameter set {self.name!r} is missing {', '.join(missing)}")
        for n in BASE_NAMES:
            _SPEC[n].check(vals[n], where=f"{self.name}: ")
        self.values = {n: vals[n] for n in BASE_NAMES}
        self.effects = [self._normalise_effect(e) for e in self.effects]

    # ------------------------------------------------------------------ effects
    def _normalise_effect(self, e) -> dict:
        from bcpmat.effects import get_effect, load_effects_file

        if isinstance(e, (tuple, list)) and e and isinstance(e[0], str):
            e = {"name": e[0], "parameters": e[1] if len(e) > 1 else {}}
        if not isinstance(e, Mapping) or not isinstance(e.get("name"), str):
            raise ParameterError(f"{self.name}: an effect must be {{'name': ..., 'parameters': {{...}}}}, got {e!r}")
        e = dict(e)
        stray = sorted(set(e) - {"name", "parameters", "file"})
        if stray:   # e.g. a parameter written beside 'parameters' instead of in it: never silently its null value
            raise ParameterError(f"{self.name}: effect {e['name']!r}: unknown key(s) {', '.join(map(repr, stray))}; "
                                 "an effect holds 'name', 'parameters' (an object) and optionally 'file'")
        if e.get("file"):
            try:
                load_effects_file(e["file"])
            except (OSError, ImportError, SyntaxError) as exc:
                raise ParameterError(f"{self.name}: effect {e['name']!r}: cannot load its file {e['file']!r}: {exc}") from None
        try:
            eff = get_effect(e["name"])
        except KeyError as exc:
            raise ParameterError(f"{self.name}: {exc.args[0]}") from None
        given = e.get("parameters", {})
        if not isinstance(given, Mapping):
            raise ParameterError(f"{self.name}: effect {eff.name!r}: 'parameters' must be an object, got {given!r}")
        given = dict(given)
        vals = {}
        for ps in eff.parameters:
            where = f"{self.name}: effect {eff.name!r}: "
            v = ps.parse(given.pop(ps.name), where) if ps.name in given else float(ps.null)
            ps.check(v, where)
            vals[ps.name] = v
        if given:
            raise ParameterError(f"{self.name}: effect {eff.name!r} has no parameter(s) {', '.join(given)}")
        out = {"name": eff.name, "parameters": vals}
        if eff.source_file:
            out["file"] = str(eff.source_file)
        return out

    def with_effect(self, name: str, file: str | None = None, **values: float) -> "MaterialParameters":
        """A copy with effect ``name`` added (or its values replaced)."""
        effs = [e for e in self.effects if e["name"] != name]
        d = {"name": name, "parameters": values}
        if file:
            d["file"] = file
        effs.append(d)
        return MaterialParameters(self.name, dict(self.values), effs, self.notes)

    def replace(self, name: str | None = None, **values: float) -> "MaterialParameters":
        """A copy with some base parameters (or effect parameters ``effect.param``) changed."""
        base = dict(self.values)
        effs = [dict(e, parameters=dict(e["parameters"])) for e in self.effects]
        for k, v in values.items():
            if k in base:
                base[k] = float(v)
                continue
            hit = False
            for e in effs:
                if k in e["parameters"]:
                    e["parameters"][k] = float(v)
                    hit = True
            if not hit:
                raise ParameterError(f"unknown parameter {k!r} for {self.name!r}")
        return MaterialParameters(name or self.name, base, effs, self.notes)

    def spec(self, name: str) -> ParameterSpec:
        """The :class:`ParameterSpec` of a base parameter or of a parameter of one of the effects."""
        if name in _SPEC:
            return _SPEC[name]
        from bcpmat.effects import get_effect

        for e in self.effects:
            for ps in get_effect(e["name"]).parameters:
                if ps.name == name:
                    return ps
        raise ParameterError(f"unknown parameter {name!r} for {self.name!r}")

    def all_values(self) -> dict[str, float]:
        """Base and effect parameter values in one flat dict (effect parameter names are unique)."""
        out = dict(self.values)
        for e in self.effects:
            out.update(e["parameters"])
        return out

    # ------------------------------------------------------------------ accessors
    def __getattr__(self, item: str) -> float:
        vals = self.__dict__.get("values")
        if vals is not None and item in vals:
            return vals[item]
        raise AttributeError(item)

    def small_strain_moduli(self) -> tuple[float, float]:
        """(bulk K, shear G) small-strain moduli in Pa: K = kappa_I + kappa_N, G = mu_I + mu_N."""
        v = self.values
        return v["kappa_I"] + v["kappa_N"], v["mu_I"] + v["mu_N"]

    def youngs_modulus(self) -> float:
        """Small-strain Young's modulus E = 9 K G / (3 K + G) [Pa]."""
        K, G = self.small_strain_moduli()
        return 9.0 * K * G / (3.0 * K + G)

    # ------------------------------------------------------------------ kernel vector
    def kernel_vector(self, langevin: str = "exact") -> np.ndarray:
        """Flat float64 parameter vector in kernel order: base, method code, L^-1(1/lambda_L) of
        networks I and N, d L^-1/dx at 1/lambda_L_I (network I's warm start), effects."""
        from bcpmat.langevin import METHODS, inverse_langevin, inv_langevin_derivative_scalar

        if langevin not in METHODS:
            raise ParameterError(f"unknown inverse-Langevin method {langevin!r}; choose one of {sorted(METHODS)}")
        v = self.values
        il0_i = inverse_langevin(1.0 / v["lambda_L_I"], langevin)
        derived = {"ilmeth": float(METHODS[langevin]), "il0_I": il0_i,
                   "il0_N": inverse_langevin(1.0 / v["lambda_L_N"], langevin),
                   "dil0_I": inv_langevin_derivative_scalar(il0_i)}
        base = [v[n] if n in v else derived[n] for n in PARAMETER_NAMES]
        extra = []
        for e in self.effects:
            extra.extend(e["parameters"].values())
        return np.array(base + extra, dtype=np.float64)

    # ------------------------------------------------------------------ JSON
    def to_dict(self) -> dict:
        return {
            "format": FORMAT,
            "name": self.name,
            "notes": self.notes,
            "parameters": {n: {"value": self.values[n], "unit": _SPEC[n].unit, "doc": _SPEC[n].doc} for n in BASE_NAMES},
            "effects": [dict(e) for e in self.effects],
        }

    def to_json(self, path: str | Path) -> Path:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(self.to_dict(), indent=2) + "\n")
        return path

    @classmethod
    def from_dict(cls, d: Mapping, where: str = "") -> "MaterialParameters":
        if "parameters" not in d:
            raise ParameterError(f"{where}no 'parameters' object in parameter file")
        if not isinstance(d["parameters"], Mapping):
            raise ParameterError(f"{where}'parameters' must be an object of name: value, got {type(d['parameters']).__name__}")
        vals = {}
        for k, raw in d["parameters"].items():
            if k not in _SPEC:
                raise ParameterError(f"{where}unknown parameter {k!r}; known: {', '.join(BASE_NAMES)}")
            vals[k] = _SPEC[k].parse(raw, where)
        effs = list(d.get("effects", []))
        try:
            return cls(d.get("name", "unnamed"), vals, effs, d.get("notes", ""))
        except ParameterError as exc:   # a value out of range, an effect's parameter: name the file too
            if not where:
                raise
            raise ParameterError(f"{where}{exc}") from None

    @classmethod
    def from_json(cls, path: str | Path) -> "MaterialParameters":
        path = Path(path)
        if not path.is_file():
            raise FileNotFoundError(f"parameter file {path} does not exist")
        try:
            d = json.loads(path.read_bytes().decode("utf-8-sig"))
        except UnicodeDecodeError as exc:
            raise ParameterError(f"{path}: not UTF-8 text (byte {exc.start})") from None
        except (ValueError, RecursionError) as exc:  # JSONDecodeError, a 5000-digit integer, deep nesting
            raise ParameterError(f"{path}: not valid JSON ({exc})") from None
        if not isinstance(d, dict):
            raise ParameterError(f"{path}: a parameter file holds a JSON object, got {type(d).__name__}")
        if not isinstance(d.get("effects", []), list):
            raise ParameterError(f"{path}: 'effects' must be a list, got {type(d['effects']).__name__}")
        # effect files are resolved relative to the parameter file
        for e in d.get("effects", []):
            if isinstance(e, dict) and e.get("file") and not isinstance(e["file"], str):
                raise ParameterError(f"{path}: effect {e.get('name')!r}: 'file' must be a path (a string), "
                                     f"got {e['file']!r}")
            if isinstance(e, dict) and e.get("file") and not Path(e["file"]).is_absolute():
                e["file"] = str((path.parent / e["file"]).resolve())
        return cls.from_dict(d, where=f"{path}: ")
