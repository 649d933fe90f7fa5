"""Ready-made impact models: the paper's particle on a substrate (section 4, Table 1) and the
verification problems (Hertz sphere, elastic bar, copper Taylor bar)."""
from __future__ import annotations

import numpy as np

from bcpmat.errors import InputError

from .defaults import DEFAULT_FRICTION
from .materials import JohnsonCook, LinearElastic, ofhc_copper, silicon_table1
from .mesh import cylinder_mesh, sphere_mesh, substrate_mesh
from .solver import Body, ContactSpec, HourglassControl, Simulation

__all__ = [
    "particle_impact",
    "sphere_on_wall",
    "bar_on_wall",
    "taylor_bar",
    "make_material",
    "make_adhesion",
    "from_config",
    "DEFAULT_FRICTION",
]



def _check_velocity(velocity):
    v = float(velocity)
    if not np.isfinite(v) or v <= 0:
        raise InputError(f"impact velocity must be a positive number of m/s, got {velocity!r}")
    return v


def make_material(spec):
    """Material from a spec: an impact/bcpmat material object, ``"table2"`` (bcpmat preset),
    ``"stand-in"`` (a Johnson-Cook polymer-like stand-in used before bcpmat exists), a path to a
    bcpmat JSON parameter file, or a dict ``{"kind": "johnson_cook"|"linear_elastic", ...}``."""
    if spec is None or (isinstance(spec, str) and spec.lower() in ("table2", "bcp")):
        from .materials import BCPMaterial  # noqa: PLC0415
        return BCPMaterial(None)
    if isinstance(spec, str) and spec == "stand-in":
        return JohnsonCook(E=3.0e9, nu=0.35, rho=1000.0, A=40e6, B=60e6, n=0.5, C=0.05, m=1.0,
                           T_melt=500.0, T_room=293.0, cp=1350.0, beta=0.9,
                           name="polymer stand-in (JC)")
    if isinstance(spec, dict):
        d = dict(spec)
        kind = d.pop("kind")
        if kind == "johnson_cook":
            return JohnsonCook(**d)
        if kind == "linear_elastic":
            return LinearElastic(**d)
        raise InputError(f"unknown material kind {kind!r}")
    if isinstance(spec, str):
        from .materials import BCPMaterial  # noqa: PLC0415
        return BCPMaterial(spec)
    return spec


def make_adhesion(spec):
    """Adhesion model from a spec: None, an :class:`~impact.cohesive.AdhesionModel`, its dict
    (``to_dict``), a preset name (``"table3"``) or the path of an adhesion JSON file."""
    from .cohesive import PRESETS, AdhesionModel  # noqa: PLC0415
    if spec is None or isinstance(spec, AdhesionModel):
        return spec
    if isinstance(spec, dict):
        return AdhesionModel.from_dict(spec)
    if isinstance(spec, str) and spec in PRESETS:
        return PRESETS[spec]()
    return AdhesionModel.from_json(spec)


def _spec(material):
    """JSON-able spec of a material argument (objects cannot be rebuilt from a config)."""
    if isinstance(material, (str, dict, type(None))):
        return material
    if hasattr(material, "__fspath__"):
        return str(material)
    return {"kind": "object", "name": getattr(material, "name", type(material).__name__)}


def from_config(config: dict) -> Simulation:
    """Rebuild a model from ``Simulation.config`` (checkpoint resume)."""
    cfg = dict(config)
    kind = cfg.pop("model", None)
    if kind != "particle_impact":
        raise InputError(f"cannot rebuild model kind {kind!r} from its config; pass a builder")
    for key in ("material", "substrate"):
        spec = cfg.get(key)
        if isinstance(spec, dict) and spec.get("kind") == "object":
            raise InputError(f"the {key} was a Python object ({spec.get('name')}); pass a "
                             "builder to resume()")
    cfg["substrate_size"] = tuple(cfg.get("substrate_size", (500e-6, 500e-6)))
    return particle_impact(**cfg)


def particle_impact(velocity, diameter=16.4e-6, divisions=60, material="table2",
                    substrate=None, friction=DEFAULT_FRICTION, substrate_size=(500e-6, 500e-6),
                    fine_width_factor=1.0, fine_depth_factor=0.4, growth=1.15,
                    temperature=293.0, gap_factor=0.01, hourglass=None, kappa=0.5,
                    dt_safety=0.9, history_every=10, energy_tolerance=0.05,
                    energy_action="warn", adhesion=None) -> Simulation:
    """Spherical particle (diameter D_p, ``divisions`` elements across) hitting the elastic
    substrate (Table 1 silicon, 500 x 500 µm, graded, matched size D_p/divisions at the contact)
    at ``velocity`` (m/s, along -z).  The particle starts ``gap_factor`` element sizes above it.

    ``material`` and ``substrate`` are specs for :func:`make_material`; the particle material
    defaults to the bcpmat Table 2 preset.  ``adhesion``: an :class:`impact.cohesive.AdhesionModel`,
    the path of an adhesion JSON file, a preset name (``"table3"``) or None (frictional contact
    only).  Returns a ready :class:`Simulation`; its ``config`` rebuilds it (checkpoint resume).
    """
    v = _check_velocity(velocity)
    if isinstance(hourglass, (list, tuple)):
        hourglass = HourglassControl(*hourglass)
    D = float(diameter)
    if not np.isfinite(D) or D <= 0:
        raise InputError(f"particle diameter must be positive, got {diameter!r}")
    config = {"model": "particle_impact", "velocity": v, "diameter": D, "divisions": divisions,
              "material": _spec(material), "substrate": _spec(substrate),
              "friction": friction, "substrate_size": list(substrate_size),
              "fine_width_factor": fine_width_factor, "fine_depth_factor": fine_depth_factor,
              "growth": growth, "temperature": temperature, "gap_factor": gap_factor,
              "kappa": kappa, "dt_safety": dt_safety,
              "hourglass": None if hourglass is None else [hourglass.stiffness,
                                                           hourglass.viscous], "history_every": history_every,
              "energy_tolerance": energy_tolerance, "energy_action": energy_action}
    adh = make_adhesion(adhesion)
    config["adhesion"] = None if adh is None else adh.to_dict()
    mat = make_material(material)
    sub = silicon_table1() if substrate is None else make_material(substrate)
    h = D / divisions
    sphere = sphere_mesh(D, divisions, center_z=0.5 * D + gap_factor * h)
    block = substrate_mesh(h, width=substrate_size[0], height=substrate_size[1],
                           fine_width=fine_width_factor * D, fine_depth=fine_depth_factor * D,
                           growth=growth)
    bodies = [Body("particle", sphere, mat, velocity=(0.0, -v), temperature=temperature),
              Body("substrate", block, sub, temperature=temperature)]
    contacts = [ContactSpec("particle", "substrate", friction=friction, kappa=kappa, adhesion=adh,
                            velocity=v)]
    return Simulation(bodies, contacts, hourglass=hourglass or HourglassControl(),
                      dt_safety=dt_safety, history_every=history_every,
                      energy_tolerance=energy_tolerance, energy_action=energy_action,
                      config=config)


def sphere_on_wall(velocity, diameter, divisions, material, friction=0.0, gap_factor=1e-3,
                   **kw) -> Simulation:
    """Sphere hitting a rigid plane z = 0 (Hertz verification)."""
    v = _check_velocity(velocity)
    h = diameter / divisions
    m = sphere_mesh(diameter, divisions, center_z=0.5 * diameter + gap_factor * h)
    return Simulation([Body("particle", m, material, velocity=(0.0, -v))],
                      [ContactSpec("particle", None, z_wall=0.0, friction=friction)], **kw)


def bar_on_wall(velocity, length, radius, n_r, n_z, material, friction=0.0, **kw) -> Simulation:
    """Solid cylinder hitting a rigid plane z = 0 with its end face (bar and Taylor tests)."""
    v = _check_velocity(velocity)
    m = cylinder_mesh(radius, length, n_r, n_z, z0=1e-6 * length / n_z)
    return Simulation([Body("bar", m, material, velocity=(0.0, -v),
                            temperature=getattr(material, "T_room", 293.0))],
                      [ContactSpec("bar", None, z_wall=0.0, friction=friction)], **kw)


def taylor_bar(velocity, n_r=8, n_z=50, material: JohnsonCook | None = None,
               length=23.47e-3, diameter=7.62e-3, friction=0.0, **kw) -> Simulation:
    """Wilkins-Guinan copper Taylor bar (L0 = 23.47 mm, D0 = 7.62 mm) on a rigid, frictionless
    wall with Johnson-Cook OFHC copper by default."""
    return bar_on_wall(velocity, length, 0.5 * diameter, n_r, n_z, material or ofhc_copper(),
                       friction=friction, **kw)
