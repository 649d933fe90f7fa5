"""Formulas shared by the point kernel (``bcpmat._kernel_template``) and the block kernel
(``bcpmat._kernel_block``), so that each equation of the model is written once.

Inlined into both at numba-IR level (``inline="always"``); ``vectorisable`` (a constant at each
call site) picks ``bcpmat.vmath``'s exp (block kernel, SIMD loops) or libm's (point kernel).
"""
import math

import numba as nb

from bcpmat._kernel_layout import P_E1, P_E2, P_F1, P_F2, P_FTMIN, P_Q, P_TH0, THIRD
from bcpmat.vmath import vexp, vsqrt

_OPTS = dict(cache=True, error_model="numpy", inline="always")


@nb.njit(**_OPTS)
def f_eps(p, eps, vectorisable):
    """Yield evolution factor f_eps (eq. 7) and its derivative d f_eps / d eps_p."""
    f1 = p[P_F1]; e1 = p[P_E1]; f2 = p[P_F2]; e2 = p[P_E2]
    if vectorisable:
        x1 = vexp(-eps / e1)
        x2 = vexp(-eps / e2)
    else:
        x1 = math.exp(-eps / e1)
        x2 = math.exp(-eps / e2)
    f = 0.5 * (f1 + (1.0 - f1) * x1 + f2 + (1.0 - f2) * x2)
    df = -0.5 * ((1.0 - f1) / e1 * x1 + (1.0 - f2) / e2 * x2)
    return f, df


@nb.njit(**_OPTS)
def f_theta(p, theta):
    """Temperature factor f_theta (eq. 9), floored at f_theta_min; returns (f, df/dtheta)."""
    th0 = p[P_TH0]
    f = 1.0 + p[P_Q] * (theta - th0) / th0
    low = f < p[P_FTMIN]
    return (p[P_FTMIN] if low else f), (0.0 if low else p[P_Q] / th0)


@nb.njit(**_OPTS)
def eight_chain_dev(A, b0, b1, b2, lam2, lam, x, y, dy):
    """Principal deviatoric Cauchy stress of an eight-chain network (eq. 5) and its tangent.

    ``b_i = exp(2 e_i)`` from the deviatoric log strains e, ``lam2 = tr b/3``, ``lam = sqrt(lam2)``,
    ``x = lam/lam_L``, ``y = L^-1(x)``, ``dy = dy/dx``; ``s_i = A y/lam (b_i - lam^2)``.  Returns
    (tau = ||s||, (s0, s1, s2), ds/de as a 9-tuple ds_i/de_j).
    """
    ilam = 1.0 / lam
    C = A * y * ilam
    dC = A * ilam * ilam * (dy * x - y)       # = A (dy / (lam_L lam) - y / lam^2)
    q0 = b0 - lam2; q1 = b1 - lam2; q2 = b2 - lam2
    s0 = C * q0; s1 = C * q1; s2 = C * q2
    k = dC * ilam * THIRD
    t = C * (2.0 * THIRD)
    c0 = k * b0; c1 = k * b1; c2 = k * b2          # d(C)/de_j * (.) factors
    t0 = t * b0; t1 = t * b1; t2 = t * b2
    d = (c0 * q0 - t0 + 2.0 * C * b0, c1 * q0 - t1, c2 * q0 - t2,
         c0 * q1 - t0, c1 * q1 - t1 + 2.0 * C * b1, c2 * q1 - t2,
         c0 * q2 - t0, c1 * q2 - t1, c2 * q2 - t2 + 2.0 * C * b2)
    return vsqrt(s0 * s0 + s1 * s1 + s2 * s2), (s0, s1, s2), d
