"""Cross-check of the benchmark's reference simulator (``refsim``) against ``bcpmat``'s drivers.

The only place where the benchmark imports ``bcpmat``'s simulation code: once, to show that the two
independent implementations of eqs. 4-11 agree (they share no code).  Cases: the Table 2 preset in
compression and tension, isothermal and adiabatic, at three temperatures, 1e-3 to 5e3 1/s, and one
Hopkinson history with a loading ramp (``drivers.strain_history`` on the sampled history).  For each
case: the largest stress difference over the output points (strain 0.005 to the end) relative to the
local stress and relative to the curve's peak (the drivers' error control is stated in the latter:
1e-3, docs/drivers.md), the largest temperature difference, with the drivers' default accuracy and
with fixed increments.

    python benchmarks/diagnosis_benchmark/crosscheck.py   # writes benchmarks/results/diagnostics_v2/crosscheck.json
"""
from __future__ import annotations

import json
import platform
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(ROOT))

import refsim  # noqa: E402

OUT = ROOT / "benchmarks" / "results" / "diagnostics_v2" / "crosscheck.json"
#: (mode, rate 1/s, temperature K, adiabatic, strain max, loading ramp s)
CASES = [("compression", 1e-3, 293.0, False, 0.8, 0.0), ("compression", 1e-1, 253.0, False, 0.8, 0.0),
         ("compression", 1e-3, 333.0, False, 0.8, 0.0), ("tension", 1e-3, 293.0, False, 0.35, 0.0),
         ("tension", 1e-1, 293.0, False, 0.35, 0.0), ("compression", 1.0, 293.0, True, 0.8, 0.0),
         ("compression", 1e3, 293.0, True, 0.6, 0.0), ("compression", 5e3, 293.0, True, 0.5, 0.0),
         ("compression", 2e3, 293.0, True, 0.5, 1e-5)]


def run(fixed_steps=(400, 2000, 8000)):
    import bcpmat
    from bcpmat import drivers

    mat = bcpmat.Material(bcpmat.presets.table2())
    rm = refsim.RefMaterial({})
    rows = []
    for mode, rate, T, adi, emax, ramp in CASES:
        x = np.linspace(0.005, emax, 60)
        t0 = time.perf_counter()
        s_ref, th_ref, t_ref = refsim.simulate(rm, mode, rate, x, T, adi, ramp_s=ramp)
        t_ref_s = time.perf_counter() - t0
        thermal = "adiabatic" if adi else "isothermal"
        row = {"mode": mode, "rate": rate, "temperature_K": T, "thermal": thermal, "ramp_s": ramp,
               "reference_s": t_ref_s, "peak_stress_MPa": float(s_ref.max() / 1e6),
               "final_temperature_K": float(th_ref[-1])}

        def compare(df, key):
            if ramp > 0:
                p = np.interp(t_ref, df["time_s"], df["true_stress_MPa_mag"]) * 1e6
                th = np.interp(t_ref, df["time_s"], df["temperature_K"])
            else:
                p = np.interp(x, df["true_strain_mag"], df["true_stress_MPa_mag"]) * 1e6
                th = np.interp(x, df["true_strain_mag"], df["temperature_K"])
            row[key] = {"max_rel_stress_diff": float(np.max(np.abs(p - s_ref) / s_ref)),
                        "max_diff_over_peak": float(np.max(np.abs(p - s_ref)) / s_ref.max()),
                        "max_temperature_diff_K": float(np.max(np.abs(th - th_ref)))}

        if ramp > 0:
            t_hist = np.linspace(0.0, t_ref[-1], 400)
            eps, _ = refsim.strain_path(rate, ramp)
            e_hist = np.array([eps(t) for t in t_hist])
            compare(drivers.strain_history(mat, t_hist, e_hist, mode, T, thermal), "default")
        else:
            compare(drivers.uniaxial_stress(mat, rate, emax, mode, temperature=T, thermal=thermal), "default")
            for n in fixed_steps:
                compare(drivers.uniaxial_stress(mat, rate, emax, mode, n, T, thermal), f"n_steps_{n}")
        rows.append(row)
        print(f"{mode:11s} {rate:8.0e} 1/s {T:5.0f} K {thermal:10s} ramp {ramp:g}: default "
              f"{100 * row['default']['max_rel_stress_diff']:.4f} % of the local stress, "
              f"{100 * row['default']['max_diff_over_peak']:.4f} % of the peak, "
              f"{row['default']['max_temperature_diff_K']:.4f} K (reference {t_ref_s:.2f} s)", flush=True)
    return rows


def main():
    rows = run()
    commit = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True, cwd=ROOT).stdout.strip()
    out = {"what": "refsim (benchmarks/diagnosis_benchmark/refsim.py, scipy Radau rtol 1e-8) vs bcpmat.drivers, "
                   "Table 2 preset; largest relative stress difference over 60 points from strain 0.005",
           "commit": commit, "machine": platform.processor() or platform.machine(), "date": time.strftime("%Y-%m-%d %H:%M"),
           "cases": rows,
           "max_rel_stress_diff_default": max(r["default"]["max_rel_stress_diff"] for r in rows),
           "max_diff_over_peak_default": max(r["default"]["max_diff_over_peak"] for r in rows)}
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps(out, indent=2) + "\n")
    print(f"largest difference with the drivers' default accuracy: {100 * out['max_rel_stress_diff_default']:.4f} % "
          f"of the local stress, {100 * out['max_diff_over_peak_default']:.4f} % of the peak; wrote {OUT}")


if __name__ == "__main__":
    main()
