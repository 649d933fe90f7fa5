"""Split-Hopkinson (Kolsky) pressure-bar reduction from raw strain-gauge voltages.

Method, equations and the choices made for the LANL PMMA mini-Kolsky record are in
``docs/shpb.md``.  In short:

1. read the oscilloscope CSVs (column 4 time [s], column 5 signal [V]) and the input sheet;
2. volts to bar strain, ``eps = polarity * V * (2 / GF) / (gain * V_exc)`` (half bridge), so that
   with ``polarity = +1`` a compressive wave gives a negative strain (tension positive);
3. per-bar channel averaging, baseline = mean of a pre-trigger window;
4. detect the incident pulse, shift the three waves to the specimen faces by gauge distance / c0
   (optionally with a Pochhammer-Chree phase correction, and optionally refining the reflected
   wave by its onset);
5. 1-, 2- or 3-wave analysis -> engineering strain rate, strain and stress (compressive
   magnitudes), then true values (incompressible specimen);
6. stress-equilibrium ratio ``R = 2|F1 - F2| / |F1 + F2|`` and a per-point weight mask.

Modules
-------
``errors``       :class:`ShpbError`
``records``      steps 1-3: input sheet (:class:`BarProperties`, :class:`SpecimenGeometry`,
                 :class:`ShpbSetup`), scope CSVs, :func:`volts_to_strain`, :func:`load_record`
                 -> :class:`ShpbRecord`
``pulses``       pulse detection (:func:`pulse_times`, :func:`pulse_onset`)
``dispersion``   Pochhammer-Chree phase speed and :func:`propagate`
``equilibrium``  step 6: :func:`equilibrium_ratio`, :func:`equilibrium_weights`
``reduction``    steps 4-5: :func:`reduce_record` -> :class:`ShpbResult`,
                 :func:`append_to_testset`
``plotting``     :func:`plot_reduction`

Sign conventions
----------------
Bar strains ``eps_i``, ``eps_r``, ``eps_t`` are **tension positive** (the incident wave of a
compression test is negative).  Specimen quantities returned by :func:`reduce_record` are
**compressive magnitudes** (positive in compression), as stored in test-set files.  With the
incident bar on the left and x pointing towards the transmitted bar, the particle velocities of
the bar faces are ``v1 = -c_i (eps_i - eps_r)`` and ``v2 = -c_t eps_t``, the face forces
(compression positive) are ``F1 = -E_i A_i (eps_i + eps_r)`` and ``F2 = -E_t A_t eps_t``.
"""
from __future__ import annotations

from .dispersion import pochhammer_chree_velocity, propagate, rayleigh_wave_speed
from .equilibrium import equilibrium_ratio, equilibrium_weights
from .errors import ShpbError
from .plotting import plot_reduction
from .pulses import PulseTimes, pulse_onset, pulse_times
from .records import (BarProperties, ShpbRecord, ShpbSetup, SpecimenGeometry, load_record,
                      read_input_sheet, read_scope_csv, volts_to_strain)
from .reduction import ShpbResult, append_to_testset, reduce_record

__all__ = [
    "ShpbError",
    "BarProperties",
    "SpecimenGeometry",
    "ShpbSetup",
    "ShpbRecord",
    "ShpbResult",
    "read_scope_csv",
    "read_input_sheet",
    "volts_to_strain",
    "load_record",
    "PulseTimes",
    "pulse_times",
    "pulse_onset",
    "pochhammer_chree_velocity",
    "rayleigh_wave_speed",
    "propagate",
    "equilibrium_ratio",
    "equilibrium_weights",
    "reduce_record",
    "append_to_testset",
    "plot_reduction",
]
