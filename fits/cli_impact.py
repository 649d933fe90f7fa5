"""``bcp fit-impact``: the impact-based material calibration (``fits.impact_calibration``).

``register(subparsers)`` only builds the argparse parser; numpy, lmfit and the impact solver are
imported inside the handler so that ``bcp --help`` starts fast.
"""
from __future__ import annotations

import argparse

from bcpmat.errors import InputError

from .cli_args import parse_bounds, parse_pairs

__all__ = ["register"]


def register(subparsers) -> None:
    """Add ``fit-impact`` to the ``bcp`` parser."""
    p = subparsers.add_parser(
        "fit-impact", help="calibrate material parameters against impact outputs (R_D, e, D_c, H, W, profile)",
        description="Fit free parameters of a bcpmat material to measured impact outputs, every evaluation a "
        "launch + impact simulation per experiment (or an undeformed-sphere impact), optionally together with "
        "a curve test set (SHPB / quasi-static) in one weighted fit. Writes parameters.json, "
        "impact_fit_report.md, impact_fit_summary.json, impact_targets.csv and checkpoint.json to --out. "
        "See docs/calibration.md ('Impact-based material calibration') and docs/data.md section 6.",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    p.add_argument("experiments", metavar="IMPACTS.csv", help="impact test set (docs/data.md section 6)")
    p.add_argument("--material", default="table2", metavar="PARAMS.json",
                   help="start material (bcpmat parameter file) or 'table2'")
    p.add_argument("--params", nargs="+", required=True, metavar="NAME", help="parameters to free")
    p.add_argument("--curves", default=None, metavar="TESTSET",
                   help="curve test-set folder for the combined fit (SHPB / quasi-static curves)")
    p.add_argument("--curve-std", type=float, default=0.02,
                   help="relative uncertainty one curve stands for in the combined fit")
    p.add_argument("--targets", nargs="+", default=None, metavar="KIND",
                   help="target kinds to fit (R_D_flight R_D e D_c height width profile; default: all measured)")
    p.add_argument("--target-weight", action="append", default=[], metavar="KIND=W", help="repeatable")
    p.add_argument("--bound", action="append", default=[], metavar="NAME=LO:HI", help="bounds, repeatable")
    p.add_argument("--simulate", choices=("launch", "sphere"), default="launch",
                   help="launch + flight + impact (the paper's way) or an undeformed sphere; a row's "
                        "'simulate' column overrides it")
    p.add_argument("--mesh-divisions", type=int, default=60, help="elements across the particle")
    p.add_argument("--diameter-um", type=float, default=16.4, help="particle diameter unless the row gives one")
    p.add_argument("--temperature-K", type=float, default=293.0, help="initial temperature unless the row gives one")
    p.add_argument("--adhesion", default=None, metavar="A.json", help="adhesion model (default: none, friction only)")
    p.add_argument("--max-nfev", type=int, default=None, help="limit on evaluations of the objective")
    p.add_argument("--workers", type=int, default=1, help="processes for the simulations of one evaluation")
    p.add_argument("--checkpoint", default=None, metavar="FILE.json",
                   help="checkpoint file (default OUT/checkpoint.json)")
    p.add_argument("--resume", action="store_true", help="resume from the checkpoint if present")
    p.add_argument("--out", required=True, metavar="DIR")
    p.set_defaults(handler=_run)


def _run(args) -> int:
    from pathlib import Path

    import bcpmat
    from bcpmat.params import MaterialParameters

    from .impact_calibration import ImpactCalibration, ImpactModel
    from .impact_testset import load_impact_testset

    exps = load_impact_testset(args.experiments)
    if args.material == "table2":
        start = bcpmat.presets.table2()
    elif not Path(args.material).is_file():
        raise FileNotFoundError(f"--material: file {args.material!r} not found")
    else:
        start = MaterialParameters.from_json(args.material)
    if args.mesh_divisions < 8:
        raise InputError(f"--mesh-divisions must be >= 8, got {args.mesh_divisions}")
    for name in ("diameter_um", "temperature_K", "curve_std"):
        v = getattr(args, name)
        if not v > 0:
            raise InputError(f"--{name.replace('_', '-')} must be > 0, got {v}")
    if args.workers < 1:
        raise InputError(f"--workers must be >= 1, got {args.workers}")
    if args.adhesion is not None and args.adhesion != "table3" and not Path(args.adhesion).is_file():
        raise FileNotFoundError(f"--adhesion: file {args.adhesion!r} not found")
    curves = None
    if args.curves is not None:
        from .testset import load_testset  # noqa: PLC0415
        curves = load_testset(args.curves)
    model = ImpactModel(simulate=args.simulate, divisions=args.mesh_divisions, diameter=args.diameter_um * 1e-6,
                        temperature=args.temperature_K,
                        adhesion=None if args.adhesion is None else (args.adhesion if args.adhesion == "table3"
                                                                     else str(Path(args.adhesion).resolve())))
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    cal = ImpactCalibration(exps, start, args.params, model=model, targets=args.targets,
                            target_weights=parse_pairs(args.target_weight, "--target-weight", float),
                            bounds=parse_pairs(args.bound, "--bound", parse_bounds), curves=curves, curve_std=args.curve_std,
                            workers=args.workers, checkpoint=args.checkpoint or out / "checkpoint.json",
                            resume=args.resume, progress=1)
    print(f"fitting {', '.join(args.params)} to {len(cal.rows)} impact targets of {len(cal.used)} experiments "
          f"({exps.name}, {args.simulate}, D_p/{args.mesh_divisions})"
          + (f" and {len(curves)} curves of {curves.name}" if curves is not None else "") + " ...", flush=True)
    kws = {"max_nfev": args.max_nfev} if args.max_nfev else {}
    res = cal.fit(**kws)
    res.save(out, curves)
    for _, r in res.parameter_table().iterrows():
        se = "-" if r["stderr"] is None else f"{r['stderr']:.3g}"
        print(f"  {r['parameter']:<12s} {r['value']:.6g} +- {se} (start {r['start']:.6g})")
    print("NMAD (eq. 23) per target: " + ", ".join(f"{k} {v:.2f} %" for k, v in res.nmad.items()))
    print(f"{res.nfev} evaluations, {res.n_simulations['launches']} launches, {res.n_simulations['impacts']} impacts "
          f"in {res.elapsed_s:.0f} s; wrote {out}")
    for w in res.warnings:
        print(f"warning: {w}")
    return 0
