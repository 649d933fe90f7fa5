"""Run the model on the path of a measured curve and return the predicted stress at its points.

Each curve is simulated on its own path (rate, temperature, thermal condition, measured history):

* ``compression`` / ``tension``: uniaxial stress; at constant true strain rate up to the curve's
  largest strain, or, when the curve has ``time_s``, along the measured strain history;
* ``cyclic``: uniaxial stress along the signed (tension-positive) strain history, reversals
  included: as measured with ``time_s``, else at the nominal rate along the path
  (``Curve.path_time_s``); the prediction is signed like the data;
* ``uniaxial_strain``: lateral stretches held at 1;
* ``shear``: simple shear at the nominal rate (``true_strain`` is the shear strain gamma).

Accuracy: the drivers' error control (:data:`bcpmat.drivers.DEFAULT_RTOL` = 1e-3 of the curve's
largest stress, through yield and after it); the output rows include the curve's own points, so the
prediction at those points is the driver's row (no interpolation between rows).  Measured against a
converged reference (``benchmarks/bench_drivers.py``, docs/drivers.md): the six curves of
``benchmarks/bench_fits.py`` within 1.3e-4 of their peak stress at every point (before, with 400
fixed increments and linear interpolation between them: 0.5-5 %, worst near yield), every curve of
the drivers' 120-curve test matrix within 3.3e-4.  ``n_steps`` (``N_STEPS``, ``Calibration(n_steps=)``,
``bcp diagnose --n-steps``) only adds rows to the frame; no setting is needed for that accuracy.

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

#: output rows of a constant-rate simulation on a uniform strain grid, besides the curve's own points
#: (the frame's resolution only: the accuracy is the drivers' ``rtol``, whatever this is)
N_STEPS = 400


class SimulationError(BcpError, RuntimeError):
    """The model could not be run on a curve's path (the message names the curve)."""


@dataclass
class CurveSimulation:
    """Model prediction on a curve: ``stress_Pa`` at the curve's points (a magnitude, signed for a
    ``cyclic`` curve, as the curve's data), plus the full driver output ``frame`` for diagnostics."""

    test_id: str
    stress_Pa: np.ndarray
    frame: object
    adiabatic: bool


def thermal_of(curve) -> bool:
    """True for an adiabatic simulation of ``curve``: the one rule of :mod:`bcpmat.thermal`
    (``ThermalDecision.adiabatic``: in the 'partial' band the nearer limit)."""
    return curve.resolved_thermal().adiabatic


def simulate_curve(material: Material, curve, n_steps: int = N_STEPS,
                   rtol: float | None = drivers.DEFAULT_RTOL) -> CurveSimulation:
    """Predict the stress magnitude [Pa] (signed for a ``cyclic`` curve) of ``material`` at every
    point of ``curve``.

    ``n_steps``: rows of the uniform grid of the frame (constant-rate curves; the curve's points are
    rows too); ``rtol``: the drivers' accuracy (None: fixed increments, one per row, first order).
    """
    adi = thermal_of(curve)
    thermal = "adiabatic" if adi else "isothermal"
    emax = float(np.max(curve.true_strain))
    at = np.clip(curve.true_strain, 0.0, emax)
    try:
        if curve.signed:
            t = curve.path_time_s()
            df = drivers.strain_history(material, t, curve.true_strain, drivers.CYCLIC, curve.temperature_K,
                                        thermal, rtol=rtol)
            pred = np.interp(t, df["time_s"], df["true_stress_MPa"]) * 1e6
        elif curve.mode in ("compression", "tension"):
            if curve.time_s is not None:
                df = drivers.strain_history(material, curve.time_s, curve.true_strain, curve.mode,
                                            curve.temperature_K, thermal, rtol=rtol)
                pred = np.interp(curve.time_s, df["time_s"], df["true_stress_MPa_mag"]) * 1e6
            else:
                df = drivers.uniaxial_stress(material, curve.strain_rate_1_per_s, emax, curve.mode, n_steps,
                                             curve.temperature_K, thermal, at=at, rtol=rtol)
                pred = np.interp(curve.true_strain, df["true_strain_mag"], df["true_stress_MPa_mag"]) * 1e6
        elif curve.mode == "uniaxial_strain":
            df = drivers.uniaxial_strain(material, curve.strain_rate_1_per_s, emax, "compression", n_steps,
                                         curve.temperature_K, thermal, at=at, rtol=rtol)
            pred = np.interp(curve.true_strain, df["true_strain_mag"], df["true_stress_MPa_mag"]) * 1e6
        elif curve.mode == "shear":
            df = drivers.simple_shear(material, curve.strain_rate_1_per_s, emax, n_steps, curve.temperature_K, thermal,
                                      at=at, rtol=rtol)
            pred = np.interp(curve.true_strain, df["F_12"], df["sigma_12_MPa"].abs()) * 1e6
        else:  # pragma: no cover - the loader rejects other modes
            raise SimulationError(f"curve {curve.test_id!r}: unknown mode {curve.mode!r}")
    except (DriverError, MaterialPointError) as exc:
        raise SimulationError(f"curve {curve.test_id!r} ({curve.mode}, {curve.strain_rate_1_per_s:g} 1/s, "
                              f"{curve.temperature_K:g} K): {exc}") from exc
    return CurveSimulation(curve.test_id, pred, df, adi)
