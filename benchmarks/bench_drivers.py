"""Accuracy and cost of the material-point drivers (issue: "simulation error counts as misfit").

For every curve of a matrix, the error of the drivers against a converged reference, over the
whole curve *including the elastic-plastic transition*:

    err = max over the output rows |sigma - sigma_ref| / max |sigma_ref|

(and the same for strain >= 0.1 alone, what the tests compared before).  Matrix, for each parameter
set: uniaxial-stress compression (to true strain 1) and tension (to 0.6) at 1e-3, 1e-1, 1e1, 1e3,
1e5 1/s, adiabatic and isothermal; uniaxial strain (compression to 0.3) and simple shear (to
gamma = 1) at 1e-1 and 1e3 1/s, adiabatic and isothermal; two Hopkinson-like measured strain
histories (ramp-up of the rate, plateau, unloading; ``strain_history``).  Parameter sets: Table 2,
m = 14 (sharp yield), m = 2 with tau_hat = 2 MPa, q = 0, beta = 0 (gradual, strongly rate
dependent, no thermal softening), and a stiff set (mu_I = 3 GPa, kappa_I = 7 GPa, tau_hat = 30 MPa,
m = 8).  The curve is sigma_11 (uniaxial; for uniaxial strain also sigma_11 - sigma_22) or sigma_12
(shear).

Reference: the same driver with fixed increments (``rtol=None``) at 1e4, 2e4, 4e4 and 8e4
increments (histories: every record interval cut into M, 2M, 4M, 8M equal increments, 1e4-8e4 in
all), Richardson extrapolated from the two finest (first order: R = 2 y_2N - y_N); ``ref_conv`` =
|R(4e4, 8e4) - R(2e4, 4e4)| / peak bounds its own error (second order: the finest R is ~4x closer).  Cross-checked once against the independent solve_ivp
re-derivation of ``tests/bcpmat/test_cross_check_ivp.py`` (Table 2, compression to 1, adiabatic).

Columns: fixed increments at the previous defaults (``fixed_default``: 1000 increments uniaxial, 500
shear, the 5e-4 / >= 4 subdivision of histories), at the calibration default (``fixed_400``,
``fits.simulate.N_STEPS`` before) and the diagnose default (``fixed_200``); the error-controlled
default (``adaptive``: ``rtol = drivers.DEFAULT_RTOL``, the driver's default rows, and again with
1e4 output rows so that every point of the dense output is checked).  Cost: kernel calls per curve,
integration steps, wall time per curve (best of 3, DataFrame included).

Also: the calibration prediction ``fits.simulate.simulate_curve`` on the six curves of
``benchmarks/bench_fits.py`` (500 points each) against the reference interpolated (cubic) at the
curves' points, before (fixed 400 increments and linear interpolation, the previous
``simulate_curve``) and now.

Run: python benchmarks/bench_drivers.py [--quick]   (writes benchmarks/results/drivers_accuracy.json;
--quick: Table 2 only, no IVP check, written to drivers_accuracy_quick.json)
"""
from __future__ import annotations

import argparse
import datetime as _dt
import importlib.util
import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
from scipy.interpolate import CubicSpline

import bcpmat
from bcpmat import drivers

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "benchmarks" / "results"
N_REF = (10000, 20000, 40000, 80000)


def parameter_sets():
    t2 = bcpmat.presets.table2()
    return {
        "table2": t2,
        "m14": t2.replace(m=14.0, name="Table 2 with m = 14"),
        "m2_q0_beta0": t2.replace(m=2.0, tau_hat=2e6, q=0.0, beta=0.0, name="m = 2, tau_hat = 2 MPa, q = 0, beta = 0"),
        "stiff_m8": t2.replace(mu_I=3e9, kappa_I=7e9, tau_hat=30e6, m=8.0, name="stiff: mu_I 3 GPa, kappa_I 7 GPa, tau_hat 30 MPa, m 8"),
    }


def hopkinson(n, t_end, ramp, rate, unload_from):
    """A Hopkinson-like record: the rate ramps up over ``ramp``, stays, and reverses from ``unload_from``."""
    t = np.linspace(0.0, t_end, n)
    r = rate * np.clip(t / ramp, 0, 1) * np.clip((unload_from + ramp - t) / ramp, -1, 1)
    eps = np.concatenate([[0.0], np.cumsum(0.5 * (r[1:] + r[:-1]) * np.diff(t))])
    return t, eps


RECORDS = {
    "hopkinson_3e3": hopkinson(60, 100e-6, 10e-6, 3e3, 80e-6),      # the record of tests/bcpmat/test_drivers.py
    "hopkinson_1e4": hopkinson(400, 60e-6, 5e-6, 1e4, 45e-6),
}


def cases(quick=False):
    out = []
    for mode, strain in (("compression", 1.0), ("tension", 0.6)):
        for rate in (1e-3, 1e-1, 1e1, 1e3, 1e5):
            for th in ("adiabatic", "isothermal"):
                out.append(dict(kind="uniaxial_stress", mode=mode, rate=rate, thermal=th, strain=strain))
    for kind, strain in (("uniaxial_strain", 0.3), ("shear", 1.0)):
        for rate in (1e-1, 1e3):
            for th in ("adiabatic", "isothermal"):
                out.append(dict(kind=kind, mode="compression", rate=rate, thermal=th, strain=strain))
    for name in RECORDS:
        out.append(dict(kind="history", mode="compression", record=name, thermal="adiabatic"))
    return out


def label(c):
    if c["kind"] == "history":
        return f"history {c['record']}"
    return f"{c['kind']} {c['mode'] if c['kind'] == 'uniaxial_stress' else ''} {c['rate']:g}/s {c['thermal'][:3]}".replace("  ", " ")


def curve_of(c, df):
    """(x, stress MPa, extra) of a frame: the curve the metric reads."""
    if c["kind"] == "shear":
        return df["F_12"].to_numpy(), df["sigma_12_MPa"].to_numpy(), None
    s = df["true_stress_MPa"].to_numpy()
    extra = (df["sigma_11_MPa"] - df["sigma_22_MPa"]).to_numpy() if c["kind"] == "uniaxial_strain" else None
    return df["true_strain_mag"].to_numpy(), s, extra


def run(mat, c, n_steps=None, rtol=drivers.DEFAULT_RTOL, sub=None):
    """The driver of case ``c``; ``n_steps`` None: the driver's default rows; histories: ``sub``
    increments per record interval with fixed increments (None: ``strain_history``'s defaults)."""
    kw = {} if n_steps is None else {"n_steps": n_steps}
    if c["kind"] == "uniaxial_stress":
        return drivers.uniaxial_stress(mat, c["rate"], c["strain"], c["mode"], thermal=c["thermal"], rtol=rtol, **kw)
    if c["kind"] == "uniaxial_strain":
        return drivers.uniaxial_strain(mat, c["rate"], c["strain"], c["mode"], thermal=c["thermal"], rtol=rtol, **kw)
    if c["kind"] == "shear":
        return drivers.simple_shear(mat, c["rate"], c["strain"], thermal=c["thermal"], rtol=rtol, **kw)
    t, e = RECORDS[c["record"]]
    if sub is None:
        return drivers.strain_history(mat, t, e, c["mode"], thermal=c["thermal"], rtol=rtol)
    return drivers.strain_history(mat, t, e, c["mode"], thermal=c["thermal"], rtol=rtol, max_increment=1.0,
                                  min_substeps=sub)


def timed(fn, repeat=3):
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return out, best


def reference(mat, c):
    """Richardson-extrapolated fixed-increment runs: (rows of the finest common grid, stress, extra,
    theta, convergence estimate).  Constant rate: the 1e4-increment grid; history: the record's rows."""
    ys, xs, exs, ths = [], [], [], []
    n_rec = None
    for N in N_REF:
        if c["kind"] == "history":
            n_rec = RECORDS[c["record"]][0].size
            M = int(round(N / (n_rec - 1)))
            df = run(mat, c, rtol=None, sub=M)
            sl = slice(None, None, M)
        else:
            df = run(mat, c, n_steps=N, rtol=None)
            sl = slice(None, None, N // N_REF[0])
        x, s, ex = curve_of(c, df)
        xs.append(x[sl]); ys.append(s[sl]); exs.append(None if ex is None else ex[sl])
        ths.append(df["temperature_K"].to_numpy()[sl])
    r1 = 2 * ys[-2] - ys[-3]
    r2 = 2 * ys[-1] - ys[-2]
    peak = np.max(np.abs(r2))
    ex = None if exs[0] is None else 2 * exs[-1] - exs[-2]
    return dict(x=xs[-1], s=r2, extra=ex, theta=2 * ths[-1] - ths[-2], conv=float(np.max(np.abs(r2 - r1)) / peak),
                fixed_finest_err=float(np.max(np.abs(ys[-1] - r2)) / peak), peak=float(peak))


def errors(c, ref, df, rows):
    """Errors of a frame at the reference rows ``rows`` (indices into the reference) ..."""
    x, s, ex = curve_of(c, df)
    if c["kind"] == "history":
        t_rec = RECORDS[c["record"]][0]
        s = np.interp(t_rec, df["time_s"].to_numpy(), s)
        th = np.interp(t_rec, df["time_s"].to_numpy(), df["temperature_K"].to_numpy())
        ex = None
        r_s, r_th, r_x = ref["s"], ref["theta"], ref["x"]
    else:
        th = df["temperature_K"].to_numpy()
        r_s, r_th, r_x = ref["s"][rows], ref["theta"][rows], ref["x"][rows]
    peak = ref["peak"]
    d = np.abs(s - r_s) / peak
    out = dict(err=float(d.max()), err_at_strain=float(r_x[int(np.argmax(d))]),
               err_after_0p1=float(d[r_x >= 0.1].max()) if np.any(r_x >= 0.1) else None,
               dtheta_K=float(np.max(np.abs(th - r_th))))
    if ex is not None and ref["extra"] is not None:
        out["err_deviator"] = float(np.max(np.abs(ex - ref["extra"][rows])) / np.max(np.abs(ref["extra"])))
    return out


def rows_of(n_out):
    return slice(None, None, N_REF[0] // n_out)


def one_case(mat, c, dense=True):
    ref = reference(mat, c)
    rec = dict(case=label(c), **{k: v for k, v in c.items()}, peak_MPa=ref["peak"], ref_conv=ref["conv"],
               ref_fixed_80000_err=ref["fixed_finest_err"])
    # fixed increments at the previous defaults, 400 (calibration) and 200 (diagnose)
    default_n = {"uniaxial_stress": 1000, "uniaxial_strain": 1000, "shear": 500}.get(c["kind"])
    variants = [("fixed_default", default_n)]
    if c["kind"] != "history":
        variants += [("fixed_400", 400), ("fixed_200", 200)]
    for name, n in variants:
        df, wall = timed(lambda: run(mat, c, n_steps=n, rtol=None))
        rows = None if c["kind"] == "history" else rows_of(n)
        rec[name] = dict(rows=len(df), **errors(c, ref, df, rows), calls=df.attrs["kernel_calls"],
                         steps=df.attrs["steps"], ms=1e3 * wall)
    df, wall = timed(lambda: run(mat, c))
    rows = None if c["kind"] == "history" else rows_of(len(df) - 1)
    rec["adaptive"] = dict(rows=len(df), **errors(c, ref, df, rows), calls=df.attrs["kernel_calls"],
                           steps=df.attrs["steps"], ms=1e3 * wall)
    if dense and c["kind"] != "history":
        df = run(mat, c, n_steps=N_REF[0])
        e = errors(c, ref, df, rows_of(N_REF[0]))
        rec["adaptive"]["err_1e4_rows"] = e["err"]
        rec["adaptive"]["err_1e4_rows_at_strain"] = e["err_at_strain"]
    return rec


# ----------------------------------------------------------------------------- calibration curves
def calibration_curves(mat):
    """simulate_curve on the six curves of bench_fits (500 points, 0.005..1), before and now."""
    from fits.simulate import simulate_curve, thermal_of
    from fits.testset import Curve
    design = [(r, 293.0) for r in (1e-3, 1e-1, 1e1, 1e3, 5e3)] + [(1e-3, 323.0)]
    out = []
    eps = np.linspace(0.005, 1.0, 500)
    for rate, T in design:
        curve = Curve(f"comp_{rate:.0e}_{T:.0f}K", "compression", rate, T, "auto", eps, np.ones_like(eps))
        th = "adiabatic" if thermal_of(curve) else "isothermal"
        ys = []
        for N in N_REF:
            df = drivers.uniaxial_stress(mat, rate, 1.0, n_steps=N, temperature=T, thermal=th, rtol=None)
            ys.append(df["true_stress_MPa_mag"].to_numpy()[:: N // N_REF[0]])
        x = df["true_strain_mag"].to_numpy()[:: N_REF[-1] // N_REF[0]]
        r = 2 * ys[-1] - ys[-2]
        ref = CubicSpline(x, r)(eps)
        peak = np.max(np.abs(r))
        rec = dict(curve=curve.test_id, thermal=th, peak_MPa=float(peak))
        for n in (200, 400, 800):
            def old():
                d = drivers.uniaxial_stress(mat, rate, 1.0, n_steps=n, temperature=T, thermal=th, rtol=None)
                return d, np.interp(eps, d["true_strain_mag"], d["true_stress_MPa_mag"])
            (d, pred), wall = timed(old)
            rec[f"before_fixed_{n}"] = dict(err=float(np.max(np.abs(pred - ref)) / peak),
                                            calls=d.attrs["kernel_calls"], ms=1e3 * wall)
        sim, wall = timed(lambda: simulate_curve(mat, curve))
        d = np.abs(sim.stress_Pa / 1e6 - ref) / peak
        rec["now"] = dict(err=float(d.max()), err_at_strain=float(eps[int(np.argmax(d))]),
                          calls=sim.frame.attrs["kernel_calls"], steps=sim.frame.attrs["steps"], ms=1e3 * wall)
        out.append(rec)
    return out


# ----------------------------------------------------------------------------- IVP cross-check
def _load(name, path):
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def ivp_crosscheck(mat):
    """The reference and the adaptive default against tests/bcpmat/test_cross_check_ivp.py's solve_ivp."""
    conf = _load("bcp_conftest", ROOT / "tests" / "bcpmat" / "conftest.py")
    ivp = _load("bcp_ivp", ROOT / "tests" / "bcpmat" / "test_cross_check_ivp.py")

    class R:
        inv_langevin = staticmethod(conf._inv_langevin_ref)
        principal = staticmethod(conf.eight_chain_principal)
        tensor = staticmethod(conf.eight_chain_tensor)

    out = []
    for rate in (1e-3, 1e3, 1e5):
        r = ivp._reference(mat.params.values, R, rate)
        c = dict(kind="uniaxial_stress", mode="compression", rate=rate, thermal="adiabatic", strain=1.0)
        ref = reference(mat, c)
        peak = np.max(np.abs(r[:, 1]))
        refi = np.abs(CubicSpline(ref["x"], ref["s"])(r[:, 0]))
        df = drivers.uniaxial_stress(mat, rate, 1.0, thermal="adiabatic", at=r[:, 0])
        ad = np.interp(r[:, 0], df["true_strain_mag"], df["true_stress_MPa_mag"])
        out.append(dict(rate=rate, peak_MPa=float(peak),
                        reference_vs_ivp=float(np.max(np.abs(refi - r[:, 1])) / peak),
                        adaptive_vs_ivp=float(np.max(np.abs(ad - r[:, 1])) / peak),
                        adaptive_vs_ivp_dtheta_K=float(np.max(np.abs(np.interp(r[:, 0], df["true_strain_mag"],
                                                                               df["temperature_K"]) - r[:, 2])))))
    return out


def summarize(matrix):
    keys = ("fixed_default", "fixed_400", "fixed_200", "adaptive")
    s = {}
    for k in keys:
        recs = [m[k] for m in matrix if k in m]
        s[k] = dict(max_err=max(r["err"] for r in recs),
                    max_err_after_0p1=max((r["err_after_0p1"] for r in recs if r["err_after_0p1"] is not None)),
                    median_calls=float(np.median([r["calls"] for r in recs])),
                    max_calls=int(max(r["calls"] for r in recs)),
                    median_ms=float(np.median([r["ms"] for r in recs])))
    s["adaptive"]["max_err_1e4_rows"] = max(m["adaptive"].get("err_1e4_rows", 0.0) for m in matrix)
    s["adaptive"]["median_steps"] = float(np.median([m["adaptive"]["steps"] for m in matrix]))
    s["max_ref_conv"] = max(m["ref_conv"] for m in matrix)
    return s


def machine():
    try:
        cpu = next(line.split(":", 1)[1].strip() for line in open("/proc/cpuinfo") if line.startswith("model name"))
    except (OSError, StopIteration):
        cpu = platform.processor()
    try:
        commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True,
                                text=True).stdout.strip()
        dirty = bool(subprocess.run(["git", "status", "--porcelain", "--", "bcpmat", "fits/simulate.py",
                                     "benchmarks/bench_drivers.py"], cwd=ROOT, capture_output=True,
                                    text=True).stdout.strip())
    except OSError:
        commit, dirty = "?", True
    return dict(cpu=cpu, python=platform.python_version(), numpy=np.__version__, commit=commit,
                drivers_worktree_dirty=dirty, load_average=os.getloadavg()[0],
                date=_dt.datetime.now().isoformat(timespec="seconds"))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="Table 2 only, no IVP cross-check")
    a = ap.parse_args(argv)
    t_start = time.perf_counter()
    sets = parameter_sets()
    if a.quick:
        sets = {"table2": sets["table2"]}
    bcpmat.Material(sets["table2"])
    drivers.uniaxial_stress(bcpmat.Material(sets["table2"]), 1e3, 0.01, n_steps=2)   # compile outside the timing
    drivers.uniaxial_stress(bcpmat.Material(sets["table2"]), 1e3, 0.01, n_steps=2, rtol=None)
    matrix = []
    hdr = (f"{'set':12s} {'case':34s} {'peak':>7s} {'ref':>7s} | {'fixed def':>9s} {'fix 400':>8s} {'fix 200':>8s} "
           f"{'calls':>6s} | {'adaptive':>8s} {'1e4 rows':>8s} {'>=0.1':>8s} {'calls':>6s} {'steps':>5s} {'ms':>5s}")
    print(f"rtol = {drivers.DEFAULT_RTOL:g}; errors: max |sigma - sigma_ref| / peak |sigma_ref| over the curve")
    print(hdr)
    for sname, params in sets.items():
        mat = bcpmat.Material(params)
        for c in cases(a.quick):
            rec = one_case(mat, c)
            rec["set"] = sname
            matrix.append(rec)
            fd, ad = rec["fixed_default"], rec["adaptive"]
            f4 = rec.get("fixed_400", {}).get("err", float("nan"))
            f2 = rec.get("fixed_200", {}).get("err", float("nan"))
            print(f"{sname:12s} {rec['case']:34s} {rec['peak_MPa']:7.1f} {rec['ref_conv']:7.1e} | {fd['err']:9.2e} "
                  f"{f4:8.2e} {f2:8.2e} {fd['calls']:6d} | {ad['err']:8.2e} {ad.get('err_1e4_rows', float('nan')):8.2e} "
                  f"{ad['err_after_0p1'] if ad['err_after_0p1'] is not None else float('nan'):8.2e} {ad['calls']:6d} "
                  f"{ad['steps']:5d} {ad['ms']:5.2f}", flush=True)
    summary = summarize(matrix)
    print("summary:", json.dumps(summary, indent=1))
    mat = bcpmat.Material(sets["table2"])
    print("calibration curves (benchmarks/bench_fits.py design), simulate_curve vs reference at the 500 points:")
    cal = calibration_curves(mat)
    for r in cal:
        print(f"  {r['curve']:18s} {r['thermal']:10s} before (fixed 400 + interp) {r['before_fixed_400']['err']:.2e} "
              f"[{r['before_fixed_400']['calls']} calls, {r['before_fixed_400']['ms']:.2f} ms]; now {r['now']['err']:.2e} "
              f"at strain {r['now']['err_at_strain']:.3f} [{r['now']['calls']} calls, {r['now']['steps']} steps, "
              f"{r['now']['ms']:.2f} ms]")
    ivp = []
    if not a.quick:
        print("IVP cross-check (tests/bcpmat/test_cross_check_ivp.py, Table 2 compression to 1, adiabatic):")
        ivp = ivp_crosscheck(mat)
        for r in ivp:
            print(f"  {r['rate']:g} 1/s: reference vs IVP {r['reference_vs_ivp']:.2e}, adaptive default vs IVP "
                  f"{r['adaptive_vs_ivp']:.2e} (theta {r['adaptive_vs_ivp_dtheta_K']:.3f} K)")
    wall = time.perf_counter() - t_start
    doc = dict(what="driver accuracy against a converged reference (benchmarks/bench_drivers.py)",
               metric="max over output rows |sigma - sigma_ref| / max |sigma_ref|", rtol=drivers.DEFAULT_RTOL,
               reference=f"fixed increments {N_REF}, Richardson 2 y_8e4 - y_4e4", machine=machine(),
               wall_s=wall, summary=summary, matrix=matrix, calibration_curves=cal, ivp_crosscheck=ivp,
               parameter_sets={k: v.name for k, v in sets.items()})
    path = OUT / ("drivers_accuracy_quick.json" if a.quick else "drivers_accuracy.json")
    path.write_text(json.dumps(doc, indent=1))
    print(f"written {path} ({wall:.0f} s)")


if __name__ == "__main__":
    sys.exit(main())
