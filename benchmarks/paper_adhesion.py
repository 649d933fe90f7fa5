"""Reproduce the paper's adhesion results (section 5.2, Figs. 6b, 15d, 16-19, Table 3) with the
Table 2 material, the Table 3 adhesion and the Table 1 silicon: one command regenerates the
table of docs/impact.md ("Adhesion: the paper's numbers").

    python benchmarks/paper_adhesion.py [--divisions 60] [--variant-divisions 30] [--workers 2]

1. A sweep 50:600:25 m/s at D_p/--divisions with bisection refinement: bonded or not at 100, 300,
   500 m/s, v_c1 and v_c2, G_c at the two ends of the window; max eps_p, temperature rise and
   plastic dissipation at 100/300/500 m/s; the same three impacts without adhesion.
2. Where the hottest element sits at 500 m/s, with and without the bonded interface.
3. A 1000 m/s impact: how far it gets (network N locks: a model limit).
4. How the bonding window moves with the region rule (temperature switch 310/330/350 K, the
   separation-rate rule, fixed regions) at D_p/--variant-divisions.

Writes ``benchmarks/results/paper_adhesion.json`` and prints the tables.
"""
from __future__ import annotations

import argparse
import json
import platform
import subprocess
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from bcpmat.jsonable import to_jsonable

RESULTS = Path(__file__).resolve().parent / "results" / "paper_adhesion.json"
PAPER = {"bonded": {100: False, 300: True, 500: False}, "v_c1": 140.0, "v_c2": 500.0,
         "max_eps_p": {100: 0.35, 300: 1.72, 500: 1.94}, "dT": {100: 22.0, 300: 125.0, 500: 255.0},
         "plastic_nJ": {100: 9.0, 300: 89.0, 500: 181.0}, "gc_ends": (9.3, 48.0)}


def _hot_spot(summary_dir, sim=None):
    """Where the hottest particle element is: radius and height above the particle's lowest point,
    in units of D_p, and whether it touches the interface (within two elements)."""
    from impact.outputs import load_panel
    p = load_panel(Path(summary_dir) / "panel_final.npz")
    T = p["fields"]["temperature_K"]
    k = int(np.argmax(T))
    c = p["particle"][k].mean(axis=0)            # µm
    D = p["D_um"]
    zmin = p["particle"][..., 1].min()
    h = np.sqrt(np.mean(np.sum(np.diff(p["particle"][k], axis=0) ** 2, axis=1)))
    return {"T_max_K": float(T[k]), "r_over_Dp": float(c[0] / D), "z_over_Dp": float((c[1] - zmin) / D),
            "at_interface": bool(c[1] - zmin < 2.5 * h)}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--divisions", type=int, default=60)
    ap.add_argument("--variant-divisions", type=int, default=30)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default="/tmp/paper_adhesion")
    ap.add_argument("--no-write", action="store_true")
    a = ap.parse_args(argv)
    from impact.cohesive import table3
    from impact.runs import run_impact_case
    from impact.sweep import parse_velocities, run_sweep
    out = Path(a.out)
    t0 = time.perf_counter()
    res = {"date": time.strftime("%Y-%m-%d %H:%M"), "machine": platform.processor() or platform.machine(),
           "divisions": a.divisions, "variant_divisions": a.variant_divisions, "paper": PAPER}
    try:
        res["commit"] = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                                       cwd=Path(__file__).parent).stdout.strip()
    except OSError:
        res["commit"] = ""
    # 1. the sweep with Table 3
    sw = run_sweep(parse_velocities("50:600:25"), out / "sweep_table3", adhesion=table3(), divisions=a.divisions,
                   workers=a.workers, refine_steps=3)
    rows, win = sw["rows"], sw["window"]
    res["window"] = {k: win[k] for k in ("v_c1_m_per_s", "v_c1_uncertainty_m_per_s", "v_c2_m_per_s",
                                         "v_c2_uncertainty_m_per_s", "transitions", "notes", "wall_time_s")}
    bonded_v = sorted(v for v, r in rows.items() if r.get("bonded"))
    ends = {}
    if bonded_v:
        for name, v in (("low", bonded_v[0]), ("high", bonded_v[-1])):
            ends[name] = {"velocity_m_per_s": v, "gc_latched_mean_J_per_m2": rows[v]["gc_latched_mean_J_per_m2"]}
    res["gc_window_ends"] = ends
    table = {}
    for v in (100.0, 300.0, 500.0):
        r = rows[v]
        table[int(v)] = {"bonded": r["bonded"], "outcome": r["outcome"], "e": r["coefficient_of_restitution"],
                         "max_eps_p": r["max_eps_p"], "dT_K": r["max_temperature_K"] - 293.0,
                         "plastic_nJ": r["plastic_dissipation_J"] * 1e9,
                         "cohesive_nJ": (r["cohesive_dissipation_J"] or 0.0) * 1e9,
                         "hot_spot": _hot_spot(out / "sweep_table3" / "runs" / f"v{v:07.2f}")}
    res["with_table3"] = table
    # the same without adhesion (frictional contact only)
    nofr = {}
    for v in (100.0, 300.0, 500.0):
        s = run_impact_case(v, out / f"no_adhesion_v{v:g}", divisions=a.divisions, vtk=False, png=False)
        sim = s.pop("_sim")
        from impact.outputs import run_panel, save_panel
        save_panel(run_panel(sim, sim.snapshot(), f"{v:g} m/s"), out / f"no_adhesion_v{v:g}" / "panel_final.npz")
        nofr[int(v)] = {"outcome": s["outcome"], "e": s["coefficient_of_restitution"],
                        "max_eps_p": s["max_eps_p_history"], "dT_K": s["max_temperature_K"] - 293.0,
                        "plastic_nJ": s["plastic_dissipation_J"] * 1e9,
                        "hot_spot": _hot_spot(out / f"no_adhesion_v{v:g}")}
    res["without_adhesion"] = nofr
    # 3. 1000 m/s
    try:
        s = run_impact_case(1000.0, None, divisions=a.divisions, adhesion=table3())
        s.pop("_sim")
        res["v1000"] = {"outcome": s["outcome"], "end_time_s": s["end_time_s"], "error": None}
    except Exception as exc:  # noqa: BLE001 - the model's limit is the result here
        res["v1000"] = {"outcome": "failed", "error": f"{type(exc).__name__}: {exc}"}
    # 4. the region rule
    variants = {"temperature 330 K (default)": table3(),
                "temperature 310 K": replace(table3(), region_switch=310.0),
                "temperature 350 K": replace(table3(), region_switch=350.0),
                "rate 11 m/s": replace(table3(), region_rule="rate", region_switch=11.0),
                "region I only": replace(table3(), region_rule="I"),
                "region III only": replace(table3(), region_rule="III"),
                "T_s, rate clamped to Table 3's ranges": replace(table3(), outside_range="clamp"),
                "clamped, rate rule 11 m/s": replace(table3(), outside_range="clamp", region_rule="rate",
                                                     region_switch=11.0),
                "bonding only at T_s >= 330 K": replace(table3(), bonding="threshold", bond_temperature=330.0),
                "latched at damage onset": replace(table3(), latch_fraction=1.0)}
    var = {}
    for name, law in variants.items():
        w = run_sweep(parse_velocities("50:600:50"), out / f"variant_{name.replace(' ', '_')}", adhesion=law,
                      divisions=a.variant_divisions, workers=a.workers, refine_steps=2, progress=None)["window"]
        var[name] = {k: w[k] for k in ("v_c1_m_per_s", "v_c1_uncertainty_m_per_s", "v_c2_m_per_s",
                                       "v_c2_uncertainty_m_per_s", "notes", "bonded_velocities_m_per_s")}
        print(f"  rule {name}: v_c1 = {w['v_c1_m_per_s']}, v_c2 = {w['v_c2_m_per_s']}, bonded {w['bonded_velocities_m_per_s']}")
    res["rule_variants"] = var
    res["wall_time_s"] = time.perf_counter() - t0
    _print(res)
    if not a.no_write:
        RESULTS.write_text(json.dumps(to_jsonable(res), indent=1) + "\n")
        print(f"wrote {RESULTS}")
    return res


def _print(res):
    P = PAPER
    t = res["with_table3"]
    print("| quantity | paper | ours | ratio |")
    print("|---|---|---|---|")
    for v in (100, 300, 500):
        print(f"| bonded at {v} m/s | {P['bonded'][v]} | {t[v]['bonded']} ({t[v]['outcome']}, e = {t[v]['e']:.3f}) | |")
    w = res["window"]
    for key, pk in (("v_c1_m_per_s", "v_c1"), ("v_c2_m_per_s", "v_c2")):
        ours = w[key]
        print(f"| {pk} (m/s) | {P[pk]:g} | {'-' if ours is None else f'{ours:.0f}'} | "
              f"{'-' if ours is None else f'{ours / P[pk]:.2f}'} |")
    for q, unit, key in (("max eps_p", "", "max_eps_p"), ("temperature rise", " (K)", "dT_K"),
                         ("plastic dissipation", " (nJ)", "plastic_nJ")):
        pk = {"max_eps_p": "max_eps_p", "dT_K": "dT", "plastic_nJ": "plastic_nJ"}[key]
        for v in (100, 300, 500):
            o = t[v][key]
            print(f"| {q} at {v} m/s{unit} | {P[pk][v]:g} | {o:.3g} | {o / P[pk][v]:.2f} |")
    for name, pv in zip(("low", "high"), P["gc_ends"]):
        e = res["gc_window_ends"].get(name)
        if e:
            print(f"| G_c at the {name} end ({e['velocity_m_per_s']:g} m/s) (J/m^2) | {pv:g} | "
                  f"{e['gc_latched_mean_J_per_m2']:.3g} | {e['gc_latched_mean_J_per_m2'] / pv:.2f} |")
    print("without adhesion:", {v: {k: round(x, 3) if isinstance(x, float) else x for k, x in d.items() if k != "hot_spot"}
                                for v, d in res["without_adhesion"].items()})
    print("hot spots:", {v: t[v]["hot_spot"] for v in t}, {v: d["hot_spot"] for v, d in res["without_adhesion"].items()})
    print("1000 m/s:", res["v1000"])


if __name__ == "__main__":
    main()
