"""``Material``: a parameter set bound to its compiled kernel (paper eqs. 1-11).

This is the public interface of the constitutive kernel for every caller: the material-point
drivers (``bcpmat.drivers``), finite-element codes (``impact``) and users' own scripts.

What an FE code needs, and nothing else:

* ``Material.update(F_n, F_np1, dt, theta, state, adiabatic=True, threads=False)``: the stress
  update of N points (``threads=True`` runs chunks of points in parallel threads; same result bit
  for bit); failures raise :class:`MaterialPointError` naming the point;
* ``Material.init_state(n, theta_init)``, ``Material.n_state``, ``Material.state_names`` and
  ``Material.state_index(name)``: the state row, read by name, never by a literal column;
* ``Material.small_strain_moduli()`` and ``Material.params`` (``rho``, ``cp``, ...).

``Material.compiled`` is the generated kernel module (``update_points``, ``update_points_parallel``,
``point_update`` for other numba code, and the compiled driver loops ``drive_uniaxial`` /
``drive_mixed`` that ``bcpmat.drivers`` runs); its functions take the raw arrays of the layouts in
``bcpmat._kernel_layout``.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from bcpmat import codegen
from bcpmat._kernel_layout import (N_BASE, N_DERIVED, S_CHAIN_I, S_CHAIN_N, S_EPSP, S_FP, S_THINIT,
                                   STATE_NAMES, STATUS_MESSAGES)
from bcpmat.effects import get_effect
from bcpmat.errors import BcpError, InputError, UnknownNameError
from bcpmat.params import MaterialParameters

__all__ = ["Material", "MaterialUpdate", "MaterialPointError", "STATUS_MESSAGES", "STATE_NAMES"]


class MaterialPointError(BcpError, RuntimeError):
    """A material point could not be updated; the message names the point, status and values;
    ``index`` is the failing point within the call and ``status`` its code
    (``bcpmat._kernel_layout.STATUS``)."""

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
        return self.state[:, S_EPSP]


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
        offsets = []
        off = N_BASE + N_DERIVED
        for eff in effects:
            offsets.append(off)
            off += len(eff.parameters)
        self.effects = effects
        #: the generated kernel module (see the module docstring)
        self.compiled = codegen.kernel_module(effects, offsets)
        self.n_state = len(STATE_NAMES)
        self.kernel = self.compiled.update_points
        self.point_update = self.compiled.point_update

    # ------------------------------------------------------------------ state
    @property
    def state_names(self) -> tuple[str, ...]:
        """Names of the state variables, in column order (``bcpmat._kernel_layout.STATE_NAMES``)."""
        return STATE_NAMES

    def state_index(self, name: str) -> int:
        """Column of state variable ``name`` (e.g. ``"eps_p"``, ``"Fp_11"``, ``"w_p"``)."""
        try:
            return STATE_NAMES.index(name)
        except ValueError:
            raise UnknownNameError(f"no state variable {name!r}; the state holds {', '.join(STATE_NAMES)}") from None

    def init_state(self, n: int, theta_init: float | np.ndarray = 293.0) -> np.ndarray:
        """Virgin state of ``n`` points: Fp = I, no plastic strain; ``theta_init`` is stored for
        effects that relax towards the initial temperature."""
        st = np.zeros((int(n), self.n_state))
        st[:, [S_FP, S_FP + 4, S_FP + 8]] = 1.0
        st[:, S_THINIT] = theta_init
        st[:, S_CHAIN_N] = 1.0 / self.params.lambda_L_N
        st[:, S_CHAIN_I] = 1.0 / self.params.lambda_L_I
        return st

    def small_strain_moduli(self) -> tuple[float, float]:
        """(K, G) in Pa (see :meth:`MaterialParameters.small_strain_moduli`)."""
        return self.params.small_strain_moduli()

    # ------------------------------------------------------------------ update
    def update(self, F_n, F_np1, dt: float, theta, state, adiabatic: bool = True,
               threads: bool = False) -> MaterialUpdate:
        """Stress update of N points over one increment (the compiled kernel).

        Parameters
        ----------
        F_n, F_np1 : (N, 3, 3) deformation gradients at t_n and t_{n+1}.
        dt : time increment [s].
        theta : (N,) temperatures at t_n [K].
        state : (N, n_state) state at t_n (not modified).
        adiabatic : apply Taylor-Quinney heating (eq. 11); ``False`` is isothermal.
        threads : run chunks of 512 points in parallel threads (``update_points_parallel``); the
            result is bit-identical to the serial call.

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
            raise InputError(f"F_n and F_np1 must have shape (N, 3, 3); got {F_n.shape} and {F_np1.shape}")
        theta = np.ascontiguousarray(np.broadcast_to(np.asarray(theta, dtype=np.float64), (n,)))
        state = np.ascontiguousarray(state, dtype=np.float64)
        if state.shape != (n, self.n_state):
            raise InputError(f"state must have shape ({n}, {self.n_state}); got {state.shape}")
        sig = np.empty((n, 3, 3))
        st_out = np.empty_like(state)
        th_out = np.empty(n)
        diss = np.empty(n)
        status = np.zeros(n, dtype=np.int64)
        kernel = self.compiled.update_points_parallel if threads else self.kernel
        kernel(F_n, F_np1, float(dt), theta, state, self.vector, bool(adiabatic), sig, st_out, th_out, diss, status)
        bad = np.flatnonzero(status)
        if bad.size:
            i = int(bad[0])
            code = int(status[i])
            detF = float(np.linalg.det(F_np1[i])) if np.all(np.isfinite(F_np1[i])) else float("nan")
            raise MaterialPointError(
                f"material point {i} (of {n}; {bad.size} failing): {STATUS_MESSAGES.get(code, code)}; "
                f"det F = {detF:.6g}, theta = {theta[i]:.6g} K, dt = {dt:.6g} s, "
                f"chain ratios N/I at t_n = {state[i, S_CHAIN_N]:.4f}/{state[i, S_CHAIN_I]:.4f}",
                index=i, status=code,
            )
        return MaterialUpdate(sig, st_out, th_out, diss)
