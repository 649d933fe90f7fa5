"""The extension point: additional physical effects that plug into the compiled kernel.

An :class:`Effect` is a named, nested extension of the two-network model.  Each of its parameters
has a *null* value at which the effect is switched off, physical bounds and a unit.  Its ``hook`` is
a numba-compiled function with the fixed signature::

    @numba.njit
    def hook(p, theta, eps_p, pressure, gdot, d_eff, theta_init):
        # p: float64 array of this effect's parameter values, in declaration order
        # theta [K], eps_p [-] (eq. 8), pressure [Pa] (-tr(sigma)/3, compression positive),
        # gdot [1/s] flow rate of eq. 6, d_eff [1/s] equivalent total deformation rate,
        # theta_init [K] temperature at the start of the test
        return value

``kind`` says where the value goes:

``flow_factor``
    multiplies the flow resistance ``tau_hat f_eps f_theta`` of eq. 6 (evaluated inside the implicit
    flow solve, so it may depend on ``gdot``, ``theta`` and ``eps_p`` of the end of the step).
``flow_offset``
    a stress D [Pa] subtracted from the driving stress of eq. 6, ``gdot = gdot0 ((tau - D) /
    (tau_hat f_eps f_theta))^m`` (no flow while ``tau <= D``): a yield threshold shifted by the state,
    such as the Bowden-Jukes pressure term ``D = alpha p``.  Evaluated once per step with the
    start-of-step ``theta``, ``eps_p`` and ``gdot`` and the step's (end) pressure; offsets add.
``modulus_I`` / ``modulus_N``
    multiplies ``mu_I`` (eq. 5) / ``mu_N`` (eq. 4); evaluated with the start-of-step values.
``heat``
    an extra temperature rate [K/s] added to eq. 11 in adiabatic runs (linearly implicit in theta,
    so a relaxation term ``-(theta - theta_init)/t_d`` is stable for any time step).
``viscous_stress``
    a viscosity eta [Pa s] of a third, purely viscous network in parallel:
    ``sigma_V = 2 eta dev(D)`` with D the rate of deformation of the increment (start-of-step
    arguments; ``d_eff`` is the increment's equivalent rate).  Its dissipation ``sigma_V : D dt``
    is added to the dissipation and, in adiabatic runs, heats with the same beta (eq. 11).

A user adds an effect in their own file, without touching the library::

    # my_effects.py
    import numba
    from bcpmat.effects import Effect, EffectParameter, register_effect

    @numba.njit(cache=True)
    def _pressure_hook(p, theta, eps_p, pressure, gdot, d_eff, theta_init):
        return max(1.0 + p[0] * pressure / 1e6, 1e-3)

    register_effect(Effect(
        name="my_pressure", kind="flow_factor", hook=_pressure_hook,
        parameters=(EffectParameter("a_p", null=0.0, lower=0.0, upper=0.1, unit="1/MPa",
                                    doc="pressure sensitivity of the flow resistance"),),
        doc="...", identifiable_from="tension and compression at one rate"))

and uses it with ``bcpmat.load_effects_file("my_effects.py")`` and
``params.with_effect("my_pressure", a_p=0.02)`` (or an ``effects`` entry with ``"file"`` in the
parameter JSON).  ``bcpmat.codegen`` then generates, compiles and caches a kernel that calls the
hook inline.  See ``docs/extending.md``.
"""
from __future__ import annotations

import hashlib
import importlib.util
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path

from bcpmat.errors import InputError, UnknownNameError
from bcpmat.params import ParameterSpec

__all__ = [
    "Effect",
    "EffectParameter",
    "KINDS",
    "register_effect",
    "get_effect",
    "list_effects",
    "load_effects_file",
    "import_file",
]

KINDS = ("flow_factor", "flow_offset", "modulus_I", "modulus_N", "heat", "viscous_stress")


def EffectParameter(name: str, null: float, lower: float, upper: float, unit: str, doc: str,
                    typical: float | None = None) -> ParameterSpec:
    """A parameter of an effect, as the one :class:`bcpmat.params.ParameterSpec`: ``null`` switches
    the effect off, ``[lower, upper]`` are its physical (and default calibration) bounds, ``typical``
    a plausible, clearly visible magnitude (the diagnostics' score-test step; default: null plus
    10 % of the range), ``unit`` the unit the hook reads the value in."""
    return ParameterSpec(name=name, unit=unit, doc=doc, lower=float(lower), upper=float(upper),
                         null=float(null), typical=None if typical is None else float(typical))


@dataclass(frozen=True)
class Effect:
    """A named physical effect that extends the model (see module docstring for the hook protocol).

    Attributes
    ----------
    name : unique name, e.g. ``"network_temperature"``.
    kind : one of :data:`KINDS`.
    hook : numba ``njit`` dispatcher with the hook signature.
    parameters : the effect's parameters (null values switch it off).
    doc : physics documentation with references.
    identifiable_from : which tests make its parameters identifiable.
    needs_rate : whether the hook reads ``d_eff`` (the kernel then computes it).
    in_catalogue : whether the diagnostics' effect catalogue ranks it (False for effects that only
        generate benchmark data).
    switch : names of the parameters whose nulls switch the effect off (default: all); the others
        are unidentified while it is off and are held at their ``null`` (the diagnostics free them
        in a refit).
    """

    name: str
    kind: str
    hook: object
    parameters: tuple[EffectParameter, ...]
    doc: str = ""
    identifiable_from: str = ""
    needs_rate: bool = False
    switch: tuple[str, ...] = ()
    in_catalogue: bool = True
    source_file: str | None = field(default=None, compare=False)

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise InputError(f"effect {self.name!r}: kind {self.kind!r} is not one of {KINDS}")
        if not hasattr(self.hook, "py_func"):
            raise InputError(f"effect {self.name!r}: hook must be a numba.njit function, got {self.hook!r}")
        for p in self.parameters:
            if p.null is None or not math.isfinite(p.null) or not (p.lower <= p.null <= p.upper):
                raise InputError(f"effect {self.name!r}: parameter {p.name!r} null {p.null} outside [{p.lower}, {p.upper}]")
            if p.typical is not None and not (p.lower <= p.typical <= p.upper):
                raise InputError(f"effect {self.name!r}: parameter {p.name!r} typical {p.typical} outside [{p.lower}, {p.upper}]")
        names = [p.name for p in self.parameters]
        unknown = [n for n in self.switch if n not in names]
        if unknown:
            raise InputError(f"effect {self.name!r}: switch names unknown parameters {unknown}")
        if not self.switch:
            object.__setattr__(self, "switch", tuple(names))

    @property
    def switch_parameters(self) -> tuple[ParameterSpec, ...]:
        """The parameters whose nulls switch the effect off."""
        return tuple(p for p in self.parameters if p.name in self.switch)

    @property
    def nuisance_parameters(self) -> tuple[ParameterSpec, ...]:
        """The other parameters (unidentified while the effect is off; held at their null)."""
        return tuple(p for p in self.parameters if p.name not in self.switch)

    def nulls(self) -> dict[str, float]:
        return {p.name: p.null for p in self.parameters}

    def hook_import(self) -> tuple[str, str, str | None]:
        """(module name, function name, file path or None) for code generation."""
        fn = self.hook.py_func
        mod = sys.modules.get(fn.__module__)
        path = getattr(mod, "__file__", None)
        return fn.__module__, fn.__name__, path


_REGISTRY: dict[str, Effect] = {}


def register_effect(effect: Effect, replace: bool = True) -> Effect:
    """Add an effect to the registry (a user's own file calls this at import)."""
    if effect.name in _REGISTRY and not replace:
        raise InputError(f"effect {effect.name!r} is already registered")
    mod = sys.modules.get(effect.hook.py_func.__module__)
    src = getattr(mod, "__file__", None)
    if src and not str(effect.hook.py_func.__module__).startswith("bcpmat."):
        object.__setattr__(effect, "source_file", str(Path(src).resolve()))
    _REGISTRY[effect.name] = effect
    return effect


def get_effect(name: str) -> Effect:
    _ensure_builtins()
    if name not in _REGISTRY:
        raise UnknownNameError(f"unknown effect {name!r}; registered: {', '.join(sorted(_REGISTRY))}")
    return _REGISTRY[name]


def list_effects() -> list[Effect]:
    _ensure_builtins()
    return [_REGISTRY[k] for k in sorted(_REGISTRY)]


def _ensure_builtins() -> None:
    import bcpmat.effects_builtin  # noqa: F401  (registers on import)
    import bcpmat.effects_viscous  # noqa: F401


def import_file(path: str | Path):
    """Import a Python file by path under a stable module name (re-used if already imported)."""
    path = Path(path).resolve()
    if not path.is_file():
        raise FileNotFoundError(f"effects file {path} does not exist")
    digest = hashlib.sha1(str(path).encode()).hexdigest()[:10]
    modname = f"bcpmat_user_{path.stem}_{digest}"
    if modname in sys.modules:
        return sys.modules[modname]
    spec = importlib.util.spec_from_file_location(modname, path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[modname] = mod
    try:
        spec.loader.exec_module(mod)
    except Exception:
        del sys.modules[modname]
        raise
    return mod


def load_effects_file(path: str | Path) -> list[Effect]:
    """Import a user's effects file (which calls :func:`register_effect`); returns its effects."""
    mod = import_file(path)
    return [e for e in _REGISTRY.values() if e.hook.py_func.__module__ == mod.__name__]
