"""Arruda-Boyce (eight-chain) hyperelasticity for FE bodies: the PDMS launch membrane of the
alpha-LIPIT set-up (paper Table 1: mu = 2.5 MPa, kappa = 100 MPa, lambda_L = 1.28, rho = 970 kg/m^3).

Written for the FE side, independently of ``bcpmat`` (its own inverse Langevin and stress code),
and checked against the bcpmat drivers with the same parameters (``tests/impact/test_launch*``).
Two forms of the same model:

``exact`` (paper eq. 4, bcpmat's network N)
    sigma = mu / (J lam*) L^-1(lam*/lambda_L) / L^-1(1/lambda_L) dev(b*) + kappa (J - 1) I,
    b* = J^(-2/3) F F^T, lam* = sqrt(tr b* / 3); the initial shear modulus is mu.  The inverse
    Langevin function is singular at the locking stretch: a chain stretch reaching lambda_L is a
    material failure naming the element.
``abaqus`` (the form Abaqus/Explicit's ``*HYPERELASTIC, ARRUDA-BOYCE`` uses, the paper's solver)
    W = mu sum_{i=1..5} C_i / lambda_L^(2i-2) (I1*^i - 3^i) + (kappa/2) ((J^2 - 1)/2 - ln J),
    C = (1/2, 1/20, 11/1050, 19/7000, 519/673750): the first five terms of the series of the
    eight-chain energy, with no singularity at lambda_L; sigma = (2/J) W_1 dev(b*) + (kappa/2)
    (J - 1/J) I.  Its initial shear modulus is mu (1 + 3/(5 lambda_L^2) + 99/(175 lambda_L^4) +
    513/(875 lambda_L^6) + 42039/(67375 lambda_L^8)) = 1.80 mu for lambda_L = 1.28.

Compact axisymmetric arrays as everywhere in ``impact``: F5 = [F_rr, F_rz, F_zr, F_zz, F_tt],
sigma4 = [s_rr, s_zz, s_rz, s_tt] (Pa).  The material also reports its current tangent moduli, so
that the solver's stable time step follows the stiffening near the locking stretch.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from bcpmat.errors import InputError

from .materials import MaterialPointFailure, MaterialResponse

__all__ = ["ArrudaBoyce", "pdms_table1", "FORMS"]

FORMS = ("exact", "abaqus")
_C = (0.5, 1.0 / 20.0, 11.0 / 1050.0, 19.0 / 7000.0, 519.0 / 673750.0)


@njit(cache=True)
def _inv_langevin(x):
    """L^-1(x) for 0 <= x < 1: Cohen's Pade start, Newton on coth(y) - 1/y = x to 1e-14."""
    if x < 1e-8:
        return 3.0 * x
    y = x * (3.0 - x * x) / (1.0 - x * x)
    for _ in range(50):
        if y < 1e-4:
            L = y / 3.0 - y ** 3 / 45.0
            dL = 1.0 / 3.0 - y * y / 15.0
        else:
            c = 1.0 / np.tanh(y)
            L = c - 1.0 / y
            dL = 1.0 - c * c + 1.0 / (y * y)
        dy = (L - x) / dL
        y -= dy
        if abs(dy) <= 1e-14 * y:
            break
    return y


@njit(cache=True)
def ab_kernel(F5, p, sigma, Kt, Gt, status):
    """Stress and tangent moduli of N points.  p = [mu, kappa, lambda_L, form (0 exact, 1 abaqus),
    L^-1(1/lambda_L)].  status[k] = 0 ok, 1 inverted F, 2 locking stretch reached (exact form)."""
    mu, kappa, lamL, form, y0 = p[0], p[1], p[2], p[3], p[4]
    for k in range(F5.shape[0]):
        status[k] = 0
        frr, frz, fzr, fzz, ftt = F5[k, 0], F5[k, 1], F5[k, 2], F5[k, 3], F5[k, 4]
        J = (frr * fzz - frz * fzr) * ftt
        if not (J > 0.0) or not np.isfinite(J):
            status[k] = 1
            continue
        s = J ** (-2.0 / 3.0)
        brr = s * (frr * frr + frz * frz)
        bzz = s * (fzr * fzr + fzz * fzz)
        brz = s * (frr * fzr + frz * fzz)
        btt = s * ftt * ftt
        I1 = brr + bzz + btt
        lam = np.sqrt(I1 / 3.0)
        if form == 0.0:
            x = lam / lamL
            if not (x < 1.0):
                status[k] = 2
                continue
            y = _inv_langevin(x)
            c = mu / (J * lam) * y / y0             # dev-stress factor
            p_ = kappa * (J - 1.0)
            # tangent: the secant factor plus its growth with lam (dy/dx from L'(y))
            if y < 1e-4:
                dLdy = 1.0 / 3.0
            else:
                ch = 1.0 / np.tanh(y)
                dLdy = 1.0 - ch * ch + 1.0 / (y * y)
            g = y / (lam * y0) + (1.0 / (lamL * dLdy)) / y0
            Gt[k] = mu * max(g, 1.0)
            Kt[k] = kappa * J
        else:
            W1 = 0.0
            W11 = 0.0
            for i in range(5):
                a = _C[i] / lamL ** (2 * i)
                W1 += mu * (i + 1) * a * I1 ** i
                if i >= 1:
                    W11 += mu * (i + 1) * i * a * I1 ** (i - 1)
            c = 2.0 * W1 / J
            p_ = 0.5 * kappa * (J - 1.0 / J)
            Gt[k] = 2.0 * W1 + 4.0 * W11 * I1
            Kt[k] = 0.5 * kappa * (J + 1.0 / J)
        tr3 = I1 / 3.0
        sigma[k, 0] = c * (brr - tr3) + p_
        sigma[k, 1] = c * (bzz - tr3) + p_
        sigma[k, 2] = c * brz
        sigma[k, 3] = c * (btt - tr3) + p_


@dataclass
class ArrudaBoyce:
    """Compressible Arruda-Boyce eight-chain solid (see the module docstring).

    Parameters: ``mu`` [Pa], ``kappa`` [Pa], ``lambda_L`` (> 1), ``rho`` [kg/m^3], ``form``
    (``"abaqus"`` default, the paper's solver's form; ``"exact"`` = paper eq. 4), ``cp`` [J/(kg K)]
    (only for frictional heat into the body).
    """

    mu: float
    kappa: float
    lambda_L: float
    rho: float
    form: str = "abaqus"
    cp: float = 1460.0
    name: str = "Arruda-Boyce"

    n_state = 0
    fused = False

    def __post_init__(self):
        for key in ("mu", "kappa", "rho", "cp"):
            v = getattr(self, key)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise InputError(f"ArrudaBoyce {self.name!r}: {key} must be a positive number, got {v!r}")
        if not (math.isfinite(self.lambda_L) and self.lambda_L > 1.0):
            raise InputError(f"ArrudaBoyce {self.name!r}: lambda_L must be > 1, got {self.lambda_L!r}")
        if self.form not in FORMS:
            raise InputError(f"ArrudaBoyce {self.name!r}: form must be one of {FORMS}, got {self.form!r}")
        y0 = _inv_langevin(1.0 / self.lambda_L)
        self._p = np.array([self.mu, self.kappa, self.lambda_L, 0.0 if self.form == "exact" else 1.0, y0])

    def initial_shear_modulus(self) -> float:
        if self.form == "exact":
            return self.mu
        L2 = self.lambda_L ** 2
        return self.mu * (1 + 3 / (5 * L2) + 99 / (175 * L2 ** 2) + 513 / (875 * L2 ** 3) + 42039 / (67375 * L2 ** 4))

    def moduli(self):
        K = self.kappa
        return float(K), float(self.initial_shear_modulus())

    def init_state(self, n: int, temperature: float = 293.0) -> np.ndarray:
        return np.zeros((n, 0))

    def stress(self, F5):
        """(sigma4, K_t, G_t) of the compact gradients F5 (N, 5); raises MaterialPointFailure."""
        F5 = np.ascontiguousarray(F5, dtype=float)
        n = F5.shape[0]
        sig = np.empty((n, 4))
        Kt = np.empty(n)
        Gt = np.empty(n)
        status = np.zeros(n, np.int64)
        ab_kernel(F5, self._p, sig, Kt, Gt, status)
        if status.any():
            k = int(np.flatnonzero(status)[0])
            why = {1: "inverted deformation gradient (det F <= 0)",
                   2: f"chain stretch reached the locking stretch lambda_L = {self.lambda_L:g} (exact form)"}
            raise MaterialPointFailure(f"{self.name} point {k}: {why[int(status[k])]} "
                                       f"(F5 = {np.array2string(F5[k], precision=4)})", index=k)
        return sig, Kt, Gt

    def update(self, F_n, F_np1, dt, theta, state) -> MaterialResponse:
        sig, Kt, Gt = self.stress(F_np1)
        self.tangent = (Kt, Gt)
        n = sig.shape[0]
        return MaterialResponse(sig, state, np.asarray(theta, float).copy(), np.zeros(n), np.zeros(n))


def pdms_table1(form: str = "abaqus") -> ArrudaBoyce:
    """The cross-linked PDMS launch membrane of Table 1 (mu 2.5 MPa, kappa 100 MPa, lambda_L 1.28,
    rho 970 kg/m^3).  cp = 1460 J/(kg K) is an assumption (a usual PDMS value; the paper gives
    none), used only for frictional heat into the membrane."""
    return ArrudaBoyce(mu=2.5e6, kappa=100e6, lambda_L=1.28, rho=970.0, form=form, name="PDMS membrane (Table 1)")
