"""Parametric bootstrap of every test statistic of a ranking round (``ranking.py``).

Under the null hypothesis (the baseline model is right and only noise remains) the residual is a
draw from the fitted noise model (``noise.py``, N1).  For b = 1..B:

1. r*_b = L z_b, z_b ~ N(0, I): a residual vector from a fitted noise (L its Cholesky factors,
   ``draw_Ls``).  ``ranking.analyse`` makes two passes with the same draws: the candidates' samples
   from the data's estimate (mean model [J, B, G, A_1..A_K]: a missing effect is not noise), the
   lack-of-fit samples from the noise fitted *under their null*, with the mean model [J, G] only (no
   shared alternative, no candidate).  The data's own estimate takes a long-range correlated error that the smooth
   alternatives B can describe for misfit, so its correlation length comes out short; drawn from it,
   the replicates had too little long-range error.  On a null of the second final run (seed 70005:
   0.73 % over 0.163 strain; the data's estimate 0.37 % over 0.039, the null's 0.51 % over 0.085) the
   lack of fit read p = 0.0012 with the GLS baseline (``ranking.whitened_baseline``) and 0.0068 drawn
   from the null's estimate; on seed 70103, 0.0019 and 0.040.  The null's estimate is what a
   parametric bootstrap of a test draws from; for the candidates' scores it cost power (a
   switched-off temperature dependence on four curves read ``adequate``: docs/diagnostics.md, 7);
2. the noise is re-estimated on r*_b (REML by ``bootstrap_fisher_steps`` scoring steps with step
   halving, started from the data's estimate, in the metric of the data's Fisher information, with
   the same mean model as on the data; ``NoiseStructure.refit``), so
   the bootstrap carries the uncertainty of the noise estimate.  (A single unguarded Fisher step, the
   textbook one-step estimator, was tried first: with four curves the scatter is estimated from about
   one degree of freedom and single steps jumped to the bounds, inflating the null distributions
   twenty-fold: a 3-sigma temperature effect then read p = 0.37.);
3. the linearised baseline refit (projection orthogonal to the whitened J), the lack-of-fit
   statistics and every candidate's score statistic are recomputed exactly as on the data.

The sample of each statistic is its calibrated null distribution (``ranking.tail_pvalue``).  The
draws are seeded (``bootstrap_seed`` in thresholds.json), so a diagnosis is reproducible.
"""
from __future__ import annotations

import numpy as np

from fits.diagnostics.noise import NoiseStructure

__all__ = ["bootstrap_statistics"]


def bootstrap_statistics(ns: NoiseStructure, state: dict, Ls, J, B, G, cands, n_rep: int, seed: int,
                         fisher_steps: int = 5, draw_Ls=None) -> dict:
    """{statistic name: array of n_rep bootstrap values} (names: lof, lof_shared, lof_pure, candidates);
    residuals drawn with the factors ``draw_Ls`` (default ``Ls``, the data's estimate)."""
    from fits.diagnostics.ranking import Whitened

    rng = np.random.default_rng(seed)
    rstar = ns.draw(draw_Ls if draw_Ls is not None else Ls, rng, n_rep)
    out: dict[str, list] = {}
    for b in range(n_rep):
        try:
            Lb = ns.cholesky(ns.refit(state, rstar[:, b], fisher_steps))
        except np.linalg.LinAlgError:  # a degenerate one-step estimate: fall back to the data's noise
            Lb = Ls
        W = Whitened(ns, Lb, rstar[:, b], J, B, G, cands)
        for k, v in W.all_statistics().items():
            out.setdefault(k, []).append(v)
    return {k: np.asarray(v) for k, v in out.items()}
