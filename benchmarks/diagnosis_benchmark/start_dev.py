"""Development study: shared start shapes among the lack-of-fit alternatives B (``ranking.shared_basis``
with a start column exp(-(s - s_0) / 0.03) times each covariate; ``start_basis.patch`` in the results
folder, applied to 888f536 in a worktree; every threshold frozen), on trials of the ninth final run
(docs/diagnostics.md, "Shared start shapes in the lack of fit: a development study").

The 136 trials: the 16 non-null trials of the ninth final run that read ``adequate`` although an
oracle that knows the noise detects their effect (where a more powerful lack of fit can gain), and all
120 nulls (where it can lose).  ``run.py --plan final9 --only ...`` into
``benchmarks/results/diagnostics_v2/start_dev9/``; this script pairs each with its record in
``final9/`` and writes ``summary.json`` there.  Of the ninth run's 49 non-null trials that were
named or ``unexplained``, the five most at risk were rerun as well (``start_dev9_named/``): right names
whose remainder round read ``unexplained`` (kept because they left at most half of the excess, V1),
which a more powerful lack of fit could turn into partial explanations.

    python benchmarks/diagnosis_benchmark/start_dev.py
"""
from __future__ import annotations

from paired import RES, study as paired_study, write

OUT = RES / "start_dev9"
OUT_NAMED = RES / "start_dev9_named"


def study() -> dict:
    """The paired verdicts {seed: before/after} and the counts of right answers (``paired.study``)."""
    return paired_study(RES / "final9", OUT, "ninth final run")


def study_named() -> dict:
    """The same for the five right names at risk (``start_dev9_named/``)."""
    return paired_study(RES / "final9", OUT_NAMED, "ninth final run")


def main():
    write(study(), OUT)
    write(study_named(), OUT_NAMED)


if __name__ == "__main__":
    main()
