"""Where the time of one bcpmat point update goes (a cost model for kernel performance work).

Prints, on the state of ``bench_bcpmat.py`` (N = 1e5 points after 20 increments of random 3-D
straining at ~1e4 1/s, full Table 2 model, adiabatic):

1. the whole update per point (the compiled ``update_points``: the block (SIMD) kernel, then the
   point kernel for whatever it leaves), ns; the share of points the block kernel finishes; and
   the point kernel alone on every point (as for materials with effects), ns;
2. the point kernel's local Newton iterations per point (stage A: scalar Newton along the trial direction,
   stage B: 4x4 Newton on (e, x)); every iteration but stage B's first evaluates network I's
   stress once (3 exp, a warm-started inverse Langevin, f_eps, x^(m-1));
3. the cost of the building blocks on the same inputs, one at a time in a loop over the points
   (throughput, ns per call): the trial eigen-decomposition ``sym_eig3`` of b_e, the eigenvalues
   ``sym_eigvals3`` of Fp Fp^T (for eps_p), network N's exact inverse Langevin, one evaluation of
   network I's deviatoric stress with its warm start, and libm's exp, log and pow against
   ``bcpmat.vmath``'s vexp, vlog and vpow in the same (then vectorised) loops.

Run (one core): taskset -c 0 python benchmarks/bench_kernel_parts.py
"""
import math
import sys
import time
from pathlib import Path

import numba as nb
import numpy as np

import bcpmat
from bcpmat.codegen import block_module
from bcpmat.langevin import inv_langevin_scalar
from bcpmat.tensor3 import load3, mul3_nt, sym_eig3, sym_eigvals3
from bcpmat.vmath import vexp, vlog, vpow

sys.path.insert(0, str(Path(__file__).parent))
from bench_bcpmat import prepared_state  # noqa: E402  (the same benchmark state)


def _best(fn, n, repeat=7):
    fn()
    best = np.inf
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return best / n * 1e9


def main():
    mat = bcpmat.Material(bcpmat.presets.table2())
    mod = mat.compiled
    F, F1, dt, th, st = prepared_state(mat, 100_000, np.random.default_rng(0))
    n = F.shape[0]
    p = mat.vector
    sig = np.empty((n, 3, 3)); so = np.empty_like(st); to = np.empty(n); do = np.empty(n)
    status = np.zeros(n, dtype=np.int64)
    total = _best(lambda: mat.kernel(F, F1, dt, th, st, p, True, sig, so, to, do, status), n)
    print(f"whole update: {total:.0f} ns per point ({1e9 / total:.3e} point-updates/s)")
    status[:] = 99
    done = block_module().update_blocks(F1, dt, th, st, p, True, sig, so, to, do, status)
    print(f"points finished by the block kernel: {np.count_nonzero(status[:done] == 0) / n:.2%} "
          f"(the rest by the point kernel)")

    point_update = mod.point_update

    @nb.njit
    def point_loop(F, F1, dt, th, st, p, so, sig, to, do, status):
        for i in range(F.shape[0]):
            to[i], do[i], status[i], _ = point_update(F, F1, i, dt, th[i], st, so, p, True, sig)

    t_point = _best(lambda: point_loop(F, F1, dt, th, st, p, so, sig, to, do, status), n)
    print(f"point kernel alone: {t_point:.0f} ns per point ({1e9 / t_point:.3e} point-updates/s)")

    @nb.njit
    def iterations(F, F1, dt, th, st, p, so, sig, out):
        for i in range(F.shape[0]):
            out[i] = point_update(F, F1, i, dt, th[i], st, so, p, True, sig)[3]

    its = np.zeros(n, dtype=np.int64)
    iterations(F, F1, dt, th, st, p, so, sig, its)
    a, b = its % 1000, its // 1000
    print(f"local iterations per point: stage A mean {a.mean():.2f}, stage B mean {b.mean():.2f} "
          f"-> {a.mean() + np.maximum(b - 1, 0).mean():.2f} stress evaluations after the trial")

    dev_stress = mod._dev_stress_I
    A = p[mod.P_MU_I] / p[mod.P_IL0_I]
    lam_L = p[mod.P_LL_I]

    @nb.njit
    def t_load(F1):
        acc = 0.0
        for i in range(F1.shape[0]):
            f = load3(F1, i); b = mul3_nt(f, f); acc += b[0] + b[4]
        return acc

    @nb.njit
    def t_eig(F1):
        acc = 0.0
        for i in range(F1.shape[0]):
            f = load3(F1, i); w, Q = sym_eig3(mul3_nt(f, f)); acc += w[0] + Q[4]
        return acc

    @nb.njit
    def t_eigvals(F1):
        acc = 0.0
        for i in range(F1.shape[0]):
            f = load3(F1, i); w = sym_eigvals3(mul3_nt(f, f)); acc += w[0]
        return acc

    @nb.njit
    def t_langevin_n(F1, lam_L_N):
        acc = 0.0
        for i in range(F1.shape[0]):
            f = load3(F1, i); b = mul3_nt(f, f)
            acc += inv_langevin_scalar(math.sqrt((b[0] + b[4] + b[8]) / 3.0) / lam_L_N, 0)
        return acc

    @nb.njit
    def t_dev_stress(st, A, lam_L, y0, dy0):
        # network I at its elastic state of t_n, warm-started from the undeformed chain
        acc = 0.0
        for i in range(st.shape[0]):
            e0 = 1e-2 * st[i, 1]; e1 = 1e-2 * st[i, 5]
            tau, x, s, d, y, dy = dev_stress(e0, e1, -(e0 + e1), A, lam_L, 0, 1.0 / lam_L, y0, dy0)
            acc += tau + d[4]
        return acc

    # libm and bcpmat.vmath in the same loop, writing an array (an accumulating sum would not
    # vectorise): libm's calls run one value at a time, vmath's vectorise
    xs = np.ascontiguousarray(F1[:, 0, 0])
    ys = np.ascontiguousarray(F1[:, 0, 1])
    out = np.empty(n)
    m1 = p[mod.P_M] - 1.0

    @nb.njit(error_model="numpy")
    def t_map(f, x, a, out):
        for i in range(x.size):
            out[i] = f(x[i], a)

    inl = nb.njit(forceinline=True, error_model="numpy")   # inlined into t_map by LLVM
    funcs = {
        "exp (libm)": inl(lambda x, a: math.exp(x)),
        "log (libm)": inl(lambda x, a: math.log(x)),
        "pow (libm)": inl(lambda x, a: x ** a),
        "vexp (bcpmat.vmath, vectorised loop)": inl(lambda x, a: vexp(x)),
        "vlog (bcpmat.vmath, vectorised loop)": inl(lambda x, a: vlog(x)),
        "vpow (bcpmat.vmath, vectorised loop)": inl(lambda x, a: vpow(x, a)),
    }

    base = _best(lambda: t_load(F1), n)
    parts = [
        ("sym_eig3 (trial b_e: values + vectors)", _best(lambda: t_eig(F1), n) - base),
        ("sym_eigvals3 (Fp Fp^T, for eps_p)", _best(lambda: t_eigvals(F1), n) - base),
        ("exact inverse Langevin, network N", _best(lambda: t_langevin_n(F1, p[mod.P_LL_N]), n) - base),
        ("network I deviatoric stress + warm-started L^-1", _best(lambda: t_dev_stress(st, A, lam_L, p[mod.P_IL0_I], p[mod.P_DIL0_I]), n)),
    ]
    for name, f in funcs.items():
        x = ys if "exp" in name else xs
        parts.append((name, _best(lambda: t_map(f, x, m1, out), n)))
    print("building blocks (throughput, ns per call):")
    for name, t in parts:
        print(f"  {name:<50s} {t:6.1f}")


if __name__ == "__main__":
    main()
