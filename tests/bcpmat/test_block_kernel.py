"""The block (SIMD) kernel against the point kernel.

``Material.kernel`` (``update_points``) sends the base model through ``bcpmat._kernel_block`` and
redoes with the point kernel every point the block kernel leaves (status -1).  These tests check
(a) that the block kernel's own results agree with the point kernel's to round-off on random 3-D,
diagonal and uniaxial paths (loading, reversal, holds; 1e2 to 1e6 1/s; adiabatic and isothermal),
(b) that it actually finishes such points itself, and (c) that points it cannot finish (invalid
input, locking, zero deviatoric stress) end with exactly the point kernel's result and status.
"""
import numpy as np
import pytest

import bcpmat
from bcpmat.codegen import block_module

_BLOCK_MOD = block_module()  # the hashed copy the kernels use (see bcpmat.codegen)
BLOCK = _BLOCK_MOD.BLOCK
update_blocks = _BLOCK_MOD.update_blocks


def _point_kernel(mat, Fn, F1, dt, th, st, adiabatic):
    """Reference: the point kernel (with its sub-stepping), one point at a time."""
    n = F1.shape[0]
    sig = np.zeros((n, 3, 3)); so = np.zeros_like(st); to = np.zeros(n); do = np.zeros(n)
    status = np.zeros(n, dtype=np.int64)
    for k in range(n):
        to[k], do[k], status[k], _ = mat.point_update(Fn, F1, k, dt, th[k], st, so, mat.vector, adiabatic, sig)
    return sig, so, to, do, status


def _block_kernel(mat, F1, dt, th, st, adiabatic):
    n = F1.shape[0]
    sig = np.zeros((n, 3, 3)); so = np.zeros_like(st); to = np.zeros(n); do = np.zeros(n)
    status = np.full(n, 99, dtype=np.int64)
    done = update_blocks(F1, dt, th, st, mat.vector, adiabatic, sig, so, to, do, status)
    return done, sig, so, to, do, status


def _random_paths(mat, n, rng, diag, rate, adiabatic, n_inc=15):
    """State after ``n_inc`` increments of random isochoric straining at ``rate`` 1/s, with the
    direction reversed for a third of the points and held (F constant) for another third in the
    last increment; returns (F_n, F_n+1, dt, theta, state)."""
    dt = 2e-3 / rate
    st = mat.init_state(n)
    th = np.full(n, 293.0)
    F = np.tile(np.eye(3), (n, 1, 1))
    L = rng.normal(size=(n, 3, 3)) * rate
    if diag:
        L = L * np.eye(3)
    L -= np.einsum("nii->n", L)[:, None, None] / 3 * np.eye(3)
    for _ in range(n_inc):
        F1 = F + dt * L @ F
        u = mat.update(F, F1, dt, th, st, adiabatic)
        F, st, th = F1, u.state, u.theta
    Llast = L.copy()
    Llast[n // 3: 2 * n // 3] *= -1.0
    Llast[2 * n // 3:] = 0.0
    return F, F + dt * Llast @ F, dt, th, st


def _compare(mat, Fn, F1, dt, th, st, adiabatic):
    done, sig, so, to, do, status = _block_kernel(mat, F1, dt, th, st, adiabatic)
    rsig, rso, rto, rdo, rstatus = _point_kernel(mat, Fn, F1, dt, th, st, adiabatic)
    assert np.all(rstatus == 0)
    ok = status[:done] == 0
    scale = np.abs(rsig[:done]).max(axis=(1, 2))[:, None, None]
    dsig = np.abs(sig[:done] - rsig[:done]) / scale
    assert dsig[ok].max() <= 1e-10
    assert np.abs(so[:done, :9] - rso[:done, :9])[ok].max() <= 1e-12            # Fp
    assert np.abs(so[:done, 9] - rso[:done, 9])[ok].max() <= 1e-11              # eps_p
    gd_scale = max(np.abs(rso[:done, 10]).max(), 1e-30)
    assert (np.abs(so[:done, 10] - rso[:done, 10])[ok] / gd_scale).max() <= 1e-8  # gdot_p
    assert np.abs(to[:done] - rto[:done])[ok].max() <= 1e-9                     # K
    assert np.abs(do[:done] - rdo[:done])[ok].max() <= 1e-9 * max(np.abs(rdo).max(), 1.0)
    # and the combined kernel (block + point fallback) returns the point kernel's results everywhere
    u = mat.update(Fn, F1, dt, th, st, adiabatic)
    np.testing.assert_allclose(u.sigma, rsig, rtol=0, atol=1e-10 * np.abs(rsig).max())
    return 1.0 - ok.mean()


@pytest.mark.parametrize("rate", [1e2, 1e4, 1e6])
@pytest.mark.parametrize("diag", [False, True], ids=["general", "diagonal"])
@pytest.mark.parametrize("adiabatic", [True, False], ids=["adiabatic", "isothermal"])
def test_block_matches_point_kernel(mat, rate, diag, adiabatic):
    rng = np.random.default_rng(int(rate) + diag + 2 * adiabatic)
    n = 6 * BLOCK + 5
    fallback = _compare(mat, *_random_paths(mat, n, rng, diag, rate, adiabatic), adiabatic)
    # loading, reversal and holds are the common case: the block kernel must finish them itself
    assert fallback <= 0.02


def test_block_matches_point_kernel_uniaxial_history(mat):
    """Points along uniaxial compression to true strains 0.05-1.0 at 1e3 1/s (large eps_p, chain
    stretches near their limits), then one more increment of loading, unloading or hold."""
    rng = np.random.default_rng(3)
    n = 4 * BLOCK
    eps = rng.uniform(0.05, 1.0, n)
    st = mat.init_state(n)
    th = np.full(n, 293.0)

    def F_of(e):
        F = np.zeros((e.size, 3, 3))
        F[:, 0, 0] = np.exp(-e)
        F[:, 1, 1] = F[:, 2, 2] = np.exp(0.5 * e)
        return F

    steps = 60
    dt = eps.mean() / steps / 1e3
    for j in range(steps):
        u = mat.update(F_of(eps * j / steps), F_of(eps * (j + 1) / steps), dt, th, st)
        st, th = u.state, u.theta
    de = np.where(np.arange(n) % 3 == 0, 1e-3, np.where(np.arange(n) % 3 == 1, -5e-3, 0.0))
    fallback = _compare(mat, F_of(eps), F_of(eps + de), 1e-6, th, st, True)
    assert fallback <= 0.02


def test_points_the_block_kernel_leaves_get_the_point_kernels_status(mat):
    """Bad or special points among good ones: NaN F, inverted F, network-N locking stretch, an
    undeformed point (zero deviatoric trial stress) and a negative temperature.  The block kernel
    marks them -1; the combined kernel must give each exactly the point kernel's status and result."""
    rng = np.random.default_rng(11)
    n = 2 * BLOCK
    Fn, F1, dt, th, st = _random_paths(mat, n, rng, False, 1e4, True)
    F1 = F1.copy(); th = th.copy(); st = st.copy(); Fn = Fn.copy()
    F1[3, 1, 2] = np.nan
    F1[5] = np.diag([-1.0, 1.0, 1.0])
    F1[7] = np.diag([8.0, 8 ** -0.5, 8 ** -0.5])      # chain ratio of network N beyond 1
    F1[9] = np.eye(3); Fn[9] = np.eye(3); st[9] = mat.init_state(1)[0]
    th[11] = -5.0
    special = [3, 5, 7, 9, 11]
    done, *_, bstatus = _block_kernel(mat, F1, dt, th, st, True)
    assert done == n and np.all(bstatus[special] == -1)
    rsig, rso, rto, rdo, rstatus = _point_kernel(mat, Fn, F1, dt, th, st, True)
    assert set(rstatus[special]) == {0, 1, 3, 5} and rstatus[9] == 0
    sig = np.zeros((n, 3, 3)); so = np.zeros_like(st); to = np.zeros(n); do = np.zeros(n)
    status = np.zeros(n, dtype=np.int64)
    mat.kernel(Fn, F1, dt, th, st, mat.vector, True, sig, so, to, do, status)
    np.testing.assert_array_equal(status, rstatus)
    good = rstatus == 0
    np.testing.assert_allclose(sig[good], rsig[good], rtol=0, atol=1e-10 * np.abs(rsig[good]).max())
    np.testing.assert_allclose(so[good], rso[good], rtol=1e-9, atol=1e-12)


def test_effects_and_approximants_use_the_point_kernel(table2):
    """Materials the block kernel does not cover (an effect, a Langevin approximant) must give the
    point kernel's results bit for bit: update_points routes them past it."""
    rng = np.random.default_rng(5)
    for m in (bcpmat.Material(table2.with_effect("network_temperature")), bcpmat.Material(table2, langevin="kroger")):
        Fn, F1, dt, th, st = _random_paths(m, BLOCK + 3, rng, False, 1e4, True)
        u = m.update(Fn, F1, dt, th, st)
        rsig, *_ = _point_kernel(m, Fn, F1, dt, th, st, True)
        np.testing.assert_array_equal(u.sigma, rsig)


def test_kernels_use_the_hashed_block_module(mat):
    """The generated kernels call the block kernel from its hashed copy (bcpmat.codegen), whose
    name changes with its source and the helpers it inlines, never from bcpmat/_kernel_block.py
    (numba's cache would not notice a change of the helpers there)."""
    name = mat.compiled.update_blocks.py_func.__module__
    assert name == _BLOCK_MOD.__name__ and name.startswith("bcpmat_block_")
    assert mat.compiled.update_blocks is _BLOCK_MOD.update_blocks


def test_outputs_may_be_the_inputs(mat):
    """In-place update (state_out is state, theta_out is theta) with points the block kernel leaves
    to the point kernel among them gives the same result as separate outputs: the block kernel
    does not touch the rows it leaves."""
    rng = np.random.default_rng(21)
    n = 3 * BLOCK + 1
    Fn, F1, dt, th, st = _random_paths(mat, n, rng, False, 1e4, True)
    F1 = F1.copy()
    F1[[4, 40]] = np.eye(3)
    st = st.copy(); st[[4, 40]] = mat.init_state(2)          # zero deviatoric stress: point kernel
    th = th.copy()
    sig = np.zeros((n, 3, 3)); so = np.zeros_like(st); to = np.zeros(n); do = np.zeros(n)
    status = np.zeros(n, dtype=np.int64)
    mat.kernel(Fn, F1, dt, th, st, mat.vector, True, sig, so, to, do, status)
    st2 = st.copy(); th2 = th.copy(); sig2 = np.zeros((n, 3, 3)); do2 = np.zeros(n)
    status2 = np.zeros(n, dtype=np.int64)
    mat.kernel(Fn, F1, dt, th2, st2, mat.vector, True, sig2, st2, th2, do2, status2)
    assert np.all(status == 0) and np.all(status2 == 0)
    np.testing.assert_array_equal(st2, so)
    np.testing.assert_array_equal(th2, to)
    np.testing.assert_array_equal(sig2, sig)


OTHER_MATERIALS = {
    # stiff glassy network with a low locking stretch, weak rate sensitivity, strong thermal softening
    "stiff, lambda_L 1.9, m 2": dict(mu_I=2.5e9, lambda_L_I=1.9, kappa_I=5e9, lambda_L_N=1.7, tau_hat=60e6,
                                     m=2.0, q=-1.2, f1=0.4, e1=0.05),
    # soft rubbery network, high locking stretch, strongly rate sensitive (large m), hardening f_eps
    "soft, lambda_L 9, m 14": dict(mu_I=8e7, lambda_L_I=9.0, kappa_I=1e9, mu_N=2e6, lambda_L_N=12.0,
                                   tau_hat=3e6, m=14.0, f1=1.5, f2=3.0, q=-0.3, gdot0=1e3),
}


@pytest.mark.parametrize("name", list(OTHER_MATERIALS))
def test_block_matches_point_kernel_other_materials(table2, name):
    """The block kernel is not tuned to Table 2: other parameter sets (stiff/soft, low/high locking
    stretch, m from 2 to 14) agree with the point kernel and are finished by the block kernel."""
    m = bcpmat.Material(table2.replace(name=name, **OTHER_MATERIALS[name]))
    rng = np.random.default_rng(len(name))
    for rate in (1e2, 1e5):
        fallback = _compare(m, *_random_paths(m, 4 * BLOCK, rng, False, rate, True, n_inc=40), True)
        assert fallback <= 0.02
