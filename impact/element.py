"""Axisymmetric 4-node quadrilateral, one-point quadrature, Flanagan-Belytschko hourglass control,
linear + quadratic bulk viscosity and the element-wise stable time step (compiled kernels).

Conventions
-----------
* Coordinates (r, z); connectivity counter-clockwise in the (r, z) plane.
* Deformation gradient in compact axisymmetric form ``F5 = [F_rr, F_rz, F_zr, F_zz, F_tt]`` with
  ``F_ij = dx_i/dX_j`` and the hoop stretch ``F_tt = r/R`` evaluated at the element centroid.
* Cauchy stress in compact form ``s4 = [s_rr, s_zz, s_rz, s_tt]`` (Pa, tension positive).
* Volumes are full 2*pi revolutions (m^3); forces are the full ring forces (N), so masses and
  energies are those of the real 3-D bodies.

One-point rule: the centroid gradients ``b_I = dN_I/dx`` are exact element averages for the
bilinear quadrilateral (Flanagan and Belytschko 1981), det of the centroid Jacobian equals a/4.
Internal nodal force (per ring)::

    f_rI = V (s_rr b_rI + s_rz b_zI) + V s_tt N_I / r_c,   N_I(0) = 1/4
    f_zI = V (s_rz b_rI + s_zz b_zI),                    V = 2 pi r_c a

Hourglass control (total Lagrangian): the Flanagan-Belytschko vector computed on the reference
element, ``gamma_I = (h_I - (h.X_j) B_jI) / 4`` with ``h = (1, -1, 1, -1)``, is orthogonal to every
field linear in X, so homogeneous deformations and rigid motions produce no hourglass force at
any deformation.  Generalised hourglass displacement ``q_i = gamma . x_i`` and velocity
``qdot_i = gamma . v_i``; nodal force ``f_iI = -(k q_i + c qdot_i) gamma_I`` with
``k = alpha_s M V0 B0:B0`` (stiffness form, conservative, energy k q.q/2) and
``c = alpha_v rho0 c0 V0 sqrt(B0:B0)`` (viscous form).

Bulk viscosity (Abaqus/Explicit form): ``p_bv = b1 rho c L (-tr D) + rho (b2 L tr D)^2 [tr D < 0]``
added as ``-p_bv I`` to the Cauchy stress.

Stable time step of an element, including the hoop term near the axis: with the lumped mass
rho V/4 per node and the one-point stiffness V B^T D B (+ hourglass), the largest element
frequency obeys the rigorous bound (tr eps = g.u, |g|^2 = b:b + 1/(4 r_c^2))::

    omega^2 <= (4/rho) [ lam |g|^2 + mu Lambda + k_hg |gamma|^2 / V ],
    Lambda = Gershgorin bound of W^1/2 S W^1/2 = max(2 S_rr + sqrt2 |S_rz|, 2 S_zz + sqrt2 |S_rz|,
             S_rr + S_zz + 2 sqrt2 |S_rz|, 1/(2 r_c^2)),   S_ij = sum_I b_iI b_jI,
    dt_e = 2/omega * (sqrt(1 + xi^2) - xi),   xi = b1 - b2^2 (L_e / c_e) min(0, tr D),
    1/L_e^2 = b:b + 1/(4 r_c^2).

It is exact for a square (8 (lam + mu) / (rho h^2), the dilatational mode) and for the 1-D mode
of a slender rectangle, and never above the element's true limit (tests/impact).
"""
from __future__ import annotations

import types

import numpy as np
from numba import get_num_threads, njit, prange, set_num_threads

__all__ = [
    "reference_geometry",
    "hourglass_vectors",
    "compute_F",
    "element_forces",
    "element_forces_serial",
    "gather_forces",
    "gather_forces_serial",
    "node_incidence",
    "svk_stress",
    "STATUS_OK",
    "STATUS_INVERTED",
    "STATUS_NONFINITE",
]

STATUS_OK = 0
STATUS_INVERTED = 1
STATUS_NONFINITE = 2

TWO_PI = 2.0 * np.pi


@njit(cache=True)
def _centroid_gradients(x0r, x1r, x2r, x3r, x0z, x1z, x2z, x3z):
    """Area and centroid shape-function gradients (b_r[4], b_z[4]) of a quadrilateral."""
    a = 0.5 * ((x2r - x0r) * (x3z - x1z) - (x3r - x1r) * (x2z - x0z))
    inv = 0.5 / a if a != 0.0 else 0.0
    # tuples, not arrays: no heap allocation per element (3.5x in the single-threaded kernel)
    br = ((x1z - x3z) * inv, (x2z - x0z) * inv, (x3z - x1z) * inv, (x0z - x2z) * inv)
    bz = ((x3r - x1r) * inv, (x0r - x2r) * inv, (x1r - x3r) * inv, (x2r - x0r) * inv)
    return a, br, bz


@njit(cache=True)
def reference_geometry(X, conn):
    """Reference centroid gradients, areas, centroid radii and volumes.

    Returns
    -------
    B0 : (ne, 2, 4) dN_I/dX at the centroid (1/m)
    A0 : (ne,) area (m^2);  R0c : (ne,) centroid radius (m);  V0 : (ne,) 2 pi R0c A0 (m^3)
    """
    ne = conn.shape[0]
    B0 = np.empty((ne, 2, 4))
    A0 = np.empty(ne)
    R0c = np.empty(ne)
    V0 = np.empty(ne)
    for e in range(ne):
        n0, n1, n2, n3 = conn[e, 0], conn[e, 1], conn[e, 2], conn[e, 3]
        a, br, bz = _centroid_gradients(X[n0, 0], X[n1, 0], X[n2, 0], X[n3, 0],
                                        X[n0, 1], X[n1, 1], X[n2, 1], X[n3, 1])
        for i in range(4):
            B0[e, 0, i] = br[i]
            B0[e, 1, i] = bz[i]
        A0[e] = a
        rc = 0.25 * (X[n0, 0] + X[n1, 0] + X[n2, 0] + X[n3, 0])
        R0c[e] = rc
        V0[e] = TWO_PI * rc * a
    return B0, A0, R0c, V0


@njit(cache=True)
def hourglass_vectors(X, conn, B0):
    """Flanagan-Belytschko hourglass vectors gamma (ne, 4) on the reference configuration."""
    ne = conn.shape[0]
    g = np.empty((ne, 4))
    h = np.array([1.0, -1.0, 1.0, -1.0])
    for e in range(ne):
        hr = 0.0
        hz = 0.0
        for i in range(4):
            hr += h[i] * X[conn[e, i], 0]
            hz += h[i] * X[conn[e, i], 1]
        for i in range(4):
            g[e, i] = 0.25 * (h[i] - hr * B0[e, 0, i] - hz * B0[e, 1, i])
    return g


@njit(cache=True, inline="always")
def _centroid_radius(x, conn, e):
    """Current centroid radius r_c = (r_0 + r_1 + r_2 + r_3) / 4 of element ``e`` (m)."""
    return 0.25 * (x[conn[e, 0], 0] + x[conn[e, 1], 0] + x[conn[e, 2], 0] + x[conn[e, 3], 0])


@njit(cache=True, inline="always")
def _centroid_F(x, conn, e, B0, R0c, rc):
    """Compact deformation gradient ``(F_rr, F_rz, F_zr, F_zz, F_tt)`` at the centroid of element
    ``e``: ``F_ij = sum_I x_iI B0_jI`` and the hoop stretch ``F_tt = r_c / R_c`` (``rc`` from
    :func:`_centroid_radius`).  The one copy used by :func:`compute_F` and the element kernel."""
    frr = 0.0
    frz = 0.0
    fzr = 0.0
    fzz = 0.0
    for i in range(4):
        n = conn[e, i]
        frr += x[n, 0] * B0[e, 0, i]
        frz += x[n, 0] * B0[e, 1, i]
        fzr += x[n, 1] * B0[e, 0, i]
        fzz += x[n, 1] * B0[e, 1, i]
    return frr, frz, fzr, fzz, rc / R0c[e]


@njit(cache=True)
def compute_F(x, conn, elems, B0, R0c, F_out):
    """Deformation gradient (compact F5) at the centroid of the listed elements.

    ``F_out[k]`` is written for element ``elems[k]``.  Returns the position k of the first
    element with det F <= 0 (inverted), or -1.
    """
    bad = -1
    for k in range(elems.shape[0]):
        e = elems[k]
        frr, frz, fzr, fzz, ftt = _centroid_F(x, conn, e, B0, R0c, _centroid_radius(x, conn, e))
        F_out[k, 0] = frr
        F_out[k, 1] = frz
        F_out[k, 2] = fzr
        F_out[k, 3] = fzz
        F_out[k, 4] = ftt
        if bad < 0 and ((frr * fzz - frz * fzr) <= 0.0 or ftt <= 0.0):
            bad = k
    return bad


@njit(cache=True)
def svk_stress(frr, frz, fzr, fzz, ftt, lam, mu):
    """St Venant-Kirchhoff Cauchy stress (compact s4) from the compact deformation gradient.

    ``S = lam tr(E) I + 2 mu E``, ``E = (F^T F - I)/2``, ``sigma = F S F^T / J``: linear
    isotropic elasticity at small strain, objective and exactly hyperelastic (no drift)."""
    c11 = frr * frr + fzr * fzr
    c22 = frz * frz + fzz * fzz
    c12 = frr * frz + fzr * fzz
    ctt = ftt * ftt
    e11 = 0.5 * (c11 - 1.0)
    e22 = 0.5 * (c22 - 1.0)
    e12 = 0.5 * c12
    ett = 0.5 * (ctt - 1.0)
    tr = e11 + e22 + ett
    s11 = lam * tr + 2.0 * mu * e11
    s22 = lam * tr + 2.0 * mu * e22
    s12 = 2.0 * mu * e12
    stt = lam * tr + 2.0 * mu * ett
    J = (frr * fzz - frz * fzr) * ftt
    # sigma = F S F^T / J on the (r,z) block (F columns indexed by reference r,z)
    a11 = frr * s11 + frz * s12
    a12 = frr * s12 + frz * s22
    a21 = fzr * s11 + fzz * s12
    a22 = fzr * s12 + fzz * s22
    srr = (a11 * frr + a12 * frz) / J
    srz = (a11 * fzr + a12 * fzz) / J
    szz = (a21 * fzr + a22 * fzz) / J
    stt_c = ftt * stt * ftt / J
    return srr, szz, srz, stt_c


@njit(cache=True, inline="always")
def _element_forces(e, x, v, conn, B0, R0c, gamma, hg_k, hg_c, rho0, V0, wave_speed,
                    lam_e, mu_e, elastic, sigma, bv_lin, bv_quad, fe, dt_elem, trD_out):
    """Forces of element ``e`` written to ``fe[e]`` (4 nodes x [stress r, z, hourglass r, z,
    bulk viscosity r, z], N, + = on the node), its stable step ``dt_elem[e]`` and tr D
    ``trD_out[e]``; when ``elastic`` the SVK stress with (lam_e[e], mu_e[e]) is written to
    ``sigma[e]``, otherwise ``sigma[e]`` is the material stress.  Returns the element status."""
    n0, n1, n2, n3 = conn[e, 0], conn[e, 1], conn[e, 2], conn[e, 3]
    a, br, bz = _centroid_gradients(x[n0, 0], x[n1, 0], x[n2, 0], x[n3, 0],
                                    x[n0, 1], x[n1, 1], x[n2, 1], x[n3, 1])
    rc = _centroid_radius(x, conn, e)
    if a <= 0.0 or rc <= 0.0:
        dt_elem[e] = 1e300
        trD_out[e] = 0.0
        for i in range(4):
            for j in range(6):
                fe[e, i, j] = 0.0
        return STATUS_INVERTED
    if elastic:
        frr, frz, fzr, fzz, ftt = _centroid_F(x, conn, e, B0, R0c, rc)
        srr, szz, srz, stt = svk_stress(frr, frz, fzr, fzz, ftt, lam_e[e], mu_e[e])
        sigma[e, 0] = srr
        sigma[e, 1] = szz
        sigma[e, 2] = srz
        sigma[e, 3] = stt
    else:
        srr = sigma[e, 0]
        szz = sigma[e, 1]
        srz = sigma[e, 2]
        stt = sigma[e, 3]
    vol = TWO_PI * rc * a
    # volumetric strain rate and characteristic length
    trD = 0.0
    srr_ = 0.0
    szz_ = 0.0
    srz_ = 0.0
    vrc = 0.0
    for i in range(4):
        n = conn[e, i]
        trD += v[n, 0] * br[i] + v[n, 1] * bz[i]
        srr_ += br[i] * br[i]
        szz_ += bz[i] * bz[i]
        srz_ += br[i] * bz[i]
        vrc += 0.25 * v[n, 0]
    trD += vrc / rc
    hoopsq = 0.25 / (rc * rc)
    bb = srr_ + szz_
    Le = 1.0 / np.sqrt(bb + hoopsq)
    c = wave_speed[e]
    rho = rho0[e] * V0[e] / vol
    pbv = -bv_lin * rho * c * Le * trD
    if trD < 0.0:
        pbv += rho * (bv_quad * Le * trD) ** 2
    xi = bv_lin - bv_quad * bv_quad * (Le / c) * min(0.0, trD)
    # rigorous bound of the element's largest frequency (lumped mass, one-point rule):
    # omega^2 <= 4/rho [lam |grad div|^2 + mu Gershgorin(W S W) + k_hg |gamma|^2 / V]
    ars = 1.4142135623730951 * abs(srz_)
    lmax = max(2.0 * srr_ + ars, 2.0 * szz_ + ars)
    lmax = max(lmax, srr_ + szz_ + 2.0 * ars)
    lmax = max(lmax, 2.0 * hoopsq)
    g2 = gamma[e, 0] ** 2 + gamma[e, 1] ** 2 + gamma[e, 2] ** 2 + gamma[e, 3] ** 2
    w2 = (max(lam_e[e], 0.0) * (bb + hoopsq) + mu_e[e] * lmax + hg_k[e] * g2 / vol) / rho
    dt_elem[e] = (np.sqrt(1.0 + xi * xi) - xi) / np.sqrt(w2)
    trD_out[e] = trD
    # hourglass
    qr = 0.0
    qz = 0.0
    qdr = 0.0
    qdz = 0.0
    for i in range(4):
        n = conn[e, i]
        g = gamma[e, i]
        qr += g * x[n, 0]
        qz += g * x[n, 1]
        qdr += g * v[n, 0]
        qdz += g * v[n, 1]
    Qr = hg_k[e] * qr + hg_c[e] * qdr
    Qz = hg_k[e] * qz + hg_c[e] * qdz
    hoop = 0.25 * stt / rc
    hoopbv = 0.25 / rc
    for i in range(4):
        fe[e, i, 0] = -vol * (srr * br[i] + srz * bz[i] + hoop)
        fe[e, i, 1] = -vol * (srz * br[i] + szz * bz[i])
        fe[e, i, 2] = -Qr * gamma[e, i]
        fe[e, i, 3] = -Qz * gamma[e, i]
        fe[e, i, 4] = vol * pbv * (br[i] + hoopbv)
        fe[e, i, 5] = vol * pbv * bz[i]
    if not (np.isfinite(srr) and np.isfinite(szz) and np.isfinite(srz) and np.isfinite(stt)
            and np.isfinite(pbv) and np.isfinite(Qr) and np.isfinite(Qz)):
        return STATUS_NONFINITE
    return STATUS_OK


def _element_forces_all(x, v, conn, B0, R0c, gamma, hg_k, hg_c, rho0, V0, wave_speed, lam_e,
                        mu_e, elastic, sigma, bv_lin, bv_quad, fe, dt_elem, trD, status):
    for e in prange(conn.shape[0]):
        status[e] = _element_forces(e, x, v, conn, B0, R0c, gamma, hg_k, hg_c, rho0, V0,
                                    wave_speed, lam_e, mu_e, elastic[e], sigma, bv_lin, bv_quad,
                                    fe, dt_elem, trD)


def _gather(ptr, idx, fe, f):
    for n in prange(ptr.shape[0] - 1):
        a0 = a1 = a2 = a3 = a4 = a5 = 0.0
        for j in range(ptr[n], ptr[n + 1]):
            e = idx[j] // 4
            i = idx[j] % 4
            a0 += fe[e, i, 0]
            a1 += fe[e, i, 1]
            a2 += fe[e, i, 2]
            a3 += fe[e, i, 3]
            a4 += fe[e, i, 4]
            a5 += fe[e, i, 5]
        f[0, n, 0] = a0
        f[0, n, 1] = a1
        f[1, n, 0] = a2
        f[1, n, 1] = a3
        f[2, n, 0] = a4
        f[2, n, 1] = a5


#: all elements at once: ``element_forces(x, v, conn, B0, R0c, gamma, hg_k, hg_c, rho0, V0,
#: wave_speed, lam_e, mu_e, elastic, sigma, bv_lin, bv_quad, fe, dt_elem, trD, status)`` with
#: per-element ``elastic`` flags (SVK stress computed with (lam_e, mu_e) and written to
#: ``sigma``; otherwise ``sigma`` holds the material stress).  No write conflicts: forces go to
#: ``fe`` (ne, 4, 6) and :func:`gather_forces` sums them per node (CSR node -> element*4+i).
def _copy(func, suffix):
    """The same Python function under another name.  numba's on-disk cache is keyed by the
    function's qualified name and line, not by the ``parallel`` flag: two dispatchers of one
    function share a cache entry, so whichever variant was compiled first was loaded for both
    (the "parallel" kernels ran single-threaded).  Each variant gets its own name here."""
    g = types.FunctionType(func.__code__, func.__globals__, func.__name__ + suffix,
                           func.__defaults__, func.__closure__)
    g.__qualname__ = func.__qualname__ + suffix
    g.__module__ = func.__module__
    g.__doc__ = func.__doc__
    return g


element_forces = njit(cache=True, parallel=True)(_copy(_element_forces_all, "_parallel"))


def element_forces_serial(*args):
    """:func:`element_forces` on one thread.  The same compiled code as the threaded call (so
    bit-identical); a plain ``njit`` copy of the loop ran 4x slower per element (measured
    1.9 ms against 0.43 ms for 8640 elements on one thread)."""
    n = get_num_threads()
    set_num_threads(1)
    try:
        return element_forces(*args)
    finally:
        set_num_threads(n)


gather_forces = njit(cache=True, parallel=True)(_copy(_gather, "_parallel"))
gather_forces_serial = njit(cache=True)(_copy(_gather, "_serial"))


def node_incidence(conn: np.ndarray, n_nodes: int):
    """CSR (ptr, idx) of node -> element*4 + local index."""
    flat = conn.ravel()
    order = np.argsort(flat, kind="stable")
    counts = np.bincount(flat, minlength=n_nodes)
    ptr = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
    return ptr, order.astype(np.int64)
