"""Checkpoints: the complete integration state of a :class:`~impact.solver.Simulation` in one
``.npz`` file (written atomically), so an interrupted run resumes exactly where it stopped.

The model itself is not pickled: its JSON ``config`` is stored and :func:`resume` rebuilds it
with :func:`impact.models.particle_impact` (or any builder you pass), then restores the state.
"""
from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from bcpmat.errors import BcpError

__all__ = ["save_checkpoint", "load_checkpoint", "restore_checkpoint", "resume",
           "CheckpointError"]

_ARRAYS = ("x", "x_prev", "v_half", "v_full", "theta", "sigma", "eps_p", "plastic_work",
           "strain_rate", "trD", "dt_elem", "f", "f_old", "work", "ke_body")
_SCALARS = ("t", "dt", "dt0", "step_count", "friction_work", "E0")
_CONTACT = ("ut", "gap", "fn", "ft", "seg", "tpar", "extra_state", "friction_acc")
_SNAP = ("x", "v", "eps_p", "temperature_K", "mises_Pa", "pressure_Pa", "strain_rate_1_per_s",
         "sigma_Pa")


class CheckpointError(BcpError, ValueError):
    """The checkpoint does not match the model or is unreadable."""


def save_checkpoint(sim, path) -> Path:
    """Write the state of ``sim`` to ``path`` (.npz), atomically (temporary file + rename)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    data = {f"a_{k}": getattr(sim, k) for k in _ARRAYS}
    data["scalars"] = np.array([float(getattr(sim, k)) for k in _SCALARS])
    for i, blk in enumerate(sim.blocks):
        data[f"b{i}_state"] = blk.state
        data[f"b{i}_F_prev"] = blk.F_prev
        data[f"b{i}_F_new"] = blk.F_new
    for i, pair in enumerate(sim.contacts):
        for k in _CONTACT:
            data[f"c{i}_{k}"] = getattr(pair, k)
    for k, v in sim.history.items():
        data[f"h_{k}"] = np.asarray(v)
    for j, s in enumerate(sim.snapshots):
        data[f"s{j}_time_s"] = np.array([s["time_s"]])
        for k in _SNAP:
            data[f"s{j}_{k}"] = s[k]
    meta = {"config": sim.config, "events": sim.events, "energy_warned": sim._energy_warned,
            "hourglass_warned": sim._hourglass_warned,
            "n_nodes": sim.n_nodes, "n_elem": sim.n_elem, "n_snapshots": len(sim.snapshots),
            "bodies": [b.name for b in sim.bodies]}
    data["meta"] = np.array(json.dumps(meta, default=str))
    tmp = path.with_name(path.name + ".tmp.npz")
    np.savez(tmp, **data)
    os.replace(tmp, path)
    return path


def load_checkpoint(path) -> dict:
    """Read a checkpoint into a dict of arrays plus ``meta`` (dict)."""
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"no checkpoint at {path}")
    try:
        with np.load(path, allow_pickle=False) as z:
            data = {k: z[k] for k in z.files}
    except Exception as exc:  # noqa: BLE001
        raise CheckpointError(f"cannot read checkpoint {path}: {exc}") from exc
    data["meta"] = json.loads(str(data["meta"]))
    return data


def restore_checkpoint(sim, data) -> None:
    """Put the state in ``data`` (from :func:`load_checkpoint`) into a freshly built ``sim``."""
    meta = data["meta"]
    if meta["n_nodes"] != sim.n_nodes or meta["n_elem"] != sim.n_elem:
        raise CheckpointError(
            f"checkpoint has {meta['n_nodes']} nodes / {meta['n_elem']} elements, the model has "
            f"{sim.n_nodes} / {sim.n_elem}: it belongs to another model")
    for k in _ARRAYS:
        getattr(sim, k)[...] = data[f"a_{k}"]
    for k, v in zip(_SCALARS, data["scalars"]):
        setattr(sim, k, int(v) if k == "step_count" else float(v))
    for i, blk in enumerate(sim.blocks):
        blk.state = data[f"b{i}_state"].copy()
        blk.F_prev = data[f"b{i}_F_prev"].copy()
        blk.F_new = data[f"b{i}_F_new"].copy()
    for i, pair in enumerate(sim.contacts):
        for k in _CONTACT:
            setattr(pair, k, data[f"c{i}_{k}"].copy())
    sim.history = {k[2:]: list(map(float, v)) for k, v in data.items() if k.startswith("h_")}
    sim.snapshots = []
    for j in range(meta.get("n_snapshots", 0)):
        s = {"time_s": float(data[f"s{j}_time_s"][0])}
        for k in _SNAP:
            s[k] = data[f"s{j}_{k}"]
        sim.snapshots.append(s)
    sim.events = dict(meta.get("events", {}))
    sim._energy_warned = bool(meta.get("energy_warned", False))
    sim._hourglass_warned = bool(meta.get("hourglass_warned", False))


def resume(path, builder=None):
    """Rebuild the model stored in a checkpoint and restore its state.

    ``builder(config) -> Simulation`` defaults to :func:`impact.models.from_config`."""
    data = load_checkpoint(path)
    if builder is None:
        from .models import from_config  # noqa: PLC0415
        builder = from_config
    sim = builder(data["meta"]["config"])
    restore_checkpoint(sim, data)
    return sim
