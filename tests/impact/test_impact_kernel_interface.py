"""The FE side and the material-point drivers use the same constitutive kernel through bcpmat's
public interface.

What is shared, exactly: both call the generated kernel module of the material
(``bcpmat.Material.compiled``).  The drivers' compiled loops call its per-point entry
``point_update`` (the reference point kernel); FE codes call ``Material.update`` ->
``update_points`` (threaded: ``update_points_parallel``), which runs the block (SIMD) kernel on
whole blocks of 32 points and the point kernel on the rest.  Both integrate the same equations to
the same tolerances.  These tests replay a driver's deformation history through the FE adapter
(``impact.materials.BCPMaterial``, compact axisymmetric F) and require the driver's stress,
temperature and state, so a change on either side shows.
"""
import numpy as np
import pytest

import bcpmat
from bcpmat import drivers
from impact.materials import BCPMaterial

RATE = 1e4
STRAIN = 0.8


@pytest.fixture(scope="module")
def driven():
    mat = bcpmat.Material(bcpmat.presets.table2())
    return drivers.uniaxial_stress(mat, RATE, STRAIN, n_steps=400, rtol=None)   # one kernel increment per row


def _replay(df, n_points, threads):
    """Feed the driver's F(t) to the FE adapter: axial = z, lateral = r and theta."""
    fe = BCPMaterial(parallel=threads)
    n = n_points
    st = fe.init_state(n)
    theta = np.full(n, 293.0)
    F_prev = np.tile([1.0, 0.0, 0.0, 1.0, 1.0], (n, 1))
    t = df["time_s"].to_numpy()
    out = []
    for k in range(1, len(df)):
        F = np.tile([df["F_22"].iloc[k], 0.0, 0.0, df["F_11"].iloc[k], df["F_33"].iloc[k]], (n, 1))
        res = fe.update(F_prev, F, t[k] - t[k - 1], theta, st)
        st, theta, F_prev = res.state, res.theta, F
        out.append((res.sigma.copy(), theta.copy(), st.copy()))
    return fe, out


@pytest.mark.parametrize("n_points, threads", [(1, False), (64, False), (64, True)])
def test_fe_adapter_reproduces_the_driver(driven, n_points, threads):
    """1 point: the point kernel on both sides; 64 points: the FE side runs the block kernel
    (two whole blocks), serially or threaded."""
    fe, out = _replay(driven, n_points, threads)
    i_eps = fe.state_index("eps_p")
    s_axial = np.array([o[0][:, 1] for o in out])        # sigma_zz
    s_lat = np.array([o[0][:, [0, 3]] for o in out])     # sigma_rr, sigma_tt
    th = np.array([o[1] for o in out])
    eps = np.array([o[2][:, i_eps] for o in out])
    ref_s = driven["true_stress_MPa"].to_numpy()[1:] * 1e6
    peak = np.abs(ref_s).max()
    assert np.max(np.abs(s_axial - ref_s[:, None])) < 1e-12 * peak   # measured 5e-14 (point), 2e-13 (block)
    # the driver solved sigma_22 = sigma_33 = 0 to rtol 1e-8 of |sigma_11| (atol 1e-3 Pa)
    assert np.max(np.abs(s_lat)) < 2e-8 * peak
    assert np.max(np.abs(th - driven["temperature_K"].to_numpy()[1:, None])) < 1e-9
    assert np.max(np.abs(eps - driven["eps_p"].to_numpy()[1:, None])) < 1e-10
    # and the path is a real one: through yield, hardening, heating
    assert driven["eps_p"].iloc[-1] > 0.5 and driven["temperature_K"].iloc[-1] > 320


def test_threaded_update_is_bit_identical():
    mat = bcpmat.Material(bcpmat.presets.table2())
    rng = np.random.default_rng(7)
    n = 1100   # two full chunks of 512 and a partial one
    F1 = np.eye(3) + rng.normal(0, 0.03, (n, 3, 3))
    F0 = np.broadcast_to(np.eye(3), (n, 3, 3))
    st = mat.init_state(n)
    a = mat.update(F0, F1, 1e-7, 293.0, st, threads=True)
    b = mat.update(F0, F1, 1e-7, 293.0, st, threads=False)
    for x, y in ((a.sigma, b.sigma), (a.state, b.state), (a.theta, b.theta), (a.dissipation, b.dissipation)):
        assert np.array_equal(x, y)


def test_failing_point_is_named_through_the_fe_adapter():
    from impact.materials import MaterialPointFailure
    fe = BCPMaterial()
    n = 40
    F0 = np.tile([1.0, 0.0, 0.0, 1.0, 1.0], (n, 1))
    F1 = F0.copy()
    F1[17] = [1.0, 0.0, 0.0, -0.5, 1.0]        # inverted
    with pytest.raises(MaterialPointFailure, match="material point 17") as e:
        fe.update(F0, F1, 1e-9, np.full(n, 293.0), fe.init_state(n))
    assert e.value.index == 17 and isinstance(e.value, bcpmat.BcpError)


def test_no_private_bcpmat_names_in_impact():
    """impact reaches bcpmat only through its public interface."""
    import pathlib
    import re
    import impact
    for f in pathlib.Path(impact.__file__).parent.glob("*.py"):
        src = f.read_text()
        assert not re.search(r"\._mod\b|sys\.modules|bcpmat\._|from bcpmat\.\w+ import _", src), f.name
