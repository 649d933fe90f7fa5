"""The one definition of the kernel's layouts: parameter vector, state row and status codes.

Shared by the point kernel (``bcpmat._kernel_template``), the block kernel
(``bcpmat._kernel_block``), ``bcpmat.params`` (which packs the parameter vector by these names) and
``bcpmat.material`` (which reads the state by these names).  Every index below is *derived* from a
tuple of names, so a layout is changed in one place; ``tests/bcpmat/test_layout.py`` checks that
the parameter specifications, the packed vector and the state columns agree with it.

The integer constants are plain module globals, so numba folds them into the compiled kernels.
"""
import math

# ---- parameter vector ------------------------------------------------------------------------
#: the base-model parameters (paper eqs. 4-11, Table 2), in kernel-vector order;
#: ``bcpmat.params.BASE_PARAMETERS`` describes each one (unit, range, fit bounds)
BASE_PARAMETER_NAMES = (
    "mu_I", "lambda_L_I", "kappa_I", "mu_N", "lambda_L_N", "kappa_N", "tau_hat", "m",
    "f1", "e1", "f2", "e2", "q", "theta0", "f_theta_min", "rho", "cp", "beta", "gdot0",
)
#: entries derived from the base parameters by ``MaterialParameters.kernel_vector`` and stored after
#: them: the inverse-Langevin method code, L^-1(1/lambda_L) of networks I and N, and
#: d L^-1/dx at 1/lambda_L_I (network I's warm start)
DERIVED_NAMES = ("ilmeth", "il0_I", "il0_N", "dil0_I")
#: the whole base part of the vector; the effects' parameters follow it
PARAMETER_NAMES = BASE_PARAMETER_NAMES + DERIVED_NAMES
N_BASE = len(BASE_PARAMETER_NAMES)
N_DERIVED = len(DERIVED_NAMES)
N_PBASE = len(PARAMETER_NAMES)

P_MU_I = PARAMETER_NAMES.index("mu_I")
P_LL_I = PARAMETER_NAMES.index("lambda_L_I")
P_K_I = PARAMETER_NAMES.index("kappa_I")
P_MU_N = PARAMETER_NAMES.index("mu_N")
P_LL_N = PARAMETER_NAMES.index("lambda_L_N")
P_K_N = PARAMETER_NAMES.index("kappa_N")
P_TAU = PARAMETER_NAMES.index("tau_hat")
P_M = PARAMETER_NAMES.index("m")
P_F1 = PARAMETER_NAMES.index("f1")
P_E1 = PARAMETER_NAMES.index("e1")
P_F2 = PARAMETER_NAMES.index("f2")
P_E2 = PARAMETER_NAMES.index("e2")
P_Q = PARAMETER_NAMES.index("q")
P_TH0 = PARAMETER_NAMES.index("theta0")
P_FTMIN = PARAMETER_NAMES.index("f_theta_min")
P_RHO = PARAMETER_NAMES.index("rho")
P_CP = PARAMETER_NAMES.index("cp")
P_BETA = PARAMETER_NAMES.index("beta")
P_GD0 = PARAMETER_NAMES.index("gdot0")
P_ILMETH = PARAMETER_NAMES.index("ilmeth")
P_IL0_I = PARAMETER_NAMES.index("il0_I")
P_IL0_N = PARAMETER_NAMES.index("il0_N")
P_DIL0_I = PARAMETER_NAMES.index("dil0_I")

# ---- state row ---------------------------------------------------------------------------------
#: the state variables of one material point, in column order: the plastic deformation gradient
#: Fp (row-major), eps_p (eq. 8), the flow rate gdot_p (eq. 6) [1/s], the accumulated plastic work
#: w_p [J/m^3], the initial temperature theta_init [K], the chain stretch / locking stretch of
#: networks N and I, and the pressure -tr(sigma)/3 [Pa]
STATE_NAMES = tuple([f"Fp_{i}{j}" for i in range(1, 4) for j in range(1, 4)]
                    + ["eps_p", "gdot_p", "w_p", "theta_init", "chain_ratio_N", "chain_ratio_I",
                       "pressure"])
N_SBASE = len(STATE_NAMES)

S_FP = STATE_NAMES.index("Fp_11")
S_EPSP = STATE_NAMES.index("eps_p")
S_GDOT = STATE_NAMES.index("gdot_p")
S_WP = STATE_NAMES.index("w_p")
S_THINIT = STATE_NAMES.index("theta_init")
S_CHAIN_N = STATE_NAMES.index("chain_ratio_N")
S_CHAIN_I = STATE_NAMES.index("chain_ratio_I")
S_PRESS = STATE_NAMES.index("pressure")

# ---- status codes ----------------------------------------------------------------------------
#: (name, message) of every status a kernel or compiled driver returns, keyed by its code
STATUS = {
    -1: ("ST_DEFERRED", "left by the block kernel for the point kernel (never returned to users)"),
    0: ("ST_OK", "ok"),
    1: ("ST_LOCK_N", "network N reached its locking stretch (lambda/lambda_L >= 1)"),
    2: ("ST_LOCK_I", "network I reached its locking stretch (lambda_e/lambda_L >= 1)"),
    3: ("ST_BAD_F", "invalid deformation gradient (NaN/inf or det F <= 0: inverted element)"),
    4: ("ST_NEWTON", "local flow Newton failed after 64 sub-steps"),
    5: ("ST_BAD_THETA", "invalid temperature (NaN or <= 0 K)"),
    6: ("ST_BAD_DT", "invalid time step (NaN or <= 0 s)"),
    7: ("ST_BAD_STATE", "invalid state (plastic deformation gradient not invertible)"),
    8: ("ST_DRIVER", "Newton on the free (stress-controlled) components did not converge after 32 "
                     "sub-increments"),
}
STATUS_MESSAGES = {code: msg for code, (_, msg) in STATUS.items()}
_CODE = {name: code for code, (name, _) in STATUS.items()}
ST_DEFERRED = _CODE["ST_DEFERRED"]
ST_OK = _CODE["ST_OK"]
ST_LOCK_N = _CODE["ST_LOCK_N"]
ST_LOCK_I = _CODE["ST_LOCK_I"]
ST_BAD_F = _CODE["ST_BAD_F"]
ST_NEWTON = _CODE["ST_NEWTON"]
ST_BAD_THETA = _CODE["ST_BAD_THETA"]
ST_BAD_DT = _CODE["ST_BAD_DT"]
ST_BAD_STATE = _CODE["ST_BAD_STATE"]
ST_DRIVER = _CODE["ST_DRIVER"]

SQ23 = math.sqrt(2.0 / 3.0)
THIRD = 1.0 / 3.0
