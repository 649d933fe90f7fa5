"""Compiled stress update of the two-network BCP model (paper eqs. 1-11): the kernel *template*.

This file is valid Python and is the source of every compiled kernel.  ``bcpmat.codegen`` copies
it into a cache folder, replacing the block between the ``HOOKS`` markers with the hooks of the
effects a material uses (flow-resistance factors, network-modulus factors, heating terms; see
``bcpmat.effects``), so that user effects written in their own files run compiled, inlined and
cached (numba ``cache=True``).  Nothing here is called directly by users: use
``bcpmat.Material``.

Integration scheme (documented in ``docs/constitutive.md``)
------------------------------------------------------------
Network I is integrated with the implicit exponential map (backward Euler on ``Fp_dot = Fe^-1 Dp F``,
Bergström's convention): the elastic trial ``be_tr = F_{n+1} Fp_n^-1 (...)^T`` is decomposed into
principal logarithmic strains; flow is a return in principal log-strain space
``e = e_tr - dgamma N(e)`` with ``N = dev(sigma_I)/||dev(sigma_I)||`` (eq. 6) evaluated at the end
of the step, solved together with the flow rule written in the variable ``x = (gdot/gdot0)^(1/m)``
(smooth at zero rate, well conditioned at 1e8 1/s) and, when adiabatic, with the temperature of
eq. 11 (``theta = theta_n + beta/(rho cp) tau dgamma``).  A bracketed scalar Newton along the trial
direction gives the exact answer when two principal stretches are equal and the starting point
otherwise; a 4x4 Newton on (e, x) then finishes.  If the local Newton fails, the increment is
sub-stepped (2, 4, ..., 64 sub-steps, F interpolated linearly) before a failure status is returned.

Performance notes (results unchanged to ~1e-12 relative, see ``benchmarks/kernel_regression.py``):
when stage B follows, stage A stops at |r| <= 1e-3 tau_tr and B (same final tolerances as before)
starts from A's last evaluation; if B fails the strict A-then-B sequence is run.  The exact inverse
Langevin of network I is warm-started from the previous evaluation (one Newton step typically).
``_step`` is compiled without reference counting (it allocates nothing) so that its array
arguments cost no atomic incref/decref per point.  Divisions are replaced by reciprocals where a
value is divided more than once; d L^-1/dx at the undeformed chain comes precomputed in the
parameter vector; J_e = sqrt(det b_e) and eps_p uses det(Fp Fp^T) = 1 (two logarithms, not three).
Where the time goes: ``benchmarks/bench_kernel_parts.py`` (the trial eigen-decomposition and four
network-I stress evaluations per point dominate; see docs/constitutive.md, "Performance").

This is the *point kernel*, the reference implementation.  For the base model with the exact
inverse Langevin function, ``update_points`` first runs the *block kernel*
(``bcpmat._kernel_block``: the same integration vectorised across 32 points, ~3x faster) and
redoes here only the points it leaves (status -1).

Status codes returned per point: the ``ST_*`` constants of ``bcpmat._kernel_layout.STATUS`` (the one
table of codes and messages).
"""
import math

import numba as nb
import numpy as np

from bcpmat._kernel_layout import (  # noqa: F401  (the P_* names are read off kernel modules)
    P_BETA, P_CP, P_DIL0_I, P_GD0, P_IL0_I, P_IL0_N, P_ILMETH, P_K_I, P_K_N, P_LL_I, P_LL_N, P_M,
    P_MU_I, P_MU_N, P_RHO, P_TAU, S_CHAIN_I, S_CHAIN_N, S_EPSP, S_FP, S_GDOT, S_PRESS, S_THINIT, S_WP,
    N_SBASE, SQ23, ST_BAD_DT, ST_BAD_F, ST_BAD_STATE, ST_BAD_THETA, ST_DRIVER, ST_LOCK_I, ST_LOCK_N,
    ST_NEWTON, ST_OK, THIRD)
from bcpmat._kernel_block import update_blocks
from bcpmat._kernel_common import eight_chain_dev, f_eps, f_theta
from bcpmat.langevin import inv_langevin_deriv_near, inv_langevin_scalar
from bcpmat.tensor3 import bordered_solve3, det3, inv3, load3, mul3, mul3_nt, q_diag_qt3, sym_eig3, sym_eigvals3

# >>> HOOKS (replaced by bcpmat.codegen)
HAS_ANY_HOOKS = False
HAS_FLOW_HOOKS = False
HAS_OFFSET_HOOKS = False
HAS_HEAT_HOOKS = False
HAS_VISCOUS_HOOKS = False
NEEDS_D_EFF = False


@nb.njit(cache=True, inline="always", error_model="numpy")
def flow_hooks(p, theta, eps_p, pressure, gdot, d_eff, theta_init):
    return 1.0


@nb.njit(cache=True, inline="always", error_model="numpy")
def offset_hooks(p, theta, eps_p, pressure, gdot, d_eff, theta_init):
    return 0.0


@nb.njit(cache=True, inline="always", error_model="numpy")
def modulus_I_hooks(p, theta, eps_p, pressure, gdot, d_eff, theta_init):
    return 1.0


@nb.njit(cache=True, inline="always", error_model="numpy")
def modulus_N_hooks(p, theta, eps_p, pressure, gdot, d_eff, theta_init):
    return 1.0


@nb.njit(cache=True, inline="always", error_model="numpy")
def heat_hooks(p, theta, eps_p, pressure, gdot, d_eff, theta_init):
    return 0.0


@nb.njit(cache=True, inline="always", error_model="numpy")
def viscous_hooks(p, theta, eps_p, pressure, gdot, d_eff, theta_init):
    return 0.0
# <<< HOOKS


@nb.njit(cache=True, inline="always", error_model="numpy")
def _dev_stress_I(e0, e1, e2, A, lam_L, il_meth, x_ref, y_ref, dy_ref):
    """Principal deviatoric Cauchy stress of network I from deviatoric elastic log strains (eq. 5).

    ``b*_i = exp(2 e_i)``, ``lam = sqrt(tr b*/3)``, ``s_i = A L^-1(lam/lam_L)/lam (b*_i - lam^2)`` with
    ``A = mu_I / (J_e L^-1(1/lam_L))`` (``bcpmat._kernel_common.eight_chain_dev``).  Returns
    (tau = ||s||, lam/lam_L, (s0, s1, s2), ds/de as a 9-tuple ds_i/de_j, y = L^-1(lam/lam_L), dy/dx);
    tau < 0 flags the locking stretch.  The exact inverse Langevin is warm-started from
    ``(x_ref, y_ref, dy_ref)``, a nearby known point (the previous evaluation), see
    ``bcpmat.langevin.inv_langevin_deriv_near``.
    """
    b0 = math.exp(2.0 * e0); b1 = math.exp(2.0 * e1); b2 = math.exp(2.0 * e2)
    lam2 = (b0 + b1 + b2) * THIRD
    lam = math.sqrt(lam2)
    x = lam / lam_L
    if not (x < 1.0):
        return -1.0, x, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0), 0.0, 0.0
    y, dy = inv_langevin_deriv_near(x, il_meth, x_ref, y_ref, dy_ref)
    tau, s, d = eight_chain_dev(A, b0, b1, b2, lam2, lam, x, y, dy)
    return tau, x, s, d, y, dy


# no allocation in _step: compiled without reference counting (array arguments are borrowed)
@nb.njit(cache=True, error_model="numpy", _nrt=False)
def _step(Fn, F1, dt, th_n, st, ks, so, ko, p, adiabatic, sig, kg):
    """One increment of the two-network model at one point (no sub-stepping).

    ``Fn``, ``F1`` are 9-tuples; the state is read from ``st[ks]`` and written to ``so[ko]``, the
    Cauchy stress to ``sig[kg]``.  Returns (theta_{n+1} [K], dissipation [J/m^3], status, iterations).
    """
    J = det3(F1)
    if not (J > 0.0) or not math.isfinite(J):
        return th_n, 0.0, ST_BAD_F, 0
    eps_pn = st[ks, S_EPSP]
    th_init = st[ks, S_THINIT]
    gdot_prev = st[ks, S_GDOT]
    press_prev = st[ks, S_PRESS]
    d_eff = 0.0
    d00 = 0.0; d11 = 0.0; d22 = 0.0; d01 = 0.0; d02 = 0.0; d12 = 0.0
    if NEEDS_D_EFF:
        # equivalent total deformation rate from the velocity gradient at mid-step
        Fm = (0.5 * (Fn[0] + F1[0]), 0.5 * (Fn[1] + F1[1]), 0.5 * (Fn[2] + F1[2]),
              0.5 * (Fn[3] + F1[3]), 0.5 * (Fn[4] + F1[4]), 0.5 * (Fn[5] + F1[5]),
              0.5 * (Fn[6] + F1[6]), 0.5 * (Fn[7] + F1[7]), 0.5 * (Fn[8] + F1[8]))
        Fmi, _ = inv3(Fm)
        dF = ((F1[0] - Fn[0]) / dt, (F1[1] - Fn[1]) / dt, (F1[2] - Fn[2]) / dt,
              (F1[3] - Fn[3]) / dt, (F1[4] - Fn[4]) / dt, (F1[5] - Fn[5]) / dt,
              (F1[6] - Fn[6]) / dt, (F1[7] - Fn[7]) / dt, (F1[8] - Fn[8]) / dt)
        L = mul3(dF, Fmi)
        trL = (L[0] + L[4] + L[8]) / 3.0
        d00 = L[0] - trL; d11 = L[4] - trL; d22 = L[8] - trL
        d01 = 0.5 * (L[1] + L[3]); d02 = 0.5 * (L[2] + L[6]); d12 = 0.5 * (L[5] + L[7])
        d_eff = math.sqrt(2.0 / 3.0 * (d00 * d00 + d11 * d11 + d22 * d22 + 2.0 * (d01 * d01 + d02 * d02 + d12 * d12)))

    il_meth = int(p[P_ILMETH])
    # ---------------- network N (eq. 4) ----------------
    mu_N = p[P_MU_N] * modulus_N_hooks(p, th_n, eps_pn, press_prev, gdot_prev, d_eff, th_init)
    b = mul3_nt(F1, F1)
    Jm23 = J ** (-2.0 / 3.0)
    trbs = (b[0] + b[4] + b[8]) * Jm23
    lamN = math.sqrt(trbs / 3.0)
    xN = lamN / p[P_LL_N]
    if not (xN < 1.0):
        return th_n, 0.0, ST_LOCK_N, 0
    cN = mu_N / (J * lamN) * inv_langevin_scalar(xN, il_meth) / p[P_IL0_N]
    pN = p[P_K_N] * (J - 1.0)

    # ---------------- network I trial (eq. 5) ----------------
    Fp = (st[ks, 0], st[ks, 1], st[ks, 2], st[ks, 3], st[ks, 4], st[ks, 5], st[ks, 6], st[ks, 7], st[ks, 8])
    Fpi, dFp = inv3(Fp)
    if not (dFp > 0.0) or not math.isfinite(dFp):
        return th_n, 0.0, ST_BAD_STATE, 0
    Fe = mul3(F1, Fpi)
    be = mul3_nt(Fe, Fe)
    w, Q = sym_eig3(be)
    if not (w[0] > 0.0 and w[1] > 0.0 and w[2] > 0.0):
        return th_n, 0.0, ST_BAD_F, 0
    et0 = 0.5 * math.log(w[0]); et1 = 0.5 * math.log(w[1]); et2 = 0.5 * math.log(w[2])
    lnJ3 = (et0 + et1 + et2) / 3.0
    et0 -= lnJ3; et1 -= lnJ3; et2 -= lnJ3
    Je = math.sqrt(w[0] * w[1] * w[2])
    mu_I = p[P_MU_I] * modulus_I_hooks(p, th_n, eps_pn, press_prev, gdot_prev, d_eff, th_init)
    A = mu_I / (Je * p[P_IL0_I])
    lam_LI = p[P_LL_I]
    pI = p[P_K_I] * (Je - 1.0)
    pressure = -(pI + pN)

    # warm start of the inverse Langevin: the undeformed chain (x = 1/lambda_L, y = L^-1(1/lambda_L))
    yr = p[P_IL0_I]
    dyr = p[P_DIL0_I]
    tau_tr, xI, s, dsde, yr, dyr = _dev_stress_I(et0, et1, et2, A, lam_LI, il_meth, 1.0 / lam_LI, yr, dyr)
    xr = xI
    if tau_tr < 0.0:
        return th_n, 0.0, ST_LOCK_I, 0
    e0 = et0; e1 = et1; e2 = et2
    tau = tau_tr

    # ---------------- flow (eqs. 6-9, 11) ----------------
    m = p[P_M]
    gd0 = p[P_GD0]
    tau_hat = p[P_TAU]
    c_heat = 0.0
    h = 0.0
    h_th = 0.0
    if adiabatic:
        # eq. 11 per unit reference volume: rho0 cp theta_dot = beta J sigma_I : Dp (rho = rho0/J)
        c_heat = p[P_BETA] * J / (p[P_RHO] * p[P_CP])
        if HAS_HEAT_HOOKS:
            h = heat_hooks(p, th_n, eps_pn, pressure, gdot_prev, d_eff, th_init)
            dth_h = 1e-4 * th_n
            h_th = (heat_hooks(p, th_n + dth_h, eps_pn, pressure, gdot_prev, d_eff, th_init) - h) / dth_h
            if h_th > 0.0:
                h_th = 0.0  # keep the linearly implicit update stable; heat terms should be dissipative
    denom_th = 1.0 / (1.0 - dt * h_th)
    cth = c_heat * denom_th
    th_h = dt * h * denom_th

    # flow offset (kind "flow_offset", e.g. Bowden-Jukes pressure dependence): the flow of eq. 6 is
    # driven by tau - D instead of tau [Pa]; D from the start-of-step state and this step's pressure,
    # so it is constant during the implicit solve; no flow while tau <= D
    D = 0.0
    if HAS_OFFSET_HOOKS:
        D = offset_hooks(p, th_n, eps_pn, pressure, gdot_prev, d_eff, th_init)
    dgam = 0.0
    x = 0.0
    th = th_n + th_h
    iters = 0
    if tau_tr > 0.0 and tau_tr > D:
        N0 = s[0] / tau_tr; N1 = s[1] / tau_tr; N2 = s[2] / tau_tr
        # largest admissible plastic increment along N: elastic strain back to the origin
        dg_max = et0 * N0 + et1 * N1 + et2 * N2
        if dg_max <= 0.0:
            dg_max = math.sqrt(et0 * et0 + et1 * et1 + et2 * et2)
        x_hi = (dg_max / (dt * gd0)) ** (1.0 / m)
        x_lo = 0.0
        # start: previous rate, else the explicit (trial) rate, kept inside the bracket
        if gdot_prev > 0.0:
            # x^(m-1) = x^m / x (one pow)
            x = (gdot_prev / gd0) ** (1.0 / m)
            xm1_start = (gdot_prev / gd0) / x
        else:
            fe, _ = f_eps(p, eps_pn, False)
            ft, _ = f_theta(p, th)
            x = (tau_tr - D) / (tau_hat * fe * ft)
            xm1_start = x ** (m - 1.0) if x > 0.0 else 0.0
        if not (x < x_hi):
            x = 0.5 * x_hi
            xm1_start = x ** (m - 1.0) if x > 0.0 else 0.0
        x_start = x
        x_hi0 = x_hi
        for attempt in range(2):
            # ---- stage A: scalar safeguarded Newton along the trial direction ----
            # First attempt: stage A stops early (|r| <= 1e-3 tau_tr) when the direction n(e) differs
            # from N, stage B (full Newton, same final tolerances) finishes from there.  If that fails,
            # the second attempt is the strict sequence (A to 1e-12 tau_tr, then B).
            loose = attempt == 0
            x = x_start
            x_lo = 0.0
            x_hi = x_hi0
            conv = False
            for it in range(100):
                if it == 0:
                    xm1 = xm1_start
                else:
                    xm1 = x ** (m - 1.0) if x > 0.0 else 0.0
                dgam = dt * gd0 * xm1 * x
                ddg = dt * gd0 * m * xm1
                e0 = et0 - dgam * N0; e1 = et1 - dgam * N1; e2 = et2 - dgam * N2
                tau, xI, s, dsde, yr, dyr = _dev_stress_I(e0, e1, e2, A, lam_LI, il_meth, xr, yr, dyr)
                xr = xI
                if tau < 0.0:
                    return th_n, 0.0, ST_LOCK_I, it
                # dtau/d dgam = -sum_jk n_k ds_k/de_j N_j with n = s/tau
                if tau > 0.0:
                    itau = 1.0 / tau
                    n0 = s[0] * itau; n1 = s[1] * itau; n2 = s[2] * itau
                else:
                    n0 = N0; n1 = N1; n2 = N2
                g_N = (N0 * (n0 * dsde[0] + n1 * dsde[3] + n2 * dsde[6])
                       + N1 * (n0 * dsde[1] + n1 * dsde[4] + n2 * dsde[7])
                       + N2 * (n0 * dsde[2] + n1 * dsde[5] + n2 * dsde[8]))
                dtau = -g_N * ddg
                eps = eps_pn + SQ23 * dgam
                th = th_n + cth * tau * dgam + th_h
                dth = cth * (dtau * dgam + tau * ddg)
                fe, dfe = f_eps(p, eps, False)
                ft, dft = f_theta(p, th)
                H = 1.0
                dlnH = 0.0
                if HAS_FLOW_HOOKS:
                    H = flow_hooks(p, th, eps, pressure, gd0 * xm1 * x, d_eff, th_init)
                    xp = x * (1.0 + 1e-6) + 1e-30
                    dxp = xp - x
                    Hp = flow_hooks(p, th + dth * dxp, eps + SQ23 * ddg * dxp, pressure, gd0 * xp ** m, d_eff, th_init)
                    dlnH = (Hp / H - 1.0) / dxp
                S = tau_hat * fe * ft * H
                dS = S * (dfe / fe * SQ23 * ddg + dft / ft * dth + dlnH)
                r = tau - D - S * x
                dr = dtau - S - x * dS
                if r > 0.0:
                    x_lo = x
                else:
                    x_hi = x
                if abs(r) <= 1e-12 * tau_tr:
                    conv = True
                    break
                if loose and abs(r) <= 1e-3 * tau_tr:
                    if max(abs(n0 - N0), abs(n1 - N1), abs(n2 - N2)) > 1e-12:
                        conv = True
                        break
                xn = x - r / dr if dr < 0.0 else 0.5 * (x_lo + x_hi)
                if not (xn > x_lo and xn < x_hi):
                    xn = 0.5 * (x_lo + x_hi)
                if abs(xn - x) <= 1e-15 * x:
                    conv = True
                    break
                x = xn
            iters += it + 1
            if not conv:
                return th_n, 0.0, ST_NEWTON, iters
            # ---- stage B: 4x4 Newton on (e, x) if N(e) differs from the trial direction ----
            if tau > 0.0:
                dmax = max(abs(s[0] / tau - N0), abs(s[1] / tau - N1), abs(s[2] / tau - N2))
            else:
                dmax = 0.0
            if dmax > 1e-12:
                conv = False
                sc = 1.0 / mu_I
                d = dsde
                # x^(m-1) after a small Newton step from the previous one: binomial series in
                # t = dx/x (|t| <= 1e-5: truncation below 1e-20 relative for m <= ~20), else pow;
                # the first iteration keeps stage A's value (same x)
                bc1 = m - 1.0
                bc2 = bc1 * (m - 2.0) / 2.0
                bc3 = bc2 * (m - 3.0) / 3.0
                bc4 = bc3 * (m - 4.0) / 4.0
                x_old = x
                for it in range(50):
                    if it > 0:
                        tq = (x - x_old) / x_old if x_old > 0.0 else 1.0
                        if abs(tq) <= 1e-5 and x > 0.0:
                            xm1 = xm1 * (1.0 + tq * (bc1 + tq * (bc2 + tq * (bc3 + tq * bc4))))
                        else:
                            xm1 = x ** (m - 1.0) if x > 0.0 else 0.0
                    dgam = dt * gd0 * xm1 * x
                    ddg = dt * gd0 * m * xm1
                    if it > 0:
                        # (the first iteration reuses stage A's last evaluation: same e and x)
                        tau, xI, s, d, yr, dyr = _dev_stress_I(e0, e1, e2, A, lam_LI, il_meth, xr, yr, dyr)
                        xr = xI
                    if not (tau > 0.0):
                        if loose:
                            break
                        return th_n, 0.0, (ST_LOCK_I if tau < 0.0 else ST_NEWTON), iters + it
                    it_ = 1.0 / tau
                    n0 = s[0] * it_; n1 = s[1] * it_; n2 = s[2] * it_
                    g0 = n0 * d[0] + n1 * d[3] + n2 * d[6]
                    g1 = n0 * d[1] + n1 * d[4] + n2 * d[7]
                    g2 = n0 * d[2] + n1 * d[5] + n2 * d[8]
                    eps = eps_pn + SQ23 * dgam
                    th = th_n + cth * tau * dgam + th_h
                    fe, dfe = f_eps(p, eps, False)
                    ft, dft = f_theta(p, th)
                    H = 1.0
                    dlnH = 0.0
                    if HAS_FLOW_HOOKS:
                        H = flow_hooks(p, th, eps, pressure, gd0 * xm1 * x, d_eff, th_init)
                        xp = x * (1.0 + 1e-6) + 1e-30
                        dxp = xp - x
                        Hp = flow_hooks(p, th + cth * tau * ddg * dxp, eps + SQ23 * ddg * dxp, pressure,
                                        gd0 * xp ** m, d_eff, th_init)
                        dlnH = (Hp / H - 1.0) / dxp
                    S = tau_hat * fe * ft * H
                    ra0 = -(e0 - et0 + dgam * n0)
                    ra1 = -(e1 - et1 + dgam * n1)
                    ra2 = -(e2 - et2 + dgam * n2)
                    r4 = -(tau - D - S * x) * sc
                    if max(abs(ra0), abs(ra1), abs(ra2)) <= 1e-14 and abs(r4) <= 1e-12 * tau_tr * sc:
                        conv = True
                        break
                    # Jacobian blocks: A = I + dgam dN/de, c = N ddg, dd = dR4/de, kk = dR4/dx
                    Am = (1.0 + dgam * (d[0] - n0 * g0) * it_, dgam * (d[1] - n0 * g1) * it_, dgam * (d[2] - n0 * g2) * it_,
                          dgam * (d[3] - n1 * g0) * it_, 1.0 + dgam * (d[4] - n1 * g1) * it_, dgam * (d[5] - n1 * g2) * it_,
                          dgam * (d[6] - n2 * g0) * it_, dgam * (d[7] - n2 * g1) * it_, 1.0 + dgam * (d[8] - n2 * g2) * it_)
                    Ai, detA = inv3(Am)
                    if not (abs(detA) > 0.0):
                        if loose:
                            break
                        return th_n, 0.0, ST_NEWTON, iters + it
                    cfac = S * dft / ft * cth * dgam * x
                    dd0 = (g0 - cfac * g0) * sc; dd1 = (g1 - cfac * g1) * sc; dd2 = (g2 - cfac * g2) * sc
                    dS_dx = S * (dfe / fe * SQ23 * ddg + dft / ft * cth * tau * ddg + dlnH)
                    kk = (-S - x * dS_dx) * sc
                    du0, du1, du2, dx, schur = bordered_solve3(Ai, ra0, ra1, ra2, n0 * ddg, n1 * ddg, n2 * ddg,
                                                               dd0, dd1, dd2, kk, r4)
                    if not (abs(schur) > 0.0):
                        if loose:
                            break
                        return th_n, 0.0, ST_NEWTON, iters + it
                    e0 += du0
                    e1 += du1
                    e2 += du2
                    xn = x + dx
                    x_old = x
                    x = xn if xn > 0.0 else 0.5 * x
                iters += 1000 * (it + 1)
                if not conv:
                    if loose:
                        continue
                    return th_n, 0.0, ST_NEWTON, iters
            break
        # (dgam = dt gd0 x^(m-1) x was evaluated at the converged x in the last iteration)

    # ---------------- assemble stresses (eq. 10) ----------------
    sI0 = s[0] + pI; sI1 = s[1] + pI; sI2 = s[2] + pI
    for i in range(3):
        for j in range(3):
            v = Q[3 * i] * sI0 * Q[3 * j] + Q[3 * i + 1] * sI1 * Q[3 * j + 1] + Q[3 * i + 2] * sI2 * Q[3 * j + 2]
            bs = cN * (Jm23 * b[3 * i + j] - (trbs / 3.0 if i == j else 0.0))
            sig[kg, i, j] = v + bs + (pN if i == j else 0.0)
    diss_v = 0.0
    if HAS_VISCOUS_HOOKS:
        # third, purely viscous network: sigma_V = 2 eta dev(D), D of the increment
        eta = viscous_hooks(p, th_n, eps_pn, press_prev, gdot_prev, d_eff, th_init)
        if eta > 0.0:
            two_eta = 2.0 * eta
            sig[kg, 0, 0] += two_eta * d00; sig[kg, 1, 1] += two_eta * d11; sig[kg, 2, 2] += two_eta * d22
            sig[kg, 0, 1] += two_eta * d01; sig[kg, 1, 0] += two_eta * d01
            sig[kg, 0, 2] += two_eta * d02; sig[kg, 2, 0] += two_eta * d02
            sig[kg, 1, 2] += two_eta * d12; sig[kg, 2, 1] += two_eta * d12
            diss_v = two_eta * (d00 * d00 + d11 * d11 + d22 * d22 + 2.0 * (d01 * d01 + d02 * d02 + d12 * d12)) * dt
            th += cth * diss_v
    # ---------------- plastic deformation update ----------------
    # Fp_{n+1} = Fp_n F^-1 exp(dt Dp) F with exp(dt Dp) = Q diag(exp(e_tr - e)) Q^T
    d0 = math.exp(et0 - e0); d1 = math.exp(et1 - e1); d2 = math.exp(et2 - e2)
    E = q_diag_qt3(Q, d0, d1, d2)
    Fi, _ = inv3(F1)
    Fpn = mul3(Fp, mul3(Fi, mul3(E, F1)))
    # det Fpn = 1 up to round-off (isochoric flow): (1 + dl)^(-1/3) by its series, else pow
    dl = det3(Fpn) - 1.0
    if abs(dl) <= 1e-6:
        corr = 1.0 - dl * (1.0 / 3.0 - dl * (2.0 / 9.0 - dl * (14.0 / 81.0)))
    else:
        corr = (1.0 + dl) ** (-1.0 / 3.0)
    for q in range(9):
        so[ko, S_FP + q] = Fpn[q] * corr
    # eps_p: von Mises measure of the principal log plastic stretches (eq. 8), from Fp Fp^T
    Cp = mul3_nt(Fpn, Fpn)
    wp = sym_eigvals3(Cp)
    # (det Cp = 1: the middle log strain is minus the sum of the other two)
    l0 = 0.5 * math.log(wp[0]); l2 = 0.5 * math.log(wp[2])
    l1 = -(l0 + l2)
    so[ko, S_EPSP] = math.sqrt(2.0 / 3.0 * (l0 * l0 + l1 * l1 + l2 * l2))
    diss = tau * dgam + diss_v
    so[ko, S_GDOT] = dgam / dt
    so[ko, S_WP] = st[ks, S_WP] + diss
    so[ko, S_THINIT] = th_init
    so[ko, S_CHAIN_N] = xN
    so[ko, S_CHAIN_I] = xI
    so[ko, S_PRESS] = -(sig[kg, 0, 0] + sig[kg, 1, 1] + sig[kg, 2, 2]) / 3.0
    for q in range(N_SBASE, st.shape[1]):
        so[ko, q] = st[ks, q]
    th_new = th if adiabatic else th_n
    return th_new, diss, ST_OK, iters


@nb.njit(cache=True, error_model="numpy")
def point_update(Fn, F1, k, dt, th_n, st, so, p, adiabatic, sig):
    """Stress update at point ``k`` with sub-stepping on local failure.

    Parameters
    ----------
    Fn, F1 : (N, 3, 3) deformation gradients at t_n and t_{n+1} (point ``k`` is used).
    k : point index.
    dt : time increment [s] (> 0).
    th_n : temperature of the point at t_n [K].
    st, so : (N, n_state) state at t_n (read) and at t_{n+1} (written), row ``k``.
    p : parameter vector (``bcpmat.params`` layout).
    adiabatic : bool, eq. 11 heating on/off.
    sig : (N, 3, 3) receives the Cauchy stress [Pa] (eq. 10) in ``sig[k]``.

    Returns
    -------
    (theta_{n+1} [K], dissipation [J/m^3], status, local iterations)
    """
    th, diss, status, iters = _point_first(Fn, F1, k, dt, th_n, st, so, p, adiabatic, sig)
    if status != ST_NEWTON:
        return th, diss, status, iters
    return _substep(load3(Fn, k), load3(F1, k), dt, th_n, st, k, so, p, adiabatic, sig)


@nb.njit(cache=True, error_model="numpy", _nrt=False)
def _point_first(Fn, F1, k, dt, th_n, st, so, p, adiabatic, sig):
    """``point_update`` without the sub-stepping (status 4 asks the caller to sub-step); compiled
    without reference counting like ``_step`` (it allocates nothing)."""
    if not (dt > 0.0) or not math.isfinite(dt):
        return th_n, 0.0, ST_BAD_DT, 0
    if not (th_n > 0.0) or not math.isfinite(th_n):
        return th_n, 0.0, ST_BAD_THETA, 0
    Fa = load3(Fn, k)
    Fb = load3(F1, k)
    for q in range(9):
        if not math.isfinite(Fb[q]):
            return th_n, 0.0, ST_BAD_F, 0
    return _step(Fa, Fb, dt, th_n, st, k, so, k, p, adiabatic, sig, k)


@nb.njit(cache=True, error_model="numpy")
def _substep(Fa, Fb, dt, th_n, st, k, so, p, adiabatic, sig):
    """Sub-stepping: 2, 4, ..., 64 equal sub-steps with F interpolated linearly."""
    ns = st.shape[1]
    sa = np.empty((1, ns))
    sb = np.empty((1, ns))
    nsub = 2
    status = ST_NEWTON
    iters = 0
    while nsub <= 64:
        for q in range(ns):
            sa[0, q] = st[k, q]
        tha = th_n
        dtot = 0.0
        ok = True
        for j in range(nsub):
            a0 = j / nsub
            a1 = (j + 1.0) / nsub
            F0 = (Fa[0] + a0 * (Fb[0] - Fa[0]), Fa[1] + a0 * (Fb[1] - Fa[1]), Fa[2] + a0 * (Fb[2] - Fa[2]),
                  Fa[3] + a0 * (Fb[3] - Fa[3]), Fa[4] + a0 * (Fb[4] - Fa[4]), Fa[5] + a0 * (Fb[5] - Fa[5]),
                  Fa[6] + a0 * (Fb[6] - Fa[6]), Fa[7] + a0 * (Fb[7] - Fa[7]), Fa[8] + a0 * (Fb[8] - Fa[8]))
            F1 = (Fa[0] + a1 * (Fb[0] - Fa[0]), Fa[1] + a1 * (Fb[1] - Fa[1]), Fa[2] + a1 * (Fb[2] - Fa[2]),
                  Fa[3] + a1 * (Fb[3] - Fa[3]), Fa[4] + a1 * (Fb[4] - Fa[4]), Fa[5] + a1 * (Fb[5] - Fa[5]),
                  Fa[6] + a1 * (Fb[6] - Fa[6]), Fa[7] + a1 * (Fb[7] - Fa[7]), Fa[8] + a1 * (Fb[8] - Fa[8]))
            tha, d, status, it = _step(F0, F1, dt / nsub, tha, sa, 0, sb, 0, p, adiabatic, sig, k)
            iters += it
            if status != ST_OK:
                ok = False
                break
            dtot += d
            for q in range(ns):
                sa[0, q] = sb[0, q]
        if ok:
            for q in range(ns):
                so[k, q] = sa[0, q]
            so[k, S_WP] = st[k, S_WP] + dtot
            return tha, dtot, ST_OK, iters
        if status != ST_NEWTON:
            return th_n, 0.0, status, iters
        nsub *= 2
    return th_n, 0.0, ST_NEWTON, iters


@nb.njit(cache=True, error_model="numpy")
def update_points(Fn, F1, dt, theta, state, p, adiabatic, sig, state_out, theta_out, diss_out, status_out):
    """Vectorised stress update of N points (see ``point_update``).

    The base model with the exact inverse Langevin function goes through the block (SIMD) kernel
    ``bcpmat._kernel_block.update_blocks`` first, which leaves status -1 on every point it does not
    finish (and the last N mod BLOCK points); those, and every point of a material with effects or
    a Langevin approximant, are updated here by the point kernel.
    """
    n = Fn.shape[0]
    done = 0
    if (not HAS_ANY_HOOKS and p[P_ILMETH] == 0.0 and state.shape[1] == N_SBASE
            and dt > 0.0 and math.isfinite(dt)):
        done = update_blocks(F1, dt, theta, state, p, adiabatic, sig, state_out, theta_out, diss_out, status_out)
    for i in range(n):
        if i < done and status_out[i] == ST_OK:
            continue
        # = point_update, with the reference-count-free first attempt called directly
        th, d, stt, it = _point_first(Fn, F1, i, dt, theta[i], state, state_out, p, adiabatic, sig)
        if stt == ST_NEWTON:
            th, d, stt, it = _substep(load3(Fn, i), load3(F1, i), dt, theta[i], state, i, state_out, p, adiabatic, sig)
        theta_out[i] = th
        diss_out[i] = d
        status_out[i] = stt


#: points per task of ``update_points_parallel``: 16 blocks of the block kernel
CHUNK = 512


@nb.njit(parallel=True, cache=True, error_model="numpy")
def update_points_parallel(Fn, F1, dt, theta, state, p, adiabatic, sig, state_out, theta_out, diss_out,
                           status_out):
    """``update_points`` on chunks of ``CHUNK`` points in parallel threads (numba ``prange``); each
    chunk writes only its own rows, and a chunk of whole blocks takes exactly the path a serial call
    would, so the result equals ``update_points`` bit for bit."""
    n = Fn.shape[0]
    for c in nb.prange((n + CHUNK - 1) // CHUNK):
        a = c * CHUNK
        b = min(n, a + CHUNK)
        update_points(Fn[a:b], F1[a:b], dt, theta[a:b], state[a:b], p, adiabatic, sig[a:b], state_out[a:b],
                      theta_out[a:b], diss_out[a:b], status_out[a:b])


# ============================ compiled material-point drivers ============================

@nb.njit(cache=True, error_model="numpy")
def drive_uniaxial(t, eps_axial, lateral_free, th0, st0, p, adiabatic, rtol, atol, max_iter,
                   out_F, out_sig, out_theta, out_state, out_diss, out_iter):
    """Uniaxial driver along a prescribed axial true-strain history ``eps_axial(t)``.

    ``F = diag(exp(eps), lam_t, lam_t)``; with ``lateral_free`` the lateral stretch ``lam_t`` is
    solved per increment (secant-Newton on ln lam_t) so that ``sigma_22 = sigma_33 = 0`` within
    ``max(rtol |sigma_11|, atol)`` (uniaxial stress); otherwise ``lam_t = 1`` (uniaxial strain).
    An increment whose lateral Newton fails is split into 2, 4, ..., 32 sub-increments.
    Returns (status, step): ST_OK, ST_DRIVER (lateral Newton failed) or the material status.
    """
    n = t.shape[0]
    ns = st0.shape[0]
    Fn = np.zeros((1, 3, 3))
    F1 = np.zeros((1, 3, 3))
    for i in range(3):
        Fn[0, i, i] = 1.0
    st = np.empty((1, ns))
    sn = np.empty((1, ns))
    for q in range(ns):
        st[0, q] = st0[q]
    sig = np.zeros((1, 3, 3))
    th = th0
    out_F[0] = Fn[0]
    out_sig[0] = sig[0]
    out_theta[0] = th
    out_state[0] = st[0]
    out_diss[0] = 0.0
    out_iter[0] = 0
    ratio = -0.45  # d ln(lam_t) / d ln(lam_a), updated as the run goes
    status = ST_OK
    for k in range(1, n):
        nsub = 1
        done = False
        while nsub <= 32 and not done:
            ok = True
            # sub-increments of this step (normally one)
            lt = Fn[0, 1, 1]
            la_prev = Fn[0, 0, 0]
            th_a = th
            dtot = 0.0
            its = 0
            for q in range(ns):
                sn[0, q] = st[0, q]
            for j in range(nsub):
                a1 = (j + 1.0) / nsub
                dt = (t[k] - t[k - 1]) / nsub
                ea = eps_axial[k - 1] + a1 * (eps_axial[k] - eps_axial[k - 1])
                la = math.exp(ea)
                dla = ea - math.log(la_prev)
                # state at the start of this sub-increment is in sn; copy to a working row
                Fa = np.zeros((1, 3, 3))
                Fa[0, 0, 0] = la_prev; Fa[0, 1, 1] = lt; Fa[0, 2, 2] = lt
                sw = sn.copy()
                F1[0, 0, 0] = la
                if not lateral_free:
                    F1[0, 1, 1] = 1.0; F1[0, 2, 2] = 1.0
                    th_new, d, status, it = point_update(Fa, F1, 0, dt, th_a, sw, sn, p, adiabatic, sig)
                    if status != ST_OK:
                        return status, k
                    its += 1
                else:
                    u0 = math.log(lt) + ratio * dla
                    F1[0, 1, 1] = math.exp(u0); F1[0, 2, 2] = F1[0, 1, 1]
                    th_new, d, status, it = point_update(Fa, F1, 0, dt, th_a, sw, sn, p, adiabatic, sig)
                    if status != ST_OK:
                        return status, k
                    r0 = sig[0, 1, 1]
                    its += 1
                    tol = max(rtol * abs(sig[0, 0, 0]), atol)
                    if abs(r0) > tol:
                        du = 1e-7 if abs(dla) < 1e-4 else 1e-3 * abs(dla)
                        u1 = u0 + du
                        conv = False
                        while its < max_iter * nsub:
                            F1[0, 1, 1] = math.exp(u1); F1[0, 2, 2] = F1[0, 1, 1]
                            th_new, d, status, it = point_update(Fa, F1, 0, dt, th_a, sw, sn, p, adiabatic, sig)
                            if status != ST_OK:
                                return status, k
                            r1 = sig[0, 1, 1]
                            its += 1
                            tol = max(rtol * abs(sig[0, 0, 0]), atol)
                            if abs(r1) <= tol:
                                conv = True
                                break
                            if r1 == r0:
                                break
                            u2 = u1 - r1 * (u1 - u0) / (r1 - r0)
                            u0 = u1; r0 = r1; u1 = u2
                        if not conv:
                            ok = False
                            break
                    if abs(dla) > 1e-12:
                        rr = (math.log(F1[0, 1, 1]) - math.log(lt)) / dla
                        if rr <= 0.0 and rr >= -1.0:
                            ratio = rr
                lt = F1[0, 1, 1]
                la_prev = la
                th_a = th_new
                dtot += d
            if ok:
                done = True
            else:
                nsub *= 2
        if not done:
            return ST_DRIVER, k
        th = th_a
        for q in range(ns):
            st[0, q] = sn[0, q]
        Fn[0] = F1[0]
        out_F[k] = F1[0]
        out_sig[k] = sig[0]
        out_theta[k] = th
        out_state[k] = st[0]
        out_diss[k] = dtot
        out_iter[k] = its
    return ST_OK, n - 1


@nb.njit(cache=True, error_model="numpy")
def _mixed_eval(Fa, F1, dt, th, sa, p, adiabatic, tg, free_idx, n_free, sig, sb, r):
    th_new, d, status, it = point_update(Fa, F1, 0, dt, th, sa, sb, p, adiabatic, sig)
    for q in range(n_free):
        c = free_idx[q]
        r[q] = sig[0, c // 3, c % 3] - tg[c]
    return th_new, d, status


@nb.njit(cache=True, error_model="numpy")
def _mixed_newton(Fa, F1, dt, th, sa, p, adiabatic, tg, free_idx, n_free, rtol, atol, max_iter, sig, sb, r, rp,
                  Jac):
    """One backward-Euler increment of the mixed drivers from ``(Fa, th, sa)`` over ``dt``: Newton
    with a finite-difference Jacobian on the free components of ``F1`` (updated in place from its
    start) until ``|sigma_c - tg_c| <= max(rtol ||sigma||, atol)``.  ``r``, ``rp`` and ``Jac`` are work
    arrays.  On convergence ``sig`` and ``sb`` hold the stress and state at the converged ``F1``.
    Returns (status, theta, dissipation, iterations, kernel calls); status is the kernel's when an
    evaluation fails, ``ST_DRIVER`` when Newton does not converge in ``max_iter`` or its Jacobian is
    singular."""
    calls = 0
    iters = 0
    th1 = th
    d = 0.0
    for it in range(max_iter):
        th1, d, status = _mixed_eval(Fa, F1, dt, th, sa, p, adiabatic, tg, free_idx, n_free, sig, sb, r)
        calls += 1
        if status != ST_OK:
            return status, th1, d, iters, calls
        iters += 1
        nrm = 0.0
        for i in range(3):
            for j in range(3):
                nrm += sig[0, i, j] * sig[0, i, j]
        tol = max(rtol * math.sqrt(nrm), atol)
        rmax = 0.0
        for q in range(n_free):
            rmax = max(rmax, abs(r[q]))
        if rmax <= tol:
            return ST_OK, th1, d, iters, calls
        for q2 in range(n_free):
            c2 = free_idx[q2]
            i2 = c2 // 3
            j2 = c2 % 3
            h = 1e-7 * max(1.0, abs(F1[0, i2, j2]))
            F1[0, i2, j2] += h
            _mixed_eval(Fa, F1, dt, th, sa, p, adiabatic, tg, free_idx, n_free, sig, sb, rp)
            calls += 1
            F1[0, i2, j2] -= h
            for q in range(n_free):
                Jac[q, q2] = (rp[q] - r[q]) / h
        for q in range(n_free):
            rp[q] = -r[q]
        if not _gauss_solve(Jac, rp, n_free):
            return ST_DRIVER, th1, d, iters, calls
        for q in range(n_free):
            c = free_idx[q]
            F1[0, c // 3, c % 3] += rp[q]
    return ST_DRIVER, th1, d, iters, calls


@nb.njit(cache=True, error_model="numpy")
def drive_mixed(t, targets, ctrl, th0, st0, p, adiabatic, rtol, atol, max_iter,
                out_F, out_sig, out_theta, out_state, out_diss, out_iter):
    """General mixed driver: each of the 9 components ``c = 3 i + j`` is F-controlled (ctrl 0:
    ``F_ij = targets[k, c]``) or stress-controlled (ctrl 1: ``sigma_ij = targets[k, c]`` in Pa and
    F_ij is free).

    Free components are solved per increment by Newton with a finite-difference Jacobian
    to ``|sigma_c - target_c| <= max(rtol ||sigma||, atol)``.  On failure the increment is split into
    2, 4, ..., 32 sub-increments.  Returns (status, step); status 8: the Newton on the free
    components failed.
    """
    n = t.shape[0]
    ns = st0.shape[0]
    free_idx = np.empty(9, dtype=np.int64)
    n_free = 0
    for c in range(9):
        if ctrl[c] == 1:
            free_idx[n_free] = c
            n_free += 1
    Fn = np.zeros((1, 3, 3))
    for i in range(3):
        Fn[0, i, i] = 1.0
    for c in range(9):
        if ctrl[c] == 0:
            Fn[0, c // 3, c % 3] = targets[0, c]
    st = np.empty((1, ns))
    for q in range(ns):
        st[0, q] = st0[q]
    sa = np.empty((1, ns))
    sb = np.empty((1, ns))
    sig = np.zeros((1, 3, 3))
    th = th0
    out_F[0] = Fn[0]
    out_sig[0] = sig[0]
    out_theta[0] = th
    out_state[0] = st[0]
    out_diss[0] = 0.0
    out_iter[0] = 0
    Jac = np.zeros((9, 9))
    r = np.empty(9)
    rp = np.empty(9)
    F1 = np.zeros((1, 3, 3))
    Fa = np.zeros((1, 3, 3))
    tg = np.empty(9)
    dF_prev = np.zeros(9)
    status = ST_OK
    for k in range(1, n):
        nsub = 1
        done = False
        while nsub <= 32 and not done:
            Fa[0] = Fn[0]
            for q in range(ns):
                sa[0, q] = st[0, q]
            tha = th
            dtot = 0.0
            ok = True
            it_tot = 0
            for sub in range(nsub):
                a1 = (sub + 1.0) / nsub
                dt = (t[k] - t[k - 1]) / nsub
                for c in range(9):
                    tg[c] = targets[k - 1, c] + a1 * (targets[k, c] - targets[k - 1, c])
                for c in range(9):
                    i = c // 3; j = c % 3
                    if ctrl[c] == 0:
                        F1[0, i, j] = tg[c]
                    else:
                        F1[0, i, j] = Fa[0, i, j] + dF_prev[c] / nsub
                status, th_new, d, its, calls = _mixed_newton(Fa, F1, dt, tha, sa, p, adiabatic, tg, free_idx, n_free,
                                                              rtol, atol, max_iter, sig, sb, r, rp, Jac)
                it_tot += its
                if status != ST_OK:
                    ok = False
                    break
                dtot += d
                tha = th_new
                for q in range(ns):
                    sa[0, q] = sb[0, q]
                Fa[0] = F1[0]
            if ok:
                done = True
            else:
                nsub *= 2
        if not done:
            if status != ST_OK:
                return status, k
            return ST_DRIVER, k
        for c in range(9):
            dF_prev[c] = Fa[0, c // 3, c % 3] - Fn[0, c // 3, c % 3]
        Fn[0] = Fa[0]
        th = tha
        for q in range(ns):
            st[0, q] = sa[0, q]
        out_F[k] = Fn[0]
        out_sig[k] = sig[0]
        out_theta[k] = th
        out_state[k] = st[0]
        out_diss[k] = dtot
        out_iter[k] = it_tot
    return ST_OK, n - 1


# ---------------------------------------------------------------------------------------------
# Error-controlled drivers.  One loop (``_drive_adaptive``) for uniaxial stress/strain (``ctrl``
# None) and the mixed driver (``ctrl`` the 9 controls); ``drive_uniaxial_adaptive`` /
# ``drive_mixed_adaptive`` are its entries.  ``ctrl is None`` is resolved when numba compiles an
# entry (dead-branch pruning), so each entry compiles only its own free-component solver.  The method (docs/drivers.md, "Error control"):
#
# * each step of size h is integrated three times with the kernel's backward-Euler update: once
#   over h (Y1) and twice over h/2 (Ym at mid-step, Y2 at the end);
# * error estimate: ``max_ij |sigma(Y2) - sigma(Y1)|`` (the first-order error of Y2); the step is
#   accepted when it is <= ``C_LOC * err_rtol * S``, S the largest |sigma_ij| reached so far;
#   next step h (tol/err)^(1/2) x 0.9, within [0.2 h, 4 h];
# * the accepted end state is the local Richardson extrapolation Ye = 2 Y2 - Y1 (second order,
#   L-stable: extrapolated backward Euler), with Fp renormalised to det 1, unless that would make
#   w_p (the dissipation), eps_p or theta non-monotone in a step where the three solves are
#   monotone, det Fp <= 0 or a value non-finite (then Y2, first order; see ``_richardson``);
# * steps do not stop at output rows: rows inside a step are the quadratic through Yn, the
#   corrected midpoint Yc = Ym - (Y1 - Y2)/2 and Ye (dense output, O(h^3)); its error is estimated
#   from the jump of dsigma/dt between the previous step's end and this step's start, and
#   controlled with the same tolerance;
# * steps stop at breakpoints (rows where the prescribed path changes slope); the first step after
#   a breakpoint (and the first of the run) has no slope for the dense-output estimate and ends at
#   or before the next row;
# * a failed kernel call or free-component Newton rejects the step (h / 4), the sub-stepping
#   fallback; after 40 rejections in a row, or h below 1e-14 of the run, the status is returned;
# * a network within LOCK_GUARD of its locking stretch stops the run (see LOCK_GUARD).
#
# Flat row vector: F (0..8, row-major), sigma (9..17), theta (18), state (19..).

Y_F = 0
Y_SIG = 9
Y_TH = 18
Y_ST = 19
#: driver-private statuses (messages in bcpmat.drivers): the error control could not meet the
#: tolerance (or needed more than 10000 + 20 n_rows steps); network N / I within LOCK_GUARD of its
#: locking stretch
ST_ERRCTL = 100
ST_NEAR_LOCK_N = 101
ST_NEAR_LOCK_I = 102
#: chain stretch / locking stretch at which the error-controlled drivers stop: closer to locking the
#: network's stress diverges, the step size with it, and the free components of uniaxial stress
#: can follow a branch of collapsing or exploding volume (J = 0.16 or 73 in the tests) that is no
#: physical answer (the fixed-increment drivers stop only when an increment overshoots the stretch)
LOCK_GUARD = 0.999
#: local tolerance as a fraction of the requested accuracy, and weight of the dense-output estimate
#: (chosen from benchmarks/bench_drivers.py: on its 120 curves the global error stays a factor >= 3
#: below err_rtol; 0.5 would save ~20 % of the steps at ~1.6x the error)
C_LOC = 0.3
C_DENSE = 0.3
#: the local tolerance is never below EQ_FLOOR x the absolute tolerance ``atol`` [Pa] of the free and
#: controlled components' Newton solves (eq_atol, 1e-3 Pa by default): below it the three solves
#: differ by their own convergence tolerance, not by the time-stepping error, and a run whose first
#: row is at a tiny strain (stresses ~1e-3 Pa, e.g. a curve's first point at strain 1e-12) rejected
#: every step.  It only matters while every stress is below EQ_FLOOR atol / (C_LOC err_rtol), ~300 Pa
EQ_FLOOR = 100.0


@nb.njit(cache=True, error_model="numpy")
def _be_uniaxial(Yn, la1, lt_guess, dt, p, adiabatic, lateral_free, rtol, atol, max_iter, slope, Y1,
                 Fa, F1, sa, sb, sig):
    """One backward-Euler increment of uniaxial stress (``lateral_free``) or strain from the row
    ``Yn`` to the axial stretch ``la1`` over ``dt``; the lateral stretch starts from ``lt_guess``
    (secant-Newton on ln lam_t, first step with the slope ``slope`` of the previous solve).
    Writes the row ``Y1``; returns (status, kernel calls, slope d sigma_22 / d ln lam_t)."""
    ns = sa.shape[1]
    for q in range(ns):
        sa[0, q] = Yn[Y_ST + q]
    th = Yn[Y_TH]
    for i in range(3):
        for j in range(3):
            Fa[0, i, j] = Yn[Y_F + 3 * i + j]
            F1[0, i, j] = 0.0
    F1[0, 0, 0] = la1
    if not lateral_free:
        F1[0, 1, 1] = 1.0
        F1[0, 2, 2] = 1.0
        th1, d, status, it = point_update(Fa, F1, 0, dt, th, sa, sb, p, adiabatic, sig)
        calls = 1
        if status != ST_OK:
            return status, calls, slope
    else:
        u0 = math.log(lt_guess)
        F1[0, 1, 1] = lt_guess
        F1[0, 2, 2] = lt_guess
        th1, d, status, it = point_update(Fa, F1, 0, dt, th, sa, sb, p, adiabatic, sig)
        calls = 1
        if status != ST_OK:
            return status, calls, slope
        r0 = sig[0, 1, 1]
        tol = max(rtol * abs(sig[0, 0, 0]), atol)
        if abs(r0) > tol:
            u1 = u0 - r0 / slope if slope > 0.0 else u0 + 1e-7
            conv = False
            while calls < max_iter:
                F1[0, 1, 1] = math.exp(u1)
                F1[0, 2, 2] = F1[0, 1, 1]
                th1, d, status, it = point_update(Fa, F1, 0, dt, th, sa, sb, p, adiabatic, sig)
                calls += 1
                if status != ST_OK:
                    return status, calls, slope
                r1 = sig[0, 1, 1]
                if r1 != r0 and u1 != u0:
                    sl = (r1 - r0) / (u1 - u0)
                    if sl > 0.0:
                        slope = sl
                tol = max(rtol * abs(sig[0, 0, 0]), atol)
                if abs(r1) <= tol:
                    conv = True
                    break
                if r1 == r0:
                    break
                u2 = u1 - r1 * (u1 - u0) / (r1 - r0)
                u0 = u1
                r0 = r1
                u1 = u2
            if not conv:
                return ST_DRIVER, calls, slope
    for i in range(3):
        for j in range(3):
            Y1[Y_F + 3 * i + j] = F1[0, i, j]
            Y1[Y_SIG + 3 * i + j] = sig[0, i, j]
    Y1[Y_TH] = th1
    for q in range(ns):
        Y1[Y_ST + q] = sb[0, q]
    return ST_OK, calls, slope


@nb.njit(cache=True, error_model="numpy")
def _gauss_solve(A, b, n):
    """Solve ``A[:n, :n] x = b[:n]`` in place (x in ``b``, ``A`` overwritten) by Gaussian elimination
    with partial pivoting; False when singular.  (np.linalg.solve would double the compile time.)"""
    for k in range(n):
        piv = k
        for i in range(k + 1, n):
            if abs(A[i, k]) > abs(A[piv, k]):
                piv = i
        if not abs(A[piv, k]) > 0.0:
            return False
        if piv != k:
            for j in range(n):
                A[k, j], A[piv, j] = A[piv, j], A[k, j]
            b[k], b[piv] = b[piv], b[k]
        for i in range(k + 1, n):
            f = A[i, k] / A[k, k]
            for j in range(k, n):
                A[i, j] -= f * A[k, j]
            b[i] -= f * b[k]
    for k in range(n - 1, -1, -1):
        x = b[k]
        for j in range(k + 1, n):
            x -= A[k, j] * b[j]
        b[k] = x / A[k, k]
    return True


@nb.njit(cache=True, error_model="numpy")
def _be_mixed(Yn, tg, Fguess, ctrl, free_idx, n_free, dt, p, adiabatic, rtol, atol, max_iter, Y1,
              Fa, F1, sa, sb, sig, r, rp, Jac):
    """One backward-Euler increment of the mixed driver from the row ``Yn`` to the targets ``tg``
    (9 values: F_ij or sigma_ij [Pa] by ``ctrl``) over ``dt``; the free F components start from
    ``Fguess`` (``_mixed_newton``; ``r``, ``rp`` and ``Jac`` are work arrays).
    Writes the row ``Y1``; returns (status, kernel calls)."""
    ns = sa.shape[1]
    for q in range(ns):
        sa[0, q] = Yn[Y_ST + q]
    th = Yn[Y_TH]
    for c in range(9):
        i = c // 3
        j = c % 3
        Fa[0, i, j] = Yn[Y_F + c]
        F1[0, i, j] = tg[c] if ctrl[c] == 0 else Fguess[c]
    status, th1, d, its, calls = _mixed_newton(Fa, F1, dt, th, sa, p, adiabatic, tg, free_idx, n_free, rtol, atol,
                                               max_iter, sig, sb, r, rp, Jac)
    if status != ST_OK:
        return status, calls
    # the last evaluation (at the converged F) left sigma, state and theta of F1
    for i in range(3):
        for j in range(3):
            Y1[Y_F + 3 * i + j] = F1[0, i, j]
            Y1[Y_SIG + 3 * i + j] = sig[0, i, j]
    Y1[Y_TH] = th1
    for q in range(ns):
        Y1[Y_ST + q] = sb[0, q]
    return ST_OK, calls


@nb.njit(cache=True, error_model="numpy")
def _unit_det_fp(Y):
    """Scale the Fp block of the row ``Y`` to det Fp = 1; False when det Fp <= 0."""
    a0 = Y[Y_ST]; a1 = Y[Y_ST + 1]; a2 = Y[Y_ST + 2]
    a3 = Y[Y_ST + 3]; a4 = Y[Y_ST + 4]; a5 = Y[Y_ST + 5]
    a6 = Y[Y_ST + 6]; a7 = Y[Y_ST + 7]; a8 = Y[Y_ST + 8]
    det = a0 * (a4 * a8 - a5 * a7) - a1 * (a3 * a8 - a5 * a6) + a2 * (a3 * a7 - a4 * a6)
    if not det > 0.0:
        return False
    f = det ** (-1.0 / 3.0)
    for q in range(9):
        Y[Y_ST + q] *= f
    return True


@nb.njit(cache=True, error_model="numpy")
def _richardson(Yn, Y1, Ym, Y2, Ye, Yc):
    """End state Ye = 2 Y2 - Y1 and corrected midpoint Yc = Ym - (Y1 - Y2)/2 (local Richardson
    extrapolation of backward Euler).  gdot_p is extrapolated in its logarithm, theta_init and the
    effects' state columns are taken from Y2/Ym.  Falls back to Ye = Y2, Yc = Ym (returns False) when
    the extrapolation would make w_p (the dissipation), eps_p or theta non-monotone in a step where
    the three solves are monotone, det Fp <= 0, or a value non-finite."""
    ny = Yn.shape[0]
    ok = True
    for q in range(ny):
        Ye[q] = 2.0 * Y2[q] - Y1[q]
        Yc[q] = Ym[q] - 0.5 * (Y1[q] - Y2[q])
        if not (math.isfinite(Ye[q]) and math.isfinite(Yc[q])):
            ok = False
    # w_p, eps_p and theta: monotone where all three solves are, so their extrapolation must be too
    for q in (Y_ST + S_WP, Y_ST + S_EPSP, Y_TH):
        if Ym[q] >= Yn[q] and Y2[q] >= Ym[q] and Y1[q] >= Yn[q]:
            if not (Ye[q] >= Yc[q] and Yc[q] >= Yn[q]):
                ok = False
        elif Ym[q] <= Yn[q] and Y2[q] <= Ym[q] and Y1[q] <= Yn[q]:
            if not (Ye[q] <= Yc[q] and Yc[q] <= Yn[q]):
                ok = False
    if ok:
        ok = _unit_det_fp(Ye) and _unit_det_fp(Yc)
    if ok:
        g = Y_ST + S_GDOT
        if Y1[g] > 0.0 and Y2[g] > 0.0 and Ym[g] > 0.0:
            ratio = math.sqrt(Y2[g] / Y1[g])
            Ye[g] = Y2[g] * ratio * ratio
            Yc[g] = Ym[g] * ratio
        else:
            Ye[g] = Y2[g]
            Yc[g] = Ym[g]
        Ye[Y_ST + S_THINIT] = Y2[Y_ST + S_THINIT]
        Yc[Y_ST + S_THINIT] = Ym[Y_ST + S_THINIT]
        for q in range(Y_ST + N_SBASE, ny):
            Ye[q] = Y2[q]
            Yc[q] = Ym[q]
    else:
        for q in range(ny):
            Ye[q] = Y2[q]
            Yc[q] = Ym[q]
    return ok


@nb.njit(cache=True, error_model="numpy")
def _drive_adaptive(t, targets, ctrl, brk, lateral_free, th0, st0, p, adiabatic, rtol, atol, max_iter,
                    err_rtol, out_F, out_sig, out_theta, out_state, out_diss, out_iter, out_nsub):
    """Error-controlled driver loop (see the section comment above).  ``ctrl`` None: uniaxial,
    ``targets[:, 0]`` the axial true strain; else mixed, ``targets`` the 9 components by ``ctrl``.
    ``brk[k]``: the path changes slope at row k (steps stop there; the last row is one).
    Returns (status, row)."""
    n = t.shape[0]
    ns = st0.shape[0]
    ny = Y_ST + ns
    Fa = np.zeros((1, 3, 3))
    F1 = np.zeros((1, 3, 3))
    sig = np.zeros((1, 3, 3))
    sa = np.empty((1, ns))
    sb = np.empty((1, ns))
    Yn = np.zeros(ny)
    Y1 = np.zeros(ny)
    Ym = np.zeros(ny)
    Y2 = np.zeros(ny)
    Ye = np.zeros(ny)
    Yc = np.zeros(ny)
    Yr = np.zeros(ny)
    yd = np.zeros(ny)
    vF = np.zeros(9)
    tg_m = np.empty(9)
    tg_b = np.empty(9)
    Fg = np.empty(9)
    r = np.empty(9)
    rp = np.empty(9)
    Jac = np.zeros((9, 9))
    free_idx = np.empty(9, dtype=np.int64)
    n_free = 0
    if ctrl is not None:
        for c in range(9):
            if ctrl[c] == 1:
                free_idx[n_free] = c
                n_free += 1
    for i in range(3):
        Yn[Y_F + 4 * i] = 1.0
    if ctrl is not None:
        for c in range(9):
            if ctrl[c] == 0:
                Yn[Y_F + c] = targets[0, c]
    Yn[Y_TH] = th0
    for q in range(ns):
        Yn[Y_ST + q] = st0[q]
    for i in range(3):
        for j in range(3):
            out_F[0, i, j] = Yn[Y_F + 3 * i + j]
            out_sig[0, i, j] = 0.0
    out_theta[0] = th0
    for q in range(ns):
        out_state[0, q] = st0[q]
    out_diss[0] = 0.0
    for k in range(n):
        out_iter[k] = 0
        out_nsub[k] = 0
    span = t[n - 1] - t[0]
    ratio = -0.45    # d ln(lam_t) / d ln(lam_a) of the last step (uniaxial predictor)
    slope = 0.0      # d sigma_22 / d ln(lam_t) of the last lateral solve
    peak = 0.0
    have_slope = False
    tc = t[0]
    h = 1e-4 * span
    kn = 1           # next row to write
    nrej = 0
    nsteps = 0
    max_steps = 10000 + 20 * n
    while kn < n:
        kb = kn
        while not brk[kb]:
            kb += 1
        ka = kn - 1
        t_end = t[kb]
        hh = h
        if not have_slope:
            # no slope for the dense-output estimate: the step ends at or before the next row
            hh = min(hh, t[kn] - tc)
        last = False
        if tc + 1.05 * hh >= t_end:
            hh = t_end - tc
            last = True
        cut = hh < h
        tb = t_end if last else tc + hh
        tm = tc + 0.5 * hh
        kr = kn          # the row whose interval holds the end of this step (counters)
        while t[kr] < tb:
            kr += 1
        fb = 1.0 if last else (tb - t[ka]) / (t[kb] - t[ka])
        fm = (tm - t[ka]) / (t[kb] - t[ka])
        # ---- three backward-Euler solves: h, h/2, h/2
        if ctrl is None:
            eb = targets[ka, 0] + fb * (targets[kb, 0] - targets[ka, 0])
            em = targets[ka, 0] + fm * (targets[kb, 0] - targets[ka, 0])
            la_n = Yn[Y_F]
            lt_n = Yn[Y_F + 4]
            dl_b = eb - math.log(la_n)
            dl_m = em - math.log(la_n)
            st, c, slope = _be_uniaxial(Yn, math.exp(eb), lt_n * math.exp(ratio * dl_b), hh, p, adiabatic,
                                        lateral_free, rtol, atol, max_iter, slope, Y1, Fa, F1, sa, sb, sig)
            out_iter[kr] += c
            if st == ST_OK:
                st, c, slope = _be_uniaxial(Yn, math.exp(em), lt_n * math.exp(ratio * dl_m), 0.5 * hh, p,
                                            adiabatic, lateral_free, rtol, atol, max_iter, slope, Ym, Fa, F1,
                                            sa, sb, sig)
                out_iter[kr] += c
                if st == ST_OK:
                    st, c, slope = _be_uniaxial(Ym, math.exp(eb), Y1[Y_F + 4], 0.5 * hh, p, adiabatic,
                                                lateral_free, rtol, atol, max_iter, slope, Y2, Fa, F1, sa, sb, sig)
                    out_iter[kr] += c
        else:
            for c in range(9):
                tg_b[c] = targets[ka, c] + fb * (targets[kb, c] - targets[ka, c])
                tg_m[c] = targets[ka, c] + fm * (targets[kb, c] - targets[ka, c])
                Fg[c] = Yn[Y_F + c] + vF[c] * hh
            st, c = _be_mixed(Yn, tg_b, Fg, ctrl, free_idx, n_free, hh, p, adiabatic, rtol, atol, max_iter, Y1,
                              Fa, F1, sa, sb, sig, r, rp, Jac)
            out_iter[kr] += c
            if st == ST_OK:
                for c in range(9):
                    Fg[c] = Yn[Y_F + c] + vF[c] * 0.5 * hh
                st, c = _be_mixed(Yn, tg_m, Fg, ctrl, free_idx, n_free, 0.5 * hh, p, adiabatic, rtol, atol,
                                  max_iter, Ym, Fa, F1, sa, sb, sig, r, rp, Jac)
                out_iter[kr] += c
                if st == ST_OK:
                    for c in range(9):
                        Fg[c] = Y1[Y_F + c]
                    st, c = _be_mixed(Ym, tg_b, Fg, ctrl, free_idx, n_free, 0.5 * hh, p, adiabatic, rtol, atol,
                                      max_iter, Y2, Fa, F1, sa, sb, sig, r, rp, Jac)
                    out_iter[kr] += c
        if st != ST_OK:
            # sub-stepping fallback: a failed kernel call or free-component Newton shrinks the step
            nrej += 1
            h = 0.25 * hh
            if h < 1e-14 * span or nrej > 40:
                return st, kr
            continue
        # ---- error estimates
        _richardson(Yn, Y1, Ym, Y2, Ye, Yc)
        err_d = 0.0
        smax = 0.0
        for q in range(Y_SIG, Y_SIG + 9):
            err_d = max(err_d, abs(Y2[q] - Y1[q]))
            smax = max(smax, abs(Ye[q]))
        err_i = 0.0
        if have_slope:
            for q in range(Y_SIG, Y_SIG + 9):
                err_i = max(err_i, abs(-3.0 * Yn[q] + 4.0 * Yc[q] - Ye[q] - hh * yd[q]))
            err_i *= C_DENSE
        tol = max(C_LOC * err_rtol * max(peak, smax, 1.0), EQ_FLOOR * atol)
        if not (math.isfinite(err_d) and math.isfinite(err_i)):
            nrej += 1
            h = 0.25 * hh
            if h < 1e-14 * span or nrej > 40:
                return ST_ERRCTL, kr
            continue
        fac = 4.0
        if err_d > 0.0:
            fac = min(fac, 0.9 * math.sqrt(tol / err_d))
        if err_i > 0.0:
            fac = min(fac, 0.9 * (tol / err_i) ** (1.0 / 3.0))
        fac = max(fac, 0.2)
        if err_d > tol or err_i > tol:
            nrej += 1
            h = hh * min(fac, 0.9)
            if h < 1e-14 * span or nrej > 40:
                return ST_ERRCTL, kr
            continue
        # ---- accepted: rows in (tc, tb], quadratic dense output between the step's states
        nrej = 0
        nsteps += 1
        if nsteps > max_steps:
            return ST_ERRCTL, kr
        for Y in (Y1, Y2, Ye):
            if Y[Y_ST + S_CHAIN_N] >= LOCK_GUARD:
                return ST_NEAR_LOCK_N, kr
            if Y[Y_ST + S_CHAIN_I] >= LOCK_GUARD:
                return ST_NEAR_LOCK_I, kr
        while kn < n and t[kn] <= tb:
            if kn == kb and last:
                for q in range(ny):
                    Yr[q] = Ye[q]
            else:
                th_ = (t[kn] - tc) / hh
                l1 = 4.0 * th_ * (1.0 - th_)
                l2 = th_ * (2.0 * th_ - 1.0)
                for q in range(ny):
                    # = (1 - l1 - l2) Yn + l1 Yc + l2 Ye, exact for a constant (isothermal theta)
                    Yr[q] = Yn[q] + l1 * (Yc[q] - Yn[q]) + l2 * (Ye[q] - Yn[q])
                # w_p, eps_p, theta monotone through the step's three states: a quadratic that is not
                # (its slope changes sign in the step) is replaced by the two chords
                for q in (Y_ST + S_WP, Y_ST + S_EPSP, Y_TH):
                    a = Yc[q] - Yn[q]
                    b = Ye[q] - Yc[q]
                    if a * b >= 0.0 and (3.0 * a - b) * (3.0 * b - a) < 0.0:
                        if th_ <= 0.5:
                            Yr[q] = Yn[q] + 2.0 * th_ * a
                        else:
                            Yr[q] = Yc[q] + (2.0 * th_ - 1.0) * b
                _unit_det_fp(Yr)
                # the prescribed components exactly as prescribed
                if ctrl is None:
                    Yr[Y_F] = math.exp(targets[kn, 0])
                    if not lateral_free:
                        Yr[Y_F + 4] = 1.0
                        Yr[Y_F + 8] = 1.0
                else:
                    for c in range(9):
                        if ctrl[c] == 0:
                            Yr[Y_F + c] = targets[kn, c]
            for i in range(3):
                for j in range(3):
                    out_F[kn, i, j] = Yr[Y_F + 3 * i + j]
                    out_sig[kn, i, j] = Yr[Y_SIG + 3 * i + j]
            out_theta[kn] = Yr[Y_TH]
            for q in range(ns):
                out_state[kn, q] = Yr[Y_ST + q]
            out_diss[kn] = out_state[kn, S_WP] - out_state[kn - 1, S_WP]
            kn += 1
        out_nsub[kr] += 1
        for q in range(ny):
            yd[q] = (Yn[q] - 4.0 * Yc[q] + 3.0 * Ye[q]) / hh
        if ctrl is None:
            if lateral_free and abs(dl_b) > 1e-12:
                rr = (math.log(Ye[Y_F + 4]) - math.log(lt_n)) / dl_b
                if rr <= 0.0 and rr >= -1.0:
                    ratio = rr
        else:
            for c in range(9):
                vF[c] = (Ye[Y_F + c] - Yn[Y_F + c]) / hh
        for q in range(ny):
            Yn[q] = Ye[q]
        have_slope = not last or kb == n - 1
        tc = tb
        peak = max(peak, smax)
        if cut and fac >= 1.0:
            h = max(h, hh * fac)   # a step cut short by a row or a breakpoint keeps its size
        else:
            h = hh * fac
    return ST_OK, n - 1


@nb.njit(cache=True, error_model="numpy")
def drive_uniaxial_adaptive(t, eps_axial, brk, lateral_free, th0, st0, p, adiabatic, rtol, atol, max_iter,
                            err_rtol, out_F, out_sig, out_theta, out_state, out_diss, out_iter, out_nsub):
    """Error-controlled ``drive_uniaxial``: the same load case and lateral tolerance, rows at the
    times ``t``; every row within ``err_rtol`` of the largest stress so far (see the section
    comment).  ``brk``: rows where the strain rate changes.  ``out_nsub``: accepted steps ending in
    each row's interval.  Returns (status, row)."""
    n = t.shape[0]
    targets = np.zeros((n, 9))
    for k in range(n):
        targets[k, 0] = eps_axial[k]
    return _drive_adaptive(t, targets, None, brk, lateral_free, th0, st0, p, adiabatic, rtol, atol, max_iter,
                           err_rtol, out_F, out_sig, out_theta, out_state, out_diss, out_iter, out_nsub)


@nb.njit(cache=True, error_model="numpy")
def drive_mixed_adaptive(t, targets, ctrl, brk, th0, st0, p, adiabatic, rtol, atol, max_iter, err_rtol,
                         out_F, out_sig, out_theta, out_state, out_diss, out_iter, out_nsub):
    """Error-controlled ``drive_mixed`` (same components, controls and Newton tolerance), rows at the
    times ``t``; see ``drive_uniaxial_adaptive``."""
    return _drive_adaptive(t, targets, ctrl, brk, False, th0, st0, p, adiabatic, rtol, atol, max_iter,
                           err_rtol, out_F, out_sig, out_theta, out_state, out_diss, out_iter, out_nsub)
