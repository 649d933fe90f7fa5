"""Benchmark of the impact solver (issue 5, Performance).

A 16.4 µm BCP particle (bcpmat Table 2 preset) at 300 m/s on the elastic Table 1 silicon
substrate, D_p/60 mesh, 300 ns simulated.  Target: < 60 s wall on the 2-core machine, and the
element-updates per second of the elastic substrate kernel (aim >= 5e6).

    python benchmarks/bench_impact.py [--divisions 60] [--time-ns 300] [--serial] [--json F]

Verification studies (numbers quoted in docs/impact.md):

    python benchmarks/bench_impact.py --study convergence   # BCP 300 m/s, D_p/30, /45, /60
    python benchmarks/bench_impact.py --study hertz         # elastic sphere vs Hertz, rigid + silicon
    python benchmarks/bench_impact.py --study bar           # elastic bar, 2L/c
    python benchmarks/bench_impact.py --study taylor        # Cu Taylor bars vs Wilkins-Guinan
    python benchmarks/bench_impact.py --study fig19 --out DIR  # T at 100 ns after impact, 75-550 m/s

Each study (and the benchmark itself) writes its table with the machine, date and commit it was
run at to ``benchmarks/results/impact_<study>.json`` (``impact_benchmark.json``; another folder
with ``--results-dir``, none with ``--no-results``).  The committed files are the source of the
tables in docs/impact.md.
"""
from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
RESULTS = REPO / "benchmarks" / "results"


def _load():
    return [round(x, 2) for x in os.getloadavg()] if hasattr(os, "getloadavg") else None


def run_info() -> dict:
    """Machine, date and commit a result was produced at."""
    def git(*args):
        try:
            return subprocess.run(["git", *args], cwd=REPO, capture_output=True, text=True,
                                  check=True).stdout.strip()
        except (OSError, subprocess.CalledProcessError):
            return None
    status = git("status", "--porcelain", "--untracked-files=no")
    cpu = None
    try:
        cpu = next(line.split(":", 1)[1].strip() for line in open("/proc/cpuinfo")
                   if line.startswith("model name"))
    except (OSError, StopIteration):
        cpu = platform.processor() or None
    import numba  # noqa: PLC0415
    import numpy  # noqa: PLC0415
    return {"date_utc": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
            "commit": git("rev-parse", "HEAD"),
            "working_tree_modified": None if status is None else bool(status),
            "host": platform.node(), "cpu": cpu, "cpu_count": os.cpu_count(),
            "load_average_at_start": _load(),
            "python": platform.python_version(), "numpy": numpy.__version__,
            "numba": numba.__version__, "command": " ".join(["python", *sys.argv])}


def write_results(name: str, rows, info: dict, wall_s: float, results_dir=RESULTS, **extra):
    """``<results_dir>/impact_<name>.json``: run info, wall time and the rows."""
    d = Path(results_dir)
    d.mkdir(parents=True, exist_ok=True)
    path = d / f"impact_{name}.json"
    info = dict(info, wall_s=round(wall_s, 2),
                load_average_at_end=_load())
    from bcpmat.jsonable import to_jsonable  # noqa: PLC0415
    path.write_text(json.dumps(to_jsonable({"study": name, "run": info, **extra, "rows": rows}),
                               indent=2) + "\n")
    print(f"wrote {path}", flush=True)
    return path


def study_convergence(time_ns=60.0):
    """BCP 300 m/s on silicon, mu = 0.3, D_p/30, /45, /60, 60 ns: the configuration of
    tests/impact/test_impact_bcp.py::test_mesh_convergence_bcp_300 (contact ends at ~25 ns)."""
    from impact.metrics import impact_summary
    from impact.models import particle_impact
    rows = []
    for nd in (30, 45, 60):
        t0 = time.perf_counter()
        sim = particle_impact(300.0, divisions=nd, history_every=20)
        sim.run(time_ns * 1e-9)
        s = impact_summary(sim)
        rows.append({"divisions": nd, "h_um": 16.4 / nd,
                     "cor": s["coefficient_of_restitution"],
                     "contact_diameter_um": s["contact_diameter_m"] * 1e6,
                     "deformation_ratio": s["deformation_ratio"],
                     "max_eps_p": s["max_eps_p_history"], "max_T_K": s["max_temperature_K"],
                     "plastic_nJ": s["plastic_dissipation_J"] * 1e9,
                     "friction_nJ": s["frictional_dissipation_J"] * 1e9,
                     "contact_time_ns": (s["contact_time_s"] or float("nan")) * 1e9,
                     "mean_rate_1_per_s": s["mean_strain_rate_during_contact_1_per_s"],
                     "energy_error": s["max_abs_energy_balance_error"],
                     "wall_s": time.perf_counter() - t0})
        print(rows[-1], flush=True)
    return rows


def study_hertz():
    """Elastic steel sphere (E = 200 GPa, nu = 0.3, rho = 7800, D = 16.4 µm, mu = 0) against
    Hertz: on a rigid plane (E* = E/(1-nu^2)) and on the Table 1 silicon block
    (1/E* = (1-nu1^2)/E1 + (1-nu2^2)/E2).  The rows D/80 rigid and D/60 silicon at
    delta/R = 0.01 are the configurations of tests/impact/test_impact_elastic_verification.py."""
    import numpy as np
    from scipy.integrate import quad

    from impact.materials import LinearElastic, silicon_table1
    from impact.metrics import impact_summary
    from impact.models import particle_impact, sphere_on_wall
    E, nu, rho, D = 200e9, 0.3, 7800.0, 16.4e-6
    R = D / 2
    si = silicon_table1()
    rows = []
    for target, nd, dR in (("rigid", 40, 0.01), ("rigid", 80, 0.01), ("rigid", 120, 0.01),
                           ("rigid", 80, 0.02), ("silicon", 60, 0.01), ("silicon", 80, 0.01)):
        t0 = time.perf_counter()
        Es = E / (1 - nu ** 2)
        if target == "silicon":
            Es = 1 / ((1 - nu ** 2) / E + (1 - si.nu ** 2) / si.E)
        v = np.sqrt(dR ** 2.5 * Es / (rho * 5 * np.pi / 4))
        m = rho * 4 / 3 * np.pi * R ** 3
        dmax = (15 * m * v ** 2 / (16 * Es * np.sqrt(R))) ** 0.4
        Fm, am = 4 / 3 * Es * np.sqrt(R) * dmax ** 1.5, np.sqrt(R * dmax)
        tc = 2 * dmax / v * quad(lambda x: 1 / np.sqrt(1 - x ** 2.5), 0, 1)[0]
        if target == "rigid":
            sim = sphere_on_wall(v, D, nd, LinearElastic(E=E, nu=nu, rho=rho), history_every=2)
        else:
            sim = particle_impact(v, divisions=nd, material={"kind": "linear_elastic", "E": E,
                                                             "nu": nu, "rho": rho},
                                  friction=0.0, history_every=2, gap_factor=0.001)
        sim.run(1.3 * tc)
        s = impact_summary(sim)
        rows.append({"target": target, "divisions": nd, "delta_over_R": dR, "v": v,
                     "contact_time_err": s["contact_time_s"] / tc - 1,
                     "peak_force_err": s["peak_contact_force_N"] / Fm - 1,
                     "contact_radius_err": s["contact_diameter_m"] / 2 / am - 1,
                     "cor": s["coefficient_of_restitution"],
                     "energy_error": s["max_abs_energy_balance_error"],
                     "wall_s": time.perf_counter() - t0})
        print(rows[-1], flush=True)
    return rows


def study_bar():
    import numpy as np

    from impact.materials import LinearElastic
    from impact.metrics import impact_summary
    from impact.models import bar_on_wall
    rows = []
    L, a, E, rho = 10e-3, 0.5e-3, 200e9, 8000.0
    c = np.sqrt(E / rho)
    for nz in (80, 160, 320):
        sim = bar_on_wall(10.0, L, a, 2, nz, LinearElastic(E=E, nu=0.0, rho=rho),
                          history_every=1)
        sim.run(1.3 * 2 * L / c)
        s = impact_summary(sim)
        rows.append({"n_z": nz, "contact_time_over_2L_c": s["contact_time_s"] / (2 * L / c),
                     "rebound_over_impact": s["rebound_velocity_m_per_s"] / 10.0,
                     "peak_force_over_rho_c_v_A": s["peak_contact_force_N"]
                     / (rho * c * 10.0 * np.pi * a ** 2),
                     "energy_error": s["max_abs_energy_balance_error"]})
        print(rows[-1], flush=True)
    return rows


def study_taylor():
    """Johnson-Cook OFHC Cu Taylor bars (rigid frictionless wall) against Wilkins-Guinan: final
    length Lf, the error of Lf and of the shortening L0 - Lf, impact-face diameter, energy
    balance and plastic fraction; at 210 m/s the outline r(z) at the heights of the measured
    profile.  The 8x50 rows at 153, 183, 210 m/s are tests/impact/test_impact_taylor.py's."""
    import numpy as np
    import pandas as pd

    from impact.models import taylor_bar
    ddir = REPO / "data/external/taylor_cu_wilkins_guinan"
    data = pd.read_csv(ddir / "taylor_cu_lengths.csv")
    prof = pd.read_csv(ddir / "taylor_cu_profile_210.csv")
    # the outline points between the impact face and the undeformed top
    pz = prof[(prof["z_mm"] > 0) & (prof["r_mm"] > 3.82)]
    rows = []
    for (nr, nz) in ((8, 50), (12, 75)):
        for _, r in data.iterrows():
            t0 = time.perf_counter()
            sim = taylor_bar(float(r["velocity_m_per_s"]), n_r=nr, n_z=nz, history_every=20)
            sim.run(150e-6, stop_when=lambda s: s.t > 20e-6 and s.ke_body.sum() < 1e-3 * s.E0)
            Lf = (sim.x[:, 1].max() - sim.x[:, 1].min()) * 1e3
            L0 = float(r["L0_mm"])
            h = sim.history_arrays()
            en = sim.energy()
            row = {"mesh": f"{nr}x{nz}", "v": float(r["velocity_m_per_s"]), "Lf_mm": Lf,
                   "Lf_measured_mm": float(r["Lf_mm"]), "err": Lf / r["Lf_mm"] - 1,
                   "shortening_err": (L0 - Lf) / (L0 - r["Lf_mm"]) - 1,
                   "face_diameter_mm": 2 * sim.x[:, 0].max() * 1e3,
                   "max_eps_p": float(sim.eps_p.max()), "max_T_K": float(sim.theta.max()),
                   "energy_error": float(np.max(np.abs(h["energy_balance_error"]))),
                   "plastic_fraction": en.plastic / en.initial,
                   "stopped_at_us": sim.events.get("stopped_early_at_s", float("nan")) * 1e6,
                   "wall_s": time.perf_counter() - t0}
            if r["velocity_m_per_s"] == 210:
                # outer surface (reference r = radius), heights above the impact face
                outer = np.flatnonzero(np.isclose(sim.X[:, 0], sim.X[:, 0].max()))
                outer = outer[np.argsort(sim.X[outer, 1])]
                z = (sim.x[outer, 1] - sim.x[:, 1].min()) * 1e3
                rr = sim.x[outer, 0] * 1e3
                row["profile_z_mm"] = pz["z_mm"].round(3).tolist()
                row["profile_r_mm"] = np.interp(pz["z_mm"], z, rr).round(3).tolist()
                row["profile_r_measured_mm"] = pz["r_mm"].round(3).tolist()
            rows.append(row)
            print(rows[-1], flush=True)
    return rows


def study_fig19(out="fig19", divisions=30, velocities=(75, 140, 210, 300, 400, 550)):
    """Paper Fig. 19: particle temperature 100 ns after impact for a range of impact velocities,
    T > T_g = 378 K grey, plus Figs. 16/17 style panels (eps_p, T) for each velocity."""
    from impact.metrics import impact_summary
    from impact.models import particle_impact
    from impact.outputs import plot_field_panels, plot_runs

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    items, rows = [], []
    for v in velocities:
        t0 = time.perf_counter()
        sim = particle_impact(float(v), divisions=divisions, history_every=20)
        tau = 16.4e-6 / v
        times = [0.1 * tau, 0.25 * tau, 0.5 * tau, 100e-9]
        sim.run(100e-9 + 1e-12, snapshot_times=times)
        s = impact_summary(sim)
        snap = sim.snapshots[-1]
        items.append((sim, snap, f"{v} m/s"))
        plot_field_panels(sim, sim.snapshots, "eps_p", out / f"eps_p_{v}.png")
        plot_field_panels(sim, sim.snapshots, "temperature_K", out / f"temperature_{v}.png")
        rows.append({"v": v, "cor": s["coefficient_of_restitution"],
                     "contact_diameter_um": s["contact_diameter_m"] * 1e6,
                     "max_eps_p": s["max_eps_p_history"], "max_T_K": s["max_temperature_K"],
                     "T_at_100ns_max_K": float(snap["temperature_K"][sim.blocks[0].e0:
                                                                     sim.blocks[0].e1].max()),
                     "energy_error": s["max_abs_energy_balance_error"],
                     "wall_s": time.perf_counter() - t0})
        print(rows[-1], flush=True)
    plot_runs(items, "temperature_K", out / "fig19_temperature_above_Tg.png", grey_above=378.0,
              vmin=293.0)
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--divisions", type=int, default=60)
    ap.add_argument("--time-ns", type=float, default=300.0)
    ap.add_argument("--velocity", type=float, default=300.0)
    ap.add_argument("--material", default="table2", help="'table2' (bcpmat) or 'stand-in'")
    ap.add_argument("--serial", action="store_true", help="single-threaded kernels")
    ap.add_argument("--threads", action="store_true",
                    help="always multi-threaded kernels (default: auto, timed choice)")
    ap.add_argument("--progress", action="store_true")
    ap.add_argument("--json", help="write the numbers to this JSON file")
    ap.add_argument("--study", choices=["convergence", "hertz", "bar", "taylor", "fig19"],
                    help="run a verification study instead of the benchmark")
    ap.add_argument("--out", default="fig19", help="output folder of --study fig19 (PNGs)")
    ap.add_argument("--results-dir", default=str(RESULTS),
                    help="folder of the impact_<study>.json result files (default: %(default)s)")
    ap.add_argument("--no-results", action="store_true", help="write no result file")
    args = ap.parse_args(argv)
    info = run_info()
    if args.study:
        t0 = time.perf_counter()
        if args.study == "fig19":
            rows = study_fig19(args.out)
        else:
            rows = {"convergence": study_convergence, "hertz": study_hertz, "bar": study_bar,
                    "taylor": study_taylor}[args.study]()
        if not args.no_results:
            write_results(args.study, rows, info, time.perf_counter() - t0, args.results_dir)
        if args.json:
            with open(args.json, "w") as fh:
                json.dump(rows, fh, indent=2)
        return rows

    from impact.metrics import impact_summary
    from impact.models import particle_impact

    t0 = time.perf_counter()
    sim = particle_impact(args.velocity, divisions=args.divisions, material=args.material,
                          history_every=20)
    sim.parallel = False if args.serial else (True if args.threads else "auto")
    # warm-up of the compiled kernels (loaded from the numba cache) outside the timing
    sim.run(sim.dt * 3)
    setup = time.perf_counter() - t0
    steps0 = sim.step_count
    timers0 = sim.timing()
    t1 = time.perf_counter()
    sim.run(args.time_ns * 1e-9, progress=args.progress)
    wall = time.perf_counter() - t1
    steps = sim.step_count - steps0
    tm = {k: v - timers0[k] for k, v in sim.timing().items()}
    n_p = sim.blocks[0].e1 - sim.blocks[0].e0
    n_s = sim.blocks[1].e1 - sim.blocks[1].e0
    s = impact_summary(sim)
    res = {
        "divisions": args.divisions, "simulated_ns": args.time_ns, "parallel": sim.parallel,
        "auto_choice": dict(sim._tuner.choice),
        "elements_particle": n_p, "elements_substrate": n_s, "nodes": sim.n_nodes,
        "steps": steps, "wall_s": wall, "setup_s": setup,
        "element_updates_per_s_all": steps * sim.n_elem / wall,
        # one kernel computes all elements (the substrate's SVK stress fused in); its throughput
        "element_updates_per_s_kernel": steps * sim.n_elem / tm["elements_s"],
        "material_point_updates_per_s_particle": steps * n_p / max(tm.get("particle_material_s", 0.0), 1e-12),
        "time_split_s": tm,
        "coefficient_of_restitution": s["coefficient_of_restitution"],
        "contact_diameter_um": s["contact_diameter_m"] * 1e6,
        "deformation_ratio": s["deformation_ratio"],
        "max_eps_p": s["max_eps_p_history"], "max_temperature_K": s["max_temperature_K"],
        "plastic_dissipation_nJ": s["plastic_dissipation_J"] * 1e9,
        "max_abs_energy_balance_error": s["max_abs_energy_balance_error"],
    }
    print(f"{n_p} particle + {n_s} substrate elements, {steps} steps, "
          f"{args.time_ns:.0f} ns simulated in {wall:.1f} s wall "
          f"({'target < 60 s: ' + ('met' if wall < 60 else 'NOT met')})")
    print(f"element updates/s: all {res['element_updates_per_s_all']:.3g}, element (elastic substrate) "
          f"kernel {res['element_updates_per_s_kernel']:.3g} (aim >= 5e6), BCP "
          f"material points {res['material_point_updates_per_s_particle']:.3g}")
    print("time split (s): " + ", ".join(f"{k} {v:.1f}" for k, v in tm.items()))
    print(f"COR {res['coefficient_of_restitution']:.4f}, D_c {res['contact_diameter_um']:.3f} µm, "
          f"R_D {res['deformation_ratio']:.4f}, max eps_p {res['max_eps_p']:.3f}, max T "
          f"{res['max_temperature_K']:.1f} K, plastic {res['plastic_dissipation_nJ']:.2f} nJ, "
          f"energy error {res['max_abs_energy_balance_error']:.2e}")
    if not args.no_results:
        write_results("benchmark", [res], info, wall + setup, args.results_dir,
                      arguments={k: v for k, v in vars(args).items()
                                 if k not in ("json", "results_dir", "no_results", "out")})
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(res, fh, indent=2)
    return res


if __name__ == "__main__":
    main()
