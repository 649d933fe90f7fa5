"""Hourglass energy against internal energy at the end of three impacts (docs/impact.md,
"Hourglass check"): BCP (Table 2) at 300 m/s on silicon at D_p/30 (300 ns), the Wilkins-Guinan
copper Taylor bar at 210 m/s (n_r 8, n_z 50, 80 µs) and a 16.4 µm Johnson-Cook copper particle at
250 m/s on silicon at D_p/30 (150 ns).  Writes ``benchmarks/results/impact_hourglass.json``.

    python benchmarks/hourglass_ratios.py
"""
from __future__ import annotations

import json
import subprocess
from pathlib import Path

RESULTS = Path(__file__).resolve().parent / "results" / "impact_hourglass.json"


def main():
    from impact.materials import ofhc_copper
    from impact.models import particle_impact, taylor_bar

    cases = {"bcp_300_D30": (lambda: particle_impact(300.0, divisions=30), 300e-9),
             "cu_taylor_210": (lambda: taylor_bar(210.0), 80e-6),
             "cu_particle_250_D30": (lambda: particle_impact(250.0, divisions=30, material=ofhc_copper()), 150e-9)}
    out = {"commit": subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                                    cwd=Path(__file__).parent).stdout.strip(), "cases": {}}
    for name, (build, t_end) in cases.items():
        sim = build()
        sim.run(t_end)
        e = sim.energy()
        out["cases"][name] = {"hourglass_J": e.hourglass, "internal_J": e.internal,
                              "ratio": e.hourglass / e.internal, "balance_error": e.balance_error}
        print(f"{name:22s} hourglass / internal = {e.hourglass / e.internal:.4%}", flush=True)
    RESULTS.write_text(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
