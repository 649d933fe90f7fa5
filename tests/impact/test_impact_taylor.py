"""Copper Taylor bar (Johnson-Cook OFHC Cu, rigid frictionless wall) against the measured final
lengths of Wilkins and Guinan (1973), data/external/taylor_cu_wilkins_guinan/ (SOURCE.md there)."""
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from impact.models import taylor_bar

_REPO = Path(__file__).resolve().parents[2]
# the repository's copy of the public data (data/external), else the shared original
DATA = next((p for p in (_REPO / "data/external/taylor_cu_wilkins_guinan",
                         _REPO.parent / "shared/data/external/taylor_cu_wilkins_guinan",
                         Path("/work/shared/data/external/taylor_cu_wilkins_guinan"))
             if (p / "taylor_cu_lengths.csv").exists()), None)
if DATA is None:
    pytest.skip("Wilkins-Guinan Taylor data not found", allow_module_level=True)


def at_rest(sim):
    return sim.t > 20e-6 and sim.ke_body.sum() < 1e-3 * sim.E0


def run_taylor(v, n_r=8, n_z=50):
    sim = taylor_bar(v, n_r=n_r, n_z=n_z, history_every=20)
    sim.run(150e-6, stop_when=at_rest)
    assert "stopped_early_at_s" in sim.events, "bar did not come to rest"
    return sim


@pytest.fixture(scope="module")
def lengths():
    df = pd.read_csv(DATA / "taylor_cu_lengths.csv")
    assert np.allclose(df["L0_mm"], 23.47) and np.allclose(df["D0_mm"], 7.62)
    return df


# v: tolerances of |error of Lf| and |error of the shortening L0 - Lf|, ~1.5x what the 8x50
# mesh measures (docs/impact.md, benchmarks/results/impact_taylor.json):
# 153 m/s -2.00 % / +7.11 %, 183 m/s -2.44 % / +6.14 %, 210 m/s -0.70 % / +1.27 %
TOLERANCE = {153: (0.03, 0.10), 183: (0.035, 0.09), 210: (0.012, 0.02)}


@pytest.mark.parametrize("v", sorted(TOLERANCE))
def test_taylor_final_length_and_shortening(lengths, v):
    """Final length Lf and, the sharper measure, the shortening L0 - Lf (a 2.5 % error of Lf
    is a 6 % error of the shortening) against Wilkins-Guinan; energy balance (measured
    2.0-2.3e-4) and plastic fraction of the impact energy (measured 0.983)."""
    row = lengths.loc[lengths["velocity_m_per_s"] == v].iloc[0]
    sim = run_taylor(float(v))
    Lf = (sim.x[:, 1].max() - sim.x[:, 1].min()) * 1e3
    L0 = float(row["L0_mm"])
    tol_lf, tol_short = TOLERANCE[v]
    assert abs(Lf / row["Lf_mm"] - 1) < tol_lf
    assert abs((L0 - Lf) / (L0 - row["Lf_mm"]) - 1) < tol_short
    h = sim.history_arrays()
    assert np.max(np.abs(h["energy_balance_error"])) < 5e-4
    # almost all the kinetic energy became plastic work (heat)
    en = sim.energy()
    assert en.plastic / en.initial > 0.97
    if v == 210:
        # mushroomed impact face: measured 16.56 mm, this mesh 15.67 mm (-5.4 %)
        assert 2 * sim.x[:, 0].max() * 1e3 == pytest.approx(16.56, rel=0.08)
