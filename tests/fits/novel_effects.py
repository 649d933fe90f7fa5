"""A generator-only effect outside the diagnostics' catalogue (``in_catalogue=False``), for the
``unexplained`` verdict test: network damage, mu_N exp(-D eps_p^2)."""
import math

import numba as nb

from bcpmat.effects import Effect, EffectParameter, register_effect


@nb.njit(cache=True)
def _network_damage(p, theta, eps_p, pressure, gdot, d_eff, theta_init):
    return math.exp(-p[0] * eps_p * eps_p)


register_effect(Effect("test_network_damage", "modulus_N", _network_damage,
                       (EffectParameter("D_test", 0.0, 0.0, 5.0, "-", "damage rate of the network modulus"),),
                       doc="test generator only, not in the catalogue: mu_N exp(-D eps_p^2)",
                       identifiable_from="large-strain hardening", in_catalogue=False))
