"""Residual vectors and Jacobians for the diagnostics.

The statistics work on the *relative, weighted residual* of every point,

    r_i = sqrt(w_c pw_i) (p_i - y_i) / s_c,       s_c = weighted mean |y| of curve c,        (P1)

(the per-point form of eq. 23's normalisation; w_c the curve weight, pw_i the point weight).  Points
with zero weight are not used (``Problem.rows``).  Their covariance is not assumed: ``noise.py``
learns it from the residuals.  ``Problem.path`` is the strain path of each curve (cumulative
|d strain|, equal to the strain for a monotonic curve), the coordinate of the correlated noise.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

import bcpmat
from bcpmat.errors import BcpError
from bcpmat.params import MaterialParameters
from fits.simulate import SimulationError, simulate_curve

__all__ = ["Problem", "ModelEval", "FEATURES", "DiagnosisError"]


class DiagnosisError(BcpError, RuntimeError):
    """The diagnosis cannot go on (a model that cannot run on a curve, ...); the message names it."""

#: residual-atlas features: (column, label)
FEATURES = (
    ("strain", "true strain"),
    ("eps_p", "plastic strain eps_p"),
    ("log10_rate", "log10 strain rate [1/s]"),
    ("temperature_K", "temperature [K]"),
    ("dT_K", "adiabatic temperature rise [K]"),
    ("plastic_work_MJ", "plastic work [MJ/m3]"),
    ("pressure_MPa", "pressure [MPa]"),
    ("chain_ratio_N", "chain stretch / locking, network N"),
    ("chain_ratio_I", "chain stretch / locking, network I"),
)


class Problem:
    """A test set prepared for the diagnostics (curves flattened into one point vector)."""

    def __init__(self, testset, n_steps: int | None = None):
        self.testset = testset
        self.curves = list(testset)
        self.n_steps = None if n_steps is None else int(n_steps)
        idx, wts, y, scale, path = [], [], [], [], []
        for k, c in enumerate(self.curves):
            pw = c.point_weight if c.point_weight is not None else np.ones(c.true_stress_Pa.size)
            s = np.sum(pw * np.abs(c.true_stress_Pa)) / max(np.sum(pw), 1e-300)
            idx.append(np.full(c.true_stress_Pa.size, k))
            wts.append(np.sqrt(max(c.weight, 0.0) * pw))
            y.append(c.true_stress_Pa)
            scale.append(np.full(c.true_stress_Pa.size, s))
            path.append(c.strain_path())
        self.curve_index = np.concatenate(idx)
        self.w = np.concatenate(wts)
        self.y = np.concatenate(y)
        self.scale = np.concatenate(scale)
        self.path = path
        self.slices = []
        o = 0
        for c in self.curves:
            self.slices.append(slice(o, o + c.true_stress_Pa.size))
            o += c.true_stress_Pa.size
        self.n = o
        #: the points the statistics use (positive weight)
        self.rows = self.w > 0

    # ------------------------------------------------------------------ evaluation
    def simulate(self, params: MaterialParameters, frames: bool = False):
        """Concatenated predicted stress [Pa] (NaN where a curve failed) and, optionally, the per-point
        feature table of the driver runs."""
        mat = bcpmat.Material(params)
        pred = np.full(self.n, np.nan)
        feats = {k: np.full(self.n, np.nan) for k, _ in FEATURES} if frames else None
        errors = {}
        for c, sl in zip(self.curves, self.slices):
            try:
                sim = simulate_curve(mat, c) if self.n_steps is None else simulate_curve(mat, c, self.n_steps)
            except SimulationError as exc:
                errors[c.test_id] = str(exc)
                continue
            pred[sl] = sim.stress_Pa
            if frames:
                df = sim.frame
                if c.time_s is not None or c.signed:
                    x, xp = c.path_time_s(), df["time_s"].to_numpy()
                else:
                    x, xp = c.true_strain, df["true_strain_mag"].to_numpy()
                ip = lambda col: np.interp(x, xp, df[col].to_numpy())  # noqa: E731
                feats["strain"][sl] = c.true_strain
                feats["eps_p"][sl] = ip("eps_p")
                feats["log10_rate"][sl] = math.log10(c.strain_rate_1_per_s)
                feats["temperature_K"][sl] = ip("temperature_K")
                feats["dT_K"][sl] = ip("temperature_K") - c.temperature_K
                feats["plastic_work_MJ"][sl] = ip("plastic_work_J_per_m3") / 1e6
                feats["pressure_MPa"][sl] = ip("pressure_MPa")
                feats["chain_ratio_N"][sl] = ip("chain_ratio_N")
                feats["chain_ratio_I"][sl] = ip("chain_ratio_I")
        return (pred, errors, feats) if frames else (pred, errors)

    def relres(self, pred: np.ndarray) -> np.ndarray:
        """Relative weighted residual r (see module docstring); NaN where ``pred`` is NaN (a curve the
        model could not run: callers check, see :func:`fits.diagnostics.confirm.evaluate_model`)."""
        return self.w * (pred - self.y) / self.scale

    def jacobian(self, params: MaterialParameters, free, base_pred=None, rel_step: float = 1e-3, bounds=None):
        """Forward-difference d pred / d theta_j [Pa per unit] for the free parameters (steps into the
        feasible side of ``bounds``; where the model cannot run one step away, or the step leaves the
        parameter's physical range, the other side).

        Raises :class:`DiagnosisError` naming the parameter and the curve when neither side runs:
        a failed simulation is never turned into a zero sensitivity."""
        if base_pred is None:
            base_pred, errors = self.simulate(params)
            if errors:
                raise DiagnosisError(f"model {params.name!r} fails on " + "; ".join(f"{k}: {v}" for k, v in errors.items()))
        vals = params.all_values()
        J = np.zeros((self.n, len(free)))

        def run(name, value):
            try:
                return self.simulate(params.replace(**{name: value}))
            except BcpError as exc:   # outside the parameter's physical range (a refit at its bound)
                return None, {"parameter": str(exc)}

        for j, name in enumerate(free):
            v = vals[name]
            h = rel_step * max(abs(v), 1e-8)
            if bounds and name in bounds and v + h > bounds[name][1]:
                h = -h
            p2, err = run(name, v + h)
            if err:
                h = -h
                p2, err2 = run(name, v + h)
                if err2:
                    raise DiagnosisError(
                        f"sensitivity to {name} = {v:.6g} of model {params.name!r}: the model fails at "
                        f"{name} = {v - h:.6g} and at {v + h:.6g} (" + "; ".join(f"{k}: {e}" for k, e in err2.items()) + ")")
            J[:, j] = (p2 - base_pred) / h
        return J

    def nmad_table(self, pred):
        from fits.objective import nmad

        out = []
        for c, sl in zip(self.curves, self.slices):
            p = pred[sl]
            out.append(nmad(c.true_stress_Pa, p, c.point_weight) if np.all(np.isfinite(p)) else float("nan"))
        return np.array(out)

    def set_nmad(self, pred) -> float:
        from fits.objective import set_score

        return set_score(self.nmad_table(pred), [c.weight for c in self.curves])

    def groups(self, by: str = "condition") -> dict[str, list[int]]:
        """Cross-validation groups (curve indices): by test condition, by nominal rate or by test.

        ``condition``: mode, thermal condition, nominal rate (0.1 decade) and temperature (1 K) - the
        specimens of a replicate group always together, under its first curve's condition;
        ``rate``: nominal rate rounded to 0.1 decade; ``test``: one curve each."""
        if by == "test":
            return {c.test_id: [k] for k, c in enumerate(self.curves)}
        if by not in ("rate", "condition"):
            raise ValueError(f"unknown cross-validation grouping {by!r}; expected 'condition', 'rate' or 'test'")
        g: dict[str, list[int]] = {}
        first_of_replicates: dict[str, str] = {}
        for k, c in enumerate(self.curves):
            label = f"{10 ** round(math.log10(c.strain_rate_1_per_s), 1):.3g} 1/s"
            if by == "condition":
                label = f"{c.mode} {label} {c.temperature_K:.0f} K {c.thermal}"
                if c.replicate_group:
                    label = first_of_replicates.setdefault(c.replicate_group, label)
            g.setdefault(label, []).append(k)
        return g


@dataclass
class ModelEval:
    """A fitted model evaluated on a Problem: predictions, relative residual, Jacobian."""

    name: str
    params: MaterialParameters
    free: list
    pred: np.ndarray
    r: np.ndarray
    J: np.ndarray                  #: d pred / d theta [Pa per unit], free parameters
    train_nmad: float
    errors: dict = field(default_factory=dict)
    fit_info: dict = field(default_factory=dict)

    @property
    def n_params(self) -> int:
        return len(self.free)

    def interior(self, tol: float = 1e-3) -> np.ndarray:
        """Mask over ``free``: True for a parameter not at a bound of its fit (within ``tol`` of the
        bound's span)."""
        b = self.fit_info.get("bounds") or {}
        vals = self.params.all_values()
        keep = []
        for n in self.free:
            lo, hi = b.get(n, (-np.inf, np.inf))
            span = hi - lo
            at = np.isfinite(span) and (vals[n] - lo < tol * span or hi - vals[n] < tol * span)
            keep.append(not at)
        return np.array(keep, dtype=bool)

    def interior_J(self, tol: float = 1e-3) -> np.ndarray:
        """J without the columns of parameters at a bound of their fit (a parameter pushed to its bound
        is held there: an unconstrained Gauss-Newton step past the bound would fake a better fit)."""
        return self.J[:, self.interior(tol)] if self.J.size else self.J
