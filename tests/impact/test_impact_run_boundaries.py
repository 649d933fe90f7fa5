"""A run split into pieces (run to a time, run on, checkpoint/resume) conserves energy as well as
one run: the shortened last step of a piece corrects its half-step velocity."""
import numpy as np

from impact.materials import LinearElastic
from impact.models import sphere_on_wall

STEEL = LinearElastic(E=200e9, nu=0.3, rho=7800.0)


def _max_error(chunks):
    sim = sphere_on_wall(20.0, 16.4e-6, 40, STEEL, history_every=5)
    for t in chunks:
        sim.run(t)
    return float(np.max(np.abs(sim.history["energy_balance_error"])))


def test_split_run_conserves_energy_like_one_run():
    one = _max_error([20e-9])
    ten = _max_error(np.linspace(2e-9, 20e-9, 10))
    # measured 8.6e-6 (one run) and 1.04e-5 (ten pieces); without the correction the ten-piece
    # run reached ~4e-4
    assert one < 2e-5
    assert ten < 2e-5
