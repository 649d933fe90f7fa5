"""Impact outcome measures from a finished :class:`~impact.solver.Simulation`.

* coefficient of restitution e = v_r / v_i (paper eq. 22) from the particle centre-of-mass
  velocity after separation,
* contact diameter D_c (maximum over the impact, paper Fig. 18),
* deformation ratio R_D = 1 - H/W (eq. 21) of the particle at the end,
* maximum equivalent plastic strain and temperature, average strain rate of the particle (the
  arithmetic mean over its integration points, as in paper Fig. 9), plastic and frictional
  dissipation, contact time and peak contact force.
"""
from __future__ import annotations

import numpy as np

__all__ = ["impact_summary"]


def impact_summary(sim, body: str | None = None, contact: int = 0) -> dict:
    """Summary dict (SI units, JSON-able) for the impacting body (default: the first body)."""
    h = sim.history_arrays()
    blk = sim.blocks[0] if body is None else sim.blocks[sim.body_index(body)]
    name = blk.body.name
    t = h["time_s"]
    v_i = -float(np.asarray(blk.body.velocity)[1])
    vz = h[f"{name}_vcm_z_m_per_s"]
    fn = h.get(f"contact{contact}_normal_force_N", np.zeros_like(t))
    holding = h.get(f"contact{contact}_holding_nodes", np.zeros_like(t))
    touching = (fn > 0) | (holding > 0)     # in contact, or held by a bond in tension
    out = {"body": name, "impact_velocity_m_per_s": v_i, "end_time_s": float(t[-1]),
           "steps": int(sim.step_count)}
    if touching.any():
        first = int(np.argmax(touching))
        last = int(len(touching) - 1 - np.argmax(touching[::-1]))
        separated = bool(not touching[-1] and vz[-1] > 0)
        out.update(contact_start_s=float(t[first]), contact_end_s=float(t[last]) if separated
                   else None, contact_time_s=float(t[last] - t[first]) if separated else None,
                   peak_contact_force_N=float(fn.max()),
                   time_of_peak_force_s=float(t[int(np.argmax(fn))]))
        dc = h[f"contact{contact}_radius_m"] * 2
        out["contact_diameter_m"] = float(dc.max())
    else:
        separated = False
        out.update(contact_start_s=None, contact_end_s=None, contact_time_s=None,
                   peak_contact_force_N=0.0, contact_diameter_m=0.0)
    v_r = float(vz[-1])
    out["separated"] = separated
    out["rebound_velocity_m_per_s"] = v_r
    out["coefficient_of_restitution"] = v_r / v_i if v_i > 0 else None
    D0 = 2 * float(blk.body.mesh.nodes[:, 0].max())
    W = float(h[f"{name}_width_m"][-1])
    H = float(h[f"{name}_height_m"][-1])
    out.update(initial_width_m=D0, final_width_m=W, final_height_m=H,
               deformation_ratio=1.0 - H / W)
    if "contact_diameter_m" in out:
        out["contact_diameter_over_Dp"] = out["contact_diameter_m"] / D0
    sl = slice(blk.e0, blk.e1)
    out["max_eps_p"] = float(sim.eps_p[sl].max())
    out["max_eps_p_history"] = float(np.max(h.get(f"{name}_max_eps_p", [0.0])))
    out["max_temperature_K"] = float(np.max(h[f"{name}_max_T_K"]))
    out["final_max_temperature_K"] = float(sim.theta[sl].max())
    rate = h.get(f"{name}_mean_strain_rate_1_per_s")
    if rate is not None and touching.any():
        during = touching
        out["mean_strain_rate_during_contact_1_per_s"] = float(rate[during].mean())
        out["peak_mean_strain_rate_1_per_s"] = float(rate.max())
    en = sim.energy()
    out["plastic_dissipation_J"] = float(sim.plastic_work[sl].sum())
    out["frictional_dissipation_J"] = en.frictional
    out["energy"] = en.as_dict()
    out["max_abs_energy_balance_error"] = float(np.max(np.abs(h["energy_balance_error"])))
    out["wall_time_s"] = float(getattr(sim, "wall_time_s", 0.0))
    out["events"] = dict(sim.events)
    adh = _adhesion_summary(sim, h, contact)
    monitor = getattr(sim, "outcome_monitor", None)
    outcome = monitor.outcome if monitor is not None else None
    if outcome is None and monitor is None:   # a fixed-time run: the state at its end
        outcome = "rebound" if separated else ("bonded" if adh.get("bonded_nodes_end", 0) > 0 else "undecided")
    elif outcome is None:                     # the monitor did not settle before the cap
        outcome = "undecided"
    out.update(outcome=outcome, bonded=outcome == "bonded",
               settled_at_s=None if monitor is None else monitor.settled_at_s,
               outcome_criterion=None if monitor is None else monitor.criterion())
    out.update(adh)
    return out


def _latch_conditions(cz, latched) -> dict:
    """Area-weighted interface temperature T_s and separation rate at which the nodes' G_c were
    decided (latched): the (T_s, delta_dot) of eq. 19 for this impact."""
    from .cohesive import C_AREA, C_RLATCH, C_TLATCH  # noqa: PLC0415
    if not latched.any():
        return {"T_s_K": None, "sep_rate_m_per_s": None, "T_s_range_K": None, "sep_rate_range_m_per_s": None}
    w = cz[latched, C_AREA]
    T, r = cz[latched, C_TLATCH], cz[latched, C_RLATCH]
    return {"T_s_K": float(np.average(T, weights=w)), "sep_rate_m_per_s": float(np.average(r, weights=w)),
            "T_s_range_K": [float(T.min()), float(T.max())], "sep_rate_range_m_per_s": [float(r.min()), float(r.max())]}


def _adhesion_summary(sim, h, contact) -> dict:
    """Outcome of a run with a cohesive zone: bonded or not, the bonded area fraction, the
    interface temperature T_s and separation rate histories, the fracture energy, G_c clamping."""
    if contact >= len(sim.contacts) or not sim.contacts[contact].cohesive:
        return {}
    from .cohesive import C_CLAMP, C_GC, C_LATCH, C_REG  # noqa: PLC0415
    from .outcome import OutcomeMonitor  # noqa: PLC0415
    pair = sim.contacts[contact]
    cz = pair.extra_state
    key = f"contact{contact}_"
    holding = OutcomeMonitor.holding_nodes(cz)
    area_hist = h[key + "bonded_area_m2"]
    max_area = float(area_hist.max()) if area_hist.size else 0.0
    latched = cz[:, C_LATCH] > 0
    en = sim.energy()
    out = {
        "adhesion_model": pair.adhesion.name,
        "bonded_nodes_end": int(np.count_nonzero(holding)),
        "bonded_area_end_m2": float(area_hist[-1]) if area_hist.size else 0.0,
        "bonded_area_max_m2": max_area,
        "bonded_area_fraction": float(area_hist[-1] / max_area) if max_area > 0 else 0.0,
        "cohesive_dissipation_J": en.cohesive_dissipated,
        "cohesive_stored_J": en.cohesive_stored,
        "gc_latched_J_per_m2": {"mean": float(cz[latched, C_GC].mean()) if latched.any() else None,
                                "min": float(cz[latched, C_GC].min()) if latched.any() else None,
                                "max": float(cz[latched, C_GC].max()) if latched.any() else None,
                                "nodes": int(np.count_nonzero(latched)),
                                "region_III_nodes": int(np.count_nonzero(latched & (cz[:, C_REG] == 1)))},
        "interface_at_latch": _latch_conditions(cz, latched),
        "gc_clamped_evaluations": int(cz[:, C_CLAMP].sum()),
        "gc_clamped_nodes": int(np.count_nonzero(cz[:, C_CLAMP] > 0)),
        "interface_history": {k: h[key + k].tolist() for k in
                              ("bonded_nodes", "holding_nodes", "failed_nodes", "bonded_area_m2", "mean_T_s_K",
                               "max_T_s_K", "mean_sep_rate_m_per_s", "max_damage")},
    }
    out["interface_history"]["time_s"] = h["time_s"].tolist()
    return out
