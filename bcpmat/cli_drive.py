"""``bcp demo``, ``bcp drive ...`` and ``bcp params``: material-point runs from the command line."""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from bcpmat.errors import InputError

__all__ = ["register"]

DEMO_RATES = (1e-3, 1e-1, 1e1, 1e3, 1e5)
#: = bcpmat.drivers.DEFAULT_RTOL (not imported here: ``bcp --help`` stays free of numpy/numba)
DEFAULT_RTOL = 1e-3


def _accuracy_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--rtol", type=float, default=DEFAULT_RTOL,
                   help="accuracy of the error-controlled driver: every row within RTOL of the curve's peak "
                        f"stress from the converged answer (default {DEFAULT_RTOL:g})")
    p.add_argument("--fixed-increments", action="store_true",
                   help="no error control: one backward-Euler increment per output row (first order, the "
                        "previous scheme; what the FE code does per time step)")


def _rtol(args):
    return None if args.fixed_increments else args.rtol


def _material_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--material", metavar="PARAMS.json", help="parameter file (default: the Table 2 preset)")
    p.add_argument("--preset", default="table2", help="named preset when --material is not given (default table2)")
    p.add_argument("--langevin", default="exact", help="inverse-Langevin method: exact, cohen, jedynak, bergstrom, kroger")
    p.add_argument("--temperature", type=float, default=293.0, help="initial temperature [K] (default 293)")
    p.add_argument("--thermal", default="adiabatic", choices=("adiabatic", "isothermal", "auto"),
                   help="heating of eq. 11 (default adiabatic; auto: from test time vs heat diffusion)")


def _load_material(args):
    import bcpmat
    from bcpmat.params import MaterialParameters

    params = (MaterialParameters.from_json(args.material) if args.material
              else bcpmat.presets.get_preset(args.preset))
    return bcpmat.Material(params, langevin=args.langevin)


def register(sub) -> None:
    d = sub.add_parser("demo", help="main job: Table 2 material in uniaxial compression, 1e-3..1e5 1/s, CSV + PNG")
    d.add_argument("--out", default="out/demo", help="output folder (default out/demo)")
    d.add_argument("--strain", type=float, default=1.0, help="true strain magnitude (default 1.0)")
    d.add_argument("--steps", type=int, default=1000,
                   help="output rows per curve (default 1000; the accuracy is --rtol's, not this)")
    _accuracy_args(d)
    d.add_argument("--rates", type=float, nargs="+", default=list(DEMO_RATES), help="true strain rates [1/s]")
    _material_args(d)
    d.set_defaults(handler=_demo, thermal="auto")

    pr = sub.add_parser("params", help="write a preset (or check a parameter file) as JSON")
    pr.add_argument("--preset", default="table2")
    pr.add_argument("--check", metavar="PARAMS.json", help="validate a parameter file and print it")
    pr.add_argument("--out", help="output JSON path (default: print)")
    pr.set_defaults(handler=_params)

    dr = sub.add_parser("drive", help="run a material-point driver and write its CSV")
    dsub = dr.add_subparsers(dest="case", metavar="CASE", required=True)
    for name, helptext in (("uniaxial", "uniaxial stress at constant true strain rate"),
                           ("uniaxial-strain", "uniaxial strain at constant true strain rate")):
        p = dsub.add_parser(name, help=helptext)
        p.add_argument("--rate", type=float, required=True, help="true strain rate magnitude [1/s]")
        p.add_argument("--strain", type=float, default=1.0, help="true strain magnitude (default 1.0)")
        p.add_argument("--mode", default="compression", choices=("compression", "tension"))
        p.add_argument("--steps", type=int, default=1000,
                       help="output rows (default 1000; the accuracy is --rtol's, not this)")
        _accuracy_args(p)
        p.add_argument("--out", required=True, help="CSV path")
        p.add_argument("--plot", help="optional PNG path")
        _material_args(p)
        p.set_defaults(handler=_drive)
    p = dsub.add_parser("history", help="uniaxial stress following a measured strain history (CSV with time_s,true_strain)")
    p.add_argument("table", help="CSV with columns time_s and true_strain (magnitudes for --mode)")
    p.add_argument("--mode", default="compression", choices=("compression", "tension"))
    p.add_argument("--out", required=True)
    p.add_argument("--plot")
    _accuracy_args(p)
    _material_args(p)
    p.set_defaults(handler=_drive)
    p = dsub.add_parser("shear", help="simple shear at constant shear rate")
    p.add_argument("--rate", type=float, required=True)
    p.add_argument("--gamma", type=float, default=1.0)
    p.add_argument("--steps", type=int, default=500, help="output rows (default 500; the accuracy is --rtol's)")
    p.add_argument("--out", required=True)
    p.add_argument("--plot")
    _accuracy_args(p)
    _material_args(p)
    p.set_defaults(handler=_drive)
    p = dsub.add_parser("sequence", help="load-unload-relax: JSON list of {'to': eps, 'rate': r} / {'hold': s}")
    p.add_argument("segments", help='JSON text or file, e.g. \'[{"to": -0.3, "rate": 1e-2}, {"to": -0.1, "rate": 1e-2}, {"hold": 100}]\'')
    p.add_argument("--out", required=True)
    p.add_argument("--plot")
    _accuracy_args(p)
    _material_args(p)
    p.set_defaults(handler=_drive)


def _params(args) -> int:
    import bcpmat
    from bcpmat.params import MaterialParameters

    params = MaterialParameters.from_json(args.check) if args.check else bcpmat.presets.get_preset(args.preset)
    if args.out:
        print(f"wrote {params.to_json(args.out)}")
    else:
        print(json.dumps(params.to_dict(), indent=2))
    return 0


def _plot(df, path, title) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(1, 2, figsize=(10, 4))
    x = df["true_strain"] if "F_12" not in df or df["F_12"].abs().max() == 0 else df["F_12"]
    ax[0].plot(x, df["true_stress_MPa"] if x is df["true_strain"] else df["sigma_12_MPa"])
    ax[0].set_xlabel("true strain" if x is df["true_strain"] else "shear strain")
    ax[0].set_ylabel("stress [MPa]")
    ax[1].plot(df["time_s"], df["temperature_K"])
    ax[1].set_xlabel("time [s]")
    ax[1].set_ylabel("temperature [K]")
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _drive(args) -> int:
    import numpy as np
    import pandas as pd

    from bcpmat import drivers

    mat = _load_material(args)
    if args.case in ("uniaxial", "uniaxial-strain"):
        fn = drivers.uniaxial_stress if args.case == "uniaxial" else drivers.uniaxial_strain
        df = fn(mat, args.rate, args.strain, args.mode, args.steps, args.temperature, args.thermal, rtol=_rtol(args))
    elif args.case == "history":
        path = Path(args.table)
        if not path.is_file():
            raise FileNotFoundError(f"strain history table {path} does not exist")
        tab = pd.read_csv(path)
        cols = {}
        for col in ("time_s", "true_strain"):
            if col not in tab:
                raise InputError(f"{path}: missing column {col!r} (have {', '.join(tab.columns)})")
            cols[col] = pd.to_numeric(tab[col], errors="coerce").to_numpy(dtype=float)
            bad = np.flatnonzero(~np.isfinite(cols[col]))
            if bad.size:
                raw = tab[col].iloc[bad[0]]
                raise InputError(f"{path}: row {bad[0]} (line {bad[0] + 2}), column {col!r}: "
                                 f"{'an empty cell' if pd.isna(raw) else repr(str(raw))} is not a finite number")
        try:
            df = drivers.strain_history(mat, cols["time_s"], cols["true_strain"],
                                        args.mode, args.temperature, args.thermal, rtol=_rtol(args))
        except drivers.DriverInputError as exc:
            # the drivers count rows of the arrays from 0: in the file that is the data row below the header
            raise InputError(f"{path}: {exc} (rows counted from 0 below the header line)") from None
    elif args.case == "shear":
        df = drivers.simple_shear(mat, args.rate, args.gamma, args.steps, args.temperature, args.thermal,
                                  rtol=_rtol(args))
    else:
        text = Path(args.segments).read_text() if Path(args.segments).is_file() else args.segments
        try:
            segs = json.loads(text)
        except json.JSONDecodeError as exc:
            raise InputError(f"segments are not valid JSON: {exc}") from None
        df = drivers.load_unload_relax(mat, segs, args.temperature, args.thermal, rtol=_rtol(args))
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    df.to_csv(out, index=False)
    print(f"wrote {out} ({len(df)} rows)")
    if args.plot:
        _plot(df, args.plot, f"{mat.params.name}: {args.case}")
        print(f"wrote {args.plot}")
    return 0


def _demo(args) -> int:
    import time

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import pandas as pd

    from bcpmat import drivers
    from bcpmat.thermal import resolve_thermal

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    print("compiling / loading the kernel (first run compiles once, then it is cached) ...", flush=True)
    mat = _load_material(args)
    print(f"  ready in {time.perf_counter() - t0:.1f} s", flush=True)
    frames = []
    fig, ax = plt.subplots(1, 2, figsize=(11, 4.2))
    for rate in args.rates:
        adi = resolve_thermal(args.thermal, strain=args.strain, strain_rate_1_per_s=rate).adiabatic
        df = drivers.uniaxial_stress(mat, rate, args.strain, "compression", args.steps, args.temperature,
                                     "adiabatic" if adi else "isothermal", rtol=_rtol(args))
        df.insert(0, "strain_rate_1_per_s", rate)
        df.insert(1, "thermal", "adiabatic" if adi else "isothermal")
        df.to_csv(out / f"compression_{rate:g}_per_s.csv", index=False)
        frames.append(df)
        lab = f"{rate:g} 1/s ({'adiabatic' if adi else 'isothermal'})"
        ax[0].plot(df["true_strain_mag"], df["true_stress_MPa_mag"], label=lab)
        ax[1].plot(df["true_strain_mag"], df["temperature_K"], label=lab)
        print(f"  {rate:8.0e} 1/s: peak {df['true_stress_MPa_mag'].max():7.2f} MPa, "
              f"final temperature {df['temperature_K'].iloc[-1]:6.1f} K", flush=True)
    ax[0].set_xlabel("true strain (compression)")
    ax[0].set_ylabel("true stress [MPa]")
    ax[1].set_xlabel("true strain (compression)")
    ax[1].set_ylabel("temperature [K]")
    ax[0].legend(fontsize=8)
    fig.suptitle(f"{mat.params.name}: uniaxial compression")
    fig.tight_layout()
    fig.savefig(out / "compression_rates.png", dpi=120)
    plt.close(fig)
    pd.concat(frames).to_csv(out / "compression_all.csv", index=False)
    mat.params.to_json(out / "material.json")
    print(f"wrote {out}/compression_all.csv, one CSV per rate, compression_rates.png and material.json "
          f"({time.perf_counter() - t0:.1f} s)")
    return 0


if __name__ == "__main__":  # pragma: no cover
    from bcp_cli import main

    sys.exit(main(["demo"]))
