"""Run the model on the path of a measured curve and return the predicted stress at its points.

Each curve is simulated on its own path (rate, temperature, thermal condition, measured history):

* ``compression`` / ``tension``: uniaxial stress; at constant true strain rate up to the curve's
  largest strain, or, when the curve has ``time_s``, along the measured strain history;
* ``uniaxial_strain``: lateral stretches held at 1;
* ``shear``: simple shear at the nominal rate (``true_strain`` is the shear strain gamma).

Thermal: ``isothermal``/``adiabatic`` as given; ``auto`` by the one rule of :mod:`bcpmat.thermal`
(``Curve.resolved_thermal()``; in the 'partial' band between the two limits, the nearer limit:
isothermal when the test lasts longer than the heat-diffusion time).  The ``partial_adiabatic``
effect models the transition itself.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from bcpmat import Material, drivers
from bcpmat.drivers import DriverError
from bcpmat.errors import BcpError
from bcpmat.material import MaterialPointError

__all__ = ["CurveSimulation", "simulate_curve", "thermal_of", "SimulationError"]

#: increments of a constant-rate simulation (uniaxial) - accurate to ~0.05 % (docs/constitutive.md)
N_STEPS = 400


class SimulationError(BcpError, RuntimeError):
    """The model could not be run on a curve's path (the message names the curve)."""


@dataclass
class CurveSimulation:
    """Model prediction on a curve: ``stress_Pa`` (magnitude) at the curve's points, plus the full
    driver output ``frame`` for diagnostics."""

    test_id: str
    stress_Pa: np.ndarray
    frame: object
    adiabatic: bool


def thermal_of(curve) -> bool:
    """True for an adiabatic simulation of ``curve``: the one rule of :mod:`bcpmat.thermal`
    (``ThermalDecision.adiabatic``: in the 'partial' band the nearer limit)."""
    return curve.resolved_thermal().adiabatic


def simulate_curve(material: Material, curve, n_steps: int = N_STEPS) -> CurveSimulation:
    """Predict the stress magnitude [Pa] of ``material`` at every point of ``curve``."""
    adi = thermal_of(curve)
    thermal = "adiabatic" if adi else "isothermal"
    emax = float(np.max(curve.true_strain))
    try:
        if curve.mode in ("compression", "tension"):
            if curve.time_s is not None:
                df = drivers.strain_history(material, curve.time_s, curve.true_strain, curve.mode,
                                            curve.temperature_K, thermal)
                pred = np.interp(curve.time_s, df["time_s"], df["true_stress_MPa_mag"]) * 1e6
            else:
                df = drivers.uniaxial_stress(material, curve.strain_rate_1_per_s, emax, curve.mode, n_steps,
                                             curve.temperature_K, thermal)
                pred = np.interp(curve.true_strain, df["true_strain_mag"], df["true_stress_MPa_mag"]) * 1e6
        elif curve.mode == "uniaxial_strain":
            df = drivers.uniaxial_strain(material, curve.strain_rate_1_per_s, emax, "compression", n_steps,
                                         curve.temperature_K, thermal)
            pred = np.interp(curve.true_strain, df["true_strain_mag"], df["true_stress_MPa_mag"]) * 1e6
        elif curve.mode == "shear":
            df = drivers.simple_shear(material, curve.strain_rate_1_per_s, emax, n_steps, curve.temperature_K, thermal)
            pred = np.interp(curve.true_strain, df["F_12"], df["sigma_12_MPa"].abs()) * 1e6
        else:  # pragma: no cover - the loader rejects other modes
            raise SimulationError(f"curve {curve.test_id!r}: unknown mode {curve.mode!r}")
    except (DriverError, MaterialPointError) as exc:
        raise SimulationError(f"curve {curve.test_id!r} ({curve.mode}, {curve.strain_rate_1_per_s:g} 1/s, "
                              f"{curve.temperature_K:g} K): {exc}") from exc
    return CurveSimulation(curve.test_id, pred, df, adi)
