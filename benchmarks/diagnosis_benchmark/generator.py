"""Hidden-effect trials for the diagnosis benchmark: campaign designs, truths, noise, baselines.

Nothing here imports the diagnostics or bcpmat's simulation code: curves come from the reference
simulator (``refsim``, scipy ``solve_ivp``), the hidden effects are ``refsim``'s own functional forms
(different from every catalogue form, see ``ALT`` and ``NOVEL``), and the noise is drawn here.  Only
the test-set objects (``fits.testset.Curve``/``TestSet``, the data format) and the parameter-file
object of the baseline (``bcpmat.params.MaterialParameters``, what a user hands to ``bcp diagnose``)
come from the toolkit.

A trial (``draw_trial(seed, kind, effect)``, deterministic in its seed):

design (like a real campaign, 4-8 curves)
    one to three temperatures (293 K and 253/273/313/333 K); two or three quasi-static compression
    rates (1e-4..1e-1 1/s) at 293 K and one or two at each other temperature; Hopkinson-bar
    compression (1e3..5e3 1/s, adiabatic, to 0.25-0.5 strain, 50-90 points, a loading ramp of 5-15 us
    in half of them, followed through ``time_s``; the first 0.01-0.02 strain masked by
    ``point_weight = 0`` in half, as an equilibrium window would) in most trials; an intermediate-rate
    test (1-100 1/s, adiabatic) in some; quasi-static tension to 0.15-0.35 in some (most when the hidden
    effect is pressure dependence); replicate specimens (2-3 curves at one or two conditions,
    ``replicate_group``) in about a third.  Thermal condition explicit: isothermal below 1 1/s,
    adiabatic from 1 1/s.  The reversal probes (plans ``reversal_dev*``) add one load reversal
    (``_add_reversal``, test-set mode ``cyclic``) after every other draw.
truth
    Table 2 with every base parameter jittered (``_jitter_truth``), in some trials without yield
    evolution (f1 = f2 = 1), without temperature dependence of flow (q = 0) or without heating
    (beta = 0), plus the hidden effect(s).
noise (one of four types per trial, ``NOISE_TYPES``)
    ``white``: white only (0.2-0.8 %);  ``correlated``: white + an Ornstein-Uhlenbeck error along the
    strain path, 0.4-1.2 % with correlation length 0.02-0.3 (log-uniform);  ``scatter``: white +
    specimen-to-specimen scale scatter, std 1-3 %;  ``mixed``: all three (scatter 0-3 %).  Except
    for ``white``, Hopkinson records ring at the start: a damped oscillation of 2-6 % decaying over
    0.01-0.03 strain.
baseline (what the user hands to the diagnosis)
    the truth's base parameters without the hidden effects, *all* perturbed as a previous fit would
    leave them (``_previous_fit``: the well-identified ones by ~10 %, the weakly identified ones by
    3-10 %); a hidden base-model effect is switched off in it (yield evolution f1 = f2 = 1; heating
    beta = 0; temperature dependence q = 0).
"""
from __future__ import annotations

import math
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import refsim  # noqa: E402

__all__ = ["Trial", "draw_trial", "make_testset", "trial_plan", "PLANS", "SEEDED_PLANS", "ALT", "ALT_FINAL6", "CATALOGUE_NAME_OF", "NOVEL", "NOVEL_FINAL8", "NOVEL_SUPPLEMENT", "NOISE_TYPES",
           "baseline_params"]

#: alternative generating forms -> the catalogue effect that should be named
ALT = {"beta_rising": "thermal_softening", "yield_rational": "yield_evolution",
       "arrhenius_flow": "temperature_dependent_flow", "pressure_additive": "pressure_dependent_flow",
       "network_exp_temperature": "network_temperature", "eyring_beta": "second_flow_process",
       "conduction_loss": "partial_adiabatic", "rate_power_modulus": "rate_dependent_modulus",
       "maxwell_network": "viscous_network"}
#: effects outside the catalogue (right answer: ``unexplained``)
NOVEL = ("mullins_damage", "rate_locking", "back_stress")
#: a fourth novel effect, added after the fourth final run (plan ``novel_supplement`` only; the plans
#: above draw from ``NOVEL``): a rate-dependent hardening that acts inside the tested strain range
NOVEL_SUPPLEMENT = ("rate_network_hardening",)
#: the novel effects of plan ``final8``: ``rate_locking`` (locking of network N, 4 MPa on Table 2) is
#: replaced by ``rate_hardening``, a strain hardening of the flow resistance whose slope grows with the
#: rate: the seventh final run's rate locking was invisible in 7 of 8 trials (clean misfit 0.03-0.74 x
#: the noise; it moves a Hopkinson curve by 0.6 % where the records end), so it measured the generator,
#: not the method
NOVEL_FINAL8 = ("mullins_damage", "rate_hardening", "back_stress")
#: the pressure form of plan ``final6`` on: after the fifth final run the catalogue's
#: ``pressure_dependent_flow`` took the Bowden-Jukes form tau - alpha p of ``pressure_additive``, so the
#: benchmark hides a form that differs from it (a pressure coefficient that falls as the pressure grows);
#: the plans before ``final6`` keep ``ALT`` as they were run
ALT_FINAL6 = {**{k: v for k, v in ALT.items() if k != "pressure_additive"},
              "pressure_saturating": "pressure_dependent_flow"}
#: the catalogue effect that is the right answer for every hidden form of every plan
CATALOGUE_NAME_OF = {**ALT, **ALT_FINAL6}
NOISE_TYPES = ("white", "correlated", "scatter", "mixed")


@dataclass
class CurveDesign:
    test_id: str
    mode: str
    rate: float
    temperature: float
    thermal: str
    strain_max: float
    n_points: int
    ramp_s: float = 0.0
    mask_strain: float = 0.0
    replicate_group: str = ""
    #: a load reversal (test-set mode ``cyclic``): compression to ``strain_max``, then back into
    #: tension to ``+reverse_to``; 0: a monotonic test in ``mode``
    reverse_to: float = 0.0

    def path(self) -> np.ndarray:
        """The curve's points: strain magnitudes from 0.005 for a monotonic test; for a reversal the
        signed strains (tension positive), ``n_points`` split over the two branches by length."""
        if self.reverse_to <= 0.0:
            return np.linspace(0.005, self.strain_max, self.n_points)
        n1 = max(int(round(self.n_points * self.strain_max / (2 * self.strain_max + self.reverse_to))), 5)
        return np.concatenate([np.linspace(-0.005, -self.strain_max, n1),
                               np.linspace(-self.strain_max, self.reverse_to, self.n_points - n1 + 1)[1:]])


@dataclass
class Trial:
    seed: int
    kind: str                     #: null, alt, novel, two
    hidden: list                  #: [(refsim effect, {param: value})]
    expected: list                #: acceptable top effects, or ["adequate"] / ["unexplained"]
    design: list
    noise_type: str
    noise: dict                   #: white, corr, ell, scatter, ringing
    truth_values: dict
    truth_effects: dict
    baseline_values: dict
    variant: str = "table2"
    info: dict = field(default_factory=dict)

    def describe(self) -> str:
        h = ", ".join(f"{n}({', '.join(f'{k}={v:.3g}' for k, v in d.items())})" for n, d in self.hidden) or "none"
        nz = self.noise
        reps = len({d.replicate_group for d in self.design if d.replicate_group})
        return (f"seed {self.seed} {self.kind}: hidden {h}; {len(self.design)} curves ({reps} replicate groups), "
                f"{self.variant}; noise {self.noise_type}: white {100 * nz['white']:.2f}%, corr {100 * nz['corr']:.2f}% "
                f"(ell {nz['ell']:.3f}), scatter {100 * nz['scatter']:.2f}%, ringing {100 * nz['ringing']:.1f}%")


# ------------------------------------------------------------------------------ hidden effects
def _magnitude(rng, name):
    """The hidden effect's parameters.  Every entry is drawn (the draws of the plans' trials depend on
    it), so a new effect must be drawn after these and only for itself."""
    u = rng.uniform
    d = {
        "beta_rising": {"beta_inf": u(0.7, 1.0), "e_beta": u(0.02, 0.15)},
        "yield_rational": {"A_y": u(0.15, 0.5), "e_y": u(0.02, 0.08), "H_y": u(0.2, 1.0)},
        "arrhenius_flow": {"A_arr": u(0.6, 2.0)},
        "pressure_additive": {"alpha_add": u(0.08, 0.25)},
        "network_exp_temperature": {"a_exp": u(1.0, 3.0)},
        "eyring_beta": {"s_b": u(1e6, 5e6), "log10_gdot_b": u(1.0, 3.0)},
        "conduction_loss": {"c_loss": u(0.5, 5.0)},
        "rate_power_modulus": {"c_pow": u(0.05, 0.3)},
        "maxwell_network": {"G_M": 10 ** u(7.5, 8.7), "t_M": 10 ** u(-5.0, -4.0)},
        "mullins_damage": {"D_m": u(0.3, 0.7), "lam_d": u(0.1, 0.4)},
        "rate_locking": {"c_lock": u(0.1, 0.3)},
        "back_stress": {"H_b": u(5e6, 15e6), "A_b": u(5.0, 20.0)},
    }
    # drawn after the twelve above and only for it: every plan's trials stay those it was run with
    if name in NOVEL_SUPPLEMENT:
        d["rate_network_hardening"] = {"n_h": u(0.02, 0.06)}
    if name == "pressure_saturating":    # likewise (plan final6 on)
        d[name] = {"alpha_s": u(0.12, 0.3), "p_s": 10 ** u(math.log10(5e6), math.log10(4e7))}
    if name == "rate_hardening":         # likewise (plan final8): 3.4-9.2 % at 0.1 1/s, 7.7-20 % at 3e3 1/s (Table 2, eps 0.8 / 0.4)
        d[name] = {"H_r": u(0.03, 0.08)}
    return d[name]


# ------------------------------------------------------------------------------ design
def _design(rng, effect_names, n_max=8):
    need_tension = any(e in ("pressure_additive", "pressure_saturating") for e in effect_names)
    need_temps = any(e in ("arrhenius_flow", "network_exp_temperature") for e in effect_names)
    need_mid = any(e == "conduction_loss" for e in effect_names)
    n_T = int(rng.choice([1, 2, 3], p=[0.4, 0.4, 0.2]))
    if need_temps:
        n_T = max(n_T, 2)
    others = [float(T) for T in rng.choice([253.0, 273.0, 313.0, 333.0], size=n_T - 1, replace=False)]
    qs = sorted(float(r) for r in rng.choice([1e-4, 1e-3, 1e-2, 1e-1], size=int(rng.integers(2, 4)), replace=False))
    cur = []
    e_qs = float(rng.uniform(0.4, 0.9))
    for r in qs:
        cur.append(("compression", r, 293.0, e_qs, int(rng.integers(20, 41))))
    for T in others:
        for r in rng.choice(qs, size=int(rng.integers(1, 3)), replace=False):
            cur.append(("compression", float(r), T, e_qs, int(rng.integers(20, 41))))
    hop = []
    if rng.random() < 0.85:
        hop = sorted(rng.choice([1e3, 2e3, 3e3, 5e3], size=int(rng.integers(1, 3)), replace=False))
    e_hop = float(rng.uniform(0.25, 0.5))
    for r in hop:
        cur.append(("compression", float(r), 293.0, e_hop, int(rng.integers(50, 91))))
    if need_mid or rng.random() < 0.3:
        cur.append(("compression", float(rng.choice([1.0, 10.0, 100.0])), 293.0, e_qs, int(rng.integers(30, 41))))
    if need_tension and rng.random() < 0.8 or (not need_tension and rng.random() < 0.3):
        e_t = float(rng.uniform(0.15, 0.35))
        for r in qs[:int(rng.integers(1, 3))]:
            cur.append(("tension", float(r), 293.0, e_t, int(rng.integers(20, 41))))
    # at most 7 curves before replicates: drop surplus curves, keeping two quasi-static rates at
    # 293 K, one curve per other temperature, one Hopkinson record, the tension and intermediate tests
    def droppable():
        at293 = [k for k, c in enumerate(cur) if c[0] == "compression" and c[2] == 293.0 and c[1] < 1.0]
        per_T = {}
        for k, c in enumerate(cur):
            if c[2] != 293.0:
                per_T.setdefault(c[2], []).append(k)
        dyn = [k for k, c in enumerate(cur) if c[1] >= 1e2]
        return ((at293[2:] if len(at293) > 2 else []) + [k for v in per_T.values() for k in v[1:]]
                + (dyn[1:] if len(dyn) > 1 else []))
    while len(cur) > n_max - 1 and droppable():
        d = droppable()
        cur.pop(d[int(rng.integers(len(d)))])
    out = []
    for mode, r, T, emax, npts in cur:
        tid = f"{mode[:4]}_{r:.0e}_{T:.0f}K".replace("+", "")
        dyn = r >= 1e2
        out.append(CurveDesign(tid, mode, r, T, "adiabatic" if r >= 1.0 else "isothermal", emax, npts,
                               ramp_s=float(rng.uniform(5e-6, 15e-6)) if dyn and rng.random() < 0.5 else 0.0,
                               mask_strain=float(rng.uniform(0.01, 0.02)) if dyn and rng.random() < 0.5 else 0.0))
    # replicates: one or two conditions repeated (2-3 specimens), up to 8 curves
    if rng.random() < 0.35:
        n_groups = 1 if rng.random() < 0.6 else 2
        picks = rng.choice(len(out), size=min(n_groups, len(out)), replace=False)
        extra = []
        for k in picks:
            d = out[int(k)]
            n_rep = int(rng.integers(1, 3))
            if len(out) + len(extra) + n_rep > n_max:
                n_rep = n_max - len(out) - len(extra)
            if n_rep < 1:
                continue
            d.replicate_group = d.test_id
            for j in range(n_rep):
                extra.append(CurveDesign(f"{d.test_id}_r{j + 2}", d.mode, d.rate, d.temperature, d.thermal,
                                         d.strain_max * float(rng.uniform(0.9, 1.05)), d.n_points + int(rng.integers(-3, 4)),
                                         d.ramp_s, d.mask_strain, d.test_id))
        out += extra
    for r in (3e-4, 3e-3, 3e-2):  # pad to four curves with other quasi-static rates
        if len(out) >= 4:
            break
        out.append(CurveDesign(f"comp_{r:.0e}_293K".replace("+", ""), "compression", r, 293.0, "isothermal", e_qs, 30))
    ids = [d.test_id for d in out]
    assert len(set(ids)) == len(ids), ids
    return out


# ------------------------------------------------------------------------------ truth, baseline
def _jitter_truth(rng):
    """Table 2 with every base parameter jittered: the material of the trial."""
    v = dict(refsim.TABLE2)
    for n, s in (("mu_I", 0.15), ("tau_hat", 0.15), ("m", 0.15), ("mu_N", 0.2), ("lambda_L_N", 0.08),
                 ("lambda_L_I", 0.1), ("kappa_I", 0.1), ("kappa_N", 0.1), ("e1", 0.2), ("f2", 0.15),
                 ("e2", 0.2), ("rho", 0.05), ("cp", 0.05)):
        v[n] *= float(rng.uniform(1 - s, 1 + s))
    v["f1"] = float(rng.uniform(0.05, 0.6))
    v["q"] = float(rng.uniform(-0.9, -0.4))
    v["beta"] = float(rng.uniform(0.8, 1.0))
    return v


def _previous_fit(rng, v):
    """The baseline a previous fit would leave: well-identified parameters off by ~10 %, weakly
    identified ones by 3-10 %; q +-0.1, beta +-0.05; the conventions' constants exact."""
    out = dict(v)
    ln = lambda s: float(math.exp(rng.normal(0.0, s)))  # noqa: E731
    for n, s in (("mu_I", 0.1), ("tau_hat", 0.1), ("m", 0.1), ("mu_N", 0.1), ("lambda_L_N", 0.05),
                 ("lambda_L_I", 0.1), ("kappa_I", 0.05), ("kappa_N", 0.05), ("e1", 0.1), ("e2", 0.1),
                 ("f2", 0.05), ("rho", 0.03), ("cp", 0.03)):
        out[n] = v[n] * ln(s)
    if v["f1"] != 1.0:
        out["f1"] = min(v["f1"] * ln(0.2), 0.99)
    if v["f1"] == 1.0 and v["f2"] == 1.0:
        out["f1"] = out["f2"] = 1.0
    if v["q"] != 0.0:
        out["q"] = v["q"] + float(rng.normal(0.0, 0.1))
    if v["beta"] > 0:
        out["beta"] = float(np.clip(v["beta"] + rng.normal(0.0, 0.05), 0.05, 1.0))
    return out


def draw_trial(seed: int, kind: str | None = None, effect: str | None = None, reversal: bool = False) -> Trial:
    """One trial (deterministic in ``seed``); ``kind`` in null/alt/novel/two, ``effect`` a refsim effect
    (for ``two``: the pressure form of the pool, ``pressure_additive`` unless given).  ``reversal``
    (plan ``reversal_dev``): the same trial plus one load-reversal curve (``_add_reversal``), drawn
    after everything else, so the other curves, the truth, the noise and the baseline are the ones
    the trial has without it."""
    rng = np.random.default_rng(seed)
    kind = kind or str(rng.choice(["null", "alt", "novel", "two"]))
    if kind == "null":
        hidden = []
    elif kind == "alt":
        hidden = [effect or str(rng.choice(sorted(ALT)))]
    elif kind == "novel":
        hidden = [effect or str(rng.choice(NOVEL))]     # the plans give the effect (``final8``: NOVEL_FINAL8)
    elif kind == "two":
        pool = ["yield_rational", effect or "pressure_additive", "network_exp_temperature", "eyring_beta",
                "beta_rising", "maxwell_network", "arrhenius_flow"]
        hidden = list(rng.choice(pool, size=2, replace=False))
    else:
        raise ValueError(f"unknown trial kind {kind!r}")
    hidden_vals = [(h, _magnitude(rng, h)) for h in hidden]
    truth = _jitter_truth(rng)
    # variants of the base material (the base-model effects off in the truth and in the baseline)
    variant = str(rng.choice(["table2", "no_yield_evolution", "no_heating", "no_temperature_dependence"],
                             p=[0.55, 0.15, 0.15, 0.15]))
    if "yield_rational" in hidden or variant == "no_yield_evolution":
        truth["f1"] = truth["f2"] = 1.0
    if "beta_rising" in hidden or variant == "no_heating":
        truth["beta"] = 0.0
    if "arrhenius_flow" in hidden or variant == "no_temperature_dependence":
        truth["q"] = 0.0
    if "beta_rising" in hidden and truth["q"] == 0.0:   # heating is invisible without q
        truth["q"] = float(rng.uniform(-0.9, -0.4))
    design = _design(rng, hidden)
    nt = str(rng.choice(NOISE_TYPES))
    noise = {"white": float(rng.uniform(0.002, 0.008)), "corr": 0.0, "ell": 0.0, "scatter": 0.0,
             "ringing": 0.0, "ring_decay": float(rng.uniform(0.01, 0.03)), "ring_wavelength": float(rng.uniform(0.01, 0.025))}
    if nt != "white":
        noise["white"] = float(rng.uniform(0.001, 0.005))
        noise["ringing"] = float(rng.uniform(0.02, 0.06))
    if nt in ("correlated", "mixed"):
        noise["corr"] = float(rng.uniform(0.004, 0.012))
        noise["ell"] = float(math.exp(rng.uniform(math.log(0.02), math.log(0.3))))
    if nt == "scatter":
        noise["scatter"] = float(rng.uniform(0.01, 0.03))
    elif nt == "mixed":
        noise["scatter"] = float(rng.uniform(0.0, 0.03))
    base_v = _previous_fit(rng, truth)
    if kind == "null":
        expected = ["adequate"]
    elif kind == "novel":
        expected = ["unexplained"]
    else:
        expected = [CATALOGUE_NAME_OF[h] for h in hidden]
    if reversal:
        design.append(_add_reversal(rng, design))
    return Trial(seed, kind, hidden_vals, expected, design, nt, noise, truth, dict(hidden_vals), base_v, variant,
                 {"noise_seed": seed + 7919})


def _add_reversal(rng, design) -> CurveDesign:
    """A load reversal as a campaign would add one: at 293 K and the lowest quasi-static rate of the
    design, compression to 0.3-0.5, then back into tension to +0.05-0.15, 40-60 points, isothermal."""
    rate = min(d.rate for d in design if d.mode == "compression")
    return CurveDesign(f"cycl_{rate:.0e}_293K".replace("+", ""), "cyclic", rate, 293.0, "isothermal",
                       float(rng.uniform(0.3, 0.5)), int(rng.integers(40, 61)),
                       reverse_to=float(rng.uniform(0.05, 0.15)))


def path_length(design: CurveDesign, eps: np.ndarray) -> np.ndarray:
    """The cumulative strain path at the points ``eps`` (from the path's first point's magnitude):
    the coordinate along which the correlated error and the ringing of a curve run (the strain
    magnitude itself for a monotonic curve)."""
    eps = np.asarray(eps, float)
    if design.reverse_to <= 0.0:
        return eps
    return np.concatenate([[abs(eps[0])], abs(eps[0]) + np.cumsum(np.abs(np.diff(eps)))])


def baseline_params(trial: Trial):
    """The baseline as a ``bcpmat`` parameter object (what the user hands to the diagnosis)."""
    from bcpmat.params import MaterialParameters

    return MaterialParameters(f"previous fit (trial {trial.seed})", dict(trial.baseline_values))


# ------------------------------------------------------------------------------ data
def _ou(rng, s, ell):
    x = np.empty(s.size)
    x[0] = rng.normal()
    for k in range(1, s.size):
        phi = math.exp(-abs(s[k] - s[k - 1]) / ell)
        x[k] = phi * x[k - 1] + math.sqrt(1 - phi * phi) * rng.normal()
    return x


def noise_covariance(trial: Trial, design: CurveDesign, eps: np.ndarray) -> np.ndarray:
    """The covariance of the *relative* error ``make_testset`` puts on one curve at strains ``eps``
    (first order in the noise): specimen scatter (one draw per curve) + white + the Ornstein-Uhlenbeck
    error + the start ringing of Hopkinson records (its random phase makes it a zero-mean process with
    covariance A^2/2 exp(-(x_i + x_j)/decay) cos(2 pi (x_i - x_j)/wavelength), x = strain from the
    curve's first point).  What an oracle that knows the noise would whiten with (``run.py``)."""
    nz = trial.noise
    eps = path_length(design, eps)
    n = eps.size
    C = nz["scatter"] ** 2 * np.ones((n, n)) + nz["white"] ** 2 * np.eye(n)
    if nz["ell"] > 0 and nz["corr"] > 0:
        C += nz["corr"] ** 2 * np.exp(-np.abs(eps[:, None] - eps[None, :]) / nz["ell"])
    if design.rate >= 1e2 and nz["ringing"] > 0:
        x = eps - 0.005          # make_testset's first point
        C += (0.5 * nz["ringing"] ** 2 * np.exp(-(x[:, None] + x[None, :]) / nz["ring_decay"])
              * np.cos(2 * math.pi * (x[:, None] - x[None, :]) / nz["ring_wavelength"]))
    return C


def make_testset(trial: Trial, noisy: bool = True):
    """The trial's test set (``fits.testset.TestSet``): reference-simulator curves with the trial's
    noise (``noisy=False``: the noise-free truth on the same points)."""
    from fits.testset import Curve, TestSet

    rng = np.random.default_rng(trial.info["noise_seed"])
    mat = refsim.RefMaterial(trial.truth_values, trial.truth_effects)
    nz = trial.noise
    curves = []
    for d in trial.design:
        eps = d.path()
        if d.reverse_to > 0.0:     # signed, tension positive; the nominal rate along the path
            t = np.concatenate([[0.0], np.cumsum(np.abs(np.diff(np.concatenate([[0.0], eps])))) / d.rate])
            stress = refsim.simulate_path(mat, t, np.concatenate([[0.0], eps]), d.temperature,
                                          d.thermal == "adiabatic")[0][1:]
        else:
            stress, _, t = refsim.simulate(mat, d.mode, d.rate, eps, d.temperature, d.thermal == "adiabatic", d.ramp_s)
        s_path = path_length(d, eps)
        # the draws are made whether or not noise is applied, so noisy and clean sets share everything else
        a = rng.normal(0.0, 1.0)
        white = rng.normal(size=eps.size)
        corr = _ou(rng, s_path, nz["ell"]) if nz["ell"] > 0 else np.zeros(eps.size)
        ring = np.zeros(eps.size)
        if d.rate >= 1e2 and nz["ringing"] > 0:
            phase = rng.uniform(0, 2 * math.pi)
            x = s_path - s_path[0]
            ring = nz["ringing"] * np.exp(-x / nz["ring_decay"]) * np.sin(2 * math.pi * x / nz["ring_wavelength"] + phase)
        y = stress * (1 + nz["scatter"] * a) * (1 + nz["white"] * white + nz["corr"] * corr + ring) if noisy else stress
        pw = (eps >= d.mask_strain).astype(float) if d.mask_strain > 0 else None
        curves.append(Curve(d.test_id, d.mode, d.rate, d.temperature, d.thermal, eps,
                            y if d.reverse_to > 0.0 else np.abs(y),
                            time_s=t if d.ramp_s > 0 else None, point_weight=pw,
                            source=f"diagnosis benchmark trial {trial.seed} ({trial.kind}, noise {trial.noise_type})",
                            replicate_group=d.replicate_group))
    return TestSet(f"trial-{trial.seed}-{trial.kind}", None, curves)


# ------------------------------------------------------------------------------ plan
def specs_by_seed(*plans: str) -> dict:
    """{seed: (seed, kind, effect)} over the named plans (``trial_plan``); a seed in two plans keeps
    the first plan's spec.  The development studies look their seeds up here."""
    out = {}
    for name in plans:
        for spec in trial_plan(name):
            out.setdefault(spec[0], spec)
    return out


#: the seeded full plans: name -> (the plan family whose composition it draws, first seed)
SEEDED_PLANS = {"final": ("final", 60000), "final_run1": ("final", 50000), "final2": ("final", 70000),
                "final3": ("final3", 80000), "final4": ("final3", 90000), "final5": ("final3", 100000),
                "final6": ("final6", 110000), "final7": ("final6", 120000), "final8": ("final8", 130000),
                "final9": ("final8", 140000), "final10": ("final8", 150000), "dev": ("dev", 20000)}
#: the reversal probes: name -> first seed (the same composition, ``REVERSAL_DEV``, on other seeds)
REVERSAL_PLANS = {"reversal_dev": 160000, "reversal_dev2": 160100}
#: every name trial_plan knows (it refuses any other before drawing)
PLANS = (tuple(SEEDED_PLANS) + ("quick", "quick8", "novel_supplement")
         + tuple(p for name in REVERSAL_PLANS for p in (name, f"{name}_without")))
#: plan ``reversal_dev``: trials drawn as ``final8``'s (its designs, noise, baselines and novel
#: effects) on seeds 160000+, each with one load-reversal curve added (``draw_trial(..., reversal=True)``): 12 nulls, 8 back stresses, 4 Mullins
#: damages (the novel effects a reversal should show), a development probe, not a final run;
#: ``reversal_dev_without``: the same trials without the reversal (the paired comparison);
#: ``reversal_dev2`` (seeds 160100+) and ``reversal_dev2_without``: 24 more of each, run after the
#: first probe with the method and thresholds unchanged, for its null rate
REVERSAL_DEV = (["null"] * 12 + ["novel:back_stress"] * 8 + ["novel:mullins_damage"] * 4)


def trial_plan(which: str = "final") -> list[tuple[int, str, str | None]]:
    """The seeded plans.  ``final``: 84 nulls, every alternative form 6 times (54), every novel effect
    8 times (24), 8 two-hidden trials: 170 trials, seeds 60000+.  ``final_run1``: the same plan on seeds
    50000+ (the first final run, interrupted when the PMMA tutorial exposed a refit bug, see
    docs/diagnostics.md).  ``dev``: a development set with other seeds (20000+): 30 nulls, each
    alternative form twice, each novel effect twice, 2 two-hidden.  ``quick``: a ~10-minute subset of
    ``final`` (12 nulls, one of each alternative form and novel effect); ``quick8`` the same subset of
    ``final8`` (its forms and novel effects are the current ones: ``quick`` still has the additive
    pressure form and the rate locking).  ``final3``: the third final
    run, seeds 80000+, with 120 nulls instead of 84 (the rest as ``final``: 206 trials), frozen before
    it was run: with 84 nulls even 3 false answers (3.6 %) leave the upper 95 % bound above 10 %.
    ``final4``: the final3 plan on seeds 90000+, for the rules of the remainder round (frozen before it
    was run, docs/diagnostics.md).  ``novel_supplement``: 12 trials of the novel effect
    ``rate_network_hardening`` (seeds 95000+), the same method and thresholds as ``final4``: the
    fourth final run's rate locking was invisible at its drawn magnitudes (docs/diagnostics.md).
    ``final5``: the final3 plan on seeds 100000+, for the remainder rule on the excess of the lack of
    fit (``remainder_excess_ratio``; frozen before it was run, docs/diagnostics.md).  ``final6``: the
    final3 plan on seeds 110000+ with ``ALT_FINAL6`` (the hidden pressure form ``pressure_saturating``,
    also in the two-hidden pool), after the catalogue's pressure effect took the Bowden-Jukes form.
    ``final7``: the final6 plan on seeds 120000+, for rule (H1) of the verdict (frozen before it is run).
    ``final8``: the final6 plan on seeds 130000+ with the novel effects ``NOVEL_FINAL8`` (rate hardening
    instead of rate locking), for the held-out confirmation by conditions and the trimmed ratio (frozen
    before it is run).  ``final9``: the final8 plan on seeds 140000+, for rule (H2) of the verdict
    (frozen before it is run).  ``final10``: the final8 plan on seeds 150000+, the shipped method
    as it is (frozen at d47be7b before it is run: no new method was pending).  ``reversal_dev`` /
    ``reversal_dev_without``: 24 trials with / without one added load reversal (``REVERSAL_DEV``),
    a development probe (frozen at bc66594 before it was run); ``reversal_dev2`` /
    ``reversal_dev2_without``: the same on seeds 160100+."""
    if which not in PLANS:
        raise ValueError(f"unknown plan {which!r} (the plans: {', '.join(PLANS)})")
    if which == "novel_supplement":
        return [(95000 + k, "novel", NOVEL_SUPPLEMENT[0]) for k in range(12)]
    if which.endswith("_without") and which[:-len("_without")] in REVERSAL_PLANS:
        return [p[:3] for p in trial_plan(which[:-len("_without")])]
    if which in REVERSAL_PLANS:   # (seed, kind, effect, "reversal"): run.run_trial passes it on
        order = np.random.default_rng(12345).permutation(len(REVERSAL_DEV))
        out = []
        for k, i in enumerate(order):
            kind, _, eff = REVERSAL_DEV[i].partition(":")
            out.append((REVERSAL_PLANS[which] + k, kind, eff or None, "reversal"))
        return out
    if which in ("quick", "quick8"):
        full = trial_plan("final" if which == "quick" else "final8")
        nulls = [p for p in full if p[1] == "null"][:12]
        seen, rest = set(), []
        for p in full:
            if p[1] != "null" and p[2] not in seen and p[1] != "two":
                seen.add(p[2])
                rest.append(p)
        return nulls + rest
    family, seed0 = SEEDED_PLANS[which]
    if family in ("final6", "final8"):
        novel = NOVEL_FINAL8 if family == "final8" else NOVEL
        specs = (["null"] * 120 + [f"alt:{a}" for a in sorted(ALT_FINAL6)] * 6 + [f"novel:{n}" for n in novel] * 8
                 + ["two:pressure_saturating"] * 8)
    elif family == "final3":
        specs = (["null"] * 120 + [f"alt:{a}" for a in sorted(ALT)] * 6 + [f"novel:{n}" for n in NOVEL] * 8 + ["two"] * 8)
    elif family == "final":
        specs = (["null"] * 84 + [f"alt:{a}" for a in sorted(ALT)] * 6 + [f"novel:{n}" for n in NOVEL] * 8 + ["two"] * 8)
    else:  # dev
        specs = ["null"] * 30 + [f"alt:{a}" for a in sorted(ALT)] * 2 + [f"novel:{n}" for n in NOVEL] * 2 + ["two"] * 2
    # interleave kinds so that an interrupted run has a bit of everything
    order = np.random.default_rng(12345).permutation(len(specs))
    plan = []
    for k, i in enumerate(order):
        kind, _, eff = specs[i].partition(":")
        plan.append((seed0 + k, kind, eff or None))
    return plan
