"""Test data helpers of the diagnostics tests: laboratory-like relative noise and a generator-only
effect outside the catalogue (``novel_effects.py``).  Not the benchmark's generator
(``benchmarks/diagnosis_benchmark``): these only make small, fast unit-test sets."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

import bcpmat
from fits.testset import Curve, TestSet

NOVEL_FILE = Path(__file__).with_name("novel_effects.py")


def load_novel_effects():
    return bcpmat.load_effects_file(NOVEL_FILE)


def add_noise(ts: TestSet, white: float, corr: float = 0.0, ell: float = 0.05, seed: int = 0,
              scatter: float = 0.0) -> TestSet:
    """Relative noise: a per-curve scale (std ``scatter``), white (std ``white``) and an
    Ornstein-Uhlenbeck process along the strain (std ``corr``, correlation length ``ell``)."""
    rng = np.random.default_rng(seed + 7919)
    out = []
    for c in ts:
        s = np.asarray(c.true_strain, float)
        x = np.empty(s.size)
        x[0] = rng.normal()
        for k in range(1, s.size):
            phi = math.exp(-abs(s[k] - s[k - 1]) / ell)
            x[k] = phi * x[k - 1] + math.sqrt(1 - phi * phi) * rng.normal()
        a = scatter * rng.normal()
        y = np.abs(c.true_stress_Pa * (1 + a) * (1 + white * rng.normal(size=s.size) + corr * x))
        out.append(Curve(c.test_id, c.mode, c.strain_rate_1_per_s, c.temperature_K, c.thermal, s, y,
                         source=c.source + f"; noise {white:.3g}+{corr:.3g} ell {ell:.3g} scatter {scatter:.3g}",
                         replicate_group=c.replicate_group))
    return TestSet(ts.name, None, out)
