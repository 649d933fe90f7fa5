"""One impact to its answer: build the model, run it until the outcome is settled (or to a fixed
time), summarise and write the outputs.  Used by ``bcp impact`` and by the velocity sweeps
(``impact.sweep``), in the main process or in a worker."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from bcpmat.errors import InputError

from .checkpoint import resume
from .metrics import impact_summary
from .models import particle_impact
from .outcome import OutcomeMonitor
from .outputs import write_outputs

__all__ = ["run_impact_case", "DEFAULT_MAX_TIME_NS"]

#: cap of an impact run to its answer: the paper's bonded particle settles in 250-300 ns
DEFAULT_MAX_TIME_NS = 400.0


def _snapshot_times(diameter_m, velocity, t_cap, n):
    tau = diameter_m / velocity
    snaps = {float(f) for f in np.linspace(0.05, 0.7, max(n, 1)) * tau} | {100e-9 + 0.01 * tau}
    return sorted(t for t in snaps if t <= t_cap)


def run_impact_case(velocity, out=None, *, time_ns=None, max_time_ns=DEFAULT_MAX_TIME_NS,
                    snapshots=6, vtk=True, png=True, progress=False, serial=False, resume_run=False,
                    checkpoint_every_s=60.0, monitor=None, say=None, sim=None, **model) -> dict:
    """Run one particle impact (``impact.models.particle_impact(velocity, **model)``) and return its
    summary (``impact.metrics.impact_summary`` + ``model``).

    ``time_ns`` given: run exactly that long.  Otherwise run until :class:`OutcomeMonitor` says the
    outcome is settled (rebound or bonded), at most ``max_time_ns``.  With ``out`` the outputs are
    written there (``impact.outputs.write_outputs``) and a checkpoint is kept
    (``out/checkpoint.npz``; ``resume_run=True`` continues from it).  ``say``: a callable for
    progress messages (e.g. ``print``).  ``sim``: a model already built (e.g. the impact of a launched
    particle, :func:`impact.launch.impact_after_launch`) instead of ``particle_impact(velocity, **model)``.
    """
    v = float(velocity)
    if not (np.isfinite(v) and v > 0):
        raise InputError(f"impact velocity must be a positive number of m/s, got {velocity!r}")
    for name, val in (("time_ns", time_ns), ("max_time_ns", max_time_ns)):
        if val is not None and not (np.isfinite(val) and val > 0):
            raise InputError(f"{name} must be a positive number of ns, got {val!r}")
    ckpt = None
    if out is not None:
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        ckpt = out / "checkpoint.npz"
    monitor = OutcomeMonitor() if monitor is None and time_ns is None else monitor
    if resume_run:
        if ckpt is None or not ckpt.exists():
            raise FileNotFoundError(f"resume: no checkpoint at {ckpt}")
        sim = resume(ckpt)
        if say is not None:
            say(f"resumed at t = {sim.t * 1e9:.2f} ns (step {sim.step_count})")
        if monitor is not None:
            monitor.replay(sim.history_arrays(), sim.E0)
    elif sim is None:
        sim = particle_impact(v, **model)
    sim.parallel = False if serial else "auto"
    t_end = (time_ns if time_ns is not None else max_time_ns) * 1e-9
    diameter = float(sim.config.get("diameter", 16.4e-6))
    done = monitor is not None and monitor.outcome is not None
    if not done and sim.t < t_end * (1 - 1e-12):
        sim.run(t_end, progress=progress, snapshot_times=_snapshot_times(diameter, v, t_end, snapshots),
                checkpoint_path=ckpt, checkpoint_every_s=checkpoint_every_s, stop_when=monitor)
    elif monitor is not None:
        sim.outcome_monitor = monitor
    summary = impact_summary(sim)
    summary["model"] = sim.config
    if monitor is not None and monitor.outcome is None:
        summary["events"]["outcome_not_settled_at_cap_s"] = sim.t
    if out is not None:
        files = write_outputs(sim, out, summary, vtk=vtk, png=png)
        summary["files"] = {k: str(v) for k, v in files.items()}
    summary["_sim"] = sim
    return summary
