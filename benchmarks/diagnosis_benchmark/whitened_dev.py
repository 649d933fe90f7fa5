"""Development study: the held-out error in the fitted noise's metric (``cv_whitened_ratio``) as a
second way to confirm a refitted candidate (``cv_whitened_confirm_ratio`` = 0.9 in place of the frozen
0, every other threshold unchanged; docs/diagnostics.md, "The held-out error in the noise's metric: a
development study").

The rule changes only the held-out half of a confirmation, so it can move only a trial whose first
round has a significant refit (likelihood-ratio p < alpha / number refitted): 50 trials of the ninth
final run.  They were diagnosed again at 888f536 with ``thresholds.json`` edited to 0.9 in a worktree
(``run.py --plan final9 --only ...`` into ``benchmarks/results/diagnostics_v2/whitened_dev9/``); every
other trial keeps its verdict exactly.  This script pairs each with its record in ``final9/`` and
writes ``summary.json`` there.

    python benchmarks/diagnosis_benchmark/whitened_dev.py
"""
from __future__ import annotations

from paired import RES, answer, rows, study as paired_study, write

OUT = RES / "whitened_dev9"


def without_h2(r: dict) -> str:
    """A ninth-final-run trial's answer without rule (H2), which that run had and the method no longer
    has: every name there with a held-out NMAD ratio above ``cv_confirm_ratio`` = 0.9 came from (H2),
    and without it the trial reads ``unexplained`` (docs/diagnostics.md, "The ninth final run")."""
    if r["verdict"] == "missing_effect" and r["cv_error_ratio"] is not None and r["cv_error_ratio"] > 0.9:
        return "unexplained"
    return answer(r)


def study() -> dict:
    """The paired verdicts {seed: before/after} and the counts of right answers (``paired.study``), and
    ``moved_by_rule``: the trials whose answer differs from the ninth final run's without (H2) - what
    the rule itself moved - {seed: [before without H2, after, after is right]}."""
    s = paired_study(RES / "final9", OUT, "ninth final run")
    before = rows(RES / "final9")
    s["moved_by_rule"] = {seed: [without_h2(before[seed]), p["after"], p["correct_after"]]
                          for seed, p in s["trials"].items() if without_h2(before[seed]) != p["after"]}
    return s


def main():
    write(study(), OUT)


if __name__ == "__main__":
    main()
