"""Element kernels: homogeneous-deformation and hourglass-mode patch tests, stable time step
against the element's own eigenvalues (with the hoop term at the axis)."""
import numpy as np
import pytest

from impact.element import (compute_F, element_forces_serial, gather_forces_serial,
                            hourglass_vectors, node_incidence, reference_geometry, svk_stress)
from impact.mesh import block_mesh

E, NU, RHO = 200e9, 0.3, 7800.0
LAM = E * NU / ((1 + NU) * (1 - 2 * NU))
MU = E / (2 * (1 + NU))
C = np.sqrt((LAM + 2 * MU) / RHO)


def distorted_patch(r0=1e-3, seed=0):
    nodes, conn = block_mesh(np.linspace(r0, r0 + 1e-3, 5), np.linspace(0, 1e-3, 5))
    rng = np.random.default_rng(seed)
    interior = (nodes[:, 0] > r0) & (nodes[:, 0] < r0 + 1e-3) & (nodes[:, 1] > 0) & (nodes[:, 1] < 1e-3)
    nodes[interior] += rng.uniform(-0.08e-3, 0.08e-3, (interior.sum(), 2))
    return nodes, conn


def forces(X, conn, x, v=None, alpha_s=0.05, alpha_v=0.0):
    B0, A0, R0c, V0 = reference_geometry(X, conn)
    g = hourglass_vectors(X, conn, B0)
    ne = conn.shape[0]
    bb = np.sum(B0 ** 2, axis=(1, 2))
    M = LAM + 2 * MU
    hk = alpha_s * M * V0 * bb
    hc = alpha_v * RHO * C * V0 * np.sqrt(bb)
    v = np.zeros_like(x) if v is None else v
    sig = np.zeros((ne, 4))
    dt = np.zeros(ne)
    trd = np.zeros(ne)
    status = np.zeros(ne, np.int64)
    fe = np.zeros((ne, 4, 6))
    f = np.zeros((3, x.shape[0], 2))
    # the solver's kernels: all elements elastic (SVK with LAM, MU), then the per-node gather
    element_forces_serial(x, v, conn, B0, R0c, g, hk, hc, np.full(ne, RHO), V0, np.full(ne, C),
                          np.full(ne, LAM), np.full(ne, MU), np.ones(ne, np.bool_), sig, 0.0,
                          0.0, fe, dt, trd, status)
    gather_forces_serial(*node_incidence(conn, x.shape[0]), fe, f)
    assert not status.any()
    fs, fh = f[0], f[1]
    return fs, fh, sig, dt, B0, R0c, g


def test_homogeneous_deformation_patch():
    X, conn = distorted_patch()
    F2 = np.array([[1.01, 0.0], [0.02, 0.98]])   # axisymmetric-admissible: F_rz = 0
    x = X @ F2.T
    fs, fh, sig, dt, B0, R0c, g = forces(X, conn, x)
    F5 = np.zeros((conn.shape[0], 5))
    compute_F(x, conn, np.arange(conn.shape[0]), B0, R0c, F5)
    expected = np.array([1.01, 0.0, 0.02, 0.98, 1.01])
    assert np.allclose(F5, expected, atol=1e-12)                    # exact on a distorted mesh
    assert np.allclose(sig, sig[0], rtol=1e-10, atol=1e-3)          # uniform stress
    assert np.allclose(sig[0], svk_stress(*expected, LAM, MU))
    assert np.max(np.abs(fh)) < 1e-12 * np.max(np.abs(fs))          # no hourglass force
    # the hourglass vectors are orthogonal to constants and to linear fields
    for comp in (np.ones(len(X)), X[:, 0], X[:, 1]):
        assert np.max(np.abs(np.sum(g * comp[conn], axis=1))) < 1e-12


def test_uniform_equilibrium_on_regular_grid():
    """Uniform radial/hoop + axial stretch is an equilibrium state: interior nodes carry no force."""
    X, conn = block_mesh(np.linspace(0.0, 1e-3, 6), np.linspace(0, 1e-3, 6))
    x = X * np.array([1.001, 0.998])
    fs, fh, sig, *_ = forces(X, conn, x)
    interior = (X[:, 0] > 0) & (X[:, 0] < 1e-3) & (X[:, 1] > 0) & (X[:, 1] < 1e-3)
    assert np.max(np.abs(fs[interior])) < 1e-9 * np.max(np.abs(fs))
    assert np.allclose(sig[:, 0], sig[:, 3])   # s_rr = s_tt


def test_hourglass_mode_is_resisted_only_by_hourglass_control():
    X, conn = block_mesh(np.array([1e-3, 1.1e-3]), np.array([0.0, 1e-4]))
    h = np.zeros(4)
    h[conn[0]] = [1.0, -1.0, 1.0, -1.0]   # the pattern in element node order
    x = X.copy()
    x[:, 1] += 1e-7 * h            # hourglass pattern in z
    fs, fh, sig, *_ = forces(X, conn, x)
    assert np.max(np.abs(fs)) < 1e-9 * np.max(np.abs(fh))   # one-point stress does not see it
    assert np.allclose(fh[:, 1] / h, fh[0, 1] / h[0])        # restoring force along the mode
    assert np.dot(fh[:, 1], h) < 0
    fs0, fh0, *_ = forces(X, conn, x, alpha_s=0.0)
    assert np.max(np.abs(fh0)) == 0.0                        # zero-energy mode without control
    # viscous form resists the mode velocity
    _, fhv, *_ = forces(X, conn, X, v=np.outer(h, [0, 1.0]), alpha_s=0.0, alpha_v=0.1)
    assert np.dot(fhv[:, 1], h) < 0


def numerical_omega_max(X, conn, fixed):
    """Max eigen-frequency of one element (lumped mass) from a finite-difference stiffness."""
    B0, A0, R0c, V0 = reference_geometry(X, conn)
    free = np.flatnonzero(~fixed.ravel())
    n = X.size
    K = np.zeros((n, n))
    eps = 1e-9 * 1e-3
    for j in range(n):
        xp = X.copy().ravel()
        xp[j] += eps
        fp, fhp, *_ = forces(X, conn, xp.reshape(-1, 2))
        xm = X.copy().ravel()
        xm[j] -= eps
        fm, fhm, *_ = forces(X, conn, xm.reshape(-1, 2))
        K[:, j] = -((fp + fhp) - (fm + fhm)).ravel() / (2 * eps)
    m = np.repeat(np.full(4, RHO * V0[0] / 4), 2)
    Kf = K[np.ix_(free, free)]
    mf = m[free]
    w2 = np.linalg.eigvals(Kf / np.sqrt(np.outer(mf, mf)))
    return np.sqrt(np.max(w2.real))


@pytest.mark.parametrize("r0", [0.0, 1e-4, 1e-2])
@pytest.mark.parametrize("shape", ["square", "slender", "skewed"])
def test_stable_time_step_bounds_element_eigenvalue(r0, shape):
    w, h, skew = {"square": (1e-4, 1e-4, 0.0), "slender": (4e-4, 1e-4, 0.0),
                  "skewed": (1e-4, 1e-4, 0.3e-4)}[shape]
    X, conn = block_mesh(np.array([r0, r0 + w]), np.array([0.0, h]))
    X[3, 0] += skew
    fixed = np.zeros_like(X, bool)
    fixed[:, 0] = X[:, 0] == 0.0
    wmax = numerical_omega_max(X, conn, fixed)
    *_, dt, B0, R0c, g = forces(X, conn, X)
    dt_exact = 2.0 / wmax
    assert dt[0] <= dt_exact * 1.0001          # never unstable, hoop term included
    assert dt[0] >= (0.95 if shape == "square" and r0 > 0 else 0.7) * dt_exact   # and tight


def test_serial_and_parallel_kernels_agree_and_are_cached_apart():
    """The threaded and single-threaded kernels give bit-identical forces, and each compiled
    variant has its own numba cache entry (one function under two dispatchers shared one entry,
    so the 'parallel' kernel was whichever variant had been compiled first)."""
    from impact import element as el
    X, conn = distorted_patch()
    x = X @ np.array([[1.01, 0.0], [0.02, 0.98]]).T
    B0, A0, R0c, V0 = reference_geometry(X, conn)
    g = hourglass_vectors(X, conn, B0)
    ne = conn.shape[0]
    ptr, idx = node_incidence(conn, X.shape[0])
    out = []
    for ef, gf in ((el.element_forces, el.gather_forces),
                   (el.element_forces_serial, el.gather_forces_serial)):
        sig, dt, trd, st = np.zeros((ne, 4)), np.zeros(ne), np.zeros(ne), np.zeros(ne, np.int64)
        fe, f = np.zeros((ne, 4, 6)), np.zeros((3, X.shape[0], 2))
        ef(x, 0.1 * x, conn, B0, R0c, g, np.full(ne, 1e3), np.full(ne, 1e-3), np.full(ne, RHO),
           V0, np.full(ne, C), np.full(ne, LAM), np.full(ne, MU), np.ones(ne, np.bool_), sig,
           0.06, 1.2, fe, dt, trd, st)
        gf(ptr, idx, fe, f)
        out.append((f, sig, dt, trd))
    for a, b in zip(*out):
        assert np.array_equal(a, b)
    names = {k.py_func.__qualname__ for k in (el.element_forces, el.gather_forces,
                                               el.gather_forces_serial)}
    assert len(names) == 3
