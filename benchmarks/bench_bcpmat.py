"""bcpmat performance figures (issue: bcpmat kernel).

Prints:
  1. kernel throughput, N = 1e5 points, one increment of the full model (adiabatic, plastic flow),
     on one core after JIT warm-up (compile cached across runs): point-updates per second;
  2. one uniaxial-stress compression curve of 1000 increments to true strain 1.0 (warm): ms;
  3. start-up time of the ``bcp`` command once the cache is warm: s.

Run: python benchmarks/bench_bcpmat.py
"""
import os
import subprocess
import sys
import time

import numpy as np

import bcpmat
from bcpmat import drivers
from bcpmat.codegen import block_module


def _best(fn, repeat=5, clock=time.perf_counter):
    best = np.inf
    for _ in range(repeat):
        t = clock()
        fn()
        best = min(best, clock() - t)
    return best


def prepared_state(mat, n, rng, diag=False):
    """(F_n, F_n+1, dt, theta, state) of ``n`` points after 20 increments of random 3-D
    straining at ~1e4 1/s (plastic flow on), and the next increment; ``diag``: diagonal F."""
    dt = 1e-7
    st = mat.init_state(n)
    th = np.full(n, 293.0)
    F = np.tile(np.eye(3), (n, 1, 1))
    L = rng.normal(size=(n, 3, 3)) * 1e4
    if diag:
        L = L * np.eye(3)
    L -= np.einsum("nii->n", L)[:, None, None] / 3 * np.eye(3)
    for _ in range(20):
        F1 = F + dt * L @ F
        u = mat.update(F, F1, dt, th, st)
        F, st, th = F1, u.state, u.theta
    return F, F + dt * L @ F, dt, th, st


def kernel_throughput(mat, n=100_000, seed=0):
    """States prepared by 20 increments of random 3-D straining at ~1e4 1/s (plastic flow on),
    then one more increment timed.  Two cases: general 3-D and axisymmetric-like (diagonal F)."""
    rng = np.random.default_rng(seed)
    out = {}
    for label, diag in (("general 3-D F", False), ("diagonal F (principal axes fixed)", True)):
        F, F1, dt, th, st = prepared_state(mat, n, rng, diag)
        sig = np.empty((n, 3, 3)); so = np.empty_like(st); to = np.empty(n); do = np.empty(n)
        status = np.zeros(n, dtype=np.int64)
        kern = lambda: mat.kernel(F, F1, dt, th, st, mat.vector, True, sig, so, to, do, status)
        kern()
        t = _best(kern)
        # the kernel is single-threaded: its CPU time is the wall time on an unshared core (on a
        # shared machine the CPU-time figure is the more stable one; run with taskset -c 0)
        t_cpu = _best(kern, clock=time.process_time)
        # share of the points the block (SIMD) kernel finished itself (the rest: point kernel)
        status[:] = 99
        done = block_module().update_blocks(F1, dt, th, st, mat.vector, True, sig, so, to, do, status)
        share = np.count_nonzero(status[:done] == 0) / n
        out[label] = (n / t, n / t_cpu, float(np.median(st[:, 9])), float(np.median(st[:, 10])), share)
    return out


def main():
    t0 = time.perf_counter()
    mat = bcpmat.Material(bcpmat.presets.table2())
    drivers.uniaxial_stress(mat, 1e3, 0.01, n_steps=2)
    print(f"kernel load (compile on first ever run, cached after): {time.perf_counter() - t0:.2f} s")
    for label, (rate, rate_cpu, eps, gdot, share) in kernel_throughput(mat).items():
        print(f"kernel throughput, N=1e5, one increment, {label}: {rate:.3e} point-updates/s "
              f"({rate_cpu:.3e} per CPU-second; median eps_p {eps:.3f}, gdot_p {gdot:.2e} 1/s; "
              f"{share:.1%} finished by the block kernel)  [goal >= 2e6]")
    for rate in (1e-3, 1e3, 1e5):
        t = _best(lambda: drivers.uniaxial_stress(mat, rate, 1.0, n_steps=1000), repeat=7)
        print(f"uniaxial compression curve, 1000 increments to strain 1.0 at {rate:g} 1/s: {t * 1e3:.2f} ms  [goal < 5 ms]")
    env = dict(os.environ)
    times = []
    for _ in range(5):
        t = time.perf_counter()
        subprocess.run([sys.executable, "-m", "bcp_cli", "--help"], check=True, capture_output=True, env=env)
        times.append(time.perf_counter() - t)
    print(f"bcp --help start-up (warm): {min(times):.3f} s  [goal < 2 s]")


if __name__ == "__main__":
    main()
