"""Performance of one impact to its answer and of a velocity sweep (issue: adhesion).

Goals: a 300 m/s D_p/60 impact (Table 2 particle, Table 3 adhesion, Table 1 silicon) to its answer
in under 10 s wall on one core; a 23-velocity sweep (50:600:25 m/s) at D_p/60 in under 5 minutes
on the 2-core machine, with the speed-up from 1 to 2 workers and the per-run wall times.

    python benchmarks/bench_sweep.py [--skip-sweep] [--divisions 60]

Prints the figures and writes ``benchmarks/results/bench_sweep.json``.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import subprocess
import time
from pathlib import Path

from bcpmat.jsonable import to_jsonable

RESULTS = Path(__file__).resolve().parent / "results" / "bench_sweep.json"


def one_impact(divisions):
    """One run to its answer on one core: the element kernel single-threaded, the material update
    serial (``serial=True``), and numba limited to one thread."""
    import numba

    from impact.runs import run_impact_case
    numba.set_num_threads(1)
    run_impact_case(300.0, None, divisions=12, adhesion="table3", serial=True, max_time_ns=5.0)  # load kernels
    t0 = time.perf_counter()
    s = run_impact_case(300.0, None, divisions=divisions, adhesion="table3", serial=True)
    wall = time.perf_counter() - t0
    sim = s.pop("_sim")
    tm = sim.timing()
    n_el = sim.n_elem
    out = {"velocity_m_per_s": 300.0, "divisions": divisions, "outcome": s["outcome"],
           "settled_at_ns": None if s["settled_at_s"] is None else s["settled_at_s"] * 1e9,
           "steps": s["steps"], "wall_s_including_model_build": wall, "wall_s_time_loop": s["wall_time_s"],
           "elements": n_el, "element_updates_per_s": n_el * s["steps"] / max(tm["elements_s"], 1e-12),
           "timing_s": tm}
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    return out


def sweep(divisions, workers, out):
    from impact.sweep import parse_velocities, run_sweep
    shutil.rmtree(out, ignore_errors=True)
    t0 = time.perf_counter()
    res = run_sweep(parse_velocities("50:600:25"), out, adhesion="table3", divisions=divisions, workers=workers,
                    refine_steps=0, figures=False, progress=None)
    wall = time.perf_counter() - t0
    rows = res["rows"]
    return {"workers": workers, "runs": len(rows), "wall_s": wall,
            "per_run_wall_s": {f"{v:g}": r["wall_time_s"] for v, r in sorted(rows.items())},
            "outcomes": {f"{v:g}": r.get("outcome") or r["status"] for v, r in sorted(rows.items())},
            "window": {k: res["window"][k] for k in ("v_c1_m_per_s", "v_c2_m_per_s")}}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--divisions", type=int, default=60)
    ap.add_argument("--skip-sweep", action="store_true")
    ap.add_argument("--out", default="/tmp/bench_sweep")
    ap.add_argument("--no-write", action="store_true")
    a = ap.parse_args(argv)
    res = {"date": time.strftime("%Y-%m-%d %H:%M"), "machine": platform.processor() or platform.machine(),
           "cpus": os.cpu_count(), "load_at_start": os.getloadavg()[0]}
    try:
        res["commit"] = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                                       cwd=Path(__file__).parent).stdout.strip()
    except OSError:
        res["commit"] = ""
    one = one_impact(a.divisions)
    res["one_impact"] = one
    print(f"one impact, 300 m/s, D_p/{a.divisions}, one core: {one['outcome']} settled at "
          f"{one['settled_at_ns']:.1f} ns, {one['steps']} steps, {one['wall_s_time_loop']:.1f} s in the time loop, "
          f"{one['wall_s_including_model_build']:.1f} s with the model build [goal < 10 s]; element kernel "
          f"{one['element_updates_per_s']:.3g} element-updates/s")
    if not a.skip_sweep:
        runs = {}
        for w in (1, 2):
            runs[w] = sweep(a.divisions, w, Path(a.out) / f"w{w}")
            print(f"sweep 50:600:25 (23 velocities), D_p/{a.divisions}, {w} worker(s): {runs[w]['wall_s']:.0f} s "
                  f"[goal < 300 s with 2]; per run: " + ", ".join(f"{v} {t:.1f}" for v, t in runs[w]["per_run_wall_s"].items()))
        res["sweeps"] = {str(k): v for k, v in runs.items()}
        res["speedup_1_to_2_workers"] = runs[1]["wall_s"] / runs[2]["wall_s"]
        print(f"speed-up from 1 to 2 workers: {res['speedup_1_to_2_workers']:.2f}")
    if not a.no_write:
        RESULTS.write_text(json.dumps(to_jsonable(res), indent=1) + "\n")
        print(f"wrote {RESULTS}")
    return res


if __name__ == "__main__":
    main()
