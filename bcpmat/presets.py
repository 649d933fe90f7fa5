"""Named parameter presets."""
from __future__ import annotations

from bcpmat.params import MaterialParameters
from bcpmat.errors import UnknownNameError

__all__ = ["table2", "PRESETS", "get_preset"]


def table2() -> MaterialParameters:
    """PS-b-PDMS, paper Table 2 (two-network model calibrated from LIPIT impacts).

    Values of Table 2 in SI units: mu_I = 1148 MPa, lambda_L_I = 4.59, kappa_I = 2845 MPa,
    mu_N = 4.2 MPa, lambda_L_N = 2.8, kappa_N = 246 MPa, tau_hat = 15.43 MPa, m = 5.29,
    f1 = 6e-5, e1 = 0.13, f2 = 2.2, e2 = 2.8, q = -0.62, theta0 = 293 K (eq. 9).

    **Assumptions** (the paper does not give them for the particle): rho = 1000 kg/m^3,
    cp = 1350 J/(kg K), beta = 0.9 (Taylor-Quinney, within the 0.8-1 the paper cites), reference
    flow rate 1 1/s (eq. 6), and the floor f_theta_min = 0.01 of the temperature factor.
    """
    MPa = 1e6
    return MaterialParameters(
        "PS-b-PDMS, paper Table 2",
        {
            "mu_I": 1148 * MPa, "lambda_L_I": 4.59, "kappa_I": 2845 * MPa,
            "mu_N": 4.2 * MPa, "lambda_L_N": 2.8, "kappa_N": 246 * MPa,
            "tau_hat": 15.43 * MPa, "m": 5.29,
            "f1": 6e-5, "e1": 0.13, "f2": 2.2, "e2": 2.8,
            "q": -0.62, "theta0": 293.0, "f_theta_min": 0.01,
            "rho": 1000.0, "cp": 1350.0, "beta": 0.9, "gdot0": 1.0,
        },
        notes="Table 2 of the paper. rho, cp and beta are assumptions (not given in the paper).",
    )


PRESETS = {"table2": table2}


def get_preset(name: str) -> MaterialParameters:
    if name not in PRESETS:
        raise UnknownNameError(f"unknown preset {name!r}; available: {', '.join(PRESETS)}")
    return PRESETS[name]()
