"""Run outputs: time histories (CSV), summary (JSON), field pictures (PNG, like paper Figs. 16,
17 and 19) and VTK XML unstructured grids (VTU + a PVD time series) for ParaView.

Units in files: SI unless the column/array name says otherwise.
"""
from __future__ import annotations

import base64
import json
import warnings
from pathlib import Path

import numpy as np

from bcpmat.jsonable import to_jsonable
from bcpmat.errors import InputError

__all__ = [
    "write_history_csv",
    "write_summary_json",
    "write_vtu",
    "write_pvd",
    "plot_field_panels",
    "plot_runs",
    "plot_panels",
    "run_panel",
    "save_panel",
    "load_panel",
    "plot_histories",
    "plot_strain_rate",
    "write_outputs",
    "FIELD_LABELS",
]

FIELD_LABELS = {
    "eps_p": "equivalent plastic strain (-)",
    "temperature_K": "temperature (K)",
    "mises_Pa": "von Mises stress (Pa)",
    "pressure_Pa": "pressure (Pa)",
    "strain_rate_1_per_s": "equivalent strain rate (1/s)",
}


def write_history_csv(sim, path) -> Path:
    """All recorded histories (one row per history step) as CSV."""
    import pandas as pd  # noqa: PLC0415
    path = Path(path)
    pd.DataFrame(sim.history_arrays()).to_csv(path, index=False, float_format="%.9g")
    return path


def write_summary_json(summary: dict, path) -> Path:
    path = Path(path)
    path.write_text(json.dumps(to_jsonable(summary), indent=2, sort_keys=False))
    return path


def _b64(arr: np.ndarray) -> str:
    """VTK XML 'binary' inline encoding: base64 of (UInt32 byte count + raw little-endian data)."""
    raw = np.ascontiguousarray(arr).tobytes()
    header = np.array([len(raw)], dtype="<u4").tobytes()
    return base64.b64encode(header + raw).decode("ascii")


def write_vtu(sim, snapshot: dict, path, bodies=None) -> Path:
    """One snapshot as a VTK XML UnstructuredGrid (quads in the (r, z) plane, z-coordinate 0).

    Cell data: body id, eps_p, temperature_K, mises_Pa, pressure_Pa, strain_rate_1_per_s and
    the stress components; point data: displacement and velocity (m, m/s)."""
    path = Path(path)
    x = snapshot["x"]
    conn = sim.conn
    cells = np.arange(sim.n_elem)
    if bodies is not None:
        keep = np.isin(sim.elem_body, [sim.body_index(b) for b in bodies])
        cells = cells[keep]
    used = np.unique(conn[cells])
    remap = -np.ones(sim.n_nodes, np.int64)
    remap[used] = np.arange(used.size)
    pts = np.zeros((used.size, 3))
    pts[:, :2] = x[used]
    c = remap[conn[cells]].astype("<i8")
    offsets = (4 * np.arange(1, cells.size + 1)).astype("<i8")
    types = np.full(cells.size, 9, dtype="u1")  # VTK_QUAD
    cd = {"body": sim.elem_body[cells].astype("<i4")}
    for key in ("eps_p", "temperature_K", "mises_Pa", "pressure_Pa", "strain_rate_1_per_s"):
        cd[key] = np.asarray(snapshot[key])[cells].astype("<f8")
    sig = snapshot["sigma_Pa"][cells]
    for j, name in enumerate(("sigma_rr_Pa", "sigma_zz_Pa", "sigma_rz_Pa", "sigma_tt_Pa")):
        cd[name] = sig[:, j].astype("<f8")
    disp = np.zeros((used.size, 3))
    disp[:, :2] = x[used] - sim.X[used]
    vel = np.zeros((used.size, 3))
    vel[:, :2] = snapshot["v"][used]

    def arr(name, a, ncomp=1):
        t = {"<f8": "Float64", "<i4": "Int32", "<i8": "Int64", "|u1": "UInt8"}[a.dtype.str]
        return (f'<DataArray type="{t}" Name="{name}" NumberOfComponents="{ncomp}" '
                f'format="binary">{_b64(a)}</DataArray>')

    lines = ['<?xml version="1.0"?>',
             '<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian" '
             'header_type="UInt32">',
             '<UnstructuredGrid>',
             f'<FieldData>{arr("TimeValue", np.array([snapshot["time_s"]], "<f8"))}</FieldData>',
             f'<Piece NumberOfPoints="{used.size}" NumberOfCells="{cells.size}">',
             '<Points>', arr("Points", pts.astype("<f8"), 3), '</Points>',
             '<Cells>', arr("connectivity", c.ravel()), arr("offsets", offsets),
             arr("types", types), '</Cells>',
             '<CellData Scalars="eps_p">']
    lines += [arr(k, v) for k, v in cd.items()]
    lines += ['</CellData>', '<PointData Vectors="velocity">',
              arr("displacement", disp.astype("<f8"), 3), arr("velocity", vel.astype("<f8"), 3),
              '</PointData>', '</Piece>', '</UnstructuredGrid>', '</VTKFile>']
    path.write_text("\n".join(lines))
    return path


def write_pvd(entries, path) -> Path:
    """ParaView collection of (time_s, vtu file name) pairs."""
    path = Path(path)
    ds = "\n".join(f'    <DataSet timestep="{t:.9g}" part="0" file="{f}"/>' for t, f in entries)
    path.write_text('<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1">\n'
                    f'  <Collection>\n{ds}\n  </Collection>\n</VTKFile>\n')
    return path


def _polys(sim, x, cells, mirror=False):
    p = x[sim.conn[cells]].copy()
    if mirror:
        p[..., 0] *= -1.0
    return p


def plot_field_panels(sim, snapshots, field, path, body="particle", with_substrate=True,
                      labels=None, vmin=None, vmax=None, grey_above=None, cmap="jet",
                      zoom=1.6) -> Path:
    """Deformed particle coloured by an element field, one panel per snapshot, mirrored about the
    axis as in paper Figs. 16 (plastic strain) and 17 (temperature).  ``grey_above`` paints
    values above a threshold grey (Fig. 19: T > T_g = 378 K).  Lengths in µm."""
    labels = labels or [f"t = {s['time_s'] * 1e9:.0f} ns" for s in snapshots]
    return plot_runs([(sim, s, lab) for s, lab in zip(snapshots, labels)], field, path,
                     body=body, with_substrate=with_substrate, vmin=vmin, vmax=vmax,
                     grey_above=grey_above, cmap=cmap, zoom=zoom)


def run_panel(sim, snap, label, body="particle", with_substrate=True, fields=None) -> dict:
    """What one panel of a field picture needs, as plain arrays (so a sweep's worker can save it):
    ``label``; ``particle``: the deformed particle elements (n, 4, 2) in µm; ``fields``: their
    element values; ``substrate``: the substrate elements within two particle diameters of the
    contact (µm) or an empty array; ``D_um``: the particle's initial diameter."""
    bi = sim.body_index(body)
    cells = np.flatnonzero(sim.elem_body == bi)
    x = snap["x"] * 1e6
    D = 2e6 * float(sim.bodies[bi].mesh.nodes[:, 0].max())
    fields = fields or [k for k in FIELD_LABELS if k in snap]
    out = {"label": label, "particle": _polys(sim, x, cells), "D_um": D,
           "fields": {f: np.asarray(snap[f])[cells] for f in fields}, "substrate": np.zeros((0, 4, 2))}
    if with_substrate and len(sim.bodies) > 1:
        others = np.flatnonzero(sim.elem_body != bi)
        poly = _polys(sim, x, others)
        zp = x[sim.conn[cells], 1].min()
        near = (poly[:, :, 0].min(axis=1) < 2 * D) & (poly[:, :, 1].max(axis=1) > zp - 2 * D)
        out["substrate"] = poly[near]
    return out


def plot_runs(items, field, path, body="particle", with_substrate=True, vmin=None, vmax=None,
              grey_above=None, cmap="jet", zoom=1.6) -> Path:
    """Panels of (simulation, snapshot, label) triples on one colour scale, e.g. the particle
    temperature 100 ns after impact for several impact velocities with T > T_g grey (paper
    Fig. 19): ``plot_runs([(sim_v, snap_v, f"{v} m/s"), ...], "temperature_K", "fig19.png",
    grey_above=378.0)``."""
    panels = [run_panel(sim, snap, label, body, with_substrate, [field]) for sim, snap, label in items]
    return plot_panels(panels, field, path, vmin=vmin, vmax=vmax, grey_above=grey_above, cmap=cmap,
                       zoom=zoom)


def plot_panels(panels, field, path, vmin=None, vmax=None, grey_above=None, cmap="jet",
                zoom=1.6) -> Path:
    """Draw :func:`run_panel` dicts side by side on one colour scale, each particle mirrored about
    the axis (paper Figs. 16, 17, 19); ``grey_above`` paints values above a threshold grey."""
    import matplotlib  # noqa: PLC0415
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415
    from matplotlib.collections import PolyCollection  # noqa: PLC0415

    vals = [np.asarray(p["fields"][field]) for p in panels]
    lo = min(v.min() for v in vals) if vmin is None else vmin
    hi = max(v.max() for v in vals) if vmax is None else vmax
    top = grey_above if grey_above is not None else hi
    if top <= lo:
        top = lo + 1e-12 * max(abs(lo), 1.0)
    n = len(panels)
    fig, axes = plt.subplots(1, n, figsize=(2.4 * n + 1.4, 3.0), squeeze=False,
                             layout="constrained")
    cm = plt.get_cmap(cmap)
    if grey_above is not None:
        cm = cm.with_extremes(over="0.6")
    pc = None
    for ax, p, v in zip(axes[0], panels, vals):
        poly = np.asarray(p["particle"])
        for mirror in (False, True):
            q = poly.copy()
            if mirror:
                q[..., 0] *= -1.0
            pc = PolyCollection(q, array=v, cmap=cm, edgecolors="face", linewidths=0.15)
            pc.set_clim(lo, top)
            ax.add_collection(pc)
        sub = np.asarray(p["substrate"])
        if sub.size:
            for mirror in (False, True):
                q = sub.copy()
                if mirror:
                    q[..., 0] *= -1.0
                ax.add_collection(PolyCollection(q, facecolors="0.85", edgecolors="0.7", linewidths=0.1))
        D = float(p["D_um"])
        half = zoom * D / 2 * 1.2
        z0 = min(0.0, poly[..., 1].min())  # follow a rebounding particle
        z0 = poly[..., 1].min() if z0 >= 0.0 else z0
        ax.set_xlim(-half, half)
        ax.set_ylim(z0 - 0.25 * D, z0 + 1.1 * D)
        ax.set_aspect("equal")
        ax.set_title(str(p["label"]), fontsize=9)
        ax.set_xlabel("r (µm)")
    axes[0][0].set_ylabel("z (µm)")
    fig.colorbar(pc, ax=axes[0].tolist(), label=FIELD_LABELS.get(field, field), shrink=0.85,
                 extend="max" if grey_above is not None else "neither")
    fig.savefig(path, dpi=150)
    plt.close(fig)
    return Path(path)


def save_panel(panel: dict, path) -> Path:
    """Write a :func:`run_panel` dict to ``.npz`` (plain arrays)."""
    arrays = {"particle": panel["particle"], "substrate": panel["substrate"],
              "D_um": np.array(panel["D_um"]), "label": np.array(str(panel["label"]))}
    arrays.update({f"field_{k}": v for k, v in panel["fields"].items()})
    np.savez_compressed(path, **arrays)
    return Path(path)


def load_panel(path) -> dict:
    with np.load(path, allow_pickle=False) as z:
        return {"particle": z["particle"], "substrate": z["substrate"], "D_um": float(z["D_um"]),
                "label": str(z["label"]), "fields": {k[6:]: z[k] for k in z.files if k.startswith("field_")}}


def plot_histories(sim, path, body="particle") -> Path:
    """Energies, particle velocity and contact force/diameter against time (ns)."""
    import matplotlib  # noqa: PLC0415
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415

    h = sim.history_arrays()
    t = h["time_s"] * 1e9
    fig, ax = plt.subplots(2, 2, figsize=(10, 7))
    for key, lab in (("E_kinetic_J", "kinetic"), ("E_internal_J", "internal"),
                     ("E_plastic_J", "plastic"), ("E_frictional_J", "friction"),
                     ("E_hourglass_J", "hourglass"), ("E_bulk_viscosity_J", "bulk viscosity"),
                     ("E_contact_stored_J", "contact"), ("E_total_J", "total")):
        ax[0, 0].plot(t, h[key] * 1e9, label=lab)
    ax[0, 0].set_ylabel("energy (nJ)")
    ax[0, 0].legend(fontsize=7)
    ax[0, 1].plot(t, h[f"{body}_vcm_z_m_per_s"])
    ax[0, 1].set_ylabel("centre-of-mass velocity v_z (m/s)")
    if "contact0_normal_force_N" in h:
        ax[1, 0].plot(t, h["contact0_normal_force_N"] * 1e3)
        ax[1, 0].set_ylabel("contact force (mN)")
        ax[1, 1].plot(t, 2 * h["contact0_radius_m"] * 1e6)
        ax[1, 1].set_ylabel("contact diameter D_c (µm)")
    for a in ax.ravel():
        a.set_xlabel("t (ns)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return Path(path)


def plot_strain_rate(sim, path, body="particle") -> Path:
    """Mean equivalent strain rate of the particle against its centre-of-mass velocity and
    against time (paper Fig. 9)."""
    import matplotlib  # noqa: PLC0415
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415

    h = sim.history_arrays()
    key = f"{body}_mean_strain_rate_1_per_s"
    if key not in h:
        raise InputError(f"no strain-rate history for body {body!r} (elastic bodies have none)")
    rate = h[key]
    ok = rate > 0
    fig, ax = plt.subplots(1, 2, figsize=(9, 3.6), layout="constrained")
    ax[0].semilogy(np.abs(h[f"{body}_vcm_z_m_per_s"][ok]), rate[ok], ".-", ms=2)
    ax[0].set_xlabel("|centre-of-mass velocity| (m/s)")
    ax[1].semilogy(h["time_s"][ok] * 1e9, rate[ok])
    ax[1].set_xlabel("t (ns)")
    for a in ax:
        a.set_ylabel("average strain rate (1/s)")
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return Path(path)


def write_outputs(sim, out_dir, summary: dict, body="particle", vtk=True, png=True) -> dict:
    """Write history.csv, summary.json, fields_*.png, temperature_above_Tg.png, histories.png,
    strain_rate.png and vtk/*.vtu + fields.pvd.

    Returns a dict of the written paths.  Without an importable matplotlib the pictures are not
    written: a ``UserWarning`` names them and the reason, which is also stored under
    ``"png_skipped"`` in the returned dict and in summary.json (the caller's dict is unchanged).
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    body_ok = body in [b.name for b in sim.bodies]
    skipped = None
    if png:
        try:
            import matplotlib  # noqa: F401, PLC0415
        except ImportError as exc:
            names = ((["fields_eps_p.png", "fields_temperature.png", "temperature_above_Tg.png"]
                      if body_ok else []) + ["histories.png"]
                     + (["strain_rate.png"] if f"{body}_mean_strain_rate_1_per_s" in sim.history
                        else []))
            skipped = f"matplotlib not importable: {exc}; not written: {', '.join(names)}"
            warnings.warn(f"{out}: {skipped}", UserWarning, stacklevel=2)
            png = False
    files = {"history": write_history_csv(sim, out / "history.csv"),
             "summary": write_summary_json(summary if skipped is None
                                           else {**summary, "png_skipped": skipped},
                                           out / "summary.json")}
    if skipped is not None:
        files["png_skipped"] = skipped
    snaps = list(sim.snapshots)
    if not snaps or snaps[-1]["time_s"] < sim.t:
        snaps.append(sim.snapshot())
    if vtk:
        vdir = out / "vtk"
        vdir.mkdir(exist_ok=True)
        entries = []
        for i, s in enumerate(snaps):
            f = write_vtu(sim, s, vdir / f"fields_{i:04d}.vtu")
            entries.append((s["time_s"], f"vtk/{f.name}"))
        files["pvd"] = write_pvd(entries, out / "fields.pvd")
    if png:
        if body_ok:
            pick = snaps if len(snaps) <= 7 else [snaps[int(i)] for i in
                                                  np.linspace(0, len(snaps) - 1, 7)]
            files["png_eps_p"] = plot_field_panels(sim, pick, "eps_p",
                                                   out / "fields_eps_p.png", body=body)
            files["png_temperature"] = plot_field_panels(
                sim, pick, "temperature_K", out / "fields_temperature.png", body=body)
            # Fig. 19: ~100 ns after the first contact (or the last snapshot)
            t_fig19 = (summary.get("contact_start_s") or 0.0) + 100e-9
            s19 = min(snaps, key=lambda s: abs(s["time_s"] - t_fig19))
            files["png_temperature_Tg"] = plot_field_panels(
                sim, [s19], "temperature_K", out / "temperature_above_Tg.png",
                body=body, grey_above=378.0, vmin=293.0,
                labels=[f"v_i = {summary.get('impact_velocity_m_per_s', 0):.0f} m/s, "
                        f"t = {s19['time_s'] * 1e9:.0f} ns"])
        files["png_histories"] = plot_histories(sim, out / "histories.png", body=body)
        if f"{body}_mean_strain_rate_1_per_s" in sim.history:
            files["png_strain_rate"] = plot_strain_rate(sim, out / "strain_rate.png", body=body)
    return files
