"""Calibration of the adhesion law G_c(T_s, delta_dot) = c1 + c2 T_s + c3 delta_dot (paper eq. 19,
Table 3) against measured impact outcomes: the second step of "fit the material first, then G_c"
(paper sections 4.1 and 5.2).

The paper's procedure, here automated:

1. For each measured rebound (regions I and III) find, by a bracketing root search on the impact
   simulation (``impact.runs.run_impact_case``), the *constant* G_c that reproduces its coefficient
   of restitution e, with delta_f of its region (0.54 µm in I, 2.86 µm in III; delta_c/delta_f and
   the other settings from the adhesion model given).  Record the interface temperature T_s and
   separation rate delta_dot of that simulation: the area-weighted means over the interface nodes
   at the moment their G_c is decided (``impact.cohesive``: the latch).
2. Fit eq. 19 per region to the (G_c, T_s, delta_dot) triples by lmfit (standard errors, R^2, the
   p-value of the regression's F test), printed like Table 3; the fitted law is written as an
   adhesion file that ``bcp impact`` and ``bcp sweep`` read.
3. Beyond the paper (default, ``direct=True``): c1-c3 of each region fitted *directly* to the
   measured e by lmfit, every residual an impact simulation with the per-node law itself, started
   from step 2.  The two-stage estimate is biased: the constant G_c that reproduces an impact is
   not the per-node law's mean (measured on synthetic data: 2-3 standard errors off); the direct
   fit is not.
4. For each bonded impact (region II) the paper used perfect bonding and an energy balance.  Here
   the bonding energy the interface must have held is the smallest constant G_c (delta_f of
   region I) with which the simulated particle stays bonded, found by bisection: below it the
   particle rebounds, so the interface held at least that much fracture energy per unit area.

Targets run in parallel on any ``concurrent.futures`` executor (a process pool, a Dask client's
executor); each writes ``DIR/targets/<test_id>.json`` when done, so an interrupted calibration
resumes without recomputing.
"""
from __future__ import annotations

import json
import math
import os
import time
from concurrent.futures import Executor
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from bcpmat.errors import BcpError, InputError
from bcpmat.jsonable import to_jsonable, write_json
from bcpmat.pool import process_pool

__all__ = ["AdhesionFitError", "SearchSettings", "find_gc", "required_gc", "fit_eq19", "direct_fit",
           "calibrate_adhesion", "format_table3"]


class AdhesionFitError(BcpError, RuntimeError):
    """The adhesion calibration cannot go on (the message names the target and why)."""


@dataclass(frozen=True)
class SearchSettings:
    """Tolerances of the root search on G_c: stop when |e - e_target| <= ``e_tol`` or the G_c bracket
    is narrower than ``rel_tol`` of its upper end; ``g_start`` is the first trial [J/m^2], doubled
    up to ``g_max`` to bracket; at most ``max_evals`` simulations per target.  ``e_std`` is the
    measurement uncertainty of e where the test set gives none (LIPIT rebound velocities scatter
    by a few per cent): a target's G_c uncertainty is e_std / |de/dG_c| and weights the eq. 19 fit."""

    e_tol: float = 0.001
    rel_tol: float = 0.01
    g_start: float = 20.0
    g_max: float = 5000.0
    max_evals: int = 16
    e_std: float = 0.01


def _constant_law(template, G, region):
    from impact.cohesive import AdhesionModel, Region  # noqa: PLC0415
    r = template.regions
    return AdhesionModel(regions={"I": Region(G, 0.0, 0.0, r["I"].delta_f), "III": Region(G, 0.0, 0.0, r["III"].delta_f)},
                         ratio=template.ratio, region_rule=region, bonding=template.bonding,
                         bond_pressure=template.bond_pressure, bond_temperature=template.bond_temperature,
                         name=f"constant G_c = {G:.4g} J/m^2 (region {region})")


def _simulate(target, G, region, template, model):
    return _simulate_law(target, _constant_law(template, G, region), model, G)


def _simulate_law(target, law, model, G=None):
    """One impact of ``target`` with the adhesion ``law``: e (0 when bonded), outcome, the interface
    conditions at the latch."""
    from impact.runs import run_impact_case  # noqa: PLC0415
    kw = dict(model)
    if target.diameter is not None:
        kw["diameter"] = target.diameter
    if target.temperature is not None:
        kw["temperature"] = target.temperature
    s = run_impact_case(target.velocity, None, adhesion=law, **kw)
    s.pop("_sim")
    bonded = s["outcome"] != "rebound"
    e = 0.0 if bonded else float(s["coefficient_of_restitution"])
    lat = s.get("interface_at_latch") or {}
    return {"G_c": G, "e": e, "outcome": s["outcome"], "T_s_K": lat.get("T_s_K"),
            "sep_rate_m_per_s": lat.get("sep_rate_m_per_s"), "wall_time_s": s["wall_time_s"],
            "contact_diameter_m": s.get("contact_diameter_m"), "deformation_ratio": s.get("deformation_ratio")}


def find_gc(target, template, model, settings=SearchSettings()) -> dict:
    """The constant G_c with which the simulated impact rebounds with the target's e (regions I/III).

    e(G_c) falls as G_c grows (more of the rebound energy goes into fracture) until the bond holds
    (e = 0): the search brackets e_target between G = 0 (frictional contact; if the target's e is
    above that, no adhesion can explain it: status ``e_above_no_adhesion``) and a doubling G_hi,
    then refines by regula falsi with bisection safeguards."""
    region = target.region
    evals = []

    def f(G):
        r = _simulate(target, G, region, template, model)
        evals.append(r)
        return r["e"] - target.e

    t0 = time.perf_counter()
    out = {"test_id": target.test_id, "velocity_m_per_s": target.velocity, "e_target": target.e, "region": region}
    f0 = f(0.0)
    if f0 < -settings.e_tol:
        out.update(status="e_above_no_adhesion", G_c=0.0, e=evals[-1]["e"],
                   note=f"the simulated rebound without adhesion (e = {evals[-1]['e']:.4f}) is below the target "
                        f"e = {target.e:.4f}: no G_c >= 0 reproduces it (recalibrate the material first)")
        return _finish(out, evals, t0)
    if abs(f0) <= settings.e_tol:
        out.update(status="ok", G_c=0.0, e=evals[-1]["e"], **_interface(evals[-1]))
        return _finish(out, evals, t0)
    lo, flo = 0.0, f0
    hi = settings.g_start
    fhi = f(hi)
    while fhi > 0 and hi < settings.g_max and len(evals) < settings.max_evals:
        lo, flo = hi, fhi
        hi *= 2.0
        fhi = f(hi)
    if fhi > 0:
        out.update(status="not_bracketed", G_c=hi, e=evals[-1]["e"],
                   note=f"e stays above the target up to G_c = {hi:g} J/m^2")
        return _finish(out, evals, t0)
    best = min(evals, key=lambda r: abs(r["e"] - target.e))
    side = 0
    while len(evals) < settings.max_evals and (hi - lo) > settings.rel_tol * hi and abs(best["e"] - target.e) > settings.e_tol:
        # regula falsi on a function that may jump to e = 0 where the bond starts to hold (Illinois
        # weights, bisection when the interpolant leaves the middle of the bracket)
        g = hi - fhi * (hi - lo) / (fhi - flo) if fhi != flo else 0.5 * (lo + hi)
        if not (lo + 0.1 * (hi - lo) < g < hi - 0.1 * (hi - lo)) or evals[-1]["outcome"] != "rebound":
            g = 0.5 * (lo + hi)
        fg = f(g)
        if fg > 0:
            lo, flo = g, fg
            if side == -1:
                fhi *= 0.5
            side = -1
        else:
            hi, fhi = g, fg
            if side == 1:
                flo *= 0.5
            side = 1
        best = min(evals, key=lambda r: abs(r["e"] - target.e))
    ok = ((abs(best["e"] - target.e) <= settings.e_tol or (hi - lo) <= settings.rel_tol * hi)
          and best["outcome"] == "rebound")
    # sensitivity of e to G_c from the rebounding evaluations around the answer
    reb = sorted((r for r in evals if r["outcome"] == "rebound"), key=lambda r: abs(r["G_c"] - best["G_c"]))
    slope = None
    for r in reb[1:]:
        if r["G_c"] != best["G_c"]:
            slope = (r["e"] - best["e"]) / (r["G_c"] - best["G_c"])
            break
    e_std = target.e_std if target.e_std is not None else settings.e_std
    out.update(status="ok" if ok else "e_tolerance_not_met", G_c=best["G_c"], e=best["e"], **_interface(best),
               bracket_J_per_m2=[lo, hi], de_dG=slope,
               G_c_std=None if not slope else abs(e_std / slope))
    if not ok:
        out["note"] = (f"closest e = {best['e']:.4f} at G_c = {best['G_c']:.4g} J/m^2 (e jumps to the bonded state "
                       f"between {lo:.4g} and {hi:.4g} J/m^2)")
    return _finish(out, evals, t0)


def required_gc(target, template, model, settings=SearchSettings()) -> dict:
    """Region II: the smallest constant G_c (delta_f of region I) with which the simulated particle
    stays bonded (bisection between a rebounding and a bonding G_c to ``rel_tol``)."""
    evals = []
    t0 = time.perf_counter()

    def bonds(G):
        r = _simulate(target, G, "I", template, model)
        evals.append(r)
        return r["outcome"] == "bonded"

    out = {"test_id": target.test_id, "velocity_m_per_s": target.velocity, "e_target": target.e, "region": "II"}
    lo, hi = 0.0, settings.g_start
    if bonds(lo):
        out.update(status="ok", G_c=0.0, note="bonds without adhesion (friction alone holds it)")
        return _finish(out, evals, t0)
    while not bonds(hi):
        lo, hi = hi, 2 * hi
        if hi > settings.g_max or len(evals) >= settings.max_evals:
            out.update(status="not_bracketed", G_c=hi, note=f"still rebounds at G_c = {hi:g} J/m^2")
            return _finish(out, evals, t0)
    while hi - lo > settings.rel_tol * hi and len(evals) < settings.max_evals:
        mid = 0.5 * (lo + hi)
        if bonds(mid):
            hi = mid
        else:
            lo = mid
    holding = [r for r in evals if r["outcome"] == "bonded" and r["G_c"] == hi]
    out.update(status="ok", G_c=hi, bracket_J_per_m2=[lo, hi], **_interface(holding[-1] if holding else evals[-1]))
    return _finish(out, evals, t0)


def _law_task(task):
    """Worker of the direct fit: one target under a given law (dict) -> its e (0 when bonded)."""
    from impact.cohesive import AdhesionModel  # noqa: PLC0415
    target, law, model = task
    try:
        return _simulate_law(target, AdhesionModel.from_dict(law), model)["e"]
    except Exception:  # noqa: BLE001 - a law the simulation cannot run is a large residual
        return float("nan")


def _region_law(template, region, c):
    """``template`` with region ``region``'s eq. 19 coefficients ``c`` and that region fixed."""
    from impact.cohesive import AdhesionModel, Region  # noqa: PLC0415
    regs = dict(template.regions)
    old = regs[region]
    regs[region] = Region(float(c[0]), float(c[1]), float(c[2]), old.delta_f, old.T_range, old.rate_range)
    # c may be negative everywhere during the search: then the region has no adhesion
    try:
        return AdhesionModel(regions=regs, ratio=template.ratio, region_rule=region, bonding=template.bonding,
                             bond_pressure=template.bond_pressure, bond_temperature=template.bond_temperature,
                             gc_update=template.gc_update, latch_fraction=template.latch_fraction,
                             outside_range=template.outside_range, name=f"direct fit, region {region}").to_dict()
    except BcpError:
        regs[region] = Region(0.0, 0.0, 0.0, old.delta_f)
        return AdhesionModel(regions=regs, ratio=template.ratio, region_rule=region, name="direct fit").to_dict()


def direct_fit(targets, region, template, model, start: dict, executor=None, max_nfev=40, e_std=0.01,
               progress=None) -> dict:
    """Fit c1-c3 of one region directly to the measured e of its rebounds: lmfit ``least_squares``
    on (e_sim(c) - e) / e_std, where e_sim runs each impact with the per-node law G_c(T_s, delta_dot)
    itself (the way ``bcp impact`` and ``bcp sweep`` use it), started from the two-stage estimate.
    Removes the bias of the two-stage procedure, whose constant G_c per simulation is not the
    per-node law it is regressed into (``docs/calibration.md``)."""
    import lmfit  # noqa: PLC0415
    ts = [t for t in targets if t.region == region and not t.bonded and t.e is not None]
    out = {"n": len(ts), "method": "direct"}
    if len(ts) < 3 or start.get("c1") is None:
        out["note"] = f"{len(ts)} rebounds in region {region} (or no two-stage start): no direct fit"
        return out
    sig = np.array([t.e_std if t.e_std is not None else e_std for t in ts])
    e_meas = np.array([t.e for t in ts])
    p = lmfit.Parameters()
    for k in ("c1", "c2", "c3"):
        p.add(k, value=start[k])
    calls = []

    def resid(pp):
        law = _region_law(template, region, [pp["c1"].value, pp["c2"].value, pp["c3"].value])
        tasks = [(t, law, model) for t in ts]
        e = np.array(list(executor.map(_law_task, tasks) if executor is not None else map(_law_task, tasks)))
        r = np.where(np.isfinite(e), (e - e_meas) / sig, 1e3)
        calls.append(float(r @ r))
        if progress:
            progress(f"    direct fit, region {region}, evaluation {len(calls)}: chi^2 = {calls[-1]:.4g}")
        return r

    names = ("c1", "c2", "c3")
    scale = np.array([max(abs(start.get(f"{k}_stderr") or 0.0), 1e-3 * max(abs(start[k]), 1e-6)) for k in names])
    res = lmfit.minimize(resid, p, method="least_squares", max_nfev=max_nfev, x_scale=scale, diff_step=1e-2,
                         ftol=1e-4, xtol=1e-4)
    best = np.array([res.params[k].value for k in names])
    r0 = resid(res.params)
    # standard errors from a forward-difference Jacobian at the optimum (lmfit gives none when its
    # evaluation budget ends the search), scaled by the reduced chi-square
    J = np.empty((r0.size, 3))
    for j, k in enumerate(names):
        pj = res.params.copy()
        h = 0.05 * scale[j]
        pj[k].set(value=best[j] + h)
        J[:, j] = (resid(pj) - r0) / h
    dof = len(ts) - 3
    chi2 = float(r0 @ r0)
    cov = None
    try:
        cov = np.linalg.inv(J.T @ J) * (chi2 / dof if dof > 0 else np.nan)
    except np.linalg.LinAlgError:
        pass
    for j, k in enumerate(names):
        out[k] = float(best[j])
        se = None if cov is None or dof == 0 else float(np.sqrt(max(cov[j, j], 0.0)))
        out[f"{k}_stderr"] = se
    out.update(chi2=chi2, reduced_chi2=chi2 / dof if dof > 0 else None, evaluations=len(calls),
               simulations=len(calls) * len(ts), converged=bool(res.success and not res.aborted), dof=dof)
    return out


def _interface(r):
    return {"T_s_K": r["T_s_K"], "sep_rate_m_per_s": r["sep_rate_m_per_s"]}


def _finish(out, evals, t0):
    out["n_simulations"] = len(evals)
    out["wall_time_s"] = time.perf_counter() - t0
    out["evaluations"] = [{k: r[k] for k in ("G_c", "e", "outcome", "T_s_K", "sep_rate_m_per_s")} for r in evals]
    return out


def _target_task(task):
    """Worker: one target (picklable arguments); writes its JSON, never raises."""
    from impact.cohesive import AdhesionModel  # noqa: PLC0415
    target, tdict, model, settings, path = task
    template = AdhesionModel.from_dict(tdict)
    try:
        fn = required_gc if target.region == "II" else find_gc
        res = fn(target, template, model, settings)
    except Exception as exc:  # noqa: BLE001 - recorded; the other targets go on
        res = {"test_id": target.test_id, "velocity_m_per_s": target.velocity, "region": target.region,
               "status": "failed", "error": f"{type(exc).__name__}: {exc}"}
    write_json(path, res)
    return res


def fit_eq19(cases: list[dict]) -> dict:
    """Weighted least-squares fit (lmfit) of G_c = c1 + c2 T_s + c3 delta_dot to the cases of one
    region (weights 1 / the cases' G_c uncertainty, relative: lmfit scales the covariance by the
    reduced chi-square): coefficients with standard errors, R^2 and the p-value of the
    regression's F test (H0: c2 = c3 = 0); with three cases the fit is exact and has no error
    estimate."""
    import lmfit  # noqa: PLC0415
    from scipy import stats  # noqa: PLC0415
    rows = [c for c in cases if c.get("status") == "ok" and c.get("T_s_K") is not None
            and c.get("sep_rate_m_per_s") is not None]
    n = len(rows)
    out = {"n": n, "T_s_range_K": None, "rate_range_m_per_s": None}
    if n < 3:
        out["note"] = f"{n} usable case(s): eq. 19 has three coefficients, it needs at least 3"
        return out
    G = np.array([c["G_c"] for c in rows])
    T = np.array([c["T_s_K"] for c in rows])
    r = np.array([c["sep_rate_m_per_s"] for c in rows])
    sd = np.array([c.get("G_c_std") or np.nan for c in rows], float)
    w = 1.0 / np.where(np.isfinite(sd) & (sd > 0), sd, np.nanmedian(sd) if np.any(np.isfinite(sd)) else 1.0)
    out["T_s_range_K"] = [float(T.min()), float(T.max())]
    out["rate_range_m_per_s"] = [float(r.min()), float(r.max())]
    model = lmfit.Model(lambda T, rate, c1, c2, c3: c1 + c2 * T + c3 * rate, independent_vars=["T", "rate"])
    A = np.column_stack([np.ones(n), T, r])
    start = np.linalg.lstsq(A, G, rcond=None)[0]
    res = model.fit(G, T=T, rate=r, c1=start[0], c2=start[1], c3=start[2], weights=w / w.mean())
    pred = res.best_fit
    ss_res = float(np.sum((G - pred) ** 2))
    ss_tot = float(np.sum((G - G.mean()) ** 2))
    r2 = 1.0 - ss_res / ss_tot if ss_tot > 0 else float("nan")
    dof = n - 3
    if dof > 0 and ss_res > 0:
        F = ((ss_tot - ss_res) / 2.0) / (ss_res / dof)
        p = float(stats.f.sf(F, 2, dof))
    else:
        p = float("nan")
    cond = float(np.linalg.cond(A / np.maximum(np.abs(A).max(axis=0), 1e-300)))
    for k in ("c1", "c2", "c3"):
        par = res.params[k]
        out[k] = float(par.value)
        out[f"{k}_stderr"] = None if par.stderr is None or dof == 0 else float(par.stderr)
    out.update(R2=r2, p_value=p, dof=dof, condition_number=cond, residual_rms_J_per_m2=math.sqrt(ss_res / n))
    if cond > 1e3:
        out["note"] = (f"T_s and delta_dot are nearly collinear across these impacts (condition number {cond:.3g}): "
                       "c2 and c3 are poorly separated (large standard errors)")
    return out


def format_table3(fits: dict) -> str:
    """The fitted rows in the layout of the paper's Table 3 (markdown)."""
    def rng(x):
        return "-" if x is None else f"{x[0]:.4g} - {x[1]:.4g}"

    def val(f, k):
        v, se = f.get(k), f.get(f"{k}_stderr")
        if v is None:
            return "-"
        return f"{v:.4g}" + ("" if se is None else f" ± {se:.2g}")

    lines = ["| | T_s (K) | delta_dot (m/s) | c1 (J/m^2) | c2 (J/(m^2 K)) | c3 (J s/m^3) | R^2 | p | n |",
             "|---|---|---|---|---|---|---|---|---|"]
    for reg in ("I", "III"):
        f = fits.get(reg, {})
        r2 = f.get("R2")
        p = f.get("p_value")
        lines.append(f"| Region-{reg} | {rng(f.get('T_s_range_K'))} | {rng(f.get('rate_range_m_per_s'))} | "
                     f"{val(f, 'c1')} | {val(f, 'c2')} | {val(f, 'c3')} | "
                     f"{'-' if r2 is None or not math.isfinite(r2) else f'{r2:.4f}'} | "
                     f"{'-' if p is None or not math.isfinite(p) else f'{p:.3g}'} | {f.get('n', 0)} |")
    return "\n".join(lines)


def calibrate_adhesion(testset, material, out, *, adhesion="table3", divisions=60, diameter=16.4e-6,
                       friction=None, temperature=293.0, max_time_ns=400.0, workers=None,
                       executor: Executor | None = None, settings=SearchSettings(), direct=True,
                       direct_max_nfev=40, progress=print) -> dict:
    """Run the calibration (see the module docstring) on an :class:`fits.impact_testset.ImpactTestSet`;
    writes ``gc_targets.csv``, ``eq19_fit.json``, ``adhesion_fitted.json`` and ``report.md`` to ``out``."""
    from impact.defaults import DEFAULT_FRICTION  # noqa: PLC0415
    from impact.models import make_adhesion  # noqa: PLC0415

    template = make_adhesion(adhesion)
    if template is None:
        raise InputError("the adhesion calibration needs an adhesion model for delta_f and delta_c/delta_f")
    if not len(testset):
        raise InputError(f"impact test set {testset.name!r} has no rows")
    out = Path(out)
    (out / "targets").mkdir(parents=True, exist_ok=True)
    model = {"material": material, "divisions": int(divisions), "diameter": float(diameter),
             "friction": DEFAULT_FRICTION if friction is None else float(friction), "temperature": float(temperature),
             "max_time_ns": float(max_time_ns)}
    say = progress or (lambda *a: None)
    results, tasks = {}, []
    for t in testset:
        path = out / "targets" / f"{t.test_id}.json"
        if path.exists():
            results[t.test_id] = json.loads(path.read_text())
            say(f"  {t.test_id}: {results[t.test_id].get('status')} (already done)")
            continue
        tasks.append((t, template.to_dict(), model, settings, str(path)))
    own = None
    if executor is None and (workers or os.cpu_count() or 1) > 1 and len(tasks) > 1:
        executor = own = process_pool(workers or os.cpu_count())
    t0 = time.perf_counter()
    if direct and executor is None and (workers or os.cpu_count() or 1) > 1:
        executor = own = process_pool(workers or os.cpu_count())
    try:
        it = executor.map(_target_task, tasks) if executor is not None else map(_target_task, tasks)
        for res in it:
            results[res["test_id"]] = res
            say(f"  {res['test_id']} ({res['velocity_m_per_s']:g} m/s, region {res['region']}): {res['status']}, "
                f"G_c = {res.get('G_c', float('nan')):.4g} J/m^2 after {res.get('n_simulations', 0)} simulations "
                f"({res.get('wall_time_s', 0):.0f} s)")
        two_stage = {reg: fit_eq19([results[t.test_id] for t in testset if t.region == reg]) for reg in ("I", "III")}
        fits = dict(two_stage)
        direct_res = {}
        if direct:
            for reg in ("I", "III"):
                path = out / f"direct_{reg}.json"
                if path.exists():
                    direct_res[reg] = json.loads(path.read_text())
                else:
                    say(f"direct fit of region {reg} from the two-stage estimate ...")
                    direct_res[reg] = direct_fit(list(testset), reg, template, model, two_stage[reg], executor,
                                                 direct_max_nfev, settings.e_std, say)
                    write_json(path, direct_res[reg])
                if direct_res[reg].get("c1") is not None:
                    fits[reg] = dict(two_stage[reg], **{k: direct_res[reg][k] for k in
                                                        ("c1", "c2", "c3", "c1_stderr", "c2_stderr", "c3_stderr")},
                                     method="direct")
    finally:
        if own is not None:
            own.shutdown()
    bonded = [results[t.test_id] for t in testset if t.region == "II"]
    summary = {"fits": fits, "two_stage": two_stage, "direct": direct_res, "targets": [results[t.test_id] for t in testset],
               "region_II_required_G_c_J_per_m2": [{k: b.get(k) for k in ("test_id", "velocity_m_per_s", "G_c", "status")}
                                                   for b in bonded],
               "model": model, "template": template.to_dict(), "settings": settings.__dict__,
               "wall_time_s": time.perf_counter() - t0,
               "n_simulations": int(sum(r.get("n_simulations", 0) for r in results.values())
                                    + sum(d.get("simulations", 0) for d in direct_res.values()))}
    _write(out, summary, template, fits, testset)
    return summary


def _write(out, summary, template, fits, testset):
    import csv  # noqa: PLC0415
    from impact.cohesive import AdhesionModel, Region  # noqa: PLC0415
    (out / "eq19_fit.json").write_text(json.dumps(to_jsonable(summary), indent=1))
    with open(out / "gc_targets.csv", "w", newline="") as fh:
        cols = ["test_id", "velocity_m_per_s", "region", "e_target", "e", "G_c", "T_s_K", "sep_rate_m_per_s",
                "status", "n_simulations", "wall_time_s", "note"]
        w = csv.DictWriter(fh, fieldnames=cols, extrasaction="ignore")
        w.writeheader()
        for r in summary["targets"]:
            w.writerow({k: r.get(k, "") for k in cols})
    if all(fits[reg].get("c1") is not None for reg in ("I", "III")):
        regions = {reg: Region(fits[reg]["c1"], fits[reg]["c2"], fits[reg]["c3"], template.regions[reg].delta_f,
                               tuple(fits[reg]["T_s_range_K"]), tuple(fits[reg]["rate_range_m_per_s"]))
                   for reg in ("I", "III")}
        d = template.to_dict()
        fitted = AdhesionModel(regions=regions, ratio=template.ratio, region_rule=template.region_rule,
                               region_switch=template.region_switch, mode=template.mode, bonding=template.bonding,
                               bond_pressure=template.bond_pressure, bond_temperature=template.bond_temperature,
                               gc_update=template.gc_update, latch_fraction=template.latch_fraction,
                               outside_range=template.outside_range,
                               name=f"eq. 19 fitted to {testset.name}", notes=f"bcp fit-adhesion; template {d['name']}")
        fitted.to_json(out / "adhesion_fitted.json")
    lines = [f"# Adhesion calibration: {testset.name}", "",
             f"{summary['n_simulations']} impact simulations in {summary['wall_time_s']:.0f} s.", "",
             "## Eq. 19 per region (cf. paper Table 3)", "", format_table3(fits), "",
             "Two-stage estimate (the paper's procedure: a constant G_c per impact, then the regression):", "",
             format_table3(summary["two_stage"]), ""]
    for reg in ("I", "III"):
        if fits[reg].get("note"):
            lines.append(f"- region {reg}: {fits[reg]['note']}")
    lines += ["", "## Targets", "", "| test | v (m/s) | region | e target | e | G_c (J/m^2) | T_s (K) | rate (m/s) | status |",
              "|---|---|---|---|---|---|---|---|---|"]
    for r in summary["targets"]:
        def f(x, fmt):
            return "-" if x is None else format(x, fmt)
        lines.append(f"| {r['test_id']} | {r['velocity_m_per_s']:g} | {r['region']} | {f(r.get('e_target'), '.3f')} | "
                     f"{f(r.get('e'), '.3f')} | {f(r.get('G_c'), '.4g')} | {f(r.get('T_s_K'), '.1f')} | "
                     f"{f(r.get('sep_rate_m_per_s'), '.2f')} | {r.get('status')} |")
    lines += ["", "Region II rows: G_c is the smallest constant fracture energy (delta_f of region I) that keeps the "
              "simulated particle bonded: the bonding energy the interface must have held (docs/impact.md)."]
    (out / "report.md").write_text("\n".join(lines) + "\n")
