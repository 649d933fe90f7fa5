"""``diagnose``: where the model fails, which effect is missing, add it and watch the error fall.

The steps of one diagnosis (docs/diagnostics.md):

1. can these data be judged at all (``check_data``)?  A single curve, curves whose strain ranges do
   not overlap, a declared replicate group with one curve: verdict ``insufficient_data`` naming why;
2. the baseline fit (``confirm.fit_model``); a model that cannot run, or a fit that did not converge
   (it stopped at its evaluation limit and one more Gauss-Newton step would still lower its
   objective by more than ``baseline_gn_gain_max``): ``insufficient_data``;
3. one ranking round (``ranking.analyse``): the noise model learned from the residuals, the
   lack-of-fit test, a score test per catalogue candidate, all calibrated by a parametric bootstrap;
4. refits of the top candidates, their likelihood-ratio tests and held-out errors (``confirm``);
5. the verdict (``verdict.decide``) and the findings: baseline parameters the data moved far from the
   user's values, and the values a confirmed effect needs.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from bcpmat.errors import BcpError
from bcpmat.params import MaterialParameters
from fits.diagnostics.catalogue import catalogue as _catalogue, get_entry as _get_entry
from fits.diagnostics.confirm import cv_nmad, evaluate_model, fit_model, trimmed_ratio
from fits.diagnostics.noise import orthonormal_span
from fits.diagnostics.problem import DiagnosisError, Problem
from fits.diagnostics.ranking import analyse
from fits.diagnostics.verdict import decide, load_thresholds, with_remainder
from fits.simulate import thermal_of

__all__ = ["diagnose", "Diagnosis", "default_free", "Step", "check_data"]


def default_free(params: MaterialParameters, testset) -> list[str]:
    """Default baseline free parameters: mu_I, tau_hat, m (eqs. 5-6), mu_N, lambda_L_N (eq. 4);
    q (eq. 9) when it is in the model (q != 0) and the set has two or more temperatures or adiabatic
    tests with beta > 0; f1, f2, e1, e2 (eq. 7) when yield evolution is in the model (f1, f2 not both
    1); every parameter of hook effects already in it.  A base-model effect at its null (q = 0,
    beta = 0, f1 = f2 = 1) is *not* freed: it is a candidate the diagnosis tests and names."""
    free = ["mu_I", "tau_hat", "m", "mu_N", "lambda_L_N"]
    temps = {round(c.temperature_K, 1) for c in testset}
    heated = params.values["beta"] > 0 and any(thermal_of(c) for c in testset)
    if _get_entry("temperature_dependent_flow").is_active(params) and (len(temps) >= 2 or heated):
        free.append("q")
    if _get_entry("yield_evolution").is_active(params):
        free += ["f1", "f2", "e1", "e2"]
    for e in params.effects:
        ent = next((x for x in _catalogue() if x.name == e["name"]), None)
        if ent is not None and ent.is_active(params):
            free += [n for n in ent.free_names() if n not in free]
    return free


def check_data(testset, th: dict) -> list[str]:
    """Why these data cannot be judged (empty list: they can): fewer than two curves with positive
    weight; no two curves whose strain ranges overlap by ``min_overlap_strain`` with three points of
    each inside; a declared replicate group with a single curve."""
    reasons = []
    used = []
    for c in testset:
        pw = c.point_weight if c.point_weight is not None else np.ones(c.true_strain.size)
        ok = pw > 0
        if c.weight > 0 and ok.any():
            used.append((c, np.abs(np.asarray(c.true_strain, float))[ok]))   # magnitudes (signed for cyclic)
    if len(used) < 2:
        reasons.append(f"{len(used)} curve(s) with positive weight: the diagnosis compares curves with each other "
                       "(misfit is what is consistent across conditions, noise what is not) and needs at least two")
    else:
        need = float(th["min_overlap_strain"])
        ok = False
        for i in range(len(used)):
            for j in range(i + 1, len(used)):
                a, b = used[i][1], used[j][1]
                lo, hi = max(a.min(), b.min()), min(a.max(), b.max())
                if hi - lo >= need and np.sum((a >= lo) & (a <= hi)) >= 3 and np.sum((b >= lo) & (b <= hi)) >= 3:
                    ok = True
                    break
            if ok:
                break
        if not ok:
            rng = ", ".join(f"{c.test_id} {s.min():.3g}-{s.max():.3g}" for c, s in used)
            reasons.append(f"no two curves overlap in strain by {need:g} or more (ranges: {rng}): without a common "
                           "strain range a misfit cannot be told from curve-to-curve noise")
    groups = testset.replicate_groups() if hasattr(testset, "replicate_groups") else {}
    usable = {c.test_id for c, _ in used}
    for g, ids in groups.items():
        n_used = sum(1 for i in ids if i in usable)
        if len(ids) < 2:
            reasons.append(f"replicate group {g!r} holds a single curve ({ids[0]}): a replicate group needs two or "
                           "more curves at one condition (add its replicates or clear its replicate_group)")
        elif n_used < 2:
            # the pure-error basis (ranking.replicate_basis) counts only curves that carry weight
            reasons.append(f"replicate group {g!r} has {n_used} curve(s) with positive weight ({', '.join(ids)}): "
                           "a replicate group needs two or more weighted curves at one condition")
    return reasons


@dataclass
class Step:
    """One ranking round on a model: scores, lack of fit, noise, confirmations, verdict."""

    model: object
    cv: dict
    scores: list
    lof: dict
    confirmations: dict
    verdict: dict
    models: dict = field(default_factory=dict)   #: refitted candidate models by effect
    suggestions: list = field(default_factory=list)
    noise: dict = field(default_factory=dict)
    findings: list = field(default_factory=list)
    gls: object = None   #: the model at the whitened (generalised least squares) optimum the tests are at


@dataclass
class Diagnosis:
    testset: object
    problem: Problem | None
    thresholds: dict
    baseline: object
    steps: list
    waterfall: list
    added_models: list
    elapsed_s: float = 0.0
    notes: list = field(default_factory=list)
    insufficient: list = field(default_factory=list)   #: why the data cannot be judged
    remainder: Step | None = None   #: the round on the model with the first round's top effect added

    @property
    def verdict(self) -> str:
        return "insufficient_data" if self.insufficient else self.steps[0].verdict["verdict"]

    @property
    def top_effect(self):
        return None if self.insufficient else self.steps[0].verdict.get("top_effect")

    @property
    def partial_effect(self):
        """A confirmed effect that explains only part of an ``unexplained`` misfit (``verdict.with_remainder``)."""
        return None if self.insufficient or not self.steps else self.steps[0].verdict.get("partial_effect")

    def ranking(self, step: int = 0) -> list[dict]:
        return _ranking_rows(self.steps[step]) if self.steps else []

    def to_dict(self) -> dict:
        st0 = self.steps[0] if self.steps else None
        base = None
        if self.baseline is not None:
            base = {"free": self.baseline.free, "train_nmad": self.baseline.train_nmad,
                    "cv_nmad": st0.cv["cv_nmad"] if st0 else None, "cv_groups": st0.cv["groups"] if st0 else {},
                    "warnings": self.baseline.fit_info.get("warnings", [])}
            gls = st0.gls if st0 else None
            if gls is not None:
                base["gls"] = {"values": {n: gls.params.all_values()[n] for n in gls.free},
                               "start": gls.fit_info.get("gls_start", "calibration fit")}
        v = st0.verdict if st0 else {}
        return {
            "format": "bcp-diagnosis/2",
            "testset": getattr(self.testset, "name", ""),
            "verdict": self.verdict,
            "top_effect": self.top_effect,
            "evidence": ("cannot judge these data: " + "; ".join(self.insufficient)) if self.insufficient
            else v.get("evidence"),
            "insufficient_data": self.insufficient,
            "partial_effect": self.partial_effect,
            "remainder": (dict(v.get("remainder", {}), lack_of_fit_p=self.remainder.lof.get("p_value"),
                               lack_of_fit=self.remainder.lof, noise=self.remainder.noise,
                               model_values=_model_values(self.remainder),
                               ranking=_ranking_rows(self.remainder)) if self.remainder is not None else None),
            "ambiguous_with": v.get("ambiguous_with", []),
            "suggested_tests": st0.suggestions if st0 else [],
            "noise": st0.noise if st0 else {},
            "findings": st0.findings if st0 else [],
            "ranking": self.ranking(0),
            "lack_of_fit": st0.lof if st0 else {},
            "baseline": base,
            "waterfall": self.waterfall,
            "auto_steps": [{"model": s.model.name, "verdict": s.verdict["verdict"], "top_effect": s.verdict.get("top_effect"),
                            "lack_of_fit_p": s.lof.get("p_value"), "noise": s.noise, "model_values": _model_values(s),
                            "ranking": self.ranking(i)} for i, s in enumerate(self.steps)],
            "thresholds": self.thresholds,
            "elapsed_s": self.elapsed_s,
            "notes": self.notes,
        }

    def save(self, out, figures: bool = True):
        from fits.diagnostics.report import write_outputs

        return write_outputs(self, out, figures=figures)


def _model_values(st: Step) -> dict:
    """The free parameters of a round's model at its fit: {name: value}."""
    vals = st.model.params.all_values()
    return {n: float(vals[n]) for n in st.model.free}


def _ranking_rows(st: Step) -> list[dict]:
    """The ranking table of one round (one row per candidate, in score order)."""
    out = []
    for s in st.scores:
        c = st.confirmations.get(s.effect, {})
        out.append({"effect": s.effect, "p_value": s.p_value, "p_bootstrap": s.p_bootstrap, "p_chi2": s.p_chi2,
                    "p_adjusted": s.p_adjusted, "cv_error_ratio": c.get("cv_error_ratio"),
                    "cv_whitened_ratio": c.get("cv_whitened_ratio"),
                    "p_refit": c.get("p_refit"), "identifiable": s.identifiable, "T": s.T,
                    "rss_ratio": s.rss_ratio, "noncentrality": s.noncentrality, "psi_hat": s.psi_hat,
                    "note": s.note or s.error})
    return out


def _candidates(params, exclude=(), only=None):
    return [e for e in _catalogue() if e.name not in exclude and not e.is_active(params)
            and (only is None or e.name in only)]


def _start_for(entry, base_params, psi_hat):
    vals = {}
    for p in entry.parameters:
        v = psi_hat.get(p.name, p.null)
        if abs(v - p.null) < 0.05 * abs(p.typical - p.null):   # score says ~null: start half-way to typical
            v = p.null + 0.5 * (p.typical - p.null)
        vals[p.name] = min(max(v, p.lower), p.upper)
    return entry.apply(base_params, **vals)


def _confirmation(P, an, base, cvb, M, cvm, effect) -> dict:
    """Refit and held-out figures of a candidate model against the baseline.

    ``cv_error_ratio`` (the decision figure, also ``cv_trimmed_ratio``) is
    :func:`~fits.diagnostics.confirm.trimmed_ratio` over the held-out groups of the groups' mean
    held-out NMADs with and without the effect: the gain must show beyond the one group where it is
    largest (a parameter only one group constrains keeps the full fit's value when that group is left
    out: a second flow process seen in one Hopkinson curve), and it is not outvoted by groups the
    effect does not touch (the median over groups, ``cv_median_ratio``, its decision figure until the
    eighth final run, was: a temperature dependence seen in two conditions of seven).
    ``cv_nmad_ratio`` is the pooled ratio of the weighted-mean CV NMADs, reported only: as a decision
    figure (the smaller of it and the median) it was tried on the development trials and confirmed a
    second flow process on a null through that Hopkinson curve (pooled 0.86, median 1.01).
    A held-out curve the candidate cannot predict makes its group infinite.  The likelihood-ratio test is
    ``Analysis.lr_test`` (fitted noise, bootstrap-calibrated)."""
    ratios, with_g, without_g = [], [], []
    for label, ids in cvb["groups"].items():
        a = np.mean([cvm["per_curve"][t] for t in ids])
        b = np.mean([cvb["per_curve"][t] for t in ids])
        if np.isfinite(b) and b > 0:
            # a group the candidate cannot predict (its refit fails there) counts against it
            a = a if np.isfinite(a) else math.inf
            ratios.append(a / b)
            with_g.append(a)
            without_g.append(b)
    med = float(np.median(ratios)) if ratios else float("nan")
    trimmed = trimmed_ratio(with_g, without_g)
    whitened, w_ratios = _whitened_heldout_ratio(P, an, cvb, cvm)
    pooled = (math.inf if cvm["failed"] else cvm["cv_nmad"] / cvb["cv_nmad"]) if cvb["cv_nmad"] > 0 else float("nan")
    out = an.lr_test(P, M, effect)
    ob, om = base.fit_info.get("objective"), M.fit_info.get("objective")
    if ob is not None and om is not None and np.isfinite(ob) and np.isfinite(om) and om > ob * (1 + 1e-9):
        # a nested model that fits worse than the baseline did not converge to its optimum (its
        # Gauss-Newton step would otherwise be credited to the effect: the PMMA tutorial's viscous
        # network read p = 1.7e-8 with a training NMAD of 2.89 % against the baseline's 2.46 %)
        out.update(T_refit=0.0, p_refit=1.0, p_refit_bootstrap=1.0, rss_ratio_refit=1.0, refit_valid=False,
                   note=f"the refit ended above the baseline's objective ({om:.4g} > {ob:.4g}): not better")
    out.setdefault("refit_valid", True)
    out.update({"train_nmad": M.train_nmad, "cv_nmad": cvm["cv_nmad"], "cv_nmad_baseline": cvb["cv_nmad"],
                "cv_error_ratio": trimmed, "cv_trimmed_ratio": trimmed, "cv_median_ratio": med, "cv_nmad_ratio": pooled,
                "cv_whitened_ratio": whitened, "whitened_group_ratios": w_ratios,
                "group_ratios": ratios, "cv_per_curve": cvm["per_curve"], "n_params": M.n_params,
                "values": {n: M.params.all_values()[n] for n in M.free if n not in base.free}})
    return out


def _whitened_heldout_ratio(P, an, cvb, cvm) -> tuple[float, list]:
    """The held-out error ratio in the metric of the fitted noise (``cv_whitened_ratio``):
    :func:`~fits.diagnostics.confirm.trimmed_ratio` over the held-out groups of the groups' whitened
    root-mean-square held-out error sqrt(sum e^T e / sum n) (``Analysis.heldout_whitened``: e the
    held-out prediction error whitened by the round's noise, N1), with and without the effect.

    The NMAD ratio weighs every point alike; here a held-out curve's specimen scale, its Hopkinson
    ringing or a long drift count by their fitted variances.  Reported, not deciding: as a second way
    to confirm it named one right and two wrong effects on the ninth final run, and it is less
    contrasted than the NMAD ratio (each held-out curve's own noise weighs n in e^T e whatever the
    model; docs/diagnostics.md, "The held-out error in the noise's metric").  Returns (ratio,
    per-group ratios)."""
    wb, wm = an.heldout_whitened(P, cvb["pred"]), an.heldout_whitened(P, cvm["pred"])
    with_g, without_g, ratios = [], [], []
    for ids in cvb["groups"].values():
        ids = [t for t in ids if t in wb]
        if not ids:
            continue
        n = sum(wb[t][1] for t in ids)
        b = math.sqrt(sum(wb[t][0] for t in ids) / n)
        a = math.sqrt(sum(wm[t][0] for t in ids) / n)
        if math.isfinite(b) and b > 0:
            with_g.append(a)
            without_g.append(b)
            ratios.append(a / b)
    return trimmed_ratio(with_g, without_g), ratios


def _fmt(v: float, se: float | None = None) -> str:
    """A value (with its standard error) for the findings: stresses and moduli in MPa, others plain."""
    mpa = abs(v) >= 1e6
    x = v / 1e6 if mpa else v
    out = f"{x:.4g}" if mpa else f"{x:.3g}"
    if se is not None and np.isfinite(se):
        out += f" ± {(se / 1e6 if mpa else se):.2g}"
    return out + (" MPa" if mpa else "")


def _findings(user: MaterialParameters, base, an, conf, verdict, th) -> list[str]:
    """Findings in words: baseline parameters the refit moved far from the user's values, and what a
    confirmed effect needs."""
    out = []
    gls = an.baseline if an.baseline is not None else base
    uv, bv, cv = user.all_values(), gls.params.all_values(), base.params.all_values()
    for n in base.free:
        se = an.baseline_se.get(n)
        d = bv[n] - uv[n]
        far = lambda x, y: (se and np.isfinite(se) and abs(x - y) > th["finding_z"] * se  # noqa: E731
                            and abs(x - y) > th["finding_rel"] * max(abs(x), abs(y)))
        if far(bv[n], uv[n]):
            out.append(f"the data need {n} = {_fmt(bv[n], se)}; your model had {_fmt(uv[n])} "
                       f"(moved by {abs(d) / se:.0f} standard errors in the baseline refit under the noise found)")
        if far(cv[n], bv[n]) and far(cv[n], uv[n]):
            # the calibration fit left the user's value for one the GLS baseline does not keep
            out.append(f"under the noise found in the data (generalised least squares) {n} = {_fmt(bv[n], se)}; "
                       f"the unweighted calibration fit reached {_fmt(cv[n])}: that fit is not the one to keep")
    top = verdict.get("top_effect")
    if top and top in conf:
        c = conf[top]
        for n, v in c["values"].items():
            ent = _get_entry(top)
            null = next((p.null for p in ent.parameters if p.name == n), None)
            had = "it is off in your model" if null is not None else "held at a test value in the score test"
            out.append(f"the data need {n} = {_fmt(v, c['se'].get(n))} ({top}); " +
                       (f"your model had {_fmt(null)} ({had})" if null is not None else had))
    return out


def _refit(P, base, ent, score, user, th):
    """Refit baseline + effect from two starts and keep the better (lower calibration objective):
    the baseline optimum with the score test's linearised estimate, and the user's own parameters
    with the effect at that estimate.  A baseline that absorbed a missing effect by moving its
    parameters (the network locking stretch standing in for pressure dependence, found on the
    development trials) sits in another basin than the model with the effect.

    If both end above the baseline's objective (the nested model's optimum cannot be worse, so those
    fits did not converge; 73 of the second final run's 197 refits read p_refit = 1, which this or
    no whitened improvement gives), a third start: the baseline optimum with the effect 1 % of its
    typical magnitude off its null, from where descent can only improve on the baseline."""
    free = base.free + [n for n in ent.free_names() if n not in base.free]
    starts = [("baseline optimum", _start_for(ent, base.params, score.psi_hat))]
    if user is not None and not ent.is_active(user):
        try:
            starts.append(("your parameters", _start_for(ent, user, score.psi_hat)))
        except BcpError:
            pass
    best, err = None, ""

    def attempt(label, st):
        nonlocal best, err
        try:
            M = fit_model(P, f"{base.name} + {ent.name}", st, free, ent.bounds(), int(th["refit_max_nfev"]))
        except (BcpError, ValueError, RuntimeError, np.linalg.LinAlgError) as exc:
            err = str(exc)
            return
        M.fit_info["start"] = label
        if best is None or M.fit_info.get("objective", np.inf) < best.fit_info.get("objective", np.inf):
            best = M

    for label, st in starts:
        attempt(label, st)
    if not (best is not None and best.fit_info.get("objective", np.inf) <= base.fit_info.get("objective", np.inf) * (1 + 1e-9)):
        near_null = {p.name: p.null + 0.01 * (p.typical - p.null) for p in ent.parameters}
        attempt("baseline optimum, effect near its null", ent.apply(base.params, **near_null))
    return best, err


class NoiseEstimateError(DiagnosisError):
    """The noise model and the tests on it cannot be computed from the residuals (a singular solve)."""


def _round(P, base, th, cv_mode, progress, suggest=True, only=None, seed=0, user=None, lr_lof=False):
    ents = _candidates(base.params, (), only)
    try:
        an = analyse(P, base, ents, th, progress=progress, seed=seed, user=user, likelihood_ratio=lr_lof)
    except np.linalg.LinAlgError as exc:
        raise NoiseEstimateError(
            f"the noise model and the score tests cannot be computed from the residuals of {base.name!r} ({exc}): "
            "too few points for the fitted parameters") from exc
    scores, lof = an.scores, an.lof
    cvb = cv_nmad(P, base, mode=cv_mode, max_nfev=int(th["cv_max_nfev"]))
    conf, models = {}, {}
    k = int(th["top_k_refit"])
    # screen (two-stage): the refits and their likelihood-ratio tests decide, the score tests only
    # choose what to refit.  Refit the top k identifiable candidates by score when the lack-of-fit p or
    # some candidate's unadjusted p is below ``screen_alpha``: a baseline that absorbed an effect by
    # moving its parameters (pressure dependence mimicked by the locking stretch) leaves a small local
    # score and a lack of fit just above ``lof_alpha``, and only the refit from the user's parameters
    # finds the other basin.  The confirmation levels are unchanged (``verdict.decide``).
    ident = [s for s in scores if s.identifiable and not s.error]
    screened = (lof.get("significant") or lof.get("p_value", 1.0) < th["screen_alpha"]
                or any(s.p_value < th["screen_alpha"] for s in ident))
    top = ident[:k] if screened else []
    for s in top:
        ent = _get_entry(s.effect)
        if progress:
            progress(f"  refitting with {s.effect} ...")
        M, err = _refit(P, an.baseline or base, ent, s, user, th)   # psi_hat is at the GLS baseline
        if M is None:
            s.note = (s.note + "; " if s.note else "") + f"refit failed, not confirmed: {err}"
            continue
        cvm = cv_nmad(P, M, mode=cv_mode, max_nfev=int(th["cv_max_nfev"]))
        models[s.effect] = M
        conf[s.effect] = _confirmation(P, an, base, cvb, M, cvm, s.effect)
        if conf[s.effect].get("note"):
            s.note = (s.note + "; " if s.note else "") + conf[s.effect]["note"]
        if cvm["failed"]:
            s.note = (s.note + "; " if s.note else "") + "held-out prediction failed on " + "; ".join(
                f"{k}: {v}" for k, v in cvm["failed"].items())
    v = decide(scores, conf, lof, th, an.noise)
    st = Step(base, cvb, scores, lof, conf, v, models, noise=an.noise, gls=an.baseline)
    st.findings = _findings(user or base.params, base, an, conf, v, th)
    if suggest:
        from fits.diagnostics.suggest import identifying_tests, mimic_params, separating_tests
        try:
            if v["verdict"] == "missing_effect" and v["ambiguous_with"]:
                other = v["ambiguous_with"][0]["effect"]
                ma = models[v["top_effect"]].params
                mb = models[other].params if other in models else _start_for(_get_entry(other), base.params, {})
                st.suggestions = [{"separate": [v["top_effect"], other], "tests": separating_tests(ma, mb, P.testset)[:3]}]
            for s in scores:
                if not s.identifiable and not s.error and s.S is not None and s.noncentrality < th["lambda_identifiable"]:
                    if len(st.suggestions) < 4:
                        ent = _get_entry(s.effect)
                        mim = mimic_params(P, base, s.S, [p.typical - p.null for p in ent.parameters])
                        st.suggestions.append({"identify": s.effect,
                                               "tests": identifying_tests(ent, base.params, P.testset, mim)[:2]})
        except Exception as exc:  # noqa: BLE001 - suggestions are advisory
            st.suggestions.append({"error": str(exc)})
    return st


def _gn_gain(P, M) -> float:
    """Relative decrease of the calibration objective that one more Gauss-Newton step would give
    (0 at a converged optimum; parameters at a bound held)."""
    npts = np.array([max(np.sum(c.point_weight if c.point_weight is not None else np.ones(c.true_strain.size)), 1e-12)
                     for c in P.curves])[P.curve_index]
    a = P.w / P.scale / np.sqrt(npts)
    r = (a * (M.pred - P.y))[P.rows]
    J = (a[:, None] * M.interior_J())[P.rows]
    Q = orthonormal_span(J)
    e = r - Q @ (Q.T @ r)
    rr = float(r @ r)
    return (rr - float(e @ e)) / rr if rr > 0 else 0.0


def diagnose(testset, params: MaterialParameters, free=None, add=(), auto: bool = False, refit_baseline: bool = True,
             thresholds: dict | None = None, cv_mode: str = "exact", n_steps: int | None = None, progress=print,
             suggest: bool = True, candidates=None, likelihood_ratio: bool = False) -> Diagnosis:
    """Diagnose ``params`` (a fitted model) on ``testset``.

    ``free``: baseline free parameters (default :func:`default_free`); ``add``: effects to add in
    order (waterfall baseline -> +add[0] -> ...); ``auto``: greedy forward selection until nothing
    passes (at most ``auto_max_steps``); ``candidates``: restrict the catalogue to these names;
    ``n_steps``: output increments of the constant-rate simulations (default: the simulator's);
    ``thresholds``: overrides of ``thresholds.json`` (for experiments; the CLI and the benchmark use
    the file unchanged).  ``likelihood_ratio``: also report the likelihood-ratio form of the lack of
    fit (``lof.py``; not deciding, 3-20 s per round; the CLI and the benchmark turn it on).
    """
    t0 = time.perf_counter()
    th = dict(load_thresholds())
    th.update(thresholds or {})
    say = progress or (lambda *a: None)
    reasons = check_data(testset, th)
    if reasons:
        for r_ in reasons:
            say(f"insufficient data: {r_}")
        return Diagnosis(testset, None, th, None, [], [], [], time.perf_counter() - t0, [], reasons)
    P = Problem(testset, n_steps)
    free = list(free) if free else default_free(params, testset)
    try:
        if refit_baseline:
            say(f"baseline fit ({len(free)} free: {', '.join(free)}) ...")
            base = fit_model(P, "baseline", params, free, None, int(th["baseline_max_nfev"]))
        else:
            base = evaluate_model(P, "baseline", params, free)
    except (DiagnosisError, BcpError) as exc:
        reason = f"the baseline model cannot be fitted to these tests: {exc}"
        say(f"insufficient data: {reason}")
        return Diagnosis(testset, P, th, None, [], [], [], time.perf_counter() - t0, [], [reason])
    if refit_baseline and not base.fit_info.get("success", True):
        gain = _gn_gain(P, base)
        if gain > th["baseline_gn_gain_max"]:
            reason = (f"the baseline fit did not converge ({base.fit_info.get('message', '')}; after "
                      f"{base.fit_info.get('nfev')} evaluations one more Gauss-Newton step would still lower its "
                      f"objective by {100 * gain:.0f} %): a score test needs the baseline at its optimum; start from "
                      "better parameters or free fewer of them (--free)")
            say(f"insufficient data: {reason}")
            return Diagnosis(testset, P, th, base, [], [], [], time.perf_counter() - t0, [], [reason])
    say(f"baseline NMAD {base.train_nmad:.2f} %; ranking the catalogue ...")
    try:
        steps = [_round(P, base, th, cv_mode, progress, suggest, candidates, 0, params, likelihood_ratio)]
    except (NoiseEstimateError, np.linalg.LinAlgError) as exc:
        reason = str(exc) if isinstance(exc, NoiseEstimateError) else (
            f"a linear solve failed in the first ranking round (the baseline's held-out refits or a candidate's "
            f"confirmation: {exc}): too few points for the fitted parameters")
        say(f"insufficient data: {reason}")
        return Diagnosis(testset, P, th, base, [], [], [], time.perf_counter() - t0, [], [reason])
    wf = [{"model": "baseline", "train_nmad": base.train_nmad, "cv_nmad": steps[0].cv["cv_nmad"], "n_params": base.n_params}]
    added = []
    cur = base
    notes = []
    if steps[0].cv.get("failed"):
        notes.append("the baseline's held-out refit could not predict " + "; ".join(
            f"{k} ({v})" for k, v in steps[0].cv["failed"].items()) + ": those groups count against no candidate")
    remainder = _remainder_round(P, steps[0], th, cv_mode, progress, suggest, candidates, notes)
    for name in add:
        ent = _get_entry(name)
        if ent.is_active(cur.params):
            notes.append(f"--add {name}: already in the model (not at its null); skipped")
            say(notes[-1])
            continue
        say(f"adding {name} ...")
        sc = next((s for s in steps[-1].scores if s.effect == name), None) if cur is base else None
        if cur is base and name in steps[0].models:
            M = steps[0].models[name]
        else:
            M = fit_model(P, f"{cur.name} + {name}", _start_for(ent, cur.params, sc.psi_hat if sc else {}),
                          cur.free + [n for n in ent.free_names() if n not in cur.free], ent.bounds(),
                          int(th["refit_max_nfev"]))
        cvm = cv_nmad(P, M, mode=cv_mode, max_nfev=int(th["cv_max_nfev"]))
        wf.append({"model": "+" + name, "train_nmad": M.train_nmad, "cv_nmad": cvm["cv_nmad"], "n_params": M.n_params})
        added.append(M)
        cur = M
    if auto:
        st = steps[0]
        if add:
            st = _round(P, cur, th, cv_mode, progress, suggest, candidates, len(steps), None)
            steps.append(st)
        for _ in range(int(th["auto_max_steps"])):
            if st.verdict["verdict"] != "missing_effect":
                break
            eff = st.verdict["top_effect"]
            M = st.models[eff]
            cvm = cv_nmad(P, M, mode=cv_mode, max_nfev=int(th["cv_max_nfev"]))
            wf.append({"model": "+" + eff, "train_nmad": M.train_nmad, "cv_nmad": cvm["cv_nmad"], "n_params": M.n_params})
            added.append(M)
            cur = M
            say(f"auto: added {eff} (CV NMAD {cvm['cv_nmad']:.2f} %); ranking again ...")
            if remainder is not None and M is remainder.model:   # that round is the remainder round
                steps.append(remainder)
                st = remainder
                continue
            try:
                st = _round(P, cur, th, cv_mode, progress, suggest, candidates, len(steps), None)
            except (NoiseEstimateError, np.linalg.LinAlgError) as exc:
                notes.append(f"auto: the ranking round after adding {eff} could not be computed ({exc}); "
                             "forward selection stopped there")
                say(notes[-1])
                break
            steps.append(st)
    elif not add and (steps[0].verdict.get("top_effect") or steps[0].verdict.get("partial_effect")):
        eff = steps[0].verdict.get("top_effect") or steps[0].verdict.get("partial_effect")
        c = steps[0].confirmations[eff]
        wf.append({"model": "+" + eff, "train_nmad": c["train_nmad"], "cv_nmad": c["cv_nmad"], "n_params": c["n_params"]})
        added.append(steps[0].models[eff])
    return Diagnosis(testset, P, th, base, steps, wf, added, time.perf_counter() - t0, notes, remainder=remainder)


def _remainder_round(P, first: Step, th, cv_mode, progress, suggest, candidates, notes) -> Step | None:
    """Is the misfit explained?  When the first round names an effect, the catalogue is ranked again on
    the model with it (a second ``_round``) and the verdict becomes ``verdict.with_remainder``'s:
    an effect that leaves a significant misfit no catalogue effect explains, and more than
    ``remainder_excess_ratio`` of the first round's misfit beyond the noise (``verdict.excess_left``),
    is only a partial explanation (``unexplained``).
    Returns that round (None when nothing was named or it cannot be computed, which ``notes`` says)."""
    v = first.verdict
    if v["verdict"] != "missing_effect":
        return None
    eff = v["top_effect"]
    if progress:
        progress(f"is the misfit explained? ranking the catalogue again on the model with {eff} ...")
    try:
        st = _round(P, first.models[eff], th, cv_mode, progress, suggest, candidates, 1, None)
    except (NoiseEstimateError, np.linalg.LinAlgError) as exc:
        notes.append(f"the round on the model with {eff} could not be computed ({exc}): whether a misfit "
                     "remains after adding it is not known")
        return None
    first.verdict = with_remainder(v, st.verdict, first.lof, st.lof, first.confirmations[eff]["cv_error_ratio"], th)
    return st
