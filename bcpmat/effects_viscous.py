"""Built-in ``viscous_network`` effect: a third, purely viscous network in parallel with I and N.

``sigma_V = 2 eta dev(D)``, ``eta = eta_V (d_eff / 1e3 1/s)^(n_V - 1)`` (power-law fluid; Newtonian
for n_V = 1; eta_V is the viscosity at 1e3 1/s).  It adds rate-dependent stress that grows with the
rate of deformation itself (not through yield), vanishes in relaxation holds, and dissipates
``sigma_V : D`` (heating with the same Taylor-Quinney beta, eq. 11).  Null: eta_V = 0.

Physics: the viscous (Maxwell-like) networks of Bergström-Boyce type models and the rate-dependent
"third network" of three-network models for thermoplastics (Bergström & Bischoff 2010); here in
its stiff-spring limit, so no extra state is needed.  In explicit FE a large eta lowers the stable
time step (h^2 rho / eta): the impact solver's step does not include it yet.
"""
from __future__ import annotations

import numba as nb

from bcpmat.effects import Effect, EffectParameter, register_effect

__all__ = []


@nb.njit(cache=True)
def _viscous_network(p, theta, eps_p, pressure, gdot, d_eff, theta_init):
    d = max(d_eff, 1e-12)
    return p[0] * (d / 1e3) ** (p[1] - 1.0)


register_effect(Effect(
    name="viscous_network",
    kind="viscous_stress",
    hook=_viscous_network,
    parameters=(
        # typical 2e3 Pa s: 3 eta rate = 12 MPa at 2e3 1/s in uniaxial compression (~20 % of Table 2's flow stress)
        EffectParameter("eta_V", 0.0, 0.0, 1e5, "Pa s", "viscosity of the third network at 1e3 1/s", typical=2e3),
        EffectParameter("n_V", 1.0, 0.2, 1.5, "-", "rate exponent of the viscous stress (1: Newtonian)"),
    ),
    doc=__doc__,
    identifiable_from="several rates including Hopkinson-bar rates (the stress it adds grows with the "
                      "rate itself), or a relaxation hold (it vanishes at rest); n_V needs >= 2 high rates",
    needs_rate=True,
    switch=("eta_V",),
))
