"""Particle/substrate contact: hard normal behaviour by a mass- and time-step-scaled penalty,
Coulomb friction with an elastic stick spring, and frictional heating (paper eq. 20) shared
equally by the two bodies.

A contact pair is one slave surface (particle nodes) against one master: either a deformable
surface polyline (the substrate top face, nodes ordered by increasing r) or a rigid plane
``z = z_wall`` with normal +z.  Every step the kernel stores, per slave node, the master
segment, the parametric position ``t`` on it, the normal gap ``g`` (m, negative = penetration)
and the tangential relative displacement increment; these are exactly the separations a
cohesive-zone traction law (paper eqs. 12-19) needs, so such a law can later be added on the same
pairs by replacing the normal/tangential force lines of :func:`contact_kernel` with a traction
evaluated from ``(g, s_t)`` and a per-slave damage state (``ContactPair.extra_state``).

Normal penalty (hard contact): ``k_n = kappa m* / dt0^2`` with ``m* = m_s m_m / (m_s + m_m)``
(``m* = m_s`` on a rigid wall) and dt0 the initial stable step; ``kappa`` <= 0.25 keeps the
central-difference scheme stable: the spring alone has omega dt = sqrt(kappa); with the element
frequencies at the dt_safety = 0.9 limit kappa <= 0.5 is safe (default 0.5).
Friction: stick spring ``k_t = k_n``, slip when ``|f_t| > mu f_n``; dissipation
``mu f_n |slip|``; eq. 20 with eta = 1: heat = dissipation, half to each body.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numba import njit

from bcpmat.errors import InputError

__all__ = ["ContactPair", "contact_kernel", "tributary_areas", "contact_radius"]


@dataclass
class ContactPair:
    """Slave nodes (global ids) against a master surface (global node ids, ordered by r) or a
    rigid plane (``master=None``, ``z_wall``).

    Parameters
    ----------
    slave : (ns,) int, particle surface nodes
    master : (nm,) int or None
    z_wall : float, rigid plane position (m) when ``master`` is None
    friction : Coulomb coefficient mu (-)
    kappa : penalty scale (-), see module docstring
    heat_share : fraction of frictional heat given to the slave body (paper: 0.5)
    """

    slave: np.ndarray
    master: np.ndarray | None = None
    z_wall: float = 0.0
    friction: float = 0.0
    kappa: float = 0.5
    heat_share: float = 0.5
    # per-slave state (updated in place by the kernel)
    ut: np.ndarray = field(default=None, repr=False)      # elastic tangential spring (m)
    gap: np.ndarray = field(default=None, repr=False)     # normal gap (m)
    fn: np.ndarray = field(default=None, repr=False)      # normal force (N, >= 0)
    ft: np.ndarray = field(default=None, repr=False)      # tangential force (N)
    seg: np.ndarray = field(default=None, repr=False)     # master segment index (-1 none)
    tpar: np.ndarray = field(default=None, repr=False)    # position on the segment
    extra_state: np.ndarray = field(default=None, repr=False)  # reserved (cohesive damage ...)

    def __post_init__(self):
        self.slave = np.asarray(self.slave, dtype=np.int64)
        if self.master is not None:
            self.master = np.asarray(self.master, dtype=np.int64)
            if self.master.size < 2:
                raise InputError("a master surface needs at least 2 nodes")
        if self.friction < 0 or not np.isfinite(self.friction):
            raise InputError(f"friction coefficient must be >= 0, got {self.friction}")
        if not (0.0 < self.kappa <= 1.0):
            raise InputError(f"penalty scale kappa must be in (0, 1], got {self.kappa}")
        ns = self.slave.size
        for name in ("ut", "gap", "fn", "ft", "tpar"):
            if getattr(self, name) is None:
                setattr(self, name, np.zeros(ns))
        if self.seg is None:
            self.seg = -np.ones(ns, np.int64)
        if self.extra_state is None:
            self.extra_state = np.zeros((ns, 0))

    @property
    def rigid(self) -> bool:
        return self.master is None

    def state_arrays(self) -> dict:
        return {"ut": self.ut, "gap": self.gap, "fn": self.fn, "ft": self.ft, "seg": self.seg,
                "tpar": self.tpar, "extra_state": self.extra_state}


@njit(cache=True)
def contact_kernel(x, x_prev, mass, slave, master, rigid, z_wall, kappa, dt0, mu, ut, gap, fn,
                   ft, seg, tpar, f_contact, heat_node, heat_share, search_depth):
    """Penalty contact forces of one pair at the current configuration.

    Accumulates the nodal contact forces (N) into ``f_contact`` and the frictional heat (J) of
    this step into ``heat_node`` (slave share ``heat_share``, master nodes the rest; on a rigid
    wall the wall's share is not stored).  Updates the per-slave arrays in place.

    Returns
    -------
    (dissipated, n_contact) : frictional work of this step (J) and number of slaves in contact
    """
    ns = slave.shape[0]
    nm = master.shape[0]
    dissipated = 0.0
    ncont = 0
    for k in range(ns):
        s = slave[k]
        pr = x[s, 0]
        pz = x[s, 1]
        if rigid:
            g = pz - z_wall
            nr_, nz_ = 0.0, 1.0
            tr_, tz_ = 1.0, 0.0
            mstar = mass[s]
            ds = (pr - x_prev[s, 0])
            j = 0
            t = 0.0
        else:
            # binary search of the master segment under the slave (master ordered by r)
            lo = 0
            hi = nm - 1
            if pr < x[master[0], 0] or pr > x[master[nm - 1], 0]:
                gap[k] = 1e30
                fn[k] = 0.0
                ft[k] = 0.0
                ut[k] = 0.0
                seg[k] = -1
                continue
            while hi - lo > 1:
                mid = (lo + hi) // 2
                if x[master[mid], 0] <= pr:
                    lo = mid
                else:
                    hi = mid
            # best of the segment and its neighbours by distance
            best = 1e300
            j = lo
            t = 0.0
            for jj in range(max(0, lo - 1), min(nm - 1, lo + 2)):
                a = master[jj]
                b = master[jj + 1]
                er = x[b, 0] - x[a, 0]
                ez = x[b, 1] - x[a, 1]
                l2 = er * er + ez * ez
                tt = ((pr - x[a, 0]) * er + (pz - x[a, 1]) * ez) / l2
                tt = min(1.0, max(0.0, tt))
                cr = x[a, 0] + tt * er - pr
                cz = x[a, 1] + tt * ez - pz
                d2 = cr * cr + cz * cz
                if d2 < best:
                    best = d2
                    j = jj
                    t = tt
            a = master[j]
            b = master[j + 1]
            er = x[b, 0] - x[a, 0]
            ez = x[b, 1] - x[a, 1]
            le = np.sqrt(er * er + ez * ez)
            tr_ = er / le
            tz_ = ez / le
            nr_ = -tz_
            nz_ = tr_
            g = (pr - x[a, 0] - t * er) * nr_ + (pz - x[a, 1] - t * ez) * nz_
            mm = (1.0 - t) * mass[a] + t * mass[b]
            mstar = mass[s] * mm / (mass[s] + mm)
            dr = (x[s, 0] - x_prev[s, 0]) - (1 - t) * (x[a, 0] - x_prev[a, 0]) - t * (x[b, 0] - x_prev[b, 0])
            dz = (x[s, 1] - x_prev[s, 1]) - (1 - t) * (x[a, 1] - x_prev[a, 1]) - t * (x[b, 1] - x_prev[b, 1])
            ds = dr * tr_ + dz * tz_
        gap[k] = g
        seg[k] = j
        tpar[k] = t
        if g >= 0.0 or g < -search_depth:
            fn[k] = 0.0
            ft[k] = 0.0
            ut[k] = 0.0
            continue
        ncont += 1
        kn = kappa * mstar / (dt0 * dt0)
        fnk = -kn * g
        # Coulomb friction with a stick spring k_t = k_n
        ue = ut[k] + ds
        fmax = mu * fnk
        if kn * abs(ue) > fmax:
            ue_new = fmax / kn if ue > 0 else -fmax / kn
            slip = ue - ue_new
            ue = ue_new
            d = fmax * abs(slip)
            dissipated += d
            heat_node[s] += heat_share * d
            if not rigid:
                heat_node[master[j]] += (1.0 - heat_share) * d * (1.0 - t)
                heat_node[master[j + 1]] += (1.0 - heat_share) * d * t
        ut[k] = ue
        ftk = -kn * ue
        fn[k] = fnk
        ft[k] = ftk
        fr = fnk * nr_ + ftk * tr_
        fz = fnk * nz_ + ftk * tz_
        f_contact[s, 0] += fr
        f_contact[s, 1] += fz
        if not rigid:
            a = master[j]
            b = master[j + 1]
            f_contact[a, 0] -= (1.0 - t) * fr
            f_contact[a, 1] -= (1.0 - t) * fz
            f_contact[b, 0] -= t * fr
            f_contact[b, 1] -= t * fz
    return dissipated, ncont


def tributary_areas(x: np.ndarray, surface: np.ndarray) -> np.ndarray:
    """Ring areas (m^2) attributed to the nodes of an ordered surface polyline (half of each
    adjacent segment, revolved about the axis: 2 pi r_mid l / 2 per segment end)."""
    p = x[surface]
    seg = p[1:] - p[:-1]
    length = np.linalg.norm(seg, axis=1)
    rmid = 0.5 * (p[1:, 0] + p[:-1, 0])
    ring = 2 * np.pi * rmid * length
    area = np.zeros(len(surface))
    area[:-1] += 0.5 * ring
    area[1:] += 0.5 * ring
    return area


def contact_radius(r: np.ndarray, fn: np.ndarray, area: np.ndarray, gap: np.ndarray,
                   threshold: float = 0.1) -> float:
    """Contact radius (m) from the slave nodes of a surface ordered from the axis outward
    (particle: from the bottom pole).

    Nodes whose pressure ``fn/area`` exceeds ``threshold`` times the peak nodal pressure count
    as loaded (the penalty lets the first node outside the true edge carry a few per cent of the
    load).  The edge is the zero crossing of the signed normal gap, linearly interpolated between
    the outermost loaded node N (gap < 0) and the next node N+1 along the surface, i.e. the edge
    of the region where the surfaces touch.  On a sphere against a plane this converges to the
    Hertz radius as the mesh is refined (docs/impact.md).
    """
    p = fn / np.maximum(area, 1e-300)
    if not np.any(p > 0):
        return 0.0
    loaded = np.flatnonzero(p > threshold * p.max())
    iN = int(loaded.max())
    rN = float(r[iN])
    if iN + 1 >= r.size:
        return rN
    r1 = float(r[iN + 1])
    gN, g1 = float(gap[iN]), float(gap[iN + 1])
    if gN < 0.0 < g1 and r1 > rN:
        return rN + (r1 - rN) * (-gN) / (g1 - gN)
    return rN
