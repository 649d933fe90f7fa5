"""``diagnose``: where the model fails, which effect is missing, add it and watch the error fall."""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from bcpmat.params import MaterialParameters
import sys as _sys

from fits.diagnostics.catalogue import catalogue as _catalogue, get_entry as _get_entry
from fits.diagnostics.confirm import cv_nmad, evaluate_model, fit_model
from fits.diagnostics.problem import Problem
from fits.diagnostics.ranking import lof_test, score_candidates
from fits.diagnostics.verdict import decide, load_thresholds
from fits.simulate import thermal_of

__all__ = ["diagnose", "Diagnosis", "default_free", "Step"]


def default_free(params: MaterialParameters, testset) -> list[str]:
    """Default baseline free parameters: mu_I, tau_hat, m (eqs. 5-6), mu_N, lambda_L_N (eq. 4);
    q (eq. 9) when the set has two or more temperatures or adiabatic tests with beta > 0; f1, f2
    (eq. 7) when yield evolution is in the model; every parameter of hook effects already in it."""
    free = ["mu_I", "tau_hat", "m", "mu_N", "lambda_L_N"]
    temps = {round(c.temperature_K, 1) for c in testset}
    if len(temps) >= 2 or (params.values["beta"] > 0 and any(thermal_of(c) for c in testset)):
        free.append("q")
    if _get_entry("yield_evolution").is_active(params):
        free += ["f1", "f2"]
    for e in params.effects:
        ent = next((x for x in _catalogue() if x.name == e["name"]), None)
        if ent is not None and ent.is_active(params):
            free += [n for n in ent.free_names() if n not in free]
    return free


@dataclass
class Step:
    """One ranking round on a model: scores, lack of fit, confirmations, verdict."""

    model: object
    cv: dict
    scores: list
    lof: dict
    confirmations: dict
    verdict: dict
    models: dict = field(default_factory=dict)   #: refitted candidate models by effect
    suggestions: list = field(default_factory=list)


@dataclass
class Diagnosis:
    testset: object
    problem: Problem
    thresholds: dict
    baseline: object
    steps: list
    waterfall: list
    added_models: list
    elapsed_s: float = 0.0
    notes: list = field(default_factory=list)

    @property
    def verdict(self) -> str:
        return self.steps[0].verdict["verdict"]

    @property
    def top_effect(self):
        return self.steps[0].verdict.get("top_effect")

    def ranking(self, step: int = 0) -> list[dict]:
        st = self.steps[step]
        out = []
        for s in st.scores:
            d = {"effect": s.effect, "p_value": s.p_value, "p_adjusted": s.p_adjusted,
                 "cv_error_ratio": st.confirmations.get(s.effect, {}).get("cv_error_ratio"),
                 "identifiable": s.identifiable, "F": s.F, "rss_ratio": s.rss_ratio,
                 "noncentrality": s.noncentrality, "psi_hat": s.psi_hat, "note": s.note or s.error}
            out.append(d)
        return out

    def to_dict(self) -> dict:
        st0 = self.steps[0]
        d = {
            "format": "bcp-diagnosis/1",
            "testset": getattr(self.testset, "name", ""),
            "verdict": self.verdict,
            "top_effect": self.top_effect,
            "evidence": st0.verdict.get("evidence"),
            "ambiguous_with": st0.verdict.get("ambiguous_with", []),
            "suggested_tests": st0.suggestions,
            "ranking": self.ranking(0),
            "lack_of_fit": st0.lof,
            "baseline": {"free": self.baseline.free, "train_nmad": self.baseline.train_nmad, "cv_nmad": st0.cv["cv_nmad"],
                         "cv_groups": st0.cv["groups"], "warnings": self.baseline.fit_info.get("warnings", [])},
            "waterfall": self.waterfall,
            "auto_steps": [{"model": s.model.name, "verdict": s.verdict["verdict"], "top_effect": s.verdict.get("top_effect"),
                            "ranking": self.ranking(i)} for i, s in enumerate(self.steps)],
            "thresholds": self.thresholds,
            "elapsed_s": self.elapsed_s,
            "notes": self.notes,
        }
        return d

    def save(self, out, figures: bool = True):
        from fits.diagnostics.report import write_outputs

        return write_outputs(self, out, figures=figures)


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


def whitened_rss(P, r) -> float:
    rows = P.w > 0
    rw = P.whiten(r)[rows]
    return float(rw @ rw)


def _confirmation(P, base, cvb, M, cvm, th) -> dict:
    """Refit and held-out figures of a candidate model against the baseline.

    ``cv_error_ratio`` (the decision figure) is the median over the held-out groups of
    (group's held-out NMAD with the effect) / (without): robust to one group whose held-out
    prediction the effect cannot make (an effect seen in a single test is unconstrained when that
    test is left out).  ``cv_nmad_ratio`` is the plain ratio of the weighted-mean CV NMADs."""
    ratios = []
    for label, ids in cvb["groups"].items():
        a = np.mean([cvm["per_curve"][t] for t in ids])
        b = np.mean([cvb["per_curve"][t] for t in ids])
        if np.isfinite(b) and b > 0:
            # a group the candidate cannot predict (its refit fails there) counts against it
            ratios.append(a / b if np.isfinite(a) else math.inf)
    rss_b = whitened_rss(P, base.r)
    rss_m = whitened_rss(P, M.r)
    from scipy import stats
    n = int(np.sum(P.w > 0))
    k = max(M.n_params - base.n_params, 1)
    nu = max(n - M.n_params, 1)
    F = max(rss_b - rss_m, 0.0) / k / max(rss_m / nu, 1e-300) / float(th.get("variance_inflation", 1.0))
    p_refit = float(stats.f.sf(F, k, nu)) if F > 0 else 1.0
    return {"F_refit": F, "p_refit": p_refit,"train_nmad": M.train_nmad, "cv_nmad": cvm["cv_nmad"], "cv_nmad_baseline": cvb["cv_nmad"],
            "cv_error_ratio": float(np.median(ratios)) if ratios else float("nan"),
            "cv_nmad_ratio": cvm["cv_nmad"] / cvb["cv_nmad"] if cvb["cv_nmad"] > 0 else float("nan"),
            "group_ratios": ratios, "rss_ratio_refit": rss_m / rss_b if rss_b > 0 else 1.0,
            "cv_per_curve": cvm["per_curve"], "n_params": M.n_params}


def _round(P, base, th, exclude, cv_mode, progress, refit_nfev, suggest=True, only=None):
    ents = _candidates(base.params, exclude, only)
    scores = score_candidates(P, base, ents, th, progress=progress)
    lof = lof_test(P, base, th)
    cvb = cv_nmad(P, base, mode=cv_mode, max_nfev=int(th.get('cv_max_nfev', 100)))
    conf, models = {}, {}
    k = int(th["top_k_refit"])
    # screen: any catalogue direction significant, or smooth misfit -> refit the top k identifiable
    # candidates by score (the linear screen may rank the right effect second: the refit decides)
    misfit = lof.get("significant") or any(s.identifiable and not s.error and s.p_adjusted < th["alpha"] for s in scores)
    top = [s for s in scores if s.identifiable and not s.error][:k] if misfit else []
    for s in top:
        ent = _get_entry(s.effect)
        if progress:
            progress(f"  refitting with {s.effect} ...")
        try:
            M = fit_model(P, f"{base.name} + {s.effect}", _start_for(ent, base.params, s.psi_hat),
                          base.free + [n for n in ent.free_names() if n not in base.free], ent.bounds(), refit_nfev)
        except Exception as exc:  # noqa: BLE001
            s.note = f"refit failed: {exc}"
            continue
        cvm = cv_nmad(P, M, mode=cv_mode, max_nfev=int(th.get('cv_max_nfev', 100)))
        models[s.effect] = M
        conf[s.effect] = _confirmation(P, base, cvb, M, cvm, th)
        if cvm["failed"]:
            s.note = (s.note + "; " if s.note else "") + "held-out prediction failed on " + "; ".join(
                f"{k}: {v}" for k, v in cvm["failed"].items())
    v = decide(scores, conf, lof, th)
    st = Step(base, cvb, scores, lof, conf, v, models)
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


def diagnose(testset, params: MaterialParameters, free=None, add=(), auto: bool = False, refit_baseline: bool = True,
             thresholds: dict | None = None, cv_mode: str = "exact", n_steps: int = 200, progress=print,
             suggest: bool = True, candidates=None) -> Diagnosis:
    """Diagnose ``params`` (a fitted model) on ``testset``.

    ``free``: baseline free parameters (default :func:`default_free`); ``add``: effects to add in
    order (waterfall baseline -> +add[0] -> ...); ``auto``: greedy forward selection until nothing
    passes (at most ``auto_max_steps``); ``candidates``: restrict the catalogue to these names.
    """
    t0 = time.perf_counter()
    th = dict(load_thresholds())
    th.update(thresholds or {})
    P = Problem(testset, n_steps, th["working_noise_g"], th["working_noise_ell"])
    free = list(free) if free else default_free(params, testset)
    say = progress or (lambda *a: None)
    if refit_baseline:
        say(f"baseline fit ({len(free)} free: {', '.join(free)}) ...")
        base = fit_model(P, "baseline", params, free, None, th["refit_max_nfev"])
    else:
        base = evaluate_model(P, "baseline", params, free)
    say(f"baseline NMAD {base.train_nmad:.2f} %; ranking the catalogue ...")
    steps = [_round(P, base, th, (), cv_mode, progress, th["refit_max_nfev"], suggest, candidates)]
    wf = [{"model": "baseline", "train_nmad": base.train_nmad, "cv_nmad": steps[0].cv["cv_nmad"], "n_params": base.n_params}]
    added = []
    cur = base
    notes = []
    if steps[0].cv.get("failed"):
        notes.append("the baseline's held-out refit could not predict " + "; ".join(
            f"{k} ({v})" for k, v in steps[0].cv["failed"].items()) + ": those groups count against no candidate")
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
                          cur.free + [n for n in ent.free_names() if n not in cur.free], ent.bounds(), th["refit_max_nfev"])
        cvm = cv_nmad(P, M, mode=cv_mode, max_nfev=int(th.get('cv_max_nfev', 100)))
        wf.append({"model": "+" + name, "train_nmad": M.train_nmad, "cv_nmad": cvm["cv_nmad"], "n_params": M.n_params})
        added.append(M)
        cur = M
    if auto:
        done = [m.name for m in added]
        st = steps[0]
        if add:
            st = _round(P, cur, th, (), cv_mode, progress, th["refit_max_nfev"], suggest, candidates)
            steps.append(st)
        for _ in range(int(th["auto_max_steps"])):
            if st.verdict["verdict"] != "missing_effect":
                break
            eff = st.verdict["top_effect"]
            M = st.models[eff]
            cvm = cv_nmad(P, M, mode=cv_mode, max_nfev=int(th.get('cv_max_nfev', 100)))
            wf.append({"model": "+" + eff, "train_nmad": M.train_nmad, "cv_nmad": cvm["cv_nmad"], "n_params": M.n_params})
            added.append(M)
            done.append(eff)
            cur = M
            say(f"auto: added {eff} (CV NMAD {cvm['cv_nmad']:.2f} %); ranking again ...")
            st = _round(P, cur, th, (), cv_mode, progress, th["refit_max_nfev"], suggest, candidates)
            steps.append(st)
    elif not add and steps[0].verdict["verdict"] == "missing_effect":
        eff = steps[0].verdict["top_effect"]
        c = steps[0].confirmations[eff]
        wf.append({"model": "+" + eff, "train_nmad": c["train_nmad"], "cv_nmad": c["cv_nmad"], "n_params": c["n_params"]})
        added.append(steps[0].models[eff])
    return Diagnosis(testset, P, th, base, steps, wf, added, time.perf_counter() - t0, notes)
