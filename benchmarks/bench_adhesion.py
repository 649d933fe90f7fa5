"""Recovery study of the adhesion calibration (``bcp fit-adhesion``, ``fits.adhesion``).

1. Generate measured impacts with a *known* eq. 19 law that is not Table 3 (TRUE_LAW below:
   regions by impact velocity, switch 350 m/s) through the impact simulator: rebounds below and
   above the bonding window (regions I and III) and bonded impacts inside it (region II), at two
   initial temperatures (293 and 333 K, as a preheated cold-spray campaign would have) so that T_s
   and the separation rate are not collinear.
2. Calibrate: per rebound the constant G_c that reproduces its e, its T_s and delta_dot; eq. 19 per
   region by lmfit; per bonded impact the least G_c that holds it.
3. Compare the recovered c1-c3 with the generating ones (in units of their standard errors) and the
   bonding windows (v_c1, v_c2 at 293 K) of the two laws.

Prints the figures and writes ``benchmarks/results/adhesion_recovery.json``.

    python benchmarks/bench_adhesion.py [--divisions 24] [--workers 2] [--out /tmp/adhesion_recovery]
"""
from __future__ import annotations

import argparse
import json
import platform
import subprocess
import time
from pathlib import Path

from bcpmat.jsonable import to_jsonable

RESULTS = Path(__file__).resolve().parent / "results" / "adhesion_recovery.json"

TRUE = {"I": (-40.0, 0.15, 0.6), "III": (150.0, -0.35, 0.1)}
#: (initial temperature K, velocity m/s) of the synthetic campaign
DESIGN = [(293.0, v) for v in (80, 120, 160, 200, 300, 450, 550, 650)] + \
         [(333.0, v) for v in (80, 120, 160, 200, 300, 450, 550, 650)]


def true_law():
    from impact.cohesive import AdhesionModel, Region
    return AdhesionModel(regions={"I": Region(*TRUE["I"], 0.54e-6), "III": Region(*TRUE["III"], 2.86e-6)},
                         region_rule="velocity", region_switch=350.0, name="recovery-study generating law")


#: measurement scatter of e given to the synthetic rebounds (Gaussian, seeded)
E_STD = 0.01


def generate(divisions, max_time_ns, seed=2026):
    import numpy as np

    from fits.impact_testset import ImpactTarget, ImpactTestSet
    from impact.runs import run_impact_case
    rng = np.random.default_rng(seed)
    law = true_law()
    targets = []
    for T0, v in DESIGN:
        s = run_impact_case(float(v), None, divisions=divisions, adhesion=law, temperature=T0, max_time_ns=max_time_ns)
        s.pop("_sim")
        bonded = s["outcome"] == "bonded"
        e = None if bonded else float(np.clip(s["coefficient_of_restitution"] + rng.normal(0.0, E_STD), 1e-3, 1.0))
        region = "II" if bonded else ("I" if v < 350 else "III")
        targets.append(ImpactTarget(f"T{T0:.0f}_v{v}", float(v), e, bonded, region, temperature=T0,
                                    source="synthetic: bench_adhesion TRUE_LAW + N(0, 0.01) on e",
                                    e_std=None if bonded else E_STD))
    return ImpactTestSet("adhesion-recovery", None, targets)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--divisions", type=int, default=24)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--max-time-ns", type=float, default=300.0)
    ap.add_argument("--out", default="/tmp/adhesion_recovery")
    ap.add_argument("--no-write", action="store_true", help="do not update the committed results file")
    a = ap.parse_args(argv)
    from fits.adhesion import calibrate_adhesion, format_table3
    from fits.impact_testset import save_impact_testset
    from impact.cohesive import AdhesionModel
    from impact.sweep import run_sweep
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    ts = generate(a.divisions, a.max_time_ns)
    save_impact_testset(ts, out / "impacts.csv")
    t_gen = time.perf_counter() - t0
    print(f"generated {len(ts)} impacts in {t_gen:.0f} s: " + ", ".join(
        f"{t.test_id} {'bonded' if t.bonded else f'e={t.e:.3f}'}" for t in ts))
    t1 = time.perf_counter()
    res = calibrate_adhesion(ts, "table2", out / "fit", adhesion=true_law(), divisions=a.divisions,
                             max_time_ns=a.max_time_ns, workers=a.workers)
    t_cal = time.perf_counter() - t1
    print(format_table3(res["fits"]))
    comparison = {}
    for reg in ("I", "III"):
        f = res["fits"][reg]
        print(f"region {reg} two-stage: " + ", ".join(
            f"{k} {res['two_stage'][reg].get(k)}" for k in ("c1", "c2", "c3")))
        row = {}
        for k, truth in zip(("c1", "c2", "c3"), TRUE[reg]):
            v, se = f.get(k), f.get(f"{k}_stderr")
            row[k] = {"true": truth, "fitted": v, "stderr": se,
                      "z": None if v is None or not se else (v - truth) / se}
        comparison[reg] = row
        print(f"region {reg}: " + "; ".join(
            f"{k} {r['fitted']:.4g} ± {r['stderr'] or float('nan'):.2g} (true {r['true']:g}, z = "
            f"{(r['z'] if r['z'] is not None else float('nan')):+.2f})" for k, r in row.items()))
    # bonding windows at 293 K of the generating and the recovered law
    windows = {}
    fitted = out / "fit" / "adhesion_fitted.json"
    laws = {"true": true_law()}
    if fitted.exists():
        laws["recovered"] = AdhesionModel.from_json(fitted)
    for name, law in laws.items():
        w = run_sweep(list(range(100, 701, 50)), out / f"window_{name}", adhesion=law, divisions=a.divisions,
                      max_time_ns=a.max_time_ns, workers=a.workers, refine_steps=3, progress=None)["window"]
        windows[name] = {k: w[k] for k in ("v_c1_m_per_s", "v_c1_uncertainty_m_per_s", "v_c2_m_per_s",
                                           "v_c2_uncertainty_m_per_s", "notes")}
        print(f"bonding window ({name} law, 293 K): v_c1 = {w['v_c1_m_per_s']} ± {w['v_c1_uncertainty_m_per_s']}, "
              f"v_c2 = {w['v_c2_m_per_s']} ± {w['v_c2_uncertainty_m_per_s']} m/s")
    try:
        commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                                cwd=Path(__file__).parent).stdout.strip()
    except OSError:
        commit = ""
    result = {"study": "adhesion recovery", "date": time.strftime("%Y-%m-%d %H:%M"), "commit": commit,
              "machine": platform.processor() or platform.machine(), "divisions": a.divisions,
              "workers": a.workers, "true_law": TRUE, "design": DESIGN,
              "targets": [{"test_id": t.test_id, "velocity": t.velocity, "T0": t.temperature, "e": t.e,
                           "bonded": t.bonded, "region": t.region} for t in ts],
              "fits": res["fits"], "two_stage": res["two_stage"], "direct": res["direct"],
              "comparison": comparison, "windows": windows,
              "region_II": res["region_II_required_G_c_J_per_m2"], "n_simulations": res["n_simulations"],
              "wall_time_s": {"generate": t_gen, "calibrate": t_cal, "total": time.perf_counter() - t0}}
    print(f"{res['n_simulations']} calibration simulations in {t_cal:.0f} s; total {result['wall_time_s']['total']:.0f} s")
    if not a.no_write:
        RESULTS.write_text(json.dumps(to_jsonable(result), indent=1) + "\n")
        print(f"wrote {RESULTS}")
    return result


if __name__ == "__main__":
    main()
