"""``bcp impact``: particle impact on the Table 1 silicon substrate.

``register(subparsers)`` only builds the parser; numba, matplotlib and bcpmat are imported in
the handler so that ``bcp --help`` stays fast.
"""
from __future__ import annotations

import argparse

from bcpmat.errors import InputError

from .defaults import DEFAULT_FRICTION

__all__ = ["register", "run_impact"]



def _extend_params(subparsers) -> None:
    """``bcp params --adhesion table3 --out A.json``: the adhesion presets join bcpmat's ``params``
    command (bcpmat knows nothing of adhesion; this layer adds the option to its parser)."""
    pr = subparsers.choices.get("params")
    if pr is None:
        return
    pr.add_argument("--adhesion", metavar="PRESET",
                    help="write an adhesion (cohesive-zone) preset instead of a material: 'table3' "
                    "(paper Table 3, eqs. 12-19), or check an adhesion file with --check-adhesion")
    pr.add_argument("--check-adhesion", metavar="A.json", help="validate an adhesion file and print it")
    material_handler = pr.get_default("handler")

    def handler(args):
        if args.adhesion is None and args.check_adhesion is None:
            return material_handler(args)
        import json  # noqa: PLC0415

        from .cohesive import PRESETS, AdhesionModel  # noqa: PLC0415
        if args.check_adhesion is not None:
            model = AdhesionModel.from_json(args.check_adhesion)
        else:
            if args.adhesion not in PRESETS:
                raise InputError(f"--adhesion: unknown preset {args.adhesion!r}; available: {', '.join(PRESETS)}")
            model = PRESETS[args.adhesion]()
        if args.out:
            print(f"wrote {model.to_json(args.out)}")
        else:
            print(json.dumps(model.to_dict(), indent=2))
        return 0

    pr.set_defaults(handler=handler)


def register(subparsers) -> argparse.ArgumentParser:
    """Add the ``impact`` and ``sweep`` sub-commands (and the adhesion presets of ``bcp params``)."""
    _extend_params(subparsers)
    register_sweep(subparsers)
    p = subparsers.add_parser(
        "impact",
        help="axisymmetric explicit FE impact of a particle on a substrate",
        description="Explicit axisymmetric finite-element impact of a spherical particle on an "
        "elastic silicon substrate (paper sections 4-5, Table 1). Writes history.csv, "
        "summary.json, PNG field pictures and VTK (VTU/PVD) files to --out; saves checkpoints "
        "so an interrupted run continues with --resume.",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    p.add_argument("--velocity", type=float, required=True, help="impact velocity (m/s, > 0)")
    p.add_argument("--material", default="table2",
                   help="particle material: a bcpmat JSON parameter file, 'table2' (bcpmat preset)"
                   ", 'copper' (Johnson-Cook OFHC Cu) or 'stand-in'")
    p.add_argument("--diameter-um", type=float, default=16.4, help="particle diameter D_p (µm)")
    p.add_argument("--mesh-divisions", type=int, default=60,
                   help="elements across the particle diameter (element size D_p/N)")
    p.add_argument("--adhesion", default=None, metavar="A.json",
                   help="cohesive-zone adhesion model (paper eqs. 12-19): a JSON file written by "
                   "'bcp params --adhesion table3 --out A.json' or the preset name 'table3'; "
                   "default: frictional contact only")
    p.add_argument("--time-ns", type=float, default=None,
                   help="simulated time (ns); default: run until the outcome is settled (rebound "
                   "or bonded, docs/impact.md 'Outcome'), at most --max-time-ns")
    p.add_argument("--max-time-ns", type=float, default=400.0,
                   help="cap of a run to its answer (ns)")
    p.add_argument("--substrate", default="silicon",
                   help="substrate: 'silicon' (Table 1 linear elastic) or a JSON file with "
                   '{"kind": "linear_elastic", "E": ..., "nu": ..., "rho": ...}')
    p.add_argument("--friction", type=float, default=DEFAULT_FRICTION,
                   help="Coulomb friction coefficient mu (not given in the paper)")
    p.add_argument("--temperature", type=float, default=293.0, help="initial temperature (K)")
    p.add_argument("--snapshots", type=int, default=6,
                   help="number of field snapshots (PNG/VTK) during the impact phase (spread "
                   "over 0.05..0.7 D_p/v); snapshots at 100 ns after contact (Fig. 19) and at "
                   "the end are added")
    p.add_argument("--hourglass-stiffness", type=float, default=0.05,
                   help="Flanagan-Belytschko stiffness coefficient alpha_s")
    p.add_argument("--hourglass-viscous", type=float, default=0.0,
                   help="Flanagan-Belytschko viscous coefficient alpha_v")
    p.add_argument("--checkpoint-every", type=float, default=60.0,
                   help="wall-clock seconds between checkpoints")
    p.add_argument("--out", required=True, help="output directory")
    p.add_argument("--resume", action="store_true",
                   help="continue from OUT/checkpoint.npz (same model) to --time-ns")
    p.add_argument("--no-vtk", action="store_true", help="do not write VTK files")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--serial", action="store_true",
                   help="single-threaded kernels (default: timed automatic choice)")
    p.add_argument("--launch", action="store_true",
                   help="the paper's full sequence: alpha-LIPIT launch to the terminal velocity --velocity "
                   "(membrane pad of Table 1, ball velocity found by root finding), flight, then the impact of the "
                   "launched, pre-deformed particle (outputs in OUT/launch and OUT/impact)")
    p.add_argument("--compare-sphere", action="store_true",
                   help="with --launch: also the impact of an undeformed sphere at the launched velocity "
                   "(OUT/sphere) and the comparison of paper Fig. 14 (OUT/fig14_eps_p.png, fig14_temperature.png)")
    p.set_defaults(handler=run_impact)
    register_launch(subparsers)
    return p


def register_launch(subparsers) -> argparse.ArgumentParser:
    """The ``launch`` sub-command: the alpha-LIPIT launch alone."""
    p = subparsers.add_parser(
        "launch",
        help="alpha-LIPIT launch: the membrane pad accelerates the particle (paper Figs. 10-15)",
        description="Axisymmetric launch of a particle by the PDMS membrane of Table 1 driven by a rigid "
        "ball (R 100 µm) on its back face. --velocity is the particle's terminal velocity: the ball "
        "velocity is found by root finding (or give --ball-velocity). Writes summary.json "
        "(terminal_velocity_m_per_s, ball_velocity_m_per_s, deformation_ratio, timelines, dissipation at "
        "separation), launch_history.csv, history.csv, eps_p/temperature maps during the acceleration "
        "(Figs. 12-13) and launch_histories.png (Fig. 15a/c) to --out.",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    g = p.add_mutually_exclusive_group(required=True)
    g.add_argument("--velocity", type=float, help="terminal particle velocity (m/s, > 0)")
    g.add_argument("--ball-velocity", type=float, help="ball velocity (m/s, > 0) instead of a target")
    p.add_argument("--material", default="table2", help="particle material (as for bcp impact)")
    p.add_argument("--diameter-um", type=float, default=16.4, help="particle diameter D_p (µm)")
    p.add_argument("--mesh-divisions", type=int, default=60, help="elements across the particle diameter")
    p.add_argument("--friction", type=float, default=DEFAULT_FRICTION,
                   help="particle-membrane Coulomb coefficient (not given in the paper)")
    p.add_argument("--temperature", type=float, default=293.0, help="initial temperature (K)")
    p.add_argument("--tolerance", type=float, default=0.005, help="relative tolerance of the terminal velocity")
    p.add_argument("--max-time-ns", type=float, default=800.0, help="cap of one launch (ns)")
    p.add_argument("--out", required=True, help="output directory")
    p.add_argument("--vtk", action="store_true", help="also write the snapshots as VTK (VTU/PVD)")
    p.set_defaults(handler=run_launch_cli)
    return p


def _check_model_args(args):
    """The checks ``bcp impact`` and ``bcp launch`` share (one-line errors naming the option)."""
    import math  # noqa: PLC0415
    for name in ("velocity", "ball_velocity"):
        v = getattr(args, name, None)
        if v is not None and not (math.isfinite(v) and v > 0):
            raise InputError(f"--{name.replace('_', '-')} must be a positive number of m/s, got {v}")
    if not (args.diameter_um > 0):
        raise InputError(f"--diameter-um must be positive, got {args.diameter_um}")
    if args.mesh_divisions < 8:
        raise InputError(f"--mesh-divisions must be >= 8, got {args.mesh_divisions}")
    if args.friction < 0:
        raise InputError(f"--friction must be >= 0, got {args.friction}")


def run_launch_cli(args) -> int:
    """Handler of ``bcp launch``."""
    from pathlib import Path  # noqa: PLC0415

    from .launch_runs import run_launch_case  # noqa: PLC0415

    _check_model_args(args)
    if not (0 < args.tolerance < 0.5):
        raise InputError(f"--tolerance must be in (0, 0.5), got {args.tolerance}")
    if not (args.max_time_ns > 0):
        raise InputError(f"--max-time-ns must be positive, got {args.max_time_ns}")
    out = Path(args.out)
    s = run_launch_case(args.velocity, out, ball_velocity=args.ball_velocity, tol=args.tolerance,
                        max_time_ns=args.max_time_ns, vtk=args.vtk, say=print, diameter=args.diameter_um * 1e-6,
                        divisions=args.mesh_divisions, material=_material_spec(args.material),
                        friction=args.friction, temperature=args.temperature)
    _print_launch(s)
    print(f"wrote {len(s.get('files', {}))} outputs to {out}")
    return 0


def _print_launch(s):
    dur = s.get("launch_duration_s")
    print(f"launch: ball {s['ball_velocity_m_per_s']:.2f} m/s -> particle {s['terminal_velocity_m_per_s']:.2f} m/s  "
          f"R_D = {s['deformation_ratio']:.4f}  max eps_p = {s['max_eps_p']:.4f}  "
          f"max dT = {s['max_temperature_rise_K']:.1f} K  plastic {s['plastic_dissipation_at_separation_J'] * 1e9:.3f} nJ"
          f"  friction {s['frictional_dissipation_J'] * 1e9:.3f} nJ"
          + (f"  duration {dur * 1e9:.0f} ns" if dur else "") + f"  wall {s['wall_time_s']:.1f} s")


def register_sweep(subparsers) -> argparse.ArgumentParser:
    """Add the ``sweep`` sub-command (the bonding window, paper Fig. 6b)."""
    p = subparsers.add_parser(
        "sweep", help="one impact per velocity in parallel: e(v), bonded or not, the bonding window",
        description="Runs one impact per velocity (each until its outcome is settled), refines every "
        "change of outcome by bisection and writes sweep.csv, bonding_window.json and the figures "
        "(Figs. 6b, 16, 18, 19) to --out. An interrupted sweep resumes on the same --out.",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    p.add_argument("--velocities", required=True, metavar="START:STOP:STEP",
                   help="impact velocities in m/s: START:STOP:STEP (STOP included) or a comma list")
    p.add_argument("--material", default="table2", help="particle material (as for bcp impact)")
    p.add_argument("--adhesion", default=None, metavar="A.json",
                   help="adhesion model (file or 'table3'); default: frictional contact only")
    p.add_argument("--out", required=True, help="output directory")
    p.add_argument("--workers", type=int, default=None, help="worker processes (default: CPU count)")
    p.add_argument("--dask", default=None, metavar="local|ADDRESS",
                   help="run on a Dask distributed cluster: 'local' (a LocalCluster of --workers) or a "
                   "scheduler address (needs the 'dask' extra)")
    p.add_argument("--diameter-um", type=float, default=16.4, help="particle diameter D_p (µm)")
    p.add_argument("--mesh-divisions", type=int, default=60, help="elements across the particle")
    p.add_argument("--friction", type=float, default=DEFAULT_FRICTION, help="Coulomb coefficient")
    p.add_argument("--temperature", type=float, default=293.0, help="initial temperature (K)")
    p.add_argument("--max-time-ns", type=float, default=400.0, help="cap of each run (ns)")
    p.add_argument("--refine-steps", type=int, default=3, help="bisection steps per outcome change")
    p.add_argument("--retry-failed", action="store_true", help="rerun velocities recorded as failed")
    p.add_argument("--no-figures", action="store_true")
    p.set_defaults(handler=run_sweep_cli)
    return p


def run_sweep_cli(args) -> int:
    """Handler of ``bcp sweep``."""
    from pathlib import Path  # noqa: PLC0415

    from .models import make_adhesion  # noqa: PLC0415
    from .sweep import parse_velocities, run_sweep  # noqa: PLC0415

    vels = parse_velocities(args.velocities)
    if args.mesh_divisions < 8:
        raise InputError(f"--mesh-divisions must be >= 8, got {args.mesh_divisions}")
    if args.workers is not None and args.workers < 1:
        raise InputError(f"--workers must be >= 1, got {args.workers}")
    if not (args.diameter_um > 0):
        raise InputError(f"--diameter-um must be positive, got {args.diameter_um}")
    adhesion = None
    if args.adhesion is not None:
        if not Path(args.adhesion).exists() and args.adhesion != "table3":
            raise FileNotFoundError(f"--adhesion: file {args.adhesion!r} not found")
        adhesion = make_adhesion(args.adhesion)
    executor, client, cluster = None, None, None
    if args.dask is not None:
        try:
            from distributed import Client, LocalCluster  # noqa: PLC0415
        except ImportError:
            raise InputError("--dask needs dask and distributed: pip install 'bcp-impact[dask]'") from None
        if args.dask == "local":
            cluster = LocalCluster(n_workers=args.workers or 2, threads_per_worker=1, processes=True)
            client = Client(cluster)
        else:
            client = Client(args.dask)
        executor = client.get_executor()
    try:
        res = run_sweep(vels, args.out, material=_material_spec(args.material), adhesion=adhesion,
                        divisions=args.mesh_divisions, diameter=args.diameter_um * 1e-6, friction=args.friction,
                        temperature=args.temperature, max_time_ns=args.max_time_ns, workers=args.workers,
                        executor=executor, refine_steps=args.refine_steps, retry_failed=args.retry_failed,
                        figures=not args.no_figures)
    finally:
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()
    w = res["window"]
    fmt = (lambda key: "-" if w[key] is None else f"{w[key]:.1f} ± {w[key.replace('_m_per_s', '_uncertainty_m_per_s')]:.1f}")
    print(f"bonding window: v_c1 = {fmt('v_c1_m_per_s')} m/s, v_c2 = {fmt('v_c2_m_per_s')} m/s "
          f"({len(res['rows'])} runs, {w['wall_time_s']:.0f} s wall)")
    for n in w["notes"]:
        print(f"note: {n}")
    failed = w["failed_velocities_m_per_s"]
    if failed:
        print(f"failed runs (see runs/*/failed.json): {', '.join(f'{v:g}' for v in failed)}")
    print(f"wrote {Path(args.out) / 'sweep.csv'} and {Path(args.out) / 'bonding_window.json'}")
    return 0


def _material_spec(name: str):
    low = name.lower()
    if low in ("table2", "bcp", "stand-in"):
        return low
    if low == "copper":
        return {"kind": "johnson_cook", "E": 124e9, "nu": 0.34, "rho": 8900.0, "A": 90e6,
                "B": 292e6, "n": 0.31, "C": 0.025, "m": 1.09, "T_melt": 1356.0,
                "T_room": 294.0, "cp": 383.0, "beta": 0.9, "name": "OFHC Cu (Johnson-Cook)"}
    from pathlib import Path  # noqa: PLC0415
    if not Path(name).exists():
        raise FileNotFoundError(f"material parameter file {name!r} not found")
    return str(Path(name).resolve())


def _substrate_spec(name: str):
    if name.lower() == "silicon":
        return None
    import json  # noqa: PLC0415
    from pathlib import Path  # noqa: PLC0415
    path = Path(name)
    if not path.exists():
        raise FileNotFoundError(f"substrate file {name!r} not found")
    spec = json.loads(path.read_text())
    if spec.get("kind") != "linear_elastic":
        raise InputError(f"{name}: substrate must be {{'kind': 'linear_elastic', ...}}")
    return spec


def run_impact(args) -> int:
    """Handler of ``bcp impact``."""
    from pathlib import Path  # noqa: PLC0415


    from .models import make_adhesion  # noqa: PLC0415
    from .runs import run_impact_case  # noqa: PLC0415
    from .solver import HourglassControl  # noqa: PLC0415

    _check_model_args(args)
    if args.time_ns is not None and not (args.time_ns > 0):
        raise InputError(f"--time-ns must be positive, got {args.time_ns}")
    if not (args.max_time_ns > 0):
        raise InputError(f"--max-time-ns must be positive, got {args.max_time_ns}")
    adhesion = None
    if args.adhesion is not None:
        if not Path(args.adhesion).exists() and args.adhesion != "table3":
            raise FileNotFoundError(f"--adhesion: file {args.adhesion!r} not found")
        adhesion = make_adhesion(args.adhesion)
    out = Path(args.out)
    if args.compare_sphere and not args.launch:
        raise InputError("--compare-sphere needs --launch")
    if args.launch:
        if args.resume:
            raise InputError("--resume is not available with --launch (the launch is rerun)")
        from .launch_runs import run_launch_impact_case  # noqa: PLC0415
        res = run_launch_impact_case(
            args.velocity, out, adhesion=adhesion, substrate=_substrate_spec(args.substrate), friction=args.friction,
            time_ns=args.time_ns, max_time_ns=args.max_time_ns, compare_sphere=args.compare_sphere,
            snapshots=args.snapshots, vtk=not args.no_vtk, progress=not args.no_progress, say=print,
            diameter=args.diameter_um * 1e-6, divisions=args.mesh_divisions, material=_material_spec(args.material),
            temperature=args.temperature, hourglass=HourglassControl(args.hourglass_stiffness, args.hourglass_viscous))
        _print_launch(res["launch"])
        s = res["impact"]
        if "sphere" in res:
            sp = res["sphere"]
            print(f"undeformed sphere at the same velocity: COR e = {sp['coefficient_of_restitution']:.4f}  "
                  f"max eps_p = {sp['max_eps_p_history']:.3f}  max T = {sp['max_temperature_K']:.1f} K  "
                  f"outcome: {sp['outcome']}")
    else:
        s = run_impact_case(args.velocity, out, time_ns=args.time_ns, max_time_ns=args.max_time_ns,
                            snapshots=args.snapshots, vtk=not args.no_vtk, progress=not args.no_progress,
                            serial=args.serial, resume_run=args.resume, checkpoint_every_s=args.checkpoint_every,
                            diameter=args.diameter_um * 1e-6, divisions=args.mesh_divisions,
                            material=_material_spec(args.material), substrate=_substrate_spec(args.substrate),
                            friction=args.friction, temperature=args.temperature,
                            hourglass=HourglassControl(args.hourglass_stiffness, args.hourglass_viscous),
                            adhesion=adhesion, say=print)
    cor = s["coefficient_of_restitution"]
    line = (f"COR e = {cor:.4f}  rebound {s['rebound_velocity_m_per_s']:.2f} m/s  "
            f"D_c = {s['contact_diameter_m'] * 1e6:.3f} µm  R_D = {s['deformation_ratio']:.4f}  "
            f"max eps_p = {s['max_eps_p_history']:.3f}  max T = {s['max_temperature_K']:.1f} K")
    line += f"  outcome: {s['outcome']}"
    if "bonded_area_end_m2" in s:
        line += (f" (bonded area {s['bonded_area_end_m2'] * 1e12:.1f} µm^2, "
                 f"fracture energy {s['cohesive_dissipation_J'] * 1e9:.3f} nJ)")
    print(line)
    print(f"separated: {s['separated']}; simulated {s['end_time_s'] * 1e9:.1f} ns"
          + (f" (settled at {s['settled_at_s'] * 1e9:.1f} ns)" if s.get("settled_at_s") else "")
          + f"; wall {s['wall_time_s']:.1f} s; wrote {len(s.get('files', {}))} outputs to {out}")
    return 0
