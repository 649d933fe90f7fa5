"""Reference simulator of uniaxial-stress tests for the diagnosis benchmark (numpy/scipy only).

It shares no code with ``bcpmat``: the model equations are written here again from the paper
(eqs. 4-11) and ``CONVENTIONS.md``, in principal stretches, and integrated with scipy's
``solve_ivp`` (Radau, tight tolerances) instead of the kernel's implicit exponential map.  The
hidden effects of the benchmark are written here too, in functional forms that differ from every
form of the diagnostics' catalogue (``EFFECTS`` below; ``docs/diagnostics.md`` lists both).

Uniaxial stress (compression or tension) along axis 1, all tensors coaxial and diagonal:

    F  = diag(l1, l2, l2),  l1 = exp(-/+ eps(t)),  l2 from sigma_22 = 0        (eq. 1, stress-free sides)
    Fp = diag(lp, lp^-1/2, lp^-1/2),  Fe = F Fp^-1                              (det Fp = 1)
    sigma_N = eight-chain(F; mu_N, lambda_L_N, kappa_N)                         (eq. 4)
    sigma_I = eight-chain(Fe; mu_I, lambda_L_I, kappa_I)                        (eq. 5)
    eight-chain(a1, a2, a3): J = a1 a2 a3, b*_i = J^-2/3 a_i^2, lam = sqrt(sum b*_i / 3),
        sigma_i = mu / (J lam) L^-1(lam / lam_L) / L^-1(1 / lam_L) (b*_i - lam^2) + kappa (J - 1)
    tau = ||dev sigma_I|| (Frobenius),  gdot = gdot0 (tau / (f_eps f_theta tau_hat))^m    (eq. 6)
    f_eps = sum_i [f_i + (1 - f_i) exp(-eps_p / e_i)] / 2,  eps_p = |ln lp|     (eqs. 7, 8)
    f_theta = max(1 + q (theta - theta0) / theta0, f_theta_min)                 (eq. 9)
    d ln lp / dt = gdot dev(sigma_I)_11 / tau            (Fp_dot Fp^-1 = Dp, coaxial, no spin)
    d theta / dt = beta J tau gdot / (rho cp)  (adiabatic; per reference volume; eq. 11)
    sigma = sigma_I + sigma_N (+ effect stresses)                               (eq. 10)

The inverse Langevin function is solved to machine precision by Newton's method on
coth(x) - 1/x = y from Cohen's Pade start.  Units SI (Pa, s, K).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

__all__ = ["RefMaterial", "inverse_langevin", "eight_chain", "simulate", "simulate_path", "EFFECTS",
           "strain_path", "TABLE2"]

#: the paper's Table 2 (SI) with the conventions' assumptions rho = 1000, cp = 1350, beta = 0.9
TABLE2 = {"mu_I": 1148e6, "lambda_L_I": 4.59, "kappa_I": 2845e6, "mu_N": 4.2e6, "lambda_L_N": 2.8,
          "kappa_N": 246e6, "tau_hat": 15.43e6, "m": 5.29, "f1": 6e-5, "e1": 0.13, "f2": 2.2, "e2": 2.8,
          "q": -0.62, "theta0": 293.0, "f_theta_min": 0.01, "rho": 1000.0, "cp": 1350.0, "beta": 0.9,
          "gdot0": 1.0}

#: the benchmark's own effects (name -> parameter names); see ``_Model`` for the equations
EFFECTS = {
    # alternative forms of the catalogue's effects
    "beta_rising": ("beta_inf", "e_beta"),          # heating fraction rising with eps_p (thermal softening)
    "yield_rational": ("A_y", "e_y", "H_y"),        # rational softening + linear hardening (yield evolution)
    "arrhenius_flow": ("A_arr",),                   # flow resistance ~ exp(A (theta0/theta - 1)) (temperature-dependent flow)
    "pressure_additive": ("alpha_add",),            # additive pressure term in the yield condition
    "pressure_saturating": ("alpha_s", "p_s"),      # pressure term that saturates: alpha p / (1 + |p|/p_s)
    "network_exp_temperature": ("a_exp",),          # mu_N exp(a (theta/293 - 1)) (network temperature)
    "eyring_beta": ("s_b", "log10_gdot_b"),         # additive Eyring beta process (second flow process)
    "conduction_loss": ("c_loss",),                 # heat loss ~ (theta - theta_i)/sqrt(t) (partial adiabatic)
    "rate_power_modulus": ("c_pow",),               # mu_I (1 + c ((1 + d/1e-3)^0.1 - 1)) (rate-dependent modulus)
    "maxwell_network": ("G_M", "t_M"),              # Maxwell element in parallel (viscous network)
    # effects outside the catalogue
    "mullins_damage": ("D_m", "lam_d"),             # network N softened by its chain stretch
    "rate_locking": ("c_lock",),                    # locking stretch of N falls with log rate: 1 + (lam_L - 1)/(1 + c log10(1 + d/1e-3))
    "back_stress": ("H_b", "A_b"),                  # Armstrong-Frederick kinematic back stress in network I
    "rate_network_hardening": ("n_h",),             # mu_N (1 + d/1e-4)^n_h: network N stiffens with the rate
    "rate_hardening": ("H_r",),                     # flow resistance x (1 + H_r eps_p log10(1 + d/1e-4)): hardening grows with the rate
}


# ------------------------------------------------------------------------------ eight-chain
def inverse_langevin(y: float) -> float:
    """x with coth(x) - 1/x = y, |y| < 1 (Newton from Cohen's Pade start; relative error ~1e-15)."""
    if y == 0.0:
        return 0.0
    s = 1.0 if y > 0 else -1.0
    y = abs(y)
    if not y < 1.0:
        raise ValueError(f"inverse Langevin of {y} >= 1 (chain beyond its locking stretch)")
    x = y * (3.0 - y * y) / (1.0 - y * y)
    for _ in range(50):
        if x < 1e-4:
            L = x / 3.0 - x ** 3 / 45.0 + 2.0 * x ** 5 / 945.0
            dL = 1.0 / 3.0 - x * x / 15.0 + 2.0 * x ** 4 / 189.0
        else:
            L = 1.0 / math.tanh(x) - 1.0 / x
            sh = math.sinh(x) if x < 300 else math.inf
            dL = 1.0 / (x * x) - 1.0 / (sh * sh)
        dx = (L - y) / dL
        x -= dx
        if abs(dx) <= 1e-15 * abs(x):
            break
    return s * x


def eight_chain(a, mu: float, lam_L: float, kappa: float):
    """Principal Cauchy stresses [Pa] of the eight-chain law (eqs. 4/5) for principal stretches ``a``;
    also returns the chain stretch lam."""
    a1, a2, a3 = a
    J = a1 * a2 * a3
    c = J ** (-2.0 / 3.0)
    b = (c * a1 * a1, c * a2 * a2, c * a3 * a3)
    lam2 = (b[0] + b[1] + b[2]) / 3.0
    lam = math.sqrt(lam2)
    g = mu / (J * lam) * inverse_langevin(lam / lam_L) / inverse_langevin(1.0 / lam_L)
    vol = kappa * (J - 1.0)
    return (g * (b[0] - lam2) + vol, g * (b[1] - lam2) + vol, g * (b[2] - lam2) + vol), lam


# ------------------------------------------------------------------------------ material
@dataclass
class RefMaterial:
    """Base parameters (names of the conventions, SI) and the benchmark's effects {name: {param: value}}."""

    values: dict
    effects: dict = field(default_factory=dict)

    def __post_init__(self):
        v = dict(TABLE2)
        v.update(self.values)
        self.values = v
        for name, pars in self.effects.items():
            if name not in EFFECTS:
                raise KeyError(f"unknown reference effect {name!r}; known: {', '.join(EFFECTS)}")
            missing = set(EFFECTS[name]) - set(pars)
            if missing:
                raise KeyError(f"effect {name!r} needs {sorted(missing)}")


def strain_path(rate: float, ramp_s: float = 0.0):
    """eps(t) and eps_dot(t) of a constant-rate test, optionally with a rate rising as
    1 - exp(-t / ramp_s) (a Hopkinson bar's loading ramp)."""
    if ramp_s <= 0:
        return (lambda t: rate * t), (lambda t: rate)
    return ((lambda t: rate * (t - ramp_s * (1.0 - math.exp(-t / ramp_s)))),
            (lambda t: rate * (1.0 - math.exp(-t / ramp_s))))


class _Model:
    """Right-hand side and stress of one test (see the module docstring; effects below)."""

    def __init__(self, mat: RefMaterial, mode: str, eps, eps_dot, theta_init: float, adiabatic: bool):
        self.v = mat.values
        self.e = mat.effects
        self.sign = -1.0 if mode == "compression" else 1.0
        self.eps, self.eps_dot = eps, eps_dot
        self.theta_init = theta_init
        self.adiabatic = adiabatic
        self.l2 = 1.0
        # extra state: back stress b1 (axial component of the deviatoric back stress), Maxwell stress s
        self.extra = [k for k in ("back_stress", "maxwell_network") if k in self.e]

    # -------------------------------------------------------------- material functions
    def _mu_N_lamL(self, theta, d, lam_N):
        v, e = self.v, self.e
        mu, lamL = v["mu_N"], v["lambda_L_N"]
        if "network_exp_temperature" in e:
            mu *= math.exp(e["network_exp_temperature"]["a_exp"] * (theta / 293.0 - 1.0))
        if "mullins_damage" in e:
            p = e["mullins_damage"]
            mu *= 1.0 - p["D_m"] * (1.0 - math.exp(-max(lam_N - 1.0, 0.0) / p["lam_d"]))
        if "rate_network_hardening" in e:   # the catalogue's rate-dependent modulus acts on mu_I only
            mu *= (1.0 + d / 1e-4) ** e["rate_network_hardening"]["n_h"]
        if "rate_locking" in e:   # lam_L - 1 shrinks with log rate (lam_L stays above 1)
            lamL = 1.0 + (lamL - 1.0) / (1.0 + e["rate_locking"]["c_lock"] * math.log10(1.0 + d / 1e-3))
        return mu, lamL

    def _mu_I(self, d):
        mu = self.v["mu_I"]
        if "rate_power_modulus" in self.e:
            mu *= 1.0 + self.e["rate_power_modulus"]["c_pow"] * ((1.0 + d / 1e-3) ** 0.1 - 1.0)
        return mu

    def stresses(self, l1, l2, lp, theta, d, s_M):
        """Principal total stress (axial, lateral) and network I stress of the state."""
        v = self.v
        Fe = (l1 / lp, l2 * math.sqrt(lp), l2 * math.sqrt(lp))
        sI, _ = eight_chain(Fe, self._mu_I(d), v["lambda_L_I"], v["kappa_I"])
        J = l1 * l2 * l2
        lam_N = math.sqrt((J ** (-2.0 / 3.0)) * (l1 * l1 + 2 * l2 * l2) / 3.0)
        mu_N, lamL_N = self._mu_N_lamL(theta, d, lam_N)
        sN, _ = eight_chain((l1, l2, l2), mu_N, lamL_N, v["kappa_N"])
        ax = sI[0] + sN[0] + s_M
        lat = sI[1] + sN[1] - 0.5 * s_M
        return ax, lat, sI, J

    def lateral(self, l1, lp, theta, d, s_M):
        """l2 with sigma_22 = 0 (Newton from the last solution, bracketed fallback)."""
        f = lambda l2: self.stresses(l1, l2, lp, theta, d, s_M)[1]  # noqa: E731
        x = self.l2 if abs(self.l2 * math.sqrt(l1) - 1.0) < 0.05 else l1 ** -0.5
        for _ in range(30):
            fx = f(x)
            h = 1e-7 * x
            dfx = (f(x + h) - fx) / h
            dx = fx / dfx
            x -= dx
            if abs(dx) < 1e-14 * x:
                self.l2 = x
                return x
        g = l1 ** -0.5
        x = brentq(f, 0.8 * g, 1.25 * g, xtol=1e-15, rtol=4e-16)
        self.l2 = x
        return x

    def f_eps(self, eps_p):
        v = self.v
        f = 0.5 * (v["f1"] + (1 - v["f1"]) * math.exp(-eps_p / v["e1"])
                   + v["f2"] + (1 - v["f2"]) * math.exp(-eps_p / v["e2"]))
        if "yield_rational" in self.e:
            p = self.e["yield_rational"]
            f *= 1.0 - p["A_y"] * (1.0 - (1.0 + eps_p / p["e_y"]) ** -2) + p["H_y"] * eps_p
        return f

    def flow_rate(self, tau_eff, s, pressure):
        """gdot from the yield condition tau_eff = s (gdot/gdot0)^(1/m) [+ alpha p or + alpha_s p / (1 + |p|/p_s)]
        [+ s_b asinh(gdot/gdot_b)]."""
        v, e = self.v, self.e
        drive = tau_eff
        if "pressure_additive" in e:
            drive = tau_eff - e["pressure_additive"]["alpha_add"] * pressure
        if "pressure_saturating" in e:      # the pressure coefficient falls as the pressure grows
            p = e["pressure_saturating"]
            drive = tau_eff - p["alpha_s"] * pressure / (1.0 + abs(pressure) / p["p_s"])
        if drive <= 0.0:
            return 0.0
        g0 = v["gdot0"] * (drive / s) ** v["m"]
        if "eyring_beta" not in e:
            return g0
        p = e["eyring_beta"]
        gb = 10.0 ** p["log10_gdot_b"]
        # residual in log gdot: monotone increasing
        res = lambda lg: s * (math.exp(lg) / v["gdot0"]) ** (1.0 / v["m"]) + p["s_b"] * math.asinh(math.exp(lg) / gb) - drive  # noqa: E731
        hi = math.log(max(g0, 1e-300))
        if res(hi) <= 0.0:
            return g0
        lo = hi - 5.0
        while res(lo) > 0.0:
            lo -= 5.0
            if lo < -700:
                return 0.0
        return math.exp(brentq(res, lo, hi, xtol=1e-13, rtol=1e-13))

    # -------------------------------------------------------------- ODE
    def unpack(self, y):
        lnlp, theta = y[0], y[1]
        b1 = y[2 + self.extra.index("back_stress")] if "back_stress" in self.extra else 0.0
        s_M = y[2 + self.extra.index("maxwell_network")] if "maxwell_network" in self.extra else 0.0
        return lnlp, theta, b1, s_M

    def state(self, t, y):
        lnlp, theta, b1, s_M = self.unpack(y)
        lp = math.exp(lnlp)
        l1 = math.exp(self.sign * self.eps(t))
        d = abs(self.eps_dot(t))
        l2 = self.lateral(l1, lp, theta, d, s_M)
        ax, lat, sI, J = self.stresses(l1, l2, lp, theta, d, s_M)
        return lp, l1, l2, d, ax, sI, J, theta, b1, s_M

    def rhs(self, t, y):
        v, e = self.v, self.e
        lp, l1, l2, d, ax, sI, J, theta, b1, s_M = self.state(t, y)
        eps_p = abs(math.log(lp))
        mean = (sI[0] + 2 * sI[1]) / 3.0
        dev1, dev2 = sI[0] - mean, sI[1] - mean
        a1, a2 = dev1 - b1, dev2 + 0.5 * b1          # dev sigma_I - back stress
        tau_eff = math.sqrt(a1 * a1 + 2 * a2 * a2)
        ft = max(1.0 + v["q"] * (theta - v["theta0"]) / v["theta0"], v["f_theta_min"])
        if "arrhenius_flow" in e:
            ft *= math.exp(e["arrhenius_flow"]["A_arr"] * (v["theta0"] / theta - 1.0))
        s = self.f_eps(eps_p) * ft * v["tau_hat"]
        if "rate_hardening" in e:     # a strain hardening of the flow resistance whose slope grows with log rate
            s *= 1.0 + e["rate_hardening"]["H_r"] * eps_p * math.log10(1.0 + d / 1e-4)
        pressure = -ax / 3.0                          # -tr(sigma)/3, sigma_22 = sigma_33 = 0
        gd = self.flow_rate(tau_eff, s, pressure) if tau_eff > 0 else 0.0
        dlnlp = gd * a1 / tau_eff if tau_eff > 0 else 0.0
        out = [dlnlp, 0.0]
        if self.adiabatic:
            beta = v["beta"]
            if "beta_rising" in e:
                p = e["beta_rising"]
                beta = p["beta_inf"] * (1.0 - math.exp(-eps_p / p["e_beta"]))
            heat = beta * J * tau_eff * gd
            if "maxwell_network" in e:                 # the Maxwell dashpot dissipates too
                p = e["maxwell_network"]
                heat += v["beta"] * J * 1.5 * s_M * s_M / (2.0 * p["G_M"] * p["t_M"])
            dth = heat / (v["rho"] * v["cp"])
            if "conduction_loss" in e:
                dth -= e["conduction_loss"]["c_loss"] * (theta - self.theta_init) / math.sqrt(t + 1e-6)
            out[1] = dth
        for k in self.extra:
            if k == "back_stress":
                p = e["back_stress"]
                out.append(p["H_b"] * dlnlp - p["A_b"] * b1 * gd)
            else:                                      # Maxwell: ds/dt = 2 G_M dev(D)_11 - s / t_M, dev(D)_11 ~ D_11
                p = e["maxwell_network"]
                out.append(2.0 * p["G_M"] * self.sign * self.eps_dot(t) - s_M / p["t_M"])
        return out


def simulate(mat: RefMaterial, mode: str, rate: float, strain_out, temperature: float = 293.0,
             adiabatic: bool = False, ramp_s: float = 0.0, rtol: float = 1e-8):
    """Stress magnitude [Pa] and temperature [K] at the true-strain magnitudes ``strain_out`` of a
    uniaxial-stress test (``compression``/``tension``) at true strain rate ``rate`` [1/s] (optionally
    with a loading ramp ``ramp_s`` [s], see :func:`strain_path`).  Returns (stress, theta, time)."""
    strain_out = np.asarray(strain_out, float)
    eps, eps_dot = strain_path(rate, ramp_s)
    # times of the output strains (eps(t) is increasing)
    t_out = np.array([brentq(lambda t, e=e: eps(t) - e, 0.0, 10 * e / rate + 10 * ramp_s + 1e-300)
                      if e > 0 else 0.0 for e in strain_out])
    model = _Model(mat, mode, eps, eps_dot, temperature, adiabatic)
    y0 = [0.0, temperature] + [0.0] * len(model.extra)
    t_end = float(t_out.max())
    sol = solve_ivp(model.rhs, (0.0, t_end), y0, method="Radau", dense_output=True, rtol=rtol,
                    atol=[1e-12, 1e-8] + [1.0] * len(model.extra), first_step=1e-6 * t_end,
                    max_step=t_end / 50)
    if not sol.success:
        raise RuntimeError(f"reference simulation failed: {sol.message}")
    stress, theta = np.empty(t_out.size), np.empty(t_out.size)
    for k, t in enumerate(t_out):
        y = sol.sol(t)
        st = model.state(t, y)
        stress[k] = abs(st[4])
        theta[k] = y[1]
    return stress, theta, t_out


def simulate_path(mat: RefMaterial, time_s, true_strain, temperature: float = 293.0, adiabatic: bool = False,
                  rtol: float = 1e-8):
    """Signed axial true stress [Pa] (tension positive) and temperature [K] at the times ``time_s``
    of a uniaxial-stress test along the signed true strain ``true_strain`` (tension positive),
    linear in time between the given points, which may reverse (a load reversal, a cyclic test).

    Each linear piece is integrated on its own (Radau, restarted from the previous piece's end
    state), so no step spans a change of the strain rate.  l1 = exp(eps(t)) with the signed strain;
    the flow direction is that of dev sigma_I (minus a back stress), so reverse flow needs nothing
    else.  Of the hidden effects, ``mullins_damage`` softens by the *current* chain stretch, not the
    largest one reached: it heals on unloading, unlike real Mullins damage (the monotonic
    benchmark designs never unload).  Returns (stress, theta)."""
    t = np.asarray(time_s, float)
    e = np.asarray(true_strain, float)
    if t.ndim != 1 or t.size < 2 or t.size != e.size or np.any(np.diff(t) <= 0) or e[0] != 0.0:
        raise ValueError("simulate_path needs increasing times and strains of the same length starting at 0")
    n_extra = None
    y = None
    l2_last = 1.0         # the lateral stretch at the end of the last piece (Newton's start)
    stress, theta = np.zeros(t.size), np.full(t.size, float(temperature))
    for k in range(t.size - 1):
        t0, t1 = t[k], t[k + 1]
        rate = (e[k + 1] - e[k]) / (t1 - t0)
        e0 = e[k]
        eps = (lambda tt, e0=e0, rate=rate, t0=t0: e0 + rate * (tt - t0))
        eps_dot = (lambda tt, rate=rate: rate)
        model = _Model(mat, "tension", eps, eps_dot, temperature, adiabatic)
        model.l2 = l2_last
        if y is None:
            n_extra = len(model.extra)
            y = np.array([0.0, temperature] + [0.0] * n_extra)
        sol = solve_ivp(model.rhs, (t0, t1), y, method="Radau", rtol=rtol,
                        atol=[1e-12, 1e-8] + [1.0] * n_extra, first_step=1e-6 * (t1 - t0),
                        max_step=(t1 - t0) / 5)
        if not sol.success:
            raise RuntimeError(f"reference simulation failed on piece {k}: {sol.message}")
        y = sol.y[:, -1]
        st = model.state(t1, y)
        l2_last = model.l2
        stress[k + 1] = st[4]
        theta[k + 1] = y[1]
    return stress, theta
