"""Impact-based material calibration: sensitivities and a parameter-recovery study
(``fits.impact_calibration``; docs/calibration.md "Impact-based material calibration").

    .venv/bin/python benchmarks/bench_impact_calibration.py [--divisions 16] [--workers 2]

Writes ``benchmarks/results/impact_calibration_recovery.json``.

The synthetic targets come from the same FE model that is fitted (launch + flight + impact at
D_p/``divisions``): the study tests the calibration machinery and what the targets can identify,
not the model's fidelity to real particles.  Design, frozen before the first run:

* truth: Table 2 with tau_hat x 1.10 and m x 0.90; start: Table 2;
* four experiments at 100, 200, 300 and 400 m/s, D_p = 16.4 µm, 293 K, launch model;
* targets R_D in flight, e, D_c, H, W, each with Gaussian specimen scatter of the size stated as
  its uncertainty: R_D_flight 0.02 (the paper's scatter at 400 m/s), e 0.01, D_c 5 %, H and W 2 %;
  noise seed 2026 (the post-impact R_D, computed from the scattered H and W, is reported, not
  fitted: it would count H and W twice);
* step 1: sensitivities d(target)/d ln(p) at Table 2 (central differences, +-5 % in p);
* step 2 (A), impacts only: free m and S = tau_hat (3e7 1/s)^(1/m) (the flow-stress scale at the
  impacts' strain rate, paper Fig. 9: 2e7-7e7 1/s; tau_hat tied to it by an lmfit expression,
  because the impacts measure the flow stress at their rate, not tau_hat and m separately);
* step 3 (B), combined: A's targets plus two synthetic compression curves (1e-3 and 1e3 1/s,
  293 K, 60 points, 1 % noise, seed 2026), curve_std 0.02;
* pass criterion (frozen): |fitted - true| <= 2 standard errors for tau_hat, m and S, in A and B.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import time
from pathlib import Path

import bcpmat
from bcpmat.pool import process_pool
from fits.impact_calibration import ImpactCalibration, ImpactModel, sensitivities, synthetic_experiments
from fits.impact_testset import ImpactTarget
from fits.synthetic import TestDesign, make_testset

VELOCITIES = (100.0, 200.0, 300.0, 400.0)
STD = {"R_D_flight": 0.02, "e": 0.01, "D_c": 0.05, "height": 0.02, "width": 0.02}
TARGETS = ["R_D_flight", "e", "D_c", "height", "width"]
RATE_REF = 3e7
SEED = 2026
Z_MAX = 2.0
OUT = Path(__file__).resolve().parent / "results" / "impact_calibration_recovery.json"


def flow_scale(p):
    return p.tau_hat * RATE_REF ** (1.0 / p.m)


def recovery(label, exps, start, true, model, executor, curves=None):
    t0 = time.perf_counter()
    cal = ImpactCalibration(exps, start, ["m"], model=model, targets=TARGETS, executor=executor, curves=curves,
                            aux={"S": (flow_scale(start), 1e7, 1e10)}, expr={"tau_hat": f"S / {RATE_REF:g}**(1/m)"},
                            progress=1, say=lambda m: print(f"[{label}] {m}", flush=True))
    res = cal.fit()
    wall = time.perf_counter() - t0
    P = res.minimizer_result.params
    truth = {"tau_hat": true.tau_hat, "m": true.m, "S": flow_scale(true)}
    st = {"tau_hat": start.tau_hat, "m": start.m, "S": flow_scale(start)}
    rows = {}
    for n in ("tau_hat", "m", "S"):
        se = P[n].stderr
        z = (P[n].value - truth[n]) / se if se else float("nan")
        rows[n] = {"true": truth[n], "start": st[n], "fitted": P[n].value, "stderr": se, "z": z,
                   "passed": bool(abs(z) <= Z_MAX)}
    out = {"parameters": rows, "correlation_S_m": P["m"].correl.get("S"), "chisqr": float(res.minimizer_result.chisqr),
           "scale_covar": res.scale_covar, "nfev": res.nfev, "launches": res.n_simulations["launches"],
           "impacts": res.n_simulations["impacts"], "wall_time_s": wall, "nmad_percent": res.nmad,
           "targets": res.table.to_dict(orient="records"), "warnings": res.warnings,
           "curves_set_nmad_percent": None if res.curves is None else res.curves.set_nmad,
           "passed": all(r["passed"] for r in rows.values())}
    print(f"[{label}] " + "; ".join(f"{n}: true {r['true']:.5g}, start {r['start']:.5g}, fitted {r['fitted']:.5g} "
                                    f"+- {r['stderr']:.3g} (z {r['z']:+.2f})" for n, r in rows.items()))
    print(f"[{label}] {res.nfev} evaluations, {out['launches']} launches + {out['impacts']} impacts in {wall:.0f} s; "
          f"passed: {out['passed']}", flush=True)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--divisions", type=int, default=16)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", type=Path, default=OUT)
    args = ap.parse_args()
    t_all = time.perf_counter()
    p0 = bcpmat.presets.table2()
    true = p0.replace(tau_hat=p0.tau_hat * 1.10, m=p0.m * 0.90)
    model = ImpactModel(simulate="launch", divisions=args.divisions)
    result = {"design": {"velocities_m_per_s": VELOCITIES, "std": STD, "targets": TARGETS, "seed": SEED,
                         "rate_ref_1_per_s": RATE_REF, "z_max": Z_MAX, "model": model.__dict__,
                         "truth": {"tau_hat": true.tau_hat, "m": true.m}, "start": {"tau_hat": p0.tau_hat, "m": p0.m},
                         "note": "synthetic targets from the same FE model that is fitted"},
              "commit": subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                                       cwd=Path(__file__).parent).stdout.strip(),
              "impact_worktree_modified": bool(subprocess.run(["git", "status", "--porcelain", "--", "impact"],
                                                              capture_output=True, text=True,
                                                              cwd=Path(__file__).resolve().parents[1]).stdout.strip()),
              "load_average": os.getloadavg()}
    ex = process_pool(args.workers) if args.workers > 1 else None
    try:
        t0 = time.perf_counter()
        probes = [ImpactTarget(f"v{v:g}", v, None, False, "I") for v in VELOCITIES]
        sens = sensitivities(probes, p0, ["tau_hat", "m"], model, rel_step=0.05, executor=ex)
        # derivative in units of the target's scatter (the post-impact R_D with 0.02, the paper's)
        sens["per_std"] = [d / (STD.get(k, 0.02) * (abs(v) if k in ("D_c", "height", "width") else 1.0))
                           for d, k, v in zip(sens["d_dlnp"], sens["target"], sens["value"])]
        result["sensitivities"] = {"rel_step": 0.05, "wall_time_s": time.perf_counter() - t0,
                                   "rows": sens.to_dict(orient="records")}
        print(sens.to_string(index=False), flush=True)
        exps, clean = synthetic_experiments(true, VELOCITIES, model, std=STD, seed=SEED, executor=ex)
        result["clean_outputs"] = clean
        result["A_impacts_only"] = recovery("A", exps, p0, true, model, ex)
        design = [TestDesign("compression", r, 293.0, 0.6, 60) for r in (1e-3, 1e3)]
        curves = make_testset(true, design, noise=0.01, seed=SEED, name="synthetic curves")
        result["B_combined"] = recovery("B", exps, p0, true, model, ex, curves=curves)
    finally:
        if ex is not None:
            ex.shutdown()
    result["wall_time_s"] = time.perf_counter() - t_all
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=1, default=float))
    print(f"wrote {args.out} ({result['wall_time_s']:.0f} s)")


if __name__ == "__main__":
    main()
