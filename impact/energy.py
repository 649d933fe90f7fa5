"""Energy account of the explicit solver.

All energies in J for the full 3-D (2 pi) bodies.  Work of each nodal force group is integrated
with the trapezoidal rule over every step, ``W_g += (f_g^n + f_g^{n+1}) . (x^{n+1} - x^n) / 2``,
which is consistent with central differences; the kinetic energy uses the full-step velocities
``v^n = v^{n-1/2} + dt a^n / 2``.  Balance::

    E_total = KE + E_internal + E_hourglass + E_bulk_viscosity + E_contact  ( = KE_0 )

where E_internal = -W_stress (elastic strain energy + plastic dissipation), E_hourglass,
E_bulk_viscosity and E_contact = -W_contact (penalty energy stored in the contact springs +
frictional dissipation + the cohesive zone's stored and dissipated energy) are the negatives of
the work of the corresponding nodal forces.  The cohesive zone's share is split by its own law
(``impact.cohesive``): the stored energy of each bonded node's springs, the fracture energy
(the damage dissipation of the law, integrated per node) and the work of the law itself while G_c
changes with T_s and the separation rate; the fracture energy therefore contains no bulk-viscosity
or other numerical dissipation.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
from numba import njit

from .cohesive import B_BONDED, C_BOND, C_WORK

__all__ = ["EnergyAccount", "advance_velocities", "N_FORCE_GROUPS", "GROUPS", "IndependentEnergy",
           "independent_energy", "stored_energy_density", "eight_chain_energy", "svk_energy",
           "centroid_F", "full_F"]

GROUPS = ("stress", "hourglass", "bulk_viscosity", "contact")
N_FORCE_GROUPS = len(GROUPS)


@dataclass
class EnergyAccount:
    """Energies in J at one instant."""

    kinetic: float = 0.0
    internal: float = 0.0
    plastic: float = 0.0
    frictional: float = 0.0
    hourglass: float = 0.0
    bulk_viscosity: float = 0.0
    contact: float = 0.0          # penalty springs + friction + cohesive zone (work of the contact forces)
    initial: float = 0.0
    cohesive_stored: float = 0.0       # elastic energy of the bonded cohesive springs
    cohesive_dissipated: float = 0.0   # fracture (damage) energy, from the law (impact.cohesive)
    cohesive_law_change: float = 0.0   # work of a G_c that changes while elastic (impact.cohesive)

    @property
    def elastic(self) -> float:
        """Recoverable strain energy (internal minus plastic dissipation), J."""
        return self.internal - self.plastic

    @property
    def contact_stored(self) -> float:
        """Energy stored in the penalty/stick springs, J (contact work minus friction and minus
        the cohesive zone's stored and dissipated energy)."""
        return (self.contact - self.frictional - self.cohesive_stored - self.cohesive_dissipated
                - self.cohesive_law_change)

    @property
    def total(self) -> float:
        return self.kinetic + self.internal + self.hourglass + self.bulk_viscosity + self.contact

    @property
    def balance_error(self) -> float:
        """(E_total - E_0) / E_0 (-); E_0 is the initial kinetic energy."""
        return (self.total - self.initial) / self.initial if self.initial > 0 else 0.0

    def as_dict(self) -> dict:
        d = asdict(self)
        d.update(elastic=self.elastic, contact_stored=self.contact_stored, total=self.total,
                 balance_error=self.balance_error)
        return d


@njit(cache=True)
def advance_velocities(x, x_prev, v_half, v_full, f, f_old, mass, fixed, dt_old, dt_new, work,
                       node_body, ke_body):
    """Central-difference velocity update and energy integrals.

    Parameters
    ----------
    x, x_prev : (nn, 2) positions at t^{n+1} and t^n (m)
    v_half : (nn, 2) v^{n+1/2} on entry, v^{n+3/2} on exit (m/s)
    v_full : (nn, 2) output v^{n+1}
    f, f_old : (G, nn, 2) nodal force groups at t^{n+1} and t^n (N)
    mass : (nn,) lumped masses (kg);  fixed : (nn, 2) bool
    dt_old, dt_new : t^{n+1} - t^n and t^{n+2} - t^{n+1} (s)
    work : (G,) accumulated work of each force group (J), updated
    node_body, ke_body : body of each node and output kinetic energy per body (J)

    Returns
    -------
    int : first node with a non-finite velocity, or -1
    """
    ng = f.shape[0]
    nn = x.shape[0]
    bad = -1
    for b in range(ke_body.shape[0]):
        ke_body[b] = 0.0
    for i in range(nn):
        dxr = x[i, 0] - x_prev[i, 0]
        dxz = x[i, 1] - x_prev[i, 1]
        fr = 0.0
        fz = 0.0
        for g in range(ng):
            work[g] += 0.5 * ((f_old[g, i, 0] + f[g, i, 0]) * dxr + (f_old[g, i, 1] + f[g, i, 1]) * dxz)
            fr += f[g, i, 0]
            fz += f[g, i, 1]
        ar = 0.0 if fixed[i, 0] else fr / mass[i]
        az = 0.0 if fixed[i, 1] else fz / mass[i]
        vr = v_half[i, 0] + 0.5 * dt_old * ar
        vz = v_half[i, 1] + 0.5 * dt_old * az
        if fixed[i, 0]:
            vr = 0.0
        if fixed[i, 1]:
            vz = 0.0
        v_full[i, 0] = vr
        v_full[i, 1] = vz
        ke_body[node_body[i]] += 0.5 * mass[i] * (vr * vr + vz * vz)
        nvr = 0.0 if fixed[i, 0] else v_half[i, 0] + 0.5 * (dt_old + dt_new) * ar
        nvz = 0.0 if fixed[i, 1] else v_half[i, 1] + 0.5 * (dt_old + dt_new) * az
        if bad < 0 and not (np.isfinite(nvr) and np.isfinite(nvz)):
            bad = i
        v_half[i, 0] = nvr
        v_half[i, 1] = nvz
    return bad


# ----------------------------------------------------------------------------- independent check
# The balance above integrates the work of the nodal forces, so it closes for any stress the
# elements return: it cannot see a wrong stress.  The functions below compute the energy from
# the fields alone (positions, full-step velocities, material state) with the materials' stored
# energy functions, which are independent of the stress code: a stress that is not the derivative
# of the stored energy makes this second balance fail.

def _inverse_langevin(x):
    """Inverse Langevin function y = L^-1(x) for 0 < x < 1 (NumPy, independent of bcpmat):
    Cohen's Pade start, then Newton on L(y) = x (L concave: converges to round-off in <= 8)."""
    x = np.asarray(x, dtype=float)
    y = x * (3.0 - x * x) / (1.0 - x * x)
    for _ in range(12):
        small = y < 0.05
        ys = np.where(small, 1.0, y)
        y2 = y * y
        L = np.where(small, y * (1 / 3 + y2 * (-1 / 45 + y2 * (2 / 945 + y2 * (-1 / 4725)))),
                     1.0 / np.tanh(ys) - 1.0 / ys)
        dL = np.where(small, 1 / 3 + y2 * (-1 / 15 + y2 * (2 / 189 + y2 * (-1 / 675))),
                      1.0 / ys ** 2 - 1.0 / np.sinh(np.minimum(ys, 700.0)) ** 2)
        step = (L - x) / dL
        y = y - step
        if np.all(np.abs(step) <= 1e-15 * np.abs(y)):
            break
    return y


def _chain_energy(x):
    """g(x) = x beta + ln(beta / sinh beta), beta = L^-1(x): the integral of L^-1 (dg/dx = beta)."""
    b = _inverse_langevin(x)
    # ln sinh b = b + ln(1 - exp(-2b)) - ln 2, stable for small and large b
    return x * b + np.log(b) - b - np.log(-np.expm1(-2.0 * b)) + np.log(2.0)


def eight_chain_energy(F, mu, lambda_L, kappa):
    """Stored energy per reference volume (J/m^3) of an eight-chain network (paper eqs. 4/5)
    for full deformation gradients F (N, 3, 3):

        W = 3 mu lambda_L / L^-1(1/lambda_L) [g(lam / lambda_L) - g(1 / lambda_L)]
            + kappa / 2 (J - 1)^2,
        g(x) = x beta + ln(beta / sinh beta), beta = L^-1(x),  lam = sqrt(tr b* / 3),
        b* = J^(-2/3) F F^T.

    dW/dlam = 3 mu L^-1(lam/lambda_L) / L^-1(1/lambda_L), so the Kirchhoff stress
    2 dW/dI1* dev(b*) = mu / lam L^-1(lam/lambda_L) / L^-1(1/lambda_L) dev(b*) is eq. 4/5's (with
    the pressure kappa (J - 1)); mu is the small-strain shear modulus of the network."""
    F = np.asarray(F, dtype=float)
    J = np.linalg.det(F)
    I1 = np.einsum("nij,nij->n", F, F) * J ** (-2.0 / 3.0)
    lam = np.sqrt(I1 / 3.0)
    x0 = 1.0 / lambda_L
    c = 3.0 * mu * lambda_L / _inverse_langevin(np.array([x0]))[0]
    return c * (_chain_energy(lam / lambda_L) - _chain_energy(np.array([x0]))[0]) \
        + 0.5 * kappa * (J - 1.0) ** 2


def svk_energy(F, lam, mu):
    """St Venant-Kirchhoff stored energy lam/2 (tr E)^2 + mu E:E per reference volume (J/m^3),
    E = (F^T F - I)/2, for full deformation gradients F (N, 3, 3)."""
    F = np.asarray(F, dtype=float)
    E = 0.5 * (np.einsum("nki,nkj->nij", F, F) - np.eye(3))
    trE = np.einsum("nii->n", E)
    return 0.5 * lam * trE ** 2 + mu * np.einsum("nij,nij->n", E, E)


def full_F(F5):
    """(N, 5) compact axisymmetric [F_rr, F_rz, F_zr, F_zz, F_tt] -> (N, 3, 3), order (r, z, t)."""
    F5 = np.asarray(F5, dtype=float)
    F = np.zeros((F5.shape[0], 3, 3))
    F[:, 0, 0], F[:, 0, 1], F[:, 1, 0], F[:, 1, 1], F[:, 2, 2] = F5.T
    return F


def centroid_F(X, x, conn, B0):
    """Compact F5 at the element centroids from the nodal positions (NumPy, independent of the
    element kernels): F_ij = sum_I x_iI dN_I/dX_j (B0, reference), F_tt = r_c / R_c."""
    xe = x[conn]                                  # (ne, 4, 2)
    F5 = np.empty((conn.shape[0], 5))
    F5[:, 0] = np.einsum("ei,ei->e", xe[:, :, 0], B0[:, 0])
    F5[:, 1] = np.einsum("ei,ei->e", xe[:, :, 0], B0[:, 1])
    F5[:, 2] = np.einsum("ei,ei->e", xe[:, :, 1], B0[:, 0])
    F5[:, 3] = np.einsum("ei,ei->e", xe[:, :, 1], B0[:, 1])
    F5[:, 4] = xe[:, :, 0].mean(1) / X[conn][:, :, 0].mean(1)
    return F5


def stored_energy_density(material, F5, state):
    """Recoverable (elastic) energy per reference volume (J/m^3) of ``material`` at the compact
    deformation gradients F5 (N, 5) with its state rows ``state`` (N, n_state).

    * ``LinearElastic`` (and anything with ``lam``/``mu`` and ``fused``): :func:`svk_energy`;
    * ``BCPMaterial`` (base model, no effects): network N on F plus network I on
      Fe = F Fp^-1 (:func:`eight_chain_energy`), Fp from the state columns ``Fp_11`` .. ``Fp_33``
      (``bcpmat.material.STATE_NAMES``), moduli from the material's ``params``.

    Other materials raise ``TypeError`` (no stored-energy function is implemented for them)."""
    F = full_F(F5)
    params = getattr(material, "params", None)
    if params is not None and hasattr(params, "values"):
        if getattr(params, "effects", None):
            raise TypeError(f"no stored-energy function for bcpmat effects "
                            f"({', '.join(e['name'] for e in params.effects)})")
        from bcpmat.material import STATE_NAMES  # noqa: PLC0415
        v = params.values
        cols = [STATE_NAMES.index(f"Fp_{i}{j}") for i in (1, 2, 3) for j in (1, 2, 3)]
        Fp = np.asarray(state)[:, cols].reshape(-1, 3, 3)
        Fe = F @ np.linalg.inv(Fp)
        return (eight_chain_energy(F, v["mu_N"], v["lambda_L_N"], v["kappa_N"])
                + eight_chain_energy(Fe, v["mu_I"], v["lambda_L_I"], v["kappa_I"]))
    if getattr(material, "fused", False) and hasattr(material, "lam") and hasattr(material, "mu"):
        return svk_energy(F, material.lam, material.mu)
    raise TypeError(f"no stored-energy function for material "
                    f"{getattr(material, 'name', type(material).__name__)!r}")


@dataclass
class IndependentEnergy:
    """Energies in J from the fields (see :func:`independent_energy`)."""

    kinetic: float
    elastic: float
    plastic: float
    frictional: float
    hourglass: float
    bulk_viscosity: float
    contact_stored: float
    initial: float
    elastic_by_body: dict

    @property
    def total(self) -> float:
        return (self.kinetic + self.elastic + self.plastic + self.frictional + self.hourglass
                + self.bulk_viscosity + self.contact_stored)

    @property
    def closure_error(self) -> float:
        """(E_total - E_0) / E_0 (-)."""
        return (self.total - self.initial) / self.initial

    def as_dict(self) -> dict:
        d = asdict(self)
        d.update(total=self.total, closure_error=self.closure_error)
        return d


def independent_energy(sim, materials=None) -> IndependentEnergy:
    """Energy of a :class:`~impact.solver.Simulation` from its current fields, independent of
    the work integrals of :class:`EnergyAccount`:

    * kinetic: lumped masses (rho0 V0 / 4 per node, from the materials' densities) and the
      full-step velocities ``sim.v_full``;
    * elastic: :func:`stored_energy_density` of each element's centroid F (:func:`centroid_F`,
      from the positions) and state, times its reference volume;
    * plastic: ``sim.plastic_work`` (the material kernels' dissipation, accumulated);
    * frictional: ``sim.friction_work`` (the contact kernel's mu f_n |slip|);
    * hourglass: stiffness form k (q_r^2 + q_z^2) / 2 with q = gamma . x; with viscous hourglass
      control its dissipation (not a field) is added from the solver's work integral;
    * bulk viscosity: the solver's work integral (a dissipation, not a field);
    * contact stored: the penalty and stick springs of the touching slaves,
      (k_n g^2 + f_t^2 / k_n) / 2 with k_n = f_n / (-g);

    against the initial kinetic energy ``sim.E0``.  ``materials`` ({body name: material})
    evaluates the stored energy of a body with another material than the run (negative
    controls: a wrong stress must show up as a closure error)."""
    materials = materials or {}
    mass = np.zeros(sim.n_nodes)
    rho = np.empty(sim.n_elem)
    for blk in sim.blocks:
        rho[blk.e0:blk.e1] = blk.material.rho
    np.add.at(mass, sim.conn, (0.25 * rho * sim.V0)[:, None])
    ke = 0.5 * float(np.sum(mass[:, None] * sim.v_full ** 2))
    F5 = centroid_F(sim.X, sim.x, sim.conn, sim.B0)
    by_body = {}
    for blk in sim.blocks:
        mat = materials.get(blk.body.name, blk.material)
        sl = slice(blk.e0, blk.e1)
        w = stored_energy_density(mat, F5[sl], blk.state)
        by_body[blk.body.name] = float(np.sum(w * sim.V0[sl]))
    q = np.einsum("ei,eid->ed", sim.gamma, sim.x[sim.conn])
    hg = 0.5 * float(np.sum(sim.hg_k * np.sum(q ** 2, axis=1)))
    if np.any(sim.hg_c > 0):
        # viscous hourglass work = total hourglass work - stored part (not a field)
        hg = float(-sim.work[1])
    cs = 0.0
    for pair in sim.contacts:
        on = (pair.fn > 0) & (pair.gap < 0)
        if np.any(on):
            fn, g, ft = pair.fn[on], -pair.gap[on], pair.ft[on]
            stick = ft ** 2 * g / fn
            if pair.cohesive:   # a bonded node's shear is its cohesive spring, counted below
                stick = np.where(pair.extra_state[on, C_BOND] == B_BONDED, 0.0, stick)
            cs += 0.5 * float(np.sum(fn * g + stick))
        if pair.cohesive:
            # cohesive springs (a field: (1-D) K delta^2 A / 2) and the fracture energy dissipated
            cs += float(np.sum(pair.extra_state[:, C_WORK]))
    return IndependentEnergy(kinetic=ke, elastic=sum(by_body.values()),
                             plastic=float(sim.plastic_work.sum()),
                             frictional=float(sim.friction_work), hourglass=hg,
                             bulk_viscosity=float(-sim.work[2]), contact_stored=cs,
                             initial=float(sim.E0), elastic_by_body=by_body)
