"""Which extra test would separate two effects (or make one identifiable)?

A menu of feasible extra tests is built around the test set (tension at the lowest rate, another
temperature above and below, a Hopkinson rate, a decade above the highest and below the lowest rate,
a relaxation hold, a load reversal: compression then tension in one specimen, test-set mode
``cyclic``).  Each is simulated with the two competing refitted models; the test whose
predictions differ most (NMAD between the two predictions, eq. 23) is proposed.
"""
from __future__ import annotations

import numpy as np

import bcpmat
from bcpmat import drivers
from fits.simulate import SimulationError, simulate_curve
from fits.testset import Curve

__all__ = ["menu", "separating_tests", "identifying_tests"]


def menu(testset) -> list[dict]:
    curves = list(testset)
    rates = [c.strain_rate_1_per_s for c in curves]
    temps = [c.temperature_K for c in curves]
    T0 = float(np.median(temps))
    lo, hi = min(rates), max(rates)
    out = [
        {"test": f"tension at {lo:.3g} 1/s, {T0:.0f} K (to strain 0.3)", "mode": "tension", "rate": lo, "T": T0, "emax": 0.3},
        {"test": f"compression at {lo:.3g} 1/s, {max(temps) + 40:.0f} K", "mode": "compression", "rate": lo, "T": max(temps) + 40, "emax": 0.8},
        {"test": f"compression at {lo:.3g} 1/s, {min(temps) - 40:.0f} K", "mode": "compression", "rate": lo, "T": min(temps) - 40, "emax": 0.8},
        {"test": f"Hopkinson compression at 3e3 1/s, {T0:.0f} K", "mode": "compression", "rate": 3e3, "T": T0, "emax": 0.6},
        {"test": f"adiabatic compression at 1 1/s, {T0:.0f} K (test time ~ heat-diffusion time)", "mode": "compression", "rate": 1.0, "T": T0, "emax": 0.8, "thermal": "adiabatic"},
        {"test": f"compression at {10 * hi:.3g} 1/s (a decade above the highest)", "mode": "compression", "rate": 10 * hi, "T": T0, "emax": 0.6},
        {"test": f"compression at {lo / 10:.3g} 1/s (a decade below the lowest)", "mode": "compression", "rate": lo / 10, "T": T0, "emax": 0.8},
        {"test": f"relaxation: compression to 0.3 at 1e-2 1/s, hold 100 s, {T0:.0f} K", "mode": "relax", "rate": 1e-2, "T": T0, "emax": 0.3},
        {"test": f"load reversal: compression to 0.3, then tension to +0.1, at {lo:.3g} 1/s, {T0:.0f} K "
                 "(mode cyclic: back stress, Bauschinger effect)", "mode": "cyclic", "rate": lo, "T": T0, "emax": 0.3,
         "reverse_to": 0.1},
    ]
    return out


def _run(params, t):
    mat = bcpmat.Material(params)
    if t["mode"] == "relax":
        df = drivers.load_unload_relax(mat, [{"to": -t["emax"], "rate": t["rate"]}, {"hold": 100.0}],
                                       temperature=t["T"], thermal="isothermal")
        return df["true_stress_MPa_mag"].to_numpy()
    if t["mode"] == "cyclic":
        # signed true strain, tension positive (docs/data.md): down to -emax, back up to reverse_to
        x = np.concatenate([np.linspace(-0.01, -t["emax"], 30), np.linspace(-t["emax"], t["reverse_to"], 41)[1:]])
    else:
        x = np.linspace(0.01, t["emax"], 40)
    c = Curve("probe", t["mode"], t["rate"], t["T"], t.get("thermal", "auto"), x, np.ones_like(x))
    return simulate_curve(mat, c, 200).stress_Pa / 1e6


def separating_tests(params_a, params_b, testset) -> list[dict]:
    """Menu tests ranked by how differently the two models predict them: mean |a - b| relative to
    max(mean |a|, mean |b|, the median curve stress of the test set) in % (eq. 23's form, with a
    floor so that a test where both models predict almost no stress does not look decisive)."""
    ref = float(np.median([np.mean(np.abs(c.true_stress_Pa)) for c in testset])) / 1e6
    rows = []
    for t in menu(testset):
        try:
            a, b = _run(params_a, t), _run(params_b, t)
            d = 100.0 * float(np.mean(np.abs(a - b))) / max(np.mean(np.abs(a)), np.mean(np.abs(b)), ref)
        except (SimulationError, drivers.DriverError, bcpmat.MaterialPointError, ValueError) as exc:
            d, a = float("nan"), str(exc)
        rows.append({"test": t["test"], "difference_percent": d})
    rows.sort(key=lambda r: -(r["difference_percent"] if np.isfinite(r["difference_percent"]) else -1))
    return rows


def identifying_tests(entry, base_params, testset, mimic=None) -> list[dict]:
    """Menu tests ranked by how differently a typical magnitude of ``entry`` and ``mimic`` predict
    them.  ``mimic`` is the baseline with its free parameters moved (linearised least squares) to
    imitate the typical effect on the *existing* tests: what the effect adds beyond what the
    baseline can already absorb; default: the baseline itself."""
    typ = entry.apply(base_params, **{p.name: p.typical for p in entry.parameters})
    return separating_tests(mimic if mimic is not None else base_params, typ, testset)


def mimic_params(P, base, S, steps):
    """The baseline parameters moved by the linearised least-squares step that best imitates the
    sensitivity ``S @ steps`` (Pa) on the existing tests (interior free parameters only)."""
    d = S @ np.asarray(steps, float)
    a = P.w / P.scale
    keep = [j for j, n in enumerate(base.free)]
    A = a[:, None] * base.J[:, keep]
    norms = np.linalg.norm(A, axis=0)
    norms[norms == 0] = 1.0
    dth, *_ = np.linalg.lstsq(A / norms, a * d, rcond=1e-8)
    dth = dth / norms
    vals = base.params.all_values()
    b = base.fit_info.get("bounds") or {}
    new = {}
    for j, n in zip(keep, [base.free[k] for k in keep]):
        lo, hi = b.get(n, (-np.inf, np.inf))
        new[n] = float(np.clip(vals[n] + dth[keep.index(j)], lo, hi))
    try:
        return base.params.replace(**new)
    except Exception:  # noqa: BLE001 - an out-of-range imitation: fall back to the baseline
        return base.params
