"""Write ``diagnosis.json``, ``report.md`` and the figures of a :class:`~fits.diagnostics.core.Diagnosis`."""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from bcpmat.jsonable import to_jsonable
from fits.diagnostics.verdict import p_eq, p_text

__all__ = ["write_outputs", "markdown"]


def _f(x, fmt=".3g"):
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "-"
    return format(x, fmt)


def markdown(d: dict, figures: list[str]) -> str:
    L = [f"# Model-gap diagnosis: {d['testset']}", "",
         f"**Verdict: `{d['verdict']}`**" + (f" - missing effect **{d['top_effect']}**" if d["top_effect"] else "")
         + (f" - **{d['partial_effect']}** explains only part of the misfit" if d.get("partial_effect") else ""), "",
         d.get("evidence") or "", ""]
    rm = d.get("remainder")
    if rm:
        L += [f"On the model with {rm['model'].lstrip('+')} added, the catalogue ranked again reads `{rm['verdict']}`"
              + (f" (next: **{rm['top_effect']}**)" if rm.get("top_effect") else "")
              + f": {rm.get('evidence', '')}"
              + (f" ({100 * rm['excess_left']:.0f} % of the first round's misfit beyond the noise remains: "
                 "the lack-of-fit statistic's excess over its degrees of freedom, docs/diagnostics.md (V1))"
                 if rm.get("excess_left") is not None else ""), ""]
    if d.get("insufficient_data"):
        L += ["## Why these data cannot be judged", ""] + [f"- {r}" for r in d["insufficient_data"]] + [""]
        if d.get("notes"):
            L += ["## Notes", ""] + [f"- {n}" for n in d["notes"]]
        return "\n".join(L) + "\n"
    if d.get("findings"):
        L += ["## Findings", ""] + [f"- {f}" for f in d["findings"]] + [""]
    if d.get("ambiguous_with"):
        for a in d["ambiguous_with"]:
            L.append(f"- cannot be told apart from **{a['effect']}** with these tests (|cos| of the projected "
                     f"signatures {_f(a['cos'], '.2f')}, CV ratio {_f(a.get('cv_error_ratio'), '.2f')}).")
        L.append("")
    for s in d.get("suggested_tests", []):
        if "separate" in s:
            L.append(f"Extra test that would separate {' and '.join(s['separate'])}: "
                     + "; ".join(f"{t['test']} (models differ by {_f(t['difference_percent'], '.2f')} %)" for t in s["tests"]))
        elif "identify" in s:
            L.append(f"To identify {s['identify']}: " + "; ".join(
                f"{t['test']} (a typical magnitude differs there by {_f(t['difference_percent'], '.2f')} % from what "
                f"the baseline parameters can imitate)" for t in s["tests"]))
        L.append("")
    nz = d.get("noise") or {}
    if nz:
        L += ["## Noise found in the data", "",
              f"{nz.get('text', '')} (REML estimate of the noise model; relative to each curve's mean stress).", "",
              "| component | value |", "|---|---|",
              f"| specimen-to-specimen scatter (per-curve scale) | {_f(nz.get('scatter_percent'), '.2f')} % |",
              f"| correlated along the curve | {_f(nz.get('correlated_percent'), '.2f')} % over "
              f"{_f(nz.get('correlation_length_strain'), '.3g')} strain |"]
        if nz.get("converged") is False:
            L[-4:-4] = [f"**The noise fit did not converge**: the REML iteration stopped at its limit "
                        f"({nz.get('iterations')} iterations) without meeting its tolerance; the components below "
                        "are its last iterate.", ""]
        for k, c in (nz.get("classes") or {}).items():
            L.append(f"| {k}: white | {_f(c['white_percent'], '.2f')} % |")
            L.append(f"| {k}: start transient (first {_f(nz.get('transient_strain'), '.2g')} strain) | "
                     f"{_f(c['start_transient_percent'], '.2f')} % |")
        L.append("")
    b = d["baseline"]
    lof = d["lack_of_fit"]
    L += ["## Baseline", "", f"free parameters: {', '.join(b['free'])}; training NMAD {_f(b['train_nmad'], '.2f')} %, "
          f"cross-validated NMAD {_f(b['cv_nmad'], '.2f')} % (groups: {', '.join(b['cv_groups'])}).", "",
          "Lack-of-fit test (structure consistent across conditions"
          + (", and pure error from replicates" if lof.get("pure_error") else "") +
          f", beyond the noise found): T = {_f(lof.get('T'))} on {lof.get('df')} degrees of freedom, "
          f"p {p_eq(lof.get('p_value'))} (bootstrap-calibrated; empirical bootstrap {p_text(lof.get('p_bootstrap'))}, "
          f"uncalibrated chi2 {_f(lof.get('p_chi2'))}).", ""]
    if b.get("gls"):
        L += ["The tests are at the baseline's optimum under the noise found (generalised least squares, start: "
              f"{b['gls']['start']}): " + ", ".join(f"{n} = {_f(v, '.4g')}" for n, v in b["gls"]["values"].items()) + ".", ""]
    for key, label in (("lof_shared", "shared across conditions"), ("lof_pure", "at replicated conditions (pure error)")):
        part = (lof.get("parts") or {}).get(key)
        if part:
            L.append(f"- {label}: T = {_f(part['T'])} ({part['df']} df), p {p_eq(part['p_value'])}")
    lr = lof.get("likelihood_ratio")
    if lr:
        L += ["", "For comparison, not deciding (a candidate replacement under evaluation, docs/diagnostics.md "
              f"section 5): the likelihood-ratio form, the noise re-estimated under each mean model: LR = {_f(lr['T'])} "
              f"on {lr['df']} degrees of freedom, p {p_eq(lr['p_value'])} (bootstrap from the noise under the baseline "
              f"alone: {lr['null_noise']})."]
    L.append("")
    if b.get("warnings"):
        L += ["Fit warnings:", ""] + [f"- {w}" for w in b["warnings"]] + [""]
    L += ["## Ranking (score test from the baseline fit, then refit + cross-validation)", "",
          "| effect | p-value | Holm p | refit p | CV error ratio | identifiable | predicted RSS ratio | note |",
          "|---|---|---|---|---|---|---|---|"]
    for r in d["ranking"]:
        L.append(f"| {r['effect']} | {p_text(r['p_value'])} | {p_text(r['p_adjusted'])} | {p_text(r.get('p_refit'))} | "
                 f"{_f(r['cv_error_ratio'], '.3f')} | {'yes' if r['identifiable'] else 'no'} | {_f(r['rss_ratio'], '.3f')} | "
                 f"{r.get('note') or ''} |")
    L += ["", "## Error waterfall", "", "| model | train NMAD [%] | CV NMAD [%] | parameters |", "|---|---|---|---|"]
    for w in d["waterfall"]:
        L.append(f"| {w['model']} | {_f(w['train_nmad'], '.3f')} | {_f(w['cv_nmad'], '.3f')} | {w['n_params']} |")
    if len(d.get("auto_steps", [])) > 1:
        L += ["", "## Forward selection", ""]
        for i, s in enumerate(d["auto_steps"]):
            L.append(f"{i + 1}. on `{s['model']}`: {s['verdict']}" + (f" -> add {s['top_effect']}" if s["top_effect"] else ""))
    if d.get("where"):
        w = d["where"]
        L += ["", "## Where the residual lives", "", "largest curve RMS residuals: " + ", ".join(
            f"{k} {_f(v, '.2f')} %" for k, v in w.get("curves_rms_percent", {}).items())]
        share = sorted((lof.get("curve_share") or {}).items(), key=lambda kv: -kv[1])[:3]
        if share:
            L.append("share of the lack-of-fit structure: " + ", ".join(f"{k} {100 * v:.0f} %" for k, v in share))
        for c in w.get("cells", []):
            L.append(f"- eps_p {c['eps_p']}, log10 rate {c['log10_rate']:.0f}: mean residual {c['mean_residual_percent']:+.2f} % ({c['n']} points)")
    if d.get("notes"):
        L += ["", "## Notes", ""] + [f"- {n}" for n in d["notes"]]
    L += ["", "## Figures", ""] + [f"![{f}]({f})" for f in figures]
    L += ["", "Method and thresholds: docs/diagnostics.md; thresholds used are in diagnosis.json."]
    return "\n".join(L) + "\n"


def plot_waterfall(wf, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(1.6 * len(wf) + 2, 3.5))
    x = np.arange(len(wf))
    ax.bar(x - 0.2, [w["train_nmad"] for w in wf], 0.4, label="train NMAD")
    ax.bar(x + 0.2, [w["cv_nmad"] for w in wf], 0.4, label="cross-validated NMAD")
    ax.set_xticks(x, [f"{w['model']}\n({w['n_params']} par.)" for w in wf], fontsize=8)
    ax.set_ylabel("NMAD [%]")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def plot_ranking(ranking, path, alpha):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 0.35 * len(ranking) + 1.2))
    names = [r["effect"] for r in ranking][::-1]
    v = [-math.log10(max(r["p_adjusted"], 1e-300)) if r["identifiable"] else 0.0 for r in ranking][::-1]
    ax.barh(names, v, color=["C0" if r["identifiable"] else "0.7" for r in ranking][::-1])
    ax.axvline(-math.log10(alpha), color="r", lw=0.8, ls="--")   # the frozen family-wise level
    ax.set_xlabel(f"-log10 Holm-adjusted p (dashed: alpha = {alpha:g}; grey: not identifiable)")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def write_outputs(diag, out, figures: bool = True) -> Path:
    from fits.diagnostics import atlas

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    d = diag.to_dict()
    figs = []
    if diag.insufficient or diag.baseline is None or not diag.steps:
        d = to_jsonable(d)
        (out / "diagnosis.json").write_text(json.dumps(d, indent=2) + "\n")
        (out / "report.md").write_text(markdown(d, []))
        return out
    try:
        df = atlas.feature_table(diag.problem, diag.baseline)
        d["where"] = atlas.worst_regions(df)
        df.to_csv(out / "residuals.csv", index=False)
        if figures:
            atlas.plot_curves(diag.problem, [diag.baseline] + diag.added_models, out / "atlas_curves.png",
                              title=f"baseline (solid) and refits (dashed): {diag.testset.name}")
            atlas.plot_features(df, out / "atlas_features.png", "baseline residuals vs state variables")
            atlas.plot_heatmap(df, out / "atlas_heatmap.png")
            plot_waterfall(d["waterfall"], out / "waterfall.png")
            plot_ranking(d["ranking"], out / "ranking.png", float(diag.thresholds["alpha"]))
            figs = ["atlas_curves.png", "atlas_features.png", "atlas_heatmap.png", "ranking.png", "waterfall.png"]
    except Exception as exc:  # noqa: BLE001 - the JSON is written regardless
        d.setdefault("notes", []).append(f"figures failed: {exc}")
    d = to_jsonable(d)
    (out / "diagnosis.json").write_text(json.dumps(d, indent=2) + "\n")
    (out / "report.md").write_text(markdown(d, figs))
    return out
