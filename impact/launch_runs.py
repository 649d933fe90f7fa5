"""The alpha-LIPIT launch to its answer, and the full sequence launch -> flight -> impact (paper
sections 3.1, 5.1, Figs. 10-15): used by ``bcp launch`` and ``bcp impact --launch``, and by the
impact-based calibration in ``fits``.

``run_launch_case``: the ball velocity for a wanted terminal velocity (root finding,
:func:`impact.launch.find_ball_velocity`) or a given ball velocity; the launch run until the
particle flies; the summary (terminal velocity, R_D, timelines, dissipation at separation) and,
with ``out``, the outputs (summary.json, launch_history.csv, history.csv, eps_p and temperature
maps during the acceleration = Figs. 12-13, the Fig. 15a/c histories).

``run_launch_impact_case``: the launch, then the impact of the launched particle (its whole state)
on the substrate (:func:`impact.launch.impact_after_launch`, :func:`impact.runs.run_impact_case`),
optionally with the impact of an undeformed sphere at the same velocity for the comparison of
Fig. 14.
"""
from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from .defaults import DEFAULT_FRICTION
from .launch import (DEFAULT_LAUNCH_MAX_TIME_NS, find_ball_velocity, impact_after_launch, launch_model,
                     launch_summary, run_launch)
from .outputs import plot_field_panels, write_history_csv, write_pvd, write_summary_json, write_vtu
from .runs import DEFAULT_MAX_TIME_NS, run_impact_case

__all__ = ["run_launch_case", "run_launch_impact_case", "DEFAULT_LAUNCH_MAX_TIME_NS", "write_launch_outputs",
           "plot_launch_histories", "plot_fig14"]


def run_launch_case(velocity=None, out=None, *, ball_velocity=None, guess=None, tol=0.005,
                    max_time_ns=DEFAULT_LAUNCH_MAX_TIME_NS, snapshot_every_ns=10.0, png=True, vtk=False,
                    say=None, **model) -> dict:
    """One launch: ``velocity`` = the wanted terminal particle velocity [m/s] (the ball velocity
    is found by root finding within ``tol``), or ``ball_velocity`` [m/s] given directly.  ``model``:
    keywords of :func:`impact.launch.launch_model`.  Returns the launch summary
    (:func:`impact.launch.launch_summary`, plus ``ball_search``) with the simulation under ``_sim``;
    with ``out`` the outputs are written there (:func:`write_launch_outputs`)."""
    if (velocity is None) == (ball_velocity is None):
        raise ValueError("give exactly one of velocity (terminal) and ball_velocity")
    tried = []

    def note(msg):
        tried.append(msg.strip())
        if say is not None:
            say(msg)

    if ball_velocity is None:
        vb, s, sim = find_ball_velocity(velocity, tol=tol, max_time_ns=max_time_ns, progress=note, guess=guess,
                                        snapshot_every_ns=snapshot_every_ns, **model)
    else:
        sim = launch_model(ball_velocity, **model)
        snaps = np.arange(snapshot_every_ns, max_time_ns + 1e-9, snapshot_every_ns) * 1e-9 if snapshot_every_ns else ()
        mon = run_launch(sim, max_time_ns, snapshot_times=snaps)
        s = launch_summary(sim, mon)
        vb = float(ball_velocity)
    s["ball_search"] = {"target_m_per_s": velocity, "tolerance": tol, "launches": tried}
    if out is not None:
        s["files"] = {k: str(v) for k, v in write_launch_outputs(sim, s, out, png=png, vtk=vtk).items()}
    s["_sim"] = sim
    return s


def _acceleration_snapshots(sim, summary, n=6):
    """Up to ``n`` snapshots from the first particle contact force to 10 ns after separation."""
    t0 = summary.get("t_acceleration_start_s")
    t1 = summary.get("t_separation_s")
    if t0 is None:
        return []
    t1 = (t1 if t1 is not None else sim.t) + 10e-9
    snaps = [s for s in sim.snapshots if t0 - 1e-12 <= s["time_s"] <= t1]
    if len(snaps) > n:
        snaps = [snaps[int(i)] for i in np.linspace(0, len(snaps) - 1, n)]
    return snaps


def write_launch_outputs(sim, summary, out, png=True, vtk=False) -> dict:
    """summary.json (without the history arrays), launch_history.csv (Fig. 15a/c columns against
    t_ac), history.csv (every recorded quantity), and with ``png`` fields_eps_p.png and
    fields_temperature.png (the particle in the membrane during the acceleration, Figs. 12-13)
    and launch_histories.png (Fig. 15a/c); with ``vtk`` the snapshots as VTU + fields.pvd."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    hist = summary.get("history", {})
    files = {"summary": write_summary_json({k: v for k, v in summary.items() if k not in ("history", "_sim", "files")},
                                           out / "summary.json"),
             "history": write_history_csv(sim, out / "history.csv")}
    t0 = summary.get("t_acceleration_start_s") or 0.0
    cols = [("time_s", hist.get("time_s", [])), ("t_ac_ns", [(t - t0) * 1e9 for t in hist.get("time_s", [])]),
            ("velocity_m_per_s", hist.get("velocity_m_per_s", [])),
            ("acceleration_g", [a / 9.81 for a in hist.get("acceleration_m_per_s2", [])]),
            ("kinetic_nJ", [e * 1e9 for e in hist.get("kinetic_J", [])]),
            ("plastic_nJ", [e * 1e9 for e in hist.get("plastic_J", [])]),
            ("max_eps_p", hist.get("max_eps_p", [])), ("max_T_K", hist.get("max_T_K", [])),
            ("ball_velocity_m_per_s", hist.get("ball_velocity_m_per_s", []))]
    path = out / "launch_history.csv"
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow([c for c, _ in cols])
        for row in zip(*[v for _, v in cols]):
            w.writerow([f"{x:.9g}" for x in row])
    files["launch_history"] = path
    snaps = _acceleration_snapshots(sim, summary)
    if vtk and sim.snapshots:
        vdir = out / "vtk"
        vdir.mkdir(exist_ok=True)
        entries = [(s["time_s"], f"vtk/{write_vtu(sim, s, vdir / f'fields_{i:04d}.vtu').name}")
                   for i, s in enumerate(sim.snapshots)]
        files["pvd"] = write_pvd(entries, out / "fields.pvd")
    if png:
        try:
            import matplotlib  # noqa: F401, PLC0415
        except ImportError as exc:  # pragma: no cover - matplotlib is a base dependency
            import warnings  # noqa: PLC0415
            warnings.warn(f"{out}: matplotlib not importable ({exc}): no pictures written", UserWarning, stacklevel=2)
            return files
        if snaps:
            labels = [f"t_ac = {(s['time_s'] - t0) * 1e9:.0f} ns" for s in snaps]
            files["png_eps_p"] = plot_field_panels(sim, snaps, "eps_p", out / "fields_eps_p.png", labels=labels)
            files["png_temperature"] = plot_field_panels(sim, snaps, "temperature_K", out / "fields_temperature.png",
                                                         labels=labels)
        files["png_histories"] = plot_launch_histories(summary, out / "launch_histories.png")
    return files


def plot_launch_histories(summary, path) -> Path:
    """Paper Fig. 15a (particle velocity and acceleration) and 15c (its kinetic energy and plastic
    dissipation) against the acceleration timeline t_ac (ns)."""
    import matplotlib  # noqa: PLC0415
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415

    h = summary["history"]
    t0 = summary.get("t_acceleration_start_s") or 0.0
    t = (np.asarray(h["time_s"]) - t0) * 1e9
    fig, (a, c) = plt.subplots(1, 2, figsize=(9.5, 3.4), layout="constrained")
    a.plot(t, h["velocity_m_per_s"], "C0")
    a.set_xlabel("t_ac (ns)")
    a.set_ylabel("particle velocity (m/s)", color="C0")
    a2 = a.twinx()
    a2.plot(t, np.asarray(h["acceleration_m_per_s2"]) / 9.81 / 1e9, "C3")
    a2.set_ylabel("acceleration (1e9 g)", color="C3")
    a.set_title(f"V_b = {summary['ball_velocity_m_per_s']:.1f} m/s -> v_i = "
                f"{summary['terminal_velocity_m_per_s']:.1f} m/s", fontsize=9)
    c.plot(t, np.asarray(h["kinetic_J"]) * 1e9, label="kinetic energy")
    c.plot(t, np.asarray(h["plastic_J"]) * 1e9, label="plastic dissipation")
    c.set_xlabel("t_ac (ns)")
    c.set_ylabel("energy (nJ)")
    c.legend(fontsize=8)
    for ax in (a, c):
        ax.set_xlim(min(-20.0, t[0]), t[-1])
    fig.savefig(path, dpi=150)
    plt.close(fig)
    return Path(path)


def run_launch_impact_case(velocity, out=None, *, ball_velocity=None, adhesion=None, substrate=None,
                           friction=DEFAULT_FRICTION, substrate_size=(500e-6, 500e-6), time_ns=None,
                           max_time_ns=DEFAULT_MAX_TIME_NS, launch_max_time_ns=DEFAULT_LAUNCH_MAX_TIME_NS, tol=0.005,
                           guess=None, compare_sphere=False, snapshots=6, png=True, vtk=True, progress=False,
                           say=None, **model) -> dict:
    """The paper's sequence: launch to the terminal velocity ``velocity`` (or with ``ball_velocity``),
    flight (rigid translation to the substrate, docs/impact.md), impact of the launched particle
    with its whole state (adhesion, substrate, friction as ``bcp impact``).  ``model``: keywords of
    :func:`impact.launch.launch_model` (diameter, divisions, material, membrane, ...).

    Returns ``{"launch": launch summary, "impact": impact summary}`` (+ ``"sphere"``: the impact of
    an undeformed sphere at the launched velocity, with ``compare_sphere``).  With ``out``: the
    launch outputs in ``out/launch``, the impact's in ``out/impact`` (``out/sphere``), summary.json
    with both, and with ``compare_sphere`` the Fig. 14 comparison ``out/fig14_eps_p.png`` and
    ``out/fig14_temperature.png``."""
    out = Path(out) if out is not None else None
    ls = run_launch_case(None if ball_velocity is not None else velocity, out / "launch" if out else None,
                         ball_velocity=ball_velocity, guess=guess, tol=tol, max_time_ns=launch_max_time_ns, png=png,
                         vtk=False, say=say, **model)
    lsim = ls.pop("_sim")
    sim = impact_after_launch(lsim, substrate=substrate, adhesion=adhesion, friction=friction,
                              substrate_size=substrate_size)
    v_imp = sim.config["velocity"]
    imp = run_impact_case(v_imp, out / "impact" if out else None, time_ns=time_ns, max_time_ns=max_time_ns,
                          snapshots=snapshots, vtk=vtk, png=png, progress=progress, say=say, sim=sim)
    res = {"launch": ls, "impact": imp}
    if compare_sphere:
        keep = {k: model[k] for k in ("diameter", "divisions", "material", "temperature", "hourglass", "kappa",
                                      "dt_safety") if k in model}
        sph = run_impact_case(v_imp, out / "sphere" if out else None, time_ns=time_ns, max_time_ns=max_time_ns,
                              snapshots=snapshots, vtk=vtk, png=png, progress=progress, say=say,
                              adhesion=adhesion, substrate=substrate, friction=friction,
                              substrate_size=substrate_size, **keep)
        res["sphere"] = sph
        if out is not None and png:
            res["fig14"] = {k: str(v) for k, v in plot_fig14(imp["_sim"], sph["_sim"], out).items()}
    if out is not None:
        write_summary_json({k: ({kk: vv for kk, vv in v.items() if kk not in ("_sim", "history")}
                                if isinstance(v, dict) else v) for k, v in res.items()}, out / "summary.json")
    return res


def plot_fig14(launched, sphere, out) -> dict:
    """Paper Fig. 14: the launched (pre-deformed) particle against an undeformed sphere hitting at
    the same velocity, eps_p and temperature at the same times after first contact (three
    snapshots of the launched run's impact and the nearest of the sphere's)."""
    out = Path(out)

    def contact_time(sim):
        fz = np.asarray(sim.history["contact0_normal_force_N"])
        i = np.flatnonzero(fz > 0)
        return sim.history["time_s"][int(i[0])] if i.size else 0.0

    tl, ts = contact_time(launched), contact_time(sphere)
    picks = launched.snapshots[:: max(1, len(launched.snapshots) // 3)][:3] or [launched.snapshot()]
    items = []
    for s in picks:
        dt = s["time_s"] - tl
        other = min(sphere.snapshots or [sphere.snapshot()], key=lambda q: abs(q["time_s"] - ts - dt))
        items += [(launched, s, f"launched, t_i = {dt * 1e9:.0f} ns"),
                  (sphere, other, f"sphere, t_i = {(other['time_s'] - ts) * 1e9:.0f} ns")]
    from .outputs import plot_runs  # noqa: PLC0415
    return {"eps_p": plot_runs(items, "eps_p", out / "fig14_eps_p.png"),
            "temperature": plot_runs(items, "temperature_K", out / "fig14_temperature.png")}
