"""Figures of a calibration: model vs data for every curve, with a residual strip under each."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from fits.objective import nmad

__all__ = ["plot_fit"]


def _dense(params, curve):
    """Model curve of ``params`` on a dense strain grid along the curve's path (x, stress MPa)."""
    import bcpmat
    from fits.simulate import SimulationError, simulate_curve
    from fits.testset import Curve

    if curve.time_s is not None or curve.signed:
        probe = curve
    else:
        x = np.linspace(0.0, float(np.max(curve.true_strain)), 200)
        probe = Curve(curve.test_id, curve.mode, curve.strain_rate_1_per_s, curve.temperature_K, curve.thermal,
                      x, np.ones_like(x))
    try:
        sim = simulate_curve(bcpmat.Material(params), probe)
    except SimulationError:
        return None
    return probe.true_strain, sim.stress_Pa / 1e6


def plot_fit(testset, predictions: dict, path: str | Path, title: str = "", extra: dict | None = None,
             params=None) -> Path:
    """One panel per curve: data (points) and model (line) of stress magnitude vs strain (signed,
    tension positive, for a ``cyclic`` curve: its loops), and a
    residual strip (model - data at the data points, MPa) below; curves the model failed on are
    marked.  With ``params`` the model line is simulated densely along each curve's path.

    ``extra``: optional {label: predictions} of other models drawn as dashed lines.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    curves = list(testset)
    n = len(curves)
    ncol = min(4, n)
    nrow = math.ceil(n / ncol)
    fig = plt.figure(figsize=(4.0 * ncol, 3.6 * nrow))
    gs = fig.add_gridspec(2 * nrow, ncol, height_ratios=[3, 1] * nrow, hspace=0.05, wspace=0.3)
    for k, c in enumerate(curves):
        r, col = divmod(k, ncol)
        ax = fig.add_subplot(gs[2 * r, col])
        axr = fig.add_subplot(gs[2 * r + 1, col], sharex=ax)
        x = c.true_strain
        y = c.true_stress_Pa / 1e6
        mask = c.point_weight if c.point_weight is not None else np.ones_like(y)
        ax.plot(x[mask > 0], y[mask > 0], "o", ms=2.5, color="0.3", label="data")
        if np.any(mask <= 0):
            ax.plot(x[mask <= 0], y[mask <= 0], "o", ms=2.5, color="0.8", label="weight 0")
        p = predictions.get(c.test_id)
        if p is None:
            ax.text(0.5, 0.5, "model failed", transform=ax.transAxes, ha="center", color="r")
        else:
            dense = _dense(params, c) if params is not None else None
            xs, ps = dense if dense is not None else (x, p / 1e6)
            ax.plot(xs, ps, "-", color="C0", label=f"model ({nmad(c.true_stress_Pa, p, c.point_weight):.1f} %)")
            axr.plot(x, p / 1e6 - y, "-", color="C0", lw=1)
        for j, (lab, preds) in enumerate((extra or {}).items()):
            q = preds.get(c.test_id)
            if q is not None:
                ax.plot(x, q / 1e6, "--", color=f"C{j + 1}", label=f"{lab} ({nmad(c.true_stress_Pa, q, c.point_weight):.1f} %)")
                axr.plot(x, q / 1e6 - y, "--", color=f"C{j + 1}", lw=1)
        axr.axhline(0, color="0.5", lw=0.5)
        ax.set_title(f"{c.test_id}\n{c.mode}, {c.strain_rate_1_per_s:.3g} 1/s, {c.temperature_K:.0f} K", fontsize=8)
        ax.tick_params(labelbottom=False, labelsize=7)
        axr.tick_params(labelsize=7)
        axr.set_xlabel("true strain", fontsize=8)
        if col == 0:
            ax.set_ylabel("true stress [MPa]", fontsize=8)
            axr.set_ylabel("resid.", fontsize=8)
        ax.legend(fontsize=6)
    if title:
        fig.suptitle(title, fontsize=10)
    path = Path(path)
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return path
