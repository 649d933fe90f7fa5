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
which a more powerful lack of fit could turn into partial explanations.  The other 65 non-null
trials (44 named or ``unexplained``, 21 ``adequate`` that the oracle does not detect either) were
rerun last (``start_dev9_rest/``), so that every one of the run's 206 trials has been diagnosed with
the patch; ``pooled_rows()`` pools the three folders.  The ninth run itself had rule (H2), taken out
after it; so the two trials the patch lost (140163, 140181) were diagnosed again at 4b610a7 without
the patch (``start_dev9_control/``): both read what the ninth run read, so the losses are the patch's.

A single start column (``start1_basis.patch`` in ``start1_dev9/``: the start shape times 1 only, no
covariates, so three fewer mean-model columns) was then tried on the same trials, first the five
that moved, then nine named trials, then the nulls and the other named or ``unexplained`` trials in
the run's order
(``study(OUT_SINGLE)``; the run is resumable: ``run.py --only`` skips what is in ``trials.jsonl``).

    python benchmarks/diagnosis_benchmark/start_dev.py
"""
from __future__ import annotations

from pathlib import Path

from paired import RES, rows, study as paired_study, write

OUT = RES / "start_dev9"            # the 136 trials of the first rerun (four start columns)
OUT_NAMED = RES / "start_dev9_named"
OUT_REST = RES / "start_dev9_rest"
OUT_CONTROL = RES / "start_dev9_control"
OUT_SINGLE = RES / "start1_dev9"
H2_NAMES = (140019, 140057, 140079, 140179)   # the ninth run's (H2) names, `unexplained` without (H2)


def study(out: Path = OUT) -> dict:
    """The paired verdicts {seed: before/after} and the counts of right answers (``paired.study``) of
    the rerun in ``out``, one of the ``OUT*`` folders, against the ninth run."""
    return paired_study(RES / "final9", out, "ninth final run")


def shipped_rows() -> dict:
    """The ninth run's records as the shipped method reads them: (H2)'s four names `unexplained`."""
    return {x: (dict(r, verdict="unexplained", top_effect=None, correct=r["kind"] == "novel") if x in H2_NAMES else r)
            for x, r in rows(RES / "final9").items()}


def pooled_rows() -> dict:
    """{seed: trial record} of the 206 trials diagnosed with the patch (the three folders pooled)."""
    out = {}
    for folder in (OUT, OUT_NAMED, OUT_REST):
        r = rows(folder)
        assert not set(out) & set(r), "a trial rerun twice"
        out.update(r)
    return out


def main():
    for out in (OUT, OUT_NAMED, OUT_REST, OUT_CONTROL, OUT_SINGLE):
        write(study(out), out)


if __name__ == "__main__":
    main()
