"""The compiled kernel against its committed reference (``benchmarks/kernel_regression.py``):
2000 random 3-D paths (Table 2, Kroger approximant, all four built-in hook effects; adiabatic and
isothermal), the uniaxial and mixed drivers.  A change of the kernel's results by more than 1e-9
(relative to the largest value of a quantity), or of any status code, fails here; an intended
change re-records the reference (``python benchmarks/kernel_regression.py``) in the same commit."""
import importlib.util
from pathlib import Path

import numpy as np

SCRIPT = Path(__file__).resolve().parents[2] / "benchmarks" / "kernel_regression.py"


def _script():
    spec = importlib.util.spec_from_file_location("kernel_regression", SCRIPT)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_kernel_matches_committed_reference(capsys):
    kr = _script()
    assert Path(kr.DEFAULT_REF).is_file(), "the reference is committed under benchmarks/results/"
    cases = kr.stored(kr.compute())
    with np.load(kr.DEFAULT_REF) as z:
        ref = kr.unflatten(z)
    assert set(ref) == set(cases)
    ok = kr.compare(ref, cases, 1e-9)
    report = capsys.readouterr().out
    assert ok, report
