"""Calibration performance (issue: fits calibration): a fit of the paper's 11 parameters
{mu_I, lambda_L_I, mu_N, lambda_L_N, q, tau_hat, m, f1, f2, e1, e2} to 6 curves of 500 points
(compression at 1e-3, 1e-1, 1e1, 1e3, 5e3 1/s at 293 K and 1e-3 1/s at 323 K; synthetic from the
Table 2 preset with 1 % noise), from a start perturbed by 10-30 %.

Prints the wall time, the number of model evaluations of the set, the set NMAD and the recovered
parameters, serially and with a 2-process pool.  Goal: under 60 s on the 2-core machine.

Measured (one core, 2-core machine; before/after runs interleaved, load average ~5 from other
jobs): with fixed increments (``N_STEPS = 400`` increments per curve, 1207 kernel calls, 5 % off near
yield) 4.4-4.6 s for 151 evaluations of the set (29.8 ms each; 3.1 s at load 0.6); with the drivers'
error control (rows at the curves' points, ~600 kernel calls per curve, within 1.3e-4 of the
converged curves) 4.9-5.0 s for 175 evaluations (28.2 ms each): 1.1x the wall time for 16 % more
evaluations (the optimiser's path changes with the model), 0.95x per evaluation.  Set NMAD 0.802 %
-> 0.795 % (1 % noise).  Another 6 interleaved pairs at load 2-4.5: best 1.5 s before, 1.6 s after;
pairs 1.5/1.6, 3.1/3.4, 3.1/3.5 s (1.07-1.13x).

Run: python benchmarks/bench_fits.py
"""
import time

import numpy as np

import bcpmat
from fits.calibrate import Calibration
from fits.synthetic import TestDesign, make_testset

FREE = ["mu_I", "lambda_L_I", "mu_N", "lambda_L_N", "q", "tau_hat", "m", "f1", "f2", "e1", "e2"]


def main():
    truth = bcpmat.presets.table2()
    design = [TestDesign("compression", r, 293.0, 1.0, 500, "auto") for r in (1e-3, 1e-1, 1e1, 1e3, 5e3)]
    design.append(TestDesign("compression", 1e-3, 323.0, 1.0, 500, "auto"))
    ts = make_testset(truth, design, noise=0.01, seed=7)
    rng = np.random.default_rng(1)
    factors = rng.uniform(0.7, 1.3, len(FREE))
    v = truth.all_values()
    start = truth.replace(**{n: v[n] * f for n, f in zip(FREE, factors)})
    start = start.replace(f1=0.01, lambda_L_I=min(start.lambda_L_I, 8.0))
    bcpmat.Material(start)  # kernel load outside the timing
    for workers in (1, 2):
        cal = Calibration(ts, start, FREE, workers=workers)
        t = time.perf_counter()
        res = cal.fit(method="least_squares")
        dt = time.perf_counter() - t
        print(f"workers={workers}: {len(FREE)} parameters, {len(ts)} curves x 500 points: {dt:.1f} s, "
              f"{res.nfev} model evaluations of the set ({res.nfev * len(ts)} curve runs), "
              f"set NMAD {res.set_nmad:.3f} %  [goal < 60 s]")
    print("recovered (value, stderr, truth):")
    for n in FREE:
        p = res.minimizer_result.params[n]
        print(f"  {n:11s} {p.value:12.5g} {p.stderr if p.stderr else float('nan'):12.3g} {v[n]:12.5g}")
    for w in res.warnings:
        print("  warning:", w)


if __name__ == "__main__":
    main()
