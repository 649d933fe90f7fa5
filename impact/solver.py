"""Explicit central-difference solver for axisymmetric impact (paper section 4).

Usage::

    sim = Simulation([Body("particle", sphere, bcp, velocity=(0, -300)),
                      Body("substrate", block, silicon)],
                     contacts=[ContactSpec("particle", "substrate", friction=0.3)])
    result = sim.run(300e-9)

The time loop runs in Python, one step at a time; every step calls compiled kernels that loop
over all elements / nodes (no Python loop over elements).  Each body is a block with one
material; linear elastic blocks are computed inside the element kernel, the others call their
material's vectorised ``update`` (bcpmat or Johnson-Cook) once per step.
"""
from __future__ import annotations

import time as _time
import warnings
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from bcpmat.errors import BcpError, InputError

from .contact import (ContactPair, cohesive_contact_kernel, contact_kernel, contact_radius,
                      sphere_contact_kernel, tributary_areas)
from .element import (STATUS_INVERTED, compute_F, element_forces, element_forces_serial,
                      gather_forces, gather_forces_serial, hourglass_vectors, node_incidence,
                      reference_geometry)
from .cohesive import B_BONDED, B_FAILED, C_BOND, C_D, C_PHI, C_RATE, C_STORED, C_WORK
from .energy import N_FORCE_GROUPS, EnergyAccount, advance_velocities
from .materials import MaterialPointFailure
from .outcome import OutcomeMonitor
from .mesh import Mesh

__all__ = [
    "Body",
    "RigidBall",
    "ContactSpec",
    "Simulation",
    "SimulationError",
    "MeshInversionError",
    "EnergyBalanceWarning",
    "HourglassWarning",
    "HourglassControl",
]


class SimulationError(BcpError, RuntimeError):
    """A run cannot continue; the message names the time and the element or node."""


class MeshInversionError(SimulationError):
    """An element turned inside out (area <= 0 or det F <= 0)."""


class EnergyBalanceWarning(UserWarning):
    """The energy balance error exceeded the tolerance."""


class HourglassWarning(UserWarning):
    """The hourglass energy exceeded ``hourglass_tolerance`` of the internal energy."""


@dataclass
class Body:
    """A deformable body: mesh, material, initial velocity (v_r, v_z) in m/s and temperature K;
    ``hourglass``: this body's :class:`HourglassControl` instead of the simulation's (the soft,
    nearly incompressible launch membrane needs more than the particle)."""

    name: str
    mesh: Mesh
    material: object
    velocity: tuple = (0.0, 0.0)
    temperature: float = 293.0
    hourglass: object = None


class _RigidMaterial:
    """The 'material' of a rigid body: no elements, no stress."""

    fused = True
    n_state = 0
    rho = 1.0
    cp = 1.0
    name = "rigid"

    def moduli(self):
        return 1.0, 1.0

    def init_state(self, n, temperature=293.0):
        return np.zeros((n, 0))


class RigidBall(Body):
    """A rigid sphere moving along the axis (the alpha-LIPIT launch ball, paper section 5.1): one
    node at its centre carrying its ``mass`` [kg], ``radius`` [m]; ``center_z`` [m] and
    ``velocity_z`` [m/s] initial.  Contact: ``ContactSpec(slave, master=<its name>)``."""

    def __init__(self, name, radius, mass, center_z, velocity_z=0.0):
        if not (np.isfinite(radius) and radius > 0):
            raise InputError(f"rigid ball {name!r}: radius must be positive, got {radius!r}")
        if not (np.isfinite(mass) and mass > 0):
            raise InputError(f"rigid ball {name!r}: mass must be positive, got {mass!r}")
        mesh = Mesh(np.array([[0.0, float(center_z)]]), np.zeros((0, 4), np.int64), np.array([0], np.int64),
                    np.array([True]), np.array([False]), float(radius), {"kind": "rigid ball"})
        super().__init__(name, mesh, _RigidMaterial(), (0.0, float(velocity_z)), 293.0)
        self.radius = float(radius)
        self.point_mass = float(mass)


@dataclass
class ContactSpec:
    """Contact of the surface of ``slave`` (a body name) against the surface of ``master`` (a body
    name) or, when ``master`` is None, the rigid plane ``z = z_wall``."""

    slave: str
    master: str | None = None
    z_wall: float = 0.0
    friction: float = 0.0
    kappa: float = 0.5
    adhesion: object = None       #: impact.cohesive.AdhesionModel (cohesive zone) or None
    velocity: float = 0.0         #: impact velocity for an adhesion region rule "velocity"
    slave_surface: str = "surface"  #: the slave body's ``mesh.surface`` or a named ``mesh.info["surfaces"]`` entry
    normal_sign: float = 1.0      #: -1 when the master surface is a bottom face (outward normal -z)
    nearest: bool = False         #: search the nearest master segment (the master may fold back)
    damping: float = 0.0          #: normal contact damping, fraction of critical (impact.contact)
    search_depth: float = 1e30    #: a slave deeper than this [m] behind its master segment is not in contact


@dataclass
class HourglassControl:
    """Flanagan-Belytschko hourglass coefficients: ``stiffness`` alpha_s (k = alpha_s M V0 B0:B0)
    and ``viscous`` alpha_v (c = alpha_v rho c V0 |B0|).  Both may be used together."""

    stiffness: float = 0.05
    viscous: float = 0.0

    def __post_init__(self):
        if self.stiffness < 0 or self.viscous < 0:
            raise InputError("hourglass coefficients must be >= 0")


class _Tuner:
    """Chooses threaded or single-threaded kernels per call site from timings: in every
    ``period`` steps, ``probe`` steps run single-threaded, ``probe`` multi-threaded (the first of
    each discarded), and the faster median is used for the rest of the period."""

    def __init__(self, period: int = 400, probe: int = 6):
        self.period, self.probe = period, probe
        self.choice: dict = {}
        self.samples: dict = {}

    def mode(self, site, step) -> bool:
        ph = step % self.period
        if ph < self.probe:
            return False
        if ph < 2 * self.probe:
            return True
        return self.choice.get(site, True)

    def record(self, site, step, mode, elapsed):
        ph = step % self.period
        if ph < 2 * self.probe:
            if ph % self.probe:
                self.samples.setdefault(site, {True: [], False: []})[mode].append(elapsed)
            if ph == 2 * self.probe - 1:
                smp = self.samples.pop(site, None)
                if smp and smp[True] and smp[False]:
                    self.choice[site] = bool(np.median(smp[True]) <= np.median(smp[False]))


@dataclass
class _Block:
    body: Body
    index: int
    e0: int
    e1: int
    n0: int
    n1: int
    material: object
    fused: bool
    state: np.ndarray = None
    F_prev: np.ndarray = None
    F_new: np.ndarray = None

    elems: np.ndarray = None


class Simulation:
    """Assembled model and its time integration state.

    Parameters
    ----------
    bodies : list of Body
    contacts : list of ContactSpec
    hourglass : HourglassControl
    bulk_viscosity : (b1, b2) linear and quadratic coefficients (Abaqus defaults 0.06, 1.2)
    dt_safety : factor on the element stable time step (< 1)
    energy_tolerance : relative energy-balance error that triggers ``energy_action``
    energy_action : "warn" (EnergyBalanceWarning) or "raise" (SimulationError)
    hourglass_tolerance : hourglass / internal energy ratio that triggers a HourglassWarning
    history_every : record a history row every this many steps
    parallel : True (multi-threaded element kernel and material updates), False (one thread) or
        "auto" (default): every 400 steps both are timed for a few steps and the faster is used;
        on a shared machine the single thread can win
    config : JSON-able description used to rebuild the model on resume
    """

    def __init__(self, bodies, contacts=(), hourglass=None, bulk_viscosity=(0.06, 1.2),
                 dt_safety=0.9, energy_tolerance=0.05, energy_action="warn", history_every=10,
                 parallel="auto", hourglass_tolerance=0.1, config=None):
        if not bodies:
            raise InputError("a simulation needs at least one body")
        if not (0 < dt_safety <= 1):
            raise InputError(f"dt_safety must be in (0, 1], got {dt_safety}")
        if energy_action not in ("warn", "raise"):
            raise InputError("energy_action must be 'warn' or 'raise'")
        self.bodies = list(bodies)
        self.hourglass = hourglass or HourglassControl()
        self.bv_lin, self.bv_quad = map(float, bulk_viscosity)
        self.dt_safety = float(dt_safety)
        self.energy_tolerance = float(energy_tolerance)
        self.energy_action = energy_action
        self.hourglass_tolerance = float(hourglass_tolerance)
        self.history_every = max(1, int(history_every))
        self._parallel = parallel if parallel == "auto" else bool(parallel)
        self._tuner = _Tuner()
        self.config = config or {}
        self._assemble()
        self._setup_contacts(contacts)
        self._init_state()

    # ------------------------------------------------------------------ assembly
    def _assemble(self):
        nodes, conns, eb, nb, fixr, fixz = [], [], [], [], [], []
        self.blocks = []
        n_off = e_off = 0
        names = set()
        for i, body in enumerate(self.bodies):
            if body.name in names:
                raise InputError(f"duplicate body name {body.name!r}")
            names.add(body.name)
            m = body.mesh
            nodes.append(m.nodes)
            conns.append(m.elements + n_off)
            eb.append(np.full(m.n_elements, i))
            nb.append(np.full(m.n_nodes, i))
            fixr.append(m.fixed_r)
            fixz.append(m.fixed_z)
            fused = bool(getattr(body.material, "fused", False))
            self.blocks.append(_Block(body, i, e_off, e_off + m.n_elements, n_off,
                                      n_off + m.n_nodes, body.material, fused))
            n_off += m.n_nodes
            e_off += m.n_elements
        self.X = np.ascontiguousarray(np.vstack(nodes), dtype=np.float64)
        self.conn = np.ascontiguousarray(np.vstack(conns), dtype=np.int64)
        self.elem_body = np.concatenate(eb).astype(np.int64)
        self.node_body = np.concatenate(nb).astype(np.int64)
        self.fixed = np.stack([np.concatenate(fixr), np.concatenate(fixz)], 1)
        self.n_nodes = self.X.shape[0]
        self.n_elem = self.conn.shape[0]
        self.elastic = np.zeros(self.n_elem, np.bool_)
        for blk in self.blocks:
            blk.elems = np.arange(blk.e0, blk.e1, dtype=np.int64)
            self.elastic[blk.e0:blk.e1] = blk.fused
            if hasattr(blk.material, "parallel"):
                blk.material.parallel = self._parallel is not False
        self.B0, self.A0, self.R0c, self.V0 = reference_geometry(self.X, self.conn)
        bad = np.flatnonzero((self.A0 <= 0) | (self.R0c <= 0))
        if bad.size:
            e = int(bad[0])
            raise MeshInversionError(
                f"element {e} of body {self.bodies[self.elem_body[e]].name!r} has non-positive "
                f"reference area {self.A0[e]:.3e} m^2 or centroid radius {self.R0c[e]:.3e} m")
        self.gamma = hourglass_vectors(self.X, self.conn, self.B0)
        self._inc_ptr, self._inc_idx = node_incidence(self.conn, self.n_nodes)
        self.fe = np.zeros((self.n_elem, 4, 6))
        self.status_e = np.zeros(self.n_elem, np.int64)
        self.rho0 = np.empty(self.n_elem)
        self.wave_speed = np.empty(self.n_elem)
        self.modulus = np.empty(self.n_elem)
        self.cp = np.empty(self.n_elem)
        self.lam_e = np.empty(self.n_elem)
        self.mu_e = np.empty(self.n_elem)
        for blk in self.blocks:
            mat = blk.material
            K, G = mat.moduli()
            M = K + 4.0 * G / 3.0
            sl = slice(blk.e0, blk.e1)
            self.rho0[sl] = mat.rho
            self.modulus[sl] = M
            self.lam_e[sl] = K - 2.0 * G / 3.0
            self.mu_e[sl] = G
            self.wave_speed[sl] = np.sqrt(M / mat.rho)
            cp = getattr(mat, "cp", None)
            if cp is None or not (np.isfinite(cp) and cp > 0):
                raise InputError(f"body {blk.body.name!r}: material {getattr(mat, 'name', type(mat).__name__)!r} "
                                 f"needs a positive specific heat cp (J/(kg K)) for frictional heating, got {cp!r}")
            self.cp[sl] = cp
        bb = np.sum(self.B0 ** 2, axis=(1, 2))
        alpha_s = np.full(self.n_elem, self.hourglass.stiffness)
        alpha_v = np.full(self.n_elem, self.hourglass.viscous)
        for blk in self.blocks:
            hg = getattr(blk.body, "hourglass", None)
            if hg is not None:
                alpha_s[blk.e0:blk.e1], alpha_v[blk.e0:blk.e1] = hg.stiffness, hg.viscous
        self.hg_k = alpha_s * self.modulus * self.V0 * bb
        self.hg_c = alpha_v * self.rho0 * self.wave_speed * self.V0 * np.sqrt(bb)
        self.elem_mass = self.rho0 * self.V0
        self.mass = np.zeros(self.n_nodes)
        np.add.at(self.mass, self.conn, (0.25 * self.elem_mass)[:, None])
        for blk in self.blocks:
            if isinstance(blk.body, RigidBall):
                self.mass[blk.n0] = blk.body.point_mass
        # node -> element heat distribution (equal shares of the elements around a node)
        rows = np.repeat(np.arange(self.n_elem), 4)
        cols = self.conn.ravel()
        deg = np.bincount(cols, minlength=self.n_nodes).astype(float)
        self._heat_map = sp.csr_matrix((1.0 / deg[cols], (rows, cols)),
                                       shape=(self.n_elem, self.n_nodes))

    @property
    def parallel(self):
        """True / False / "auto": multi-threaded element kernel and material updates."""
        return self._parallel

    @parallel.setter
    def parallel(self, value):
        self._parallel = value if value == "auto" else bool(value)
        for blk in self.blocks:
            if hasattr(blk.material, "parallel"):
                blk.material.parallel = self._parallel is not False

    def _use_parallel(self, site) -> bool:
        if self._parallel == "auto":
            return self._tuner.mode(site, self.step_count)
        return self._parallel

    def body_index(self, name: str) -> int:
        for i, b in enumerate(self.bodies):
            if b.name == name:
                return i
        raise InputError(f"no body named {name!r}")

    def _setup_contacts(self, contacts):
        self.contacts = []
        self.contact_specs = list(contacts)
        for spec in contacts:
            si = self.body_index(spec.slave)
            smesh = self.bodies[si].mesh
            if spec.slave_surface == "surface":
                surf = smesh.surface
            else:
                named = smesh.info.get("surfaces", {})
                if spec.slave_surface not in named:
                    raise InputError(f"contact: body {spec.slave!r} has no surface {spec.slave_surface!r}; "
                                     f"it has: surface, {', '.join(named) or '(no named surfaces)'}")
                surf = np.asarray(named[spec.slave_surface], np.int64)
            slave = surf + self.blocks[si].n0
            master = None
            ball = None
            if spec.master is not None:
                mi = self.body_index(spec.master)
                if isinstance(self.bodies[mi], RigidBall):
                    ball = (self.blocks[mi].n0, self.bodies[mi].radius)
                else:
                    master = self.bodies[mi].mesh.surface + self.blocks[mi].n0
            if ball is not None and spec.adhesion is not None:
                raise InputError(f"contact {spec.slave!r}-{spec.master!r}: a rigid ball takes no adhesion model")
            pair = ContactPair(slave, master, z_wall=spec.z_wall, friction=spec.friction,
                               kappa=spec.kappa, adhesion=spec.adhesion, velocity=spec.velocity,
                               normal_sign=float(spec.normal_sign), nearest=bool(spec.nearest),
                               damping=float(spec.damping), search_depth=float(spec.search_depth))
            pair.ball = ball
            if pair.cohesive:
                # interface temperature of a slave node: mean of its body's elements around it
                blk = self.blocks[si]
                elems = np.arange(blk.e0, blk.e1)
                rows, cols = [], []
                lookup = {int(n): k for k, n in enumerate(slave)}
                for e in elems:
                    for n in self.conn[e]:
                        k = lookup.get(int(n))
                        if k is not None:
                            rows.append(k)
                            cols.append(e)
                m = sp.csr_matrix((np.ones(len(rows)), (rows, cols)), shape=(slave.size, self.n_elem))
                deg = np.asarray(m.sum(axis=1)).ravel()
                pair.temperature_map = sp.diags(1.0 / np.maximum(deg, 1.0)) @ m
            self.contacts.append(pair)

    def _init_state(self):
        self.t = 0.0
        self.step_count = 0
        self.x = self.X.copy()
        self.x_prev = self.X.copy()
        self.v_half = np.zeros_like(self.X)
        for blk in self.blocks:
            self.v_half[blk.n0:blk.n1] = np.asarray(blk.body.velocity, float)
        self.v_half[self.fixed] = 0.0
        self.v_full = self.v_half.copy()
        self.theta = np.empty(self.n_elem)
        for blk in self.blocks:
            self.theta[blk.e0:blk.e1] = blk.body.temperature
            n = blk.e1 - blk.e0
            blk.state = blk.material.init_state(n, blk.body.temperature)
            F = np.zeros((n, 5))
            F[:, 0] = F[:, 3] = F[:, 4] = 1.0
            blk.F_prev = F
            blk.F_new = F.copy()
        self.sigma = np.zeros((self.n_elem, 4))
        self.eps_p = np.zeros(self.n_elem)
        self.plastic_work = np.zeros(self.n_elem)   # J per element, cumulative
        self.strain_rate = np.zeros(self.n_elem)    # equivalent strain rate 1/s
        self.trD = np.zeros(self.n_elem)
        self.dt_elem = np.zeros(self.n_elem)
        self.f = np.zeros((N_FORCE_GROUPS, self.n_nodes, 2))
        self.f_old = np.zeros_like(self.f)
        self.work = np.zeros(N_FORCE_GROUPS)
        self.friction_work = 0.0
        self.heat_node = np.zeros(self.n_nodes)
        self.ke_body = np.zeros(len(self.bodies))
        self.history = {}
        self.outcome_monitor = None
        self.snapshots = []
        self.events = {}
        self._energy_warned = False
        self._hourglass_warned = False
        self._rate_now = False
        self.timers = np.zeros(len(self.blocks) + 3)  # elements; contact; step; materials
        # forces and stable step at t = 0
        self.dt = 0.0
        self._compute_forces(dt=1.0, first=True)
        self.dt0 = self.dt_safety * float(self.dt_elem.min())
        self.dt = self.dt0
        self.f_old[:] = self.f
        self.ke_body[:] = [0.5 * np.sum(self.mass[b.n0:b.n1, None] * self.v_half[b.n0:b.n1] ** 2)
                           for b in self.blocks]
        self.E0 = float(self.ke_body.sum())
        self._record_history(force=True)

    def set_body_state(self, name, *, x, v, state, theta, sigma, eps_p, plastic_work):
        """Put a body's complete state into this (fresh) model: node positions and velocities and,
        per element, the material state, temperature, Cauchy stress, eps_p and plastic work (the
        reference mesh must be the same).  Used to hand a launched particle to its impact.  The
        forces, the half-step velocities and the energy reference E_0 (the kinetic energy) are
        recomputed; the history starts again."""
        blk = self.blocks[self.body_index(name)]
        nn, ne = blk.n1 - blk.n0, blk.e1 - blk.e0
        arrays = {"x": (x, (nn, 2)), "v": (v, (nn, 2)), "theta": (theta, (ne,)), "sigma": (sigma, (ne, 4)),
                  "eps_p": (eps_p, (ne,)), "plastic_work": (plastic_work, (ne,)),
                  "state": (state, (ne, blk.state.shape[1]))}
        for key, (a, shape) in arrays.items():
            if np.shape(a) != shape:
                raise InputError(f"set_body_state({name!r}): {key} has shape {np.shape(a)}, the body needs {shape}")
            if not np.all(np.isfinite(a)):
                raise InputError(f"set_body_state({name!r}): {key} holds NaN/inf")
        ns, es = slice(blk.n0, blk.n1), slice(blk.e0, blk.e1)
        self.x[ns] = x
        self.x_prev[ns] = x
        self.v_full[ns] = v
        self.v_half[ns] = v
        self.v_half[self.fixed] = 0.0
        self.v_full[self.fixed] = 0.0
        blk.state = np.array(state, dtype=float)
        self.theta[es] = theta
        self.sigma[es] = sigma
        self.eps_p[es] = eps_p
        self.plastic_work[es] = plastic_work
        self.f[:] = 0.0
        self._compute_forces(dt=1.0, first=True)
        for b in self.blocks:
            b.F_prev = b.F_new.copy()
        self.dt = self.dt_safety * float(self.dt_elem.min())
        self.f_old[:] = self.f
        a = self.f.sum(axis=0) / self.mass[:, None]
        a[self.fixed] = 0.0
        self.v_half += 0.5 * self.dt * a
        self.ke_body[:] = [0.5 * np.sum(self.mass[b.n0:b.n1, None] * self.v_full[b.n0:b.n1] ** 2) for b in self.blocks]
        self.E0 = float(self.ke_body.sum())
        self.work[:] = 0.0
        self.history = {}
        self._record_history(force=True)

    # ------------------------------------------------------------------ kernels per step
    def _compute_forces(self, dt, first=False):
        """Material updates, element forces (all blocks in one kernel), contact forces and the
        next stable time step, at the current positions."""
        for blk in self.blocks:
            if blk.fused:
                continue
            sl = slice(blk.e0, blk.e1)
            bad = compute_F(self.x, self.conn, blk.elems, self.B0, self.R0c, blk.F_new)
            if bad >= 0:
                self._raise_inverted(blk, bad, "det F <= 0")
            if first:
                continue
            sl0 = slice(blk.e0, blk.e1)
            if np.array_equal(blk.F_new, blk.F_prev) and not self.sigma[sl0].any():
                # a body at rest and stress-free (the launched particle while the membrane's wave is
                # on its way): its update would return exactly its state; skip it
                continue
            site = f"material{blk.index}"
            par = self._use_parallel(site)
            if hasattr(blk.material, "parallel"):
                blk.material.parallel = par
            tm0 = _time.perf_counter()
            try:
                res = blk.material.update(blk.F_prev, blk.F_new, dt, self.theta[sl], blk.state)
            except MaterialPointFailure as exc:
                where = (f"element {blk.e0 + exc.index}" if exc.index >= 0
                         else f"an element in {blk.e0}..{blk.e1 - 1}")
                raise SimulationError(
                    f"material failure in {where} (body {blk.body.name!r}) at t = "
                    f"{self.t * 1e9:.4f} ns (step {self.step_count}): {exc}") from exc
            sig = res.sigma
            if not np.all(np.isfinite(sig)):
                k = int(np.flatnonzero(~np.all(np.isfinite(sig), axis=1))[0])
                raise SimulationError(
                    f"non-finite stress in element {blk.e0 + k} (body {blk.body.name!r}) at "
                    f"t = {self.t * 1e9:.4f} ns (step {self.step_count})")
            tangent = getattr(blk.material, "tangent", None)
            if tangent is not None:
                # a material that stiffens (hyperelastic near locking) reports its tangent moduli:
                # the stable step and the bulk viscosity follow them
                Kt, Gt = tangent
                self.lam_e[sl] = Kt - 2.0 * Gt / 3.0
                self.mu_e[sl] = Gt
                self.wave_speed[sl] = np.sqrt((Kt + 4.0 * Gt / 3.0) / self.rho0[sl])
            Fn = blk.F_new
            J = (Fn[:, 0] * Fn[:, 3] - Fn[:, 1] * Fn[:, 2]) * Fn[:, 4]
            self.plastic_work[sl] += res.dissipation * self.V0[sl] * J
            self.eps_p[sl] = res.eps_p
            self.theta[sl] = res.theta
            blk.state = res.state
            if self.step_count % self.history_every == 0 or self._rate_now:
                self._strain_rate(blk, dt)
            self.sigma[sl] = sig
            blk.F_prev, blk.F_new = blk.F_new, blk.F_prev
            elapsed = _time.perf_counter() - tm0
            self.timers[3 + blk.index] += elapsed
            if self._parallel == "auto":
                self._tuner.record(site, self.step_count, par, elapsed)
        par = self._use_parallel("elements")
        tm0 = _time.perf_counter()
        ef, gf = ((element_forces, gather_forces) if par
                  else (element_forces_serial, gather_forces_serial))
        ef(self.x, self.v_half, self.conn, self.B0, self.R0c, self.gamma, self.hg_k, self.hg_c,
           self.rho0, self.V0, self.wave_speed, self.lam_e, self.mu_e, self.elastic, self.sigma,
           self.bv_lin, self.bv_quad, self.fe, self.dt_elem, self.trD, self.status_e)
        gf(self._inc_ptr, self._inc_idx, self.fe, self.f)
        elapsed = _time.perf_counter() - tm0
        self.timers[0] += elapsed
        if self._parallel == "auto":
            self._tuner.record("elements", self.step_count, par, elapsed)
        if self.status_e.any():
            e = int(np.flatnonzero(self.status_e)[0])
            blk = self.blocks[self.elem_body[e]]
            if self.status_e[e] == STATUS_INVERTED:
                self._raise_inverted(blk, e - blk.e0, "area <= 0")
            raise SimulationError(
                f"non-finite stress/force in element {e} (body {blk.body.name!r}) at t = "
                f"{self.t * 1e9:.4f} ns, step {self.step_count}")
        self.heat_node[:] = 0.0
        self.f[3] = 0.0
        tm0 = _time.perf_counter()
        dt_coh = 1e300
        for pair in self.contacts:
            master = pair.master if pair.master is not None else np.zeros(0, np.int64)
            dt0 = self.dt0 if not first else 1.0
            if pair.ball is not None:
                d, _ = sphere_contact_kernel(self.x, self.x_prev, self.mass, pair.slave, pair.ball[0],
                                             pair.ball[1], pair.kappa, dt0, pair.friction, pair.ut,
                                             pair.gap, pair.fn, pair.ft, self.f[3], self.heat_node,
                                             pair.heat_share, pair.damping)
            elif pair.cohesive:
                d, _, lim, ncl = cohesive_contact_kernel(
                    self.x, self.x_prev, self.mass, pair.slave, master, pair.rigid, pair.z_wall,
                    pair.kappa, dt0, pair.friction, pair.ut, pair.gap, pair.fn, pair.ft, pair.seg,
                    pair.tpar, self.f[3], self.heat_node, pair.heat_share, pair.search_depth, pair.extra_state,
                    pair.adhesion_params, pair.temperature_map @ self.theta,
                    tributary_areas(self.x, pair.slave), dt, self.t, pair.normal_sign, pair.nearest)
                dt_coh = min(dt_coh, lim)
                if ncl and "gc_clamped_first_at_s" not in self.events:
                    self.events["gc_clamped_first_at_s"] = self.t
            else:
                d, _ = contact_kernel(self.x, self.x_prev, self.mass, pair.slave, master,
                                      pair.rigid, pair.z_wall, pair.kappa, dt0, pair.friction,
                                      pair.ut, pair.gap, pair.fn, pair.ft, pair.seg, pair.tpar,
                                      self.f[3], self.heat_node, pair.heat_share, pair.search_depth, pair.normal_sign,
                                      pair.nearest, pair.damping)
            self.friction_work += d
            pair.friction_acc[0] += d
        self.timers[1] += _time.perf_counter() - tm0
        if self.friction_work > 0 and np.any(self.heat_node):
            dq = self._heat_map @ self.heat_node
            self.theta += dq / (self.elem_mass * self.cp)
        dt_e = float(self.dt_elem.min())
        # the cohesive springs add to the node frequencies: omega^2 <= omega_e^2 + omega_c^2
        self.dt = self.dt_safety * (dt_e if dt_coh >= 1e299 else 1.0 / np.sqrt(dt_e ** -2 + dt_coh ** -2))

    def _strain_rate(self, blk, dt):
        """Equivalent strain rate sqrt(2/3 D':D') (1/s) per element from F_prev -> F_new."""
        Fo, Fn = blk.F_prev, blk.F_new
        det = Fn[:, 0] * Fn[:, 3] - Fn[:, 1] * Fn[:, 2]
        i11, i12, i21, i22 = Fn[:, 3] / det, -Fn[:, 1] / det, -Fn[:, 2] / det, Fn[:, 0] / det
        d11, d12, d21, d22 = [(Fn[:, j] - Fo[:, j]) / dt for j in range(4)]
        L11 = d11 * i11 + d12 * i21
        L12 = d11 * i12 + d12 * i22
        L21 = d21 * i11 + d22 * i21
        L22 = d21 * i12 + d22 * i22
        Ltt = (Fn[:, 4] - Fo[:, 4]) / dt / Fn[:, 4]
        D12 = 0.5 * (L12 + L21)
        tr = (L11 + L22 + Ltt) / 3.0
        dev2 = (L11 - tr) ** 2 + (L22 - tr) ** 2 + (Ltt - tr) ** 2 + 2 * D12 ** 2
        self.strain_rate[blk.e0:blk.e1] = np.sqrt(2.0 / 3.0 * dev2)

    def _raise_inverted(self, blk, k, what):
        e = blk.e0 + int(k)
        xe = self.x[self.conn[e]]
        raise MeshInversionError(
            f"mesh inversion: element {e} (body {blk.body.name!r}, local element {k}) at "
            f"t = {self.t * 1e9:.4f} ns, step {self.step_count}: {what}; node coordinates (µm) "
            f"{np.array2string(xe * 1e6, precision=4, separator=', ')}")

    # ------------------------------------------------------------------ time stepping
    def step(self):
        """Advance one central-difference step."""
        tm0 = _time.perf_counter()
        dt = self.dt
        self.x_prev[:] = self.x
        self.x += dt * self.v_half
        self.t += dt
        self.step_count += 1
        self.f_old, self.f = self.f, self.f_old
        self._compute_forces(dt)
        dt_new = self.dt
        bad = advance_velocities(self.x, self.x_prev, self.v_half, self.v_full, self.f,
                                 self.f_old, self.mass, self.fixed, dt, dt_new, self.work,
                                 self.node_body, self.ke_body)
        if bad >= 0:
            raise SimulationError(f"non-finite velocity at node {bad} (body "
                                  f"{self.bodies[self.node_body[bad]].name!r}) at t = "
                                  f"{self.t * 1e9:.4f} ns")
        if self.step_count % self.history_every == 0:
            self._record_history()
        self.timers[2] += _time.perf_counter() - tm0

    def _shorten_step(self, dt_short):
        """Make the next step ``dt_short`` instead of ``self.dt``: the half-step velocity was set for
        the full step, v^{n+1/2} = v^n + dt a^n / 2, so it is corrected to v^n + dt_short a^n / 2
        (without this, every shortened step during contact loses energy)."""
        a = self.f.sum(axis=0) / self.mass[:, None]
        a[self.fixed] = 0.0
        self.v_half -= 0.5 * (self.dt - dt_short) * a
        self.dt = dt_short

    def timing(self) -> dict:
        """Wall time (s) since the model was built: all element kernels (``elements_s``), the
        material updates of each non-elastic body, contact, and whole steps (``step_total_s``)."""
        out = {"elements_s": float(self.timers[0]), "contact_s": float(self.timers[1]),
               "step_total_s": float(self.timers[2])}
        for blk in self.blocks:
            if not blk.fused:
                out[f"{blk.body.name}_material_s"] = float(self.timers[3 + blk.index])
        return out

    def energy(self) -> EnergyAccount:
        """Current energy account (J)."""
        coh_work = coh_stored = coh_phi = 0.0
        for pair in self.contacts:
            if pair.cohesive:
                coh_work += float(pair.extra_state[:, C_WORK].sum())
                coh_stored += float(pair.extra_state[:, C_STORED].sum())
                coh_phi += float(pair.extra_state[:, C_PHI].sum())
        return EnergyAccount(
            kinetic=float(self.ke_body.sum()), internal=float(-self.work[0]),
            plastic=float(self.plastic_work.sum()), frictional=float(self.friction_work),
            hourglass=float(-self.work[1]), bulk_viscosity=float(-self.work[2]),
            contact=float(-self.work[3]), initial=self.E0,
            cohesive_stored=coh_stored, cohesive_dissipated=coh_phi,
            cohesive_law_change=coh_work - coh_stored - coh_phi)

    # ------------------------------------------------------------------ histories
    def _hist(self, key, value):
        self.history.setdefault(key, []).append(float(value))

    def _record_history(self, force=False):
        en = self.energy()
        self._hist("time_s", self.t)
        self._hist("dt_s", self.dt)
        for k, v in en.as_dict().items():
            if k == "balance_error":
                self._hist("energy_balance_error", v)
            elif k != "initial":
                self._hist(f"E_{k}_J", v)
        for blk in self.blocks:
            name = blk.body.name
            m = self.mass[blk.n0:blk.n1]
            vz = np.sum(m * self.v_full[blk.n0:blk.n1, 1]) / m.sum()
            zc = np.sum(m * self.x[blk.n0:blk.n1, 1]) / m.sum()
            self._hist(f"{name}_vcm_z_m_per_s", vz)
            self._hist(f"{name}_zcm_m", zc)
            self._hist(f"{name}_KE_J", self.ke_body[blk.index])
            sl = slice(blk.e0, blk.e1)
            if blk.e1 == blk.e0:         # a rigid body: its motion only
                continue
            if not blk.fused:
                self._hist(f"{name}_max_eps_p", self.eps_p[sl].max())
                self._hist(f"{name}_plastic_J", self.plastic_work[sl].sum())
                self._hist(f"{name}_mean_strain_rate_1_per_s", self.strain_rate[sl].mean())
            self._hist(f"{name}_max_T_K", self.theta[sl].max())
            xs = self.x[blk.n0:blk.n1]
            self._hist(f"{name}_width_m", 2 * xs[:, 0].max())
            self._hist(f"{name}_height_m", xs[:, 1].max() - xs[:, 1].min())
        for i, pair in enumerate(self.contacts):
            fz = float(np.sum(pair.fn * self._normal_z(pair)))
            ftot = float(np.sum(pair.fn))
            self._hist(f"contact{i}_normal_force_N", ftot)
            self._hist(f"contact{i}_force_z_N", fz)
            self._hist(f"contact{i}_n_nodes", np.count_nonzero(pair.fn))
            area = tributary_areas(self.x, pair.slave)
            self._hist(f"contact{i}_radius_m",
                       contact_radius(self.x[pair.slave, 0], pair.fn, area, pair.gap))
            if pair.cohesive:
                cz = pair.extra_state
                bonded = cz[:, C_BOND] == B_BONDED
                holding = OutcomeMonitor.holding_nodes(cz)
                self._hist(f"contact{i}_bonded_nodes", np.count_nonzero(bonded))
                self._hist(f"contact{i}_holding_nodes", np.count_nonzero(holding))
                self._hist(f"contact{i}_failed_nodes", np.count_nonzero(cz[:, C_BOND] == B_FAILED))
                self._hist(f"contact{i}_bonded_area_m2", float(area[holding].sum()))
                self._hist(f"contact{i}_bonded_radius_m",
                           float(self.x[pair.slave[holding], 0].max()) if holding.any() else 0.0)
                self._hist(f"contact{i}_max_damage", float(cz[bonded, C_D].max()) if bonded.any() else 0.0)
                Ts = pair.temperature_map @ self.theta
                self._hist(f"contact{i}_mean_T_s_K", float(Ts[bonded].mean()) if bonded.any() else float("nan"))
                self._hist(f"contact{i}_max_T_s_K", float(Ts[bonded].max()) if bonded.any() else float("nan"))
                self._hist(f"contact{i}_mean_sep_rate_m_per_s",
                           float(cz[bonded, C_RATE].mean()) if bonded.any() else float("nan"))
        self._check_energy(en)

    def _normal_z(self, pair):
        if pair.ball is not None:   # the sphere's outward normal at each slave
            d = self.x[pair.slave] - self.x[pair.ball[0]]
            return d[:, 1] / np.maximum(np.linalg.norm(d, axis=1), 1e-300)
        if pair.rigid:
            return np.ones(pair.slave.size)
        # z-component of the master normal per slave (nearly 1 on a flat substrate)
        seg = np.clip(pair.seg, 0, pair.master.size - 2)
        a = self.x[pair.master[seg]]
        b = self.x[pair.master[seg + 1]]
        e = b - a
        return e[:, 0] / np.maximum(np.linalg.norm(e, axis=1), 1e-300)

    def _check_energy(self, en):
        if (not self._hourglass_warned and en.internal > 0.1 * en.initial
                and en.hourglass > self.hourglass_tolerance * en.internal):
            xe = self.x[self.conn]
            q = np.hypot(np.sum(self.gamma * xe[:, :, 0], 1), np.sum(self.gamma * xe[:, :, 1], 1))
            e = int(np.argmax(q / np.sqrt(self.A0)))
            msg = (f"hourglass energy {en.hourglass / en.internal * 100:.1f} % of the internal "
                   f"energy at t = {self.t * 1e9:.4f} ns (step {self.step_count}); largest "
                   f"hourglass mode in element {e} (body "
                   f"{self.bodies[self.elem_body[e]].name!r}): refine the mesh or raise the "
                   f"hourglass stiffness")
            self._hourglass_warned = True
            self.events["hourglass_warning"] = msg
            warnings.warn(msg, HourglassWarning, stacklevel=3)
        err = en.balance_error
        if abs(err) > self.energy_tolerance and not self._energy_warned:
            e = int(np.argmax(np.abs(self.trD) * self.dt))
            msg = (f"energy balance error {err * 100:.2f} % exceeds {self.energy_tolerance * 100:.1f}"
                   f" % at t = {self.t * 1e9:.4f} ns (step {self.step_count}); largest volumetric "
                   f"strain increment in element {e} (body "
                   f"{self.bodies[self.elem_body[e]].name!r})")
            self._energy_warned = True
            self.events["energy_warning"] = msg
            if self.energy_action == "raise":
                raise SimulationError(msg)
            warnings.warn(msg, EnergyBalanceWarning, stacklevel=3)

    # ------------------------------------------------------------------ snapshots
    def snapshot(self) -> dict:
        """Copy of the current fields (positions, element fields) for pictures and VTK."""
        s = self.sigma
        p = -(s[:, 0] + s[:, 1] + s[:, 3]) / 3.0
        vm = np.sqrt(0.5 * ((s[:, 0] - s[:, 1]) ** 2 + (s[:, 1] - s[:, 3]) ** 2
                            + (s[:, 3] - s[:, 0]) ** 2) + 3 * s[:, 2] ** 2)
        return {"time_s": self.t, "x": self.x.copy(), "v": self.v_full.copy(),
                "eps_p": self.eps_p.copy(), "temperature_K": self.theta.copy(),
                "mises_Pa": vm, "pressure_Pa": p, "strain_rate_1_per_s": self.strain_rate.copy(),
                "sigma_Pa": s.copy()}

    # ------------------------------------------------------------------ run
    def run(self, t_end, progress=False, snapshot_times=(), checkpoint_path=None,
            checkpoint_every_s=60.0, stop_when=None, max_steps=None, wall_time_limit=None):
        """Integrate to ``t_end`` (s).

        Parameters
        ----------
        progress : bool, show a tqdm progress bar in simulated ns
        snapshot_times : times (s) at which :meth:`snapshot` is stored in ``self.snapshots``
        checkpoint_path : file to write a checkpoint to every ``checkpoint_every_s`` wall
            seconds and at the end (see :mod:`impact.checkpoint`)
        stop_when : callable(sim) -> bool, checked at history steps, ends the run early
        max_steps, wall_time_limit : safety limits (the run stops and says so in ``events``)
        """
        if isinstance(stop_when, OutcomeMonitor):
            self.outcome_monitor = stop_when
        t_end = float(t_end)
        if not np.isfinite(t_end) or t_end <= 0:
            raise InputError(f"end time must be positive, got {t_end!r}")
        snaps = sorted(float(s) for s in snapshot_times if s > self.t)
        bar = None
        if progress:
            from tqdm import tqdm  # noqa: PLC0415
            total = round(t_end * 1e9, 3)
            bar = tqdm(total=total, unit="ns", desc="impact",
                       initial=min(round(self.t * 1e9, 3), total),
                       bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} ns [{elapsed}<{remaining}] "
                       "{postfix}")

        def bar_to_now():
            # the bar's position is set from the simulated time, never past its total (summed
            # rounded increments overshot it: "TqdmWarning: clamping frac to range [0, 1]")
            bar.n = min(round(self.t * 1e9, 3), bar.total)

        wall0 = _time.perf_counter()
        last_ckpt = wall0
        steps0 = self.step_count
        try:
            while self.t < t_end * (1 - 1e-12):
                if self.t + self.dt > t_end:
                    self._shorten_step(t_end - self.t)
                self._rate_now = bool(snaps) and self.t + self.dt >= snaps[0] - 1e-15
                self.step()
                while snaps and self.t >= snaps[0] - 1e-15:
                    snaps.pop(0)
                    self.snapshots.append(self.snapshot())
                if self.step_count % self.history_every == 0:
                    if stop_when is not None and stop_when(self):
                        self.events["stopped_early_at_s"] = self.t
                        break
                    now = _time.perf_counter()
                    if bar is not None and self.step_count % (10 * self.history_every) == 0:
                        bar_to_now()
                        bar.set_postfix_str(f"dt={self.dt * 1e12:.2f} ps")  # refreshes
                    if checkpoint_path is not None and now - last_ckpt > checkpoint_every_s:
                        from .checkpoint import save_checkpoint  # noqa: PLC0415
                        save_checkpoint(self, checkpoint_path)
                        last_ckpt = now
                    if wall_time_limit is not None and now - wall0 > wall_time_limit:
                        self.events["wall_time_limit_at_s"] = self.t
                        break
                if max_steps is not None and self.step_count - steps0 >= max_steps:
                    self.events["max_steps_at_s"] = self.t
                    break
        except KeyboardInterrupt:
            # an interrupted run leaves a checkpoint at the last completed step
            if checkpoint_path is not None:
                from .checkpoint import save_checkpoint  # noqa: PLC0415
                save_checkpoint(self, checkpoint_path)
                self.events["interrupted_at_s"] = self.t
            raise
        finally:
            if bar is not None:
                bar_to_now()
                bar.close()
        if self.history["time_s"][-1] != self.t:
            self._record_history()
        self.wall_time_s = self.events.get("wall_time_s", 0.0) + _time.perf_counter() - wall0
        self.events["wall_time_s"] = self.wall_time_s
        if checkpoint_path is not None:
            from .checkpoint import save_checkpoint  # noqa: PLC0415
            save_checkpoint(self, checkpoint_path)
        return self

    # ------------------------------------------------------------------ queries
    def history_arrays(self) -> dict:
        return {k: np.asarray(v) for k, v in self.history.items()}
