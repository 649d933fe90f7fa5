"""Velocity sweeps: the bonding window (paper Fig. 6b, regions I-III).

``run_sweep`` runs one impact per velocity (``impact.runs.run_impact_case``, each to its answer) in
parallel on any ``concurrent.futures`` executor (a local process pool by default; a Dask
``distributed`` client's ``get_executor()`` for a cluster), then refines each change of outcome
(rebound <-> bonded) by bisection between the bracketing velocities.  Output folder::

    DIR/sweep.csv             one row per velocity (see SWEEP_COLUMNS)
    DIR/bonding_window.json   v_c1, v_c2 (bisection midpoints) and their uncertainty (half the
                              final bracket), every transition found
    DIR/runs/v0300.00/        per run: summary.json (or failed.json), history.csv, panels_*.npz
    DIR/*.png                 e vs v with the bonded points marked (Fig. 6b), D_c vs v (Fig. 18),
                              particle temperature after the impact with T > T_g grey (Fig. 19),
                              plastic strain maps (Fig. 16)

Nothing is lost when a sweep is interrupted or one run fails: every run writes its own folder as
it finishes (a failed run writes ``failed.json`` with its error and the others go on); a sweep
started again on the same folder reads what is there, resumes a run from its checkpoint and
recomputes nothing that finished.
"""
from __future__ import annotations

import csv
import json
import math
import os
import time
import traceback
from concurrent.futures import Executor, as_completed
from pathlib import Path

import numpy as np

from bcpmat.errors import InputError
from bcpmat.pool import process_pool
from bcpmat.jsonable import write_json

__all__ = ["parse_velocities", "run_sweep", "SWEEP_COLUMNS", "bonding_window", "T_G_PS"]

#: glass transition of the polystyrene domain (paper section 5.2), K
T_G_PS = 378.0

SWEEP_COLUMNS = ("velocity_m_per_s", "status", "outcome", "bonded", "coefficient_of_restitution",
                 "rebound_velocity_m_per_s", "contact_diameter_m", "deformation_ratio", "max_eps_p",
                 "max_temperature_K", "plastic_dissipation_J", "frictional_dissipation_J",
                 "cohesive_dissipation_J", "bonded_area_end_m2", "gc_latched_mean_J_per_m2",
                 "mean_T_s_at_debond_K", "end_time_s", "wall_time_s", "refinement", "error")


def parse_velocities(text: str) -> list[float]:
    """``"50:600:25"`` (start:stop:step, stop included) or ``"100,300,500"`` -> velocities in m/s."""
    text = str(text).strip()
    if not text:
        raise InputError("--velocities is empty; give START:STOP:STEP (e.g. 50:600:25) or a list 100,300,500")
    try:
        parts = [float(x) for x in (text.split(":") if ":" in text else text.split(",")) if x.strip()]
    except ValueError:
        parts = None
    if parts is None or (":" in text and len(parts) != 3):
        raise InputError(f"--velocities {text!r} is not START:STOP:STEP or a comma list of numbers")
    if ":" in text:
        a, b, step = parts
        if not (step > 0 and b >= a and math.isfinite(a) and math.isfinite(b)):
            raise InputError(f"--velocities {text!r}: need START <= STOP and STEP > 0")
        n = int(math.floor((b - a) / step + 1e-9)) + 1
        vals = [a + i * step for i in range(n)]
    else:
        vals = parts
    bad = [v for v in vals if not (math.isfinite(v) and v > 0)]
    if bad or not vals:
        raise InputError(f"--velocities {text!r}: every velocity must be a positive number of m/s (got {bad or vals})")
    return sorted(set(round(v, 6) for v in vals))


def _run_dir(out: Path, v: float) -> Path:
    return out / "runs" / f"v{v:07.2f}"


def _run_one(task: dict) -> dict:
    """Worker: one velocity to its answer; never raises (a failure is returned as a row)."""
    from .outputs import run_panel, save_panel  # noqa: PLC0415
    from .runs import run_impact_case  # noqa: PLC0415

    v = task["velocity"]
    rdir = Path(task["run_dir"])
    rdir.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    try:
        s = run_impact_case(v, rdir, resume_run=(rdir / "checkpoint.npz").exists(), vtk=False, png=False,
                            serial=task["serial"], max_time_ns=task["max_time_ns"], snapshots=1,
                            checkpoint_every_s=task.get("checkpoint_every_s", 30.0), **task["model"])
        sim = s.pop("_sim")
        snaps = list(sim.snapshots) + [sim.snapshot()]
        t19 = (s.get("contact_start_s") or 0.0) + 100e-9
        s19 = min(snaps, key=lambda sn: abs(sn["time_s"] - t19))
        save_panel(run_panel(sim, snaps[-1], f"{v:g} m/s"), rdir / "panel_final.npz")
        save_panel(run_panel(sim, s19, f"{v:g} m/s"), rdir / "panel_fig19.npz")
        (rdir / "checkpoint.npz").unlink(missing_ok=True)
        s["wall_time_s"] = time.perf_counter() - t0
        row = _row(v, s, task.get("refinement", ""))
        s["_refinement"] = task.get("refinement", "")
        write_json(rdir / "summary.json", {k: val for k, val in s.items() if k != "files"})
        (rdir / "failed.json").unlink(missing_ok=True)
        return row
    except Exception as exc:  # noqa: BLE001 - recorded, and the sweep goes on
        err = {"velocity_m_per_s": v, "error": f"{type(exc).__name__}: {exc}",
               "traceback": traceback.format_exc(), "wall_time_s": time.perf_counter() - t0}
        write_json(rdir / "failed.json", err)
        return {"velocity_m_per_s": v, "status": "failed", "error": err["error"],
                "wall_time_s": err["wall_time_s"], "refinement": task.get("refinement", "")}


def _debond_temperature(s: dict) -> float:
    ih = s.get("interface_history") or {}
    T = np.asarray(ih.get("mean_T_s_K", []), float)
    held = np.asarray(ih.get("holding_nodes", []), float)
    if not T.size or not np.any(held > 0):
        return float("nan")
    last = int(np.flatnonzero(held > 0)[-1])
    return float(T[last]) if np.isfinite(T[last]) else float(np.nanmax(T))


def _row(v: float, s: dict, refinement: str) -> dict:
    gc = (s.get("gc_latched_J_per_m2") or {}).get("mean")
    return {"velocity_m_per_s": v, "status": "ok", "outcome": s.get("outcome"), "bonded": bool(s.get("bonded")),
            "coefficient_of_restitution": s.get("coefficient_of_restitution"),
            "rebound_velocity_m_per_s": s.get("rebound_velocity_m_per_s"),
            "contact_diameter_m": s.get("contact_diameter_m"), "deformation_ratio": s.get("deformation_ratio"),
            "max_eps_p": s.get("max_eps_p_history"), "max_temperature_K": s.get("max_temperature_K"),
            "plastic_dissipation_J": s.get("plastic_dissipation_J"),
            "frictional_dissipation_J": s.get("frictional_dissipation_J"),
            "cohesive_dissipation_J": s.get("cohesive_dissipation_J", 0.0),
            "bonded_area_end_m2": s.get("bonded_area_end_m2", 0.0),
            "gc_latched_mean_J_per_m2": gc, "mean_T_s_at_debond_K": _debond_temperature(s),
            "end_time_s": s.get("end_time_s"), "wall_time_s": s.get("wall_time_s"), "refinement": refinement,
            "error": ""}


def _existing(out: Path, v: float, retry_failed: bool):
    rdir = _run_dir(out, v)
    if (rdir / "summary.json").exists():
        s = json.loads((rdir / "summary.json").read_text())
        return _row(v, s, s.get("_refinement", ""))
    if (rdir / "failed.json").exists() and not retry_failed:
        f = json.loads((rdir / "failed.json").read_text())
        return {"velocity_m_per_s": v, "status": "failed", "error": f.get("error", ""),
                "wall_time_s": f.get("wall_time_s"), "refinement": ""}
    return None


def _write_csv(out: Path, rows: dict) -> Path:
    path = out / "sweep.csv"
    tmp = path.with_suffix(".csv.tmp")
    with open(tmp, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=SWEEP_COLUMNS, extrasaction="ignore")
        w.writeheader()
        for v in sorted(rows):
            w.writerow({k: ("" if rows[v].get(k) is None else rows[v].get(k)) for k in SWEEP_COLUMNS})
    os.replace(tmp, path)
    return path


def bonding_window(rows: dict) -> dict:
    """Transitions of the outcome along the velocities that ran: each bracket (v_low, v_high) whose
    ends differ (rebound <-> bonded); v_c1 = the first rebound -> bonded transition, v_c2 = the last
    bonded -> rebound one, each with the bracket's midpoint and half-width as its uncertainty."""
    ok = sorted((v, r) for v, r in rows.items() if r.get("status") == "ok")
    trans = []
    for (va, ra), (vb, rb) in zip(ok, ok[1:]):
        if bool(ra["bonded"]) != bool(rb["bonded"]):
            trans.append({"kind": "onset" if rb["bonded"] else "end", "low_m_per_s": va, "high_m_per_s": vb,
                          "v_m_per_s": 0.5 * (va + vb), "uncertainty_m_per_s": 0.5 * (vb - va)})
    onset = [t for t in trans if t["kind"] == "onset"]
    end = [t for t in trans if t["kind"] == "end"]
    bonded = [v for v, r in ok if r["bonded"]]
    out = {"v_c1_m_per_s": onset[0]["v_m_per_s"] if onset else None,
           "v_c1_uncertainty_m_per_s": onset[0]["uncertainty_m_per_s"] if onset else None,
           "v_c2_m_per_s": end[-1]["v_m_per_s"] if end else None,
           "v_c2_uncertainty_m_per_s": end[-1]["uncertainty_m_per_s"] if end else None,
           "transitions": trans, "bonded_velocities_m_per_s": bonded,
           "failed_velocities_m_per_s": [v for v, r in rows.items() if r.get("status") != "ok"]}
    notes = []
    if not bonded:
        notes.append("no velocity bonded: the window is empty in this range")
    elif not onset:
        notes.append("the lowest velocity already bonds: v_c1 is below the range")
    if bonded and not end:
        notes.append("the highest velocity still bonds: v_c2 is above the range")
    if len(trans) > 2:
        notes.append(f"{len(trans)} transitions: the outcome is not monotone over the window (see 'transitions')")
    out["notes"] = notes
    return out


def run_sweep(velocities, out, *, material="table2", adhesion="table3", divisions=60, diameter=16.4e-6,
              friction=None, temperature=293.0, max_time_ns=400.0, workers=None, executor: Executor | None = None,
              refine_steps=3, retry_failed=False, progress=print, figures=True, **model) -> dict:
    """Run the sweep (see the module docstring); returns ``{"rows": {v: row}, "window": ...}``.

    ``workers``: processes of the local pool (default: the CPU count); ``executor``: any
    ``concurrent.futures.Executor`` instead (e.g. ``distributed.Client(...).get_executor()``);
    ``refine_steps``: bisection steps per transition (each halves the bracket).
    """
    from .defaults import DEFAULT_FRICTION  # noqa: PLC0415
    from .models import make_adhesion  # noqa: PLC0415

    vels = [float(v) for v in velocities]
    if not vels:
        raise InputError("a sweep needs at least one velocity")
    for v in vels:
        if not (math.isfinite(v) and v > 0):
            raise InputError(f"sweep velocity {v!r} must be a positive number of m/s")
    if int(refine_steps) < 0:
        raise InputError(f"refine_steps must be >= 0, got {refine_steps}")
    adh = make_adhesion(adhesion)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    model.update(material=material, adhesion=None if adh is None else adh.to_dict(), divisions=int(divisions),
                 diameter=float(diameter), friction=DEFAULT_FRICTION if friction is None else float(friction),
                 temperature=float(temperature))
    meta = {"velocities": vels, "model": model, "max_time_ns": max_time_ns, "refine_steps": refine_steps}
    write_json(out / "sweep.json", meta)
    own = None
    n_workers = workers or os.cpu_count() or 1
    if executor is None and n_workers > 1:
        executor = own = process_pool(n_workers)
    # one core per run: in a pool of workers, or with a single worker in this process
    serial = executor is not None or n_workers == 1
    rows: dict = {}
    say = progress or (lambda *a: None)
    t_start = time.perf_counter()
    try:
        def run(vs, refinement=""):
            todo = []
            for v in vs:
                prev = _existing(out, v, retry_failed)
                if prev is not None:
                    rows[v] = prev
                    say(f"  {v:7.2f} m/s: {prev.get('outcome') or prev['status']} (already done)")
                    continue
                todo.append({"velocity": v, "run_dir": str(_run_dir(out, v)), "model": model, "serial": serial,
                             "max_time_ns": max_time_ns, "refinement": refinement})
            if not todo:
                return
            n0 = len(rows)
            futs = ([executor.submit(_run_one, t) for t in todo] if executor is not None else None)
            results = (f.result() for f in as_completed(futs)) if futs is not None else map(_run_one, todo)
            for i, row in enumerate(results, 1):
                rows[row["velocity_m_per_s"]] = row
                _write_csv(out, rows)
                tag = (f"{row['outcome']}, e = {row['coefficient_of_restitution']:.3f}" if row["status"] == "ok"
                       else f"FAILED: {row['error']}")
                say(f"  [{n0 + i}/{n0 + len(todo)}] {row['velocity_m_per_s']:7.2f} m/s: {tag} "
                    f"({row['wall_time_s']:.1f} s)")

        say(f"sweep of {len(vels)} velocities into {out} ...")
        run(vels)
        for step in range(int(refine_steps)):
            win = bonding_window(rows)
            mids = sorted({0.5 * (t["low_m_per_s"] + t["high_m_per_s"]) for t in win["transitions"]})
            mids = [round(m, 4) for m in mids if m not in rows]
            if not mids:
                break
            say(f"bisection step {step + 1}: {', '.join(f'{m:g}' for m in mids)} m/s")
            run(mids, refinement=f"bisection {step + 1}")
    finally:
        if own is not None:
            own.shutdown()
    window = bonding_window(rows)
    window["wall_time_s"] = time.perf_counter() - t_start
    window["workers"] = n_workers if executor is not None else 1
    _write_csv(out, rows)
    write_json(out / "bonding_window.json", window)
    if figures:
        plot_sweep(out, rows)
    return {"rows": rows, "window": window}


def plot_sweep(out: Path, rows: dict) -> list[Path]:
    """e vs v with bonded points marked (Fig. 6b), D_c vs v (Fig. 18), temperature after impact with
    T > T_g grey (Fig. 19) and plastic strain maps (Fig. 16) of up to 8 velocities."""
    import matplotlib  # noqa: PLC0415
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415

    from .outputs import load_panel, plot_panels  # noqa: PLC0415

    ok = sorted((v, r) for v, r in rows.items() if r.get("status") == "ok")
    files = []
    if not ok:
        return files
    v = np.array([a for a, _ in ok])
    e = np.array([r["coefficient_of_restitution"] or 0.0 for _, r in ok], float)
    b = np.array([bool(r["bonded"]) for _, r in ok])
    dc = np.array([r["contact_diameter_m"] or 0.0 for _, r in ok], float) * 1e6
    fig, ax = plt.subplots(1, 2, figsize=(10, 3.8), layout="constrained")
    ax[0].plot(v, np.where(b, 0.0, e), "-", color="0.7", lw=0.8)
    ax[0].plot(v[~b], e[~b], "o", label="rebound (e = v_r / v_i)")
    ax[0].plot(v[b], np.zeros(b.sum()), "s", color="C3", label="bonded")
    win = bonding_window(rows)
    for key in ("v_c1_m_per_s", "v_c2_m_per_s"):
        if win[key] is not None:
            ax[0].axvline(win[key], color="C3", ls="--", lw=0.8)
    ax[0].set_xlabel("impact velocity (m/s)")
    ax[0].set_ylabel("coefficient of restitution e")
    ax[0].legend(fontsize=8)
    ax[0].set_title("bonding window (cf. paper Fig. 6b)", fontsize=9)
    ax[1].plot(v, dc, "o-")
    ax[1].set_xlabel("impact velocity (m/s)")
    ax[1].set_ylabel("contact diameter D_c (µm)")
    ax[1].set_title("contact diameter (cf. Fig. 18)", fontsize=9)
    fig.savefig(out / "bonding_window.png", dpi=130)
    plt.close(fig)
    files.append(out / "bonding_window.png")
    pick = [a for a, _ in ok]
    if len(pick) > 8:
        pick = [pick[int(i)] for i in np.linspace(0, len(pick) - 1, 8)]
    for kind, field, name, grey in (("fig19", "temperature_K", "fig19_temperature_above_Tg.png", T_G_PS),
                                    ("final", "eps_p", "fig16_eps_p.png", None)):
        panels = []
        for vv in pick:
            f = _run_dir(out, vv) / f"panel_{kind}.npz"
            if f.exists():
                panels.append(load_panel(f))
        if panels:
            files.append(plot_panels(panels, field, out / name, grey_above=grey,
                                     vmin=293.0 if field == "temperature_K" else 0.0))
    return files
