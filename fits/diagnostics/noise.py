"""A noise model of the relative residual, learned from the data (REML), not assumed.

Relative weighted residual of point i of curve c (``problem.py``): r_i = sqrt(w_c pw_i) (p_i - y_i) / s_c.
Its covariance is block-diagonal over curves (specimens are independent), each block

    Sigma_c = v_s u u^T + v_cor K(ell) + v_tr,k T + v_w,k I                                   (N1)
    K_ij = exp(-|s_i - s_j| / ell),   T_ij = g_i g_j exp(-|s_i - s_j| / s_t),  g_i = exp(-(s_i - s_0) / s_t)

* ``v_s``: specimen-to-specimen scatter, a per-curve multiplicative scale (random effect): the measured
  curve is (1 + a_c) times the true one, a_c ~ N(0, v_s), so the residual carries -a_c u with
  u_i = sqrt(w_c pw_i) p_i / s_c, the curve's own relative shape;
* ``v_cor``, ``ell``: error correlated along the strain path s (Ornstein-Uhlenbeck, correlation
  length in strain): drift, friction, digitizing and smoothing errors; one amplitude and length for
  every curve;
* ``v_tr,k``: a start transient, correlated error that decays over the first ``s_t`` of strain from
  the curve's first used point s_0 (Hopkinson-bar ringing before equilibrium, the toe region of a
  quasi-static test);
* ``v_w,k``: white noise.

The transient and white parts are estimated per *class* k of curves: ``quasi-static`` (nominal rate
below ``noise_dynamic_rate``) and ``dynamic`` (Hopkinson-bar records, which ring and are sampled and
smoothed differently); a class with a single curve shares the other class's white level.  The
correlated part is common to all curves on purpose: a class with a single curve (one Hopkinson
record) could otherwise call any misfit of that curve its own noise.
Variance components (not their logarithms) are the parameters, so "no scatter" (v_s = 0) is an
ordinary boundary value.

Estimation: restricted maximum likelihood (REML; Patterson & Thompson 1971; Harville 1977) of the
residual under a *mean model* X that holds the baseline's Jacobian and the lack-of-fit alternatives
(smooth structure shared across conditions; a free mean per replicate group, ``ranking.py``), so
that misfit which the alternatives can describe does not inflate the noise:

    l(theta) = -1/2 [log|Sigma| + log|X^T Sigma^-1 X| + r^T P r],
    P = Sigma^-1 - Sigma^-1 X (X^T Sigma^-1 X)^-1 X^T Sigma^-1                         (N2)

maximised by projected Fisher scoring, with gradient and expected information

    g_k = -1/2 tr(P dSigma_k) + 1/2 (P r)^T dSigma_k (P r),   I_kl = 1/2 tr(P dSigma_k P dSigma_l).  (N3)

REML values under two different mean models cannot be compared.  The lack-of-fit likelihood-ratio
test (``lof.py``) therefore uses the profile log-likelihood, the fixed effects at their GLS estimate,

    l_ML(theta) = -1/2 [log|Sigma| + r^T P r],                                              (N5)

maximised in the same way (``ml=True``: tr(Sigma^-1 dSigma_k) in the gradient, Sigma^-1 in place of P
in the information; Harville 1977, sec. 4).

The specimen scatter is estimated from curve-level information only: with 4-8 curves, after the
baseline parameters and the shared level trends have taken theirs, one to three degrees of freedom
remain, and its REML estimate would jump between zero and twice its value from one set to the next.
It gets a weak scaled-inverse-chi-square prior (Gelman et al. 2013, sec. 2.7): s0 = ``scatter_prior_percent``
(2.5 %, the middle of the 1-5 % that real campaigns show) worth nu0 = ``scatter_prior_dof`` (2)
degrees of freedom,

    l_pen = l + log p(v_s),   log p(v_s) = -(nu0/2 + 1) log v_s - nu0 s0^2 / (2 v_s),          (N4)

so that a few curves leave it near s0 and replicates (or many curves) let the data decide.

The parametric bootstrap (``bootstrap.py``) re-estimates the noise on every replicate by a few
scoring steps (with step halving) started from the data's estimate, in the metric of the data's
information (``refit``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.linalg import solve_triangular

__all__ = ["NoiseModel", "NoiseStructure", "orthonormal_span", "CLASSES"]

CLASSES = ("quasi-static", "dynamic")
_VFLOOR = 1e-12                 #: smallest variance component (relative residual squared)
_ELL_BOUNDS = (2e-3, 5.0)       #: correlation length bounds [strain]


def orthonormal_span(X, tol=1e-9):
    """Orthonormal basis of the column span of X (SVD; columns with relative singular value < tol dropped)."""
    if X.size == 0 or X.shape[1] == 0:
        return np.zeros((X.shape[0], 0))
    norms = np.linalg.norm(X, axis=0)
    X = X[:, norms > 0] / norms[norms > 0]
    if X.shape[1] == 0:
        return np.zeros((X.shape[0], 0))
    U, s, _ = np.linalg.svd(X, full_matrices=False)
    return U[:, s > tol * s[0]]


@dataclass
class NoiseModel:
    """Fitted noise (N1): scatter, correlated variance and length, and per class transient and white variance."""

    scatter_var: float
    corr_var: float
    ell: float
    transient_var: dict
    white_var: dict
    transient_strain: float
    converged: bool = True
    iterations: int = 0

    def describe(self) -> dict:
        """What noise was found, in percent of the curve's mean stress and in strain."""
        return {"scatter_percent": 100 * math.sqrt(self.scatter_var),
                "correlated_percent": 100 * math.sqrt(self.corr_var), "correlation_length_strain": self.ell,
                "classes": {k: {"start_transient_percent": 100 * math.sqrt(self.transient_var[k]),
                                "white_percent": 100 * math.sqrt(self.white_var[k])} for k in self.white_var},
                "transient_strain": self.transient_strain, "converged": self.converged, "iterations": self.iterations}

    def text(self) -> str:
        d = self.describe()
        parts = [f"specimen scatter {d['scatter_percent']:.2f} %, correlated {d['correlated_percent']:.2f} % over "
                 f"{d['correlation_length_strain']:.3g} strain"]
        for k, c in d["classes"].items():
            parts.append(f"{k}: white {c['white_percent']:.2f} %, start transient {c['start_transient_percent']:.2f} %")
        return "; ".join(parts)


class NoiseStructure:
    """The per-curve pieces of (N1) for one problem: rows, strain-path distances, scale shapes, classes.

    ``blocks`` are the curves with at least one used row (weight > 0); positions refer to the used
    rows (``Problem.rows``) in order."""

    def __init__(self, P, pred, dynamic_rate: float = 1e2, transient_strain: float = 0.03,
                 scatter_prior: float = 0.025, scatter_prior_dof: float = 2.0):
        rows = P.rows
        pos = np.cumsum(rows) - 1
        self.blocks = []
        self.classes = []
        for k, (c, sl) in enumerate(zip(P.curves, P.slices)):
            use = rows[sl]
            if not use.any():
                continue
            idx = pos[sl][use]
            s = P.path[k][use]
            u = (P.w[sl] * pred[sl] / P.scale[sl])[use]
            cls = CLASSES[1] if c.strain_rate_1_per_s >= dynamic_rate else CLASSES[0]
            D = np.abs(s[:, None] - s[None, :])
            g = np.exp(-(s - s.min()) / transient_strain)
            self.blocks.append({"curve": k, "idx": idx, "D": D, "u": u, "uu": np.outer(u, u), "cls": cls,
                                "T": np.outer(g, g) * np.exp(-D / transient_strain)})
            if cls not in self.classes:
                self.classes.append(cls)
        self.classes.sort(key=CLASSES.index)
        # white noise per class only where the class has two or more curves: a single curve (one
        # Hopkinson record) cannot separate its own white level from the shared correlated error of
        # short length (on a test null its white went to zero and its residual read as misfit)
        count = {k: sum(1 for b in self.blocks if b["cls"] == k) for k in self.classes}
        big = max(self.classes, key=lambda k: count[k])
        for b in self.blocks:
            b["wcls"] = b["cls"] if count[b["cls"]] >= 2 else big
        self.wclasses = [k for k in self.classes if any(b["wcls"] == k for b in self.blocks)]
        self.n = int(rows.sum())
        self.transient_strain = float(transient_strain)
        self.prior = (float(scatter_prior) ** 2, float(scatter_prior_dof))
        #: parameter layout: [v_s, v_cor, log ell, v_tr per class, v_w per white class]
        self.names = (["v_s", "v_cor", "log_ell"] + [f"v_tr:{k}" for k in self.classes]
                      + [f"v_w:{k}" for k in self.wclasses])

    # ------------------------------------------------------------------ parameters
    def unpack(self, th):
        nc = len(self.classes)
        d = {"v_s": th[0], "v_cor": th[1], "ell": math.exp(th[2]),
             "v_tr": {k: th[3 + j] for j, k in enumerate(self.classes)},
             "v_w": {k: th[3 + nc + j] for j, k in enumerate(self.wclasses)}}
        return d

    def model(self, th, converged=True, iterations=0) -> NoiseModel:
        d = self.unpack(th)
        white = {k: float(d["v_w"][next(b["wcls"] for b in self.blocks if b["cls"] == k)]) for k in self.classes}
        return NoiseModel(float(d["v_s"]), float(d["v_cor"]), float(d["ell"]),
                          {k: float(d["v_tr"][k]) for k in self.classes}, white,
                          self.transient_strain, converged, iterations)

    def _bounds(self):
        lo = np.full(len(self.names), _VFLOOR)
        hi = np.full(len(self.names), np.inf)
        lo[2], hi[2] = math.log(_ELL_BOUNDS[0]), math.log(_ELL_BOUNDS[1])
        return lo, hi

    def project(self, th):
        lo, hi = self._bounds()
        return np.minimum(np.maximum(np.array(th, float), lo), hi)

    def start(self, r):
        """Moment starting values: white from neighbouring differences, the rest split evenly."""
        vt_all = float(np.mean(r ** 2))
        th = [self.prior[0] if self.prior[1] > 0 else 0.25 * vt_all, 0.25 * vt_all, math.log(0.05)]
        th += [0.1 * vt_all for _ in self.classes]
        for k in self.wclasses:
            bl = [b for b in self.blocks if b["wcls"] == k]
            d = np.concatenate([np.diff(r[b["idx"]]) for b in bl if b["idx"].size > 2] or [np.zeros(1)])
            vw = (1.4826 * np.median(np.abs(d - np.median(d)))) ** 2 / 2 if d.size > 1 else 1e-6
            vt = float(np.mean(np.concatenate([r[b["idx"]] ** 2 for b in bl])))
            th.append(min(max(vw, 1e-10), vt))
        return self.project(th)

    # ------------------------------------------------------------------ covariance
    def sigma_blocks(self, th):
        d = self.unpack(th)
        out = []
        for b in self.blocks:
            S = (d["v_s"] * b["uu"] + d["v_cor"] * np.exp(-b["D"] / d["ell"])
                 + d["v_tr"][b["cls"]] * b["T"])
            S[np.diag_indices_from(S)] += d["v_w"][b["wcls"]]
            out.append(S)
        return out

    def dsigma_blocks(self, th):
        """dSigma/dtheta_k per parameter: a list (over blocks) of matrices or None (zero block)."""
        d = self.unpack(th)
        K = [np.exp(-b["D"] / d["ell"]) for b in self.blocks]
        out = [[b["uu"] for b in self.blocks], K,
               [d["v_cor"] * k * b["D"] / d["ell"] for k, b in zip(K, self.blocks)]]
        for cls in self.classes:
            out.append([b["T"] if b["cls"] == cls else None for b in self.blocks])
        for cls in self.wclasses:
            out.append([np.eye(b["idx"].size) if b["wcls"] == cls else None for b in self.blocks])
        return out

    def cholesky(self, th):
        """Lower Cholesky factors of the blocks of Sigma(theta)."""
        return [np.linalg.cholesky(S + 1e-14 * np.trace(S) / S.shape[0] * np.eye(S.shape[0]))
                for S in self.sigma_blocks(th)]

    def whiten(self, Ls, a):
        """L^-1 a block by block (a: (n,) or (n, k) on the used rows)."""
        a = np.asarray(a, float)
        out = np.empty_like(a)
        for b, L in zip(self.blocks, Ls):
            out[b["idx"]] = solve_triangular(L, a[b["idx"]], lower=True)
        return out

    def draw(self, Ls, rng, size):
        """``size`` residual vectors drawn from N(0, Sigma): (n, size)."""
        z = rng.standard_normal((self.n, size))
        out = np.empty_like(z)
        for b, L in zip(self.blocks, Ls):
            out[b["idx"]] = L @ z[b["idx"]]
        return out

    # ------------------------------------------------------------------ REML (N2, N3)
    def _prior(self, v):
        """log p(v_s) of (N4), its derivative and its information (up to a constant)."""
        s02, nu0 = self.prior
        if nu0 <= 0:
            return 0.0, 0.0, 0.0
        return (-(nu0 / 2 + 1) * math.log(v) - nu0 * s02 / (2 * v),
                -(nu0 / 2 + 1) / v + nu0 * s02 / (2 * v * v), (nu0 / 2) / (v * v))

    def _pieces(self, th, r, X, ml=False):
        """REML value (N2 + N4; with ``ml`` the profile log-likelihood N5 + N4) and, per block,
        Sigma_b^-1, U_b = Sigma_b^-1 X_b (X^T Sigma^-1 X)^-1/2 and (P r)_b: everything the gradient
        (N3) needs, from one inverse Cholesky factor per block and one QR."""
        Ls = self.cholesky(th)
        Lis = [solve_triangular(L, np.eye(L.shape[0]), lower=True) for L in Ls]
        Xw = np.empty_like(X)
        rw = np.empty_like(r)
        for b, Li in zip(self.blocks, Lis):
            Xw[b["idx"]] = Li @ X[b["idx"]]
            rw[b["idx"]] = Li @ r[b["idx"]]
        Q, R = np.linalg.qr(Xw) if X.shape[1] else (np.zeros((self.n, 0)), np.zeros((0, 0)))
        e = rw - Q @ (Q.T @ rw)
        ld = 2.0 * sum(float(np.sum(np.log(np.diag(L)))) for L in Ls)
        ldm = 2.0 * float(np.sum(np.log(np.abs(np.diag(R)) + 1e-300))) if X.shape[1] and not ml else 0.0
        val = -0.5 * (ld + ldm + float(e @ e)) + self._prior(th[0])[0]
        parts = [(Li.T @ Li, Li.T @ Q[b["idx"]], Li.T @ e[b["idx"]]) for b, Li in zip(self.blocks, Lis)]
        return val, parts

    def reml(self, th, r, X, ml=False):
        """The restricted log-likelihood (N2 + N4) at ``th``; with ``ml`` the profile log-likelihood (N5 + N4)."""
        return self._pieces(th, r, X, ml)[0]

    def _gradient(self, th, r, X, ml=False, pieces=None):
        """(value, gradient g_k of N3 + N4, the blocks' pieces, dSigma); with ``ml`` the trace is
        tr(Sigma^-1 dSigma_k), without the mean model's part.  ``pieces``: ``_pieces`` at ``th`` if
        already computed (the accepted point of a scoring step)."""
        val, parts = pieces if pieces is not None else self._pieces(th, r, X, ml)
        dS = self.dsigma_blocks(th)
        g = np.zeros(len(dS))
        for k, blocks in enumerate(dS):
            tr, q = 0.0, 0.0
            for (Sinv, U, Pr), D in zip(parts, blocks):
                if D is None:
                    continue
                tr += float(np.sum(Sinv * D)) - (0.0 if ml else float(np.sum(U * (D @ U))))
                q += float(Pr @ D @ Pr)
            g[k] = -0.5 * tr + 0.5 * q
        g[0] += self._prior(th[0])[1]
        return val, g, parts, dS

    def _information(self, th, X, parts, dS, ml=False):
        """Expected information I_kl = 1/2 tr(P dSigma_k P dSigma_l) (+ the prior's), with the dense P
        (with ``ml``, Sigma^-1 in place of P, which is block-diagonal: the trace is a sum over blocks)."""
        nk = len(dS)
        if ml:
            Info = np.zeros((nk, nk))
            for j, (Sinv, _U, _Pr) in enumerate(parts):
                SdS = [None if blocks[j] is None else Sinv @ blocks[j] for blocks in dS]
                for k in range(nk):
                    for l in range(k, nk):
                        if SdS[k] is not None and SdS[l] is not None:
                            Info[k, l] += 0.5 * float(np.sum(SdS[k] * SdS[l].T))
            Info = np.triu(Info) + np.triu(Info, 1).T
            Info[0, 0] += self._prior(th[0])[2]
            return Info
        n = self.n
        Pm = np.zeros((n, n))
        Uall = np.zeros((n, parts[0][1].shape[1])) if parts else np.zeros((n, 0))
        for b, (Sinv, U, _) in zip(self.blocks, parts):
            Pm[np.ix_(b["idx"], b["idx"])] = Sinv
            Uall[b["idx"]] = U
        Pm -= Uall @ Uall.T
        PdS = []
        for blocks in dS:
            A = np.zeros((n, n))
            for b, D in zip(self.blocks, blocks):
                if D is not None:
                    A[:, b["idx"]] = Pm[:, b["idx"]] @ D
            PdS.append(A)
        Info = np.zeros((nk, nk))
        for k in range(nk):
            for l in range(k, nk):
                Info[k, l] = Info[l, k] = 0.5 * float(np.sum(PdS[k] * PdS[l].T))
        Info[0, 0] += self._prior(th[0])[2]
        return Info

    def _ascend(self, th, r, X, val, g, info, lo, hi, ml=False):
        """One projected scoring step with step halving: parameters at a bound that the gradient pushes
        outward are held.  Returns (theta, its log-likelihood, its ``_pieces``)."""
        free = ~(((th <= lo * (1 + 1e-9) + 1e-300) & (g < 0)) | ((th >= hi - 1e-12) & (g > 0)))
        step = np.zeros_like(th)
        if free.any():
            I_f = info[np.ix_(free, free)]
            step[free] = np.linalg.lstsq(I_f + 1e-12 * max(np.trace(I_f), 1e-300) * np.eye(int(free.sum())),
                                         g[free], rcond=1e-12)[0]
        t = 1.0
        while True:
            th_new = self.project(th + t * step)
            pieces = self._pieces(th_new, r, X, ml)
            new = pieces[0]
            if new >= val - 1e-10 * (1.0 + abs(val)) or t < 1e-6:
                return th_new, new, pieces
            t *= 0.5

    def fit(self, r, X, th0=None, max_iter=60, tol=1e-7, ml=False):
        """REML estimate by projected Fisher scoring with step halving: (theta, model, state).
        ``state`` keeps the information at the estimate, the bootstrap's metric (``refit``).
        With ``ml`` the maximum of the profile likelihood (N5) instead (the likelihood-ratio test of
        the lack of fit, ``lof.py``, compares two mean models, which REML values cannot).

        Without ``th0`` the fit starts from four correlation lengths (0.01, 0.05, 0.2, 1 strain) and
        keeps the highest REML: the likelihood is multimodal in ell (a short OU component can stand in
        for white noise while a long-range error goes unmodelled; on a development null with 0.5 %
        over 0.3 strain a single start at 0.05 ended at ell = 0.0035 and the null read `unexplained`)."""
        if th0 is None:
            best = None
            for ell0 in (0.01, 0.05, 0.2, 1.0):
                st = self.start(r)
                st[2] = math.log(ell0)
                res = self._fit_from(r, X, st, max_iter, tol, ml)
                if best is None or res[2]["reml"] > best[2]["reml"]:
                    best = res
            return best
        return self._fit_from(r, X, th0, max_iter, tol, ml)

    def _fit_from(self, r, X, th0, max_iter, tol, ml=False):
        th = self.project(th0)
        lo, hi = self._bounds()
        val, g, parts, dS = self._gradient(th, r, X, ml)
        it, converged = 0, False
        for it in range(1, max_iter + 1):
            info = self._information(th, X, parts, dS, ml)
            th_new, new, pieces = self._ascend(th, r, X, val, g, info, lo, hi, ml)
            dval = new - val
            moved = np.max(np.abs(th_new - th) / (np.abs(th) + 1e-6))
            th = th_new
            val, g, parts, dS = self._gradient(th, r, X, ml, pieces)
            if abs(dval) < tol * (1.0 + abs(val)) and moved < 1e-4:
                converged = True
                break
        info = self._information(th, X, parts, dS, ml)
        state = {"theta": th, "info": info, "reml": val, "X": X, "ml": ml}
        return th, self.model(th, converged, it), state

    def refit(self, state, r, steps: int = 5, tol: float = 1e-5, th0=None, value: bool = False):
        """Re-estimate the noise on a bootstrap replicate ``r``: ``steps`` projected scoring steps
        with step halving from the data's estimate (or from ``th0``), in the metric of the data's
        information, with the data's mean model and likelihood (REML or, if the data's fit was one,
        ML).  Returns theta, or (theta, its log-likelihood) with ``value``."""
        th = state["theta"] if th0 is None else self.project(th0)
        X, ml = state["X"], state.get("ml", False)
        lo, hi = self._bounds()
        val, g, _, _ = self._gradient(th, r, X, ml)
        for _ in range(steps):
            th_new, new, pieces = self._ascend(th, r, X, val, g, state["info"], lo, hi, ml)
            done = abs(new - val) < tol * (1.0 + abs(val))
            th, val = th_new, new
            if done:
                break
            val, g, _, _ = self._gradient(th, r, X, ml, pieces)
        return (th, val) if value else th
