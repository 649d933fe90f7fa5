"""The lack-of-fit test as a likelihood-ratio test between mean models, the noise estimated under each,
calibrated by a parametric bootstrap from the fitted null (Halekoh & Hojsgaard 2014, the parametric
bootstrap of mixed-model comparisons).  Reported beside the projection statistic of ``ranking.py``
(L1), not deciding: a candidate replacement under evaluation (docs/diagnostics.md, section 5).

Relative residual r of the baseline on the used rows (``problem.py``), J its Jacobian, B the shared
alternatives (smooth functions of strain shared across conditions), G the replicate groups' free means
(``ranking.shared_basis``, ``ranking.replicate_basis``).  Three nested mean models,

    M0 = [J]   (the baseline is right),   MB = [J, B],   M1 = [J, B, G],

each with the noise (``noise.py``, N1) estimated under it by maximum likelihood (the profile
log-likelihood N5: REML values under different mean models cannot be compared), give

    LR = 2 [l_ML(M1) - l_ML(M0)] = LR_shared + LR_pure,
    LR_shared = 2 [l_ML(MB) - l_ML(M0)],   LR_pure = 2 [l_ML(M1) - l_ML(MB)].                 (L2)

Why not the projection statistic with one noise estimate.  The misfit of a missing effect is smooth
and long: fitted without the alternatives, the noise calls it long-range correlated error (on a novel
back stress of the third final run, 1.13 % over 0.32 strain, against 0.82 % over 0.19 in the
generator), and a projection statistic whose null is drawn from that noise loses its power (p = 0.10
where the known-noise chi-square gives 3e-6); fitted with them, the noise misses long-range error that
B can describe, and the nulls read misfit (seeds 70005 and 70103 of the second final run).  The
likelihood ratio weighs the two readings of the same residual against each other (is the structure
the same on every curve, as misfit is, or independent from curve to curve, as noise is?), and its
null distribution depends far less on the noise's parameters (asymptotically chi-square whatever they
are), so drawing it from the noise fitted under M0 costs little power.

Bootstrap: residuals drawn from the noise fitted under M0; on each, the noise re-estimated under M0
(scoring steps from the data's M0 estimate, the draw's own truth), then under MB and M1 from the
draw's M0 (resp. MB) optimum, so that every replicate's LR >= 0 as on the data; the p-value is the tail
of the scaled chi-square matched to the sample (``ranking.tail_pvalue``).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fits.diagnostics.noise import NoiseModel, NoiseStructure, orthonormal_span

__all__ = ["LackOfFitLR", "lack_of_fit_lr"]


@dataclass
class LackOfFitLR:
    """The likelihood-ratio statistics (L2) on the data, their bootstrap samples and the noise under M0."""

    lr: dict            #: {"lof", "lof_shared", "lof_pure"} -> LR on the data (absent parts omitted)
    samples: dict       #: the same keys -> bootstrap samples
    df: dict            #: the same keys -> rank of the added columns
    null_noise: NoiseModel


def _fit_nested(ns: NoiseStructure, r, X, th_start):
    """ML fit under mean model X: the better of the multi-start fit and one started from ``th_start``
    (the smaller model's optimum, where the larger model's likelihood is already at least as high)."""
    best = ns.fit(r, X, ml=True)
    if th_start is not None:
        alt = ns.fit(r, X, th0=th_start, ml=True)
        if alt[2]["reml"] > best[2]["reml"]:
            best = alt
    return best


def lack_of_fit_lr(ns: NoiseStructure, r, J, B, G, n_rep: int, seed: int, steps: int) -> LackOfFitLR:
    """(L2) on the data and its parametric bootstrap (module docstring)."""
    has_G = G.shape[1] > 0
    X0 = orthonormal_span(J)
    XB = orthonormal_span(np.column_stack([J, B]))
    X1 = orthonormal_span(np.column_stack([J, B, G])) if has_G else XB
    th0, nm0, st0 = _fit_nested(ns, r, X0, None)
    thB, _nmB, stB = _fit_nested(ns, r, XB, th0)
    if has_G:
        st1 = _fit_nested(ns, r, X1, thB)[2]
    else:
        st1 = stB
    l0, lB, l1 = st0["reml"], stB["reml"], st1["reml"]
    lr = {"lof": max(2.0 * (l1 - l0), 0.0)}
    df = {"lof": X1.shape[1] - X0.shape[1]}
    if has_G:
        lr.update(lof_shared=max(2.0 * (lB - l0), 0.0), lof_pure=max(2.0 * (l1 - lB), 0.0))
        df.update(lof_shared=XB.shape[1] - X0.shape[1], lof_pure=X1.shape[1] - XB.shape[1])
    rng = np.random.default_rng(seed)
    rstar = ns.draw(ns.cholesky(th0), rng, n_rep)
    samples = {k: np.zeros(n_rep) for k in lr}
    for b in range(n_rep):
        rb = rstar[:, b]
        try:
            t0, v0 = ns.refit(st0, rb, steps, value=True)
            tB, vB = ns.refit(stB, rb, steps, th0=t0, value=True)
            v1 = ns.refit(st1, rb, steps, th0=tB, value=True)[1] if has_G else vB
        except np.linalg.LinAlgError:   # a degenerate draw: no evidence either way
            continue
        samples["lof"][b] = max(2.0 * (v1 - v0), 0.0)
        if has_G:
            samples["lof_shared"][b] = max(2.0 * (vB - v0), 0.0)
            samples["lof_pure"][b] = max(2.0 * (v1 - vB), 0.0)
    return LackOfFitLR(lr, samples, df, nm0)
