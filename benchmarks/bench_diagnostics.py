"""Hidden-effect benchmark of the model-gap diagnostics (fits.diagnostics): a pointer.

The benchmark now lives in ``benchmarks/diagnosis_benchmark/`` (its own reference simulator, hidden
effects in forms the catalogue does not have, laboratory-like noise, perturbed baselines; see
``docs/diagnostics.md``, "The benchmark").  This script runs it with the same arguments:

    python benchmarks/bench_diagnostics.py --plan final --workers 2

The earlier benchmark (``fits/hidden.py``: generated with the catalogue's own hooks and the same
simulator, retired by issue 12) left its results in ``benchmarks/results/diagnostics`` and
``diagnostics_run1`` .. ``_run3``; they are kept as history.
"""
import runpy
import sys
from pathlib import Path

if __name__ == "__main__":
    target = Path(__file__).resolve().parent / "diagnosis_benchmark" / "run.py"
    sys.argv[0] = str(target)
    runpy.run_path(str(target), run_name="__main__")
