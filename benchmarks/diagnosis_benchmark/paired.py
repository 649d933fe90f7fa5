"""Paired development studies: trials of a final run diagnosed again with changed code, each paired
with its record in the final run (same seed, same drawn trial), for ``conditions_dev.py`` and
``provisional_dev.py``."""
from __future__ import annotations

import json
from pathlib import Path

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
