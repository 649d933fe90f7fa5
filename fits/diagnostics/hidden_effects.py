"""Effects used only to *generate* benchmark data (``fits.hidden``): alternative functional forms of
catalogue effects and one effect that is not in the catalogue.  Loaded like a user's effects file
(``bcpmat.load_effects_file``); ``in_catalogue=False`` keeps them out of the catalogue, so the
diagnostics never test the generating form itself.
"""
import math

import numba as nb

from bcpmat.effects import Effect, EffectParameter, register_effect

@nb.njit(cache=True)
def _pressure_exp(p, theta, eps_p, pressure, gdot, d_eff, theta_init):
    # exponential instead of linear pressure dependence of the flow resistance
    return math.exp(p[0] * pressure / 1e8)


@nb.njit(cache=True)
def _network_power(p, theta, eps_p, pressure, gdot, d_eff, theta_init):
    # mu_N ~ (theta/293)^a instead of the catalogue's linear entropic scaling
    return (theta / 293.0) ** p[0]


@nb.njit(cache=True)
def _second_step(p, theta, eps_p, pressure, gdot, d_eff, theta_init):
    # a step-like (saturating) second process instead of the catalogue's log-linear one
    x = gdot / 10.0 ** p[1]
    return 1.0 + p[0] * x * x / (1.0 + x * x)


@nb.njit(cache=True)
def _network_damage(p, theta, eps_p, pressure, gdot, d_eff, theta_init):
    # not in the catalogue: network damage (chain scission) lowering mu_N with plastic strain
    return math.exp(-p[0] * eps_p * eps_p)


register_effect(Effect("hidden_pressure_exp", "flow_factor", _pressure_exp,
                       (EffectParameter("b_pexp", 0.0, 0.0, 3.0, "1/(100 MPa)", "exponential pressure sensitivity"),),
                       doc="generator only: exp(b p / 100 MPa) flow factor", identifiable_from="tension + compression", in_catalogue=False))
register_effect(Effect("hidden_network_power", "modulus_N", _network_power,
                       (EffectParameter("a_Npow", 0.0, 0.0, 3.0, "-", "exponent of mu_N ~ theta^a"),),
                       doc="generator only: mu_N (theta/293)^a", identifiable_from="two temperatures, large strain", in_catalogue=False))
register_effect(Effect("hidden_second_step", "flow_factor", _second_step,
                       (EffectParameter("a_step", 0.0, 0.0, 1.0, "-", "height of the step"),
                        EffectParameter("log10_gdot_step", 2.5, 0.0, 6.0, "log10(1/s)", "step rate")),
                       doc="generator only: step-like second flow process", identifiable_from="several high rates", in_catalogue=False))
register_effect(Effect("hidden_network_damage", "modulus_N", _network_damage,
                       (EffectParameter("D_net", 0.0, 0.0, 5.0, "-", "damage rate of the network modulus"),),
                       doc="generator only, not in the catalogue: mu_N exp(-D eps_p^2)",
                       identifiable_from="large-strain hardening at several rates", in_catalogue=False))
