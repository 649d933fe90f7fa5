"""The kernel layouts are defined once (``bcpmat._kernel_layout``); everything else agrees with it:
the parameter specifications, the packed kernel vector, the state columns the Material and the
drivers read, the status codes, and the block kernel's parameter tuple."""
import inspect

import numpy as np
import pytest

import bcpmat
from bcpmat import _kernel_layout as L
from bcpmat import drivers
from bcpmat.params import BASE_PARAMETERS


def test_parameter_specs_follow_the_layout():
    assert tuple(s.name for s in BASE_PARAMETERS) == L.BASE_PARAMETER_NAMES
    assert L.PARAMETER_NAMES == L.BASE_PARAMETER_NAMES + L.DERIVED_NAMES
    assert (L.N_BASE, L.N_DERIVED, L.N_PBASE) == (19, 4, 23)


def test_every_P_index_points_at_its_name():
    pairs = {"P_MU_I": "mu_I", "P_LL_I": "lambda_L_I", "P_K_I": "kappa_I", "P_MU_N": "mu_N",
             "P_LL_N": "lambda_L_N", "P_K_N": "kappa_N", "P_TAU": "tau_hat", "P_M": "m", "P_F1": "f1",
             "P_E1": "e1", "P_F2": "f2", "P_E2": "e2", "P_Q": "q", "P_TH0": "theta0",
             "P_FTMIN": "f_theta_min", "P_RHO": "rho", "P_CP": "cp", "P_BETA": "beta", "P_GD0": "gdot0",
             "P_ILMETH": "ilmeth", "P_IL0_I": "il0_I", "P_IL0_N": "il0_N", "P_DIL0_I": "dil0_I"}
    declared = {k for k in vars(L) if k.startswith("P_")}
    assert declared == set(pairs)
    for const, name in pairs.items():
        assert L.PARAMETER_NAMES[getattr(L, const)] == name


def test_packed_vector_by_name(table2):
    v = table2.kernel_vector()
    for name in L.BASE_PARAMETER_NAMES:
        assert v[L.PARAMETER_NAMES.index(name)] == table2.values[name]
    from bcpmat.langevin import langevin
    assert langevin(v[L.P_IL0_I]) == pytest.approx(1 / table2.lambda_L_I, rel=1e-12)
    assert langevin(v[L.P_IL0_N]) == pytest.approx(1 / table2.lambda_L_N, rel=1e-12)
    # effects follow the base part, in declaration order
    eff = table2.with_effect("network_temperature", a_N=0.7).with_effect("pressure_dependent_flow", alpha_bj=0.2)
    ve = eff.kernel_vector()
    assert ve.size == L.N_PBASE + 2 and list(ve[L.N_PBASE:]) == [0.7, 0.2]


def test_state_columns_by_name(mat):
    assert mat.state_names == L.STATE_NAMES and mat.n_state == L.N_SBASE == 16
    for const, name in {"S_FP": "Fp_11", "S_EPSP": "eps_p", "S_GDOT": "gdot_p", "S_WP": "w_p",
                        "S_THINIT": "theta_init", "S_CHAIN_N": "chain_ratio_N",
                        "S_CHAIN_I": "chain_ratio_I", "S_PRESS": "pressure"}.items():
        assert mat.state_index(name) == getattr(L, const)
    with pytest.raises(KeyError, match="no state variable 'epsp'"):
        mat.state_index("epsp")
    st = mat.init_state(3, theta_init=300.0)
    Fp = st[:, [mat.state_index(f"Fp_{i}{j}") for i in (1, 2, 3) for j in (1, 2, 3)]]
    assert np.array_equal(Fp, np.tile(np.eye(3).ravel(), (3, 1)))
    assert np.all(st[:, mat.state_index("theta_init")] == 300.0)


def test_driver_columns_read_the_named_state(mat):
    """The driver frame's named columns are the state columns of those names."""
    df = drivers.uniaxial_stress(mat, 1e3, 0.4, n_steps=100)
    res = mat.update(np.eye(3)[None], np.diag([np.exp(-0.01), np.exp(0.005), np.exp(0.005)])[None], 1e-5,
                     293.0, mat.init_state(1))
    assert res.eps_p[0] == res.state[0, mat.state_index("eps_p")]
    for col, name in (("eps_p", "eps_p"), ("gdot_p_1_per_s", "gdot_p"), ("plastic_work_J_per_m3", "w_p"),
                      ("chain_ratio_N", "chain_ratio_N"), ("chain_ratio_I", "chain_ratio_I")):
        assert col in df.columns, col
    assert df["eps_p"].iloc[-1] > 0.1 and df["plastic_work_J_per_m3"].is_monotonic_increasing


def test_status_table_is_the_one_source():
    assert set(L.STATUS) == set(range(-1, 9))
    assert L.STATUS_MESSAGES is bcpmat.material.STATUS_MESSAGES
    assert L.STATUS_MESSAGES[L.ST_DRIVER].startswith("Newton on the free")
    # no literal status number left in the kernel sources (every return uses an ST_ name)
    import re
    for mod in ("_kernel_template", "_kernel_block"):
        src = inspect.getsource(getattr(__import__(f"bcpmat.{mod}"), mod))
        assert not re.search(r"return th_n, 0\.0, [0-9]", src), mod
        assert not re.search(r"status_out\[k\] = -?[0-9]", src), mod


def test_block_kernel_packs_every_base_parameter():
    from bcpmat import _kernel_block
    src = inspect.getsource(_kernel_block._run_blocks.py_func)
    packed = src[src.index("pt = ("):src.index(")", src.index("pt = ("))]
    assert packed.count("p[") == L.N_PBASE
