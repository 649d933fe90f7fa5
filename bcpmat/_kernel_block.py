"""Block (SIMD) stress update of the base two-network model (paper eqs. 1-11), for throughput.

The point kernel (``bcpmat._kernel_template._step``) integrates one point at a time with
iteration counts and branches that depend on the point; the CPU then executes it one value per
instruction.  This module runs the *same* integration (same equations, same return mapping, same
final tolerances) for ``BLOCK`` points at once: every phase is a loop over the points of a block,
written without calls to the C math library (``bcpmat.vmath``) and without point-dependent control
flow, so that LLVM vectorises it (4 points per instruction with AVX2, 8 with AVX-512).  Per-point
values that live across phases are rows of one flat work array (``W_*`` below, 26 kB: in L1);
the phase functions are inlined by LLVM (``forceinline``), which compiles far faster than numba's
IR-level inlining.  This file is used through a hashed copy (``bcpmat.codegen.block_module``).

Fixed iteration counts replace the point kernel's convergence loops:

* the inverse Langevin function: two Newton steps from the previous evaluation (network I) or three
  from Kröger's approximant (trial of network I, network N), each accepted only if its last step
  was below 1e-8 relative (the point kernel's test);
* stage A (scalar Newton on the flow rate along the trial direction): ``N_STAGE_A`` evaluations;
* stage B (4x4 Newton on elastic strain and flow rate): at most ``N_STAGE_B`` evaluations of which
  the first reuses stage A's last; a point counts as converged only if the point kernel's stage-B
  tolerances (|r_e| <= 1e-14, |r_x| <= 1e-12 tau_trial) hold at one of its evaluations, after which
  it is frozen; a block stops iterating as soon as all its points are converged (the only
  block-level branch).

A point that does not pass every check (not converged in the fixed counts, invalid input,
locking stretch, zero deviatoric trial stress, a subnormal-range value ...) gets status -1 and its
outputs are not touched: the caller (``update_points`` of the generated kernel) re-runs it with
the point kernel, which then gives the final result or the proper error status.  The block
kernel therefore never decides a failure, it only takes the common case fast.  It is used for the
base model with the exact inverse Langevin function; materials with effects (hooks) or a Langevin
approximant use the point kernel throughout.  Agreement with the point kernel: ``tests/bcpmat/test_block_kernel.py``.
"""
import numba as nb
import numpy as np

from bcpmat._kernel_layout import (
    P_BETA, P_CP, P_DIL0_I, P_GD0, P_IL0_I, P_IL0_N, P_K_I, P_K_N, P_LL_I, P_LL_N, P_M, P_MU_I,
    P_MU_N, P_RHO, P_TAU, N_PBASE, S_CHAIN_I, S_CHAIN_N, S_EPSP, S_FP, S_GDOT, S_PRESS, S_THINIT, S_WP,
    SQ23, ST_DEFERRED, ST_OK, THIRD)
from bcpmat._kernel_common import eight_chain_dev, f_eps, f_theta
from bcpmat.langevin import kroger, langevin_derivative_series, langevin_series, newton_terms_exp
from bcpmat.tensor3 import bordered_solve3, det3, inv3, mul3, mul3_nt, q_diag_qt3, sym_eig3, sym_eigvals3
from bcpmat.vmath import prefer_wide_vectors, vexp, vlog, vpow, vsqrt

__all__ = ["BLOCK", "N_STAGE_A", "N_STAGE_B", "update_blocks"]

BLOCK = 32       #: points per block
N_STAGE_A = 2    #: stage-A evaluations per point
N_STAGE_B = 6    #: most stage-B evaluations per point (the first reuses stage A's last); a block
                 #: stops as soon as all its points have converged

_OPTS = dict(cache=True, error_model="numpy", forceinline=True)

# ---- rows of the work array ----
W_F = 0          # F_{n+1} (9)
W_FP = 9         # Fp_n (9)
W_Q = 18         # eigenvectors of the elastic trial b_e (9)
W_ET = 27        # deviatoric trial log strains (3)
W_N = 30         # trial flow direction (3)
W_E = 33         # current deviatoric elastic log strains (3)
W_S = 36         # current principal deviatoric stress (3)
W_D = 39         # ds_i/de_j (9)
W_TAU = 48
W_TAUTR = 49
W_A = 50         # mu_I / (J_e L^-1(1/lambda_L))
W_X = 51         # flow variable x = (gdot/gdot0)^(1/m)
W_XM1 = 52       # x^(m-1)
W_XLO = 53
W_XHI = 54
W_XR = 55        # inverse-Langevin warm start: x, y, dy/dx of the last evaluation
W_YR = 56
W_DYR = 57
W_DGAM = 58
W_TH = 59
W_CTH = 60       # beta J / (rho c_p) (0 if isothermal)
W_EPSN = 61
W_THN = 62
W_CN = 63        # network-N stress factor
W_PN = 64
W_PI = 65
W_JM23 = 66
W_XN = 67
W_XI = 68
W_OK = 69        # 1.0 while the point passes every check
W_CONV = 70      # stage B converged (1.0)
W_B = 71         # F F^T (9)
W_TRBS = 80
W_GDP = 81       # gdot_p at t_n (input)
W_SIG = 82       # Cauchy stress (9, output)
W_FPN = 91       # Fp_{n+1} (9, output)
W_EPSP = 100     # eps_p at t_{n+1} (output)
W_GDOT = 101     # gdot_p over the increment (output)
W_PRESS = 102    # pressure (output)
N_W = 103


@nb.njit(**_OPTS)
def _il_newton(y, x):
    """One Newton step on L(y) = x (``bcpmat.langevin``'s exponential form, its series of L for
    y < 0.1; both computed, one selected).  Returns (new y, step, 1/L'(y))."""
    f_e, d_e = newton_terms_exp(y, x, vexp(-2.0 * y))
    small = y < 0.1
    f = langevin_series(y) - x if small else f_e
    idd = 1.0 / (langevin_derivative_series(y) if small else d_e)
    dy = f * idd
    return y - dy, dy, idd


@nb.njit(**_OPTS)
def _inv_langevin_cold(x):
    """Exact L^-1(x) for 1e-3 <= x < 1 from Kröger's approximant, three Newton steps; returns
    (y, dy/dx, ok) with ok when the last step was below 1e-8 relative."""
    y = kroger(x, x)
    y, _, _ = _il_newton(y, x)
    y, _, _ = _il_newton(y, x)
    y, dy, idd = _il_newton(y, x)
    return y, idd, abs(dy) <= 1e-8 * y and x >= 1e-3


@nb.njit(**_OPTS)
def _dev_stress_I(e0, e1, e2, A, lam_L, x_ref, y_ref, dy_ref, three):
    """Network I principal deviatoric stress and its tangent (eq. 5, ``bcpmat._kernel_common``), as
    ``bcpmat._kernel_template._dev_stress_I``; L^-1 by two Newton steps from the linear extrapolation
    of (x_ref, y_ref, dy_ref) when x is close to x_ref (the point kernel's criterion), else from
    Kröger's approximant (``three``: one more step, for the trial evaluation, which usually starts
    cold).  Returns (tau, x, s0, s1, s2, 9-tuple ds/de, y, dy/dx, ok)."""
    b0 = vexp(2.0 * e0); b1 = vexp(2.0 * e1); b2 = vexp(2.0 * e2)
    lam2 = (b0 + b1 + b2) * THIRD
    lam = vsqrt(lam2)
    x = lam / lam_L
    warm = x >= 0.01 and abs(x - x_ref) <= 0.02 * x_ref * (1.0 - x_ref) and y_ref > 0.1
    y = y_ref + dy_ref * (x - x_ref) if warm else kroger(x, x)
    y, _, _ = _il_newton(y, x)
    if three:
        y, _, _ = _il_newton(y, x)
    y, dy_last, dy = _il_newton(y, x)
    ok = x < 1.0 and abs(dy_last) <= 1e-8 * y and x >= 1e-3
    tau, s, d = eight_chain_dev(A, b0, b1, b2, lam2, lam, x, y, dy)
    return tau, x, s[0], s[1], s[2], d, y, dy, ok


@nb.njit(**_OPTS)
def _store3(w, row, i, t):
    w[row * BLOCK + i] = t[0]; w[(row + 1) * BLOCK + i] = t[1]; w[(row + 2) * BLOCK + i] = t[2]


@nb.njit(**_OPTS)
def _store9(w, row, i, t):
    w[row * BLOCK + i] = t[0]; w[(row + 1) * BLOCK + i] = t[1]; w[(row + 2) * BLOCK + i] = t[2]
    w[(row + 3) * BLOCK + i] = t[3]; w[(row + 4) * BLOCK + i] = t[4]; w[(row + 5) * BLOCK + i] = t[5]
    w[(row + 6) * BLOCK + i] = t[6]; w[(row + 7) * BLOCK + i] = t[7]; w[(row + 8) * BLOCK + i] = t[8]


@nb.njit(**_OPTS)
def _load9(w, row, i):
    return (w[row * BLOCK + i], w[(row + 1) * BLOCK + i], w[(row + 2) * BLOCK + i],
            w[(row + 3) * BLOCK + i], w[(row + 4) * BLOCK + i], w[(row + 5) * BLOCK + i],
            w[(row + 6) * BLOCK + i], w[(row + 7) * BLOCK + i], w[(row + 8) * BLOCK + i])


@nb.njit(**_OPTS)
def _trial(w, i, p, dt, adiabatic):
    """Phase 1 at lane i (inputs loaded by ``_load_inputs``): network N (eq. 4), elastic trial of
    network I (eq. 5), start of the flow rate."""
    F = _load9(w, W_F, i)
    th_n = w[W_THN * BLOCK + i]
    ok = th_n > 0.0 and th_n < 1e300
    J = det3(F)
    ok = ok and J > 0.0 and J < 1e300
    Jm23 = vexp(-2.0 / 3.0 * vlog(J))
    b = mul3_nt(F, F)
    trbs = (b[0] + b[4] + b[8]) * Jm23
    lamN = vsqrt(trbs * THIRD)
    xN = lamN / p[P_LL_N]
    yN, _, okN = _inv_langevin_cold(xN)
    ok = ok and okN and xN < 1.0
    cN = p[P_MU_N] / (J * lamN) * yN / p[P_IL0_N]
    Fp = _load9(w, W_FP, i)
    Fpi, dFp = inv3(Fp)
    ok = ok and dFp > 0.0 and dFp < 1e300
    be = mul3_nt(mul3(F, Fpi), mul3(F, Fpi))
    wv, Q = sym_eig3(be, True)
    ok = ok and wv[0] > 1e-300 and wv[1] > 1e-300 and wv[2] > 1e-300
    et0 = 0.5 * vlog(wv[0]); et1 = 0.5 * vlog(wv[1]); et2 = 0.5 * vlog(wv[2])
    lnJ3 = (et0 + et1 + et2) * THIRD
    et0 -= lnJ3; et1 -= lnJ3; et2 -= lnJ3
    Je = vsqrt(wv[0] * wv[1] * wv[2])
    A = p[P_MU_I] / (Je * p[P_IL0_I])
    lam_L = p[P_LL_I]
    tau, xI, s0, s1, s2, d, yr, dyr, okI = _dev_stress_I(et0, et1, et2, A, lam_L, 1.0 / lam_L,
                                                         p[P_IL0_I], p[P_DIL0_I], True)
    ok = ok and okI and tau > 1e-300 * p[P_MU_I]
    itau = 1.0 / tau
    N0 = s0 * itau; N1 = s1 * itau; N2 = s2 * itau
    m = p[P_M]; gd0 = p[P_GD0]
    dg_max = et0 * N0 + et1 * N1 + et2 * N2
    dg_max = dg_max if dg_max > 0.0 else vsqrt(et0 * et0 + et1 * et1 + et2 * et2)
    x_hi = vpow(dg_max / (dt * gd0), 1.0 / m)
    gdp = w[W_GDP * BLOCK + i]
    eps_n = w[W_EPSN * BLOCK + i]
    fe, _ = f_eps(p, eps_n, True)
    ft, _ = f_theta(p, th_n)
    # start: the smaller of the previous rate and the explicit (trial) rate tau_tr / S_n.  Flow only
    # lowers tau, so x_tr is near the answer when the step is nearly elastic (unloading, where the
    # previous rate is far too high) and above it under loading (where the previous rate is close)
    x_tr = tau / (p[P_TAU] * fe * ft)
    x = vpow(gdp / gd0, 1.0 / m) if gdp > 0.0 else x_tr
    x = x if x < x_tr else x_tr
    x = x if x < x_hi else 0.5 * x_hi
    ok = ok and x > 0.0 and x_hi < 1e300
    _store9(w, W_Q, i, Q)
    _store9(w, W_B, i, b)
    _store3(w, W_ET, i, (et0, et1, et2))
    _store3(w, W_E, i, (et0, et1, et2))
    _store3(w, W_N, i, (N0, N1, N2))
    w[W_TAUTR * BLOCK + i] = tau
    w[W_A * BLOCK + i] = A
    w[W_X * BLOCK + i] = x
    w[W_XLO * BLOCK + i] = 0.0
    w[W_XHI * BLOCK + i] = x_hi
    w[W_XR * BLOCK + i] = xI
    w[W_YR * BLOCK + i] = yr
    w[W_DYR * BLOCK + i] = dyr
    w[W_TH * BLOCK + i] = th_n
    w[W_CTH * BLOCK + i] = p[P_BETA] * J / (p[P_RHO] * p[P_CP]) if adiabatic else 0.0
    w[W_CN * BLOCK + i] = cN
    w[W_PN * BLOCK + i] = p[P_K_N] * (J - 1.0)
    w[W_PI * BLOCK + i] = p[P_K_I] * (Je - 1.0)
    w[W_JM23 * BLOCK + i] = Jm23
    w[W_TRBS * BLOCK + i] = trbs
    w[W_XN * BLOCK + i] = xN
    w[W_OK * BLOCK + i] = 1.0 if ok else 0.0
    w[W_CONV * BLOCK + i] = 0.0


@nb.njit(**_OPTS)
def _eval(w, i, p, e0, e1, e2):
    """Network I stress at elastic strains e (warm-started L^-1); updates the warm start and the
    stored stress, tangent and check flag; returns (tau, s0, s1, s2, d)."""
    tau, xI, s0, s1, s2, d, yr, dyr, ok = _dev_stress_I(e0, e1, e2, w[W_A * BLOCK + i], p[P_LL_I], w[W_XR * BLOCK + i],
                                                        w[W_YR * BLOCK + i], w[W_DYR * BLOCK + i], False)
    w[W_XR * BLOCK + i] = xI
    w[W_YR * BLOCK + i] = yr
    w[W_DYR * BLOCK + i] = dyr
    w[W_XI * BLOCK + i] = xI
    w[W_TAU * BLOCK + i] = tau
    _store3(w, W_S, i, (s0, s1, s2))
    _store9(w, W_D, i, d)
    w[W_OK * BLOCK + i] = w[W_OK * BLOCK + i] if (ok and tau > 0.0) else 0.0
    return tau, s0, s1, s2, d


@nb.njit(**_OPTS)
def _stage_a(w, i, p, dt, last):
    """One safeguarded scalar Newton iteration on x along the trial direction (stage A of the point
    kernel, eqs. 6-9, 11); the last one evaluates without updating x."""
    m = p[P_M]; gd0 = p[P_GD0]
    x = w[W_X * BLOCK + i]
    xm1 = vpow(x, m - 1.0)
    dgam = dt * gd0 * xm1 * x
    ddg = dt * gd0 * m * xm1
    N0 = w[W_N * BLOCK + i]; N1 = w[(W_N + 1) * BLOCK + i]; N2 = w[(W_N + 2) * BLOCK + i]
    e0 = w[W_ET * BLOCK + i] - dgam * N0
    e1 = w[(W_ET + 1) * BLOCK + i] - dgam * N1
    e2 = w[(W_ET + 2) * BLOCK + i] - dgam * N2
    tau, s0, s1, s2, d = _eval(w, i, p, e0, e1, e2)
    _store3(w, W_E, i, (e0, e1, e2))
    w[W_XM1 * BLOCK + i] = xm1
    w[W_DGAM * BLOCK + i] = dgam
    if last:
        return
    itau = 1.0 / tau
    n0 = s0 * itau; n1 = s1 * itau; n2 = s2 * itau
    g_N = (N0 * (n0 * d[0] + n1 * d[3] + n2 * d[6]) + N1 * (n0 * d[1] + n1 * d[4] + n2 * d[7])
           + N2 * (n0 * d[2] + n1 * d[5] + n2 * d[8]))
    dtau = -g_N * ddg
    cth = w[W_CTH * BLOCK + i]
    th = w[W_THN * BLOCK + i] + cth * tau * dgam
    dth = cth * (dtau * dgam + tau * ddg)
    fe, dfe = f_eps(p, w[W_EPSN * BLOCK + i] + SQ23 * dgam, True)
    ft, dft = f_theta(p, th)
    S = p[P_TAU] * fe * ft
    dS = S * (dfe / fe * SQ23 * ddg + dft / ft * dth)
    r = tau - S * x
    dr = dtau - S - x * dS
    x_lo = x if r > 0.0 else w[W_XLO * BLOCK + i]
    x_hi = w[W_XHI * BLOCK + i] if r > 0.0 else x
    xn = x - r / dr if dr < 0.0 else 0.5 * (x_lo + x_hi)
    xn = xn if (xn > x_lo and xn < x_hi) else 0.5 * (x_lo + x_hi)
    w[W_XLO * BLOCK + i] = x_lo
    w[W_XHI * BLOCK + i] = x_hi
    w[W_X * BLOCK + i] = xn


@nb.njit(**_OPTS)
def _stage_b(w, i, p, dt, it):
    """One 4x4 Newton iteration on (e, x) (stage B of the point kernel); iteration 0 reuses stage A's
    last evaluation.  A point whose residuals meet the point kernel's final tolerances is frozen."""
    m = p[P_M]; gd0 = p[P_GD0]
    conv = w[W_CONV * BLOCK + i] > 0.0
    x = w[W_X * BLOCK + i]
    e0 = w[W_E * BLOCK + i]; e1 = w[(W_E + 1) * BLOCK + i]; e2 = w[(W_E + 2) * BLOCK + i]
    if it > 0:
        xm1 = vpow(x, m - 1.0)
        tau, s0, s1, s2, d = _eval(w, i, p, e0, e1, e2)
    else:
        xm1 = w[W_XM1 * BLOCK + i]
        tau = w[W_TAU * BLOCK + i]
        s0 = w[W_S * BLOCK + i]; s1 = w[(W_S + 1) * BLOCK + i]; s2 = w[(W_S + 2) * BLOCK + i]
        d = _load9(w, W_D, i)
    dgam = dt * gd0 * xm1 * x
    ddg = dt * gd0 * m * xm1
    w[W_DGAM * BLOCK + i] = dgam
    it_ = 1.0 / tau
    n0 = s0 * it_; n1 = s1 * it_; n2 = s2 * it_
    g0 = n0 * d[0] + n1 * d[3] + n2 * d[6]
    g1 = n0 * d[1] + n1 * d[4] + n2 * d[7]
    g2 = n0 * d[2] + n1 * d[5] + n2 * d[8]
    cth = w[W_CTH * BLOCK + i]
    th = w[W_THN * BLOCK + i] + cth * tau * dgam
    w[W_TH * BLOCK + i] = th
    fe, dfe = f_eps(p, w[W_EPSN * BLOCK + i] + SQ23 * dgam, True)
    ft, dft = f_theta(p, th)
    S = p[P_TAU] * fe * ft
    sc = 1.0 / p[P_MU_I]
    et0 = w[W_ET * BLOCK + i]; et1 = w[(W_ET + 1) * BLOCK + i]; et2 = w[(W_ET + 2) * BLOCK + i]
    ra0 = -(e0 - et0 + dgam * n0)
    ra1 = -(e1 - et1 + dgam * n1)
    ra2 = -(e2 - et2 + dgam * n2)
    r4 = -(tau - S * x) * sc
    conv = conv or (abs(ra0) <= 1e-14 and abs(ra1) <= 1e-14 and abs(ra2) <= 1e-14
                    and abs(r4) <= 1e-12 * w[W_TAUTR * BLOCK + i] * sc)
    w[W_CONV * BLOCK + i] = 1.0 if conv else 0.0
    Am = (1.0 + dgam * (d[0] - n0 * g0) * it_, dgam * (d[1] - n0 * g1) * it_, dgam * (d[2] - n0 * g2) * it_,
          dgam * (d[3] - n1 * g0) * it_, 1.0 + dgam * (d[4] - n1 * g1) * it_, dgam * (d[5] - n1 * g2) * it_,
          dgam * (d[6] - n2 * g0) * it_, dgam * (d[7] - n2 * g1) * it_, 1.0 + dgam * (d[8] - n2 * g2) * it_)
    Ai, _ = inv3(Am)
    cfac = S * dft / ft * cth * dgam * x
    dd0 = (g0 - cfac * g0) * sc; dd1 = (g1 - cfac * g1) * sc; dd2 = (g2 - cfac * g2) * sc
    dS_dx = S * (dfe / fe * SQ23 * ddg + dft / ft * cth * tau * ddg)
    kk = (-S - x * dS_dx) * sc
    du0, du1, du2, dx, _ = bordered_solve3(Ai, ra0, ra1, ra2, n0 * ddg, n1 * ddg, n2 * ddg, dd0, dd1, dd2, kk, r4)
    xn = x + dx
    xn = xn if xn > 0.0 else 0.5 * x
    # frozen points keep (e, x): their next evaluation reproduces this one
    w[W_E * BLOCK + i] = e0 if conv else e0 + du0
    w[(W_E + 1) * BLOCK + i] = e1 if conv else e1 + du1
    w[(W_E + 2) * BLOCK + i] = e2 if conv else e2 + du2
    w[W_X * BLOCK + i] = x if conv else xn


@nb.njit(**_OPTS)
def _finish(w, i, p, dt, adiabatic):
    """Phase 4 at lane i: stresses (eq. 10), Fp update (exponential map), eps_p (eq. 8), into the
    output rows (``_store_outputs`` writes them out)."""
    Q = _load9(w, W_Q, i)
    s0 = w[W_S * BLOCK + i]; s1 = w[(W_S + 1) * BLOCK + i]; s2 = w[(W_S + 2) * BLOCK + i]
    pI = w[W_PI * BLOCK + i]
    sI0 = s0 + pI; sI1 = s1 + pI; sI2 = s2 + pI
    cN = w[W_CN * BLOCK + i]; Jm23 = w[W_JM23 * BLOCK + i]; trbs3 = w[W_TRBS * BLOCK + i] * THIRD
    pN = w[W_PN * BLOCK + i]
    b = _load9(w, W_B, i)
    # sigma = Q diag(s_I + p_I) Q^T + c_N dev(b*) + p_N I   (eq. 10)
    sI = q_diag_qt3(Q, sI0, sI1, sI2)
    sg = (sI[0] + cN * (Jm23 * b[0] - trbs3) + pN, sI[1] + cN * Jm23 * b[1], sI[2] + cN * Jm23 * b[2],
          sI[3] + cN * Jm23 * b[3], sI[4] + cN * (Jm23 * b[4] - trbs3) + pN, sI[5] + cN * Jm23 * b[5],
          sI[6] + cN * Jm23 * b[6], sI[7] + cN * Jm23 * b[7], sI[8] + cN * (Jm23 * b[8] - trbs3) + pN)
    _store9(w, W_SIG, i, sg)
    w[W_PRESS * BLOCK + i] = -(sg[0] + sg[4] + sg[8]) * THIRD
    e0 = w[W_E * BLOCK + i]; e1 = w[(W_E + 1) * BLOCK + i]; e2 = w[(W_E + 2) * BLOCK + i]
    d0 = vexp(w[W_ET * BLOCK + i] - e0)
    d1 = vexp(w[(W_ET + 1) * BLOCK + i] - e1)
    d2 = vexp(w[(W_ET + 2) * BLOCK + i] - e2)
    E = q_diag_qt3(Q, d0, d1, d2)
    F = _load9(w, W_F, i)
    Fi, _ = inv3(F)
    Fpn = mul3(_load9(w, W_FP, i), mul3(Fi, mul3(E, F)))
    # det Fp = 1 up to round-off (isochoric flow): (1 + dl)^(-1/3)
    dl = det3(Fpn) - 1.0
    corr = 1.0 - dl * (1.0 / 3.0 - dl * (2.0 / 9.0 - dl * (14.0 / 81.0)))
    corr = corr if abs(dl) <= 1e-6 else vpow(1.0 + dl, -1.0 / 3.0)
    Fpn = (Fpn[0] * corr, Fpn[1] * corr, Fpn[2] * corr, Fpn[3] * corr, Fpn[4] * corr, Fpn[5] * corr,
           Fpn[6] * corr, Fpn[7] * corr, Fpn[8] * corr)
    _store9(w, W_FPN, i, Fpn)
    wp = sym_eigvals3(mul3_nt(Fpn, Fpn), True)
    l0 = 0.5 * vlog(wp[0]); l2 = 0.5 * vlog(wp[2])
    l1 = -(l0 + l2)
    w[W_EPSP * BLOCK + i] = vsqrt(2.0 / 3.0 * (l0 * l0 + l1 * l1 + l2 * l2))
    w[W_GDOT * BLOCK + i] = w[W_DGAM * BLOCK + i] / dt
    if not adiabatic:
        w[W_TH * BLOCK + i] = w[W_THN * BLOCK + i]
    good = w[W_OK * BLOCK + i] > 0.0 and w[W_CONV * BLOCK + i] > 0.0
    w[W_OK * BLOCK + i] = 1.0 if good else 0.0


@nb.njit(**_OPTS)
def _load_inputs(w, i, k, F1, theta, st):
    """Copy point k's inputs into lane i of the work array (structure of arrays)."""
    _store9(w, W_F, i, (F1[k, 0, 0], F1[k, 0, 1], F1[k, 0, 2], F1[k, 1, 0], F1[k, 1, 1], F1[k, 1, 2],
                        F1[k, 2, 0], F1[k, 2, 1], F1[k, 2, 2]))
    _store9(w, W_FP, i, (st[k, S_FP], st[k, S_FP + 1], st[k, S_FP + 2], st[k, S_FP + 3], st[k, S_FP + 4],
                         st[k, S_FP + 5], st[k, S_FP + 6], st[k, S_FP + 7], st[k, S_FP + 8]))
    w[W_THN * BLOCK + i] = theta[k]
    w[W_GDP * BLOCK + i] = st[k, S_GDOT]
    w[W_EPSN * BLOCK + i] = st[k, S_EPSP]


@nb.njit(**_OPTS)
def _store_outputs(w, i, k, st, sig, so, th_out, diss_out, status_out):
    """Write lane i's results to point k with status 0; a point left to the point kernel gets only
    status -1 (its outputs are not touched, so the point kernel may be called with outputs that are
    its inputs, and a point it rejects keeps what the caller had there, as before)."""
    if not (w[W_OK * BLOCK + i] > 0.0):
        status_out[k] = ST_DEFERRED
        return
    for a in range(3):
        for c in range(3):
            sig[k, a, c] = w[(W_SIG + 3 * a + c) * BLOCK + i]
    for q in range(9):
        so[k, S_FP + q] = w[(W_FPN + q) * BLOCK + i]
    diss = w[W_TAU * BLOCK + i] * w[W_DGAM * BLOCK + i]
    so[k, S_EPSP] = w[W_EPSP * BLOCK + i]
    so[k, S_GDOT] = w[W_GDOT * BLOCK + i]
    so[k, S_WP] = st[k, S_WP] + diss
    so[k, S_THINIT] = st[k, S_THINIT]
    so[k, S_CHAIN_N] = w[W_XN * BLOCK + i]
    so[k, S_CHAIN_I] = w[W_XI * BLOCK + i]
    so[k, S_PRESS] = w[W_PRESS * BLOCK + i]
    th_out[k] = w[W_TH * BLOCK + i]
    diss_out[k] = diss
    status_out[k] = ST_OK


# compiled without reference counting: NRT increments/decrements around the inlined phase functions
# are calls, and a loop containing a call is not vectorised
@nb.njit(cache=True, error_model="numpy", fastmath={"contract"}, _nrt=False)
def _run_blocks(w, F1, dt, theta, state, p, adiabatic, sig, state_out, theta_out, diss_out, status_out):
    prefer_wide_vectors()  # 8 points per instruction with AVX-512 (measured: ~35 % faster than 4)
    n = F1.shape[0]
    nb_ = n // BLOCK
    # the parameters as a tuple: values in registers, not loads that might alias the work array
    # (one entry per base kernel-vector entry, N_PBASE of them: checked at import below)
    pt = (p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7], p[8], p[9], p[10], p[11], p[12], p[13],
          p[14], p[15], p[16], p[17], p[18], p[19], p[20], p[21], p[22])
    for blk in range(nb_):
        k0 = blk * BLOCK
        for i in range(BLOCK):
            _load_inputs(w, i, k0 + i, F1, theta, state)
        for i in range(BLOCK):
            _trial(w, i, pt, dt, adiabatic)
        for _ in range(N_STAGE_A - 1):
            for i in range(BLOCK):
                _stage_a(w, i, pt, dt, False)
        for i in range(BLOCK):
            _stage_a(w, i, pt, dt, True)
        for i in range(BLOCK):
            _stage_b(w, i, pt, dt, 0)
        for it in range(1, N_STAGE_B):
            nconv = 0.0
            for i in range(BLOCK):
                nconv += w[W_CONV * BLOCK + i]
            if nconv == BLOCK:
                break
            for i in range(BLOCK):
                _stage_b(w, i, pt, dt, it)
        for i in range(BLOCK):
            _finish(w, i, pt, dt, adiabatic)
        for i in range(BLOCK):
            _store_outputs(w, i, k0 + i, state, sig, state_out, theta_out, diss_out, status_out)
    return nb_ * BLOCK


if N_PBASE != 23:  # pragma: no cover - a layout change must extend the tuple in _run_blocks
    raise ImportError(f"bcpmat._kernel_block: _run_blocks packs 23 parameters, the layout has {N_PBASE}")


@nb.njit(cache=True, error_model="numpy")
def update_blocks(F1, dt, theta, state, p, adiabatic, sig, state_out, theta_out, diss_out, status_out):
    """Block stress update of the base model for the first ``BLOCK * (N // BLOCK)`` points.

    Same arguments as ``update_points`` (without ``F_n``, which the base model does not use).
    Writes every output of the points it finishes (``status_out`` 0); the others get only
    ``status_out`` -1 and are left untouched for the point kernel (see the module doc), so outputs
    may be the inputs (``state_out is state``, ``theta_out is theta``).  Returns the number of points
    handled (the rest, fewer than ``BLOCK``, are left to the caller).  ``state`` must have exactly
    ``N_SBASE`` columns (base model) and ``dt`` must be positive and finite (checked by the caller).
    Compiled with floating-point contraction (fused multiply-add).
    """
    w = np.empty(N_W * BLOCK)
    return _run_blocks(w, F1, dt, theta, state, p, adiabatic, sig, state_out, theta_out, diss_out, status_out)
