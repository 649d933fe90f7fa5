"""The catalogue of named physical effects that the diagnostics rank.

Each :class:`CatalogueEntry` is a *nested* extension of the model: parameters with null values that
switch it off, bounds, a typical (plausible, clearly visible) magnitude used for the secant
sensitivity of the score test, a physics docstring with references and a statement of which data
identify it.  The entry holds no description of its own: it *reads* the effect's
:class:`bcpmat.params.ParameterSpec` objects (null, fit range, typical magnitude) and its ``switch``
list.  Two sorts:

``hook``
    an effect of the ``bcpmat`` extension point (``bcpmat.effects``): every registered effect joins
    the catalogue automatically (built-in ones, the viscous network, and a user's own effects loaded
    from their file) unless it was registered with ``in_catalogue=False`` (the hidden-effect
    generator's alternative forms are).
``base``
    an effect written with base parameters of eqs. 6-11 that have a null value:
    ``thermal_softening`` (Taylor-Quinney heating acting through f_theta, null beta = 0),
    ``temperature_dependent_flow`` (eq. 9, null q = 0) and ``yield_evolution`` (eq. 7, null
    f1 = f2 = 1 so that f_eps = 1; e1, e2 are then unidentified and are held at test values for the
    score test, and freed in the refit).  A user whose model has one of them at its null is asked
    whether the data need it, like any other effect: the default baseline does not quietly free it
    (``core.default_free``).

"Not yet in the model" = every switch parameter at its null in the user's parameters (a hook
effect absent from ``params.effects`` is at its null).
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from bcpmat.errors import UnknownNameError
from bcpmat.params import BASE_PARAMETERS, MaterialParameters, ParameterSpec

__all__ = ["CatalogueEntry", "catalogue", "get_entry", "BASE_ENTRIES", "DATA_REQUIREMENTS", "missing_data"]


def _scored(spec: ParameterSpec) -> ParameterSpec:
    """The spec as the score test uses it: bounds = its fit range, typical resolved."""
    lo, hi = spec.fit_range(spec.null)
    return dataclasses.replace(spec, lower=lo, upper=hi, typical=spec.typical_value())


@dataclass(frozen=True)
class CatalogueEntry:
    """A named physical effect (see module docstring)."""

    name: str
    sort: str                                  #: "hook" or "base"
    parameters: tuple[ParameterSpec, ...]      #: the switch parameters (score-tested; bounds = fit range)
    doc: str
    identifiable_from: str
    nuisance: dict = field(default_factory=dict)   #: parameters unidentified at the null: {name: (value, lo, hi)}
    kind: str = ""
    source_file: str | None = None

    @property
    def names(self) -> list[str]:
        return [p.name for p in self.parameters]

    def free_names(self) -> list[str]:
        """Parameters freed when the effect is refitted (switch + nuisance)."""
        return self.names + list(self.nuisance)

    def bounds(self) -> dict:
        b = {p.name: (p.lower, p.upper) for p in self.parameters}
        b.update({k: (lo, hi) for k, (v, lo, hi) in self.nuisance.items()})
        return b

    def is_active(self, params: MaterialParameters) -> bool:
        vals = params.all_values() if self.sort == "base" or self.in_params(params) else {}
        return any(abs(vals.get(p.name, p.null) - p.null) > 1e-12 * max(1.0, abs(p.null)) for p in self.parameters)

    def in_params(self, params: MaterialParameters) -> bool:
        return self.sort == "base" or any(e["name"] == self.name for e in params.effects)

    def apply(self, params: MaterialParameters, **values: float) -> MaterialParameters:
        """``params`` with this effect present; unnamed switch parameters at their null, nuisance
        parameters at their test values unless given."""
        vals = {p.name: p.null for p in self.parameters}
        vals.update({k: v[0] for k, v in self.nuisance.items()})
        if self.in_params(params):
            cur = params.all_values()
            if self.sort == "base":
                vals.update({k: cur[k] for k in vals if k in cur and k not in self.nuisance})
            else:
                vals.update({k: cur[k] for k in vals if k in cur})
        vals.update(values)
        if self.sort == "base":
            return params.replace(**vals)
        if self.in_params(params):
            return params.replace(**vals)
        return params.with_effect(self.name, file=self.source_file, **vals)


def _hook_entries() -> list[CatalogueEntry]:
    from bcpmat.effects import list_effects

    out = []
    for eff in list_effects():
        if not eff.in_catalogue:
            continue
        params = tuple(_scored(ps) for ps in eff.switch_parameters)
        nuis = {ps.name: (ps.null, *ps.fit_range(ps.null)) for ps in eff.nuisance_parameters}
        out.append(CatalogueEntry(eff.name, "hook", params, eff.doc, eff.identifiable_from, nuis,
                                  eff.kind, eff.source_file))
    return out


_BASE_SPEC = {s.name: s for s in BASE_PARAMETERS}
# q (eq. 9) is an ordinary base parameter in bcpmat.params (no null there: the model itself is
# defined for any q); as the switch of the temperature dependence of flow its null is 0 and a
# typical magnitude is the paper's -0.62 (Table 2), two-sided within its calibration range.
_BASE_SPEC["q"] = dataclasses.replace(_BASE_SPEC["q"], null=0.0, typical=-0.62)


def _nuisance(name: str, test_value: float) -> tuple[float, float, float]:
    return (test_value, *_BASE_SPEC[name].fit_range(test_value))


BASE_ENTRIES = (
    CatalogueEntry(
        "thermal_softening", "base",
        (_scored(_BASE_SPEC["beta"]),),
        doc="Adiabatic heating by plastic work (eq. 11, Taylor-Quinney fraction beta) acting on the flow "
            "resistance through f_theta (eq. 9): at Hopkinson rates the temperature rises by tens of K "
            "and the flow stress falls with strain (thermal softening; Taylor & Quinney 1934; Arruda, "
            "Boyce & Jayachandran 1995; Rittel 1999; Kendall et al. 2014). Null beta = 0 (no temperature "
            "rise). Acts only in adiabatic tests and only through q (eq. 9): with q = 0 it is invisible.",
        identifiable_from="adiabatic (Hopkinson or intermediate-rate) tests to large strain together with "
                          "isothermal quasi-static tests; q needs two or more temperatures or a known value"),
    CatalogueEntry(
        "temperature_dependent_flow", "base",
        (_scored(_BASE_SPEC["q"]),),
        doc="Temperature dependence of the flow resistance (eq. 9): f_theta = 1 + q (theta - theta0)/theta0; "
            "q < 0 softens the flow resistance of glassy polymers above room temperature (Bergström 2015; "
            "Richeton et al. 2006). Null q = 0 (no temperature dependence): then Taylor-Quinney heating "
            "(thermal_softening) is invisible too.",
        identifiable_from="flow stresses at two or more temperatures, or adiabatic (Hopkinson) tests to large "
                          "strain with heating (beta > 0) together with isothermal ones"),
    CatalogueEntry(
        "yield_evolution", "base",
        (_scored(_BASE_SPEC["f1"]), _scored(_BASE_SPEC["f2"])),
        doc="Evolution of the flow resistance with plastic strain (eq. 7): f_eps = sum_i [f_i + (1 - f_i) "
            "exp(-eps_p/e_i)]/2; f_i < 1 gives post-yield softening, f_i > 1 strain hardening of the flow "
            "resistance (Bergström 2015; Boyce, Parks & Argon 1988 for the softening of glassy polymers). "
            "Null f1 = f2 = 1 (f_eps = 1). e1, e2 are unidentified at the null; the score test holds them "
            "at e1 = 0.1, e2 = 1.0 and the refit frees them.",
        identifiable_from="curves to plastic strains well beyond yield (>= 0.3) with a visible yield drop "
                          "or a post-yield slope that the network hardening (eq. 4) cannot supply",
        nuisance={"e1": _nuisance("e1", 0.1), "e2": _nuisance("e2", 1.0)}),
)


def _modes(ts):
    """The stress states of a test set: each curve's mode, and for a signed (``cyclic``) curve the
    sides it loads on ("tension", "compression": a stress beyond a tenth of its peak magnitude)."""
    out = set()
    for c in ts:
        if not c.signed:
            out.add(c.mode)
            continue
        y = np.asarray(c.true_stress_Pa, float)
        peak = float(np.max(np.abs(y))) if y.size else 0.0
        out.update(k for k, side in (("tension", y > 0.1 * peak), ("compression", y < -0.1 * peak)) if side.any())
    return out


def _temperatures(ts):
    return {round(c.temperature_K, 1) for c in ts}


def _adiabatic(ts):
    from fits.simulate import thermal_of

    return any(thermal_of(c) for c in ts)


#: what a test set must contain before an effect can be *named*, whatever its numerical
#: noncentrality: the mechanism's own evidence (design principle 1, ``DIAGNOSTICS.md``).  Without it
#: another mechanism can produce the same signature (in compression alone a pressure-dependent flow
#: resistance is a stress-dependent one: on a development trial it was named for a kinematic back
#: stress).  {effect: (predicate on the test set, what is missing)}
DATA_REQUIREMENTS = {
    "pressure_dependent_flow": (lambda ts: len(_modes(ts)) >= 2,
                                "two stress states (tension and compression at one rate, or superposed pressure)"),
    "temperature_dependent_flow": (lambda ts: len(_temperatures(ts)) >= 2 or _adiabatic(ts),
                                   "two or more temperatures, or adiabatic tests"),
    "network_temperature": (lambda ts: len(_temperatures(ts)) >= 2 or _adiabatic(ts),
                            "two or more temperatures, or adiabatic tests"),
    "thermal_softening": (_adiabatic, "adiabatic tests (Hopkinson or intermediate rates)"),
    "partial_adiabatic": (_adiabatic, "adiabatic tests"),
}


def missing_data(entry: "CatalogueEntry", testset) -> str:
    """What ``testset`` lacks to name ``entry`` (``DATA_REQUIREMENTS``), or '' when nothing is missing."""
    req = DATA_REQUIREMENTS.get(entry.name)
    if req is None or req[0](list(testset)):
        return ""
    return req[1]


def catalogue() -> list[CatalogueEntry]:
    """All catalogue entries: the base-parameter effects and every registered hook effect."""
    return list(BASE_ENTRIES) + _hook_entries()


def get_entry(name: str) -> CatalogueEntry:
    for e in catalogue():
        if e.name == name:
            return e
    raise UnknownNameError(f"unknown effect {name!r}; the catalogue has: {', '.join(e.name for e in catalogue())}")
