"""``bcp`` sub-commands of the calibration layer.

``register(subparsers)`` only builds argparse parsers and sets ``handler``; numpy, pandas and
matplotlib are imported inside the handlers so that ``bcp --help`` starts fast.
"""
from __future__ import annotations

import argparse
import re

from bcpmat.errors import InputError

from .cli_args import parse_bounds, parse_pairs

__all__ = ["register"]


def register(subparsers) -> None:
    """Add the fits sub-commands to the ``bcp`` parser."""
    _register_shpb(subparsers)
    _register_fit(subparsers)
    _register_diagnose(subparsers)
    _register_fit_adhesion(subparsers)


# ------------------------------------------------------------------------------- fit
def _register_fit(subparsers) -> None:
    p = subparsers.add_parser(
        "fit", help="calibrate material parameters against a test set (lmfit)",
        description="Fit the free parameters of a bcpmat material to every curve of a test set at once "
        "(each on its own path). Writes parameters.json, fit_report.md, fit_summary.json, "
        "curves_nmad.csv and fit_curves.png into --out. See docs/calibration.md.",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    p.add_argument("testset", metavar="TESTSET", help="test-set folder (tests.csv + curve files)")
    p.add_argument("--free", nargs="+", required=True, metavar="NAME", help="parameters to vary")
    p.add_argument("--start", metavar="PARAMS.json", help="start parameters (default: --preset)")
    p.add_argument("--preset", default="table2", help="start preset when --start is not given")
    p.add_argument("--bound", action="append", default=[], metavar="NAME=LO:HI", help="bounds, repeatable")
    p.add_argument("--expr", action="append", default=[], metavar="NAME=EXPR", help="lmfit expression tie, repeatable")
    p.add_argument("--weight", action="append", default=[], metavar="TEST_ID=W", help="curve weight, repeatable")
    p.add_argument("--method", default="least_squares",
                   help="lmfit method: least_squares, leastsq, differential_evolution, nelder, ...")
    p.add_argument("--max-nfev", type=int, default=None, help="limit on model evaluations")
    p.add_argument("--workers", type=int, default=1, help="processes for curve evaluations")
    p.add_argument("--loro", action="store_true", help="also run leave-one-rate-out validation")
    p.add_argument("--resume", action="store_true", help="resume from OUT/checkpoint.json if present")
    p.add_argument("--out", required=True, metavar="DIR")
    p.set_defaults(handler=_run_fit)


def _run_fit(args) -> int:
    from pathlib import Path

    import bcpmat
    from bcpmat.params import MaterialParameters

    from .calibrate import Calibration
    from .testset import load_testset
    from .validation import leave_one_rate_out

    ts = load_testset(args.testset)
    start = MaterialParameters.from_json(args.start) if args.start else bcpmat.presets.get_preset(args.preset)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    cal = Calibration(ts, start, args.free, bounds=parse_pairs(args.bound, "--bound", parse_bounds),
                      expr=parse_pairs(args.expr, "--expr", str), weights=parse_pairs(args.weight, "--weight", float),
                      workers=args.workers, checkpoint=out / "checkpoint.json", resume=args.resume, progress=10)
    print(f"fitting {len(args.free)} parameters to {len(ts)} curves of {ts.name} ({args.method}) ...", flush=True)
    kws = {"max_nfev": args.max_nfev} if args.max_nfev else {}
    res = cal.fit(method=args.method, **kws)
    res.save(out, ts)
    print(res.table[["test_id", "rate_1_per_s", "temperature_K", "nmad_percent"]].to_string(index=False))
    print(f"set NMAD {res.set_nmad:.2f} % after {res.nfev} evaluations ({res.elapsed_s:.1f} s); wrote {out}")
    for w in res.warnings:
        print(f"warning: {w}")
    if args.loro:
        print("leave-one-rate-out validation ...", flush=True)
        table = leave_one_rate_out(Calibration(ts, res.params, args.free, cal.bounds, cal.expr, cal.weights,
                                               workers=args.workers), res.params)
        table.to_csv(out / "leave_one_rate_out.csv", index=False)
        print(table[["held_out", "heldout_nmad_percent", "train_nmad_percent", "full_fit_nmad_percent"]]
              .to_string(index=False))
    return 0


# ------------------------------------------------------------------------------- diagnose
def _register_diagnose(subparsers) -> None:
    p = subparsers.add_parser(
        "diagnose", help="model-gap diagnostics: where the model fails and which physical effect is missing",
        description="Learn the noise of the data (specimen scatter, correlated and white error), rank the "
        "catalogue of physical effects not yet in the model by a score test from one baseline fit, test for "
        "misfit consistent across conditions, calibrate every p-value by a parametric bootstrap, refit the "
        "top candidates, confirm them on held-out tests and give a verdict (missing_effect / adequate / "
        "unexplained / insufficient_data). Writes DIR/diagnosis.json, DIR/report.md and the residual-atlas "
        "figures. See docs/diagnostics.md and docs/tutorial_diagnostics.md.",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    p.add_argument("testset", metavar="TESTSET", help="test-set folder (tests.csv + curve files)")
    p.add_argument("--model", required=True, metavar="PARAMS.json", help="fitted model parameters")
    p.add_argument("--out", required=True, metavar="DIR")
    p.add_argument("--add", action="append", default=[], metavar="EFFECT",
                   help="refit with this effect (repeatable, in order) and show the error waterfall")
    p.add_argument("--auto", action="store_true", help="greedy forward selection until nothing passes")
    p.add_argument("--free", nargs="+", default=None, metavar="NAME",
                   help="baseline free parameters (default: mu_I tau_hat m mu_N lambda_L_N, + q when q != 0 with two "
                        "or more temperatures or adiabatic tests with beta > 0, + f1 f2 e1 e2 when yield evolution is on, + active effects' parameters; "
                        "a base effect at its null - q = 0, beta = 0, f1 = f2 = 1 - is tested as a candidate instead)")
    p.add_argument("--effects-file", action="append", default=[], metavar="FILE.py",
                   help="a user's effects file; its effects join the catalogue (repeatable)")
    p.add_argument("--candidates", nargs="+", default=None, metavar="EFFECT",
                   help="restrict the catalogue to these effects (default: every effect not yet in the model)")
    p.add_argument("--cv", choices=("exact", "linear"), default="exact",
                   help="cross-validation: a real refit per held-out group (exact), or one Gauss-Newton step (linear: fast, unreliable for weakly identified parameters)")
    p.add_argument("--no-refit", action="store_true", help="use --model as the baseline without refitting it")
    p.add_argument("--n-steps", type=int, default=200,
                   help="output rows of a constant-rate simulation besides the curve's points (not the accuracy: "
                        "the simulations are error-controlled)")
    p.add_argument("--no-figures", action="store_true")
    p.set_defaults(handler=_run_diagnose)


def _run_diagnose(args) -> int:
    import os

    # the diagnosis works on many small dense matrices: one BLAS thread each is faster than a pool
    # fighting for shared cores (measured 10x on the 2-core machine); set before numpy is imported
    for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")
    import bcpmat
    from bcpmat.params import MaterialParameters

    from .diagnostics import diagnose
    from .diagnostics.verdict import p_eq, p_text
    from .testset import load_testset

    for f in args.effects_file:
        bcpmat.load_effects_file(f)
    ts = load_testset(args.testset)
    params = MaterialParameters.from_json(args.model)
    d = diagnose(ts, params, free=args.free, add=args.add, auto=args.auto, refit_baseline=not args.no_refit,
                 likelihood_ratio=True,
                 cv_mode=args.cv, n_steps=args.n_steps, candidates=args.candidates)
    out = d.save(args.out, figures=not args.no_figures)
    print(f"verdict: {d.verdict}" + (f" (missing effect: {d.top_effect})" if d.top_effect else "")
          + (f" ({d.partial_effect} explains only part of the misfit)" if d.partial_effect else ""))
    print(d.to_dict().get("evidence", ""))
    if d.insufficient:
        print(f"wrote {out / 'diagnosis.json'} and {out / 'report.md'}")
        return 0
    st = d.steps[0]
    print(f"noise found: {st.noise.get('text', '')}")
    for f in st.findings:
        print(f"finding: {f}")
    print("ranking:")
    for r in d.ranking():
        cv = r["cv_error_ratio"]
        print(f"  {r['effect']:<26s} p {p_eq(r['p_value'])} (Holm {p_text(r['p_adjusted'])})"
              + (f", CV error ratio {cv:.3f}" if cv is not None else "")
              + ("" if r["identifiable"] else "  [not identifiable from these tests]"))
    print("waterfall:")
    for w in d.waterfall:
        print(f"  {w['model']:<28s} train NMAD {w['train_nmad']:6.2f} %   CV NMAD {w['cv_nmad']:6.2f} %   "
              f"{w['n_params']} parameters")
    print(f"wrote {out / 'diagnosis.json'} and {out / 'report.md'} ({d.elapsed_s:.0f} s)")
    return 0


# ------------------------------------------------------------------------------- shpb
def _register_shpb(subparsers) -> None:
    p = subparsers.add_parser(
        "shpb",
        help="reduce a split-Hopkinson (Kolsky) bar record into a test-set curve",
        description="Reduce raw strain-gauge voltages of a Kolsky-bar compression test "
        "(Tektronix-style *_ChN.csv files + a HopPyBar-style *Input*.dat sheet) into a "
        "test-set entry: TESTSET_DIR/<test-id>.csv plus a row in TESTSET_DIR/tests.csv "
        "(created or appended). See docs/shpb.md.",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    p.add_argument("record_dir", metavar="RECORD_DIR", help="folder with the scope CSVs and sheet")
    p.add_argument("--out", required=True, metavar="TESTSET_DIR", help="test-set folder")
    p.add_argument("--analysis", type=int, choices=(1, 2, 3), default=1,
                   help="1: stress from transmitted wave; 2: from incident+reflected; "
                        "3: mean of both, 3-wave strain rate")
    p.add_argument("--dispersion", action="store_true",
                   help="Pochhammer-Chree phase correction between gauges and specimen")
    p.add_argument("--refine-onset", action="store_true",
                   help="refine the reflected-wave shift by matching its half-rise time to "
                        "the incident's")
    p.add_argument("--test-id", default=None, help="test id; None: derived from the sample name")
    p.add_argument("--sheet", default=None, help="input sheet; None: the *Input*.dat in RECORD_DIR")
    p.add_argument("--incident-channels", default="1,2", help="channels averaged, incident bar")
    p.add_argument("--transmitted-channels", default="3,4",
                   help="channels averaged, transmitted bar")
    p.add_argument("--polarity", type=float, choices=(1.0, -1.0), default=1.0,
                   help="-1 if the recording shows compression as a positive voltage")
    p.add_argument("--stride", type=int, default=5,
                   help="keep every N-th sample (after an N-point moving average) in the curve")
    p.add_argument("--r-equilibrium", type=float, default=0.1,
                   help="equilibrium threshold on R = 2|F1-F2|/|F1+F2|")
    p.add_argument("--replace", action="store_true", help="replace an existing entry of that id")
    p.add_argument("--plot", action="store_true",
                   help="also write TESTSET_DIR/<test-id>_reduction.png")
    p.add_argument("--source", default=None, help="manifest 'source' text; None: record folder and options")
    p.set_defaults(handler=_run_shpb)


def _channels(text: str) -> tuple[int, ...]:
    try:
        return tuple(int(c) for c in text.split(","))
    except ValueError:
        raise InputError(f"channel list must look like '1,2', got {text!r}") from None


def _run_shpb(args) -> int:
    from pathlib import Path

    from . import shpb

    rec = shpb.load_record(args.record_dir, sheet=args.sheet,
                           incident_channels=_channels(args.incident_channels),
                           transmitted_channels=_channels(args.transmitted_channels),
                           polarity=args.polarity)
    res = shpb.reduce_record(rec, analysis=args.analysis, dispersion=args.dispersion,
                             refine="onset" if args.refine_onset else None,
                             r_equilibrium=args.r_equilibrium)
    test_id = args.test_id or re.sub(r"[^A-Za-z0-9_.-]+", "_",
                                     rec.setup.sample or Path(args.record_dir).name).strip("_")
    source = args.source or (f"{Path(args.record_dir).resolve().name}: bcp shpb "
                             f"--analysis {args.analysis}"
                             + (" --dispersion" if args.dispersion else "")
                             + (" --refine-onset" if args.refine_onset else ""))
    path = shpb.append_to_testset(res, args.out, test_id, stride=args.stride, source=source,
                                  replace=args.replace)
    s = res.summary()
    print(f"{test_id}: wrote {path} ({args.analysis}-wave"
          f"{', dispersion corrected' if args.dispersion else ''})")
    print(f"  peak engineering stress {s['peak_eng_stress_Pa'] / 1e6:.1f} MPa at engineering "
          f"strain {s['eng_strain_at_peak']:.4f}")
    print(f"  peak engineering strain rate {s['peak_eng_strain_rate']:.0f} 1/s; nominal (mean "
          f"true rate, full weight) {s['mean_true_rate_equilibrated']:.0f} 1/s")
    print(f"  equilibrium (R <= {args.r_equilibrium:g}) from {s['t_equilibrium_s'] * 1e6:.2f} us,"
          f" unloading from {s['t_unload_s'] * 1e6:.2f} us after loading onset")
    if args.plot:
        png = Path(args.out) / f"{test_id}_reduction.png"
        shpb.plot_reduction(res, png, title=f"{test_id}: {rec.setup.sample}")
        print(f"  figure {png}")
    return 0


# ------------------------------------------------------------------------------- fit-adhesion
def _register_fit_adhesion(subparsers) -> None:
    p = subparsers.add_parser(
        "fit-adhesion", help="calibrate G_c(T_s, rate) (eq. 19, Table 3) against measured impact outcomes",
        description="For every measured rebound find the constant G_c that reproduces its coefficient of "
        "restitution in the impact simulation, record the interface temperature and separation rate, fit "
        "eq. 19 per region (lmfit; standard errors, R^2, p), and for every bonded impact the least G_c that "
        "keeps it bonded. Writes gc_targets.csv, eq19_fit.json, adhesion_fitted.json and report.md to --out. "
        "See docs/calibration.md ('Adhesion').",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    p.add_argument("testset", metavar="IMPACTS.csv", help="impact test set (docs/data.md, 'Impact test sets')")
    p.add_argument("--material", default="table2", metavar="PARAMS.json",
                   help="fitted particle material (bcpmat parameter file) or 'table2'")
    p.add_argument("--adhesion", default="table3", metavar="A.json",
                   help="adhesion model giving delta_f per region, delta_c/delta_f and the bonding rule")
    p.add_argument("--out", required=True, metavar="DIR")
    p.add_argument("--workers", type=int, default=None, help="processes (default: CPU count)")
    p.add_argument("--mesh-divisions", type=int, default=60, help="elements across the particle")
    p.add_argument("--diameter-um", type=float, default=16.4, help="particle diameter unless the row gives one")
    p.add_argument("--max-time-ns", type=float, default=400.0, help="cap of each impact run (ns)")
    p.add_argument("--e-tol", type=float, default=0.001, help="tolerance on the reproduced e")
    p.add_argument("--e-std", type=float, default=0.01,
                   help="measurement uncertainty of e where the test set has no e_std column")
    p.add_argument("--no-direct", action="store_true",
                   help="stop at the paper's two-stage estimate (skip the direct fit of c1-c3 to the measured e)")
    p.add_argument("--direct-max-nfev", type=int, default=40, help="evaluations of the direct fit per region")
    p.set_defaults(handler=_run_fit_adhesion)


def _run_fit_adhesion(args) -> int:
    from pathlib import Path

    from .adhesion import SearchSettings, calibrate_adhesion, format_table3
    from .impact_testset import load_impact_testset

    ts = load_impact_testset(args.testset)
    if args.mesh_divisions < 8:
        raise InputError(f"--mesh-divisions must be >= 8, got {args.mesh_divisions}")
    if not (args.e_tol > 0):
        raise InputError(f"--e-tol must be > 0, got {args.e_tol}")
    if not (args.e_std > 0):
        raise InputError(f"--e-std must be > 0, got {args.e_std}")
    material = args.material
    if material != "table2" and not Path(material).exists():
        raise FileNotFoundError(f"--material: file {material!r} not found")
    if args.adhesion != "table3" and not Path(args.adhesion).exists():
        raise FileNotFoundError(f"--adhesion: file {args.adhesion!r} not found")
    print(f"fitting eq. 19 to {len(ts)} impacts of {ts.name} ...", flush=True)
    res = calibrate_adhesion(ts, str(Path(material).resolve()) if material != "table2" else material, args.out,
                             adhesion=args.adhesion, divisions=args.mesh_divisions, diameter=args.diameter_um * 1e-6,
                             max_time_ns=args.max_time_ns, workers=args.workers,
                             settings=SearchSettings(e_tol=args.e_tol, e_std=args.e_std), direct=not args.no_direct,
                             direct_max_nfev=args.direct_max_nfev)
    print(format_table3(res["fits"]))
    for b in res["region_II_required_G_c_J_per_m2"]:
        print(f"region II {b['test_id']} ({b['velocity_m_per_s']:g} m/s): the interface held >= {b['G_c']:.4g} J/m^2 "
              f"({b['status']})")
    print(f"{res['n_simulations']} simulations in {res['wall_time_s']:.0f} s; wrote {args.out}")
    return 0
