"""Development study: rule (H2), a significant refit short of held-out confirmation named when the
model with it explains the misfit, on trials of the eighth final run diagnosed again
(docs/diagnostics.md, "A significant refit short of confirmation").

(H2) acts only on a first round that reads ``unexplained`` (``verdict.decide``), so it can move only
the eighth final run's 24 ``unexplained`` trials; the study diagnoses all of them again with the new
code and otherwise the same method and thresholds: ``run.py --plan final8 --only ...`` into
``benchmarks/results/diagnostics_v2/provisional_dev/``; this script pairs each with its record in
``final8/`` and writes ``summary.json`` there.

    python benchmarks/diagnosis_benchmark/provisional_dev.py
"""
from __future__ import annotations

from paired import RES, study as paired_study, write

OUT = RES / "provisional_dev"


def study() -> dict:
    """The paired verdicts {seed: before/after} and the counts of right answers (``paired.study``)."""
    return paired_study(RES / "final8", OUT, "eighth final run")


def main():
    write(study(), OUT)


if __name__ == "__main__":
    main()
