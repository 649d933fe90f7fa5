"""Layouts of the kernel's parameter vector and state rows (shared by the point kernel
``bcpmat._kernel_template`` and the block kernel ``bcpmat._kernel_block``).

The parameter vector is built by ``bcpmat.params.MaterialParameters.vector`` (base parameters in
``BASE_PARAMETERS`` order, then the derived entries, then the effects' parameters); the state
columns are named in ``bcpmat.material.STATE_NAMES``.
"""
import math

# ---- parameter vector layout (see bcpmat.params.BASE_PARAMETERS) ----
P_MU_I = 0
P_LL_I = 1
P_K_I = 2
P_MU_N = 3
P_LL_N = 4
P_K_N = 5
P_TAU = 6
P_M = 7
P_F1 = 8
P_E1 = 9
P_F2 = 10
P_E2 = 11
P_Q = 12
P_TH0 = 13
P_FTMIN = 14
P_RHO = 15
P_CP = 16
P_BETA = 17
P_GD0 = 18
P_ILMETH = 19
P_IL0_I = 20
P_IL0_N = 21
P_DIL0_I = 22
N_PBASE = 23

# ---- state vector layout ----
S_FP = 0
S_EPSP = 9
S_GDOT = 10
S_WP = 11
S_THINIT = 12
S_CHAIN_N = 13
S_CHAIN_I = 14
S_PRESS = 15
N_SBASE = 16

SQ23 = math.sqrt(2.0 / 3.0)
THIRD = 1.0 / 3.0
