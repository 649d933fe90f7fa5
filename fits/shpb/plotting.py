"""Figure of a reduction (:func:`plot_reduction`): face waves [1e-3 strain, tension +],
equilibrium ratio R with the weight mask and the face forces [N], engineering and true
stress [MPa] - strain, strain rate [1/s] vs time [us]."""
from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from .reduction import ShpbResult

__all__ = ["plot_reduction"]


def plot_reduction(result: ShpbResult, path, *, title: str = ""):
    """PNG of a reduction: face waves, equilibrium ratio with the weight mask, stress-strain
    (engineering and true, full-weight part marked) and strain rate vs time."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    r = result
    us = r.time_s * 1e6
    fig, ax = plt.subplots(2, 2, figsize=(11, 8))
    a = ax[0, 0]
    a.plot(us, r.eps_i * 1e3, label="incident")
    a.plot(us, r.eps_r * 1e3, label="reflected")
    a.plot(us, r.eps_t * 1e3, label="transmitted")
    a.plot(us, (r.eps_i + r.eps_r) * 1e3, "k:", lw=1, label="incident + reflected")
    a.set(xlabel="time at specimen faces [us]", ylabel="bar strain [1e-3] (tension +)",
          title="waves at the specimen faces")
    a.legend(fontsize=8)
    a = ax[0, 1]
    a.plot(us, np.clip(r.equilibrium_ratio, 0, 1), label="R = 2|F1-F2|/|F1+F2| (clipped at 1)")
    a.plot(us, r.point_weight, "k--", label="point weight")
    a.axhline(r.info.get("r_equilibrium", 0.1), color="r", lw=0.8, ls=":",
              label="equilibrium threshold")
    a2 = a.twinx()
    a2.plot(us, r.F1_N, "C2", lw=0.8, label="F1 (front)")
    a2.plot(us, r.F2_N, "C3", lw=0.8, label="F2 (back)")
    a2.set_ylabel("face force [N] (compression +)")
    a.set(xlabel="time [us]", ylabel="R, weight", ylim=(0, 1.05), title="stress equilibrium")
    a.legend(fontsize=7, loc="upper left")
    a2.legend(fontsize=7, loc="lower right")
    keep = (r.time_s >= 0) & (r.time_s <= r.t_end_s)
    full = keep & (r.point_weight >= 1)
    a = ax[1, 0]
    a.plot(r.eng_strain[keep], r.eng_stress_Pa[keep] / 1e6, "C0", lw=0.8, label="engineering")
    a.plot(r.true_strain[keep], r.true_stress_Pa[keep] / 1e6, "C1", lw=0.8, label="true")
    a.plot(r.true_strain[full], r.true_stress_Pa[full] / 1e6, "C1", lw=2.5,
           label="true, weight 1")
    a.set(xlabel="strain (compression +)", ylabel="stress [MPa]",
          title=f"{r.analysis}-wave" + (", dispersion corrected" if r.dispersion else ""))
    a.legend(fontsize=8)
    a = ax[1, 1]
    a.plot(us, r.variants["rate_12"], label="2 c0 eps_r / L (1-, 2-wave)")
    a.plot(us, r.variants["rate_3"], label="3-wave")
    for tv, name in ((r.t_equilibrium_s, "equilibrium"), (r.t_unload_s, "unloading")):
        a.axvline(tv * 1e6, color="k", lw=0.8, ls=":")
        a.text(tv * 1e6, a.get_ylim()[1] * 0.9, " " + name, fontsize=7)
    a.set(xlabel="time [us]", ylabel="engineering strain rate [1/s]", title="strain rate")
    a.legend(fontsize=8)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)
