"""Reproduce the paper's launch results (sections 3.1, 5.1, Figs. 6a, 10-15) with the Table 1 pad
(PDMS membrane, rigid ball R 100 µm), the Table 2 material and, for the impacts, the Table 3
adhesion on the Table 1 silicon: one command regenerates the launch table of docs/impact.md.

    python benchmarks/launch_paper.py [--divisions 60] [--trend-divisions 30] [--only launch|impact|mesh|trend]

1. ``launch``: terminal velocities 100/300/500 m/s at D_p/--divisions: ball velocity (root
   finding), R_D at terminal velocity, max eps_p and temperature rise during the acceleration,
   plastic dissipation at separation, frictional dissipation, wave transit, launch duration, peak
   acceleration, energy balance, wall time.
2. ``impact``: each launched particle's impact (Table 3 adhesion) against an undeformed sphere at
   the same velocity: max eps_p, temperature rise, plastic dissipation, outcome (Fig. 14).
3. ``mesh``: R_D and terminal velocity at 300 m/s on three meshes (D_p/30, /45, /60).
4. ``trend``: R_D(v) for v = 100..600 m/s at D_p/--trend-divisions (Fig. 6a).

Results go to ``benchmarks/results/launch_paper.json`` after every case (an interrupted run keeps
what it did; a rerun skips the cases already there unless --force).
"""
from __future__ import annotations

import argparse
import json
import platform
import subprocess
import time
from pathlib import Path

from bcpmat.jsonable import write_json

RESULTS = Path(__file__).resolve().parent / "results" / "launch_paper.json"
PAPER = {"R_D_400": (0.33, 0.02), "max_eps_p_launch": {100: 0.05, 300: 0.49, 500: 1.08},
         "dT_launch": {100: 22.0, 500: 77.0}, "plastic_at_separation_nJ": {100: 0.4, 300: 23.4, 500: 74.6},
         "friction_nJ": 0.5, "launch_duration_ns": 40.0, "wave_transit_ns_300": 138.0,
         "max_eps_p_impact": {100: 0.35, 300: 1.72, 500: 1.94}, "dT_impact": {100: 22.0, 300: 125.0, 500: 255.0},
         "plastic_impact_nJ": {100: 9.0, 300: 89.0, 500: 181.0}}
LAUNCH_KEYS = ("ball_velocity_m_per_s", "terminal_velocity_m_per_s", "deformation_ratio", "max_eps_p",
               "max_temperature_rise_K", "plastic_dissipation_at_separation_J", "frictional_dissipation_J",
               "wave_transit_s", "launch_duration_s", "peak_acceleration_g", "max_abs_energy_balance_error",
               "wall_time_s", "steps", "t_separation_s")
IMPACT_KEYS = ("outcome", "coefficient_of_restitution", "max_eps_p_history", "max_temperature_K",
               "plastic_dissipation_J", "deformation_ratio", "contact_diameter_m", "max_abs_energy_balance_error",
               "wall_time_s")


def _load():
    return json.loads(RESULTS.read_text()) if RESULTS.exists() else {}


def _save(res):
    write_json(RESULTS, res)


def _pick(d, keys):
    return {k: d.get(k) for k in keys}


def _launch(v, divisions, guess=None):
    from impact.launch_runs import run_launch_case
    s = run_launch_case(v, divisions=divisions, guess=guess, snapshot_every_ns=None, png=False,
                        say=lambda m: print(m, flush=True))
    return s


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--divisions", type=int, default=60)
    ap.add_argument("--trend-divisions", type=int, default=30)
    ap.add_argument("--only", choices=("launch", "impact", "mesh", "trend"), action="append")
    ap.add_argument("--force", action="store_true", help="recompute cases already in the results")
    args = ap.parse_args(argv)
    parts = args.only or ["launch", "impact", "mesh", "trend"]
    res = _load()
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                            cwd=Path(__file__).parent).stdout.strip()
    res.setdefault("paper", PAPER)
    res["machine"] = {"platform": platform.platform(), "commit": commit}

    from impact.launch import impact_after_launch
    from impact.runs import run_impact_case

    for v in (100.0, 300.0, 500.0):
        key = f"{v:g}"
        if "launch" in parts or "impact" in parts:
            done = key in res.get("launch", {}) and key in res.get("impact", {})
            if done and not args.force:
                continue
            print(f"== launch to {v:g} m/s at D_p/{args.divisions}", flush=True)
            t0 = time.perf_counter()
            try:
                # first guess of the ball velocity from the measured ratios (V_b / v_t = 0.67 at
                # 300 m/s, 0.58 at 570 m/s; the default 2/3 at 500 m/s met a pole-element inversion)
                s = _launch(v, args.divisions, guess=0.6 * v if v >= 400 else None)
            except Exception as exc:  # noqa: BLE001 - a study records what stops it
                res.setdefault("launch", {})[key] = {"error": f"{type(exc).__name__}: {' '.join(str(exc).split())[:300]}"}
                _save(res)
                continue
            res.setdefault("launch", {})[key] = {**_pick(s, LAUNCH_KEYS), "divisions": args.divisions,
                                                 "launches": s["ball_search"]["launches"],
                                                 "total_wall_s": time.perf_counter() - t0}
            _save(res)
            if "impact" in parts:
                print(f"== impact of the launched particle at {s['terminal_velocity_m_per_s']:.1f} m/s", flush=True)
                sim = impact_after_launch(s["_sim"], adhesion="table3")
                entry = {"velocity_m_per_s": sim.config["velocity"],
                         "launch_plastic_J": sim.events["launch_plastic_work_J"]}
                for name, run in (("launched", lambda: run_impact_case(sim.config["velocity"], sim=sim)),
                                  ("sphere", lambda: run_impact_case(sim.config["velocity"], divisions=args.divisions,
                                                                     adhesion="table3"))):
                    try:
                        entry[name] = _pick(run(), IMPACT_KEYS)
                    except Exception as exc:  # noqa: BLE001
                        entry[name] = {"error": f"{type(exc).__name__}: {' '.join(str(exc).split())[:300]}"}
                res.setdefault("impact", {})[key] = entry
                _save(res)
    if "mesh" in parts:
        for div in (30, 45, 60):
            key = str(div)
            if key in res.get("mesh_300", {}) and not args.force:
                continue
            print(f"== mesh: 300 m/s at D_p/{div}", flush=True)
            s = _launch(300.0, div)
            res.setdefault("mesh_300", {})[key] = _pick(s, LAUNCH_KEYS)
            _save(res)
    if "trend" in parts:
        for v in (100.0, 200.0, 300.0, 400.0, 500.0, 600.0):
            key = f"{v:g}"
            if key in res.get("trend", {}) and not args.force:
                continue
            print(f"== trend: {v:g} m/s at D_p/{args.trend_divisions}", flush=True)
            try:
                s = _launch(v, args.trend_divisions)
                res.setdefault("trend", {})[key] = {**_pick(s, LAUNCH_KEYS), "divisions": args.trend_divisions}
            except Exception as exc:  # noqa: BLE001 - a study records what stops it
                res.setdefault("trend", {})[key] = {"error": f"{type(exc).__name__}: {' '.join(str(exc).split())[:300]}"}
            _save(res)
    print(json.dumps({k: res.get(k) for k in ("launch", "mesh_300", "trend")}, indent=1, default=str)[:6000])


if __name__ == "__main__":
    main()
