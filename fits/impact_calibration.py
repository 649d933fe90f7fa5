"""Impact-based material calibration: the paper's first calibration step (section 4.1), whose model
is a launch/impact simulation instead of a material-point curve.

Targets are scalar outputs per experiment of an impact test set (``fits.impact_testset``,
``docs/data.md`` section 6): R_D in free flight after the launch, the post-impact R_D (eq. 21),
the coefficient of restitution e (eq. 22), the contact diameter D_c, the post-impact height H and
width W, and optionally a digitised post-impact profile compared point by point.  Each target
``k`` of experiment ``i`` gives the residual ``sqrt(w_i w_k) (p - y) / sigma`` with its
uncertainty ``sigma`` (column ``*_std`` or :data:`TARGET_KINDS`' default); a profile gives one
residual per point, scaled by ``1/sqrt(n)`` so that a profile counts as one measurement.  lmfit
minimises the sum of squares (smooth); NMAD (eq. 23, ``fits.objective.nmad``) is reported per
target kind over the experiments, as the paper does for its R_D and e vectors.

Combined objective: with a curve test set (SHPB / quasi-static), the curve residuals of
``fits.calibrate`` (``fits.objective.curve_residual``: each curve by its weight, relative to its
mean stress) divided by ``curve_std`` join the vector, so that one curve counts as one measurement
whose relative uncertainty is ``curve_std``.

The model of each experiment (:class:`ImpactModel`, per row ``simulate``):

* ``launch`` (default, the paper's way): the alpha-LIPIT launch
  (``impact.launch_runs.run_launch_case``) to the measured velocity, flight, impact of the launched
  particle (``impact.launch.impact_after_launch``, ``impact.runs.run_impact_case``).  The ball
  velocity of each experiment is cached across evaluations and passed as the first guess of the
  root search (``impact.launch.find_ball_velocity``): the terminal velocity for a given ball
  velocity hardly depends on the particle material, so one launch per evaluation usually suffices
  (the search runs again only when the terminal velocity leaves the tolerance ``ball_tol``).  The
  remaining difference (< ``ball_tol``) between launched and measured velocity is removed by a
  rigid translation of the launched particle along the axis before the impact, so every impact
  runs at exactly the measured velocity and the objective does not jump when the search re-runs.
* ``sphere``: an undeformed, stress-free sphere hits at the measured velocity
  (``impact.runs.run_impact_case``).

The simulations of one evaluation run in parallel on any ``concurrent.futures`` executor (a
``bcpmat.pool.process_pool``, a Dask ``distributed.Client.get_executor()``); the best parameters so
far and the ball-velocity cache are checkpointed after every improvement (``resume=True``).
"""
from __future__ import annotations

import json
import math
import time
from concurrent.futures import Executor
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Mapping, Sequence

import lmfit
import numpy as np
import pandas as pd

from bcpmat.jsonable import write_json
from bcpmat.errors import BcpError
from bcpmat.params import MaterialParameters, ParameterError
from bcpmat.pool import OwnedPool
from fits.adhesion import SearchSettings
from fits.calibrate import FAIL_RESIDUAL, Calibration, CalibrationError, default_bounds, evaluate, parameter_warnings
from fits.impact_testset import ImpactTarget, ImpactTestSet
from fits.objective import curve_residual, nmad

__all__ = ["TargetKind", "TARGET_KINDS", "ImpactModel", "simulate_experiment", "ImpactCalibration",
           "ImpactFitResult", "sensitivities", "synthetic_experiments"]


# ----------------------------------------------------------------------------- targets
@dataclass(frozen=True)
class TargetKind:
    """One kind of scalar impact target: the :class:`~fits.impact_testset.ImpactTarget` fields of
    its value and uncertainty, the simulated output it is compared with, the default uncertainty
    (absolute, or relative to the measured value when ``relative``), and its report unit."""

    name: str
    value_field: str
    std_field: str
    default_std: float
    relative: bool
    unit: str
    scale: float          #: SI -> report unit
    doc: str


#: the scalar targets, in report order (defaults: e as ``fits.adhesion.SearchSettings.e_std``;
#: R_D the paper's +-0.02 at 400 m/s; lengths 2 % (H, W: SEM side views) and 5 % (D_c))
TARGET_KINDS = {k.name: k for k in (
    TargetKind("R_D_flight", "R_D_flight", "R_D_flight_std", 0.02, False, "-", 1.0, "R_D in free flight, eq. 21"),
    TargetKind("R_D", "R_D", "R_D_std", 0.02, False, "-", 1.0, "post-impact R_D = 1 - H/W, eq. 21"),
    TargetKind("e", "e", "e_std", SearchSettings().e_std, False, "-", 1.0, "coefficient of restitution, eq. 22"),
    TargetKind("D_c", "D_c", "D_c_std", 0.05, True, "µm", 1e6, "contact diameter (maximum over the impact)"),
    TargetKind("height", "height", "height_std", 0.02, True, "µm", 1e6, "post-impact height H"),
    TargetKind("width", "width", "width_std", 0.02, True, "µm", 1e6, "post-impact width W"),
)}
#: default uncertainty of a profile point, relative to the profile's mean height
PROFILE_DEFAULT_STD = 0.02


@dataclass(frozen=True)
class ImpactModel:
    """How each experiment is simulated (SI units).

    ``simulate``: ``"launch"`` (launch + flight + impact) or ``"sphere"``; a row's ``simulate``
    column overrides it.  ``diameter`` and ``temperature`` apply where the row gives none.
    ``adhesion``: None (frictional contact, the material step of the paper) or an adhesion spec
    for ``impact.models.make_adhesion`` (a preset name, a file path).  ``ball_tol``: relative
    tolerance of the launched terminal velocity (the ball-velocity search)."""

    simulate: str = "launch"
    divisions: int = 60
    diameter: float = 16.4e-6
    temperature: float = 293.0
    friction: float | None = None
    adhesion: str | None = None
    max_time_ns: float = 400.0
    launch_max_time_ns: float = 800.0
    ball_tol: float = 0.005

    def __post_init__(self):
        if self.simulate not in ("launch", "sphere"):
            raise CalibrationError(f"simulate must be 'launch' or 'sphere', got {self.simulate!r}")
        if not (isinstance(self.divisions, int) and self.divisions >= 8):
            raise CalibrationError(f"divisions must be an integer >= 8, got {self.divisions!r}")
        for name in ("diameter", "temperature", "max_time_ns", "launch_max_time_ns", "ball_tol"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise CalibrationError(f"{name} must be a positive number, got {v!r}")


# ----------------------------------------------------------------------------- one simulation
def _material(pdict):
    from impact.materials import BCPMaterial  # noqa: PLC0415
    return BCPMaterial(MaterialParameters.from_dict(pdict))


def _match_velocity(sim, velocity):
    """Translate the launched particle rigidly along the axis so that its centre of mass moves at
    exactly ``velocity`` towards the substrate (the launch reached it within ``ball_tol``)."""
    blk = sim.blocks[sim.body_index("particle")]
    ns, es = slice(blk.n0, blk.n1), slice(blk.e0, blk.e1)
    v = sim.v_full[ns].copy()
    m = sim.mass[ns]
    v[:, 1] += -velocity - float(np.sum(m * v[:, 1]) / m.sum())
    sim.set_body_state("particle", x=sim.x[ns].copy(), v=v, state=blk.state.copy(), theta=sim.theta[es].copy(),
                       sigma=sim.sigma[es].copy(), eps_p=sim.eps_p[es].copy(),
                       plastic_work=sim.plastic_work[es].copy())


def _upper_profile(sim, r_query):
    """Height of the particle's upper surface above its lowest point at radii ``r_query`` [m]:
    the outer surface from its widest node to the top pole, linearly interpolated (beyond the
    simulated width: the height at the widest node)."""
    blk = sim.blocks[sim.body_index("particle")]
    x = sim.x[blk.n0:blk.n1]
    surf = x[np.asarray(blk.body.mesh.surface)]
    top = surf[int(np.argmax(surf[:, 0])):]
    order = np.argsort(top[:, 0], kind="stable")
    return np.interp(np.asarray(r_query, float), top[order, 0], top[order, 1] - x[:, 1].min())


def simulate_experiment(task: dict) -> dict:
    """Worker (picklable, module level): one experiment at one parameter set, plain numbers out.

    ``task``: ``test_id``, ``velocity`` [m/s], ``diameter`` [m], ``temperature`` [K], ``simulate``,
    ``params`` (``MaterialParameters.to_dict()``), ``model`` (``ImpactModel`` as a dict),
    ``ball_guess`` (cached ball velocity or None), ``profile_r`` (radii [m] or None).
    Returns the outputs (``e``, ``R_D``, ``R_D_flight``, ``D_c``, ``height``, ``width``,
    ``profile_z``), ``ball_velocity``, ``launches``, ``impacts``, ``wall_time_s``, and ``error``
    (a library error's message: the model cannot run at these parameters) or None."""
    from impact.defaults import DEFAULT_FRICTION  # noqa: PLC0415
    from impact.runs import run_impact_case  # noqa: PLC0415
    t0 = time.perf_counter()
    m = task["model"]
    v = float(task["velocity"])
    out = {"test_id": task["test_id"], "ball_velocity": task.get("ball_guess"), "launches": 0, "impacts": 0,
           "terminal_velocity": None, "R_D_flight": None, "error": None}
    friction = DEFAULT_FRICTION if m["friction"] is None else m["friction"]
    try:
        material = _material(task["params"])
        common = dict(diameter=task["diameter"], divisions=m["divisions"], material=material,
                      temperature=task["temperature"])
        if task["simulate"] == "launch":
            from impact.launch import impact_after_launch  # noqa: PLC0415
            from impact.launch_runs import run_launch_case  # noqa: PLC0415
            ls = run_launch_case(v, guess=task.get("ball_guess"), tol=m["ball_tol"], max_time_ns=m["launch_max_time_ns"],
                                 snapshot_every_ns=0, png=False, friction=friction, **common)
            out.update(ball_velocity=ls["ball_velocity_m_per_s"], terminal_velocity=ls["terminal_velocity_m_per_s"],
                       launches=len(ls["ball_search"]["launches"]), R_D_flight=float(ls["deformation_ratio"]),
                       launch_max_eps_p=ls["max_eps_p"])
            sim = impact_after_launch(ls.pop("_sim"), adhesion=m["adhesion"], friction=friction)
            _match_velocity(sim, v)
            s = run_impact_case(v, None, max_time_ns=m["max_time_ns"], snapshots=1, vtk=False, png=False, sim=sim)
        else:
            s = run_impact_case(v, None, max_time_ns=m["max_time_ns"], snapshots=1, vtk=False, png=False,
                                adhesion=m["adhesion"], friction=friction, **common)
        out["impacts"] = 1
        sim = s.pop("_sim")
        out["impact_velocity"] = -float(sim.history_arrays()["particle_vcm_z_m_per_s"][0])
        if s["outcome"] == "undecided":
            raise _Undecided(f"the impact at {v:g} m/s had not settled after {m['max_time_ns']:g} ns")
        out.update(e=0.0 if s["outcome"] == "bonded" else float(s["rebound_velocity_m_per_s"]) / v,
                   R_D=float(s["deformation_ratio"]), D_c=float(s["contact_diameter_m"]),
                   height=float(s["final_height_m"]), width=float(s["final_width_m"]), outcome=s["outcome"],
                   max_eps_p=float(s["max_eps_p"]))
        if task.get("profile_r") is not None:
            out["profile_z"] = _upper_profile(sim, task["profile_r"]).tolist()
    except BcpError as exc:   # the model cannot run at these trial parameters: a large residual
        out["error"] = f"{type(exc).__name__}: {' '.join(str(exc).split())}"
    out["wall_time_s"] = time.perf_counter() - t0
    return out


class _Undecided(BcpError, RuntimeError):
    """An impact whose outcome had not settled at the time cap."""


# ----------------------------------------------------------------------------- the calibration
def _target_rows(experiments, kinds, target_weights):
    """[(experiment, kind name, y, sigma, weight)] for every measured target of the chosen kinds."""
    rows = []
    for t in experiments:
        for name in kinds:
            if name == "profile":
                if t.profile is not None:
                    z = t.profile[:, 1]
                    sd = t.profile_std if t.profile_std is not None else PROFILE_DEFAULT_STD * float(np.mean(np.abs(z)))
                    rows.append((t, name, z, sd, t.weight * target_weights.get(name, 1.0)))
                continue
            k = TARGET_KINDS[name]
            y = getattr(t, k.value_field)
            if y is None or (name == "e" and t.bonded):
                continue
            sd = getattr(t, k.std_field)
            if sd is None:
                sd = k.default_std * (abs(y) if k.relative else 1.0)
            if not sd > 0:
                raise CalibrationError(f"experiment {t.test_id!r}: target {name} = {y!r} has no positive uncertainty "
                                       "(give the *_std column)")
            rows.append((t, name, y, float(sd), t.weight * target_weights.get(name, 1.0)))
    return rows


@dataclass
class ImpactFitResult:
    """Outcome of :meth:`ImpactCalibration.fit`."""

    params: MaterialParameters
    minimizer_result: lmfit.minimizer.MinimizerResult
    table: pd.DataFrame            #: per experiment and target: measured, std, simulated, z
    nmad: dict                     #: per target kind, NMAD (eq. 23) [%] over the experiments
    score: float                   #: weighted mean of the kinds' NMAD [%]
    nfev: int                      #: evaluations of the whole objective
    n_simulations: dict            #: {"launches": n, "impacts": n}
    elapsed_s: float
    free: list
    warnings: list = field(default_factory=list)
    curves: object = None          #: fits.calibrate.FitResult of the curve part (combined fit)
    ball_velocities: dict = field(default_factory=dict)
    model: dict = field(default_factory=dict)
    scale_covar: float = 1.0       #: factor applied to the covariance (reduced chi-square or 1)

    def parameter_table(self) -> pd.DataFrame:
        rows = []
        for name, p in self.minimizer_result.params.items():
            if p.vary or p.expr:
                rows.append({"parameter": name, "value": p.value, "stderr": p.stderr, "min": p.min, "max": p.max,
                             "start": float("nan") if p.init_value is None or p.expr else p.init_value})
        return pd.DataFrame(rows)

    def report(self) -> str:
        mr = self.minimizer_result
        lines = [f"# Impact-based calibration of {self.params.name}", "",
                 f"model: {self.model.get('simulate')} (divisions {self.model.get('divisions')}); "
                 f"{self.nfev} evaluations, {self.n_simulations['launches']} launches and "
                 f"{self.n_simulations['impacts']} impacts in {self.elapsed_s:.0f} s (method {mr.method}); "
                 f"chi-square {mr.chisqr:.4g}.", "",
                 "| parameter | start | fitted | std. error | bounds |", "|---|---|---|---|---|"]
        for _, r in self.parameter_table().iterrows():
            se = "-" if r["stderr"] is None or not np.isfinite(r["stderr"]) else f"{r['stderr']:.3g}"
            lines.append(f"| {r['parameter']} | {r['start']:.6g} | {r['value']:.6g} | {se} | "
                         f"[{r['min']:.4g}, {r['max']:.4g}] |")
        lines += ["", f"Standard errors: Jacobian at the optimum, covariance x {self.scale_covar:.3g} "
                  "(the reduced chi-square, or 1 with absolute uncertainties).", "",
                  "## NMAD per target (eq. 23, over the experiments)", "",
                  "| target | NMAD [%] |", "|---|---|"]
        lines += [f"| {k} | {v:.3f} |" for k, v in self.nmad.items()]
        lines += [f"| **weighted mean** | **{self.score:.3f}** |", "", "## Targets", "",
                  "| experiment | v [m/s] | target | unit | measured | std | simulated | z |", "|---|---|---|---|---|---|---|---|"]
        for _, r in self.table.iterrows():
            lines.append(f"| {r['test_id']} | {r['velocity_m_per_s']:g} | {r['target']} | {r['unit']} | "
                         f"{r['measured']:.5g} | {r['std']:.3g} | {r['simulated']:.5g} | {r['z']:+.2f} |")
        if self.curves is not None:
            lines += ["", f"## Curves (combined fit): set NMAD {self.curves.set_nmad:.2f} %", "",
                      self.curves.table[["test_id", "rate_1_per_s", "temperature_K", "nmad_percent"]].to_string(index=False)]
        if self.warnings:
            lines += ["", "## Warnings", ""] + [f"- {w}" for w in self.warnings]
        return "\n".join(lines) + "\n"

    def summary(self) -> dict:
        mr = self.minimizer_result
        return {"score_nmad_percent": self.score, "nmad_percent": self.nmad, "nfev": self.nfev,
                "n_simulations": self.n_simulations, "elapsed_s": self.elapsed_s, "method": mr.method,
                "success": bool(mr.success), "chisqr": float(mr.chisqr), "scale_covar": self.scale_covar,
                "parameters": {n: {"value": p.value, "stderr": p.stderr, "start": p.init_value, "expr": p.expr}
                               for n, p in mr.params.items() if p.vary or p.expr},
                "correlations": {n: dict(p.correl or {}) for n, p in mr.params.items() if p.vary},
                "warnings": self.warnings, "model": self.model, "ball_velocities_m_per_s": self.ball_velocities,
                "targets": self.table.to_dict(orient="records"),
                "curves_set_nmad_percent": None if self.curves is None else self.curves.set_nmad}

    def save(self, out, curve_testset=None) -> Path:
        """Write ``parameters.json`` (for drivers, ``bcp impact --material``), ``impact_fit_report.md``,
        ``impact_fit_summary.json``, ``impact_targets.csv`` (and the curve part's outputs in
        ``curves/`` for a combined fit)."""
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        self.params.to_json(out / "parameters.json")
        (out / "impact_fit_report.md").write_text(self.report())
        (out / "impact_fit_summary.json").write_text(json.dumps(self.summary(), indent=1, default=float))
        self.table.to_csv(out / "impact_targets.csv", index=False)
        if self.curves is not None:
            self.curves.save(out / "curves", curve_testset)
        return out


class ImpactCalibration:
    """Fit free parameters of ``start`` to the impact targets of ``experiments`` (and, for a combined
    fit, to the curves of ``curves``) at once; see the module docstring.

    Parameters
    ----------
    experiments : fits.impact_testset.ImpactTestSet
    start : MaterialParameters (start values, and the values of the fixed parameters)
    free : names of the parameters to vary
    model : ImpactModel
    targets : target kinds to use (names of :data:`TARGET_KINDS` and ``"profile"``); default: every
        kind some experiment measures.
    target_weights : {kind: weight} multiplying the experiments' weights
    bounds, expr : as :class:`fits.calibrate.Calibration` (default bounds
        :func:`fits.calibrate.default_bounds`)
    aux : {name: (start, lo, hi)} auxiliary fit parameters (always varied) that ``expr`` ties may
        use, e.g. the flow stress at an impact rate, ``{"S": (3.4e8, 1e8, 1e9)}`` with
        ``expr={"tau_hat": "S / 3e7**(1/m)"}``: a reparametrisation that straightens a curved
        valley of the objective (standard errors of tied parameters are propagated)
    curves : a :class:`fits.testset.TestSet` for the combined fit, or None
    curve_std : relative uncertainty that one curve as a whole stands for (its residual is divided by it)
    curve_weights : {test_id: weight} overriding the manifest weights
    executor, workers : a ``concurrent.futures.Executor`` (or ``workers`` > 1: a spawned process pool)
    checkpoint, resume : JSON file of the best parameters so far and of the ball-velocity cache
    progress : print a line every ``progress`` evaluations (0: silent)
    """

    def __init__(self, experiments: ImpactTestSet, start: MaterialParameters, free: Sequence[str], *,
                 model: ImpactModel = ImpactModel(), targets: Sequence[str] | None = None,
                 target_weights: Mapping[str, float] | None = None,
                 bounds: Mapping[str, tuple[float, float]] | None = None, expr: Mapping[str, str] | None = None,
                 aux: Mapping[str, tuple[float, float, float]] | None = None, curves=None, curve_std: float = 0.02, curve_weights: Mapping[str, float] | None = None,
                 n_steps: int = 400, executor: Executor | None = None, workers: int = 1,
                 checkpoint: str | Path | None = None, resume: bool = False, progress: int = 1, say=print):
        if not len(experiments):
            raise CalibrationError(f"impact test set {experiments.name!r} has no experiments")
        self.experiments = experiments
        self.start = start
        self.model = model
        allv = start.all_values()
        self.aux = {k: tuple(float(x) for x in v) for k, v in (aux or {}).items()}
        for name, (v0, lo, hi) in self.aux.items():
            if name in allv:
                raise CalibrationError(f"auxiliary parameter {name!r} has the name of a material parameter")
            if not lo <= v0 <= hi or not lo < hi:
                raise CalibrationError(f"auxiliary parameter {name!r}: need lo <= start <= hi and lo < hi, got {aux[name]!r}")
        self.free = list(free)
        if not self.free and not self.aux:
            raise CalibrationError("no free parameters")
        for name in self.free + list(bounds or {}) + list(expr or {}):
            if name not in allv:
                raise CalibrationError(f"parameter {name!r} is not a parameter of {start.name!r}; known: {', '.join(allv)}")
        self.bounds = dict(bounds or {})
        self.expr = dict(expr or {})
        self.varying = [n for n in self.free if n not in self.expr] + list(self.aux)
        known = list(TARGET_KINDS) + ["profile"]
        tw = dict(target_weights or {})
        for k, w in tw.items():
            if k not in known:
                raise CalibrationError(f"target weight for unknown target {k!r}; known: {', '.join(known)}")
            if not (w >= 0 and math.isfinite(w)):
                raise CalibrationError(f"weight of target {k!r} must be >= 0, got {w!r}")
        if targets is None:
            targets = known
        for k in targets:
            if k not in known:
                raise CalibrationError(f"unknown target {k!r}; known: {', '.join(known)}")
        self.rows = _target_rows(experiments, list(targets), tw)
        if not any(w > 0 for *_, w in self.rows):
            raise CalibrationError(f"impact test set {experiments.name!r} has no target of the kinds "
                                   f"{', '.join(targets)} with positive weight")
        self.kinds = [k for k in known if any(r[1] == k for r in self.rows)]
        if "R_D_flight" in self.kinds and any(self._simulate(r[0]) == "sphere" for r in self.rows
                                              if r[1] == "R_D_flight"):
            raise CalibrationError("R_D_flight targets need the launch model (simulate = launch), "
                                   "an undeformed sphere has no flight deformation")
        self.used = [t for t in experiments if any(r[0] is t for r in self.rows)]
        self.curve_cal = None
        if curves is not None:
            if not (curve_std > 0 and math.isfinite(curve_std)):
                raise CalibrationError(f"curve_std must be a positive number, got {curve_std!r}")
            # the curve part: fits.calibrate's own checks, weights and predictions
            self.curve_cal = Calibration(curves, start, self.free, bounds=self.bounds, weights=curve_weights,
                                         n_steps=n_steps)
        self.curve_std = float(curve_std)
        self._pool = OwnedPool(executor, workers)
        self.executor = self._pool.executor
        self.checkpoint = Path(checkpoint) if checkpoint else None
        self.resume = resume
        self.progress = int(progress)
        self.say = say or (lambda *a: None)
        self.ball_velocities: dict = {}
        self.nfev = 0
        self.n_launches = 0
        self.n_impacts = 0
        self.failures: dict = {}
        self.best = (math.inf, None)
        self._last = {}

    # ------------------------------------------------------------------ parameters
    def _simulate(self, t: ImpactTarget) -> str:
        return t.simulate or self.model.simulate

    def parameters(self) -> lmfit.Parameters:
        """lmfit parameters: the free ones bounded (``bounds`` or :func:`fits.calibrate.default_bounds`),
        the others fixed; from the checkpoint when resuming (values and ball velocities)."""
        allv = self.start.all_values()
        saved = self._saved()
        if saved:
            allv.update({k: v for k, v in saved.get("values", {}).items() if k in allv})
            self.ball_velocities.update(saved.get("ball_velocities", {}))
            self.say(f"resuming from {self.checkpoint} (cost {saved.get('cost')}, {saved.get('nfev')} evaluations)")
        p = lmfit.Parameters()
        for name, value in allv.items():
            if name in self.free and name not in self.expr:
                lo, hi = self.bounds.get(name) or default_bounds(self.start, name, value)
                if not lo < hi:
                    raise CalibrationError(f"bounds of {name!r} must satisfy lo < hi, got ({lo}, {hi})")
                p.add(name, value=min(max(value, lo), hi), min=lo, max=hi, vary=True)
            else:
                p.add(name, value=value, vary=False)
        for name, (v0, lo, hi) in self.aux.items():
            v = saved.get("values", {}).get(name, v0)
            p.add(name, value=min(max(v, lo), hi), min=lo, max=hi, vary=True)
        for name, e in self.expr.items():
            p[name].set(expr=e)
        return p

    def _saved(self) -> dict:
        if self.resume and self.checkpoint and self.checkpoint.is_file():
            return json.loads(self.checkpoint.read_text())
        return {}

    def material_parameters(self, lmparams) -> MaterialParameters:
        allv = self.start.all_values()
        return self.start.replace(**{k: lmparams[k].value for k in lmparams if k in allv})

    # ------------------------------------------------------------------ evaluation
    def tasks(self, params: MaterialParameters) -> list[dict]:
        """One :func:`simulate_experiment` task per experiment with targets."""
        pdict = params.to_dict()
        md = asdict(self.model)
        out = []
        for t in self.used:
            prof = any(r[0] is t and r[1] == "profile" for r in self.rows)
            out.append({"test_id": t.test_id, "velocity": t.velocity,
                        "diameter": t.diameter if t.diameter is not None else self.model.diameter,
                        "temperature": t.temperature if t.temperature is not None else self.model.temperature,
                        "simulate": self._simulate(t), "params": pdict, "model": md,
                        "ball_guess": self.ball_velocities.get(t.test_id),
                        "profile_r": t.profile[:, 0] if prof else None})
        return out

    def simulate(self, params: MaterialParameters) -> tuple[dict, dict | None]:
        """Outputs {test_id: simulate_experiment result} (and curve predictions for a combined fit),
        the impacts and the curves running together on the executor."""
        tasks = self.tasks(params)
        ex = self.executor
        futs = [ex.submit(simulate_experiment, t) for t in tasks] if ex is not None else None
        curves = evaluate(params, self.curve_cal.curves, ex, self.curve_cal.n_steps) if self.curve_cal else None
        results = [f.result() for f in futs] if futs is not None else [simulate_experiment(t) for t in tasks]
        outs = {}
        for r in results:
            outs[r["test_id"]] = r
            self.n_launches += r["launches"]
            self.n_impacts += r["impacts"]
            if r["error"] is None and r["ball_velocity"] is not None:
                self.ball_velocities[r["test_id"]] = r["ball_velocity"]
        return outs, curves

    def _impact_residuals(self, outs) -> np.ndarray:
        parts = []
        for t, kind, y, sd, w in self.rows:
            o = outs[t.test_id]
            if kind == "profile":
                n = y.size
                if o["error"] is not None:
                    parts.append(np.full(n, FAIL_RESIDUAL / math.sqrt(n)))
                else:
                    parts.append(math.sqrt(w / n) * (np.asarray(o["profile_z"]) - y) / sd)
            elif o["error"] is not None or o.get(kind) is None:
                parts.append(np.array([FAIL_RESIDUAL]))
            else:
                parts.append(np.array([math.sqrt(w) * (o[kind] - y) / sd]))
        return np.concatenate(parts)

    def _curve_residuals(self, curves) -> np.ndarray:
        preds, _ = curves
        parts = []
        for c in self.curve_cal.curves:
            y = c.true_stress_Pa
            if preds[c.test_id] is None:
                parts.append(np.full(y.size, FAIL_RESIDUAL / math.sqrt(y.size)))
            else:
                parts.append(curve_residual(y, preds[c.test_id], self.curve_cal.weights[c.test_id], c.point_weight)
                             / self.curve_std)
        return np.concatenate(parts)

    def residual(self, lmparams) -> np.ndarray:
        """The residual vector at ``lmparams`` (impact targets, then curves)."""
        try:
            params = self.material_parameters(lmparams)
        except ParameterError:
            return np.full(self._n_res(), FAIL_RESIDUAL)
        outs, curves = self.simulate(params)
        for tid, o in outs.items():
            if o["error"]:
                self.failures[tid] = o["error"]
        r = self._impact_residuals(outs)
        if curves is not None:
            r = np.concatenate([r, self._curve_residuals(curves)])
        self.nfev += 1
        cost = float(r @ r)
        key = tuple(lmparams[k].value for k in self.varying)
        self._last = {"key": key, "outs": outs, "curves": curves}
        if cost < self.best[0]:
            self.best = (cost, {k: lmparams[k].value for k in self.varying})
            self._write_checkpoint(cost)
        if self.progress and self.nfev % self.progress == 0:
            vals = ", ".join(f"{k} {lmparams[k].value:.5g}" for k in self.varying)
            self.say(f"  evaluation {self.nfev:4d}: cost {cost:.4e} (best {self.best[0]:.4e}) at {vals}; "
                     f"{self.n_launches} launches, {self.n_impacts} impacts so far")
        return r

    def _write_checkpoint(self, cost):
        if not self.checkpoint:
            return
        write_json(self.checkpoint, {"cost": cost, "nfev": self.nfev, "values": self.best[1],
                                     "ball_velocities": self.ball_velocities})

    def _n_res(self) -> int:
        n = sum(r[2].size if r[1] == "profile" else 1 for r in self.rows)
        return n + (sum(c.true_stress_Pa.size for c in self.curve_cal.curves) if self.curve_cal else 0)

    def n_measurements(self) -> int:
        """Independent measurements: one per scalar target, profile and curve (for the reduced chi-square)."""
        return len(self.rows) + (len(self.curve_cal.curves) if self.curve_cal else 0)

    # ------------------------------------------------------------------ fit
    def fit(self, method: str = "least_squares", scale_covar: bool = True, **kws) -> ImpactFitResult:
        """Run the optimiser (any lmfit method; ``least_squares`` by default with 1 % relative
        finite-difference steps and ftol = xtol = 1e-6: the FE outputs are smooth in the parameters
        down to steps of ~1e-4, but a simulation per residual makes scipy's 1e-8 too costly).  ``scale_covar``: scale
        the covariance by the reduced chi-square over :meth:`n_measurements` (False: the given
        uncertainties are taken as absolute)."""
        t0 = time.perf_counter()
        lmp = self.parameters()
        if method == "least_squares":
            kws.setdefault("x_scale", "jac")
            kws.setdefault("diff_step", 0.01)
            kws.setdefault("ftol", 1e-6)
            kws.setdefault("xtol", 1e-6)
        try:
            mres = lmfit.minimize(self.residual, lmp, method=method, scale_covar=False, **kws)
            factor = 1.0
            nfree = sum(1 for p in mres.params.values() if p.vary)
            dof = self.n_measurements() - nfree
            if scale_covar and dof > 0:
                factor = float(mres.chisqr) / dof
            if mres.covar is not None:
                _set_stderr(mres, mres.covar * factor)
            params = self.material_parameters(mres.params)
            res = self.summarise(params, mres, time.perf_counter() - t0)
            res.scale_covar = factor
        finally:
            self.executor = self._pool.release()
        return res

    def summarise(self, params: MaterialParameters, mres, elapsed: float = 0.0) -> ImpactFitResult:
        """Table of targets, NMAD per kind and warnings at ``params`` (re-uses the last evaluation
        when it was at these parameters)."""
        key = tuple(mres.params[k].value for k in self.varying)
        if self._last.get("key") == key:
            outs, curves = self._last["outs"], self._last["curves"]
        else:
            outs, curves = self.simulate(params)
        rows = []
        for t, kind, y, sd, w in self.rows:
            o = outs[t.test_id]
            k = TARGET_KINDS.get(kind)
            scale = k.scale if k else 1e6
            if kind == "profile":
                p = np.asarray(o.get("profile_z") or np.full(y.size, np.nan))
                rows.append({"test_id": t.test_id, "velocity_m_per_s": t.velocity, "target": "profile",
                             "unit": "µm", "measured": float(np.mean(y)) * scale, "std": sd * scale,
                             "simulated": float(np.mean(p)) * scale,
                             "z": float(np.sqrt(np.mean(((p - y) / sd) ** 2))), "weight": w,
                             "nmad_percent": nmad(y, p) if np.all(np.isfinite(p)) else float("nan"),
                             "error": o["error"] or ""})
                continue
            p = o.get(kind) if o["error"] is None else None
            rows.append({"test_id": t.test_id, "velocity_m_per_s": t.velocity, "target": kind, "unit": k.unit,
                         "measured": y * scale, "std": sd * scale,
                         "simulated": float("nan") if p is None else p * scale,
                         "z": float("nan") if p is None else (p - y) / sd, "weight": w, "nmad_percent": float("nan"),
                         "error": o["error"] or ""})
        table = pd.DataFrame(rows)
        per_kind, kw = {}, {}
        for kind in self.kinds:
            sub = table[(table["target"] == kind) & table["simulated"].notna()]
            if sub.empty:
                continue
            if kind == "profile":
                per_kind[kind] = float(np.average(sub["nmad_percent"], weights=np.maximum(sub["weight"], 1e-300)))
            else:
                per_kind[kind] = nmad(sub["measured"].to_numpy(), sub["simulated"].to_numpy(), sub["weight"].to_numpy())
            kw[kind] = float(sub["weight"].sum())
        score = float(sum(per_kind[k] * kw[k] for k in per_kind) / sum(kw.values())) if kw else float("nan")
        curve_res = None
        if self.curve_cal is not None:
            curve_res = self.curve_cal.summarise(params, mres, elapsed)
        warnings = parameter_warnings(mres, "targets") + [f"experiment {tid}: the model failed during the fit: {msg}"
                                      for tid, msg in self.failures.items()]
        if curve_res is not None:
            warnings += [w for w in curve_res.warnings if w.startswith("curve ")]
        return ImpactFitResult(params, mres, table, per_kind, score, self.nfev,
                               {"launches": self.n_launches, "impacts": self.n_impacts}, elapsed, self.free,
                               warnings, curve_res, dict(self.ball_velocities), asdict(self.model))


def _set_stderr(mres, cov):
    """Standard errors and correlations of the varied parameters from ``cov``, and of the tied
    (``expr``) ones by linear propagation (central differences of the expression, 1e-4 of each
    varied parameter's standard error)."""
    names = [n for n, p in mres.params.items() if p.vary]
    sd = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    for i, a in enumerate(names):
        p = mres.params[a]
        p.stderr = float(sd[i])
        p.correl = {b: float(cov[i, j] / (sd[i] * sd[j])) if sd[i] > 0 and sd[j] > 0 else float("nan")
                    for j, b in enumerate(names) if j != i}
    mres.covar = cov
    tied = [n for n, p in mres.params.items() if p.expr]
    if not tied:
        return
    grad = np.zeros((len(tied), len(names)))
    for j, a in enumerate(names):
        h = 1e-4 * (sd[j] if sd[j] > 0 else max(abs(mres.params[a].value), 1e-12))
        vals = []
        for sgn in (1, -1):
            q = mres.params.copy()
            q[a].set(value=mres.params[a].value + sgn * h)
            q.update_constraints()
            vals.append([q[t].value for t in tied])
        grad[:, j] = (np.array(vals[0]) - np.array(vals[1])) / (2 * h)
    tcov = grad @ cov @ grad.T
    for i, t in enumerate(tied):
        mres.params[t].stderr = float(np.sqrt(max(tcov[i, i], 0.0)))


# ----------------------------------------------------------------------------- studies
def _run(tasks, executor):
    return list(executor.map(simulate_experiment, tasks)) if executor is not None else [simulate_experiment(t) for t in tasks]


def _base_task(t: ImpactTarget, params, model: ImpactModel, profile_r=None, ball_guess=None):
    return {"test_id": t.test_id, "velocity": t.velocity,
            "diameter": t.diameter if t.diameter is not None else model.diameter,
            "temperature": t.temperature if t.temperature is not None else model.temperature,
            "simulate": t.simulate or model.simulate, "params": params.to_dict(), "model": asdict(model),
            "ball_guess": ball_guess, "profile_r": profile_r}


def sensitivities(experiments, params: MaterialParameters, names: Sequence[str], model: ImpactModel = ImpactModel(),
                  rel_step: float = 0.05, executor: Executor | None = None) -> pd.DataFrame:
    """d output / d ln(parameter) of every experiment's outputs by central differences in
    ln(parameter) (steps ``exp(+-rel_step)``), with the output's value and the derivative relative
    to it.  ``experiments``: an ImpactTestSet or a list of ImpactTarget (only velocity, diameter,
    temperature, simulate are used).  Costs ``1 + 2 len(names)`` simulations per experiment."""
    exps = list(experiments)
    allv = params.all_values()
    for n in names:
        if n not in allv:
            raise CalibrationError(f"parameter {n!r} is not a parameter of {params.name!r}")
    sets = [("base", params)]
    for n in names:
        for sgn in (+1, -1):
            sets.append(((n, sgn), params.replace(**{n: allv[n] * math.exp(sgn * rel_step)})))
    base = _run([_base_task(t, params, model) for t in exps], executor)
    guess = {r["test_id"]: r["ball_velocity"] for r in base}
    tasks = [_base_task(t, p, model, ball_guess=guess[t.test_id]) for _, p in sets[1:] for t in exps]
    res = _run(tasks, executor)
    by = {(label, r["test_id"]): r for (label, _), chunk in zip(sets[1:], _chunks(res, len(exps))) for r in chunk}
    rows = []
    for t, b in zip(exps, base):
        for kind in TARGET_KINDS:
            y0 = b.get(kind)
            if y0 is None:
                continue
            for n in names:
                hi, lo = by[((n, 1), t.test_id)].get(kind), by[((n, -1), t.test_id)].get(kind)
                d = (hi - lo) / (2 * rel_step) if hi is not None and lo is not None else float("nan")
                rows.append({"test_id": t.test_id, "velocity_m_per_s": t.velocity, "target": kind, "value": y0,
                             "parameter": n, "d_dlnp": d, "relative": d / y0 if y0 else float("nan")})
    return pd.DataFrame(rows)


def _chunks(seq, n):
    return [seq[i:i + n] for i in range(0, len(seq), n)]


def synthetic_experiments(params: MaterialParameters, velocities: Sequence[float], model: ImpactModel = ImpactModel(),
                          *, std: Mapping[str, float] | None = None, seed: int = 0, name: str = "synthetic",
                          executor: Executor | None = None) -> tuple[ImpactTestSet, list[dict]]:
    """Impact experiments simulated with ``params`` at ``velocities`` (rebounds, region I), every
    scalar output a target with Gaussian scatter: ``std`` {kind: uncertainty} (absolute, or
    relative to the value for the kinds whose default is relative; default :data:`TARGET_KINDS`'),
    drawn with ``seed``; the post-impact R_D is computed from the scattered H and W (as it is
    measured), its uncertainty propagated from theirs (so it duplicates H and W: fit either).
    Returns the test set (uncertainty columns filled) and the clean outputs."""
    rng = np.random.default_rng(seed)
    std = dict(std or {})
    for k in std:
        if k not in TARGET_KINDS:
            raise CalibrationError(f"std given for unknown target {k!r}")
    probes = [ImpactTarget(f"v{v:g}", float(v), None, False, "I") for v in velocities]
    clean = _run([_base_task(t, params, model) for t in probes], executor)
    targets = []
    for t, c in zip(probes, clean):
        if c["error"]:
            raise CalibrationError(f"synthetic experiment at {t.velocity:g} m/s: {c['error']}")
        vals = {}
        for kind, k in TARGET_KINDS.items():
            if c.get(kind) is None or kind == "R_D":
                continue
            s = std.get(kind, k.default_std)
            sd = s * abs(c[kind]) if k.relative else s
            vals[k.value_field] = float(c[kind] + rng.normal(0.0, sd))
            vals[k.std_field] = sd
        # the post-impact R_D is measured with H and W (eq. 21), not independently of them
        q = vals["height"] / vals["width"]
        vals["R_D"] = 1.0 - q
        vals["R_D_std"] = q * math.hypot(vals["height_std"] / vals["height"], vals["width_std"] / vals["width"])
        targets.append(replace(t, e=min(max(vals.pop("e"), 0.0), 1.0), bonded=False, source=f"synthetic: {params.name}",
                               **vals))
    return ImpactTestSet(name, None, targets), clean
