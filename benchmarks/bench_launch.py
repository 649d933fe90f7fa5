"""Benchmark of the alpha-LIPIT launch (issue 13, Performance).

1. One launch to its terminal velocity at D_p/60 on the production membrane mesh (the defaults of
   ``impact.launch.launch_model``), with the ball velocity that gives 300 m/s (the root finding's
   answer is taken from ``--ball-velocity``, so that one launch is timed). Goal: < 30 s wall.
2. Launch + impact at 300 m/s (Table 3 adhesion, impact run to its outcome). Goal: < 45 s wall.

Prints the wall times, the steps, and the element updates per second of every body (elements x
steps / the time of the element kernels + that body's material updates), and writes them to
``benchmarks/results/bench_launch.json``.

    python benchmarks/bench_launch.py [--divisions 60] [--ball-velocity 201] [--no-results]
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import time
from pathlib import Path

RESULTS = Path(__file__).resolve().parent / "results" / "bench_launch.json"


def _rates(sim):
    t = sim.timing()
    rates = {}
    total_e = sum(b.e1 - b.e0 for b in sim.blocks)
    for b in sim.blocks:
        n = b.e1 - b.e0
        if n == 0:
            continue
        # element kernels are shared by all bodies: each body is charged its share by element count
        secs = t["elements_s"] * n / total_e + t.get(f"{b.body.name}_material_s", 0.0)
        rates[b.body.name] = {"elements": n, "element_updates_per_s": n * sim.step_count / secs if secs > 0 else None}
    return rates


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--divisions", type=int, default=60)
    ap.add_argument("--ball-velocity", type=float, default=None,
                    help="ball velocity of the 300 m/s launch (default: from benchmarks/results/launch_paper.json, "
                    "else found by root finding, untimed)")
    ap.add_argument("--no-results", action="store_true")
    args = ap.parse_args(argv)

    from impact.launch import find_ball_velocity, impact_after_launch, launch_model, launch_summary, run_launch
    from impact.runs import run_impact_case

    vb = args.ball_velocity
    paper = Path(__file__).resolve().parent / "results" / "launch_paper.json"
    if vb is None and paper.exists() and args.divisions == 60:
        vb = json.loads(paper.read_text()).get("launch", {}).get("300", {}).get("ball_velocity_m_per_s")
    if vb is None:
        vb, _, _ = find_ball_velocity(300.0, divisions=args.divisions)
    # warm the compiled kernels (cached on disk after the first run)
    run_launch(launch_model(vb, divisions=12), 20.0)

    t0 = time.perf_counter()
    sim = launch_model(vb, divisions=args.divisions)
    mon = run_launch(sim)
    t_launch = time.perf_counter() - t0
    ls = launch_summary(sim, mon)
    launch_rates = _rates(sim)
    t1 = time.perf_counter()
    isim = impact_after_launch(sim, adhesion="table3")
    imp = run_impact_case(isim.config["velocity"], sim=isim)
    t_impact = time.perf_counter() - t1
    res = {"divisions": args.divisions, "ball_velocity_m_per_s": vb,
           "terminal_velocity_m_per_s": ls["terminal_velocity_m_per_s"],
           "launch_wall_s": t_launch, "launch_steps": sim.step_count, "launch_simulated_ns": sim.t * 1e9,
           "launch_element_updates_per_s": launch_rates,
           "impact_wall_s": t_impact, "impact_steps": isim.step_count, "impact_outcome": imp["outcome"],
           "impact_element_updates_per_s": _rates(isim),
           "launch_plus_impact_wall_s": t_launch + t_impact,
           "goals_s": {"launch": 30.0, "launch_plus_impact": 45.0},
           "machine": {"platform": platform.platform(), "cpus": os.cpu_count(),
                       "load_avg_1min": os.getloadavg()[0],
                       "commit": subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                                                cwd=Path(__file__).parent).stdout.strip()}}
    print(f"launch  D_p/{args.divisions}: V_b {vb:.2f} m/s -> {ls['terminal_velocity_m_per_s']:.1f} m/s, "
          f"{sim.step_count} steps, {sim.t * 1e9:.0f} ns simulated, wall {t_launch:.1f} s (goal < 30 s)")
    for name, r in launch_rates.items():
        print(f"   {name:10s} {r['elements']:6d} elements  {r['element_updates_per_s']:.3g} element-updates/s")
    print(f"impact  {imp['outcome']}, {isim.step_count} steps, wall {t_impact:.1f} s; "
          f"launch + impact {t_launch + t_impact:.1f} s (goal < 45 s)")
    for name, r in res["impact_element_updates_per_s"].items():
        print(f"   {name:10s} {r['elements']:6d} elements  {r['element_updates_per_s']:.3g} element-updates/s")
    print(f"load average {res['machine']['load_avg_1min']:.1f} on {os.cpu_count()} cores")
    if not args.no_results:
        RESULTS.parent.mkdir(parents=True, exist_ok=True)
        RESULTS.write_text(json.dumps(res, indent=1))


if __name__ == "__main__":
    main()
