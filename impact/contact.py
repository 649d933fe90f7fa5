"""Particle/substrate contact: hard normal behaviour by a mass- and time-step-scaled penalty,
Coulomb friction with an elastic stick spring, and frictional heating (paper eq. 20) shared
equally by the two bodies.

A contact pair is one slave surface (particle nodes) against one master: either a deformable
surface polyline (the substrate top face, nodes ordered by increasing r) or a rigid plane
``z = z_wall`` with normal +z.  Every step the kernel stores, per slave node, the master
segment, the parametric position ``t`` on it, the normal gap ``g`` (m, negative = penetration)
and the tangential relative displacement increment.  These are the separations of the cohesive
zone (paper eqs. 12-19, :mod:`impact.cohesive`): a pair with an adhesion model runs
:func:`cohesive_contact_kernel`, which shares the geometry (``_locate``), the friction law
(``_coulomb``) and the force assembly (``_push``) with :func:`contact_kernel` and keeps a
per-slave cohesive state in ``ContactPair.extra_state``.

Normal penalty (hard contact): ``k_n = kappa m* / dt0^2`` with ``m* = m_s m_m / (m_s + m_m)``
(``m* = m_s`` on a rigid wall) and dt0 the initial stable step; ``kappa`` <= 0.25 keeps the
central-difference scheme stable: the spring alone has omega dt = sqrt(kappa); with the element
frequencies at the dt_safety = 0.9 limit kappa <= 0.5 is safe (default 0.5).
Normal damping (``damping`` = zeta, default 0): a dashpot of zeta times the critical damping of
the slave's penalty oscillator, c = 2 zeta sqrt(k_n m*), on the normal approach rate, the normal
force kept compressive.  The penalty is tuned to the stable step of the stiffest elements; a slave
of a much softer body (the PDMS launch membrane against a rigid ball or a polymer particle) then
bounces elastically on it, the node chattering at +-V about the contact velocity and feeding
noise into the soft body.  zeta = 1 makes that node collision inelastic (the node moves with
what it touches: a kinematic "hard" contact); its work is part of the contact energy, reported.
Central differences stay stable with it: omega dt = sqrt(kappa) = 0.71 <= 2 (sqrt(1 + zeta^2) - zeta)
= 0.83 for zeta = 1.
Friction: stick spring ``k_t = k_n``, slip when ``|f_t| > mu f_n``; dissipation
``mu f_n |slip|``; eq. 20 with eta = 1: heat = dissipation, half to each body.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numba import njit

from bcpmat.errors import InputError

from .cohesive import (B_BONDED, B_FAILED, B_NONE, C_AREA, C_BOND, C_CLAMP, C_D, C_DMAX, C_DMP, C_DNP,
                       C_DS, C_GC, C_LATCH, C_PHI, C_RATE, C_REG, C_RLATCH, C_STORED, C_TBOND, C_TLATCH,
                       C_TN, C_TS, C_WORK, P_LATCH,
                       N_CZ_STATE, N_REG, P_PBOND, P_PERFECT, P_RATIO, P_REG0, P_TBOND, P_THRESH, damage_of,
                       gc_law)

__all__ = ["ContactPair", "contact_kernel", "cohesive_contact_kernel", "sphere_contact_kernel", "tributary_areas",
           "contact_radius"]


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
    normal_sign : +1 when the master's outward normal points to +z (a top face, the substrate),
        -1 for a bottom face (the launch membrane's front face)
    adhesion : ``impact.cohesive.AdhesionModel`` or None; with it the pair runs
        :func:`cohesive_contact_kernel` and ``extra_state`` holds the per-slave cohesive state
    velocity : impact velocity (m/s) for an adhesion model whose region rule is ``velocity``
    """

    slave: np.ndarray
    master: np.ndarray | None = None
    z_wall: float = 0.0
    friction: float = 0.0
    kappa: float = 0.5
    heat_share: float = 0.5
    normal_sign: float = 1.0
    nearest: bool = False         #: search the nearest master segment (a master that folds back)
    damping: float = 0.0          #: normal contact damping, fraction of critical (module docstring)
    search_depth: float = 1e30    #: deeper penetrations [m] are not contact (a folded master's far side)
    # per-slave state (updated in place by the kernel)
    ut: np.ndarray = field(default=None, repr=False)      # elastic tangential spring (m)
    gap: np.ndarray = field(default=None, repr=False)     # normal gap (m)
    fn: np.ndarray = field(default=None, repr=False)      # normal force (N, >= 0)
    ft: np.ndarray = field(default=None, repr=False)      # tangential force (N)
    seg: np.ndarray = field(default=None, repr=False)     # master segment index (-1 none)
    tpar: np.ndarray = field(default=None, repr=False)    # position on the segment
    extra_state: np.ndarray = field(default=None, repr=False)  # cohesive state (ns, N_CZ_STATE)
    adhesion: object = None
    velocity: float = 0.0
    adhesion_params: np.ndarray = field(default=None, repr=False)
    ball: tuple = None            #: (centre node, radius) when the master is a rigid ball
    friction_acc: np.ndarray = field(default=None, repr=False)   #: this pair's frictional work (J), [1]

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
        if not (self.search_depth > 0):
            raise InputError(f"contact search depth must be positive, got {self.search_depth}")
        if not (0.0 <= self.damping <= 1.0):
            raise InputError(f"contact damping must be a fraction of critical in [0, 1], got {self.damping}")
        if self.damping > 0 and self.adhesion is not None:
            raise InputError("contact damping is not available on a pair with a cohesive zone")
        ns = self.slave.size
        for name in ("ut", "gap", "fn", "ft", "tpar"):
            if getattr(self, name) is None:
                setattr(self, name, np.zeros(ns))
        if self.seg is None:
            self.seg = -np.ones(ns, np.int64)
        if self.friction_acc is None:
            self.friction_acc = np.zeros(1)
        if self.extra_state is None:
            self.extra_state = np.zeros((ns, N_CZ_STATE if self.adhesion is not None else 0))
        if self.adhesion is not None:
            self.adhesion_params = self.adhesion.kernel_params(self.velocity)

    @property
    def cohesive(self) -> bool:
        return self.adhesion is not None

    @property
    def rigid(self) -> bool:
        return self.master is None

    def state_arrays(self) -> dict:
        return {"ut": self.ut, "gap": self.gap, "fn": self.fn, "ft": self.ft, "seg": self.seg,
                "tpar": self.tpar, "extra_state": self.extra_state, "friction_acc": self.friction_acc}


@njit(cache=True, inline="always")
def _locate(k, x, x_prev, mass, slave, master, rigid, z_wall, nsign, nearest=False):
    """Where slave ``k`` is relative to its master: (found, gap g [m, < 0 penetration], normal
    (nr, nz), tangent (tr, tz), reduced mass m* [kg], tangential and normal relative displacement
    increments ds, dn [m], master segment j, position t on it).  The master's outward normal is its r-ordered
    tangent turned by +90 degrees times ``nsign`` (+1 for a top face like the substrate's, -1 for
    a bottom face like the launch membrane's front face).  The segment is found by bisection in r
    (a master monotone in r: the substrate's top face) or, with ``nearest``, as the nearest segment
    of the whole master (a surface that folds back: the membrane wrapping around the particle)."""
    s = slave[k]
    pr = x[s, 0]
    pz = x[s, 1]
    if rigid:
        return True, pz - z_wall, 0.0, 1.0, 1.0, 0.0, mass[s], pr - x_prev[s, 0], pz - x_prev[s, 1], 0, 0.0
    nm = master.shape[0]
    if nearest:
        j0, j1 = 0, nm - 1
        lo = 0
    else:
        # binary search of the master segment under the slave (master ordered by r)
        lo = 0
        hi = nm - 1
        if pr < x[master[0], 0] or pr > x[master[nm - 1], 0]:
            return False, 1e30, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0, -1, 0.0
        while hi - lo > 1:
            mid = (lo + hi) // 2
            if x[master[mid], 0] <= pr:
                lo = mid
            else:
                hi = mid
        j0, j1 = max(0, lo - 1), min(nm - 1, lo + 2)
    # best of the candidate segments by distance
    best = 1e300
    j = lo
    t = 0.0
    for jj in range(j0, j1):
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
    nr_ = -tz_ * nsign
    nz_ = tr_ * nsign
    g = (pr - x[a, 0] - t * er) * nr_ + (pz - x[a, 1] - t * ez) * nz_
    mm = (1.0 - t) * mass[a] + t * mass[b]
    mstar = mass[s] * mm / (mass[s] + mm)
    dr = (x[s, 0] - x_prev[s, 0]) - (1 - t) * (x[a, 0] - x_prev[a, 0]) - t * (x[b, 0] - x_prev[b, 0])
    dz = (x[s, 1] - x_prev[s, 1]) - (1 - t) * (x[a, 1] - x_prev[a, 1]) - t * (x[b, 1] - x_prev[b, 1])
    ds = dr * tr_ + dz * tz_
    dn = dr * nr_ + dz * nz_
    return True, g, nr_, nz_, tr_, tz_, mstar, ds, dn, j, t


@njit(cache=True, inline="always")
def _push(f_contact, s, master, rigid, j, t, fr, fz):
    """Add the force (fr, fz) on slave node ``s`` and its reaction on the master segment."""
    f_contact[s, 0] += fr
    f_contact[s, 1] += fz
    if not rigid:
        a = master[j]
        b = master[j + 1]
        f_contact[a, 0] -= (1.0 - t) * fr
        f_contact[a, 1] -= (1.0 - t) * fz
        f_contact[b, 0] -= t * fr
        f_contact[b, 1] -= t * fz


@njit(cache=True, inline="always")
def _normal_force(kn, g, zeta, kappa, mstar, dn, dt0):
    """Normal contact force of a penetrating slave (g < 0): the penalty -k_n g plus, with
    ``zeta`` > 0, a dashpot of ``zeta`` times the critical damping of the slave's penalty
    oscillator (c = 2 zeta sqrt(k_n m*) = 2 zeta sqrt(kappa) m*/dt0) on the normal approach rate
    dn/dt0; never tensile."""
    f = -kn * g
    if zeta > 0.0:
        f -= 2.0 * zeta * np.sqrt(kappa) * mstar * dn / (dt0 * dt0)
    return max(0.0, f)


@njit(cache=True, inline="always")
def _coulomb(k, kn, fnk, mu, ds, ut, s, master, rigid, j, t, heat_node, heat_share):
    """Coulomb friction with a stick spring k_t = k_n: updates ut[k]; returns (tangential force,
    dissipation of this step), the heat (eq. 20, eta = 1) split between the bodies."""
    ue = ut[k] + ds
    fmax = mu * fnk
    d = 0.0
    if kn * abs(ue) > fmax:
        ue_new = fmax / kn if ue > 0 else -fmax / kn
        slip = ue - ue_new
        ue = ue_new
        d = fmax * abs(slip)
        heat_node[s] += heat_share * d
        if not rigid:
            heat_node[master[j]] += (1.0 - heat_share) * d * (1.0 - t)
            heat_node[master[j + 1]] += (1.0 - heat_share) * d * t
    ut[k] = ue
    return -kn * ue, d


@njit(cache=True)
def contact_kernel(x, x_prev, mass, slave, master, rigid, z_wall, kappa, dt0, mu, ut, gap, fn,
                   ft, seg, tpar, f_contact, heat_node, heat_share, search_depth, nsign=1.0, nearest=False,
                   zeta=0.0):
    """Penalty contact forces of one pair at the current configuration.

    Accumulates the nodal contact forces (N) into ``f_contact`` and the frictional heat (J) of
    this step into ``heat_node`` (slave share ``heat_share``, master nodes the rest; on a rigid
    wall the wall's share is not stored).  Updates the per-slave arrays in place.

    Returns
    -------
    (dissipated, n_contact) : frictional work of this step (J) and number of slaves in contact
    """
    ns = slave.shape[0]
    dissipated = 0.0
    ncont = 0
    for k in range(ns):
        s = slave[k]
        found, g, nr_, nz_, tr_, tz_, mstar, ds, dn, j, t = _locate(k, x, x_prev, mass, slave, master,
                                                                rigid, z_wall, nsign, nearest)
        if not found:
            gap[k] = 1e30
            fn[k] = 0.0
            ft[k] = 0.0
            ut[k] = 0.0
            seg[k] = -1
            continue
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
        fnk = _normal_force(kn, g, zeta, kappa, mstar, dn, dt0)
        ftk, d = _coulomb(k, kn, fnk, mu, ds, ut, s, master, rigid, j, t, heat_node, heat_share)
        dissipated += d
        fn[k] = fnk
        ft[k] = ftk
        _push(f_contact, s, master, rigid, j, t, fnk * nr_ + ftk * tr_, fnk * nz_ + ftk * tz_)
    return dissipated, ncont


@njit(cache=True)
def cohesive_contact_kernel(x, x_prev, mass, slave, master, rigid, z_wall, kappa, dt0, mu, ut, gap,
                            fn, ft, seg, tpar, f_contact, heat_node, heat_share, search_depth,
                            cz, czp, T_s, area, dt, t_now, nsign=1.0, nearest=False):
    """:func:`contact_kernel` with the cohesive zone of ``impact.cohesive`` on every slave node.

    ``cz`` is the per-slave cohesive state (``impact.cohesive.CZ_STATE_NAMES``), ``czp`` the law's
    parameters (``AdhesionModel.kernel_params``), ``T_s`` the interface temperature of each slave
    [K], ``area`` its current tributary ring area [m^2] (a node keeps the area it had when it
    bonded: the bonded patch of the stiff substrate does not stretch), ``dt`` this step [s],
    ``t_now`` the time [s].

    A node that is not bonded (never, or debonded after D = 1) follows the frictional contact law
    exactly as :func:`contact_kernel`; it bonds on first contact (immediate bonding) or once its
    contact pressure / temperature reach the thresholds.  A bonded node carries the hard-contact
    pressure in compression and the cohesive tractions (times ``area``) in opening and shear, does
    not slide and dissipates by damage; ``fn[k]`` is its compressive (penalty) force and ``ft[k]``
    its cohesive shear force.

    Returns
    -------
    (friction dissipated [J], n_contact, stable step limit of the cohesive springs [s]: 2/omega
     with omega^2 the Gershgorin bound of the springs' stiffness over the lumped masses of the
     slave and master nodes, number of clamped G_c evaluations in this step)
    """
    ns = slave.shape[0]
    dissipated = 0.0
    ncont = 0
    nclamp = 0
    omega2 = 0.0                               # Gershgorin bound of the springs' frequencies
    row_m = np.zeros(master.shape[0])          # spring row sums on the master nodes
    perfect = czp[P_PERFECT] > 0.0
    latch_at = czp[P_LATCH]            # latch once delta_m >= latch_at * delta_c (< 0: never)
    for k in range(ns):
        s = slave[k]
        found, g, nr_, nz_, tr_, tz_, mstar, ds, dn, j, t = _locate(k, x, x_prev, mass, slave, master,
                                                                rigid, z_wall, nsign, nearest)
        if not found:
            gap[k] = 1e30
            fn[k] = 0.0
            ft[k] = 0.0
            ut[k] = 0.0
            seg[k] = -1
            continue
        gap[k] = g
        seg[k] = j
        tpar[k] = t
        kn = kappa * mstar / (dt0 * dt0)
        if cz[k, C_BOND] == B_BONDED:
            ncont += 1
            dsk = cz[k, C_DS] + ds
            cz[k, C_DS] = dsk
            dnp = g if g > 0.0 else 0.0
            dm = np.sqrt(dnp * dnp + dsk * dsk)
            rate = (dm - cz[k, C_DMP]) / dt
            rate = rate if rate > 0.0 else 0.0
            cz[k, C_DMP] = dm
            cz[k, C_RATE] = rate
            if cz[k, C_LATCH] > 0.0:
                G = cz[k, C_GC]
                reg = int(cz[k, C_REG])
                df = czp[P_REG0 + N_REG * reg + 3]
            else:
                G, reg, clamped, df = gc_law(czp, T_s[k], rate)
                if clamped:
                    nclamp += 1
                    cz[k, C_CLAMP] += 1.0
            dc = czp[P_RATIO] * df
            K = 2.0 * G / (df * dc)
            if latch_at >= 0.0 and cz[k, C_LATCH] == 0.0 and dm >= latch_at * dc:
                cz[k, C_LATCH] = 1.0
                cz[k, C_TLATCH] = T_s[k]         # the conditions G_c was decided at
                cz[k, C_RLATCH] = rate
            D = 0.0
            if not perfect:
                dmax_old = cz[k, C_DMAX]
                dmax = max(dmax_old, dm)
                cz[k, C_DMAX] = dmax
                D_old = cz[k, C_D]
                D = max(D_old, damage_of(dmax, dc, df))
                cz[k, C_D] = D
                # fracture dissipation of the bilinear law after softening to delta_max:
                # phi = K delta_c delta_max D A / 2 (area under the path minus the secant's), exact
                cz[k, C_PHI] += 0.5 * K * dc * (min(dmax, df) * D - min(dmax_old, df) * D_old) * cz[k, C_AREA]
            cz[k, C_GC] = G
            cz[k, C_REG] = reg
            A = cz[k, C_AREA]                    # the interface area the node bonded (fixed)
            fcn = (1.0 - D) * K * dnp * A        # cohesive normal force (opening), N
            fcs = (1.0 - D) * K * dsk * A        # cohesive shear force, N
            cz[k, C_WORK] += 0.5 * (cz[k, C_TN] + fcn) * (dnp - cz[k, C_DNP]) + 0.5 * (cz[k, C_TS] + fcs) * ds
            cz[k, C_TN] = fcn
            cz[k, C_TS] = fcs
            cz[k, C_DNP] = dnp
            cz[k, C_STORED] = 0.5 * (1.0 - D) * K * (dnp * dnp + dsk * dsk) * A
            fnk = -kn * g if g < 0.0 else 0.0    # hard contact in compression
            ut[k] = 0.0
            fn[k] = fnk
            ft[k] = -fcs
            fnorm = fnk - fcn
            _push(f_contact, s, master, rigid, j, t, fnorm * nr_ - fcs * tr_, fnorm * nz_ - fcs * tz_)
            if D >= 1.0:
                cz[k, C_BOND] = B_FAILED
                cz[k, C_STORED] = 0.0
            elif K > 0.0:
                # the spring k couples the slave with the two segment ends (weights 1-t, t): its row
                # sum is 2k on the slave and 2k (1-t), 2k t on the master nodes
                kA = K * A
                omega2 = max(omega2, 2.0 * kA / mass[s])
                if not rigid:
                    row_m[j] += 2.0 * kA * (1.0 - t)
                    row_m[j + 1] += 2.0 * kA * t
            continue
        # not bonded: the frictional contact law
        if g >= 0.0 or g < -search_depth:
            fn[k] = 0.0
            ft[k] = 0.0
            ut[k] = 0.0
            continue
        ncont += 1
        fnk = -kn * g
        ftk, d = _coulomb(k, kn, fnk, mu, ds, ut, s, master, rigid, j, t, heat_node, heat_share)
        dissipated += d
        fn[k] = fnk
        ft[k] = ftk
        _push(f_contact, s, master, rigid, j, t, fnk * nr_ + ftk * tr_, fnk * nz_ + ftk * tz_)
        if cz[k, C_BOND] == B_NONE:
            bond = True
            if czp[P_THRESH] > 0.0:
                if czp[P_PBOND] > 0.0 and fnk < czp[P_PBOND] * area[k]:
                    bond = False
                if czp[P_TBOND] > 0.0 and T_s[k] < czp[P_TBOND]:
                    bond = False
            if bond:
                cz[k, C_BOND] = B_BONDED
                cz[k, C_TBOND] = t_now
                cz[k, C_AREA] = area[k]
                ut[k] = 0.0
    for q in range(master.shape[0]):
        if row_m[q] > 0.0:
            omega2 = max(omega2, row_m[q] / mass[master[q]])
    dt_lim = 2.0 / np.sqrt(omega2) if omega2 > 0.0 else 1e300
    return dissipated, ncont, dt_lim, nclamp


@njit(cache=True)
def sphere_contact_kernel(x, x_prev, mass, slave, ball, radius, kappa, dt0, mu, ut, gap, fn, ft,
                          f_contact, heat_node, heat_share, zeta=0.0):
    """Penalty contact of slave nodes with a rigid sphere of ``radius`` centred on node ``ball``
    (the launch ball; its node carries the ball's mass and receives the reaction).  Gap g = |x_s - c|
    - R (< 0 inside), normal = (x_s - c)/|x_s - c|; k_n = kappa m*/dt0^2 with m* the reduced mass
    of slave and ball; Coulomb friction as :func:`contact_kernel` (the ball's heat share is not
    stored).  Returns (frictional dissipation [J], number of slaves in contact)."""
    dissipated = 0.0
    ncont = 0
    cr, cz = x[ball, 0], x[ball, 1]
    mb = mass[ball]
    dcr, dcz = cr - x_prev[ball, 0], cz - x_prev[ball, 1]
    no_master = np.zeros(0, np.int64)
    for k in range(slave.shape[0]):
        s = slave[k]
        dr, dz = x[s, 0] - cr, x[s, 1] - cz
        d = np.sqrt(dr * dr + dz * dz)
        g = d - radius
        gap[k] = g
        if g >= 0.0 or d <= 0.0:
            fn[k] = 0.0
            ft[k] = 0.0
            ut[k] = 0.0
            continue
        ncont += 1
        nr_, nz_ = dr / d, dz / d
        tr_, tz_ = nz_, -nr_
        ms = mass[s]
        mstar = ms * mb / (ms + mb)
        kn = kappa * mstar / (dt0 * dt0)
        ds = ((x[s, 0] - x_prev[s, 0]) - dcr) * tr_ + ((x[s, 1] - x_prev[s, 1]) - dcz) * tz_
        dn = ((x[s, 0] - x_prev[s, 0]) - dcr) * nr_ + ((x[s, 1] - x_prev[s, 1]) - dcz) * nz_
        fnk = _normal_force(kn, g, zeta, kappa, mstar, dn, dt0)
        ftk, dd = _coulomb(k, kn, fnk, mu, ds, ut, s, no_master, True, 0, 0.0, heat_node, heat_share)
        dissipated += dd
        fn[k] = fnk
        ft[k] = ftk
        fr = fnk * nr_ + ftk * tr_
        fz = fnk * nz_ + ftk * tz_
        f_contact[s, 0] += fr
        f_contact[s, 1] += fz
        f_contact[ball, 0] -= fr
        f_contact[ball, 1] -= fz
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
