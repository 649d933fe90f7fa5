"""Development study: the held-out confirmation by conditions and the trimmed ratio, on trials of the
seventh final run diagnosed again (docs/diagnostics.md, "Held-out groups by condition").

The seventh final run confirmed on leave-one-rate-out groups and the median over them.  The change
(section 9 of docs/diagnostics.md): leave-one-condition-out groups and the trimmed ratio.  It can move
a verdict only where a refit is significant (a confirmation needs one, and rule (H1) reads the
held-out ratio of significant refits only), so the study diagnoses again, with the new code and
otherwise the same method and thresholds, the trials of the seventh final run most at risk: its
nulls and novel effects with a significant refit (where a more permissive confirmation would name
an effect wrongly) and the two Arrhenius flows the rate groups missed (120012, 120146).  The reruns
are ``run.py --plan final7 --only ...`` into ``benchmarks/results/diagnostics_v2/conditions_dev/``;
this script pairs each with its record in ``final7/`` and writes ``summary.json`` there.

    python benchmarks/diagnosis_benchmark/conditions_dev.py
"""
from __future__ import annotations

import json
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
RES = ROOT / "benchmarks" / "results" / "diagnostics_v2"
OUT = RES / "conditions_dev"


def _rows(folder: Path) -> dict:
    return {r["seed"]: r for r in (json.loads(x) for x in (folder / "trials.jsonl").read_text().splitlines() if x.strip())}


def _answer(r: dict) -> str:
    return r["top_effect"] if r["verdict"] == "missing_effect" else r["verdict"]


def study() -> dict:
    """The paired verdicts {seed: before/after} and the counts of right answers before and after."""
    before, after = _rows(RES / "final7"), _rows(OUT)
    pairs = {}
    for seed in sorted(after):
        a, b = after[seed], before[seed]
        assert a["describe"] == b["describe"], f"trial {seed} is not the one the seventh final run drew"
        pairs[seed] = {"kind": a["kind"], "hidden": a["hidden"][0][0] if a["hidden"] else "",
                       "before": _answer(b), "after": _answer(a), "correct_before": b["correct"],
                       "correct_after": a["correct"], "diagnose_s_before": round(b["diagnose_s"], 1),
                       "diagnose_s_after": round(a["diagnose_s"], 1)}
    kinds = sorted({p["kind"] for p in pairs.values()})
    return {"n": len(pairs), "commit": sorted({r["commit"][:7] for r in after.values()}),
            "correct": {k: [sum(p["correct_before"] for p in pairs.values() if p["kind"] == k),
                            sum(p["correct_after"] for p in pairs.values() if p["kind"] == k),
                            sum(1 for p in pairs.values() if p["kind"] == k)] for k in kinds},
            "moved": {s: p for s, p in pairs.items() if p["before"] != p["after"]},
            "trials": pairs}


def main():
    s = study()
    (OUT / "summary.json").write_text(json.dumps(s, indent=1) + "\n")
    print(f"{s['n']} trials at {s['commit']}; right before/after/of: {s['correct']}")
    for seed, p in s["moved"].items():
        print(f"  {seed} {p['kind']} {p['hidden']}: {p['before']} -> {p['after']}")


if __name__ == "__main__":
    main()
