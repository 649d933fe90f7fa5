"""The alpha-LIPIT launch (paper sections 3.1, 4, 5.1, Table 1, Figs. 4b, 10-15): a PDMS membrane
pushed by a rigid ball accelerates the particle resting on it, and deforms it before it flies.

Set-up (axisymmetric, the same solver and kernels as the impact): the membrane (Table 1: 80 µm
thick, 1000 µm wide, Arruda-Boyce mu 2.5 MPa, kappa 100 MPa, lambda_L 1.28, rho 970 kg/m^3) lies in
z in [0, 80 µm] with its front face z = 0 towards -z; the particle rests against the front face from
below; the rigid ball (R = 100 µm; the paper replaces the gold ablation by it) hits the back face
from above with velocity V_b.  The compressive wave crosses the membrane, the front face bulges,
wraps around the particle and throws it along -z (towards a substrate below, the orientation of
``impact.models.particle_impact``).  Particle-membrane contact: two passes (particle nodes against
the membrane's front face and the front face's nodes against the particle's surface: the membrane
wraps around the particle), Coulomb friction with frictional heating (eq. 20, shared equally),
normal damping at critical (``impact.contact``); ball-membrane contact: frictionless (the paper
says nothing of it).

Timelines (paper Fig. 10): ``t_ex`` from the ball's first contact, ``t_ac`` from the moment the
particle starts to accelerate (its velocity first exceeds 1 % of the terminal velocity: the wave
has reached the front face and pushes it), separation = the last particle-membrane contact.  The launch ends when the particle has left the membrane for
``separated_for_s`` and its centre-of-mass velocity has settled (``LaunchMonitor``); the membrane
is then dropped and the particle's state handed to the impact (``impact_after_launch``).

``find_ball_velocity`` finds the V_b that gives a wanted terminal velocity by root finding (each
evaluation a launch).
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from bcpmat.errors import BcpError, InputError

from .defaults import DEFAULT_FRICTION
from .element import compute_F
from .hyperelastic import pdms_table1
from .mesh import membrane_mesh, sphere_mesh
from .models import _check_velocity, _spec, make_material
from .solver import Body, ContactSpec, HourglassControl, RigidBall, Simulation

__all__ = ["LaunchError", "LaunchMonitor", "launch_model", "run_launch", "launch_summary", "find_ball_velocity",
           "impact_after_launch", "BALL_DENSITY", "DEFAULT_LAUNCH_MAX_TIME_NS"]

#: density of the rigid ball [kg/m^3]: the paper does not give its mass; steel's (an assumption:
#: the ball outweighs the membrane region it pushes by orders of magnitude, so V_b barely changes)
BALL_DENSITY = 7800.0

#: cap of one launch (ns): the Table 1 pad's particle leaves 250-450 ns after the ball's first contact
DEFAULT_LAUNCH_MAX_TIME_NS = 800.0


class LaunchError(BcpError, RuntimeError):
    """A launch cannot give what was asked (the message names what and where)."""


def launch_model(ball_velocity, *, diameter=16.4e-6, divisions=60, material="table2", membrane=None,
                 membrane_radius=500e-6, membrane_thickness=80e-6, ball_radius=100e-6, ball_density=BALL_DENSITY,
                 friction=DEFAULT_FRICTION, ball_friction=0.0, contact_damping=1.0, temperature=293.0, fine_width_factor=1.5,
                 membrane_growth=1.15, membrane_max_size=8e-6, membrane_max_depth_size=None, hourglass=None, membrane_hourglass=0.15, kappa=0.5, dt_safety=0.9, history_every=10,
                 gap_factor=0.01) -> Simulation:
    """The launch model at ball velocity ``ball_velocity`` [m/s] (see the module docstring).

    ``membrane``: an :class:`impact.hyperelastic.ArrudaBoyce` (default Table 1 PDMS, Abaqus form);
    ``membrane_hourglass``: its Flanagan-Belytschko stiffness coefficient (or (stiffness, viscous)),
    0.15: with the particle's 0.05 the nearly incompressible PDMS wrapping around the particle
    develops hourglass zig-zags that tangle its fine cells at >= 400 m/s (docs/impact.md).
    The particle mesh is the impact's (``divisions`` across D_p), the membrane is graded from the
    particle's element size at its front face near the axis."""
    vb = _check_velocity(ball_velocity)
    D = float(diameter)
    if not (math.isfinite(D) and D > 0):
        raise InputError(f"particle diameter must be positive, got {diameter!r}")
    for name, v in (("membrane radius", membrane_radius), ("membrane thickness", membrane_thickness),
                    ("ball radius", ball_radius), ("ball density", ball_density)):
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise InputError(f"{name} must be a positive number, got {v!r}")
    if D >= membrane_radius:
        raise InputError(f"the particle (D_p = {D * 1e6:.4g} µm) is larger than the membrane (radius "
                         f"{membrane_radius * 1e6:.4g} µm): a launch needs a membrane much wider than the particle")
    if D >= membrane_thickness:
        raise InputError(f"the particle (D_p = {D * 1e6:.4g} µm) is thicker than the membrane "
                         f"({membrane_thickness * 1e6:.4g} µm)")
    if isinstance(hourglass, (list, tuple)):
        hourglass = HourglassControl(*hourglass)
    h = D / divisions
    mat = make_material(material)
    mem = membrane if membrane is not None else pdms_table1()
    particle = sphere_mesh(D, divisions, center_z=-(0.5 * D + gap_factor * h))
    pad = membrane_mesh(h, radius=membrane_radius, thickness=membrane_thickness,
                        fine_width=fine_width_factor * D, fine_depth=0.25 * D, growth=membrane_growth,
                        max_size=membrane_max_size, max_depth_size=membrane_max_depth_size)
    # the second contact pass's slaves: the front face away from the axis, where the membrane wraps
    # around the particle's side (on the axis the particle's pole against the face is the first
    # pass's; a second pass there puts the point force of an axis node on the pole element)
    front = pad.surface
    pad.info["surfaces"]["front_wrap"] = front[pad.nodes[front, 0] >= 0.25 * D]
    mass = ball_density * 4.0 / 3.0 * math.pi * ball_radius ** 3
    ball = RigidBall("ball", ball_radius, mass, membrane_thickness + ball_radius + gap_factor * h, -vb)
    bodies = [Body("particle", particle, mat, temperature=temperature),
              Body("membrane", pad, mem, temperature=temperature,
                   hourglass=HourglassControl(*membrane_hourglass) if isinstance(membrane_hourglass, (list, tuple))
                   else HourglassControl(float(membrane_hourglass))), ball]
    # a slave "behind" its nearest master segment by more than a quarter element is on the far
    # side of a fold of the wrapping membrane, not in contact (it would be thrown through)
    depth = 0.25 * h
    contacts = [ContactSpec("particle", "membrane", friction=friction, kappa=kappa, normal_sign=-1.0, nearest=True,
                            damping=contact_damping, search_depth=depth),
                ContactSpec("membrane", "ball", friction=ball_friction, kappa=kappa, slave_surface="back",
                            damping=contact_damping),
                # second pass: the membrane's front-face nodes against the particle's surface (the
                # membrane wraps around the particle; one pass would let its nodes pass through), off
                # the axis (above); frictionless: the friction (and its heat) is the first pass's
                ContactSpec("membrane", "particle", friction=0.0, kappa=kappa, normal_sign=-1.0, nearest=True,
                            damping=contact_damping, slave_surface="front_wrap", search_depth=depth)]
    config = {"model": "launch", "ball_velocity": vb, "diameter": D, "divisions": divisions,
              "material": _spec(material), "membrane": {"mu": mem.mu, "kappa": mem.kappa, "lambda_L": mem.lambda_L,
                                                        "rho": mem.rho, "form": mem.form},
              "membrane_radius": membrane_radius, "membrane_thickness": membrane_thickness,
              "ball_radius": ball_radius, "ball_density": ball_density, "ball_mass_kg": mass, "friction": friction,
              "ball_friction": ball_friction, "contact_damping": contact_damping, "temperature": temperature, "fine_width_factor": fine_width_factor,
              "membrane_growth": membrane_growth, "membrane_max_size": membrane_max_size, "membrane_max_depth_size": membrane_max_depth_size, "membrane_hourglass": membrane_hourglass, "kappa": kappa, "dt_safety": dt_safety,
              "history_every": history_every, "gap_factor": gap_factor}
    return Simulation(bodies, contacts, hourglass=hourglass or HourglassControl(), dt_safety=dt_safety,
                      history_every=history_every, config=config)


@dataclass
class LaunchMonitor:
    """Stop a launch once the particle has left the membrane for ``separated_for_s`` (30 ns) and its
    centre-of-mass velocity changed by less than ``settle_fraction`` (0.5 %) over that time, having
    reached at least ``min_fraction`` of the ball velocity (a contact that flickers while the wave
    front arrives is not a launch), with the membrane's front face under the particle falling behind it
    (its mean velocity under the particle slower than the particle's, so it cannot catch up)."""

    separated_for_s: float = 30e-9
    settle_fraction: float = 0.005
    min_fraction: float = 0.05
    t_ball: float | None = None            #: first ball contact (t_ex = 0)
    t_accel: float | None = None           #: first particle contact force (t_ac = 0)
    t_separation: float | None = None      #: last particle contact
    settled_at_s: float | None = None
    _since: float | None = field(default=None, repr=False)
    _v_since: float | None = field(default=None, repr=False)

    @staticmethod
    def _face_velocity(sim):
        face = sim.contacts[0].master
        blk = sim.blocks[sim.body_index("particle")]
        radius = float(sim.x[blk.n0:blk.n1, 0].max())
        near = face[sim.x[face, 0] <= radius]
        if near.size == 0:
            near = face[:1]
        m = sim.mass[near]
        return float(np.sum(m * sim.v_full[near, 1]) / np.sum(m))

    def __call__(self, sim) -> bool:
        h = sim.history
        t = h["time_s"][-1]
        if self.t_ball is None and h["contact1_normal_force_N"][-1] > 0:
            self.t_ball = t
        fp = h["contact0_normal_force_N"][-1] + h["contact2_normal_force_N"][-1]
        vz = h["particle_vcm_z_m_per_s"][-1]
        if fp > 0:
            if self.t_accel is None:
                self.t_accel = t
            self.t_separation = t
            self._since = None
            return False
        vb = abs(h["ball_vcm_z_m_per_s"][0])
        # the membrane's front face under the particle must fall behind it (no catching up): its
        # mass-weighted axial velocity over r < D_p/2 (single nodes there ring after separation)
        vf = self._face_velocity(sim)
        if self.t_accel is None or vz >= 0 or -vz < self.min_fraction * vb or vf < vz:
            self._since = None
            return False
        if self._since is None:
            self._since, self._v_since = t, vz
            return False
        if t - self._since >= self.separated_for_s:
            if abs(vz - self._v_since) <= self.settle_fraction * abs(vz):
                self.settled_at_s = t
                return True
            self._since, self._v_since = t, vz
        return False


def run_launch(sim, max_time_ns=None, monitor=None, progress=False, snapshot_times=(), checkpoint_path=None):
    """Run the launch until the particle flies (``LaunchMonitor``) or ``max_time_ns``; returns the monitor."""
    monitor = monitor or LaunchMonitor()
    max_time_ns = DEFAULT_LAUNCH_MAX_TIME_NS if max_time_ns is None else max_time_ns
    sim.run(max_time_ns * 1e-9, progress=progress, snapshot_times=snapshot_times, stop_when=monitor,
            checkpoint_path=checkpoint_path)
    sim.launch_monitor = monitor
    return monitor


def _particle_shape(sim, body="particle"):
    blk = sim.blocks[sim.body_index(body)]
    xs = sim.x[blk.n0:blk.n1]
    W = 2.0 * xs[:, 0].max()
    H = xs[:, 1].max() - xs[:, 1].min()
    return W, H


def launch_summary(sim, monitor=None) -> dict:
    """Outcome of a launch: terminal velocity, ball velocity, R_D (eq. 21) at the end, the timelines,
    acceleration and velocity histories (Fig. 15a/c), max eps_p and temperature, plastic and
    frictional dissipation at separation."""
    monitor = monitor or getattr(sim, "launch_monitor", None)
    h = sim.history_arrays()
    t = h["time_s"]
    vz = h["particle_vcm_z_m_per_s"]
    blk = sim.blocks[sim.body_index("particle")]
    sl = slice(blk.e0, blk.e1)
    W, H = _particle_shape(sim)
    acc = np.gradient(-vz, t) if t.size > 2 else np.zeros_like(t)
    t_sep = monitor.t_separation if monitor else None
    # t_ac = 0 (paper Fig. 10): the particle starts to accelerate, i.e. its velocity first exceeds
    # 1 % of the terminal one (the first contact force flickers while the membrane's front face
    # creeps towards it ahead of the wave: reported separately)
    moving = np.flatnonzero(-vz > 0.01 * max(-vz[-1], 1e-30))
    t_ac = float(t[moving[0]]) if moving.size and monitor is not None and monitor.t_accel is not None else None
    i_sep = int(np.searchsorted(t, t_sep)) if t_sep is not None else len(t) - 1
    i_sep = min(i_sep, len(t) - 1)
    particle_pairs = (sim.contacts[0], sim.contacts[2])   # both passes of the particle-membrane contact
    out = {"ball_velocity_m_per_s": float(sim.config["ball_velocity"]),
           "terminal_velocity_m_per_s": float(-vz[-1]),
           "separated": bool(monitor is not None and monitor.settled_at_s is not None),
           "deformation_ratio": 1.0 - H / W, "particle_height_m": H, "particle_width_m": W,
           "t_ball_contact_s": None if monitor is None else monitor.t_ball,
           "t_first_particle_contact_s": None if monitor is None else monitor.t_accel,
           "t_acceleration_start_s": t_ac,
           "t_separation_s": t_sep,
           "launch_duration_s": (t_sep - t_ac) if t_sep is not None and t_ac is not None else None,
           "wave_transit_s": (t_ac - monitor.t_ball) if t_ac is not None and monitor.t_ball is not None else None,
           "max_eps_p": float(np.max(h["particle_max_eps_p"])), "max_temperature_K": float(np.max(h["particle_max_T_K"])),
           "max_temperature_rise_K": float(np.max(h["particle_max_T_K"]) - blk.body.temperature),
           "plastic_dissipation_at_separation_J": float(h["particle_plastic_J"][i_sep]),
           # kinetic energy of the particle's motion relative to its centre of mass (its ringing):
           # what the free flight could relax before the impact (docs/impact.md "Launch")
           "internal_kinetic_J": float(h["particle_KE_J"][-1] - 0.5 * float(sim.mass[blk.n0:blk.n1].sum()) * vz[-1] ** 2),
           "plastic_dissipation_J": float(sim.plastic_work[sl].sum()),
           "frictional_dissipation_J": float(sum(p.friction_acc[0] for p in particle_pairs)),
           "peak_acceleration_m_per_s2": float(acc.max()), "peak_acceleration_g": float(acc.max() / 9.8),
           "end_time_s": float(t[-1]), "steps": int(sim.step_count),
           "max_abs_energy_balance_error": float(np.max(np.abs(h["energy_balance_error"]))),
           "energy": sim.energy().as_dict(), "wall_time_s": float(getattr(sim, "wall_time_s", 0.0)),
           "timing_s": sim.timing(), "events": dict(sim.events),
           "history": {"time_s": t.tolist(), "velocity_m_per_s": (-vz).tolist(), "acceleration_m_per_s2": acc.tolist(),
                       "plastic_J": h["particle_plastic_J"].tolist(), "kinetic_J": h["particle_KE_J"].tolist(),
                       "max_eps_p": h["particle_max_eps_p"].tolist(), "max_T_K": h["particle_max_T_K"].tolist(),
                       "ball_velocity_m_per_s": (-h["ball_vcm_z_m_per_s"]).tolist()},
           "model": sim.config}
    return out


def find_ball_velocity(target, *, tol=0.005, bracket=(0.1, 10.0), max_evals=12, max_time_ns=None, progress=None,
                       guess=None, snapshot_every_ns=None, **model):
    """The ball velocity whose launch gives the terminal velocity ``target`` [m/s] within ``tol``
    (relative), from the first guess ``guess`` (default V_b = 2/3 target: v_terminal ~ 1.5 V_b for
    the Table 1 pad): secant steps until the target is bracketed, then regula falsi on the narrowest
    sign change, kept off its ends (it converges even where v_terminal(V_b) is not monotone), all
    within ``bracket`` x target.  ``snapshot_every_ns``: field snapshots of every launch at that
    interval.  Returns (V_b, summary, simulation).  Raises :class:`LaunchError` naming every launch
    tried when the target cannot be reached within the bracket, when v_terminal jumps across it
    (no V_b gives it within ``tol``) or after ``max_evals`` launches."""
    v_t = _check_velocity(target)
    say = progress or (lambda *a: None)
    max_time_ns = DEFAULT_LAUNCH_MAX_TIME_NS if max_time_ns is None else max_time_ns
    cache = {}

    def launch(vb):
        sim = launch_model(vb, **model)
        snaps = (np.arange(snapshot_every_ns, max_time_ns + 1e-9, snapshot_every_ns) * 1e-9
                 if snapshot_every_ns else ())
        mon = run_launch(sim, max_time_ns, snapshot_times=snaps)
        s = launch_summary(sim, mon)
        if not s["separated"]:
            raise LaunchError(f"ball velocity {vb:.4g} m/s: the particle had not left the membrane after "
                              f"{max_time_ns:g} ns (raise max_time_ns)")
        cache[vb] = (s, sim)
        say(f"  ball {vb:8.3f} m/s -> particle {s['terminal_velocity_m_per_s']:8.3f} m/s "
            f"(R_D {s['deformation_ratio']:.3f}, {s['wall_time_s']:.1f} s)")
        return s["terminal_velocity_m_per_s"] - v_t

    lo_lim, hi_lim = bracket[0] * v_t, bracket[1] * v_t

    def tried():
        return ", ".join(f"{x:.5g} -> {f + v_t:.5g}" for x, f in sorted(pts))

    pts, widths = [], []
    x = min(max(float(guess) if guess is not None else 2.0 * v_t / 3.0, lo_lim), hi_lim)
    while len(pts) < max_evals:
        pts.append((x, launch(x)))
        best = min(pts, key=lambda p: abs(p[1]))
        if abs(best[1]) <= tol * v_t:
            s, sim = cache[best[0]]
            return best[0], s, sim
        srt = sorted(pts)
        brackets = [(a, b) for a, b in zip(srt, srt[1:]) if a[1] * b[1] < 0]
        if brackets:
            # the narrowest sign change: regula falsi, safeguarded towards the middle
            (a, fa), (b, fb) = min(brackets, key=lambda ab: ab[1][0] - ab[0][0])
            if b - a <= 1e-3 * b:
                raise LaunchError(
                    f"terminal velocity {v_t:g} m/s: the terminal velocity jumps from {fa + v_t:.4g} to "
                    f"{fb + v_t:.4g} m/s between ball velocities {a:.5g} and {b:.5g} m/s (the bulging membrane hits "
                    f"the particle a second time or not), so no ball velocity gives it within {tol:.1%} "
                    f"(tried: {tried()})")
            if widths and b - a > 0.5 * widths[-1]:
                x = 0.5 * (a + b)   # regula falsi stalls on one side (a kink or a jump): bisect
            else:
                x = a - fa * (b - a) / (fb - fa)
                x = min(max(x, a + 0.1 * (b - a)), b - 0.1 * (b - a))
            widths.append(b - a)
        else:
            # no sign change yet: secant through the last two points (v_t is nearly proportional to
            # V_b), or the proportional step from one point
            (xa, fa), (xb, fb) = (pts[-2], pts[-1]) if len(pts) > 1 else ((0.0, -v_t), pts[-1])
            x = xb - fb * (xb - xa) / (fb - fa) if fb != fa else xb * (1.5 if fb < 0 else 0.67)
            if x <= lo_lim * (1 - 1e-9) or x >= hi_lim * (1 + 1e-9):
                if (fb < 0 and xb >= hi_lim * (1 - 1e-9)) or (fb > 0 and xb <= lo_lim * (1 + 1e-9)):
                    raise LaunchError(f"terminal velocity {v_t:g} m/s cannot be reached with a ball velocity in "
                                      f"[{lo_lim:.4g}, {hi_lim:.4g}] m/s (tried: {tried()})")
                x = min(max(x, lo_lim), hi_lim)
    best = min(pts, key=lambda p: abs(p[1]))
    raise LaunchError(f"terminal velocity {v_t:g} m/s not reached within {tol:.1%} after {max_evals} launches "
                      f"(closest: ball {best[0]:.4g} m/s -> {best[1] + v_t:.4g} m/s; tried: {tried()})")


def impact_after_launch(launch_sim, *, substrate=None, adhesion=None, friction=DEFAULT_FRICTION, gap_factor=0.01,
                        substrate_size=(500e-6, 500e-6), **impact_kw) -> Simulation:
    """The impact of the launched particle: its full state at the end of the launch (positions,
    velocities, stresses, every kernel state variable incl. Fp, eps_p, temperature, plastic work) in a
    :func:`impact.models.particle_impact` model on the substrate, translated rigidly along the axis so
    that its lowest point is ``gap_factor`` elements above the substrate (the free flight, docs).  The
    membrane is dropped."""
    from .models import particle_impact  # noqa: PLC0415
    cfg = launch_sim.config
    blk = launch_sim.blocks[launch_sim.body_index("particle")]
    h = blk.body.mesh.size
    x = launch_sim.x[blk.n0:blk.n1].copy()
    v = launch_sim.v_full[blk.n0:blk.n1].copy()
    v_cm = float(np.sum(launch_sim.mass[blk.n0:blk.n1] * v[:, 1]) / launch_sim.mass[blk.n0:blk.n1].sum())
    if v_cm >= 0:
        raise LaunchError(f"the particle moves away from the substrate side (v_z = {v_cm:.4g} m/s): launch not finished")
    sim = particle_impact(-v_cm, diameter=cfg["diameter"], divisions=cfg["divisions"], material=cfg["material"]
                          if not isinstance(cfg["material"], dict) or cfg["material"].get("kind") != "object"
                          else blk.material, substrate=substrate, friction=friction, substrate_size=substrate_size,
                          temperature=blk.body.temperature, gap_factor=gap_factor, adhesion=adhesion, **impact_kw)
    x[:, 1] += gap_factor * h - x[:, 1].min()
    sl = slice(blk.e0, blk.e1)
    sim.set_body_state("particle", x=x, v=v, state=blk.state, theta=launch_sim.theta[sl],
                       sigma=launch_sim.sigma[sl], eps_p=launch_sim.eps_p[sl],
                       plastic_work=launch_sim.plastic_work[sl])
    sim.config = dict(sim.config, launch={k: cfg[k] for k in cfg if k != "model"})
    sim.events["launch_plastic_work_J"] = float(launch_sim.plastic_work[sl].sum())
    return sim
