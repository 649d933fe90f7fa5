"""Axisymmetric quadrilateral meshes: a spherical particle and a graded substrate block.

Coordinates are (r, z) in metres, r >= 0 the radial coordinate, z the axis of symmetry (impact
direction -z).  Elements are 4-node quadrilaterals with counter-clockwise connectivity in the
(r, z) plane.  Paper section 4: particle elements of size D_p/60, substrate (Table 1: 500 x 500
µm) "partitioned into volumes with progressively denser mesh sizes near the contact regions".
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from bcpmat.errors import InputError

__all__ = [
    "Mesh",
    "sphere_mesh",
    "block_mesh",
    "graded_coordinates",
    "substrate_mesh",
    "membrane_mesh",
    "cylinder_mesh",
    "element_areas",
    "mesh_quality",
]


@dataclass
class Mesh:
    """One body's mesh.

    Attributes
    ----------
    nodes : (n_nodes, 2) float
        Reference coordinates (r, z) in m.
    elements : (n_elem, 4) int
        Node indices, counter-clockwise in (r, z).
    surface : (n_surf,) int
        Ordered boundary nodes used for contact (particle: from the bottom pole along the outer
        surface; substrate: top face ordered by increasing r).
    fixed_r, fixed_z : (n_nodes,) bool
        Nodal boundary conditions (axis nodes have ``fixed_r``).
    size : float
        Nominal element size at the contact in m.
    """

    nodes: np.ndarray
    elements: np.ndarray
    surface: np.ndarray
    fixed_r: np.ndarray
    fixed_z: np.ndarray
    size: float
    info: dict = field(default_factory=dict)

    @property
    def n_nodes(self) -> int:
        return self.nodes.shape[0]

    @property
    def n_elements(self) -> int:
        return self.elements.shape[0]

    def translated(self, dr: float = 0.0, dz: float = 0.0) -> "Mesh":
        """A copy moved by (dr, dz) m."""
        nodes = self.nodes + np.array([dr, dz])
        return Mesh(nodes, self.elements.copy(), self.surface.copy(), self.fixed_r.copy(),
                    self.fixed_z.copy(), self.size, dict(self.info))


def _check_positive(name: str, value: float) -> float:
    value = float(value)
    if not np.isfinite(value) or value <= 0.0:
        raise InputError(f"{name} must be a positive finite number, got {value!r}")
    return value


def element_areas(nodes: np.ndarray, elements: np.ndarray) -> np.ndarray:
    """Signed (r, z)-plane areas (m^2) of quadrilaterals (positive when counter-clockwise)."""
    x = nodes[elements]  # (ne, 4, 2)
    d13 = x[:, 2] - x[:, 0]
    d24 = x[:, 3] - x[:, 1]
    return 0.5 * (d13[:, 0] * d24[:, 1] - d24[:, 0] * d13[:, 1])


def mesh_quality(mesh: Mesh) -> dict:
    """Edge lengths and interior angles: dict with min/max edge (m) and max angle (deg)."""
    x = mesh.nodes[mesh.elements]
    edges = np.roll(x, -1, axis=1) - x
    lengths = np.linalg.norm(edges, axis=2)
    a = -np.roll(edges, 1, axis=1)
    b = edges
    cosang = np.sum(a * b, axis=2) / (np.linalg.norm(a, axis=2) * np.linalg.norm(b, axis=2))
    ang = np.degrees(np.arccos(np.clip(cosang, -1.0, 1.0)))
    # convexity: every corner cross product positive
    cross = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    return {
        "min_edge": float(lengths.min()),
        "max_edge": float(lengths.max()),
        "max_angle_deg": float(ang.max()),
        "min_angle_deg": float(ang.min()),
        "convex": bool(np.all(cross < 0.0)),  # a = -previous edge
        "min_area": float(element_areas(mesh.nodes, mesh.elements).min()),
    }


def _structured(ni: int, nj: int, coords: np.ndarray, offset: int = 0) -> np.ndarray:
    """Connectivity of an (ni x nj)-cell structured patch whose (ni+1)*(nj+1) nodes are numbered
    i-fastest; counter-clockwise when i runs along +r-ish and j along +z-ish."""
    ii, jj = np.meshgrid(np.arange(ni), np.arange(nj), indexing="xy")
    n0 = (jj * (ni + 1) + ii).ravel() + offset
    return np.stack([n0, n0 + 1, n0 + ni + 2, n0 + ni + 1], axis=1)


def _merge_nodes(nodes: np.ndarray, elements: np.ndarray, tol: float):
    """Merge coincident nodes (within tol); returns new nodes, elements and the old->new map."""
    key = np.round(nodes / tol).astype(np.int64)
    _, first, inverse = np.unique(key, axis=0, return_index=True, return_inverse=True)
    inverse = inverse.ravel()
    order = np.argsort(first)  # keep first-seen ordering
    rank = np.empty_like(order)
    rank[order] = np.arange(order.size)
    new_nodes = nodes[first[order]]
    old_to_new = rank[inverse]
    return new_nodes, old_to_new[elements], old_to_new


def sphere_mesh(diameter: float, divisions: int = 60, center_z: float | None = None,
                inner_fraction: float = 0.56, bulge: float = 0.3) -> Mesh:
    """Half-disk (axisymmetric sphere) of diameter D_p meshed with near-uniform quadrilaterals.

    An "O-grid / butterfly" topology: a central block (bounded by the axis and a curve between a
    square and a circle) surrounded by a ring of layers out to the sphere surface.  No element
    is degenerate at the axis.  The surface element size is ``D_p / divisions`` (paper: D_p/60).

    Parameters
    ----------
    diameter : float
        D_p in m (> 0).
    divisions : int
        Number of elements across the diameter (element size h = D_p/divisions), >= 8.
    center_z : float, optional
        z of the centre (m); default R, i.e. the bottom pole at z = 0.
    inner_fraction, bulge : float
        Shape of the central block: half-width a = inner_fraction*R of the square, blended
        towards a circle of the same corner radius by ``bulge`` (0 = square).

    Returns
    -------
    Mesh
        ``surface`` lists the outer nodes from the bottom pole (r = 0, z = zc - R) to the top pole.
    """
    diameter = _check_positive("particle diameter", diameter)
    if int(divisions) != divisions or divisions < 8:
        raise InputError(f"mesh divisions must be an integer >= 8, got {divisions!r}")
    divisions = int(divisions)
    R = 0.5 * diameter
    zc = R if center_z is None else float(center_z)
    h = diameter / divisions
    na = max(2, int(round(np.pi * divisions / 8.0)))  # quarter-arc (45 deg) segments
    nk = 4 * na
    a = inner_fraction * R
    # inner boundary S_k, k = 0..nk along the square (0,-a)->(a,-a)->(a,a)->(0,a), blended
    s = np.arange(nk + 1) / na  # 0..4
    sq = np.empty((nk + 1, 2))
    m0 = s <= 1
    sq[m0] = np.stack([a * s[m0], np.full(m0.sum(), -a)], 1)
    m12 = (s > 1) & (s <= 3)
    sq[m12] = np.stack([np.full(m12.sum(), a), -a + a * (s[m12] - 1.0)], 1)
    m3 = s > 3
    sq[m3] = np.stack([a * (4.0 - s[m3]), np.full(m3.sum(), a)], 1)
    phi = -0.5 * np.pi + np.pi * np.arange(nk + 1) / nk
    unit = np.stack([np.cos(phi), np.sin(phi)], 1)
    unit[0] = [0.0, -1.0]
    unit[-1] = [0.0, 1.0]
    inner = (1.0 - bulge) * sq + bulge * (np.sqrt(2.0) * a * 0.92) * unit
    inner[[0, -1], 0] = 0.0
    circle = R * unit
    circle[[0, -1], 0] = 0.0
    # radial layers: sizes ~h at the middle of the ring
    r_mid = np.linalg.norm(inner[2 * na])
    nr = max(1, int(round((R - r_mid) / h)))
    # --- inner block by Coons patch: i in [0, na] (r), j in [0, 2na] (z)
    u = np.arange(na + 1) / na
    v = np.arange(2 * na + 1) / (2 * na)
    B = inner[0:na + 1]                 # bottom edge, i = 0..na
    T = inner[nk - np.arange(na + 1)]   # top edge, i = 0..na
    Rt = inner[na:3 * na + 1]           # right edge, j = 0..2na
    L = np.stack([np.zeros(2 * na + 1), inner[0, 1] + (inner[-1, 1] - inner[0, 1]) * v], 1)
    U, V = np.meshgrid(u, v, indexing="xy")  # (2na+1, na+1)
    P = ((1 - V)[..., None] * B[None, :, :] + V[..., None] * T[None, :, :]
         + (1 - U)[..., None] * L[:, None, :] + U[..., None] * Rt[:, None, :]
         - ((1 - U) * (1 - V))[..., None] * B[0] - (U * (1 - V))[..., None] * B[-1]
         - ((1 - U) * V)[..., None] * T[0] - (U * V)[..., None] * T[-1])
    inner_nodes = P.reshape(-1, 2)
    inner_elems = _structured(na, 2 * na, inner_nodes)
    # --- ring: k = 0..nk (tangential), j = 0..nr (radial)
    w = np.arange(nr + 1) / nr
    ring = (1 - w)[:, None, None] * inner[None, :, :] + w[:, None, None] * circle[None, :, :]
    ring_nodes = ring.reshape(-1, 2)
    off = inner_nodes.shape[0]
    # i = k runs counter-clockwise around the centre, j = layer runs outward: (k, j) -> (k+1, j)
    # -> (k+1, j+1) -> (k, j+1) is clockwise in (r,z); reverse to counter-clockwise.
    ring_elems = _structured(nk, nr, ring_nodes, offset=off)[:, ::-1]
    nodes = np.vstack([inner_nodes, ring_nodes])
    elements = np.vstack([inner_elems, ring_elems])
    nodes, elements, old_to_new = _merge_nodes(nodes, elements, tol=1e-9 * R)
    nodes[np.abs(nodes[:, 0]) < 1e-12 * R, 0] = 0.0
    surface = old_to_new[off + nr * (nk + 1) + np.arange(nk + 1)]
    nodes = nodes + np.array([0.0, zc])
    areas = element_areas(nodes, elements)
    if np.any(areas <= 0):
        raise RuntimeError("sphere mesh generation produced an inverted element")
    fixed_r = nodes[:, 0] == 0.0
    return Mesh(nodes, elements.astype(np.int64), surface.astype(np.int64), fixed_r,
                np.zeros(nodes.shape[0], bool), h,
                {"kind": "sphere", "diameter": diameter, "divisions": divisions, "na": na,
                 "nr": nr})


def graded_coordinates(fine_length: float, total_length: float, h: float,
                       growth: float = 1.1, max_size: float | None = None) -> np.ndarray:
    """1-D seed: uniform size ``h`` over ``fine_length``, then geometric growth up to
    ``total_length`` (the last cell is stretched to end exactly there), capped at ``max_size``
    (cells of ``max_size`` after the growth reaches it; every graded cell is then scaled by one
    factor so that they end exactly at ``total_length``).  Returns increasing coordinates starting
    at 0 (m)."""
    h = _check_positive("element size", h)
    total_length = _check_positive("block length", total_length)
    if growth < 1.0:
        raise InputError(f"growth ratio must be >= 1, got {growth}")
    fine = min(fine_length, total_length)
    n_f = max(1, int(round(fine / h)))
    coords = np.arange(n_f + 1) * (fine / n_f)
    rest = total_length - coords[-1]
    if rest <= 1e-12 * total_length:
        coords[-1] = total_length
        return coords
    hf = fine / n_f
    if growth == 1.0:
        n = max(1, int(round(rest / hf)))
        return np.concatenate([coords, coords[-1] + np.arange(1, n + 1) * rest / n])
    # n cells of sizes hf*g^k, k = 1..n, with g <= growth chosen so that they end exactly
    n = max(1, int(np.ceil(np.log(1.0 + rest * (growth - 1.0) / (hf * growth)) / np.log(growth))))

    def length(g):
        return hf * sum(g ** k for k in range(1, n + 1))

    lo, hi = 1.0, growth
    if max_size is not None and hf * growth ** n > max_size:
        # the cap binds: geometric growth up to max_size, then cells of max_size; all scaled by
        # one factor (<= 1, ratios kept) so that they end exactly at total_length
        sizes = [min(hf * growth, max_size)]
        while sum(sizes) < rest:
            sizes.append(min(sizes[-1] * growth, max_size))
        sizes = np.asarray(sizes)
        if len(sizes) > 1 and sum(sizes) - rest > 0.5 * sizes[-1]:
            sizes = sizes[:-1]
        sizes *= rest / sizes.sum()
    elif length(lo) > rest:  # fewer cells needed than even uniform: shrink uniformly
        sizes = np.full(n, rest / n)
    else:
        for _ in range(100):
            mid = 0.5 * (lo + hi)
            if length(mid) > rest:
                hi = mid
            else:
                lo = mid
        sizes = hf * lo ** np.arange(1, n + 1)
        sizes *= rest / sizes.sum()
    c = np.concatenate([coords, coords[-1] + np.cumsum(sizes)])
    c[-1] = total_length
    return c


def block_mesh(r_coords: np.ndarray, z_coords: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Tensor-product quadrilateral mesh on the given (increasing) r and z seeds."""
    R, Z = np.meshgrid(r_coords, z_coords, indexing="xy")
    nodes = np.stack([R.ravel(), Z.ravel()], 1)
    elements = _structured(len(r_coords) - 1, len(z_coords) - 1, nodes)
    return nodes, elements.astype(np.int64)


def substrate_mesh(h: float, width: float = 500e-6, height: float = 500e-6,
                   fine_width: float = 25e-6, fine_depth: float = 8e-6,
                   growth: float = 1.1, fix_bottom: bool = True) -> Mesh:
    """Substrate block r in [0, width], z in [-height, 0] (Table 1: 500 x 500 µm), graded mesh:
    uniform size ``h`` (matched to the particle) over ``fine_width`` x ``fine_depth`` under the
    impact, geometric growth ``growth`` outside.

    Boundary conditions: axis nodes fixed in r; bottom face fixed in r and z when
    ``fix_bottom``.  ``surface`` is the top face ordered by r (the contact master surface).
    """
    h = _check_positive("substrate element size", h)
    width = _check_positive("substrate width", width)
    height = _check_positive("substrate height", height)
    rc = graded_coordinates(fine_width, width, h, growth)
    zc = graded_coordinates(fine_depth, height, h, growth)
    z = -zc[::-1]
    nodes, elements = block_mesh(rc, z)
    nr = len(rc)
    top = (len(z) - 1) * nr + np.arange(nr)
    fixed_r = nodes[:, 0] == 0.0
    fixed_z = np.zeros(nodes.shape[0], bool)
    if fix_bottom:
        bottom = np.arange(nr)
        fixed_r[bottom] = True
        fixed_z[bottom] = True
    return Mesh(nodes, elements, top.astype(np.int64), fixed_r, fixed_z, h,
                {"kind": "substrate", "width": width, "height": height, "n_r": nr - 1,
                 "n_z": len(z) - 1})


def membrane_mesh(h: float, radius: float = 500e-6, thickness: float = 80e-6, fine_width: float = 25e-6,
                  fine_depth: float = 2e-6, growth: float = 1.15, max_size: float = 8e-6,
                  max_depth_size: float | None = None) -> Mesh:
    """The alpha-LIPIT launch membrane (paper Table 1: 80 µm thick, 1000 µm wide): a block r in
    [0, radius], z in [0, thickness]; its front face z = 0 faces -z (the particle rests against it
    from below and is launched along -z, towards a substrate below, as in ``particle_impact``), the
    back face z = thickness is hit by the ball from above.  Graded: size ``h`` (the particle's) over
    ``fine_width`` x ``fine_depth`` at the front face near the axis, geometric ``growth`` outside up
    to ``max_size`` along r and ``max_depth_size`` (default ``max_size``) through the thickness (the
    launch's compressive wave crosses the thickness: its front is as sharp as these cells allow).

    ``surface`` is the front face ordered by r (the master of the particle contact: a bottom face,
    ``ContactSpec(normal_sign=-1)``); ``info["surfaces"]["back"]`` the back face (the slave of the
    ball contact).  Only the axis is constrained (r)."""
    h = _check_positive("membrane element size", h)
    radius = _check_positive("membrane radius", radius)
    thickness = _check_positive("membrane thickness", thickness)
    rc = graded_coordinates(fine_width, radius, h, growth, max_size)
    zc = graded_coordinates(fine_depth, thickness, h, growth, max_depth_size or max_size)
    nodes, elements = block_mesh(rc, zc)
    nr = len(rc)
    front = np.arange(nr)
    back = (len(zc) - 1) * nr + np.arange(nr)
    fixed_r = nodes[:, 0] == 0.0
    return Mesh(nodes, elements, front.astype(np.int64), fixed_r, np.zeros(nodes.shape[0], bool), h,
                {"kind": "membrane", "radius": radius, "thickness": thickness, "n_r": nr - 1, "n_z": len(zc) - 1,
                 "surfaces": {"back": back.astype(np.int64)}})


def cylinder_mesh(radius: float, length: float, n_r: int, n_z: int, z0: float = 0.0) -> Mesh:
    """Solid cylinder (bar) r in [0, radius], z in [z0, z0 + length], uniform n_r x n_z cells.
    ``surface`` is the bottom face (impact face) ordered by r."""
    radius = _check_positive("bar radius", radius)
    length = _check_positive("bar length", length)
    if n_r < 1 or n_z < 1:
        raise InputError(f"bar mesh needs n_r, n_z >= 1, got {n_r}, {n_z}")
    nodes, elements = block_mesh(np.linspace(0, radius, n_r + 1),
                                 z0 + np.linspace(0, length, n_z + 1))
    surface = np.arange(n_r + 1)
    fixed_r = nodes[:, 0] == 0.0
    return Mesh(nodes, elements, surface.astype(np.int64), fixed_r,
                np.zeros(nodes.shape[0], bool), min(radius / n_r, length / n_z),
                {"kind": "cylinder", "radius": radius, "length": length})
