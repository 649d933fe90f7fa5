"""``Material``: a parameter set bound to its compiled kernel (paper eqs. 1-11).

Python-facing wrapper around the compiled, vectorised stress update.  The FE module and the
material-point drivers call the very same compiled functions (``Material.kernel`` is the
vectorised update, ``Material.point_update`` the per-point one, callable from other numba code).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from bcpmat import codegen
from bcpmat.effects import get_effect
from bcpmat.errors import BcpError
from bcpmat.params import MaterialParameters

__all__ = ["Material", "MaterialUpdate", "MaterialPointError", "STATUS_MESSAGES", "STATE_NAMES"]

STATUS_MESSAGES = {
    1: "network N reached its locking stretch (lambda/lambda_L >= 1)",
    2: "network I reached its locking stretch (lambda_e/lambda_L >= 1)",
    3: "invalid deformation gradient (NaN/inf or det F <= 0: inverted element)",
    4: "local flow Newton failed after 64 sub-steps",
    5: "invalid temperature (NaN or <= 0 K)",
    6: "invalid time step (NaN or <= 0 s)",
    7: "invalid state (plastic deformation gradient not invertible)",
}

#: names of the base state variables, in state-vector order
STATE_NAMES = tuple([f"Fp_{i}{j}" for i in range(1, 4) for j in range(1, 4)]
                    + ["eps_p", "gdot_p", "w_p", "theta_init", "chain_ratio_N", "chain_ratio_I", "pressure"])


class MaterialPointError(BcpError, RuntimeError):
    """A material point could not be updated; the message names the point, status and values."""

    def __init__(self, message: str, index: int = -1, status: int = 0):
        super().__init__(message)
        self.index = index
        self.status = status


@dataclass
class MaterialUpdate:
    """Result of :meth:`Material.update` (arrays over points)."""

    sigma: np.ndarray        #: (N, 3, 3) Cauchy stress [Pa]
    state: np.ndarray        #: (N, n_state) new state
    theta: np.ndarray        #: (N,) new temperature [K]
    dissipation: np.ndarray  #: (N,) plastic work increment [J/m^3]

    @property
    def eps_p(self) -> np.ndarray:
        """(N,) equivalent plastic strain (eq. 8)."""
        return self.state[:, 9]


class Material:
    """A two-network BCP material with its compiled kernel.

    Parameters
    ----------
    params : MaterialParameters
        validated parameter set (e.g. ``bcpmat.presets.table2()``).
    langevin : str
        inverse-Langevin method: ``exact`` (default), ``cohen``, ``jedynak``, ``bergstrom``, ``kroger``.
    """

    def __init__(self, params: MaterialParameters, langevin: str = "exact"):
        if not isinstance(params, MaterialParameters):
            raise TypeError(f"Material needs MaterialParameters, got {type(params).__name__}")
        self.params = params
        self.langevin = langevin
        self.vector = params.kernel_vector(langevin)
        effects = [get_effect(e["name"]) for e in params.effects]
        offsets, off = [], None
        from bcpmat.params import N_BASE, N_DERIVED
        off = N_BASE + N_DERIVED
        for eff in effects:
            offsets.append(off)
            off += len(eff.parameters)
        self.effects = effects
        self._mod = codegen.kernel_module(effects, offsets)
        self.n_state = self._mod.N_SBASE
        self.kernel = self._mod.update_points
        self.point_update = self._mod.point_update

    # ------------------------------------------------------------------ state
    def init_state(self, n: int, theta_init: float | np.ndarray = 293.0) -> np.ndarray:
        """Virgin state of ``n`` points: Fp = I, no plastic strain; ``theta_init`` is stored for
        effects that relax towards the initial temperature."""
        st = np.zeros((int(n), self.n_state))
        st[:, [0, 4, 8]] = 1.0
        st[:, 12] = theta_init
        st[:, 13] = 1.0 / self.params.lambda_L_N
        st[:, 14] = 1.0 / self.params.lambda_L_I
        return st

    def small_strain_moduli(self) -> tuple[float, float]:
        """(K, G) in Pa (see :meth:`MaterialParameters.small_strain_moduli`)."""
        return self.params.small_strain_moduli()

    # ------------------------------------------------------------------ update
    def update(self, F_n, F_np1, dt: float, theta, state, adiabatic: bool = True) -> MaterialUpdate:
        """Stress update of N points over one increment (the compiled kernel).

        Parameters
        ----------
        F_n, F_np1 : (N, 3, 3) deformation gradients at t_n and t_{n+1}.
        dt : time increment [s].
        theta : (N,) temperatures at t_n [K].
        state : (N, n_state) state at t_n (not modified).
        adiabatic : apply Taylor-Quinney heating (eq. 11); ``False`` is isothermal.

        Raises
        ------
        MaterialPointError
            naming the first failing point, the reason and its det F / temperature.
        """
        F_n = np.ascontiguousarray(F_n, dtype=np.float64)
        F_np1 = np.ascontiguousarray(F_np1, dtype=np.float64)
        if F_np1.ndim == 2:
            F_n, F_np1 = F_n[None], F_np1[None]
        n = F_np1.shape[0]
        if F_np1.shape != (n, 3, 3) or F_n.shape != (n, 3, 3):
            raise ValueError(f"F_n and F_np1 must have shape (N, 3, 3); got {F_n.shape} and {F_np1.shape}")
        theta = np.ascontiguousarray(np.broadcast_to(np.asarray(theta, dtype=np.float64), (n,)))
        state = np.ascontiguousarray(state, dtype=np.float64)
        if state.shape != (n, self.n_state):
            raise ValueError(f"state must have shape ({n}, {self.n_state}); got {state.shape}")
        sig = np.empty((n, 3, 3))
        st_out = np.empty_like(state)
        th_out = np.empty(n)
        diss = np.empty(n)
        status = np.zeros(n, dtype=np.int64)
        self.kernel(F_n, F_np1, float(dt), theta, state, self.vector, bool(adiabatic), sig, st_out, th_out, diss, status)
        bad = np.flatnonzero(status)
        if bad.size:
            i = int(bad[0])
            code = int(status[i])
            detF = float(np.linalg.det(F_np1[i])) if np.all(np.isfinite(F_np1[i])) else float("nan")
            raise MaterialPointError(
                f"material point {i} (of {n}; {bad.size} failing): {STATUS_MESSAGES.get(code, code)}; "
                f"det F = {detF:.6g}, theta = {theta[i]:.6g} K, dt = {dt:.6g} s, "
                f"chain ratios N/I at t_n = {state[i, 13]:.4f}/{state[i, 14]:.4f}",
                index=i, status=code,
            )
        return MaterialUpdate(sig, st_out, th_out, diss)
