"""A user-defined effect, written outside the library: crazing-like softening in tension.

Glassy polymers (PMMA, PS) craze under hydrostatic tension: the flow resistance in tension falls
below the compressive one, and increasingly so as the tensile pressure grows (Kramer 1983; Sternstein
& Ongchin 1969).  Here the flow resistance is divided by (1 + a_cz max(-p, 0)/10 MPa), p = -tr(sigma)/3:
compression is untouched, tension is softened.  Null a_cz = 0.

This file follows the bcpmat hook protocol (docs/extending.md) and the diagnostics protocol
(docs/diagnostics.md, "User-defined effects"): an Effect with null values, bounds, a typical
magnitude (the secant step of the score test), a physics doc and ``identifiable_from``.
"""
import numba

from bcpmat.effects import Effect, EffectParameter, register_effect

@numba.njit(cache=True)
def _crazing(p, theta, eps_p, pressure, gdot, d_eff, theta_init):
    return 1.0 / (1.0 + p[0] * max(-pressure, 0.0) / 1e7)


register_effect(Effect(
    name="tension_crazing", kind="flow_factor", hook=_crazing,
    parameters=(EffectParameter("a_cz", 0.0, 0.0, 3.0, "1/(10 MPa)",
                                "relative drop of the flow resistance per 10 MPa of hydrostatic tension",
                                typical=0.3),),
    doc="Crazing-like softening of the flow resistance under hydrostatic tension (Kramer 1983; "
        "Sternstein & Ongchin 1969). Null a_cz = 0.",
    identifiable_from="tension and compression tests at the same rate and temperature",
))
