"""The diagnosis benchmark: hidden effects the diagnosis did not write, noise it has not seen.

    python benchmarks/diagnosis_benchmark/run.py --plan final [--workers 2] [--out DIR]
    python benchmarks/diagnosis_benchmark/run.py --plan quick    # ~10-minute subset (never run by CI)
    python benchmarks/diagnosis_benchmark/run.py --plan dev      # the development set (other seeds)
    python benchmarks/diagnosis_benchmark/run.py --summary DIR   # summarise a (partial) run

Each trial (``generator.draw_trial``): a campaign-like design, data from the reference simulator
(``refsim``: scipy, no bcpmat code) with a hidden effect in a form that is not the catalogue's (or
an effect outside the catalogue, or nothing), laboratory-like noise, and a baseline with every base
parameter perturbed as a previous fit would leave it.  ``bcp diagnose`` is then run as a user would
run it: ``fits.diagnostics.diagnose(testset, baseline)`` with its default free parameters, the
simulator's default accuracy and the thresholds of ``thresholds.json`` unchanged (no overrides).

Per trial one JSON line is appended to ``DIR/trials.jsonl`` as it finishes (a rerun resumes).
Correct answers: null -> ``adequate``; alternative form -> its catalogue effect as the top effect;
outside the catalogue -> ``unexplained``; two hidden -> either as the top effect.

Detectable (frozen with the thresholds, ``detectable_k``): the baseline model refitted to the
*noise-free* data (scipy ``least_squares`` on ``bcpmat.drivers`` runs, the diagnosis's own free
parameters, started from the truth; no diagnostics code) leaves on some curve an RMS relative misfit
above ``detectable_k`` times the trial's noise std sqrt(white^2 + corr^2 + scatter^2) (ringing,
confined to the start of Hopkinson records, not counted).
"""
from __future__ import annotations

import one_thread  # noqa: F401 - first, before numpy: one BLAS/numba thread per process

import argparse  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import platform  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from concurrent.futures import ProcessPoolExecutor, as_completed  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(ROOT))

DEFAULT_OUT = ROOT / "benchmarks" / "results" / "diagnostics_v2"


# ------------------------------------------------------------------------------ detectability
def _bcpmat_predict(params, ts):
    """Noise-free model prediction of every used point (bcpmat drivers directly)."""
    import bcpmat
    from bcpmat import drivers

    mat = bcpmat.Material(params)
    out = []
    for c in ts:
        th = c.thermal
        if c.signed:              # a load reversal (mode cyclic): signed, along its path
            df = drivers.strain_history(mat, c.path_time_s(), c.true_strain, drivers.CYCLIC, c.temperature_K, th)
            p = df["true_stress_MPa"].to_numpy()[-c.true_strain.size:] * 1e6
        elif c.time_s is not None:
            df = drivers.strain_history(mat, c.time_s, c.true_strain, c.mode, c.temperature_K, th)
            p = np.interp(c.time_s, df["time_s"], df["true_stress_MPa_mag"]) * 1e6
        else:
            df = drivers.uniaxial_stress(mat, c.strain_rate_1_per_s, float(c.true_strain.max()), c.mode,
                                         temperature=c.temperature_K, thermal=th)
            p = np.interp(c.true_strain, df["true_strain_mag"], df["true_stress_MPa_mag"]) * 1e6
        out.append(p)
    return out


def clean_misfit(trial, clean, free, fitted=None):
    """(largest per-curve RMS relative misfit, the fitted parameters) of the baseline model refitted
    to the noise-free data:
    the better of two fits, one started from the truth's base parameters and one from the parameters
    the diagnosis's baseline fit reached on the noisy data (``fitted``; nonlinear fits have local optima)."""
    from bcpmat.params import MaterialParameters

    starts = [MaterialParameters("clean truth without hidden effects", dict(trial.truth_values))]
    if fitted is not None:
        starts.append(fitted)
    best = None
    for start in starts:
        try:
            val = _clean_fit(start, clean, free)
        except Exception as exc:  # noqa: BLE001 - one start failing leaves the other
            print(f"seed {trial.seed}: detectability fit from {start.name!r} failed: {exc}", flush=True)
            continue
        if best is None or val[0] < best[0]:
            best = val
    return (best[1], best[2]) if best else (float("nan"), None)


#: the oracle's detectability level: the noncentrality at which a 1-df test at alpha = 0.005 that knows
#: the generator's noise has 90 % power, (z_0.9975 + z_0.9)^2 = (2.807 + 1.282)^2; frozen before the
#: second final run (docs/diagnostics.md)
ORACLE_LAMBDA = 16.7


def _used(clean):
    """Per curve, the mask of its used points (positive point weight)."""
    return [(c.point_weight > 0) if c.point_weight is not None else np.ones(c.true_strain.size, bool) for c in clean]


def _log_map(start, free):
    """(x0, unpack) of a fit over ``free`` from ``start``: positive parameters in log."""
    v0 = start.all_values()
    logp = [n for n in free if v0[n] > 0]

    def unpack(x):
        return start.replace(**{n: (math.exp(xi) if n in logp else xi) for n, xi in zip(free, x)})

    return np.array([math.log(v0[n]) if n in logp else v0[n] for n in free]), unpack


def oracle_noncentrality(trial, clean, free, starts) -> float:
    """min over the baseline's free parameters of sum_c m_c^T Sigma_c^-1 m_c: m_c the relative misfit of
    the baseline model (no hidden effect) to the noise-free curve c on its used points, Sigma_c the
    generator's own noise covariance of that curve (``generator.noise_covariance``).  The
    noncentrality of the likelihood-ratio test 'baseline vs truth' for an oracle that knows the noise:
    a specimen-scale-like misfit on one curve is cheap under specimen scatter, a shape shared by
    curves is not.  scipy ``least_squares`` on ``bcpmat.drivers`` runs (no diagnostics code), the
    better of the given starts."""
    import generator as g
    from scipy.linalg import cholesky, solve_triangular
    from scipy.optimize import least_squares

    masks = _used(clean)
    Ls = [cholesky(g.noise_covariance(trial, d, c.true_strain[m]) + 1e-14 * np.eye(int(m.sum())), lower=True)
          for d, c, m in zip(trial.design, clean, masks)]
    best = math.inf
    for start in starts:
        x0, unpack = _log_map(start, free)

        def res(x, unpack=unpack):
            try:
                preds = _bcpmat_predict(unpack(x), clean)
            except Exception:  # noqa: BLE001 - an infeasible step: a large residual
                return np.full(sum(int(m.sum()) for m in masks), 1e3)
            return np.concatenate([solve_triangular(L, ((p - c.true_stress_Pa) / c.true_stress_Pa)[m], lower=True)
                                   for p, c, m, L in zip(preds, clean, masks, Ls)])

        try:
            sol = least_squares(res, x0, method="trf", diff_step=1e-4, max_nfev=30 * len(free), x_scale="jac")
        except Exception as exc:  # noqa: BLE001 - one start failing leaves the other
            print(f"seed {trial.seed}: oracle fit failed: {exc}", flush=True)
            continue
        best = min(best, 2.0 * float(sol.cost))
    return best


def _clean_fit(start, clean, free):
    """(objective, largest per-curve RMS relative misfit, the fitted parameters) of a scipy
    least-squares fit from ``start``."""
    from scipy.optimize import least_squares

    x0, unpack = _log_map(start, free)
    masks = _used(clean)
    scales = [float(np.mean(np.abs(c.true_stress_Pa[m]))) for c, m in zip(clean, masks)]

    def res(x):
        try:
            preds = _bcpmat_predict(unpack(x), clean)
        except Exception:  # noqa: BLE001 - an infeasible step: a large residual
            return np.full(sum(int(m.sum()) for m in masks), 10.0)
        return np.concatenate([((p - c.true_stress_Pa) / s)[m] / math.sqrt(m.sum())
                               for p, c, s, m in zip(preds, clean, scales, masks)])

    sol = least_squares(res, x0, method="trf", diff_step=1e-4, max_nfev=60 * len(free), x_scale="jac")
    preds = _bcpmat_predict(unpack(sol.x), clean)
    rms = [float(np.sqrt(np.mean((((p - c.true_stress_Pa) / s)[m]) ** 2))) for p, c, s, m in zip(preds, clean, scales, masks)]
    return float(sol.cost), max(rms), unpack(sol.x)


# ------------------------------------------------------------------------------ one trial
def run_trial(spec):
    seed, kind, effect, *extra = spec       # plan reversal_dev: (seed, kind, effect, "reversal")
    import generator as g
    from fits.diagnostics import diagnose, load_thresholds
    from fits.diagnostics.problem import Problem

    t0 = time.perf_counter()
    tr = g.draw_trial(seed, kind, effect, reversal="reversal" in extra)
    noisy = g.make_testset(tr, noisy=True)
    clean = g.make_testset(tr, noisy=False)
    t_gen = time.perf_counter() - t0
    th = load_thresholds()
    start = g.baseline_params(tr)
    d = diagnose(noisy, start, progress=None, suggest=False, likelihood_ratio=True)
    t_diag = time.perf_counter() - t0 - t_gen
    st = d.steps[0] if d.steps else None
    top = d.top_effect
    nz = tr.noise
    sigma = math.sqrt(nz["white"] ** 2 + nz["corr"] ** 2 + nz["scatter"] ** 2)
    misfit, lam = 0.0, 0.0
    if tr.kind != "null" and d.baseline is not None:
        try:
            misfit, fitted = clean_misfit(tr, clean, d.baseline.free, d.baseline.params)
            lam = oracle_noncentrality(tr, clean, d.baseline.free, [p for p in (fitted, d.baseline.params) if p is not None])
        except Exception as exc:  # noqa: BLE001
            misfit, lam = float("nan"), float("nan")
            print(f"seed {seed}: detectability fit failed: {exc}", flush=True)
    detectable = bool(tr.kind != "null" and misfit > th["detectable_k"] * sigma)
    detectable_oracle = bool(tr.kind != "null" and lam >= ORACLE_LAMBDA)
    truth_ratio = None
    if top and st is not None and top in st.models:
        Pc = Problem(clean)
        e_base = Pc.set_nmad(d.baseline.pred)
        e_eff = Pc.set_nmad(st.models[top].pred)
        truth_ratio = e_eff / e_base if e_base > 0 else None
    if tr.kind in ("alt", "two"):
        ok = top in tr.expected
    else:
        ok = d.verdict in tr.expected
    reps = sorted({c.replicate_group for c in noisy if c.replicate_group})
    return {
        "seed": seed, "kind": tr.kind, "hidden": tr.hidden, "expected": tr.expected, "describe": tr.describe(),
        "variant": tr.variant, "noise_type": tr.noise_type, "noise": nz,
        "design": {"n_curves": len(noisy), "temperatures": sorted({c.temperature_K for c in noisy}),
                   "rates": sorted({c.strain_rate_1_per_s for c in noisy}),
                   "tension": any(c.mode == "tension" for c in noisy), "replicate_groups": len(reps),
                   "hopkinson": sum(c.strain_rate_1_per_s >= 1e2 for c in noisy)},
        "verdict": d.verdict, "top_effect": top, "correct": bool(ok), "detectable": detectable,
        "detectable_oracle": detectable_oracle, "oracle_noncentrality": lam,
        "clean_misfit": misfit, "noise_std": sigma, "clean_misfit_over_noise": misfit / sigma if sigma > 0 else None,
        "cv_error_ratio": st.confirmations.get(top, {}).get("cv_error_ratio") if top and st else None,
        "cv_whitened_ratio": st.confirmations.get(top, {}).get("cv_whitened_ratio") if top and st else None,
        "truth_error_ratio": truth_ratio,
        "partial_cv_error_ratio": (st.confirmations.get(d.partial_effect, {}).get("cv_error_ratio")
                                   if d.partial_effect and st else None),
        "evidence": d.to_dict().get("evidence"),
        "partial_effect": d.partial_effect,
        "remainder": ({k: st.verdict["remainder"].get(k) for k in ("verdict", "top_effect", "provisional")}
                      | {"lof_p": d.remainder.lof.get("p_value"), "lof_T": d.remainder.lof.get("T"),
                         "lof_df": d.remainder.lof.get("df"), "excess_left": st.verdict["remainder"].get("excess_left")}
                      if st and d.remainder is not None else None),
        "noise_found": st.noise if st else None, "findings": st.findings if st else [],
        "insufficient": d.insufficient,
        "ranking": [{"effect": s.effect, "p_value": s.p_value, "p_bootstrap": s.p_bootstrap, "p_chi2": s.p_chi2,
                     "p_adjusted": s.p_adjusted, "identifiable": s.identifiable,
                     "noncentrality": s.noncentrality,
                     "p_refit": st.confirmations.get(s.effect, {}).get("p_refit"),
                     "cv_error_ratio": st.confirmations.get(s.effect, {}).get("cv_error_ratio"),
                     "cv_whitened_ratio": st.confirmations.get(s.effect, {}).get("cv_whitened_ratio")}
                    for s in st.scores] if st else [],
        "lof": {k: st.lof.get(k) for k in ("T", "df", "p_value", "p_bootstrap", "p_chi2", "parts", "likelihood_ratio")}
                if st else None,
        "baseline_free": d.baseline.free if d.baseline is not None else None,
        "baseline_nmad": d.baseline.train_nmad if d.baseline is not None else None,
        "elapsed_s": time.perf_counter() - t0, "generate_s": t_gen, "diagnose_s": t_diag,
    }


# ------------------------------------------------------------------------------ summary
def clopper_pearson(k: int, n: int, level: float = 0.95):
    from scipy import stats

    if n == 0:
        return (None, None)
    a = (1 - level) / 2
    lo = 0.0 if k == 0 else float(stats.beta.ppf(a, k, n - k + 1))
    hi = 1.0 if k == n else float(stats.beta.ppf(1 - a, k + 1, n - k))
    return lo, hi


def _rate(rows, pred):
    k = sum(1 for r in rows if pred(r))
    n = len(rows)
    lo, hi = clopper_pearson(k, n)
    return {"k": k, "n": n, "rate": k / n if n else None, "ci95": [lo, hi]}


def summarise(rows):
    out = {"n_trials": len(rows)}
    nulls = [r for r in rows if r["kind"] == "null"]
    out["null_false_missing_effect"] = _rate(nulls, lambda r: r["verdict"] == "missing_effect")
    out["null_false_unexplained"] = _rate(nulls, lambda r: r["verdict"] == "unexplained")
    out["null_false_either"] = _rate(nulls, lambda r: r["verdict"] in ("missing_effect", "unexplained"))
    out["null_insufficient_data"] = _rate(nulls, lambda r: r["verdict"] == "insufficient_data")
    alts = [r for r in rows if r["kind"] == "alt"]
    det = [r for r in alts if r["detectable"]]
    out["detectable_top1"] = _rate(det, lambda r: r["correct"])
    out["all_alt_top1"] = _rate(alts, lambda r: r["correct"])
    out["detectable_wrong_name"] = _rate(det, lambda r: r["verdict"] == "missing_effect" and not r["correct"])
    nov = [r for r in rows if r["kind"] == "novel"]
    out["novel_unexplained"] = _rate(nov, lambda r: r["verdict"] == "unexplained")
    out["novel_wrong_name"] = _rate(nov, lambda r: r["verdict"] == "missing_effect")
    novd = [r for r in nov if r["detectable"]]   # secondary figures: the goal above counts every novel trial
    out["novel_detectable_unexplained"] = _rate(novd, lambda r: r["verdict"] == "unexplained")
    out["novel_detectable_wrong_name"] = _rate(novd, lambda r: r["verdict"] == "missing_effect")
    out["novel_by_effect"] = {e: {v: sum(1 for r in nov if r["hidden"][0][0] == e and r["verdict"] == v)
                                  for v in ("adequate", "unexplained", "missing_effect", "insufficient_data")}
                              for e in sorted({r["hidden"][0][0] for r in nov})}
    # the oracle's detectability (ORACLE_LAMBDA; trials of the second final run on): secondary figures
    orc = [r for r in rows if "detectable_oracle" in r]
    if orc:
        out["oracle_detectable_top1"] = _rate([r for r in orc if r["kind"] == "alt" and r["detectable_oracle"]],
                                              lambda r: r["correct"])
        out["oracle_detectable_novel_unexplained"] = _rate(
            [r for r in orc if r["kind"] == "novel" and r["detectable_oracle"]], lambda r: r["verdict"] == "unexplained")
    two = [r for r in rows if r["kind"] == "two"]
    out["two_top_in_hidden"] = _rate(two, lambda r: r["correct"])
    # the remainder round (since final4): unexplained with a catalogue effect as a partial explanation
    out["unexplained_with_partial_effect"] = {k: sum(1 for r in rows if r["kind"] == k and r.get("partial_effect"))
                                              for k in ("null", "alt", "novel", "two")}
    conf = [r["cv_error_ratio"] for r in rows if r["verdict"] == "missing_effect" and r["cv_error_ratio"] is not None]
    out["median_cv_error_ratio_confirmed"] = float(np.median(conf)) if conf else None
    out["n_confirmed"] = len(conf)
    confc = [r["cv_error_ratio"] for r in rows if r["verdict"] == "missing_effect" and r["correct"]
             and r["cv_error_ratio"] is not None]
    out["median_cv_error_ratio_confirmed_correct"] = float(np.median(confc)) if confc else None
    tr = [r["truth_error_ratio"] for r in rows if r["truth_error_ratio"] is not None]
    out["median_truth_error_ratio"] = float(np.median(tr)) if tr else None
    per = {}
    for nt in sorted({r["noise_type"] for r in rows}):
        rr = [r for r in rows if r["noise_type"] == nt]
        per[nt] = {"null_false_either": _rate([r for r in rr if r["kind"] == "null"],
                                              lambda r: r["verdict"] in ("missing_effect", "unexplained")),
                   "detectable_top1": _rate([r for r in rr if r["kind"] == "alt" and r["detectable"]], lambda r: r["correct"]),
                   "novel_unexplained": _rate([r for r in rr if r["kind"] == "novel"], lambda r: r["verdict"] == "unexplained")}
    out["per_noise_type"] = per
    for label, pred in (("with_replicates", lambda r: r["design"]["replicate_groups"] > 0),
                        ("without_replicates", lambda r: r["design"]["replicate_groups"] == 0)):
        rr = [r for r in rows if pred(r)]
        out.setdefault("per_design", {})[label] = {
            "null_false_either": _rate([r for r in rr if r["kind"] == "null"], lambda r: r["verdict"] in ("missing_effect", "unexplained")),
            "detectable_top1": _rate([r for r in rr if r["kind"] == "alt" and r["detectable"]], lambda r: r["correct"])}
    cm = {}
    for r in rows:
        if r["kind"] == "alt":
            label = r["hidden"][0][0] + ("" if r["detectable"] else " (not detectable)")
        elif r["kind"] == "two":
            label = "two: " + "+".join(h[0] for h in r["hidden"])
        elif r["kind"] == "novel":
            label = "novel: " + r["hidden"][0][0] + ("" if r["detectable"] else " (not detectable)")
        else:
            label = "null"
        col = r["top_effect"] or r["verdict"]
        cm.setdefault(label, {}).setdefault(col, 0)
        cm[label][col] += 1
    out["confusion"] = cm
    out["trial_time_s"] = {"total": float(sum(r["elapsed_s"] for r in rows)),
                           "median": float(np.median([r["elapsed_s"] for r in rows])) if rows else None,
                           "median_diagnose": float(np.median([r["diagnose_s"] for r in rows])) if rows else None}
    return out


def _fmt_rate(x):
    if x["n"] == 0:
        return "- (0 trials)"
    return f"{100 * x['rate']:.1f} % ({x['k']}/{x['n']}; 95 % CI {100 * x['ci95'][0]:.1f}-{100 * x['ci95'][1]:.1f} %)"


def print_summary(s):
    print(f"\ntrials: {s['n_trials']}")
    print("nulls: false missing_effect " + _fmt_rate(s["null_false_missing_effect"]))
    print("       false unexplained    " + _fmt_rate(s["null_false_unexplained"]))
    print("       either (goal <= 5 %, upper bound <= 10 %): " + _fmt_rate(s["null_false_either"]))
    print("       insufficient_data " + _fmt_rate(s["null_insufficient_data"]))
    print("detectable alternative forms named top-1 (goal >= 85 %): " + _fmt_rate(s["detectable_top1"]))
    print("   all alternative forms top-1: " + _fmt_rate(s["all_alt_top1"]) + "; detectable but wrong name: "
          + _fmt_rate(s["detectable_wrong_name"]))
    print("novel effects unexplained (goal >= 70 %): " + _fmt_rate(s["novel_unexplained"]))
    print("novel effects given a catalogue name (goal <= 20 %): " + _fmt_rate(s["novel_wrong_name"]))
    if "oracle_detectable_top1" in s:
        print("   detectable to a noise-knowing oracle (noncentrality >= %g): alternative forms top-1 %s; "
              "novel effects unexplained %s" % (ORACLE_LAMBDA, _fmt_rate(s["oracle_detectable_top1"]),
                                                _fmt_rate(s["oracle_detectable_novel_unexplained"])))
    print("   detectable novel effects only: unexplained " + _fmt_rate(s["novel_detectable_unexplained"])
          + "; given a catalogue name " + _fmt_rate(s["novel_detectable_wrong_name"]))
    print(f"   by effect: {s['novel_by_effect']}")
    print("two hidden, top effect one of them: " + _fmt_rate(s["two_top_in_hidden"]))
    if "unexplained_with_partial_effect" in s:
        print(f"unexplained with a catalogue effect as a partial explanation, by kind: {s['unexplained_with_partial_effect']}")
    m = s["median_cv_error_ratio_confirmed"]
    print(f"median held-out error ratio of confirmed effects (goal <= 0.6): {'-' if m is None else f'{m:.3f}'} "
          f"({s['n_confirmed']} trials); correct ones {s['median_cv_error_ratio_confirmed_correct']}; "
          f"vs noise-free truth {s['median_truth_error_ratio']}")
    print("per noise type:")
    for nt, d in s["per_noise_type"].items():
        print(f"  {nt:11s} null false: {_fmt_rate(d['null_false_either'])}; detectable top-1: "
              f"{_fmt_rate(d['detectable_top1'])}; novel unexplained: {_fmt_rate(d['novel_unexplained'])}")
    for k, d in s["per_design"].items():
        print(f"  {k:18s} null false: {_fmt_rate(d['null_false_either'])}; detectable top-1: {_fmt_rate(d['detectable_top1'])}")
    print("confusion matrix (rows: hidden; columns: outcome):")
    cols = sorted({c for row in s["confusion"].values() for c in row})
    w = max(len(k) for k in s["confusion"]) + 2
    short = {c: c.replace("_", " ")[:12] for c in cols}
    print(" " * w + " ".join(f"{short[c]:>12s}" for c in cols))
    for k in sorted(s["confusion"]):
        print(f"{k:<{w}s}" + " ".join(f"{s['confusion'][k].get(c, 0):>12d}" for c in cols))
    t = s["trial_time_s"]
    print(f"trial time: total {t['total']:.0f} s, median {t['median']:.0f} s (diagnosis {t['median_diagnose']:.0f} s)")


def load_rows(out: Path):
    done = {}
    log = out / "trials.jsonl"
    if log.is_file():
        for line in log.read_text().splitlines():
            if line.strip():
                r = json.loads(line)
                done[r["seed"]] = r
    return done


def main(argv=None):
    import generator as g

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--plan", choices=g.PLANS, default="final")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default=None)
    ap.add_argument("--summary", default=None, metavar="DIR", help="only summarise DIR/trials.jsonl")
    ap.add_argument("--only", nargs="*", type=int, default=None, help="only these seeds")
    a = ap.parse_args(argv)
    if a.summary:
        rows = list(load_rows(Path(a.summary)).values())
        s = summarise(rows)
        print_summary(s)
        return s
    out = Path(a.out) if a.out else DEFAULT_OUT / ("" if a.plan == "final" else a.plan)
    out.mkdir(parents=True, exist_ok=True)
    done = load_rows(out)
    plan = [p for p in g.trial_plan(a.plan) if a.only is None or p[0] in a.only]
    todo = [p for p in plan if p[0] not in done]
    commit = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True, cwd=ROOT).stdout.strip()
    print(f"{len(plan)} trials ({a.plan}), {len(done)} done, {len(todo)} to run on {a.workers} workers; commit {commit}",
          flush=True)
    t0 = time.perf_counter()
    log = out / "trials.jsonl"
    with ProcessPoolExecutor(max_workers=a.workers) as ex:
        futs = {ex.submit(run_trial, p): p for p in todo}
        for k, fut in enumerate(as_completed(futs), 1):
            p = futs[fut]
            try:
                r = fut.result()
            except Exception as exc:  # noqa: BLE001 - a crashed trial is reported, the run goes on
                print(f"[{k}/{len(todo)}] seed {p[0]} ({p[1]} {p[2]}) FAILED: {type(exc).__name__}: {exc}", flush=True)
                continue
            r["commit"] = commit
            done[r["seed"]] = r
            with log.open("a") as fh:
                fh.write(json.dumps(r, default=float) + "\n")
            print(f"[{k}/{len(todo)}] {r['describe']} -> {r['verdict']} {r['top_effect'] or ''} "
                  f"({'ok' if r['correct'] else 'WRONG'}, detectable {r['detectable']}, misfit/noise "
                  f"{r['clean_misfit_over_noise'] or 0:.1f}, {r['elapsed_s']:.0f} s; elapsed {time.perf_counter() - t0:.0f} s)",
                  flush=True)
    rows = [done[p[0]] for p in plan if p[0] in done]
    s = summarise(rows)
    s.update({"plan": a.plan, "commit": commit, "wall_time_s": time.perf_counter() - t0,
              "machine": platform.processor() or platform.machine(), "date": time.strftime("%Y-%m-%d %H:%M"),
              "workers": a.workers})
    (out / "summary.json").write_text(json.dumps(s, indent=2, default=float) + "\n")
    print_summary(s)
    print(f"wall time of this run {s['wall_time_s']:.0f} s; results in {out}")
    return s


if __name__ == "__main__":
    main()
