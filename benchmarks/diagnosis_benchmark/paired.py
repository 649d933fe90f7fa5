"""Paired development studies: trials of a final run diagnosed again with changed code, each paired
with its record in the final run (same seed, same drawn trial), for ``conditions_dev.py`` and
``provisional_dev.py``."""
from __future__ import annotations

import json
from pathlib import Path

from fits.diagnostics import verdict
from fits.diagnostics.ranking import CandidateScore

ROOT = Path(__file__).resolve().parents[2]
RES = ROOT / "benchmarks" / "results" / "diagnostics_v2"


def rows(folder: Path) -> dict:
    """{seed: trial record} of ``folder/trials.jsonl``."""
    return {r["seed"]: r for r in (json.loads(x) for x in (folder / "trials.jsonl").read_text().splitlines() if x.strip())}


def answer(r: dict) -> str:
    """A trial's answer: the named effect, else the verdict."""
    return r["top_effect"] if r["verdict"] == "missing_effect" else r["verdict"]


def study(before_dir: Path, after_dir: Path, run_name: str) -> dict:
    """The paired verdicts {seed: before/after} and the counts of right answers before and after, by
    kind ([right before, right after, trials])."""
    before, after = rows(before_dir), rows(after_dir)
    pairs = {}
    for seed in sorted(after):
        a, b = after[seed], before[seed]
        assert a["describe"] == b["describe"], f"trial {seed} is not the one the {run_name} drew"
        pairs[seed] = {"kind": a["kind"], "hidden": a["hidden"][0][0] if a["hidden"] else "",
                       "before": answer(b), "after": answer(a), "correct_before": b["correct"],
                       "correct_after": a["correct"], "diagnose_s_before": round(b["diagnose_s"], 1),
                       "diagnose_s_after": round(a["diagnose_s"], 1)}
    kinds = sorted({p["kind"] for p in pairs.values()})
    return {"n": len(pairs), "commit": sorted({r["commit"][:7] for r in after.values()}),
            "correct": {k: [sum(p["correct_before"] for p in pairs.values() if p["kind"] == k),
                            sum(p["correct_after"] for p in pairs.values() if p["kind"] == k),
                            sum(1 for p in pairs.values() if p["kind"] == k)] for k in kinds},
            "moved": {s: p for s, p in pairs.items() if p["before"] != p["after"]},
            "trials": pairs}


def write(s: dict, out: Path) -> None:
    """Write ``out/summary.json`` and print the counts and the moved trials."""
    (out / "summary.json").write_text(json.dumps(s, indent=1) + "\n")
    print(f"{s['n']} trials at {s['commit']}; right before/after/of: {s['correct']}")
    for seed, p in s["moved"].items():
        print(f"  {seed} {p['kind']} {p['hidden']}: {p['before']} -> {p['after']}")


def decide_from_record(rec: dict, th: dict, cv_if_missing: float | None = None) -> dict:
    """``fits.diagnostics.verdict.decide`` on what a trial record holds: per candidate its Holm-adjusted
    score p, identifiability, refit p and held-out ratio, and the lack-of-fit p (the record studies
    ``heldout_dev.py`` and ``alpha_dev.py``).  Every refit is taken as valid (the record does not say;
    an invalid refit overrules nothing).  The directions and the refitted RSS, which only choose which
    of several confirmed effects is the top one and are not on file, are given as missing; the
    refit p-values are returned beside the decision (``p_refit``).  A held-out ratio that was not
    computed is ``cv_if_missing``."""
    nan = float("nan")
    scores, confirmations = [], {}
    for r in rec.get("ranking") or []:
        if r.get("p_adjusted") is None:
            continue
        scores.append(CandidateScore(effect=r["effect"], k=1, p_value=r["p_value"], p_adjusted=r["p_adjusted"],
                                     identifiable=bool(r.get("identifiable"))))
        if r.get("p_refit") is None:
            continue
        cv = r.get("cv_error_ratio")
        confirmations[r["effect"]] = {"p_refit": r["p_refit"], "cv_error_ratio": cv_if_missing if cv is None else cv,
                                      "refit_valid": True, "rss_ratio_refit": nan, "cv_median_ratio": nan,
                                      "cv_nmad_ratio": nan, "cv_nmad": nan, "cv_nmad_baseline": nan}
    p_lof = (rec.get("lof") or {}).get("p_value", 1.0)
    out = verdict.decide(scores, confirmations, {"p_value": p_lof, "significant": p_lof < th["lof_alpha"]}, th)
    out["p_refit"] = {e: c["p_refit"] for e, c in confirmations.items()}
    return out
