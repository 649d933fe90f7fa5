"""The one thermal-regime rule: is a test adiabatic, isothermal, or in between?

The heat of eq. 11 stays in the specimen when the test is short compared with the time heat needs
to diffuse out of it::

    t_test = |strain| / rate   (or the measured duration),      t_d = L^2 / alpha

``ratio = t_test / t_d``: adiabatic below ``adiabatic_below`` (0.1), isothermal above
``isothermal_above`` (10), ``partial`` in between.  A run that must pick one of the two limits (a
material-point driver, a calibration) takes the nearer one: adiabatic when ``ratio < 1``
(:attr:`ThermalDecision.adiabatic`).  The ``partial_adiabatic`` effect models the transition itself.

Used by ``bcpmat.drivers`` (``thermal="auto"``), the ``bcp drive`` command and ``fits`` (test-set
curves with ``thermal = auto``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from bcpmat.errors import BcpError

__all__ = ["ThermalDecision", "ThermalError", "resolve_thermal", "THERMAL_OPTIONS",
           "DEFAULT_SPECIMEN_LENGTH_M", "DEFAULT_THERMAL_DIFFUSIVITY_M2_PER_S"]

THERMAL_OPTIONS = ("isothermal", "adiabatic", "auto")
#: a 5 mm specimen and a typical glassy-polymer diffusivity (PMMA ~1.1e-7, PC ~1.4e-7, PS ~0.9e-7
#: m^2/s): t_d = 250 s
DEFAULT_SPECIMEN_LENGTH_M = 5e-3
DEFAULT_THERMAL_DIFFUSIVITY_M2_PER_S = 1e-7


class ThermalError(BcpError, ValueError):
    """Bad input to the thermal rule (the message names the value)."""


@dataclass(frozen=True)
class ThermalDecision:
    """Result of :func:`resolve_thermal`.

    ``regime`` is 'isothermal', 'adiabatic' or 'partial' (neither limit holds); ``ratio`` is
    ``t_test / t_d`` (NaN when the regime was given rather than decided).
    """

    regime: str
    t_test_s: float
    t_diffusion_s: float
    ratio: float
    reason: str

    @property
    def adiabatic(self) -> bool:
        """The limit a run takes: the regime itself, or in the 'partial' band the nearer limit
        (adiabatic when the test is shorter than the diffusion time, ``ratio < 1``)."""
        if self.regime == "partial":
            return self.ratio < 1.0
        return self.regime == "adiabatic"


def resolve_thermal(thermal: str = "auto", *, duration_s: float | None = None,
                    strain: float | None = None, strain_rate_1_per_s: float | None = None,
                    length_m: float = DEFAULT_SPECIMEN_LENGTH_M,
                    diffusivity_m2_per_s: float = DEFAULT_THERMAL_DIFFUSIVITY_M2_PER_S,
                    adiabatic_below: float = 0.1, isothermal_above: float = 10.0) -> ThermalDecision:
    """Thermal regime of a test (see the module docstring).

    Parameters
    ----------
    thermal : 'adiabatic' or 'isothermal' (returned as given) or 'auto' (decided).
    duration_s : test duration [s]; if omitted, ``|strain| / strain_rate_1_per_s``.
    strain, strain_rate_1_per_s : final strain magnitude [-] and rate [1/s].
    length_m : heat-path length L [m] (default 5 mm).
    diffusivity_m2_per_s : thermal diffusivity alpha [m^2/s] (default 1e-7).
    adiabatic_below, isothermal_above : thresholds on ``t_test / t_d``.

    With the defaults ``t_d = 250 s``: a Hopkinson test (~1e-4 s) is adiabatic, a 1e-3 1/s test to
    strain 1 (1000 s) is 'partial' (ratio 4: a run takes isothermal) and a 1e-4 1/s test to 1 is
    isothermal.
    """
    if thermal in ("adiabatic", "isothermal"):
        nan = float("nan")
        return ThermalDecision(thermal, nan, nan, nan, "given")
    if thermal != "auto":
        raise ThermalError(f"thermal must be one of {', '.join(THERMAL_OPTIONS)}, got {thermal!r}")
    if duration_s is None:
        if strain is None or strain_rate_1_per_s is None:
            raise ThermalError("give duration_s, or strain and strain_rate_1_per_s")
        if not (strain_rate_1_per_s > 0 and math.isfinite(strain_rate_1_per_s)):
            raise ThermalError(f"strain_rate_1_per_s must be a positive finite number, got {strain_rate_1_per_s!r}")
        duration_s = abs(strain) / strain_rate_1_per_s
    if not (length_m > 0 and diffusivity_m2_per_s > 0):
        raise ThermalError(f"length_m and diffusivity_m2_per_s must be > 0, got {length_m!r}, {diffusivity_m2_per_s!r}")
    if not (duration_s >= 0 and math.isfinite(duration_s)):
        raise ThermalError(f"duration_s must be a finite number >= 0, got {duration_s!r}")
    t_d = length_m ** 2 / diffusivity_m2_per_s
    ratio = duration_s / t_d
    if ratio < adiabatic_below:
        regime = "adiabatic"
    elif ratio > isothermal_above:
        regime = "isothermal"
    else:
        regime = "partial"
    reason = (f"t_test = {duration_s:.3g} s, t_d = L^2/alpha = {t_d:.3g} s "
              f"(L = {length_m:g} m, alpha = {diffusivity_m2_per_s:g} m^2/s), "
              f"ratio {ratio:.3g}: adiabatic below {adiabatic_below:g}, "
              f"isothermal above {isothermal_above:g}")
    return ThermalDecision(regime, float(duration_s), float(t_d), float(ratio), reason)
