"""lmfit calibration of a bcpmat material against a whole test set.

All curves are fitted at once; each runs on its own path (``fits.simulate``).  Curve evaluations are
independent and go through any :class:`concurrent.futures.Executor` (a local process pool by
default when ``workers > 1``; a Dask ``distributed.Client.get_executor()`` works unchanged).

Example
-------
>>> cal = Calibration(load_testset("data/testsets/pmma_all"), start=params,
...                   free=["mu_I", "tau_hat", "m", "q"], bounds={"m": (2, 40)})
>>> res = cal.fit(method="least_squares")
>>> res.save("out/fit")        # parameters.json (loadable by drivers and impact), report, figures
"""
from __future__ import annotations

import json
import math
import time
import warnings
from concurrent.futures import Executor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Mapping, Sequence

import lmfit
import numpy as np
import pandas as pd

import bcpmat
from bcpmat.jsonable import write_json
from bcpmat.errors import BcpError
from bcpmat.pool import OwnedPool
from bcpmat.params import MaterialParameters
from fits.objective import curve_residual, nmad, rmse, set_score
from fits.simulate import SimulationError, simulate_curve

__all__ = ["Calibration", "FitResult", "CalibrationError", "default_bounds", "evaluate", "parameter_warnings"]

#: residual given to the optimiser for a curve the model cannot run (locking, ...): large, finite
FAIL_RESIDUAL = 10.0


class CalibrationError(BcpError, ValueError):
    """Bad calibration set-up (the message names the parameter or curve)."""


def default_bounds(params: MaterialParameters, name: str, value: float | None = None) -> tuple[float, float]:
    """Calibration bounds of parameter ``name`` of ``params`` (base or effect): its
    :meth:`bcpmat.params.ParameterSpec.fit_range` at ``value`` (default: its value in ``params``)."""
    try:
        spec = params.spec(name)
    except bcpmat.ParameterError as exc:
        raise CalibrationError(str(exc)) from None
    return spec.fit_range(params.all_values()[name] if value is None else value)


# ----------------------------------------------------------------------------- evaluation
def _material(pdict: dict) -> bcpmat.Material:
    params = MaterialParameters.from_dict(pdict)
    return bcpmat.Material(params)


def _simulate_task(task):
    """Worker entry point (picklable): (parameter dict, curve, n_steps) -> (test_id, stress or error)."""
    pdict, curve, n_steps = task
    try:
        sim = simulate_curve(_material(pdict), curve, n_steps)
        return curve.test_id, sim.stress_Pa, None
    except SimulationError as exc:
        return curve.test_id, None, str(exc)


def evaluate(params: MaterialParameters, curves, executor: Executor | None = None, n_steps: int = 400):
    """Predictions {test_id: stress_Pa or None} and errors {test_id: message} for ``curves``."""
    pdict = params.to_dict()
    tasks = [(pdict, c, n_steps) for c in curves]
    results = executor.map(_simulate_task, tasks) if executor is not None else map(_simulate_task, tasks)
    preds, errors = {}, {}
    for tid, stress, err in results:
        preds[tid] = stress
        if err:
            errors[tid] = err
    return preds, errors


# ----------------------------------------------------------------------------- results
@dataclass
class FitResult:
    """Outcome of :meth:`Calibration.fit`."""

    params: MaterialParameters
    minimizer_result: lmfit.minimizer.MinimizerResult
    table: pd.DataFrame                  #: per-curve NMAD [%], RMSE [MPa], weight, rate, temperature
    set_nmad: float                      #: weighted mean NMAD [%]
    nfev: int                            #: model evaluations of the whole set
    warnings: list[str] = field(default_factory=list)
    predictions: dict = field(default_factory=dict)
    elapsed_s: float = 0.0
    free: list[str] = field(default_factory=list)

    def parameter_table(self) -> pd.DataFrame:
        rows = []
        for name, p in self.minimizer_result.params.items():
            rows.append({"parameter": name, "value": p.value, "stderr": p.stderr, "vary": p.vary,
                         "min": p.min, "max": p.max, "expr": p.expr or ""})
        return pd.DataFrame(rows)

    def correlations(self) -> pd.DataFrame:
        names = [n for n, p in self.minimizer_result.params.items() if p.vary]
        c = pd.DataFrame(np.eye(len(names)), index=names, columns=names)
        for a in names:
            for b, v in (self.minimizer_result.params[a].correl or {}).items():
                if b in c.columns:
                    c.loc[a, b] = v
        return c

    def report(self) -> str:
        lines = [f"# Calibration of {self.params.name}", "",
                 f"set NMAD (weighted mean, eq. 23): **{self.set_nmad:.2f} %** over {len(self.table)} curves; "
                 f"{self.nfev} model evaluations of the set in {self.elapsed_s:.1f} s "
                 f"(method {self.minimizer_result.method}).", "", "## Parameters", "",
                 "| parameter | value | std. error | free | bounds |", "|---|---|---|---|---|"]
        for _, r in self.parameter_table().iterrows():
            se = "" if r["stderr"] is None or not np.isfinite(r["stderr"]) else f"{r['stderr']:.4g}"
            lines.append(f"| {r['parameter']} | {r['value']:.6g} | {se} | {'yes' if r['vary'] else 'no'} | "
                         f"[{r['min']:.4g}, {r['max']:.4g}] {r['expr']} |")
        lines += ["", "Standard errors come from the Jacobian at the optimum (lmfit, scaled by the reduced "
                  "chi-square); points on one curve are correlated, so treat them as lower bounds.", "",
                  "## Curves", "", self.table.to_markdown(index=False, floatfmt=".4g") if _has_tabulate()
                  else self.table.to_string(index=False), ""]
        if self.warnings:
            lines += ["## Warnings", ""] + [f"- {w}" for w in self.warnings] + [""]
        return "\n".join(lines)

    def save(self, out: str | Path, testset=None, figures: bool = True) -> Path:
        """Write ``parameters.json`` (loadable by drivers and ``bcp impact --material``),
        ``fit_report.md``, ``fit_summary.json``, ``curves_nmad.csv`` and figures."""
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        self.params.to_json(out / "parameters.json")
        (out / "fit_report.md").write_text(self.report())
        self.table.to_csv(out / "curves_nmad.csv", index=False)
        summary = {
            "set_nmad_percent": self.set_nmad, "nfev": self.nfev, "elapsed_s": self.elapsed_s,
            "method": self.minimizer_result.method, "success": bool(self.minimizer_result.success),
            "parameters": {n: {"value": p.value, "stderr": p.stderr, "vary": p.vary}
                           for n, p in self.minimizer_result.params.items()},
            "warnings": self.warnings,
            "curves": self.table.to_dict(orient="records"),
        }
        (out / "fit_summary.json").write_text(json.dumps(summary, indent=2, default=float))
        if figures and testset is not None:
            from fits.report import plot_fit

            plot_fit(testset, self.predictions, out / "fit_curves.png", title=f"{self.params.name}: "
                     f"set NMAD {self.set_nmad:.2f} %", params=self.params)
        return out


def _has_tabulate() -> bool:
    try:
        import tabulate  # noqa: F401
        return True
    except ImportError:
        return False


# ----------------------------------------------------------------------------- calibration
class Calibration:
    """Fit free parameters of ``start`` to every curve of ``testset`` at once.

    Parameters
    ----------
    testset : fits.testset.TestSet
    start : MaterialParameters
        start values (and the values of the fixed parameters).
    free : names of the parameters to vary (base or effect parameters).
    bounds : {name: (lo, hi)} overriding :func:`default_bounds`.
    expr : {name: lmfit expression} ties (e.g. ``{"kappa_N": "kappa_I * 0.0865"}``).
    weights : {test_id: weight} overriding the manifest weights.
    executor : a ``concurrent.futures.Executor`` for curve evaluations, or None; ``workers`` > 1
        creates a local process pool.
    checkpoint : path of a JSON file where the best parameters so far are saved after every
        improvement; ``resume=True`` starts from it if it exists.
    progress : print a line every ``progress`` evaluations (0: silent).
    """

    def __init__(self, testset, start: MaterialParameters, free: Sequence[str],
                 bounds: Mapping[str, tuple[float, float]] | None = None,
                 expr: Mapping[str, str] | None = None, weights: Mapping[str, float] | None = None,
                 executor: Executor | None = None, workers: int = 1, n_steps: int = 400,
                 checkpoint: str | Path | None = None, resume: bool = False, progress: int = 0):
        self.testset = testset
        self.curves = list(testset)
        if not self.curves:
            raise CalibrationError(f"test set {getattr(testset, 'name', '?')!r} has no curves")
        self.start = start
        self.n_steps = int(n_steps)
        allv = start.all_values()
        free = list(free)
        for name in free:
            if name not in allv:
                raise CalibrationError(f"free parameter {name!r} is not a parameter of {start.name!r}; "
                                       f"known: {', '.join(allv)}")
        self.free = free
        self.bounds = dict(bounds or {})
        for name in self.bounds:
            if name not in allv:
                raise CalibrationError(f"bounds given for unknown parameter {name!r}")
        self.expr = dict(expr or {})
        self.weights = {c.test_id: float(c.weight) for c in self.curves}
        for tid, w in (weights or {}).items():
            if tid not in self.weights:
                raise CalibrationError(f"weight given for unknown curve {tid!r}")
            if not (w >= 0 and math.isfinite(w)):
                raise CalibrationError(f"weight of curve {tid!r} must be >= 0, got {w!r}")
            self.weights[tid] = float(w)
        if not any(w > 0 for w in self.weights.values()):
            raise CalibrationError("all curve weights are zero")
        self._pool = OwnedPool(executor, workers)
        self.executor = self._pool.executor
        self.checkpoint = Path(checkpoint) if checkpoint else None
        self.resume = resume
        self.progress = int(progress)
        self.nfev = 0
        self.best = (math.inf, None)

    # ------------------------------------------------------------------ lmfit parameters
    def parameters(self) -> lmfit.Parameters:
        allv = self.start.all_values()
        if self.resume and self.checkpoint and self.checkpoint.is_file():
            saved = json.loads(self.checkpoint.read_text())
            allv.update({k: v for k, v in saved.get("values", {}).items() if k in allv})
            print(f"resuming from {self.checkpoint} (cost {saved.get('cost')}, {saved.get('nfev')} evaluations)")
        p = lmfit.Parameters()
        for name, value in allv.items():
            vary = name in self.free and name not in self.expr
            if vary:
                lo, hi = self.bounds.get(name) or default_bounds(self.start, name, value)
                if not lo < hi:
                    raise CalibrationError(f"bounds of {name!r} must satisfy lo < hi, got ({lo}, {hi})")
                value = min(max(value, lo), hi)
                p.add(name, value=value, min=lo, max=hi, vary=True)
            else:
                p.add(name, value=value, vary=False)
        for name, e in self.expr.items():
            if name not in p:
                raise CalibrationError(f"expr given for unknown parameter {name!r}")
            p[name].set(expr=e)
        return p

    def material_parameters(self, lmparams) -> MaterialParameters:
        vals = {k: lmparams[k].value for k in lmparams}
        return self.start.replace(**vals)

    # ------------------------------------------------------------------ residual
    def predict(self, params: MaterialParameters):
        return evaluate(params, self.curves, self.executor, self.n_steps)

    def residual(self, lmparams) -> np.ndarray:
        try:
            params = self.material_parameters(lmparams)
        except bcpmat.ParameterError:
            return np.full(self._n_res(), FAIL_RESIDUAL)
        preds, errors = self.predict(params)
        parts = []
        for c in self.curves:
            y = c.true_stress_Pa
            if preds[c.test_id] is None:
                parts.append(np.full(y.size, FAIL_RESIDUAL / math.sqrt(y.size)))
            else:
                parts.append(curve_residual(y, preds[c.test_id], self.weights[c.test_id], c.point_weight))
        r = np.concatenate(parts)
        self.nfev += 1
        cost = float(r @ r)
        if cost < self.best[0]:
            self.best = (cost, {k: lmparams[k].value for k in self.free})
            if self.checkpoint:
                write_json(self.checkpoint, {"cost": cost, "nfev": self.nfev, "values": self.best[1]})
        if self.progress and self.nfev % self.progress == 0:
            print(f"  evaluation {self.nfev:5d}: cost {cost:.4e} (best {self.best[0]:.4e})", flush=True)
        return r

    def _n_res(self) -> int:
        return sum(c.true_stress_Pa.size for c in self.curves)

    # ------------------------------------------------------------------ fit
    def fit(self, method: str = "least_squares", **kws) -> FitResult:
        """Run the optimiser (any lmfit method: ``least_squares``, ``leastsq``,
        ``differential_evolution``, ``nelder``, ...); returns a :class:`FitResult`."""
        t0 = time.perf_counter()
        lmp = self.parameters()
        if method in ("least_squares",):
            kws.setdefault("x_scale", "jac")
            kws.setdefault("diff_step", 1e-6)
        try:
            with warnings.catch_warnings():
                # lmfit takes the square root of a covariance diagonal that may be negative; the
                # parameter then has no standard error, which the fit's warnings say (parameter_warnings)
                warnings.filterwarnings("ignore", category=RuntimeWarning, module="lmfit")
                mres = lmfit.minimize(self.residual, lmp, method=method, **kws)
        finally:
            self.executor = self._pool.release()
        params = self.material_parameters(mres.params)
        return self.summarise(params, mres, time.perf_counter() - t0)

    def summarise(self, params: MaterialParameters, mres, elapsed: float = 0.0) -> FitResult:
        preds, errors = evaluate(params, self.curves, None, self.n_steps)
        rows = []
        for c in self.curves:
            p = preds[c.test_id]
            rows.append({
                "test_id": c.test_id, "mode": c.mode, "rate_1_per_s": c.strain_rate_1_per_s,
                "temperature_K": c.temperature_K, "weight": self.weights[c.test_id],
                "n_points": c.n_points,
                "nmad_percent": nmad(c.true_stress_Pa, p, c.point_weight) if p is not None else float("nan"),
                "rmse_MPa": rmse(c.true_stress_Pa, p, c.point_weight) / 1e6 if p is not None else float("nan"),
                "error": errors.get(c.test_id, ""),
            })
        table = pd.DataFrame(rows)
        ok = table["nmad_percent"].notna()
        score = set_score(table.loc[ok, "nmad_percent"], table.loc[ok, "weight"]) if ok.any() else float("nan")
        return FitResult(params, mres, table, score, self.nfev, _warnings(mres, errors), preds, elapsed, self.free)


def _warnings(mres, errors) -> list[str]:
    return parameter_warnings(mres, "curves") + [f"curve {tid}: the model failed at the optimum: {msg}"
                                                 for tid, msg in errors.items()]


def parameter_warnings(mres, data: str = "curves") -> list[str]:
    """What a user must know about fitted parameters (an lmfit ``MinimizerResult``): a parameter at
    (within 1e-3 of the range of) a bound, one without a standard error (singular Jacobian), pairs
    correlated above 0.95.  ``data`` names what was fitted, for the messages."""
    out = []
    for name, p in mres.params.items():
        if not p.vary:
            continue
        span = p.max - p.min
        if np.isfinite(span) and (p.value - p.min < 1e-3 * span or p.max - p.value < 1e-3 * span):
            which = "lower" if p.value - p.min < 1e-3 * span else "upper"
            out.append(f"parameter {name} = {p.value:.6g} is at its {which} bound [{p.min:.4g}, {p.max:.4g}]: "
                       "the data push it out of range (missing physics, or widen the bound)")
        if (p.stderr is None or not np.isfinite(p.stderr)) and mres.method in ("least_squares", "leastsq"):
            out.append(f"parameter {name}: no standard error (singular Jacobian: not identifiable from these {data})")
    seen = set()
    for name, p in mres.params.items():
        for other, v in (p.correl or {}).items():
            key = tuple(sorted((name, other)))
            if abs(v) > 0.95 and key not in seen:
                seen.add(key)
                out.append(f"parameters {key[0]} and {key[1]} are correlated ({v:+.3f}): the data hardly separate them")
    return out
