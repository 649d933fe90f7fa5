"""Small compiled 3x3 tensor helpers on 9-tuples (row-major ``(a00, a01, a02, a10, ..., a22)``).

Tuples live in registers inside numba code: no array views, no allocation, no reference counting
in the kernel's hot path (an array view costs ~40 ns there, more than a whole 3x3 product).
"""
from __future__ import annotations

import math

import numba as nb
import numpy as np

from bcpmat.vmath import vacos, vsincos_third, vsqrt

__all__ = ["det3", "inv3", "mul3", "mul3_nt", "bordered_solve3", "q_diag_qt3", "sym_eig3", "sym_eigvals3", "load3", "sym_eig3_array"]

_OPTS = dict(cache=True, error_model="numpy", inline="always")
SQRT3 = math.sqrt(3.0)


@nb.njit(**_OPTS)
def load3(a, k):
    """9-tuple of the 3x3 block ``a[k]`` of an (N, 3, 3) array."""
    return (a[k, 0, 0], a[k, 0, 1], a[k, 0, 2], a[k, 1, 0], a[k, 1, 1], a[k, 1, 2], a[k, 2, 0], a[k, 2, 1], a[k, 2, 2])


@nb.njit(**_OPTS)
def det3(a):
    """Determinant of a 9-tuple matrix."""
    return (a[0] * (a[4] * a[8] - a[5] * a[7]) - a[1] * (a[3] * a[8] - a[5] * a[6])
            + a[2] * (a[3] * a[7] - a[4] * a[6]))


@nb.njit(**_OPTS)
def inv3(a):
    """(inverse, determinant) of a 9-tuple matrix (caller checks det > 0)."""
    d = det3(a)
    r = 1.0 / d
    return ((a[4] * a[8] - a[5] * a[7]) * r, (a[2] * a[7] - a[1] * a[8]) * r, (a[1] * a[5] - a[2] * a[4]) * r,
            (a[5] * a[6] - a[3] * a[8]) * r, (a[0] * a[8] - a[2] * a[6]) * r, (a[2] * a[3] - a[0] * a[5]) * r,
            (a[3] * a[7] - a[4] * a[6]) * r, (a[1] * a[6] - a[0] * a[7]) * r, (a[0] * a[4] - a[1] * a[3]) * r), d


@nb.njit(**_OPTS)
def mul3(a, b):
    """a @ b for 9-tuples."""
    return (a[0] * b[0] + a[1] * b[3] + a[2] * b[6], a[0] * b[1] + a[1] * b[4] + a[2] * b[7], a[0] * b[2] + a[1] * b[5] + a[2] * b[8],
            a[3] * b[0] + a[4] * b[3] + a[5] * b[6], a[3] * b[1] + a[4] * b[4] + a[5] * b[7], a[3] * b[2] + a[4] * b[5] + a[5] * b[8],
            a[6] * b[0] + a[7] * b[3] + a[8] * b[6], a[6] * b[1] + a[7] * b[4] + a[8] * b[7], a[6] * b[2] + a[7] * b[5] + a[8] * b[8])


@nb.njit(**_OPTS)
def mul3_nt(a, b):
    """a @ b.T for 9-tuples."""
    return (a[0] * b[0] + a[1] * b[1] + a[2] * b[2], a[0] * b[3] + a[1] * b[4] + a[2] * b[5], a[0] * b[6] + a[1] * b[7] + a[2] * b[8],
            a[3] * b[0] + a[4] * b[1] + a[5] * b[2], a[3] * b[3] + a[4] * b[4] + a[5] * b[5], a[3] * b[6] + a[4] * b[7] + a[5] * b[8],
            a[6] * b[0] + a[7] * b[1] + a[8] * b[2], a[6] * b[3] + a[7] * b[4] + a[8] * b[5], a[6] * b[6] + a[7] * b[7] + a[8] * b[8])


@nb.njit(**_OPTS)
def q_diag_qt3(Q, d0, d1, d2):
    """``Q diag(d0, d1, d2) Q^T`` for a 9-tuple Q (an isotropic tensor function from its
    eigenvalues, e.g. exp(dt Dp) or a stress from its principal values)."""
    return (Q[0] * d0 * Q[0] + Q[1] * d1 * Q[1] + Q[2] * d2 * Q[2],
            Q[0] * d0 * Q[3] + Q[1] * d1 * Q[4] + Q[2] * d2 * Q[5],
            Q[0] * d0 * Q[6] + Q[1] * d1 * Q[7] + Q[2] * d2 * Q[8],
            Q[3] * d0 * Q[0] + Q[4] * d1 * Q[1] + Q[5] * d2 * Q[2],
            Q[3] * d0 * Q[3] + Q[4] * d1 * Q[4] + Q[5] * d2 * Q[5],
            Q[3] * d0 * Q[6] + Q[4] * d1 * Q[7] + Q[5] * d2 * Q[8],
            Q[6] * d0 * Q[0] + Q[7] * d1 * Q[1] + Q[8] * d2 * Q[2],
            Q[6] * d0 * Q[3] + Q[7] * d1 * Q[4] + Q[8] * d2 * Q[5],
            Q[6] * d0 * Q[6] + Q[7] * d1 * Q[7] + Q[8] * d2 * Q[8])


@nb.njit(**_OPTS)
def bordered_solve3(Ai, r0, r1, r2, c0, c1, c2, d0, d1, d2, k, r4):
    """Solve the bordered 4x4 system ``[[A, c], [d^T, k]] [u; dx] = [r; r4]`` given ``A^-1`` (9-tuple)
    by the Schur complement ``s = k - d^T A^-1 c``: ``dx = (r4 - d^T A^-1 r) / s``,
    ``u = A^-1 r - A^-1 c dx``.  Returns (u0, u1, u2, dx, s); the caller checks ``s != 0``."""
    a0 = Ai[0] * r0 + Ai[1] * r1 + Ai[2] * r2
    a1 = Ai[3] * r0 + Ai[4] * r1 + Ai[5] * r2
    a2 = Ai[6] * r0 + Ai[7] * r1 + Ai[8] * r2
    v0 = Ai[0] * c0 + Ai[1] * c1 + Ai[2] * c2
    v1 = Ai[3] * c0 + Ai[4] * c1 + Ai[5] * c2
    v2 = Ai[6] * c0 + Ai[7] * c1 + Ai[8] * c2
    s = k - (d0 * v0 + d1 * v1 + d2 * v2)
    dx = (r4 - (d0 * a0 + d1 * a1 + d2 * a2)) / s
    return a0 - v0 * dx, a1 - v1 * dx, a2 - v2 * dx, dx, s


@nb.njit(**_OPTS)
def _trig_roots(a, vectorisable):
    """(degenerate, largest, middle, smallest) eigenvalue of a symmetric 9-tuple by the
    trigonometric (Cardano) solution; ``degenerate`` (all three equal to round-off) returns the
    diagonal as the roots.  Shared by ``sym_eig3`` and ``sym_eigvals3``.  ``vectorisable`` (a
    compile-time constant at each call site): acos, sin and cos from ``bcpmat.vmath`` (plain
    arithmetic, for the block kernel's SIMD loops) instead of libm (shorter latency, for the point
    kernel); both agree to a few ulp."""
    a00 = a[0]; a11 = a[4]; a22 = a[8]
    a01 = 0.5 * (a[1] + a[3]); a02 = 0.5 * (a[2] + a[6]); a12 = 0.5 * (a[5] + a[7])
    q = (a00 + a11 + a22) / 3.0
    b00 = a00 - q; b11 = a11 - q; b22 = a22 - q
    off2 = a01 * a01 + a02 * a02 + a12 * a12
    p2 = (b00 * b00 + b11 * b11 + b22 * b22 + 2.0 * off2) / 6.0
    scale = abs(a00) + abs(a11) + abs(a22) + vsqrt(off2) + 1e-300
    if p2 <= (1e-15 * scale) * (1e-15 * scale):
        return True, a00, a11, a22
    pp = vsqrt(p2)
    detb = (b00 * (b11 * b22 - a12 * a12) - a01 * (a01 * b22 - a12 * a02) + a02 * (a01 * a12 - b11 * a02))
    r = detb / (2.0 * pp * pp * pp)
    # clamp to [-1, 1] (round-off); a NaN (pp^3 overflow) stays NaN
    r = -1.0 if r < -1.0 else r
    r = 1.0 if r > 1.0 else r
    # cos(phi + 2 pi/3) = -(cos phi + sqrt(3) sin phi) / 2: sin and cos of one argument, phi in
    # [0, pi/3] (libm fuses them into one sincos)
    if vectorisable:
        phi = vacos(r) / 3.0
        s, c = vsincos_third(phi)
    else:
        phi = math.acos(r) / 3.0
        c = math.cos(phi)
        s = math.sin(phi)
    l1 = q + 2.0 * pp * c
    l3 = q - pp * (c + SQRT3 * s)
    return False, l1, 3.0 * q - l1 - l3, l3


@nb.njit(**_OPTS)
def sym_eig3(a, vectorisable=False):
    """Eigen-decomposition of a symmetric 3x3 9-tuple: returns (w0, w1, w2), Q (9-tuple, columns
    are eigenvectors), ``a = Q diag(w) Q^T``, Q orthonormal.

    Robust for repeated eigenvalues (the common case in uniaxial and virgin states): the most
    isolated eigenvalue is found analytically (trigonometric solution, accurate for the isolated
    root), its eigenvector by the largest cross product of two rows of ``a - lambda I`` and refined
    by the Rayleigh quotient; the other two come from an exact 2x2 rotation in the orthogonal plane.
    Where two eigenvalues nearly coincide the vectors in their plane are arbitrary but orthonormal,
    which leaves isotropic tensor functions ``Q diag(f(w)) Q^T`` accurate to machine precision.
    ``vectorisable``: see ``_trig_roots`` (True inside the block kernel).
    """
    a00 = a[0]; a11 = a[4]; a22 = a[8]
    a01 = 0.5 * (a[1] + a[3]); a02 = 0.5 * (a[2] + a[6]); a12 = 0.5 * (a[5] + a[7])
    degenerate, l1, l2, l3 = _trig_roots(a, vectorisable)
    if degenerate:
        return (a00, a11, a22), (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)
    lam = l1 if (l1 - l2) >= (l2 - l3) else l3             # most isolated
    r0x = a00 - lam; r0y = a01; r0z = a02
    r1x = a01; r1y = a11 - lam; r1z = a12
    r2x = a02; r2y = a12; r2z = a22 - lam
    c0x = r0y * r1z - r0z * r1y; c0y = r0z * r1x - r0x * r1z; c0z = r0x * r1y - r0y * r1x
    c1x = r0y * r2z - r0z * r2y; c1y = r0z * r2x - r0x * r2z; c1z = r0x * r2y - r0y * r2x
    c2x = r1y * r2z - r1z * r2y; c2y = r1z * r2x - r1x * r2z; c2z = r1x * r2y - r1y * r2x
    n0 = c0x * c0x + c0y * c0y + c0z * c0z
    n1 = c1x * c1x + c1y * c1y + c1z * c1z
    n2 = c2x * c2x + c2y * c2y + c2z * c2z
    if n0 >= n1 and n0 >= n2:
        ux = c0x; uy = c0y; uz = c0z; nn = n0
    elif n1 >= n2:
        ux = c1x; uy = c1y; uz = c1z; nn = n1
    else:
        ux = c2x; uy = c2y; uz = c2z; nn = n2
    inv = 1.0 / vsqrt(nn)
    ux *= inv; uy *= inv; uz *= inv
    if abs(ux) > 0.6:
        tx = -uy; ty = ux; tz = 0.0
    else:
        tx = 0.0; ty = -uz; tz = uy
    inv = 1.0 / vsqrt(tx * tx + ty * ty + tz * tz)
    e1x = tx * inv; e1y = ty * inv; e1z = tz * inv
    e2x = uy * e1z - uz * e1y; e2y = uz * e1x - ux * e1z; e2z = ux * e1y - uy * e1x
    au_x = a00 * ux + a01 * uy + a02 * uz; au_y = a01 * ux + a11 * uy + a12 * uz; au_z = a02 * ux + a12 * uy + a22 * uz
    lu = ux * au_x + uy * au_y + uz * au_z
    a1x = a00 * e1x + a01 * e1y + a02 * e1z; a1y = a01 * e1x + a11 * e1y + a12 * e1z; a1z = a02 * e1x + a12 * e1y + a22 * e1z
    a2x = a00 * e2x + a01 * e2y + a02 * e2z; a2y = a01 * e2x + a11 * e2y + a12 * e2z; a2z = a02 * e2x + a12 * e2y + a22 * e2z
    m11 = e1x * a1x + e1y * a1y + e1z * a1z
    m22 = e2x * a2x + e2y * a2y + e2z * a2z
    m12 = e1x * a2x + e1y * a2y + e1z * a2z
    if abs(m12) > 1e-300:
        th = (m22 - m11) / (2.0 * m12)
        t = math.copysign(1.0, th) / (abs(th) + vsqrt(th * th + 1.0))
        c = 1.0 / vsqrt(t * t + 1.0)
        s = t * c
    else:
        t = 0.0; c = 1.0; s = 0.0
    v1x = c * e1x - s * e2x; v1y = c * e1y - s * e2y; v1z = c * e1z - s * e2z
    v2x = s * e1x + c * e2x; v2y = s * e1y + c * e2y; v2z = s * e1z + c * e2z
    return (lu, m11 - t * m12, m22 + t * m12), (ux, v1x, v2x, uy, v1y, v2y, uz, v1z, v2z)


@nb.njit(**_OPTS)
def sym_eigvals3(a, vectorisable=False):
    """Eigenvalues (largest, middle, smallest) of a symmetric 3x3 9-tuple, without eigenvectors.

    Trigonometric (Cardano) solution as in ``sym_eig3``: the largest and smallest roots from the
    cosines, the middle one from the trace.  Used where only isotropic functions of the
    eigenvalues are needed (the equivalent plastic strain, eq. 8).  Accuracy: the most isolated
    eigenvalue and the trace to round-off; the two members of a (nearly) repeated pair can each be
    off by up to ~1e-8 of the deviator, in opposite directions (acos near +-1), so symmetric
    functions of the three such as eq. 8 stay exact to second order (``tests/bcpmat/test_tensor3.py``).
    Where the individual values of a pair matter use ``sym_eig3`` (Rayleigh quotient + 2x2 rotation).
    ``vectorisable``: see ``_trig_roots``.
    """
    _, l1, l2, l3 = _trig_roots(a, vectorisable)
    return l1, l2, l3


@nb.njit(cache=True)
def sym_eig3_array(a, vectorisable=False):
    """NumPy-facing wrapper: (w (3,), Q (3, 3)) of a symmetric (3, 3) array (for tests)."""
    t = (a[0, 0], a[0, 1], a[0, 2], a[1, 0], a[1, 1], a[1, 2], a[2, 0], a[2, 1], a[2, 2])
    w, q = sym_eig3(t, vectorisable)
    W = np.empty(3)
    Q = np.empty((3, 3))
    for i in range(3):
        W[i] = w[i]
        for j in range(3):
            Q[i, j] = q[3 * i + j]
    return W, Q
