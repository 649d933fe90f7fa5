"""Rank the catalogue and test for lack of fit from ONE baseline fit, against a noise model learned
from the data and p-values calibrated by a parametric bootstrap.

1. r = relative weighted residual of the baseline fit on the used rows (``problem.py``, P1),
   J = dr/dtheta over the baseline's interior free parameters (a parameter at a bound of its fit is
   held there), S_k = dr/dpsi_k, the candidate's sensitivity at its null (one-sided secant from the
   null to the entry's ``typical`` magnitude, ``A_k`` in units of that step).
2. Alternatives for *misfit* (what noise does not have): B, smooth structure shared across
   conditions: Legendre polynomials P_j(x) of the strain (x in [-1, 1] over the set's strain range,
   j <= ``lof_degree``) times {1, z_rate, z_T, z_mode} (standardised log rate, temperature, and a
   tension indicator, each when the set varies it), the same function on every curve; and G, a free
   smooth mean per replicate group (Legendre in its own strain range, degree ``replicate_degree``),
   which the group's replicates separate from noise directly (pure error).
3. Noise (``noise.py``, N1): REML with the largest mean model X = [J, B, G, A_1 .. A_K], so misfit
   that the alternatives or a candidate describe does not inflate it (the error estimate of the full
   model), and a weak prior on the specimen scatter (N4), whose curve-level degrees of freedom X uses
   up.  L = the Cholesky factors of its blocks; everything is whitened with L^-1.
4. Statistics, with e0 = L^-1 r projected orthogonal to L^-1 J (one Gauss-Newton step of the
   baseline; its RSS0 = ||e0||^2):
   * lack of fit: T_lof = ||Pi_A e0||^2, A = L^-1 [B, G] orthogonal to L^-1 J; parts T_shared (B)
     and T_pure (G orthogonal to [J, B]: with replicates, the pure-error lack-of-fit test); reported
     beside it, not deciding: the likelihood ratio of the mean models [J] and [J, B, G] with the noise
     estimated under each (``lof.py``), a candidate replacement under evaluation;
   * candidate k (score / Lagrange-multiplier test in its Gauss-Newton form, Engle 1984; Davidson &
     MacKinnon 1993 ch. 6): T_k = RSS0 - min_psi ||e0 + A_k,perp psi||^2, psi in its bounds and
     within ``score_max_steps`` typical magnitudes (in units of the typical step; one-sided effects
     psi >= 0).  Projecting S orthogonal to J is what makes a
     candidate the baseline parameters can mimic score low.
   With the right noise model T_lof ~ chi2(rank A) and T_k ~ chi2(k) (chi-bar-squared for a one-sided
   effect).  The noise is estimated, so each null distribution is instead *calibrated* by the
   parametric bootstrap (``bootstrap.py``): residuals drawn from the fitted noise, the noise
   re-estimated on each (a few guarded Fisher-scoring iterations), every statistic recomputed.  The p-value is the
   tail of a scaled chi-square (a chi2_nu, mass pi0 at zero) matched to the bootstrap sample's
   moments (``tail_pvalue``); the empirical bootstrap p-value is reported next to it.
5. Holm's step-down correction over the identifiable candidates.  Identifiable: the test set holds
   the mechanism's own evidence (``catalogue.DATA_REQUIREMENTS``: two stress states for pressure
   dependence, two temperatures or adiabatic tests for the temperature effects, adiabatic tests for
   the heating effects), and the noncentrality of the projected typical effect, sum_j ||A_k,perp,j||^2
   (each switch parameter at its typical magnitude, in units of the fitted noise), reaches
   ``lambda_identifiable``, or the effect is significant anyway (p < alpha / number of candidates).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.polynomial import legendre
from scipy import stats
from scipy.linalg import solve_triangular
from scipy.optimize import lsq_linear

from fits.diagnostics.catalogue import CatalogueEntry, missing_data
from fits.diagnostics.lof import lack_of_fit_lr
from fits.diagnostics.noise import NoiseStructure, orthonormal_span
from fits.diagnostics.problem import DiagnosisError, ModelEval, Problem

__all__ = ["CandidateScore", "Analysis", "analyse", "holm", "tail_pvalue", "shared_basis", "replicate_basis", "whitened_baseline"]


@dataclass(eq=False)
class CandidateScore:
    effect: str
    k: int
    T: float = 0.0                  #: score statistic RSS0 - RSS1 (whitened, fitted noise)
    F: float = float("nan")         #: T / k (reported for comparison with an F/chi2 scale)
    p_value: float = 1.0            #: bootstrap-calibrated
    p_bootstrap: float = 1.0        #: empirical bootstrap p-value (resolution 1/(B+1))
    p_chi2: float = 1.0             #: uncalibrated chi2(k) (chi-bar) p-value, for comparison
    log10_p: float = 0.0
    p_adjusted: float = 1.0
    rss_ratio: float = 1.0          #: predicted RSS1/RSS0 (whitened) after adding the effect
    noncentrality: float = 0.0      #: of the projected typical effect, in units of the fitted noise
    identifiable: bool = True
    psi_hat: dict = field(default_factory=dict)  #: linearised estimate of the switch parameters
    direction: np.ndarray | None = None          #: whitened projected sensitivity of psi_hat (or typical)
    error: str = ""
    S: np.ndarray | None = None                  #: d pred / d psi [Pa per unit]
    note: str = ""

    def as_dict(self):
        return {"effect": self.effect, "k": self.k, "T": self.T, "p_value": self.p_value,
                "p_bootstrap": self.p_bootstrap, "p_chi2": self.p_chi2, "log10_p": self.log10_p,
                "p_adjusted": self.p_adjusted, "rss_ratio": self.rss_ratio, "noncentrality": self.noncentrality,
                "identifiable": self.identifiable, "psi_hat": self.psi_hat, "error": self.error, "note": self.note}


def holm(p):
    p = np.asarray(p, float)
    m = p.size
    order = np.argsort(p)
    adj = np.empty(m)
    run = 0.0
    for rank, i in enumerate(order):
        run = max(run, min(1.0, (m - rank) * p[i]))
        adj[i] = run
    return adj


# ------------------------------------------------------------------------------ alternatives
def _legendre_cols(x, deg):
    return [legendre.legval(x, np.eye(deg + 1)[d]) for d in range(deg + 1)]


def shared_basis(P: Problem, deg: int) -> tuple[np.ndarray, list[str]]:
    """B: smooth functions of strain shared across conditions (module docstring, item 2), on all points."""
    curves = P.curves
    strain = np.concatenate([np.asarray(c.true_strain, float) for c in curves])
    used = P.rows
    lo, hi = float(strain[used].min()), float(strain[used].max())
    x = 2.0 * (strain - lo) / max(hi - lo, 1e-12) - 1.0
    cov = {"1": np.ones(P.n)}
    lr = np.array([math.log10(c.strain_rate_1_per_s) for c in curves])[P.curve_index]
    T = np.array([c.temperature_K for c in curves])[P.curve_index]
    # tension indicator: per curve, and per point on a signed (cyclic) curve (its tensile points)
    ten = np.concatenate([(np.asarray(c.true_stress_Pa, float) > 0).astype(float) if c.signed
                          else np.full(c.n_points, 1.0 if c.mode == "tension" else 0.0) for c in curves])
    for name, z in (("z_rate", lr), ("z_T", T), ("z_mode", ten)):
        zu = z[used]
        if np.ptp(zu) > 1e-9:
            cov[name] = (z - zu.mean()) / zu.std()
    cols, names = [], []
    for j, pj in enumerate(_legendre_cols(x, deg)):
        for name, z in cov.items():
            cols.append(P.w * pj * z)
            names.append(f"P{j}(strain)*{name}")
    return np.column_stack(cols), names


def replicate_basis(P: Problem, deg: int) -> tuple[np.ndarray, list[str]]:
    """G: a free smooth mean (Legendre of degree ``deg`` in the group's strain range) per replicate
    group with two or more used curves, on all points."""
    groups = {}
    for k, c in enumerate(P.curves):
        if getattr(c, "replicate_group", "") and P.rows[P.slices[k]].any():
            groups.setdefault(c.replicate_group, []).append(k)
    cols, names = [], []
    for g, ks in groups.items():
        if len(ks) < 2:
            continue
        s = np.concatenate([np.asarray(P.curves[k].true_strain, float)[P.rows[P.slices[k]]] for k in ks])
        lo, hi = float(s.min()), float(s.max())
        npts = s.size
        dg = max(0, min(deg, npts // len(ks) - 2))
        for j in range(dg + 1):
            col = np.zeros(P.n)
            for k in ks:
                sl = P.slices[k]
                x = 2.0 * (np.asarray(P.curves[k].true_strain, float) - lo) / max(hi - lo, 1e-12) - 1.0
                col[sl] = P.w[sl] * legendre.legval(x, np.eye(dg + 1)[j])
            cols.append(col)
            names.append(f"group {g}: P{j}")
    return (np.column_stack(cols) if cols else np.zeros((P.n, 0))), names


# ------------------------------------------------------------------------------ statistics
def _feasible_ls(A, e, lo, hi):
    """argmin ||e + A u|| with lo <= u <= hi (closed form for one column)."""
    if A.shape[1] == 1:
        a = A[:, 0]
        aa = float(a @ a)
        u = np.array([min(max(-float(a @ e) / aa, lo[0]), hi[0])]) if aa > 0 else np.zeros(1)
        return u
    u = np.linalg.lstsq(A, -e, rcond=1e-12)[0]
    if np.all(u >= lo) and np.all(u <= hi):
        return u
    return lsq_linear(A, -e, bounds=(lo, hi), method="bvls").x


class Whitened:
    """The linear pieces of one round whitened with one noise estimate (factors ``Ls``)."""

    def __init__(self, ns: NoiseStructure, Ls, r, J, alt_shared, alt_rep, cands):
        sizes = [1, J.shape[1], alt_shared.shape[1], alt_rep.shape[1]] + [A.shape[1] for _, A, _, _ in cands]
        M = ns.whiten(Ls, np.column_stack([r[:, None], J, alt_shared, alt_rep] + [A for _, A, _, _ in cands]))
        cut = np.cumsum([0] + sizes)
        part = [M[:, cut[i]:cut[i + 1]] for i in range(len(sizes))]
        self.rw, Jw, Bw, Gw = part[0][:, 0], part[1], part[2], part[3]
        self.Q = orthonormal_span(Jw)
        perp = lambda X: X - self.Q @ (self.Q.T @ X)  # noqa: E731
        self.perp = perp
        self.e0 = perp(self.rw)
        self.rss0 = float(self.e0 @ self.e0)
        self.QB = orthonormal_span(perp(Bw))
        QA = orthonormal_span(perp(np.column_stack([Bw, Gw])))
        self.QA = QA
        Gp = perp(Gw)
        self.QG = orthonormal_span(Gp - self.QB @ (self.QB.T @ Gp)) if Gw.shape[1] else np.zeros((Gw.shape[0], 0))
        self.cands = [(name, perp(Aw), lo, hi) for (name, _, lo, hi), Aw in zip(cands, part[4:])]

    def lof(self):
        f = self.QA.T @ self.e0
        fs = self.QB.T @ self.e0
        fg = self.QG.T @ self.e0
        return float(f @ f), float(fs @ fs), float(fg @ fg)

    def candidate(self, j):
        name, Ap, lo, hi = self.cands[j]
        u = _feasible_ls(Ap, self.e0, lo, hi)
        e1 = self.e0 + Ap @ u
        return max(self.rss0 - float(e1 @ e1), 0.0), u, Ap

    def all_statistics(self):
        out = dict(zip(("lof", "lof_shared", "lof_pure"), self.lof()))
        for j, (name, *_rest) in enumerate(self.cands):
            out[name] = self.candidate(j)[0]
        return out


def tail_pvalue(T: float, sample: np.ndarray, df: float, degenerate_mean: float = 0.0) -> tuple[float, float]:
    """(calibrated, empirical) p-value of ``T`` against a bootstrap ``sample`` of its null distribution.

    Calibrated: pi0 + (1 - pi0) a chi2_nu with pi0 the sample's mass at zero and (a, nu) matched to
    the mean and variance of its positive part (Satterthwaite's two-moment approximation; ``df``,
    the nominal degrees of freedom, is used when the positive part is too small to match).

    A *degenerate* sample (mean below ``degenerate_mean`` x ``df``: a candidate with next to no
    linear sensitivity, whose bootstrap statistics are ~1e-8) cannot calibrate a statistic that the
    nonlinear refit or a rounding-level difference makes positive: its matched scale calls a
    statistic far below one point's noise variance significant.  Then the p-value is the larger
    of the calibrated one and the known-noise reference chi2_df(T)."""
    sample = np.asarray(sample, float)
    B = sample.size
    p_emp = (1.0 + float(np.sum(sample >= T - 1e-12 * max(abs(T), 1.0)))) / (B + 1.0)
    if T <= 1e-12:
        return 1.0, p_emp
    pos = sample[sample > 1e-12]
    pi0 = 1.0 - pos.size / B
    if pos.size >= 10:
        m, v = float(pos.mean()), float(pos.var(ddof=1))
        nu = max(2.0 * m * m / max(v, 1e-300), 0.2)
        a = m / nu
    else:
        nu, a = float(df), (float(pos.mean()) / df if pos.size else 1.0)
    p = float((1.0 - pi0) * stats.chi2.sf(T / a, nu))
    if float(sample.mean()) < degenerate_mean * df:
        p = max(p, float(stats.chi2.sf(T, df)))
    return p, p_emp


# ------------------------------------------------------------------------------ the analysis
@dataclass
class Analysis:
    """Everything one ranking round found: scores, lack of fit, the noise, and what the refits'
    likelihood-ratio tests need (the whitening and each candidate's null sample)."""

    scores: list
    lof: dict
    noise: dict
    ns: NoiseStructure
    Ls: list
    white: Whitened
    null_samples: dict
    df: dict
    baseline_se: dict = field(default_factory=dict)

    baseline: ModelEval | None = None
    polish_iterations: int = 0
    degenerate_mean: float = 0.0
    _rss0_polished: float | None = None   #: the polished baseline's RSS, computed once per round

    def whitened_rss(self, P: Problem, M: ModelEval) -> float:
        """RSS of ``M`` in the metric of the fitted noise after one Gauss-Newton step in its own
        (interior) Jacobian: ||e||^2, e = L^-1 r projected orthogonal to L^-1 J."""
        rows = P.rows
        rw = self.ns.whiten(self.Ls, M.r[rows])
        Jw = self.ns.whiten(self.Ls, ((P.w / P.scale)[:, None] * M.interior_J())[rows])
        Q = orthonormal_span(Jw)
        e = rw - Q @ (Q.T @ rw)
        return float(e @ e)

    def heldout_whitened(self, P: Problem, pred: np.ndarray) -> dict:
        """Per curve, the held-out prediction error in the metric of the fitted noise:
        {test_id: (e^T e, n)}, e = L_c^-1 r_c on the curve's used rows (r the relative residual of the
        held-out prediction ``pred``, L_c the Cholesky factor of the curve's block of Sigma, N1).  The
        specimen-scale direction, the start transient and the correlated error are discounted by their
        fitted variances, so a misfit is weighed against the noise of the directions it lies in
        (``core._confirmation``, ``cv_whitened_ratio``).  (inf, n) for a curve without a finite prediction."""
        r = P.relres(pred)[P.rows]
        out = {}
        for b, L in zip(self.ns.blocks, self.Ls):
            rb = r[b["idx"]]
            tid = P.curves[b["curve"]].test_id
            if not np.all(np.isfinite(rb)):
                out[tid] = (math.inf, rb.size)
                continue
            e = solve_triangular(L, rb, lower=True)
            out[tid] = (float(e @ e), int(rb.size))
        return out

    def polished_rss(self, P: Problem, M: ModelEval) -> float:
        """``whitened_rss`` after ``polish_iterations`` Levenberg-Marquardt iterations on the whitened
        objective ||L^-1 r(theta)||^2 with real model runs (``whitened_polish``); never above the
        unpolished value.  The refits minimise the calibration's objective (unwhitened, every curve by
        its weight), the likelihood-ratio test is in the fitted noise's metric: from a refit optimum far
        from the whitened one, a single linear step left 48 of 137 refits of the first final run with
        a whitened RSS above the baseline's (p_refit = 1) although their held-out error fell."""
        rss = self.whitened_rss(P, M)
        if self.polish_iterations > 0:
            Mp = whitened_polish(P, M, self.ns, self.Ls, self.polish_iterations, hold_bounds=False)
            if Mp is not M:
                rss = min(rss, self.whitened_rss(P, Mp))
        return rss

    def lr_test(self, P: Problem, M: ModelEval, effect: str) -> dict:
        """Likelihood-ratio test of a refitted candidate ``M`` against the baseline, in the metric of the
        fitted noise: T_LR = RSS0 - RSS1, both after ``polished_rss`` (the same whitened polish of the
        baseline and of the candidate); p from the candidate's bootstrap null sample (first-order
        equivalent to the score)."""
        rss0 = self.white.rss0
        if self.baseline is not None and self.polish_iterations > 0:
            if self._rss0_polished is None:
                self._rss0_polished = min(rss0, self.polished_rss(P, self.baseline))
            rss0 = self._rss0_polished
        rss1 = self.polished_rss(P, M)
        T = max(rss0 - rss1, 0.0)
        samp = self.null_samples.get(effect)
        if samp is None:
            p, pe = float(stats.chi2.sf(T, self.df.get(effect, 1))), float("nan")
        else:
            p, pe = tail_pvalue(T, samp, self.df.get(effect, 1), self.degenerate_mean)
        se = parameter_se(P, M, self.ns, self.Ls)
        return {"T_refit": T, "p_refit": p, "p_refit_bootstrap": pe, "rss_ratio_refit": rss1 / rss0
                if rss0 > 0 else 1.0, "rss0_refit": rss0, "rss1_refit": rss1, "se": se}


def whitened_polish(P: Problem, M: ModelEval, ns: NoiseStructure, Ls, iterations: int,
                    hold_bounds: bool = True) -> ModelEval:
    """``M`` moved by at most ``iterations`` Levenberg-Marquardt steps on ||L^-1 r(theta)||^2 over its
    interior free parameters (with ``hold_bounds``, those at a bound of the fit stay there; else all
    free parameters; steps are clipped to the bounds), each accepted only if a real model run lowers
    the whitened RSS; a new Jacobian after each accepted step.  Returns ``M`` itself when no step is
    accepted."""
    rows = P.rows
    a = (P.w / P.scale)[:, None]
    b = M.fit_info.get("bounds") or {}
    vals = M.params.all_values()
    cols = [j for j, keep in enumerate(M.interior()) if keep or not hold_bounds]
    if not cols:
        return M
    names = [M.free[j] for j in cols]
    lo = np.array([b.get(n, (-np.inf, np.inf))[0] for n in names], float)
    hi = np.array([b.get(n, (-np.inf, np.inf))[1] for n in names], float)
    params, pred, J = M.params, M.pred, M.J[:, cols]
    theta = np.array([vals[n] for n in names], float)
    rw = ns.whiten(Ls, M.r[rows])
    rss = float(rw @ rw)
    mu, moved = 1e-3, False
    for _ in range(int(iterations)):
        Jw = ns.whiten(Ls, (a * J)[rows])
        norms = np.linalg.norm(Jw, axis=0)
        norms[norms == 0] = 1.0
        A = Jw / norms
        accepted = False
        for _try in range(5):
            aug = np.vstack([A, math.sqrt(mu) * np.eye(A.shape[1])])
            rhs = np.concatenate([-rw, np.zeros(A.shape[1])])
            d, *_ = np.linalg.lstsq(aug, rhs, rcond=None)
            th_new = np.clip(theta + d / norms, lo, hi)
            p_new = params.replace(**{n: float(v) for n, v in zip(names, th_new)})
            pred_new, err = P.simulate(p_new)
            if not err and np.all(np.isfinite(pred_new[rows])):
                rw_new = ns.whiten(Ls, P.relres(pred_new)[rows])
                rss_new = float(rw_new @ rw_new)
                if rss_new < rss:
                    accepted = True
                    break
            mu *= 10.0
        if not accepted:
            break
        gain = (rss - rss_new) / rss if rss > 0 else 0.0
        theta, params, pred, rw, rss, moved = th_new, p_new, pred_new, rw_new, rss_new, True
        mu = max(mu / 10.0, 1e-6)
        try:
            J = P.jacobian(params, names, pred, bounds=b)
        except DiagnosisError:
            # no sensitivity at the new point (a one-sided step fails): keep the last Jacobian, stop here
            break
        if gain < 1e-4:
            break
    if not moved:
        return M
    Jfull = np.zeros_like(M.J)
    Jfull[:, cols] = J
    info = dict(M.fit_info)
    info["polished"] = True
    return ModelEval(M.name, params, list(M.free), pred, P.relres(pred), Jfull, P.set_nmad(pred), {}, info)


def parameter_se(P: Problem, M: ModelEval, ns: NoiseStructure, Ls) -> dict:
    """Standard errors of the free parameters of ``M`` under the fitted noise: sqrt(diag((Jw^T Jw)^-1))."""
    rows = P.rows
    Jw = ns.whiten(Ls, ((P.w / P.scale)[:, None] * M.J)[rows])
    norms = np.linalg.norm(Jw, axis=0)
    ok = norms > 0
    out = {n: float("inf") for n, k in zip(M.free, ok) if not k}
    if ok.any():
        A = Jw[:, ok] / norms[ok]                     # unit columns: the inverse is well scaled
        try:
            cov = np.linalg.pinv(A.T @ A, rcond=1e-12)
        except np.linalg.LinAlgError:
            return {}
        for j, n in enumerate(np.array(M.free)[ok]):
            out[str(n)] = float(math.sqrt(max(cov[j, j], 0.0)) / norms[ok][j])
    return out


def _sensitivities(P, base, entries, progress):
    """Secant sensitivities of every entry (model runs); an entry that cannot run is kept with its error."""
    out = []
    for ent in entries:
        if progress:
            progress(f"  sensitivity of {ent.name} ...")
        try:
            cols = []
            for cp in ent.parameters:
                step = cp.typical - cp.null
                pj, err = P.simulate(ent.apply(base.params, **{cp.name: cp.typical}))
                if err:
                    raise RuntimeError("; ".join(f"{k}: {v}" for k, v in err.items()))
                cols.append((pj - base.pred) / step)
            out.append((ent, np.column_stack(cols), ""))
        except Exception as exc:  # noqa: BLE001 - reported in the ranking with its message, never dropped
            out.append((ent, None, f"{type(exc).__name__}: {exc}"))
    return out


def _noise_structure(P: Problem, pred, th: dict) -> NoiseStructure:
    """The noise model's pieces (``noise.py``) at the prediction ``pred``, with the thresholds' settings."""
    return NoiseStructure(P, pred, float(th["noise_dynamic_rate"]), float(th["noise_transient_strain"]),
                          float(th["scatter_prior_percent"]) / 100.0, float(th["scatter_prior_dof"]))


def whitened_baseline(P: Problem, base: ModelEval, B, G, th: dict, progress=None, user=None) -> ModelEval:
    """The baseline at the optimum of the *whitened* objective (generalised least squares under a
    first noise estimate: REML on the calibration fit's residual, mean model [J, B, G]): the better
    (lower whitened RSS) of

    * the calibration fit polished by ``polish_iterations`` Levenberg-Marquardt steps on
      ||L^-1 r(theta)||^2 (``whitened_polish``), and
    * a whitened fit of all the free parameters from the user's values ``user`` (at most
      ``gls_iterations`` steps, parameters free to leave a bound).

    The calibration minimises the unwhitened objective; the score and lack-of-fit tests are defined
    at the null model's maximum-likelihood estimate under the noise, which is this one.  On a null of
    the second final run (seed 70068: five curves, specimen scatter 1.0 %) the calibration took the
    locking stretch lambda_L_N from the user's 2.99 to its bound 20 (also from the truth: the
    unwhitened objective is flat there), and the misfit this leaves in the hardening read as lack of
    fit, p = 7e-9, even in the metric of the generator's own noise covariance (T = 142 on 8 degrees
    of freedom); a polish cannot leave that flat bound."""
    n_it = int(th["polish_iterations"])
    if n_it <= 0:
        return base
    rows = P.rows
    J = ((P.w / P.scale)[:, None] * base.interior_J())[rows]
    ns = _noise_structure(P, base.pred, th)
    if progress:
        progress("  baseline: generalised least squares under a first noise estimate ...")
    theta, _nm, _state = ns.fit(base.r[rows], orthonormal_span(np.column_stack([J, B, G])))
    Ls = ns.cholesky(theta)

    def wrss(M):
        rw = ns.whiten(Ls, M.r[rows])
        return float(rw @ rw)

    best = whitened_polish(P, base, ns, Ls, n_it)
    n_gls = int(th["gls_iterations"])
    if user is not None and n_gls > 0:
        from fits.diagnostics.confirm import evaluate_model
        bounds = base.fit_info.get("bounds") or {}
        uv = user.all_values()
        inside = {n: float(np.clip(uv[n], *bounds.get(n, (-np.inf, np.inf)))) for n in base.free}
        try:
            start = evaluate_model(P, base.name, user.replace(**inside), base.free, bounds, dict(base.fit_info))
            alt = whitened_polish(P, start, ns, Ls, n_gls, hold_bounds=False)
        except DiagnosisError:
            alt = None
        if alt is not None and wrss(alt) < wrss(best):
            alt.fit_info["gls_start"] = "your parameters"
            best = alt
    return best


def _likelihood_ratio_report(ns, r, J, B, G, n_b, seed_b, steps_b, dgm, progress=None) -> dict:
    """Reported, not deciding: the likelihood-ratio form of the lack of fit (``lof.py``, L2), its own draws."""
    if progress:
        progress("  lack of fit, likelihood-ratio form (noise under each mean model; bootstrap) ...")
    lrt = lack_of_fit_lr(ns, r, J, B, G, n_b, seed_b, steps_b)
    out = {"T": lrt.lr["lof"], "df": lrt.df["lof"], "parts": {}, "null_noise": lrt.null_noise.text(),
           "p_chi2": float(stats.chi2.sf(lrt.lr["lof"], max(lrt.df["lof"], 1)))}
    out["p_value"], out["p_bootstrap"] = tail_pvalue(lrt.lr["lof"], lrt.samples["lof"], lrt.df["lof"], dgm)
    out["parts"] = _lof_parts(lrt.lr, lrt.samples, lrt.df, dgm)
    return out


def _lof_parts(T: dict, samples: dict, df: dict, dgm: float) -> dict:
    """The shared and pure-error parts of a lack-of-fit statistic (those with degrees of freedom):
    statistic, df, calibrated and empirical bootstrap p-value."""
    parts = {}
    for key in ("lof_shared", "lof_pure"):
        if key in T and df.get(key):
            p, pe = tail_pvalue(T[key], samples[key], df[key], dgm)
            parts[key] = {"p_value": p, "p_bootstrap": pe, "T": T[key], "df": df[key]}
    return parts


def analyse(P: Problem, base: ModelEval, entries: list[CatalogueEntry], th: dict, progress=None,
            seed: int = 0, user=None, gls_baseline: bool = True, likelihood_ratio: bool = False) -> Analysis:
    """One ranking round (module docstring): noise, lack of fit, scores, bootstrap calibration.

    ``gls_baseline``: move ``base`` to the whitened optimum first (``whitened_baseline``; model runs).
    False only for a residual that no model run reproduces (the tests of the linear machinery,
    which hand in a drawn residual).  ``likelihood_ratio``: also compute the reported, not deciding,
    likelihood-ratio form of the lack of fit (``lof.py``; 3-20 s; ``diagnose`` passes its own
    ``likelihood_ratio``, on in the CLI and the benchmark)."""
    from fits.diagnostics.bootstrap import bootstrap_statistics

    rows = P.rows
    a = (P.w / P.scale)[:, None]
    Bfull, bnames = shared_basis(P, int(th["lof_degree"]))
    Gfull, gnames = replicate_basis(P, int(th["replicate_degree"]))
    B, G = Bfull[rows], Gfull[rows]
    if gls_baseline:
        base = whitened_baseline(P, base, B, G, th, progress, user)
    r = base.r[rows]
    J = (a * base.interior_J())[rows]
    sens = _sensitivities(P, base, entries, progress)
    cands, scores = [], []
    for ent, S, err in sens:
        cs = CandidateScore(ent.name, len(ent.parameters))
        if err:
            cs.error, cs.identifiable = err, False
            cs.note = f"the candidate model cannot run on these tests ({err}): not tested"
            scores.append(cs)
            continue
        cs.S = S
        steps = np.array([cp.typical - cp.null for cp in ent.parameters])
        A = (a * S)[rows] * steps
        # psi within its bounds and within +-score_max_steps typical magnitudes: the linearisation at the
        # null says nothing about 1e5 typical magnitudes (a near-zero sensitivity would otherwise "fit")
        cap = float(th["score_max_steps"])
        lo = np.array([max((cp.lower - cp.null) / s if s > 0 else (cp.upper - cp.null) / s, -cap)
                       for cp, s in zip(ent.parameters, steps)])
        hi = np.array([min((cp.upper - cp.null) / s if s > 0 else (cp.lower - cp.null) / s, cap)
                       for cp, s in zip(ent.parameters, steps)])
        if not np.all(np.linalg.norm(A, axis=0) > 0):
            cs.identifiable = False
            cs.note = "no sensitivity at all in these tests: " + ent.identifiable_from
            scores.append(cs)
            continue
        cands.append((ent.name, A, lo, hi))
        scores.append(cs)
    # noise: REML under the largest mean model [J, B, G, A_1..A_K], so that misfit any alternative or
    # candidate describes is not called noise (without the candidates, the misfit of a user's
    # tension-only effect became a 5.7 % curve-long "correlated error" and the effect was not found);
    # the curve-level degrees of freedom this uses up are why the scatter has a prior (N4)
    ns = _noise_structure(P, base.pred, th)
    X = orthonormal_span(np.column_stack([J, B, G] + [A for _, A, _, _ in cands]))
    if progress:
        progress("  noise model (REML) ...")
    theta, nm, state = ns.fit(r, X)
    Ls = ns.cholesky(theta)
    W = Whitened(ns, Ls, r, J, B, G, cands)
    obs = W.all_statistics()
    df = {"lof": W.QA.shape[1], "lof_shared": W.QB.shape[1], "lof_pure": W.QG.shape[1]}
    df.update({name: A.shape[1] for name, A, _, _ in cands})
    if progress:
        progress(f"  noise: {nm.text()}; bootstrap ({int(th['bootstrap_replicates'])} replicates) ...")
    # the lack-of-fit statistics' null distributions are drawn from the noise estimated under their
    # null (mean model [J, G]: no shared alternative B, no candidate), the candidates' from the data's
    # estimate (mean model with the candidates: a missing effect is not noise); every replicate is
    # analysed exactly as the data (bootstrap.py)
    theta0, nm0, _state0 = ns.fit(r, orthonormal_span(np.column_stack([J, G])))
    n_b, seed_b, steps_b = int(th["bootstrap_replicates"]), int(th["bootstrap_seed"]) + seed, int(th["bootstrap_fisher_steps"])
    samples = bootstrap_statistics(ns, state, Ls, J, B, G, cands, n_b, seed_b, steps_b)
    samples.update({k: v for k, v in bootstrap_statistics(ns, state, Ls, J, B, G, [], n_b, seed_b, steps_b,
                                                          draw_Ls=ns.cholesky(theta0)).items()
                    if k in ("lof", "lof_shared", "lof_pure")})
    # lack of fit
    dgm = float(th["bootstrap_degenerate_mean"])
    p_lof, pe_lof = tail_pvalue(obs["lof"], samples["lof"], df["lof"], dgm)
    parts = _lof_parts(obs, samples, df, dgm)
    lr_report = _likelihood_ratio_report(ns, r, J, B, G, n_b, seed_b, steps_b, dgm, progress) if likelihood_ratio else None
    fit = W.QA @ (W.QA.T @ W.e0)
    share = np.array([float(np.sum(fit[b["idx"]] ** 2)) for b in ns.blocks])
    share = share / share.sum() if share.sum() > 0 else share
    used_curves = [c for k, c in enumerate(P.curves) if rows[P.slices[k]].any()]
    lof = {"T": obs["lof"], "df": df["lof"], "p_value": p_lof, "p_bootstrap": pe_lof,
           "p_chi2": float(stats.chi2.sf(obs["lof"], max(df["lof"], 1))),
           "significant": bool(p_lof < th["lof_alpha"]), "parts": parts, "likelihood_ratio": lr_report,
           "rss_ratio": (W.rss0 - obs["lof"]) / W.rss0 if W.rss0 > 0 else 1.0,
           "alternatives": {"shared": bnames, "replicate": gnames},
           "curve_share": {c.test_id: float(s) for c, s in zip(used_curves, share)},
           "pure_error": bool(G.shape[1] > 0)}
    # candidates
    by_name = {name: j for j, (name, *_r) in enumerate(W.cands)}
    nc_all = len(entries)
    for cs in scores:
        if cs.effect not in by_name:
            continue
        j = by_name[cs.effect]
        ent = next(e for e in entries if e.name == cs.effect)
        T, u, Ap = W.candidate(j)
        cs.T, cs.F = T, T / cs.k
        cs.p_value, cs.p_bootstrap = tail_pvalue(T, samples[cs.effect], cs.k, dgm)
        one = cs.k == 1 and ent.parameters[0].one_sided
        cs.p_chi2 = float((0.5 if one else 1.0) * stats.chi2.sf(T, cs.k)) if T > 0 else 1.0
        cs.log10_p = math.log10(max(cs.p_value, 1e-300))
        cs.rss_ratio = (W.rss0 - T) / W.rss0 if W.rss0 > 0 else 1.0
        cs.noncentrality = float(np.sum(Ap * Ap))
        cs.identifiable = cs.noncentrality >= th["lambda_identifiable"] or cs.p_value < th["alpha"] / max(nc_all, 1)
        lacking = missing_data(ent, P.testset)
        if lacking:
            cs.identifiable = False
            cs.note = (f"not identifiable from these tests: the mechanism's own evidence is missing (needs {lacking}); "
                       f"its signature here (noncentrality {cs.noncentrality:.3g}) could come from another mechanism")
        elif not cs.identifiable:
            cs.note = (f"not identifiable from these tests: even a typical magnitude changes the whitened "
                       f"residual by a noncentrality of {cs.noncentrality:.2g} < {th['lambda_identifiable']:g} "
                       f"once the baseline parameters have adjusted. Needs: {ent.identifiable_from}")
        steps = [cp.typical - cp.null for cp in ent.parameters]
        cs.psi_hat = {cp.name: float(cp.null + ui * s) for cp, ui, s in zip(ent.parameters, u, steps)}
        d = Ap @ u if np.any(u != 0) else Ap.sum(axis=1)
        cs.direction = d / max(np.linalg.norm(d), 1e-300)
    ident = [cs for cs in scores if cs.identifiable and not cs.error]
    if ident:
        for cs, adj in zip(ident, holm([cs.p_value for cs in ident])):
            cs.p_adjusted = float(adj)
    scores.sort(key=lambda cs: (not (cs.identifiable and not cs.error), cs.log10_p, -cs.T))
    return Analysis(scores, lof, nm.describe() | {"text": nm.text(), "reml": state["reml"],
                                                  "null_model": nm0.describe() | {"text": nm0.text()}}, ns, Ls, W,
                    {k: v for k, v in samples.items()}, df, parameter_se(P, base, ns, Ls), base,
                    int(th["polish_iterations"]), dgm)
