"""Each verdict of the model-gap diagnostics on small synthetic cases (few curves, few points), with
the frozen thresholds unchanged.

Effect combinations are kept few (kernels compile once per combination): baseline, +pressure,
+second process, +network damage (not in the catalogue, ``novel_effects.py``)."""
from __future__ import annotations

import sys
from pathlib import Path

import json

import pytest

import bcpmat
sys.path.insert(0, str(Path(__file__).parent))  # the test helpers (diag_data)
from diag_data import add_noise, load_novel_effects
from fits.diagnostics import catalogue, diagnose, get_entry
from fits.synthetic import TestDesign, make_testset

FREE = ["mu_I", "tau_hat", "m", "q", "mu_N", "lambda_L_N", "f2"]
CANDS = ["pressure_dependent_flow", "second_flow_process"]


def _design(tension=True, n=15):
    d = [TestDesign("compression", r, 293.0, 0.6, n) for r in (1e-3, 1e-1)]
    d += [TestDesign("compression", 1e-3, 323.0, 0.6, n), TestDesign("compression", 2e3, 293.0, 0.5, n, "adiabatic")]
    if tension:
        d += [TestDesign("tension", r, 293.0, 0.3, n) for r in (1e-3, 1e-1)]
    return d


def _data(truth, tension=True, seed=0):
    clean = make_testset(truth, _design(tension), noise=0.0, seed=seed, name="small")
    return add_noise(clean, 0.008, 0.004, 0.04, seed)


def _start():
    return bcpmat.presets.table2().replace(tau_hat=14.6e6, m=5.5)


@pytest.fixture(scope="module")
def missing():
    truth = bcpmat.presets.table2().with_effect("pressure_dependent_flow", alpha_bj=0.25)
    return diagnose(_data(truth), _start(), free=FREE, candidates=CANDS, progress=None)


@pytest.fixture(scope="module")
def null():
    return diagnose(_data(bcpmat.presets.table2(), seed=1), _start(), free=FREE, candidates=CANDS, progress=None)


def test_catalogue_has_required_effects():
    names = {e.name for e in catalogue()}
    for n in ("thermal_softening", "temperature_dependent_flow", "yield_evolution", "pressure_dependent_flow",
              "network_temperature", "second_flow_process", "partial_adiabatic", "rate_dependent_modulus"):
        assert n in names
    load_novel_effects()
    assert "test_network_damage" not in {e.name for e in catalogue()}  # generator-only effect
    tf = get_entry("temperature_dependent_flow")
    assert tf.names == ["q"] and tf.parameters[0].null == 0.0 and tf.parameters[0].typical == -0.62
    assert tf.is_active(bcpmat.presets.table2()) and not tf.is_active(bcpmat.presets.table2().replace(q=0.0))
    ye = get_entry("yield_evolution")
    assert ye.is_active(bcpmat.presets.table2())
    assert not ye.is_active(bcpmat.presets.table2().replace(f1=1.0, f2=1.0))
    assert get_entry("thermal_softening").is_active(bcpmat.presets.table2())
    for e in catalogue():
        if e.source_file is None:  # library effects are documented (a user's may not be)
            assert e.doc and e.identifiable_from, e.name
    # the lead's third network joins automatically once registered (eta_V switches it, n_V nuisance)
    from bcpmat.effects import get_effect
    try:
        get_effect("viscous_network")
    except KeyError:
        return
    vn = get_entry("viscous_network")
    assert vn.names == ["eta_V"] and "n_V" in vn.nuisance


def test_missing_effect_verdict(missing, tmp_path):
    assert missing.verdict == "missing_effect"
    assert missing.top_effect == "pressure_dependent_flow"
    r = {x["effect"]: x for x in missing.ranking()}
    # measured at 2adb7c9: Holm p 1.4e-3 (bootstrap-calibrated against the fitted noise), refit
    # likelihood-ratio p 9.3e-4; confirmation needs p_refit < alpha / m = 0.005 / 2
    assert r["pressure_dependent_flow"]["p_adjusted"] < 5e-3
    assert r["pressure_dependent_flow"]["p_refit"] < 2.5e-3
    assert r["pressure_dependent_flow"]["cv_error_ratio"] < 0.8
    wf = missing.waterfall
    assert [w["model"] for w in wf] == ["baseline", "+pressure_dependent_flow"]
    assert wf[1]["cv_nmad"] < wf[0]["cv_nmad"] and wf[1]["n_params"] == wf[0]["n_params"] + 1
    out = missing.save(tmp_path / "d")
    d = json.loads((out / "diagnosis.json").read_text())
    assert d["verdict"] == "missing_effect" and d["top_effect"] == "pressure_dependent_flow"
    # the misfit is explained: on the model with pressure dependence nothing is left
    assert d["remainder"]["model"] == "+pressure_dependent_flow" and d["remainder"]["verdict"] == "adequate"
    assert d["partial_effect"] is None and d["remainder"]["lack_of_fit_p"] > 5e-3
    # the remainder round's own noise, lack of fit and model are kept (the round is judged under them)
    rem = d["remainder"]
    assert rem["noise"]["text"] == missing.remainder.noise["text"] and "specimen scatter" in rem["noise"]["text"]
    assert rem["lack_of_fit"]["p_value"] == rem["lack_of_fit_p"]
    assert set(rem["model_values"]) == set(missing.remainder.model.free) and "alpha_bj" in rem["model_values"]
    assert rem["model_values"]["alpha_bj"] == pytest.approx(missing.remainder.model.params.all_values()["alpha_bj"])
    assert d["auto_steps"][0]["noise"]["text"] == d["noise"]["text"]
    rep = (out / "report.md").read_text()
    assert "ranked again reads `adequate`" in rep
    # (V1): the excess of the lack of fit left on the model with the effect, quoted in the report
    assert 0.0 <= d["remainder"]["excess_left"] < 0.5
    assert f"{100 * d['remainder']['excess_left']:.0f} % of the first round's misfit beyond the noise remains" in rep
    assert {"effect", "p_value", "cv_error_ratio", "cv_whitened_ratio"} <= set(d["ranking"][0])
    # the held-out error in the fitted noise's metric, reported (section 9): the pressure term lowers it
    # too (measured 0.16; the second flow process refitted beside it 1.13)
    w = {x["effect"]: x["cv_whitened_ratio"] for x in d["ranking"]}
    assert 0.0 < w["pressure_dependent_flow"] < 0.5 and w["second_flow_process"] > 0.9
    assert {"model", "train_nmad", "cv_nmad", "n_params"} <= set(d["waterfall"][0])
    for f in ("report.md", "atlas_curves.png", "atlas_features.png", "atlas_heatmap.png", "waterfall.png"):
        assert (out / f).is_file(), f


def test_adequate_verdict(null):
    assert null.verdict == "adequate", null.steps[0].verdict
    assert null.top_effect is None
    assert len(null.waterfall) == 1


def test_report_says_what_noise_was_found_and_when_its_fit_did_not_converge(null):
    from fits.diagnostics.report import markdown
    d = null.to_dict()
    d["noise"].update(converged=True, iterations=12)
    md = markdown(d, [])
    assert "## Noise found in the data" in md and "specimen-to-specimen scatter" in md
    assert "did not converge" not in md
    d["noise"].update(converged=False, iterations=60)   # this set's own fit stops at the limit (measured)
    assert "**The noise fit did not converge**: the REML iteration stopped at its limit (60 iterations)" in markdown(d, [])


@pytest.fixture(scope="module")
def novel():
    load_novel_effects()
    # no thermal softening at all (q = 0, beta = 0): thermal_softening has no sensitivity -> not
    # identifiable; network damage is in no catalogue entry -> unexplained
    # (D_test = 4: lack-of-fit p 1.2e-3 against lof_alpha 5e-3, measured; at 3, 4.9e-3 once the pressure
    # candidate took the Bowden-Jukes form, too close to the threshold to hold on every BLAS build)
    truth = bcpmat.presets.table2().replace(q=0.0, beta=0.0).with_effect("test_network_damage", D_test=4.0)
    start = _start().replace(q=0.0, beta=0.0)
    free = [f for f in FREE if f != "q"]
    return diagnose(_data(truth, tension=False, seed=2), start, free=free,
                    candidates=["pressure_dependent_flow", "thermal_softening"], progress=None)


def test_unexplained_verdict_and_not_identifiable(novel):
    assert novel.verdict == "unexplained", novel.steps[0].verdict
    r = {x["effect"]: x for x in novel.ranking()}
    assert r["thermal_softening"]["identifiable"] is False
    assert r["thermal_softening"]["note"]
    lof = novel.steps[0].lof
    assert lof["significant"] and abs(sum(lof["curve_share"].values()) - 1) < 1e-9
    assert lof["p_value"] < 3e-3 and lof["df"] > 0
