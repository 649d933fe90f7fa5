"""Development study (records only, no diagnosis is rerun): the operating curve of the level
``alpha``.  Would a larger family-wise level buy the detectable power that the goals ask for, and at
what cost in false answers on the nulls?

``alpha`` (thresholds.json, 0.005) sets both gates of a name (docs/diagnostics.md section 10): the
Holm-adjusted score p of a significant candidate and the Bonferroni level alpha / m of a confirmed
refit.  Both are read again here, for each level of ``LEVELS``, from the committed records of the
eighth and ninth final runs (the shipped method: the ninth run's (H2) is not in ``verdict.decide``),
by ``fits.diagnostics.verdict.decide`` itself, as ``heldout_dev.py`` does.  What a record cannot
give, and how it is read:

* the screen (``screen_alpha`` = 0.05) chose what was refitted; it does not depend on ``alpha``
  (the levels here stay at or below it), so the refits on file are the refits at every level;
* identifiability is the record's (a low-noncentrality candidate that becomes significant only at
  the larger level, p < alpha / number of candidates, stays unidentifiable: conservative);
* which of several confirmed effects is the top one (the refitted RSS, not on file): the recorded
  name when it is among them, else the smallest refit p;
* the second round (the remainder rule) ran only on the effect the record named: a level that names
  another effect, or one the record did not name, gives that name with the remainder *unknown*
  (``second_round_unknown``; for a detectable or two-hidden trial the remainder rule could still
  turn a right name into ``unexplained``).

At the shipped level the re-reading is checked against the recorded answers (``check``).

    python benchmarks/diagnosis_benchmark/alpha_dev.py   # -> benchmarks/results/diagnostics_v2/alpha_dev/summary.json
"""
from __future__ import annotations

import json

from paired import RES, answer, decide_from_record, rows
from run import summarise

from fits.diagnostics import verdict

RUNS = ("final8", "final9")
LEVELS = (0.005, 0.01, 0.02, 0.05)
OUT = RES / "alpha_dev"


def reread(rec: dict, th: dict) -> tuple[str, bool]:
    """(answer, second round known) of a trial record at the thresholds ``th``."""
    d = decide_from_record(rec, th)
    if d["verdict"] != "missing_effect":
        return d["verdict"], True
    recorded = rec.get("partial_effect") or (rec["top_effect"] if rec["verdict"] == "missing_effect" else None)
    top = recorded if recorded in d["confirmed"] else min(d["confirmed"], key=lambda e: d["p_refit"][e])
    if top == recorded:
        return answer(rec), True          # the record's second round ran on this very name
    return top, False


#: the figures reported: {name here: the key of ``run.summarise``}
FIGURES = {"null_false_either": "null_false_either", "detectable_top1": "detectable_top1",
           "detectable_wrong_name": "detectable_wrong_name", "novel_unexplained": "novel_unexplained",
           "novel_named": "novel_wrong_name", "two_top_in_hidden": "two_top_in_hidden"}
VERDICTS = ("adequate", "unexplained", "insufficient_data")


def as_record(rec: dict, ans: str) -> dict:
    """The trial record with the re-read answer in place of the recorded one (verdict, top effect,
    correctness as ``run.run_trial`` sets it: the answer is one of the trial's expected answers)."""
    named = ans not in VERDICTS
    return dict(rec, verdict="missing_effect" if named else ans, top_effect=ans if named else None,
                correct=ans in rec["expected"])


def figures(recs: list[dict], got: dict) -> dict:
    """The goal figures by the runner's own ``summarise``, as [k, n, of them with the second round
    unknown]."""
    rows = [as_record(r, got[r["seed"]][0]) for r in recs]
    s = summarise(rows)
    u = summarise([x for x, r in zip(rows, recs) if not got[r["seed"]][1]])
    return {name: [s[key]["k"], s[key]["n"], u[key]["k"]] for name, key in FIGURES.items()}


def study() -> dict:
    th0 = verdict.load_thresholds()
    assert th0["alpha"] == LEVELS[0], "the first level is the frozen one"
    out = {"levels": list(LEVELS), "runs": list(RUNS), "check": {}, "by_level": {}, "moved": {}}
    recs = {run: [r for r in rows(RES / run).values() if r.get("verdict") not in (None, "error")] for run in RUNS}
    for a in LEVELS:
        th = {**th0, "alpha": a}
        got = {run: {r["seed"]: reread(r, th) for r in recs[run]} for run in RUNS}
        out["by_level"][str(a)] = {run: figures(recs[run], got[run]) for run in RUNS}
        out["by_level"][str(a)]["pooled"] = figures(recs[RUNS[0]] + recs[RUNS[1]], {**got[RUNS[0]], **got[RUNS[1]]})
        if a == LEVELS[0]:
            for run in RUNS:
                off = [r["seed"] for r in recs[run] if got[run][r["seed"]][0] != answer(r)]
                out["check"][run] = {"trials": len(recs[run]), "disagree": off}
            base = got
        else:
            out["moved"][str(a)] = [{"run": run, "seed": r["seed"], "kind": r["kind"],
                                     "hidden": [h[0] for h in r["hidden"]], "detectable": r.get("detectable"),
                                     "shipped": base[run][r["seed"]][0], "at_level": got[run][r["seed"]][0],
                                     "second_round_known": got[run][r["seed"]][1]}
                                    for run in RUNS for r in recs[run] if got[run][r["seed"]][0] != base[run][r["seed"]][0]]
    return out


def main():
    out = study()
    for run, c in out["check"].items():
        print(f"check at alpha {LEVELS[0]}: {run} {c['trials']} trials, {len(c['disagree'])} disagree with the record {c['disagree']}")
    for a, v in out["by_level"].items():
        p = v["pooled"]
        print(f"alpha {a}: " + ", ".join(f"{k} {x[0]}/{x[1]}" + (f" ({x[2]} second round unknown)" if x[2] else "")
                                         for k, x in p.items()))
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "summary.json").write_text(json.dumps(out, indent=1) + "\n")
    print(f"written {OUT / 'summary.json'}")


if __name__ == "__main__":
    main()
