"""Development study (records only, no diagnosis is rerun): should a refit that the held-out error
does not support make a trial `unexplained`?

Section 10 of docs/diagnostics.md reads `unexplained` when the lack of fit is significant, a score is
significant and no valid refit contradicts it, or a refit's likelihood-ratio p is below alpha / (number
refitted) although its held-out error does not confirm it.  Every false null of every final run came
from a refit; the fifth final run's four false `unexplained` nulls had refits significant at
held-out ratios of 1.02-1.32, i.e. the effect did not lower the held-out error at all.

The alternative rule (H1): a refit whose held-out error ratio is >= ``H1_RATIO`` (= 1: no held-out
gain) is no evidence of misfit: it neither counts as a significant refit nor leaves its significant
score open (it overrules the score, as a non-significant refit does).  Nothing else changes; in
particular the lack-of-fit test still reads `unexplained` on its own.

The first round's verdict is rebuilt from each committed trial record (its ranking: Holm-adjusted
score p, identifiability, refit p and held-out ratio; its lack-of-fit p), under the rule as it is
(checked against the recorded verdict) and under (H1), on the final runs 3-5 (the rule has been
the same in its first round since the third).  Trials whose first round names an effect are
unchanged by (H1) and not rebuilt further.

    python benchmarks/diagnosis_benchmark/heldout_dev.py   # -> benchmarks/results/diagnostics_v2/heldout_dev/summary.json
"""
from __future__ import annotations

import json
import math
from collections import Counter
from pathlib import Path

from paired import decide_from_record

from fits.diagnostics import verdict

ROOT = Path(__file__).resolve().parents[2]
RUNS = ("final3", "final4", "final5")
OUT = ROOT / "benchmarks" / "results" / "diagnostics_v2" / "heldout_dev"
H1_RATIO = 1.0            # the value frozen as refit_evidence_cv_ratio (thresholds.json)
NOT_COMPUTED_BEFORE_H1 = 1e300


def first_round(rec: dict, th: dict, h1: bool) -> str:
    """The first round's verdict from a trial record, by ``fits.diagnostics.verdict.decide`` itself
    (through ``paired.decide_from_record``, which says what of the record it reads and what it takes
    as given).  Under the rule before (H1), ``decide`` is called with
    ``refit_evidence_cv_ratio`` = inf and a held-out ratio that was not computed counted as evidence
    then; it is passed as a huge finite ratio (evidence, never a confirmation)."""
    if not h1:
        th = {**th, "refit_evidence_cv_ratio": math.inf}
    return decide_from_record(rec, th, None if h1 else NOT_COMPUTED_BEFORE_H1)["verdict"]


def study() -> dict:
    """The rebuilt first rounds of ``RUNS`` under the rule and under (H1): per run, the check against
    the records and the trials (H1) moves."""
    th = verdict.load_thresholds()
    assert th["refit_evidence_cv_ratio"] == H1_RATIO, "the study's (H1) is the frozen rule's"
    out = {"rule": f"(H1): a refit with held-out ratio >= {H1_RATIO} is no evidence of misfit", "runs": {}}
    for run in RUNS:
        rows = [json.loads(line) for line in
                (ROOT / "benchmarks" / "results" / "diagnostics_v2" / run / "trials.jsonl").read_text().splitlines()]
        moved, check = [], Counter()
        for rec in rows:
            if rec.get("verdict") in (None, "insufficient_data", "error"):
                continue
            now, alt = first_round(rec, th, False), first_round(rec, th, True)
            if now != "missing_effect":
                check["rebuilt"] += 1
                check["agrees with the record"] += now == rec["verdict"]
            if alt != now:
                moved.append({"seed": rec["seed"], "kind": rec["kind"], "hidden": [h[0] for h in rec["hidden"]],
                              "detectable": rec.get("detectable"), "noise_type": rec.get("noise_type"),
                              "recorded": rec["verdict"], "rule": now, "h1": alt})
        by = Counter((m["kind"], m["rule"], m["h1"]) for m in moved)
        out["runs"][run] = {"trials": len(rows), "check": dict(check), "moved": moved,
                            "moved_by_kind": {f"{k} {a} -> {b}": n for (k, a, b), n in sorted(by.items())}}
    return out


def main():
    out = study()
    for run, v in out["runs"].items():
        print(f"{run}: {v['trials']} trials; first round rebuilt {v['check']['rebuilt']}, agrees with the record "
              f"{v['check']['agrees with the record']}; (H1) moves {len(v['moved'])}: {v['moved_by_kind']}")
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "summary.json").write_text(json.dumps(out, indent=1) + "\n")
    print(f"written {OUT / 'summary.json'}")


if __name__ == "__main__":
    main()
