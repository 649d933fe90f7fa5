"""Why our launch is gentle (docs/impact.md "Launch: the paper's numbers"): how fast the membrane
accelerates the particle, against the flat-contact impedance bound, for the Table 1 pad and for
two variants that remove the suspects (drive geometry, mesh).

    python benchmarks/launch_coupling.py [--divisions 30]

Cases (particle D_p/--divisions, Table 2 material):
- ``table1``: the production model (R_b = 100 µm ball, graded membrane, V_b = 200 m/s);
- ``fine_mesh``: the same on a uniform-ish membrane mesh (cells <= 1 µm, radius 150 µm);
- ``flat_drive``: a R_b = 1 mm ball (a nearly plane drive: its contact radius reaches the 80 µm
  thickness in ~20 ns) on the fine mesh, V_b = 150 m/s.

Per case: terminal velocity, peak acceleration, times to 25/50/75/90 % of the terminal velocity
from t_ac = 0, the relaxation time tau of an exponential fitted to them, and the mean contact
pressure at the peak (m a / (pi R^2)).  The flat-contact bound: a slab of the sphere's areal mass
m_A = rho_p 2 D_p / 3 pushed by the membrane (impedance Z = rho U at the Rankine-Hugoniot speed U)
relaxes with tau_flat = m_A / Z and peaks at a = 2 u Z / m_A.  Writes
``benchmarks/results/launch_coupling.json``.
"""
from __future__ import annotations

import argparse
import json
import math
import subprocess
from pathlib import Path

import numpy as np

RESULTS = Path(__file__).resolve().parent / "results" / "launch_coupling.json"
CASES = {"table1": dict(ball_velocity=200.0),
         "fine_mesh": dict(ball_velocity=200.0, membrane_max_size=1e-6, membrane_radius=150e-6),
         "flat_drive": dict(ball_velocity=150.0, ball_radius=1e-3, membrane_max_size=1e-6, membrane_radius=150e-6)}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--divisions", type=int, default=30)
    args = ap.parse_args(argv)
    from scipy.optimize import brentq

    from impact.hyperelastic import pdms_table1
    from impact.launch import launch_model, launch_summary, run_launch

    mem = pdms_table1()
    res = {"divisions": args.divisions, "cases": {},
           "commit": subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                                    cwd=Path(__file__).parent).stdout.strip()}
    for name, kw in CASES.items():
        kw = dict(kw)
        vb = kw.pop("ball_velocity")
        sim = launch_model(vb, divisions=args.divisions, **kw)
        s = launch_summary(sim, run_launch(sim))
        t = np.asarray(s["history"]["time_s"])
        v = np.asarray(s["history"]["velocity_m_per_s"])
        vt, t0 = s["terminal_velocity_m_per_s"], s["t_acceleration_start_s"]
        fr = (0.25, 0.5, 0.75, 0.9)
        times = [float(t[np.argmax(v > f * vt)] - t0) for f in fr]
        tau = float(np.mean([ti / -math.log(1 - f) for ti, f in zip(times, fr)]))
        blk = sim.blocks[sim.body_index("particle")]
        m = float(sim.mass[blk.n0:blk.n1].sum())
        R = float(blk.body.mesh.nodes[:, 0].max())
        D = 2 * R
        rho_p = m / (4 / 3 * math.pi * R ** 3)
        # the flat-contact bound with the incident particle velocity u = v_t / 2 (free-surface doubling)
        u = 0.5 * vt

        def p_zz(J):
            return -mem.stress(np.array([[1.0, 0.0, 0.0, J, 1.0]]))[0][0, 1]
        J = brentq(lambda J: p_zz(J) - mem.rho * u * u / (1 - J), 0.2, 1 - 1e-9)
        Z = mem.rho * u / (1 - J)
        mA = rho_p * 2 * D / 3
        res["cases"][name] = {
            "model": {"ball_velocity": vb, **kw}, "terminal_velocity_m_per_s": vt,
            "peak_acceleration_g": s["peak_acceleration_g"], "times_to_fraction_ns": dict(zip(map(str, fr),
                                                                                      [x * 1e9 for x in times])),
            "tau_ns": tau * 1e9, "launch_duration_ns": s["launch_duration_s"] * 1e9,
            "peak_mean_contact_pressure_MPa": m * s["peak_acceleration_m_per_s2"] / (math.pi * R * R) / 1e6,
            "max_eps_p": s["max_eps_p"], "deformation_ratio": s["deformation_ratio"],
            "flat_bound": {"Z_Pa_s_per_m": Z, "tau_ns": mA / Z * 1e9, "peak_acceleration_g": 2 * u * Z / mA / 9.81},
            "elements": {b.body.name: b.e1 - b.e0 for b in sim.blocks}, "wall_s": s["wall_time_s"]}
        c = res["cases"][name]
        print(f"{name:10s} v_t {vt:6.1f} m/s  peak {c['peak_acceleration_g']:.3g} g  tau {c['tau_ns']:5.1f} ns "
              f"(flat bound {c['flat_bound']['tau_ns']:.1f} ns, {c['flat_bound']['peak_acceleration_g']:.3g} g)  "
              f"p_peak {c['peak_mean_contact_pressure_MPa']:.0f} MPa  eps_p {c['max_eps_p']:.4f}", flush=True)
        RESULTS.write_text(json.dumps(res, indent=1))


if __name__ == "__main__":
    main()
