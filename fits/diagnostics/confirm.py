"""Refit candidate models and confirm them on held-out tests (the error waterfall).

``fit_model`` refits (lmfit ``least_squares`` via :class:`fits.calibrate.Calibration`) the baseline
free parameters plus the effect's parameters, starting from the baseline optimum and the score
test's linearised estimate.  ``cv_nmad`` is the cross-validated NMAD by whole tests:

``exact`` (default)
    ``fits.validation``-style leave-one-group-out: a real refit per group (started from the full fit,
    at most ``max_nfev`` iterations).
A held-out curve the refitted model cannot run on gets no NMAD (NaN) and is listed in the result's
``failed``: the confirmation counts it against the candidate (``fits.diagnostics.core``).

``linear``
    leave-one-group-out with the held-out refit approximated by one Gauss-Newton step from the full
    fit (the Jacobian of the fit; minimum-norm step, so parameters that only the held-out group
    informs stay where the full fit put them - as an exact refit started there would).  Cheap:
    no extra model runs.  Measured to be unreliable when the model has weakly identified
    parameters (e.g. e1, e2 of eq. 7 when one rate group is left out: held-out errors 3x too high).

Groups are test conditions (leave-one-condition-out: mode, thermal condition, nominal rate to 0.1
decade and temperature to 1 K, replicate specimens together) when the set has >= 3 of them, otherwise
tests.  Until the eighth final run they were rates: leaving a rate out then left out every test of a
temperature series run at that one rate, and a temperature effect could never predict better on
held-out data (docs/diagnostics.md, section 9).
"""
from __future__ import annotations

import numpy as np

from bcpmat.params import MaterialParameters
from fits.calibrate import Calibration, default_bounds
from fits.diagnostics.problem import DiagnosisError, ModelEval, Problem
from fits.objective import nmad, set_score

__all__ = ["fit_model", "evaluate_model", "cv_nmad", "cv_groups", "trimmed_ratio"]


def _steps(P):
    """The problem's increments for the calibration (its default when the problem has none)."""
    return {} if P.n_steps is None else {"n_steps": P.n_steps}


def evaluate_model(P: Problem, name: str, params: MaterialParameters, free, bounds=None, fit_info=None) -> ModelEval:
    """Predictions, residual and Jacobian of ``params`` on the problem; raises
    :class:`~fits.diagnostics.problem.DiagnosisError` naming the curve when the model cannot run on one."""
    pred, errors = P.simulate(params)
    if errors:
        raise DiagnosisError(f"model {name!r} cannot run on " + "; ".join(f"curve {k}: {v}" for k, v in errors.items()))
    J = P.jacobian(params, free, pred, bounds=bounds)
    r = P.relres(pred)
    info = dict(fit_info or {})
    info["bounds"] = dict(bounds or {})
    return ModelEval(name, params, list(free), pred, r, J, P.set_nmad(pred), errors, info)


def _bounds_of(params, free, extra=None):
    """Bounds of the free parameters: ``extra`` where given, else each parameter's fit range."""
    return {n: (extra or {}).get(n) or default_bounds(params, n) for n in free}


def fit_model(P: Problem, name: str, start: MaterialParameters, free, bounds=None, max_nfev: int = 40) -> ModelEval:
    """Fit ``free`` of ``start`` to the problem's test set; returns the evaluated model."""
    b = _bounds_of(start, free, bounds)
    cal = Calibration(P.testset, start, free, bounds=b, **_steps(P))
    res = cal.fit(method="least_squares", max_nfev=max_nfev)
    # 'no standard error' only says the (deliberately short) optimisation did not estimate a covariance
    warn = [w for w in res.warnings if "no standard error" not in w]
    mres = res.minimizer_result
    info = {"nfev": res.nfev, "warnings": warn, "set_nmad_fit": res.set_nmad,
            "success": bool(getattr(mres, "success", True)), "message": str(getattr(mres, "message", "")),
            "objective": float(getattr(mres, "chisqr", float("nan")))}
    return evaluate_model(P, name, res.params, free, b, info)


def cv_groups(P: Problem, by: str = "auto") -> dict:
    """Held-out groups {label: curve indices}: ``auto`` = conditions when there are >= 3, else tests."""
    if by == "auto":
        g = P.groups("condition")
        return g if len(g) >= 3 else P.groups("test")
    return P.groups(by)


def trimmed_ratio(with_effect, without) -> float:
    """The held-out error ratio of a candidate over its groups, robust to one group either way.

    ``with_effect`` / ``without``: per group, the mean held-out NMAD with and without the effect.
    With three or more groups, the group where the effect gains most (lowest ratio) and the one where
    it loses most are set aside, and the ratio is sum(with) / sum(without) over the rest (with three
    groups: the middle group's ratio, the median); with fewer, over all.  Groups without a finite
    positive baseline error are skipped; a group the candidate cannot predict (infinite) is the worst
    one, and a second such group makes the ratio infinite.  NaN when no group is left.

    Why trimmed: the effect's gain must show in more than one held-out group (a parameter only one
    group constrains keeps the full fit's value when that group is left out, so its one group looks
    predicted); and unlike the median, an effect that lowers the error in two groups of seven - a
    temperature dependence in a campaign with two tests off room temperature - is not outvoted by
    the groups it does not touch."""
    a = np.asarray(with_effect, float)
    b = np.asarray(without, float)
    ok = np.isfinite(b) & (b > 0) & ~np.isnan(a)
    a, b = a[ok], b[ok]
    if a.size == 0:
        return float("nan")
    if a.size >= 3:
        r = a / b
        order = np.argsort(r, kind="stable")
        keep = np.ones(a.size, bool)
        keep[order[0]] = keep[order[-1]] = False
        a, b = a[keep], b[keep]
    return float(np.sum(a) / np.sum(b)) if np.all(np.isfinite(a)) else float("inf")


def cv_nmad(P: Problem, M: ModelEval, by: str = "auto", mode: str = "exact", max_nfev: int = 20) -> dict:
    """Cross-validated NMAD [%] of model ``M`` (see module docstring): {cv_nmad, per_curve, groups,
    pred}; ``pred`` holds every curve's held-out prediction [Pa] (NaN where there is none), from which
    ``core._confirmation`` also weighs the held-out error in the fitted noise's metric."""
    groups = cv_groups(P, by)
    heldout = np.full(len(P.curves), np.nan)
    pred_out = np.full(P.y.size, np.nan)   # each curve's prediction by the fit without its group
    failed = {}
    if mode == "exact":
        from fits.testset import TestSet
        for label, ids in groups.items():
            train = [c for k, c in enumerate(P.curves) if k not in ids]
            if not train:
                continue
            sub = TestSet("cv", None, train)
            b = _bounds_of(M.params, M.free)
            res = Calibration(sub, M.params, M.free, bounds=b, **_steps(P)).fit("least_squares", max_nfev=max_nfev)
            pred, errs = P.simulate(res.params)
            for k in ids:
                sl = P.slices[k]
                c = P.curves[k]
                if np.all(np.isfinite(pred[sl])):
                    heldout[k] = nmad(c.true_stress_Pa, pred[sl], c.point_weight)
                    pred_out[sl] = pred[sl]
                else:
                    failed[c.test_id] = errs.get(c.test_id, "no prediction")
    else:
        # calibration metric: each curve counts by its weight, not by its number of points
        npts = np.array([max(np.sum((c.point_weight if c.point_weight is not None else np.ones(c.true_stress_Pa.size))), 1e-12)
                         for c in P.curves])
        a = P.w / P.scale / np.sqrt(npts[P.curve_index])
        rc = a * (M.pred - P.y)
        Jc = a[:, None] * M.J
        vals = M.params.all_values()
        theta = np.array([vals[n] for n in M.free])
        b = _bounds_of(M.params, M.free)
        lo = np.array([b[n][0] for n in M.free])
        hi = np.array([b[n][1] for n in M.free])
        for label, ids in groups.items():
            test = np.isin(P.curve_index, ids)
            train = ~test & (P.w > 0)
            if not train.any():
                continue
            A = Jc[train]
            norms = np.linalg.norm(A, axis=0)
            norms[norms == 0] = 1.0
            dth, *_ = np.linalg.lstsq(A / norms, -rc[train], rcond=1e-6)
            dth = dth / norms
            dth = np.clip(theta + dth, lo, hi) - theta
            pred_g = M.pred + M.J @ dth
            for k in ids:
                sl = P.slices[k]
                c = P.curves[k]
                heldout[k] = nmad(c.true_stress_Pa, pred_g[sl], c.point_weight)
                pred_out[sl] = pred_g[sl]
    ok = np.isfinite(heldout)
    w = np.array([max(c.weight, 1e-12) for c in P.curves])
    score = set_score(heldout[ok], w[ok]) if ok.any() else float("nan")
    return {"cv_nmad": score, "per_curve": {P.curves[k].test_id: float(heldout[k]) for k in range(len(P.curves))},
            "groups": {k: [P.curves[i].test_id for i in v] for k, v in groups.items()}, "mode": mode,
            "failed": failed, "pred": pred_out}
