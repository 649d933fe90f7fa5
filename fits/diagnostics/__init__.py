"""Model-gap diagnostics: where the model fails, which physical effect is missing, add it and watch
the error fall.  See ``docs/diagnostics.md`` and ``docs/tutorial_diagnostics.md``."""
from __future__ import annotations

from fits.diagnostics.catalogue import CatalogueEntry, catalogue, get_entry
from fits.diagnostics.core import Diagnosis, check_data, default_free, diagnose
from fits.diagnostics.noise import NoiseModel
from fits.diagnostics.problem import DiagnosisError
from fits.diagnostics.verdict import VERDICTS, load_thresholds

__all__ = ["CatalogueEntry", "catalogue", "get_entry", "Diagnosis", "check_data", "default_free", "diagnose",
           "load_thresholds", "NoiseModel", "DiagnosisError", "VERDICTS"]
