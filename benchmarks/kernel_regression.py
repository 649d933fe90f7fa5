"""Regression guard for the compiled bcpmat kernel (performance work must not change results).

Records, with the current kernel, the outputs (sigma, state, theta, dissipation, status) of

* 2000 points on random 3-D deformation paths of 30 increments each (general, diagonal,
  axisymmetric ``diag(a, b, b)`` and rotating paths; loading, reversal and holds), with time steps
  from 1e-8 to 1 s and strain rates from 1e-4 to 1e8 1/s, adiabatic and isothermal, for the
  Table 2 preset; the same paths for a subset of 300 points with the Kroger approximant and with
  all four built-in effects switched on (flow, modulus and heat hooks active);
* the compiled uniaxial-stress driver at 1e-3, 1e3 and 1e5 1/s (the ``drivers.uniaxial_stress``
  inputs are stored, so changes to ``drivers.py`` do not matter);
* the compiled mixed driver in simple shear (all of F prescribed) and in uniaxial tension with
  sigma_22 = sigma_33 = 0 stress-controlled.

Usage::

    python benchmarks/kernel_regression.py                # record  -> benchmarks/results/kernel_reference.npz
    python benchmarks/kernel_regression.py --check        # recompute, print max relative differences
    python benchmarks/kernel_regression.py --check --ref other.npz

Differences are reported (a) relative to the largest |value| of that quantity over the whole case
("global"), and (b) per path, relative to the largest |value| along that path (with a small
absolute floor) ("per path", the stricter one).  Status codes must agree exactly.  The check exits
with code 1 if any global difference exceeds ``--tol`` (default 1e-9) or a status differs.
"""
from __future__ import annotations

import argparse
import sys
import time

import numpy as np

import bcpmat
from bcpmat import drivers

N_POINTS = 2000
N_INC = 30
N_SUB = 300          # points used for the Kroger and effects variants
GROUP = 50           # points sharing one dt sequence (the kernel takes one dt per call)
from pathlib import Path
DEFAULT_REF = str(Path(__file__).resolve().parent / "results" / "kernel_reference.npz")


# ----------------------------------------------------------------------------- inputs
def make_paths(seed: int = 20261212):
    """F histories (N_POINTS, N_INC + 1, 3, 3) and dt (N_POINTS // GROUP, N_INC)."""
    rng = np.random.default_rng(seed)
    n = N_POINTS
    ng = n // GROUP
    dt = 10.0 ** rng.uniform(-8.0, 0.0, size=(ng, N_INC))
    kind = np.arange(n) % 4       # 0 general, 1 diagonal, 2 axisymmetric, 3 general + spin
    F = np.empty((n, N_INC + 1, 3, 3))
    F[:, 0] = np.eye(3)
    eye = np.eye(3)
    for i in range(n):
        g = i // GROUP
        D = rng.normal(size=(3, 3))
        for k in range(N_INC):
            # direction drifts slowly; occasional reversal / hold
            D = D + 0.3 * rng.normal(size=(3, 3))
            if kind[i] == 1:
                D = np.diag(np.diag(D))
            elif kind[i] == 2:
                a = D[0, 0]
                D = np.diag([a, -0.5 * a, -0.5 * a])
            Lk = D.copy()
            if kind[i] != 2:
                Lk = 0.5 * (Lk + Lk.T)
            tr = np.trace(Lk) / 3.0
            Lk = Lk - tr * eye + 0.05 * tr * eye          # nearly isochoric
            if kind[i] == 3:
                W = rng.normal(size=(3, 3))
                Lk = Lk + 2.0 * (W - W.T)
            Lk /= np.linalg.norm(Lk)
            u = rng.uniform()
            if u < 0.15:
                Lk = -Lk
            elif u < 0.25:
                Lk = 0.0 * Lk                             # hold: relaxation
            de = 10.0 ** rng.uniform(-4.5, np.log10(0.06))
            rate = np.clip(de / dt[g, k], 1e-4, 1e8)
            de = rate * dt[g, k]
            F[i, k + 1] = (eye + de * Lk) @ F[i, k]
    return F, dt


def run_paths(mat, F, dt, adiabatic, idx=None):
    n_all = F.shape[0]
    idx = np.arange(n_all) if idx is None else idx
    ns = mat.n_state
    n = idx.size
    sig = np.zeros((n, N_INC, 3, 3)); sto = np.zeros((n, N_INC, ns))
    tho = np.zeros((n, N_INC)); dso = np.zeros((n, N_INC)); sto_s = np.zeros((n, N_INC), dtype=np.int64)
    groups = idx // GROUP
    for g in np.unique(groups):
        sel = np.flatnonzero(groups == g)
        pts = idx[sel]
        m = pts.size
        st = np.ascontiguousarray(mat.init_state(m))
        th = np.full(m, 293.0)
        for k in range(N_INC):
            Fa = np.ascontiguousarray(F[pts, k]); Fb = np.ascontiguousarray(F[pts, k + 1])
            s = np.zeros((m, 3, 3)); so = st.copy(); to = th.copy(); do = np.zeros(m)
            status = np.zeros(m, dtype=np.int64)
            mat.kernel(Fa, Fb, float(dt[g, k]), th, st, mat.vector, bool(adiabatic), s, so, to, do, status)
            bad = status != 0
            so[bad] = st[bad]; to[bad] = th[bad]; s[bad] = 0.0; do[bad] = 0.0
            sig[sel, k] = s; sto[sel, k] = so; tho[sel, k] = to; dso[sel, k] = do; sto_s[sel, k] = status
            st, th = so, to
    return dict(sigma=sig, state=sto, theta=tho, diss=dso, status=sto_s)


def run_drivers(mat):
    out = {}
    ns = mat.n_state
    st0 = mat.init_state(1, 293.0)[0]
    for rate in (1e-3, 1e3, 1e5):
        t, eps = drivers.constant_rate_path(rate, 1.0, 1000, "compression")
        t = np.ascontiguousarray(t, dtype=float); eps = np.ascontiguousarray(eps, dtype=float)
        n = t.size
        oF = np.zeros((n, 3, 3)); osg = np.zeros((n, 3, 3)); oth = np.zeros(n)
        ost = np.zeros((n, ns)); od = np.zeros(n); oit = np.zeros(n, dtype=np.int64)
        status, step = mat.compiled.drive_uniaxial(t, eps, True, 293.0, st0, mat.vector, True, 1e-8, 1e-3, 30,
                                               oF, osg, oth, ost, od, oit)
        out[f"uniaxial_{rate:g}"] = dict(F=oF[None], sigma=osg[None], state=ost[None], theta=oth[None],
                                         diss=od[None], status=np.array([[status, step]]))
    # mixed: simple shear (all F prescribed) and uniaxial tension with free lateral stresses
    for name, n_steps, rate, build in (
        ("simple_shear", 400, 1e3, "shear"),
        ("mixed_tension", 300, 1e2, "tension"),
    ):
        gam = 1.0 if build == "shear" else 0.6
        t = np.linspace(0.0, gam / rate, n_steps + 1)
        targets = np.zeros((t.size, 9)); targets[:, [0, 4, 8]] = 1.0
        ctrl = np.zeros(9, dtype=np.int64)
        if build == "shear":
            targets[:, 1] = rate * t
        else:
            targets[:, 0] = np.exp(rate * t)
            ctrl[4] = 1; ctrl[8] = 1
            targets[:, 4] = 0.0; targets[:, 8] = 0.0
        n = t.size
        oF = np.zeros((n, 3, 3)); osg = np.zeros((n, 3, 3)); oth = np.zeros(n)
        ost = np.zeros((n, ns)); od = np.zeros(n); oit = np.zeros(n, dtype=np.int64)
        status, step = mat.compiled.drive_mixed(t, targets, ctrl, 293.0, st0, mat.vector, True, 1e-8, 1e-3, 25,
                                            oF, osg, oth, ost, od, oit)
        out[name] = dict(F=oF[None], sigma=osg[None], state=ost[None], theta=oth[None],
                         diss=od[None], status=np.array([[status, step]]))
    return out


def materials():
    base = bcpmat.presets.table2()
    mat = bcpmat.Material(base)
    kro = bcpmat.Material(base, langevin="kroger")
    eff = (base.with_effect("network_temperature", a_N=1.0).with_effect("pressure_dependent_flow", alpha_bj=0.15)
           .with_effect("partial_adiabatic", k_loss=50.0).with_effect("rate_dependent_modulus", c_E=0.05))
    return mat, kro, bcpmat.Material(eff)


def compute():
    F, dt = make_paths()
    mat, kro, eff = materials()
    sub = np.arange(0, N_POINTS, N_POINTS // N_SUB)[:N_SUB]
    cases = {}
    t0 = time.perf_counter()
    for adi in (True, False):
        tag = "adiabatic" if adi else "isothermal"
        cases[f"paths_{tag}"] = run_paths(mat, F, dt, adi)
        cases[f"paths_kroger_{tag}"] = run_paths(kro, F, dt, adi, sub)
        cases[f"paths_effects_{tag}"] = run_paths(eff, F, dt, adi, sub)
    cases.update(run_drivers(mat))
    print(f"computed in {time.perf_counter() - t0:.1f} s (after compilation)")
    return cases


#: increments of the random paths kept in the committed reference (errors propagate along a path,
#: so the first, early, middle and last increments catch a change; all 30 would take 21 MB)
STORED_INCREMENTS = (0, 4, 14, N_INC - 1)


def stored(cases):
    """The part of the results kept in the reference file."""
    out = {}
    for c, d in cases.items():
        if c.startswith("paths_"):
            out[c] = {q: v[:, list(STORED_INCREMENTS)] for q, v in d.items()}
        else:
            out[c] = d
    return out


def flatten(cases):
    return {f"{c}/{q}": v for c, d in cases.items() for q, v in d.items()}


def unflatten(npz):
    cases = {}
    for key in npz.files:
        c, q = key.split("/")
        cases.setdefault(c, {})[q] = npz[key]
    return cases


FLOORS = dict(sigma=1e-3, theta=1e-12, diss=1e-12)


def compare(ref, new, tol):
    worst = 0.0
    ok = True
    print(f"{'case':28s} {'quantity':10s} {'global':>10s} {'per path':>10s}")
    for c in ref:
        r, n = ref[c], new[c]
        if not np.array_equal(r["status"], n["status"]):
            nbad = int(np.sum(r["status"] != n["status"]))
            print(f"{c:28s} status     {nbad} DIFFERENT status codes")
            ok = False
        else:
            nfail = int(np.sum(r["status"][..., 0] != 0)) if c.startswith(("uniaxial", "simple", "mixed")) else int(np.sum(r["status"] != 0))
            print(f"{c:28s} status     identical ({nfail} failing entries in the reference)")
        for q in ("sigma", "theta", "diss", "state"):
            a = r[q].reshape(r[q].shape[0], r[q].shape[1], -1)
            b = n[q].reshape(a.shape)
            d = np.abs(b - a)
            if q == "state":
                # per state column: relative to the largest |value| of the column
                scale_g = np.maximum(np.abs(a).max(axis=(0, 1)), 1e-300)
                scale_p = np.maximum(np.abs(a).max(axis=1, keepdims=True), 1e-12)
                # the pressure (last base column) is a stress: scale it like sigma (in simple shear
                # it is round-off noise around zero)
                sg = np.abs(r["sigma"].reshape(a.shape[0], a.shape[1], -1))
                scale_g[15] = max(scale_g[15], float(sg.max()))
                scale_p[:, :, 15] = np.maximum(scale_p[:, :, 15], np.maximum(sg.max(axis=(1, 2)), FLOORS["sigma"])[:, None])
                g = float(np.max(d / scale_g)) if d.size else 0.0
                pp = float(np.max(d / scale_p)) if d.size else 0.0
            else:
                if q == "theta":
                    a = a - 293.0; b = b - 293.0   # temperature rise
                scale_g = max(float(np.abs(a).max()), 1e-300)
                g = float(d.max()) / scale_g
                scale_p = np.maximum(np.abs(a).max(axis=(1, 2), keepdims=True), FLOORS[q])
                pp = float(np.max(d / scale_p))
            if not np.all(np.isfinite(b)):
                ok = False
            worst = max(worst, g)
            flag = "" if g <= tol else "  <-- exceeds tol"
            print(f"{c:28s} {q:10s} {g:10.2e} {pp:10.2e}{flag}")
    print(f"MAX global relative difference: {worst:.3e} (tol {tol:g}); statuses {'identical' if ok else 'DIFFER'}")
    return ok and worst <= tol


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--check", action="store_true", help="compare the current kernel with the reference")
    ap.add_argument("--ref", default=DEFAULT_REF)
    ap.add_argument("--tol", type=float, default=1e-9)
    a = ap.parse_args(argv)
    cases = stored(compute())
    if not a.check:
        np.savez_compressed(a.ref, **flatten(cases))
        print(f"reference written to {a.ref}")
        return 0
    with np.load(a.ref) as z:
        ref = unflatten(z)
    return 0 if compare(ref, cases, a.tol) else 1


if __name__ == "__main__":
    sys.exit(main())
