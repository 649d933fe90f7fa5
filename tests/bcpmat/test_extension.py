"""The extension point: an effect written in a user's own file runs compiled in the kernel."""
import textwrap

import numpy as np
import pytest

import bcpmat
from bcpmat import drivers

USER_FILE = '''
import numba
from bcpmat.effects import Effect, EffectParameter, register_effect

DIAGNOSTICS_CATALOGUE = False  # protocol-test effects: keep them out of the diagnostics catalogue

@numba.njit(cache=True)
def scale_flow(p, theta, eps_p, pressure, gdot, d_eff, theta_init):
    return p[0]

@numba.njit(cache=True)
def scale_network(p, theta, eps_p, pressure, gdot, d_eff, theta_init):
    return p[0]

@numba.njit(cache=True)
def constant_offset(p, theta, eps_p, pressure, gdot, d_eff, theta_init):
    return p[0]

@numba.njit(cache=True)
def constant_heat(p, theta, eps_p, pressure, gdot, d_eff, theta_init):
    return p[0]

P = lambda n, null, lo, hi: (EffectParameter(n, null, lo, hi, "-", "test"),)
register_effect(Effect("t_flow", "flow_factor", scale_flow, P("c_flow", 1.0, 0.1, 10.0)))
register_effect(Effect("t_netN", "modulus_N", scale_network, P("c_netN", 1.0, 0.1, 10.0)))
register_effect(Effect("t_heat", "heat", constant_heat, P("c_heat", 0.0, 0.0, 1e9)))
register_effect(Effect("t_offset", "flow_offset", constant_offset, P("c_offset", 0.0, 0.0, 1e8)))
'''


@pytest.fixture(scope="module")
def user_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("user") / "my_effects.py"
    path.write_text(textwrap.dedent(USER_FILE))
    bcpmat.load_effects_file(path)
    return path


def _curve(params, **kw):
    return drivers.uniaxial_stress(bcpmat.Material(params), 1e3, 0.6, n_steps=300, **kw)


def test_user_flow_factor_equals_scaled_tau_hat(table2, user_file):
    a = _curve(table2.with_effect("t_flow", file=str(user_file), c_flow=1.7))
    b = _curve(table2.replace(tau_hat=1.7 * table2.tau_hat))
    assert np.allclose(a["true_stress_MPa"], b["true_stress_MPa"], rtol=1e-9, atol=1e-9)
    assert np.allclose(a["temperature_K"], b["temperature_K"], rtol=1e-12)


def test_user_flow_offset_raises_the_flow_stress_by_sqrt_3_2_of_it(table2, user_file):
    """kind ``flow_offset``: eq. 6 driven by tau - D.  In steady uniaxial flow at the same plastic strain
    and rate, network I's deviatoric norm tau rises by D, i.e. the axial stress by sqrt(3/2) D (network N
    unchanged); isothermal, 1e-3 1/s, D = 2 MPa, strains 0.3-0.6: within 0.3 % (measured 0.04-0.07 %).  Before
    yield the offset only delays the flow."""
    D = 2e6
    kw = dict(thermal="isothermal", n_steps=2000)
    a = drivers.uniaxial_stress(bcpmat.Material(table2.with_effect("t_offset", file=str(user_file), c_offset=D)),
                                1e-3, 0.6, **kw)
    b = drivers.uniaxial_stress(bcpmat.Material(table2), 1e-3, 0.6, **kw)
    late = a["true_strain_mag"].to_numpy() > 0.3
    gain = (a["true_stress_MPa_mag"] - b["true_stress_MPa_mag"]).to_numpy()[late] * 1e6 / (np.sqrt(1.5) * D)
    assert np.all(np.abs(gain - 1.0) < 3e-3), (gain.min(), gain.max())
    # the offset only delays the flow: never below the baseline, the same at the first increment
    assert np.all(a["true_stress_MPa_mag"].to_numpy() >= b["true_stress_MPa_mag"].to_numpy() - 1e-9)
    assert a["true_stress_MPa"].iloc[1] == pytest.approx(b["true_stress_MPa"].iloc[1], rel=1e-4)


def test_user_network_factor_equals_scaled_mu_N(table2, user_file):
    a = _curve(table2.with_effect("t_netN", file=str(user_file), c_netN=3.0))
    b = _curve(table2.replace(mu_N=3.0 * table2.mu_N))
    assert np.allclose(a["true_stress_MPa"], b["true_stress_MPa"], rtol=1e-9, atol=1e-9)


def test_user_heat_term_adds_its_rate(table2, user_file):
    rate_K_per_s = 2e4
    a = _curve(table2.with_effect("t_heat", file=str(user_file), c_heat=rate_K_per_s))
    b = _curve(table2)
    extra = a["temperature_K"] - b["temperature_K"]
    # extra heating ~ rate * t (slightly less: hotter -> softer -> less plastic work)
    t_end = a["time_s"].iloc[-1]
    assert extra.iloc[-1] == pytest.approx(rate_K_per_s * t_end, rel=0.05)
    assert extra.iloc[-1] < rate_K_per_s * t_end


def test_null_values_give_back_the_baseline(table2, user_file):
    p = (table2.with_effect("t_flow", file=str(user_file)).with_effect("t_netN", file=str(user_file))
         .with_effect("t_heat", file=str(user_file)))
    assert np.allclose(_curve(p)["true_stress_MPa"], _curve(table2)["true_stress_MPa"], rtol=1e-12, atol=1e-12)


def test_parameter_file_with_user_effect_round_trips(table2, user_file, tmp_path):
    p = table2.with_effect("t_flow", file=str(user_file), c_flow=2.0)
    back = bcpmat.MaterialParameters.from_json(p.to_json(tmp_path / "p.json"))
    assert back.effects == p.effects


def test_effect_parameter_out_of_bounds(table2, user_file):
    with pytest.raises(bcpmat.ParameterError, match="c_flow"):
        table2.with_effect("t_flow", file=str(user_file), c_flow=50.0)


@pytest.mark.parametrize("name", ["network_temperature", "pressure_dependent_flow", "partial_adiabatic",
                                  "rate_dependent_modulus"])
def test_builtin_effects_nested(table2, name):
    """At their null values the built-in effects reproduce the baseline exactly; away from it they change it."""
    from bcpmat.effects import get_effect

    eff = get_effect(name)
    base = _curve(table2)
    null = _curve(table2.with_effect(name))
    assert np.allclose(null["true_stress_MPa"], base["true_stress_MPa"], rtol=1e-12, atol=1e-12)
    on = _curve(table2.with_effect(name, **{p.name: 0.5 * (p.null + p.upper) for p in eff.parameters}))
    assert np.max(np.abs(on["true_stress_MPa"] - base["true_stress_MPa"])) > 0.1


def test_viscous_network_simple_shear_adds_eta_gamma_dot(table2):
    """Flow off, Newtonian third network: sigma_12 = G gamma + eta gamma_dot at small strain."""
    eta, rate = 2.0e3, 1.0e3
    base = table2.replace(tau_hat=1e15)
    a = drivers.simple_shear(bcpmat.Material(base.with_effect("viscous_network", eta_V=eta, n_V=1.0)), rate, 1e-4,
                             n_steps=10, thermal="isothermal")
    b = drivers.simple_shear(bcpmat.Material(base), rate, 1e-4, n_steps=10, thermal="isothermal")
    extra = (a["sigma_12_MPa"] - b["sigma_12_MPa"]).iloc[1:] * 1e6
    assert np.allclose(extra, eta * rate, rtol=1e-3)
    # its dissipation sigma_V : D dt = eta gamma_dot^2 dt per increment
    dt = a["time_s"].iloc[1]
    assert a["dissipation_J_per_m3"].iloc[5] == pytest.approx(eta * rate ** 2 * dt, rel=1e-3)
