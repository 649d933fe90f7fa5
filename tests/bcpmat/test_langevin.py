import numpy as np
import pytest

from bcpmat.langevin import inverse_langevin, langevin

# documented maximum relative errors of the approximants (bcpmat/langevin.py module docstring)
DOCUMENTED = {"cohen": 0.0494, "jedynak": 0.0152, "bergstrom": 0.00064, "kroger": 0.00078}


def _reference_grid():
    y = np.logspace(-5, 4, 40001)
    return langevin(y), y


def test_langevin_series_matches_closed_form():
    y = np.array([0.05, 0.0999, 0.1001, 0.3, 2.0, 19.0, 21.0])
    closed = 1.0 / np.tanh(y) - 1.0 / y
    assert np.allclose(langevin(y), closed, rtol=1e-12, atol=0)


def test_exact_inverse_is_exact_to_1e_12():
    """Measured 3.5e-13 on this grid (docs/constitutive.md quotes < 4e-13)."""
    x, y = _reference_grid()
    keep = x < 0.99
    yi = inverse_langevin(x[keep])
    assert np.max(np.abs(yi - y[keep]) / y[keep]) < 1e-12


@pytest.mark.parametrize("method", sorted(DOCUMENTED))
def test_approximant_documented_max_error(method):
    x = np.linspace(1e-5, 1 - 1e-7, 200001)
    exact = inverse_langevin(x)
    err = np.max(np.abs(inverse_langevin(x, method) - exact) / exact)
    # within the documented bound, and not far below it (a wrong formula would be far off either way)
    assert err <= DOCUMENTED[method]
    assert err >= 0.8 * DOCUMENTED[method]


def test_inverse_rejects_locking_and_unknown_method():
    with pytest.raises(ValueError, match="locking"):
        inverse_langevin(1.0)
    with pytest.raises(ValueError, match="unknown inverse-Langevin"):
        inverse_langevin(0.5, "pade99")
