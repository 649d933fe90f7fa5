"""The 3x3 symmetric eigen-solvers of the kernel (``bcpmat.tensor3``) against numpy's LAPACK.

Both the trial decomposition of b_e (``sym_eig3``: values and vectors) and the eps_p eigenvalues
(``sym_eigvals3``) must be accurate for isolated, repeated (uniaxial, virgin) and nearly repeated
eigenvalues, in any orientation; both with libm's acos/sin/cos (point kernel) and with
``bcpmat.vmath``'s (``vectorisable=True``, the block kernel).
"""
import numba as nb
import numpy as np
import pytest

from bcpmat.tensor3 import sym_eig3_array, sym_eigvals3


@nb.njit(cache=True)
def _eigvals(a, vectorisable):
    w = sym_eigvals3((a[0, 0], a[0, 1], a[0, 2], a[1, 0], a[1, 1], a[1, 2], a[2, 0], a[2, 1], a[2, 2]), vectorisable)
    return np.array([w[0], w[1], w[2]])


def _cases(seed=7, n=400):
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        R, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        kind = i % 5
        if kind == 0:                                   # general
            w = rng.uniform(0.2, 3.0, 3)
        elif kind == 1:                                 # uniaxial: two equal
            a, b = rng.uniform(0.2, 3.0, 2)
            w = np.array([a, b, b])
        elif kind == 2:                                 # nearly repeated pair
            a, b = rng.uniform(0.2, 3.0, 2)
            w = np.array([a, b, b * (1 + 10.0 ** rng.uniform(-14, -6))])
        elif kind == 3:                                 # all three nearly equal (virgin state)
            w = 1.0 + 10.0 ** rng.uniform(-15, -8) * rng.normal(size=3)
        else:                                           # large spread (stretch ratio 1e3)
            w = np.array([1e-2, 1.0, 10.0]) * rng.uniform(0.5, 2.0, 3)
        out.append(R @ np.diag(w) @ R.T)
    out.append(np.eye(3))
    out.append(np.diag([2.0, 1.0, 1.0]))
    return out


@pytest.mark.parametrize("vec", [False, True], ids=["libm", "vmath"])
@pytest.mark.parametrize("A", _cases())
def test_sym_eig3_reconstructs_and_orders(A, vec):
    A = 0.5 * (A + A.T)
    w, Q = sym_eig3_array(A, vec)
    scale = np.abs(np.linalg.eigvalsh(A)).max()
    assert np.abs(Q.T @ Q - np.eye(3)).max() < 1e-14
    assert np.abs(Q @ np.diag(w) @ Q.T - A).max() < 2e-15 * scale * 10
    assert np.abs(np.sort(w) - np.linalg.eigvalsh(A)).max() < 1e-14 * scale
    # an isotropic function Q f(w) Q^T (here the matrix log) is as accurate as LAPACK's
    wl, Ql = np.linalg.eigh(A)
    L_ref = Ql @ np.diag(np.log(wl)) @ Ql.T
    L = Q @ np.diag(np.log(w)) @ Q.T
    assert np.abs(L - L_ref).max() < 1e-13 * max(1.0, np.abs(L_ref).max())


@pytest.mark.parametrize("vec", [False, True], ids=["libm", "vmath"])
@pytest.mark.parametrize("A", _cases(seed=11, n=200))
def test_sym_eigvals3_against_lapack(A, vec):
    """The trigonometric roots: the isolated eigenvalue and the trace are exact to round-off; the two
    members of a (nearly) repeated pair may each be off by ~1e-8 of the deviator, in opposite
    directions (acos near +-1), which leaves symmetric functions such as eps_p (eq. 8) exact to
    second order: that is the contract tested here."""
    A = 0.5 * (A + A.T)
    w = _eigvals(A, vec)
    ref = np.linalg.eigvalsh(A)[::-1]              # largest, middle, smallest
    scale = np.abs(ref).max()
    dev = max(ref[0] - ref[2], 1e-300)
    assert abs(w.sum() - ref.sum()) < 1e-14 * scale
    assert np.abs(w - ref).max() < 1e-14 * scale + 1e-7 * dev
    iso = 0 if (ref[0] - ref[1]) >= (ref[1] - ref[2]) else 2   # the most isolated one
    assert abs(w[iso] - ref[iso]) < 1e-14 * scale
    # eps_p-type isotropic function: von Mises measure of the deviatoric log eigenvalues
    def vm(v):
        l = 0.5 * np.log(v)
        l = l - l.mean()
        return np.sqrt(2.0 / 3.0 * np.sum(l * l))
    if np.all(ref > 0):
        e_ref = vm(ref)
        # absolute floor: the eigenvalue contract above (1e-14 of the scale) carried into the log;
        # for a near-isotropic tensor e_ref is itself round-off (A98: 2.5e-15 from LAPACK, 1.5e-15
        # here, a difference that depends on the BLAS build and failed a 1e-15 floor on one machine)
        assert abs(vm(w) - e_ref) <= 1e-12 * e_ref + 1e-14 * scale / ref.min()
