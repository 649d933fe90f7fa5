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

from paired import RES, study as paired_study, write

OUT = RES / "conditions_dev"


def study() -> dict:
    """The paired verdicts {seed: before/after} and the counts of right answers (``paired.study``)."""
    return paired_study(RES / "final7", OUT, "seventh final run")


def main():
    write(study(), OUT)


if __name__ == "__main__":
    main()
