"""Materials for the impact solver.

FE-only laws (compiled here): :class:`LinearElastic` (the Table 1 silicon substrate) and
:class:`JohnsonCook` (J2 plasticity with Johnson-Cook hardening, rate and thermal softening, for
metal particles and the Taylor-bar check).  :class:`BCPMaterial` wraps any ``bcpmat`` material
(paper eqs. 1-11, Table 2) through the same compiled kernel the material-point drivers use.

All materials share one protocol used by :mod:`impact.solver`::

    mat.rho                      reference density (kg/m^3)
    mat.n_state                  number of state variables per point
    mat.init_state(n, temperature) -> (n, n_state)
    mat.moduli() -> (K, G)       small-strain bulk and shear moduli (Pa)
    mat.cp                       specific heat (J/(kg K)) for frictional heating
    mat.update(F_n, F_np1, dt, theta, state) -> MaterialResponse

with compact axisymmetric deformation gradients ``F5 = [F_rr, F_rz, F_zr, F_zz, F_tt]`` and the
compact Cauchy stress ``s4 = [s_rr, s_zz, s_rz, s_tt]`` (Pa, tension positive).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from bcpmat.errors import BcpError, InputError

from .element import svk_stress as _svk

__all__ = [
    "MaterialResponse",
    "MaterialPointFailure",
    "LinearElastic",
    "JohnsonCook",
    "BCPMaterial",
    "silicon_table1",
    "ofhc_copper",
    "compact_to_full",
    "full_to_compact",
]


class MaterialPointFailure(BcpError, RuntimeError):
    """A material update failed; the message names the point and the values; ``index`` is the
    failing point within the update call (-1 when unknown)."""

    def __init__(self, message: str, index: int = -1):
        super().__init__(message)
        self.index = index


@dataclass
class MaterialResponse:
    """Result of one material update over N points.

    sigma : (N, 4) Cauchy stress, compact, Pa
    state : (N, n_state) new state (the input is not modified)
    theta : (N,) temperature after the step, K (adiabatic heating eq. 11 included)
    dissipation : (N,) plastic work increment per unit current volume over the step, J/m^3
    eps_p : (N,) equivalent plastic strain (-)
    """

    sigma: np.ndarray
    state: np.ndarray
    theta: np.ndarray
    dissipation: np.ndarray
    eps_p: np.ndarray


# ----------------------------------------------------------------------------- linear elastic
@dataclass
class LinearElastic:
    """Isotropic linear elasticity (St Venant-Kirchhoff at finite strain: objective, exactly
    hyperelastic, identical to Hooke's law at small strain).

    Parameters
    ----------
    E : Young's modulus (Pa);  nu : Poisson's ratio;  rho : density (kg/m^3);
    cp : specific heat (J/(kg K)), only used to convert frictional heat into temperature.
    """

    E: float
    nu: float
    rho: float
    cp: float = 700.0
    name: str = "linear elastic"

    n_state = 0
    fused = True  # the solver computes its stress inside the element kernel

    def __post_init__(self):
        for key in ("E", "rho", "cp"):
            val = getattr(self, key)
            if not np.isfinite(val) or val <= 0:
                raise InputError(f"LinearElastic: {key} must be positive, got {val!r}")
        if not (-1.0 < self.nu < 0.5):
            raise InputError(f"LinearElastic: Poisson's ratio must be in (-1, 0.5), got {self.nu}")

    @property
    def lam(self) -> float:
        return self.E * self.nu / ((1 + self.nu) * (1 - 2 * self.nu))

    @property
    def mu(self) -> float:
        return self.E / (2 * (1 + self.nu))

    def moduli(self):
        return self.E / (3 * (1 - 2 * self.nu)), self.mu

    def init_state(self, n: int, temperature: float = 293.0) -> np.ndarray:
        return np.zeros((n, 0))

    def update(self, F_n, F_np1, dt, theta, state) -> MaterialResponse:
        """Stress of N points (the solver computes it inside the element kernel instead)."""
        n = F_np1.shape[0]
        sig = np.empty((n, 4))
        _svk_points(np.ascontiguousarray(F_np1, dtype=float), self.lam, self.mu, sig)
        return MaterialResponse(sig, state.copy(), theta.copy(), np.zeros(n), np.zeros(n))


@njit(cache=True)
def _svk_points(F5, lam, mu, sig):
    for k in range(F5.shape[0]):
        a, b, c, d = _svk(F5[k, 0], F5[k, 1], F5[k, 2], F5[k, 3], F5[k, 4], lam, mu)
        sig[k, 0] = a
        sig[k, 1] = b
        sig[k, 2] = c
        sig[k, 3] = d


def silicon_table1() -> LinearElastic:
    """Silicon wafer substrate of Table 1: rho = 2.2 g/cm^3, E = 73.1 GPa, nu = 0.17.
    cp = 700 J/(kg K) is an assumption (not in the paper), used only for frictional heating."""
    return LinearElastic(E=73.1e9, nu=0.17, rho=2200.0, cp=700.0, name="silicon (Table 1)")


# ----------------------------------------------------------------------------- Johnson-Cook
@njit(cache=True)
def _eig2(a, b, c):
    """Eigen-decomposition of the symmetric 2x2 [[a, c], [c, b]]: (l1, l2, cos, sin)."""
    m = 0.5 * (a + b)
    d = np.sqrt((0.5 * (a - b)) ** 2 + c * c)
    th = 0.5 * np.arctan2(2.0 * c, a - b)
    return m + d, m - d, np.cos(th), np.sin(th)


@njit(cache=True)
def _jc_flow(ep, rate, T, A, B, n, C, m, eps0, Troom, Tmelt):
    """Johnson-Cook flow stress (Pa) and d(sigma_y)/d(ep) at fixed rate term."""
    epc = max(ep, 1e-12)
    hard = A + B * epc ** n
    dhard = n * B * epc ** (n - 1.0) if ep > 1e-12 else 0.0
    if rate > eps0:
        fr = 1.0 + C * np.log(rate / eps0)
    else:
        fr = 1.0
    ts = (T - Troom) / (Tmelt - Troom)
    if ts <= 0.0:
        ft = 1.0
    elif ts >= 1.0:
        ft = 0.0
    else:
        ft = 1.0 - ts ** m
    return hard * fr * ft, dhard * fr * ft, hard * ft, fr


@njit(cache=True)
def jc_kernel(F_n, F_np1, dt, theta, state, p, sigma, state_out, theta_out, dissip, status):
    """Johnson-Cook J2 update at finite strain (elastic logarithmic strain, radial return in
    principal Kirchhoff space, exponential-map update of b_e).

    p = [E, nu, rho, cp, beta, A, B, n, C, m, eps0, T_room, T_melt, adiabatic]
    state = [be_rr, be_zz, be_rz, be_tt, eps_p]
    The Taylor-Quinney heating dT = beta tau_y d(eps_p) / (rho0 cp) is the metal form of eq. 11.
    status[k] = 0 ok, 1 inverted F, 2 return mapping failed.
    """
    E, nu, rho, cp, beta = p[0], p[1], p[2], p[3], p[4]
    A, B, n, C, m, eps0, Troom, Tmelt, adiab = p[5], p[6], p[7], p[8], p[9], p[10], p[11], p[12], p[13]
    K = E / (3.0 * (1.0 - 2.0 * nu))
    G = E / (2.0 * (1.0 + nu))
    for k in range(F_np1.shape[0]):
        status[k] = 0
        a, bq, cq, d, tt = F_n[k, 0], F_n[k, 1], F_n[k, 2], F_n[k, 3], F_n[k, 4]
        detn = a * d - bq * cq
        J = (F_np1[k, 0] * F_np1[k, 3] - F_np1[k, 1] * F_np1[k, 2]) * F_np1[k, 4]
        if detn <= 0.0 or tt <= 0.0 or J <= 0.0:
            status[k] = 1
            continue
        # relative deformation gradient f = F_np1 F_n^-1 (2x2 block and hoop)
        i11 = d / detn
        i12 = -bq / detn
        i21 = -cq / detn
        i22 = a / detn
        f11 = F_np1[k, 0] * i11 + F_np1[k, 1] * i21
        f12 = F_np1[k, 0] * i12 + F_np1[k, 1] * i22
        f21 = F_np1[k, 2] * i11 + F_np1[k, 3] * i21
        f22 = F_np1[k, 2] * i12 + F_np1[k, 3] * i22
        ftt = F_np1[k, 4] / tt
        b11, b22, b12, btt = state[k, 0], state[k, 1], state[k, 2], state[k, 3]
        ep = state[k, 4]
        # trial b_e = f b_e f^T
        t11 = f11 * b11 + f12 * b12
        t12 = f11 * b12 + f12 * b22
        t21 = f21 * b11 + f22 * b12
        t22 = f21 * b12 + f22 * b22
        B11 = t11 * f11 + t12 * f12
        B12 = t11 * f21 + t12 * f22
        B22 = t21 * f21 + t22 * f22
        Btt = ftt * ftt * btt
        l1, l2, cs, sn = _eig2(B11, B22, B12)
        if l1 <= 0.0 or l2 <= 0.0 or Btt <= 0.0:
            status[k] = 1
            continue
        e1 = 0.5 * np.log(l1)
        e2 = 0.5 * np.log(l2)
        e3 = 0.5 * np.log(Btt)
        ev = e1 + e2 + e3
        s1 = 2.0 * G * (e1 - ev / 3.0)
        s2 = 2.0 * G * (e2 - ev / 3.0)
        s3 = 2.0 * G * (e3 - ev / 3.0)
        q = np.sqrt(1.5 * (s1 * s1 + s2 * s2 + s3 * s3))
        T = theta[k]
        sy0, _, _, _ = _jc_flow(ep, 0.0, T, A, B, n, C, m, eps0, Troom, Tmelt)
        dg = 0.0
        sy = sy0
        if q > sy0:
            # solve g(dg) = q - 3 G dg - sy(ep + dg, dg/dt) = 0 on [0, q/(3G)] (g decreasing)
            lo = 0.0
            hi = q / (3.0 * G)
            dg = min(hi, (q - sy0) / (3.0 * G))
            ok = False
            for it in range(80):
                sy, dsy, hardft, fr = _jc_flow(ep + dg, dg / dt, T, A, B, n, C, m, eps0, Troom,
                                               Tmelt)
                g = q - 3.0 * G * dg - sy
                if abs(g) <= 1e-10 * max(q, 1.0):
                    ok = True
                    break
                if g > 0.0:
                    lo = dg
                else:
                    hi = dg
                dgr = 0.0
                if dg / dt > eps0:
                    dgr = hardft * C / dg
                slope = -3.0 * G - dsy - dgr
                new = dg - g / slope
                if not (new > lo and new < hi):
                    new = 0.5 * (lo + hi)
                if hi - lo <= 1e-15 * max(hi, 1e-30):
                    ok = True
                    break
                dg = new
            if not ok:
                status[k] = 2
                continue
            fac = 1.0 - 3.0 * G * dg / q
            s1 *= fac
            s2 *= fac
            s3 *= fac
            # elastic log strains after return
            e1 = ev / 3.0 + s1 / (2.0 * G)
            e2 = ev / 3.0 + s2 / (2.0 * G)
            e3 = ev / 3.0 + s3 / (2.0 * G)
        pk = K * ev
        tau1 = s1 + pk
        tau2 = s2 + pk
        tau3 = s3 + pk
        # Cauchy stress in the principal frame rotated back
        sigma[k, 0] = (tau1 * cs * cs + tau2 * sn * sn) / J
        sigma[k, 1] = (tau1 * sn * sn + tau2 * cs * cs) / J
        sigma[k, 2] = (tau1 - tau2) * cs * sn / J
        sigma[k, 3] = tau3 / J
        x1 = np.exp(2.0 * e1)
        x2 = np.exp(2.0 * e2)
        state_out[k, 0] = x1 * cs * cs + x2 * sn * sn
        state_out[k, 1] = x1 * sn * sn + x2 * cs * cs
        state_out[k, 2] = (x1 - x2) * cs * sn
        state_out[k, 3] = np.exp(2.0 * e3)
        state_out[k, 4] = ep + dg
        w = sy * dg  # Kirchhoff plastic work per unit reference volume
        dissip[k] = w / J
        theta_out[k] = T + (beta * w / (rho * cp) if adiab > 0.5 else 0.0)


@dataclass
class JohnsonCook:
    """J2 plasticity with Johnson-Cook flow stress

        sigma_y = (A + B eps_p^n) (1 + C ln(max(eps_p_dot/eps0, 1))) (1 - T*^m),
        T* = (T - T_room)/(T_melt - T_room),

    at finite strain (logarithmic elastic strain, Kirchhoff radial return).  Adiabatic heating
    dT = beta sigma_y d(eps_p) / (rho cp) (the eq. 11 form).  Units: Pa, K, kg/m^3, J/(kg K).
    """

    E: float
    nu: float
    rho: float
    A: float
    B: float
    n: float
    C: float
    m: float
    T_melt: float
    T_room: float = 293.0
    eps0: float = 1.0
    cp: float = 383.0
    beta: float = 0.9
    adiabatic: bool = True
    name: str = "Johnson-Cook"

    n_state = 5
    fused = False

    def __post_init__(self):
        for key in ("E", "rho", "A", "cp", "eps0", "n", "m"):
            val = getattr(self, key)
            if not np.isfinite(val) or val <= 0:
                raise InputError(f"JohnsonCook: {key} must be positive, got {val!r}")
        if self.T_melt <= self.T_room:
            raise InputError("JohnsonCook: T_melt must exceed T_room")
        if not (-1.0 < self.nu < 0.5):
            raise InputError(f"JohnsonCook: Poisson's ratio must be in (-1, 0.5), got {self.nu}")
        self._p = np.array([self.E, self.nu, self.rho, self.cp, self.beta, self.A, self.B,
                            self.n, self.C, self.m, self.eps0, self.T_room, self.T_melt,
                            1.0 if self.adiabatic else 0.0])

    def moduli(self):
        return self.E / (3 * (1 - 2 * self.nu)), self.E / (2 * (1 + self.nu))

    def init_state(self, n: int, temperature: float = 293.0) -> np.ndarray:
        s = np.zeros((n, 5))
        s[:, 0] = s[:, 1] = s[:, 3] = 1.0
        return s

    def update(self, F_n, F_np1, dt, theta, state) -> MaterialResponse:
        n = F_np1.shape[0]
        sig = np.empty((n, 4))
        st = np.empty_like(state)
        th = np.empty(n)
        dis = np.empty(n)
        status = np.zeros(n, np.int64)
        jc_kernel(F_n, F_np1, float(dt), theta, state, self._p, sig, st, th, dis, status)
        if np.any(status):
            k = int(np.flatnonzero(status)[0])
            why = {1: "inverted deformation gradient", 2: "return mapping did not converge"}
            raise MaterialPointFailure(
                f"Johnson-Cook point {k}: {why.get(int(status[k]), 'failure')} "
                f"(F = {np.array2string(F_np1[k], precision=4)}, eps_p = {state[k, 4]:.4g})",
                index=k)
        return MaterialResponse(sig, st, th, dis, st[:, 4].copy())


def ofhc_copper() -> JohnsonCook:
    """OFHC copper, Johnson and Cook (1983): A = 90 MPa, B = 292 MPa, n = 0.31, C = 0.025,
    m = 1.09, T_melt = 1356 K; rho = 8900 kg/m^3 (Wilkins-Guinan), E = 124 GPa, nu = 0.34,
    cp = 383 J/(kg K), beta = 0.9, T_room = 294 K (the Wilkins-Guinan tests)."""
    return JohnsonCook(E=124e9, nu=0.34, rho=8900.0, A=90e6, B=292e6, n=0.31, C=0.025, m=1.09,
                       T_melt=1356.0, T_room=294.0, eps0=1.0, cp=383.0, beta=0.9,
                       name="OFHC Cu (Johnson-Cook 1983)")


# ----------------------------------------------------------------------------- bcpmat adapter
def compact_to_full(F5: np.ndarray) -> np.ndarray:
    """(N,5) compact -> (N,3,3) with ordering (r, z, theta)."""
    n = F5.shape[0]
    F = np.zeros((n, 3, 3))
    F[:, 0, 0] = F5[:, 0]
    F[:, 0, 1] = F5[:, 1]
    F[:, 1, 0] = F5[:, 2]
    F[:, 1, 1] = F5[:, 3]
    F[:, 2, 2] = F5[:, 4]
    return F


def full_to_compact(S: np.ndarray) -> np.ndarray:
    """(N,3,3) symmetric Cauchy stress (r, z, theta) -> (N,4) [rr, zz, rz, tt]."""
    return np.stack([S[:, 0, 0], S[:, 1, 1], 0.5 * (S[:, 0, 1] + S[:, 1, 0]), S[:, 2, 2]], 1)


class BCPMaterial:
    """Any ``bcpmat`` material (paper eqs. 1-11; Table 2 preset by default) through bcpmat's public
    kernel interface ``bcpmat.Material.update`` (the same compiled kernel as the bcpmat drivers;
    ``threads=True`` runs chunks of 512 points in parallel, bit-identical to the serial call).

    Parameters
    ----------
    params : bcpmat.MaterialParameters, path to a JSON parameter file, or None (Table 2 preset)
    adiabatic : bool, adiabatic heating eq. 11 inside the particle
    parallel : bool, multi-threaded material update (the solver may switch it per step)
    """

    fused = False

    def __init__(self, params=None, adiabatic: bool = True, parallel: bool = True):
        import bcpmat  # noqa: PLC0415  (heavy import kept out of module import)
        if params is None:
            params = bcpmat.presets.table2()
        elif isinstance(params, (str, bytes)) or hasattr(params, "__fspath__"):
            params = bcpmat.MaterialParameters.from_json(params)
        self.params = params
        self._mat = bcpmat.Material(params)
        self.adiabatic = bool(adiabatic)
        self.parallel = bool(parallel)
        self.rho = float(params.rho)
        self.cp = float(params.cp)
        self.n_state = int(self._mat.n_state)
        self.state_names = self._mat.state_names
        self.name = str(params.name)

    def state_index(self, name: str) -> int:
        """Column of a bcpmat state variable (``bcpmat.Material.state_index``)."""
        return self._mat.state_index(name)

    def moduli(self):
        K, G = self._mat.small_strain_moduli()
        return float(K), float(G)

    def init_state(self, n: int, temperature: float = 293.0) -> np.ndarray:
        return self._mat.init_state(n, theta_init=temperature)

    def update(self, F_n, F_np1, dt, theta, state) -> MaterialResponse:
        import bcpmat  # noqa: PLC0415
        try:
            out = self._mat.update(compact_to_full(F_n), compact_to_full(F_np1), float(dt),
                                   theta, state, adiabatic=self.adiabatic, threads=self.parallel)
        except bcpmat.MaterialPointError as exc:
            raise MaterialPointFailure(f"bcpmat: {exc}", index=exc.index) from exc
        return MaterialResponse(full_to_compact(out.sigma), out.state, out.theta, out.dissipation,
                                out.eps_p.copy())
