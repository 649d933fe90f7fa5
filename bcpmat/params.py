"""Named, unit-annotated, validated parameter sets of the two-network BCP model (paper Table 2).

A :class:`MaterialParameters` holds the base-model values (SI units) plus the values of any
additional effects (``bcpmat.effects``).  It validates on construction, saves to and loads from
JSON, and packs itself into the flat vector the compiled kernel reads.

JSON format (``MaterialParameters.to_json``)::

    {"format": "bcpmat-parameters/1", "name": "...", "notes": "...",
     "parameters": {"mu_I": {"value": 1.148e9, "unit": "Pa"}, ...},
     "effects": [{"name": "network_temperature", "parameters": {"alpha_N": 1.0}},
                 {"name": "my_effect", "file": "my_effects.py", "parameters": {...}}]}

A parameter may also be given as a bare number (SI) or with unit ``kPa``/``MPa``/``GPa``.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from bcpmat.errors import BcpError

__all__ = [
    "ParameterSpec",
    "BASE_PARAMETERS",
    "MaterialParameters",
    "ParameterError",
]

FORMAT = "bcpmat-parameters/1"


class ParameterError(BcpError, ValueError):
    """A parameter value is missing, unknown or non-physical (the message names it)."""


@dataclass(frozen=True)
class ParameterSpec:
    """One named model parameter.

    ``lower``/``upper`` are the physical validity limits (``lower_open``: strict inequality);
    ``fit_bounds`` are sensible default bounds for calibration.
    """

    name: str
    unit: str
    doc: str
    lower: float = -math.inf
    upper: float = math.inf
    lower_open: bool = False
    upper_open: bool = False
    fit_bounds: tuple[float, float] | None = None

    def check(self, value: float, where: str = "") -> None:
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


_P = ParameterSpec
#: base-model parameters, in kernel-vector order (``_kernel_template.P_*``)
BASE_PARAMETERS: tuple[ParameterSpec, ...] = (
    _P("mu_I", "Pa", "shear modulus of the elastic-viscoplastic network I (eq. 5)", 0, lower_open=True, fit_bounds=(1e7, 1e10)),
    _P("lambda_L_I", "-", "locking chain stretch of network I (eq. 5)", 1, lower_open=True, fit_bounds=(1.05, 20.0)),
    _P("kappa_I", "Pa", "bulk modulus of network I (eq. 5)", 0, lower_open=True, fit_bounds=(1e7, 1e11)),
    _P("mu_N", "Pa", "shear modulus of the hyperelastic network N (eq. 4)", 0, lower_open=True, fit_bounds=(1e4, 1e9)),
    _P("lambda_L_N", "-", "locking chain stretch of network N (eq. 4)", 1, lower_open=True, fit_bounds=(1.05, 20.0)),
    _P("kappa_N", "Pa", "bulk modulus of network N (eq. 4)", 0, lower_open=True, fit_bounds=(1e6, 1e11)),
    _P("tau_hat", "Pa", "shear flow resistance of network I (eq. 6)", 0, lower_open=True, fit_bounds=(1e5, 1e9)),
    _P("m", "-", "shear flow exponent (eq. 6)", 0, lower_open=True, fit_bounds=(1.0, 60.0)),
    _P("f1", "-", "yield evolution factor, first term: f_eps -> (f1+f2)/2 at large eps_p (eq. 7)", 0, lower_open=True, fit_bounds=(1e-6, 5.0)),
    _P("e1", "-", "yield evolution strain scale, first term (eq. 7)", 0, lower_open=True, fit_bounds=(1e-3, 10.0)),
    _P("f2", "-", "yield evolution factor, second term (eq. 7)", 0, lower_open=True, fit_bounds=(1e-6, 10.0)),
    _P("e2", "-", "yield evolution strain scale, second term (eq. 7)", 0, lower_open=True, fit_bounds=(1e-3, 50.0)),
    _P("q", "-", "temperature scaling factor of the flow resistance (eq. 9)", fit_bounds=(-5.0, 2.0)),
    _P("theta0", "K", "reference temperature of eq. 9", 0, lower_open=True),
    _P("f_theta_min", "-", "floor of the temperature factor f_theta (eq. 9) (keeps the flow resistance positive)", 0, 1, lower_open=True),
    _P("rho", "kg/m^3", "mass density (eq. 11)", 0, lower_open=True),
    _P("cp", "J/(kg K)", "specific heat (eq. 11)", 0, lower_open=True),
    _P("beta", "-", "Taylor-Quinney coefficient: fraction of plastic work turned into heat (eq. 11)", 0, 1, fit_bounds=(0.0, 1.0)),
    _P("gdot0", "1/s", "reference flow rate of eq. 6 (the paper's is 1 1/s)", 0, lower_open=True),
)
BASE_NAMES = tuple(s.name for s in BASE_PARAMETERS)
_SPEC = {s.name: s for s in BASE_PARAMETERS}
N_BASE = len(BASE_PARAMETERS)  # followed by ilmeth, IL0_I, IL0_N, DIL0_I in the kernel vector
N_DERIVED = 4  # derived kernel-vector entries between the base parameters and the effects

DEFAULTS = {"theta0": 293.0, "f_theta_min": 0.01, "gdot0": 1.0}

_UNIT_SCALE = {"Pa": 1.0, "kPa": 1e3, "MPa": 1e6, "GPa": 1e9}


def _parse_value(name: str, raw: Any, where: str) -> float:
    if isinstance(raw, Mapping):
        if "value" not in raw:
            raise ParameterError(f"{where}parameter {name!r}: object needs a 'value' field, got {dict(raw)!r}")
        val = raw["value"]
        unit = raw.get("unit")
        if unit in _UNIT_SCALE:
            scale = _UNIT_SCALE[unit]
        else:
            scale = 1.0
    else:
        val, scale = raw, 1.0
    try:
        return float(val) * scale
    except (TypeError, ValueError):
        raise ParameterError(f"{where}parameter {name!r}: value {val!r} is not a number") from None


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

        if isinstance(e, (tuple, list)):
            e = {"name": e[0], "parameters": dict(e[1]) if len(e) > 1 else {}}
        e = dict(e)
        if "file" in e and e["file"]:
            load_effects_file(e["file"])
        eff = get_effect(e["name"])
        given = dict(e.get("parameters", {}))
        vals = {}
        for ps in eff.parameters:
            v = float(given.pop(ps.name, ps.null))
            if not math.isfinite(v) or v < ps.lower or v > ps.upper:
                raise ParameterError(
                    f"{self.name}: effect {eff.name!r} parameter {ps.name!r} = {v!r} {ps.unit} is outside [{ps.lower}, {ps.upper}]"
                )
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
        base = [v[n] for n in BASE_NAMES]
        il0_i = inverse_langevin(1.0 / v["lambda_L_I"], langevin)
        il0_n = inverse_langevin(1.0 / v["lambda_L_N"], langevin)
        dil0_i = inv_langevin_derivative_scalar(il0_i)
        extra = []
        for e in self.effects:
            extra.extend(e["parameters"].values())
        return np.array(base + [float(METHODS[langevin]), il0_i, il0_n, dil0_i] + extra, dtype=np.float64)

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
        vals = {k: _parse_value(k, raw, where) for k, raw in d["parameters"].items()}
        effs = list(d.get("effects", []))
        return cls(d.get("name", "unnamed"), vals, effs, d.get("notes", ""))

    @classmethod
    def from_json(cls, path: str | Path) -> "MaterialParameters":
        path = Path(path)
        if not path.is_file():
            raise FileNotFoundError(f"parameter file {path} does not exist")
        try:
            d = json.loads(path.read_text())
        except json.JSONDecodeError as exc:
            raise ParameterError(f"{path}: not valid JSON ({exc})") from None
        # effect files are resolved relative to the parameter file
        for e in d.get("effects", []):
            if isinstance(e, dict) and e.get("file") and not Path(e["file"]).is_absolute():
                e["file"] = str((path.parent / e["file"]).resolve())
        return cls.from_dict(d, where=f"{path}: ")
