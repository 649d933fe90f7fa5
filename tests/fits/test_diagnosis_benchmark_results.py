"""The two final diagnosis-benchmark runs that docs/diagnostics.md ("Results of the final run",
"Results of the second final run") quotes: their committed raw trials, summarised by the runner's
own summary code, give exactly the figures in the docs, every trial of a run ran at one commit, and
each plan is complete.  A rerun that changes a figure fails here until the docs are updated with it."""
from __future__ import annotations

import json
import os
import sys
from pathlib import Path

import numpy as np
import pytest

from fits.diagnostics import load_thresholds

ROOT = Path(__file__).resolve().parents[2]
RES = ROOT / "benchmarks" / "results" / "diagnostics_v2"
sys.path.insert(0, str(ROOT / "benchmarks" / "diagnosis_benchmark"))


def _runner():
    """The benchmark's generator and runner modules; the runner pins BLAS/numba threads to 1 at
    import (for its own processes): not for this one, so the environment is restored."""
    env = dict(os.environ)
    try:
        import generator
        import run
    finally:
        os.environ.clear()
        os.environ.update(env)
    return generator, run


def _ranked(row: dict, effect: str) -> dict:
    """A trial record's ranking entry of ``effect`` (its score, refit p and held-out ratio)."""
    return next(x for x in row["ranking"] if x["effect"] == effect)


@pytest.fixture(scope="module")
def summary():
    generator, run = _runner()
    rows = run.load_rows(RES)
    plan = generator.trial_plan("final")
    assert sorted(rows) == sorted(p[0] for p in plan)                       # 170 trials, none missing
    assert {r["commit"][:7] for r in rows.values()} == {"2adb7c9"}
    return run.summarise([rows[p[0]] for p in plan])


def _complete_run(folder: str, commit: str):
    """A complete final run: every trial of its plan, all at ``commit``, summarised by the runner's
    own code, and its ``summary.json`` agreeing with that summary.  Returns (rows, summary, on_file)."""
    generator, run = _runner()
    res = RES / folder
    rows = run.load_rows(res)
    plan = generator.trial_plan(folder)
    assert sorted(rows) == sorted(p[0] for p in plan)
    assert {r["commit"][:7] for r in rows.values()} == {commit}
    s = run.summarise([rows[p[0]] for p in plan])
    on_file = json.loads((res / "summary.json").read_text())
    assert on_file["n_trials"] == len(plan)
    for k in ("null_false_either", "detectable_top1", "novel_unexplained", "confusion"):
        assert on_file[k] == json.loads(json.dumps(s[k], default=float)), k
    return rows, s, on_file


def _kn(x):
    return x["k"], x["n"]


def _paired_study(module: str, folder: str, by_folder: bool = False):
    """A paired development study (``paired.study`` through the ``study`` function of its script
    ``module``; ``study(RES / folder)`` when the script has one study per folder, ``by_folder``): its
    summary, checked against the committed ``summary.json``, its rerun trials by seed, and the total
    diagnosis seconds (before, after) over the pairs."""
    import importlib

    _, run = _runner()
    mod = importlib.import_module(module)
    s = mod.study(RES / folder) if by_folder else mod.study()
    assert json.loads((RES / folder / "summary.json").read_text()) == json.loads(json.dumps(s))
    seconds = tuple(round(sum(p[k] for p in s["trials"].values())) for k in ("diagnose_s_before", "diagnose_s_after"))
    return s, run.load_rows(RES / folder), seconds


def _moved(s):
    """{seed: (answer before, answer after)} of a paired study's trials whose answer moved."""
    return {k: (p["before"], p["after"]) for k, p in s["moved"].items()}


def _null_lof_calibration(rows, before):
    """The nulls' lack-of-fit p-values before -> after over the rerun ``rows``: the counts below 0.005
    and below 0.05 and the medians (2 decimals), each as (before, after)."""

    pa = np.array([r["lof"]["p_value"] for r in rows.values() if r["kind"] == "null"])
    pb = np.array([before[x]["lof"]["p_value"] for x, r in rows.items() if r["kind"] == "null"])
    return (((pb < 0.005).sum(), (pa < 0.005).sum()), ((pb < 0.05).sum(), (pa < 0.05).sum()),
            (round(float(np.median(pb)), 2), round(float(np.median(pa)), 2)))


def _per_noise(s):
    """Per noise type of a summary: (null false, detectable top-1, novel unexplained) as (k, n)."""
    return {nt: (_kn(d["null_false_either"]), _kn(d["detectable_top1"]), _kn(d["novel_unexplained"]))
            for nt, d in s["per_noise_type"].items()}


def _per_form(rows, keys):
    """Per hidden form of the single-effect trials, the counts ``keys`` of: n trials, det(ectable),
    det_ok (detectable and right), orc (oracle-detectable), orc_ok."""
    from collections import Counter

    form = {}
    for r in rows:
        if r["kind"] in ("alt", "novel"):
            f = form.setdefault(r["hidden"][0][0], Counter())
            f["n"] += 1
            f["det"] += r["detectable"]
            f["det_ok"] += r["detectable"] and r["correct"]
            f["orc"] += r["detectable_oracle"]
            f["orc_ok"] += r["detectable_oracle"] and r["correct"]
    return {k: tuple(v[x] for x in keys) for k, v in form.items()}


def test_the_figures_the_docs_quote(summary):
    s = summary
    assert s["n_trials"] == 170
    assert _kn(s["null_false_missing_effect"]) == (0, 84)
    assert _kn(s["null_false_unexplained"]) == (2, 84)
    assert _kn(s["null_false_either"]) == (2, 84) and s["null_false_either"]["ci95"][1] == pytest.approx(0.083, abs=5e-4)
    assert _kn(s["detectable_top1"]) == (17, 30)
    assert _kn(s["detectable_wrong_name"]) == (5, 30)
    assert _kn(s["all_alt_top1"]) == (20, 54)
    assert _kn(s["novel_unexplained"]) == (7, 24)
    assert _kn(s["novel_wrong_name"]) == (3, 24)
    assert _kn(s["novel_detectable_unexplained"]) == (3, 7) and _kn(s["novel_detectable_wrong_name"]) == (2, 7)
    assert _kn(s["two_top_in_hidden"]) == (2, 8)
    assert s["median_cv_error_ratio_confirmed"] == pytest.approx(0.434, abs=5e-4) and s["n_confirmed"] == 32


def test_the_committed_summary_is_the_trials_summary(summary):
    on_file = json.loads((RES / "summary.json").read_text())
    for k in ("null_false_either", "detectable_top1", "novel_unexplained", "novel_wrong_name", "confusion"):
        assert on_file[k] == json.loads(json.dumps(summary[k], default=float)), k


def test_noise_fits_at_their_limit_and_the_pressure_misses_as_the_docs_say():
    """docs/diagnostics.md sections 12 and "Results": 46 of 170 REML fits stopped at the iteration
    limit (22 of their 23 nulls adequate, 60 of the other 61); the three detectable additive-pressure
    trials read `adequate` had lack-of-fit p 0.012-0.048 with a fitted correlated noise up to 4 %."""
    import run

    rows = list(run.load_rows(RES).values())
    stopped = [r for r in rows if r["noise_found"] and r["noise_found"]["converged"] is False]
    assert len(stopped) == 46
    nulls = [r for r in rows if r["kind"] == "null"]
    assert sum(r["verdict"] == "adequate" for r in nulls if r in stopped) == 22
    assert sum(1 for r in nulls if r in stopped) == 23
    assert sum(r["verdict"] == "adequate" for r in nulls if r not in stopped) == 60
    miss = [r for r in rows if r["kind"] == "alt" and r["hidden"][0][0] == "pressure_additive" and r["detectable"]
            and r["verdict"] == "adequate"]
    assert len(miss) == 3
    p = sorted(r["lof"]["p_value"] for r in miss)
    assert p[0] == pytest.approx(0.012, abs=5e-4) and p[-1] == pytest.approx(0.048, abs=5e-4)
    assert max(r["noise_found"]["correlated_percent"] for r in miss) == pytest.approx(4.15, abs=0.01)


RES2 = RES / "final2"


@pytest.fixture(scope="module")
def rows2():
    generator, run = _runner()
    rows = run.load_rows(RES2)
    plan = generator.trial_plan("final2")
    assert sorted(rows) == sorted(p[0] for p in plan)                       # 170 trials, none missing
    assert {r["commit"][:7] for r in rows.values()} == {"2ffb48a"}
    return [rows[p[0]] for p in plan]


def test_the_second_final_runs_figures_the_docs_quote(rows2):
    import run

    s = run.summarise(rows2)
    assert _kn(s["null_false_missing_effect"]) == (0, 84)
    assert _kn(s["null_false_either"]) == (5, 84) and s["null_false_either"]["ci95"][1] == pytest.approx(0.133, abs=5e-4)
    assert _kn(s["null_insufficient_data"]) == (2, 84)
    assert _kn(s["detectable_top1"]) == (13, 23) and _kn(s["detectable_wrong_name"]) == (3, 23)
    assert _kn(s["all_alt_top1"]) == (16, 54)
    assert _kn(s["oracle_detectable_top1"]) == (16, 37)
    assert _kn(s["novel_unexplained"]) == (6, 24) and _kn(s["novel_wrong_name"]) == (3, 24)
    assert _kn(s["oracle_detectable_novel_unexplained"]) == (6, 17)
    assert _kn(s["two_top_in_hidden"]) == (6, 8)
    assert s["median_cv_error_ratio_confirmed"] == pytest.approx(0.521, abs=5e-4) and s["n_confirmed"] == 31
    on_file = json.loads((RES2 / "summary.json").read_text())
    for k in ("null_false_either", "detectable_top1", "novel_unexplained", "oracle_detectable_top1", "confusion"):
        assert on_file[k] == json.loads(json.dumps(s[k], default=float)), k


def test_the_second_final_runs_false_nulls_as_the_docs_say(rows2):
    """docs/diagnostics.md: four of the five false nulls from the lack-of-fit test (three with
    replicates), one (70164) from a significant score whose refit is not significant; none through
    the screen alone."""
    false = [r for r in rows2 if r["kind"] == "null" and r["verdict"] == "unexplained"]
    by_lof = [r for r in false if r["lof"]["p_value"] < 0.005]
    assert len(false) == 5 and len(by_lof) == 4
    assert sum(r["design"]["replicate_groups"] > 0 for r in by_lof) == 3
    (other,) = [r for r in false if r not in by_lof]
    assert other["seed"] == 70164
    top = other["ranking"][0]
    assert top["p_adjusted"] < 0.005 and top["p_refit"] > 0.3


def test_the_second_final_runs_tables_and_details_as_the_docs_say(rows2):
    """docs/diagnostics.md "Results of the second final run": the per-noise-type and per-form tables,
    the run's timing, and the details quoted about its false nulls and insufficient baselines."""
    from scipy.stats import fisher_exact

    _, run = _runner()
    s = run.summarise(rows2)
    per = _per_noise(s)
    assert per == {"white": ((0, 23), (3, 6), (0, 4)), "correlated": ((2, 18), (4, 8), (0, 3)),
                   "scatter": ((2, 28), (3, 4), (5, 7)), "mixed": ((1, 15), (3, 5), (1, 10))}
    assert _kn(s["per_design"]["with_replicates"]["null_false_either"]) == (3, 26)
    assert _kn(s["per_design"]["without_replicates"]["null_false_either"]) == (2, 58)
    got = _per_form(rows2, ("n", "det", "det_ok", "orc", "orc_ok"))
    assert got == {"yield_rational": (6, 5, 5, 6, 6), "network_exp_temperature": (6, 3, 3, 6, 4),
                   "arrhenius_flow": (6, 4, 4, 6, 4), "eyring_beta": (6, 4, 1, 4, 1),
                   "maxwell_network": (6, 2, 0, 5, 0), "pressure_additive": (6, 5, 0, 5, 0),
                   "beta_rising": (6, 0, 0, 2, 1), "conduction_loss": (6, 0, 0, 0, 0),
                   "rate_power_modulus": (6, 0, 0, 3, 0), "back_stress": (8, 1, 0, 8, 1),
                   "mullins_damage": (8, 1, 1, 8, 5), "rate_locking": (8, 0, 0, 1, 0)}
    on_file = json.loads((RES2 / "summary.json").read_text())
    assert on_file["wall_time_s"] == pytest.approx(2883, abs=1)
    assert s["trial_time_s"]["median"] == pytest.approx(22, abs=0.5)
    assert s["trial_time_s"]["median_diagnose"] == pytest.approx(13, abs=0.5)
    by = {r["seed"]: r for r in rows2}
    assert by[70005]["noise_found"]["correlation_length_strain"] == pytest.approx(0.033, abs=5e-4)
    assert by[70005]["noise"]["ell"] == pytest.approx(0.163, abs=5e-4)
    top = by[70164]["ranking"][0]
    assert top["p_adjusted"] == pytest.approx(3.4e-6, rel=0.02) and top["p_refit"] == pytest.approx(0.37, abs=0.005)
    assert "by 19 %" in by[70014]["insufficient"][0] and "by 11 %" in by[70035]["insufficient"][0]
    assert fisher_exact([[2, 82], [5, 79]]).pvalue == pytest.approx(0.44, abs=0.005)


def test_the_first_runs_refit_figures_the_history_quotes():
    """docs/diagnostics.md sections 9 and History: in the first final run 48 of 137 refits had
    p_refit = 1; seed 60000's partial_adiabatic read score p 2.2e-4 (chi2 0.27, noncentrality 1.1e-5)
    and a refit p below 1e-300."""
    _, run = _runner()
    rows = list(run.load_rows(RES).values())
    refits = [x for r in rows for x in r["ranking"] if x["p_refit"] is not None]
    assert len(refits) == 137 and sum(x["p_refit"] >= 0.999 for x in refits) == 48
    (pa,) = [x for r in rows if r["seed"] == 60000 for x in r["ranking"] if x["effect"] == "partial_adiabatic"]
    assert pa["p_value"] == pytest.approx(2.2e-4, rel=0.02) and pa["p_chi2"] == pytest.approx(0.27, abs=0.005)
    assert pa["noncentrality"] == pytest.approx(1.1e-5, rel=0.05) and pa["p_refit"] < 1e-300


def test_the_development_runs_before_the_second_final_run_as_the_docs_say():
    """docs/diagnostics.md History: on 28 trials of the first final run (with the pooled held-out
    ratio, later rejected) 9 right instead of 7 (60026, 60049 new; none lost), 60133 named
    second_flow_process through the pooled ratio (0.86, median 1.01), 60030 not rescued (0.906);
    on the development plan, 1 of 30 nulls false."""
    _, run = _runner()
    dev = RES / "dev_before_final2"
    new = run.load_rows(dev / "first_final_seeds")
    old = run.load_rows(RES)
    assert len(new) == 28
    assert sum(old[k]["correct"] for k in new) == 7 and sum(r["correct"] for r in new.values()) == 9
    assert {k for k in new if new[k]["correct"] and not old[k]["correct"]} == {60026, 60049}
    assert not [k for k in new if old[k]["correct"] and not new[k]["correct"]]
    assert new[60133]["top_effect"] == "second_flow_process"
    assert "median over held-out groups 1.01 x; pooled 0.86 x" in new[60133]["evidence"]
    assert new[60030]["ranking"][0]["cv_error_ratio"] == pytest.approx(0.906, abs=5e-4)
    assert not new[60030]["correct"] and not new[60128]["correct"]
    s = run.summarise(list(run.load_rows(dev / "dev_plan").values()))
    assert s["n_trials"] == 56 and _kn(s["null_false_either"]) == (1, 30)


def test_the_development_runs_before_the_third_final_run_as_the_docs_say(rows2):
    """docs/diagnostics.md History and sections 2, 7, 9, 10: on the second final run's trials, dev1
    (GLS baseline, overrule, third refit start) made nulls 70068, 70072, 70164 adequate and left
    70005, 70103 unexplained (p 0.0012, 0.0019), lost 70009 (named second_flow_process) and gained
    70077; dev2 (+ null-noise draws, baseline_max_nfev) made all nine nulls adequate (70005 p 0.0068,
    70103 0.040, 70068 0.72) and changed none of the 15 others; dev3 (13 trials) = dev2.  The second
    final run: 73 of 197 refits at p_refit = 1, 70068's lack of fit p 7e-9."""
    _, run = _runner()
    dev = RES / "dev_before_final3"
    d1, d2, d3 = (run.load_rows(dev / k) for k in ("dev1", "dev2", "dev3"))
    old = {r["seed"]: r for r in rows2}
    assert len(d1) == len(d2) == 24 and len(d3) == 13 and set(d3) <= set(d2) == set(d1)
    nulls = [k for k in d1 if d1[k]["kind"] == "null"]
    assert len(nulls) == 9
    assert {k for k in nulls if not old[k]["correct"]} == {70005, 70014, 70035, 70068, 70072, 70103, 70164}
    assert {k for k in nulls if d1[k]["verdict"] == "unexplained"} == {70005, 70103}
    assert d1[70005]["lof"]["p_value"] == pytest.approx(0.0012, abs=5e-5)
    assert d1[70103]["lof"]["p_value"] == pytest.approx(0.0019, abs=5e-5)
    assert all(d1[k]["verdict"] == "adequate" for k in (70068, 70072, 70164))
    assert old[70009]["verdict"] == "unexplained" and d1[70009]["top_effect"] == "second_flow_process"
    assert old[70077]["verdict"] == "adequate" and d1[70077]["verdict"] == "unexplained"
    assert all(d2[k]["verdict"] == "adequate" for k in nulls)
    assert d2[70005]["lof"]["p_value"] == pytest.approx(0.00685, abs=5e-5)
    assert d2[70103]["lof"]["p_value"] == pytest.approx(0.040, abs=5e-4)
    assert d2[70068]["lof"]["p_value"] == pytest.approx(0.72, abs=5e-3)
    others = [k for k in d1 if k not in nulls]
    assert len(others) == 15
    assert all((d1[k]["verdict"], d1[k]["top_effect"]) == (d2[k]["verdict"], d2[k]["top_effect"]) for k in others)
    for k in d3:      # the same answers; the lack-of-fit p to round-off (separate processes, another pass order)
        assert (d3[k]["verdict"], d3[k]["top_effect"]) == (d2[k]["verdict"], d2[k]["top_effect"]), k
        assert d3[k]["lof"]["p_value"] == pytest.approx(d2[k]["lof"]["p_value"], rel=1e-9), k
    refits = [x for r in rows2 for x in r["ranking"] if x["p_refit"] is not None]
    assert len(refits) == 197 and sum(x["p_refit"] == 1.0 for x in refits) == 73
    assert old[70068]["lof"]["p_value"] == pytest.approx(7.3e-9, rel=0.01)


def test_the_third_final_runs_figures_the_docs_quote():
    """docs/diagnostics.md "Results of the third final run": stopped at 102 of 206 trials, exactly the
    plan's first 102, all at 9f4bf69; the headline table, the per-noise rates, the per-form table and
    the one false null (80055)."""

    generator, run = _runner()
    res = RES / "final3"
    rows = run.load_rows(res)
    plan = generator.trial_plan("final3")
    assert len(plan) == 206 and sum(p[1] == "null" for p in plan) == 120
    assert {p[0] for p in plan[:102]} <= set(rows)
    rs = [rows[p[0]] for p in plan[:102]]
    assert {r["commit"][:7] for r in rs} == {"9f4bf69"}
    s = run.summarise(rs)
    assert _kn(s["null_false_missing_effect"]) == (0, 59) and _kn(s["null_false_unexplained"]) == (1, 59)
    assert _kn(s["null_false_either"]) == (1, 59) and s["null_false_either"]["ci95"][1] == pytest.approx(0.091, abs=5e-4)
    assert _kn(s["null_insufficient_data"]) == (0, 59)
    assert _kn(s["detectable_top1"]) == (12, 14) and s["detectable_top1"]["ci95"][0] == pytest.approx(0.572, abs=5e-4)
    assert _kn(s["detectable_wrong_name"]) == (0, 14) and _kn(s["all_alt_top1"]) == (14, 28)
    assert _kn(s["oracle_detectable_top1"]) == (13, 20)
    assert _kn(s["novel_unexplained"]) == (1, 11) and s["novel_unexplained"]["ci95"][1] == pytest.approx(0.413, abs=5e-4)
    assert _kn(s["novel_wrong_name"]) == (2, 11) and _kn(s["oracle_detectable_novel_unexplained"]) == (1, 6)
    assert _kn(s["two_top_in_hidden"]) == (3, 4)
    assert s["median_cv_error_ratio_confirmed"] == pytest.approx(0.476, abs=5e-4) and s["n_confirmed"] == 19
    assert s["trial_time_s"]["median"] == pytest.approx(52, abs=0.5)
    assert s["trial_time_s"]["median_diagnose"] == pytest.approx(42, abs=0.5)
    per = _per_noise(s)
    assert per == {"white": ((0, 13), (3, 4), (0, 1)), "correlated": ((1, 15), (2, 2), (0, 5)),
                   "scatter": ((0, 18), (2, 3), (1, 1)), "mixed": ((0, 13), (5, 5), (0, 4))}
    assert _kn(s["per_design"]["with_replicates"]["null_false_either"]) == (1, 17)
    assert _kn(s["per_design"]["without_replicates"]["null_false_either"]) == (0, 42)
    got = _per_form(rs, ("n", "det", "det_ok"))
    assert got == {"arrhenius_flow": (4, 4, 4), "yield_rational": (4, 3, 3), "network_exp_temperature": (3, 3, 2),
                   "pressure_additive": (4, 3, 2), "maxwell_network": (1, 1, 1), "eyring_beta": (1, 0, 0),
                   "beta_rising": (2, 0, 0), "conduction_loss": (5, 0, 0), "rate_power_modulus": (4, 0, 0),
                   "back_stress": (5, 0, 0), "mullins_damage": (1, 1, 0), "rate_locking": (5, 0, 0)}
    (fn,) = [r for r in rs if r["kind"] == "null" and r["verdict"] != "adequate"]
    assert fn["seed"] == 80055 and fn["design"]["replicate_groups"] == 1
    assert fn["lof"]["p_value"] == pytest.approx(0.062, abs=5e-4)
    top = fn["ranking"][0]
    assert top["effect"] == "yield_evolution" and top["p_refit"] == pytest.approx(9.0e-5, rel=0.01)
    assert top["cv_error_ratio"] == pytest.approx(1.06, abs=0.005) and top["p_adjusted"] == pytest.approx(0.0047, abs=5e-5)


def test_the_complete_third_final_run_as_the_docs_say():
    """docs/diagnostics.md "The complete third final run": 205 of the 206 trials (80202 was refused:
    a refit at the edge of n_V's range, the diagnosis bug fixed in f9ff6ce), 119 at 9f4bf69 and 86 at 3c5040a
    (rules unchanged, the likelihood-ratio form reported); the headline figures, the five false nulls,
    and the likelihood-ratio form on the 86 later trials."""
    generator, run = _runner()
    res = RES / "final3"
    rows = run.load_rows(res)
    plan = generator.trial_plan("final3")
    assert sorted(rows) == sorted(p[0] for p in plan if p[0] != 80202)
    rs = [rows[p[0]] for p in plan if p[0] in rows]
    from collections import Counter
    assert Counter(r["commit"][:7] for r in rs) == {"9f4bf69": 119, "3c5040a": 86}
    s = run.summarise(rs)
    assert _kn(s["null_false_missing_effect"]) == (2, 120) and _kn(s["null_false_unexplained"]) == (3, 120)
    assert _kn(s["null_false_either"]) == (5, 120) and s["null_false_either"]["ci95"][1] == pytest.approx(0.095, abs=5e-4)
    assert _kn(s["null_insufficient_data"]) == (0, 120)
    assert _kn(s["detectable_top1"]) == (19, 27) and s["detectable_top1"]["ci95"][0] == pytest.approx(0.498, abs=5e-4)
    assert s["detectable_top1"]["ci95"][1] == pytest.approx(0.862, abs=5e-4)
    assert _kn(s["detectable_wrong_name"]) == (6, 27) and _kn(s["all_alt_top1"]) == (23, 53)
    assert _kn(s["oracle_detectable_top1"]) == (22, 38)
    assert _kn(s["novel_unexplained"]) == (6, 24) and _kn(s["novel_wrong_name"]) == (4, 24)
    assert _kn(s["oracle_detectable_novel_unexplained"]) == (6, 15)
    assert _kn(s["two_top_in_hidden"]) == (5, 8)
    assert s["median_cv_error_ratio_confirmed"] == pytest.approx(0.479, abs=5e-4) and s["n_confirmed"] == 40
    assert s["trial_time_s"]["median"] == pytest.approx(55, abs=0.5)
    assert _kn(s["per_design"]["with_replicates"]["null_false_either"]) == (2, 39)
    assert _kn(s["per_design"]["without_replicates"]["null_false_either"]) == (3, 81)
    false = sorted(r["seed"] for r in rs if r["kind"] == "null" and r["verdict"] != "adequate")
    assert false == [80055, 80109, 80124, 80162, 80201]
    lofp = sorted(rows[x]["lof"]["p_value"] for x in false)
    assert lofp[0] == pytest.approx(0.062, abs=5e-4) and lofp[-1] == pytest.approx(0.65, abs=5e-3)
    assert sum(rows[x]["variant"] == "no_yield_evolution" for x in false) == 3
    cv = {x: {c["effect"]: c["cv_error_ratio"] for c in rows[x]["ranking"] if c["p_refit"] is not None} for x in (80109, 80162)}
    assert cv[80109]["network_temperature"] == pytest.approx(0.85, abs=5e-3)
    assert cv[80162]["second_flow_process"] == pytest.approx(0.88, abs=5e-3)
    later = [r for r in rs if r["commit"].startswith("3c5040a")]
    assert all(r["lof"]["likelihood_ratio"] is not None for r in later)
    for kind, n, k in (("null", 50, 0), ("novel", 11, 6)):
        sub = [r for r in later if r["kind"] == kind]
        assert len(sub) == n
        assert sum(r["lof"]["likelihood_ratio"]["p_value"] < 0.005 for r in sub) == k
        assert sum(r["lof"]["p_value"] < 0.005 for r in sub) == k
    on_file = json.loads((res / "summary.json").read_text())
    assert on_file["partial"] is True and on_file["trials_done"] == 205
    for k in ("null_false_either", "detectable_top1", "novel_unexplained", "confusion"):
        assert on_file[k] == json.loads(json.dumps(s[k], default=float)), k


def test_the_likelihood_ratio_development_results_as_the_docs_say():
    """docs/diagnostics.md section 5, "Development results" of the likelihood-ratio form of the lack
    of fit (``benchmarks/diagnosis_benchmark/lof_lr_dev.py``): on the first 40 nulls of the second
    final run 2 read p < 0.005, both ``no_heating`` designs, the other 38 above 0.04; the bootstrap
    samples' means 0.97-1.9 x df (median 1.19); and the selected trials' values in the docs' table."""
    generator, run = _runner()
    rows = [json.loads(x) for x in (RES / "lof_lr_dev" / "lr_lack_of_fit.jsonl").read_text().splitlines()]
    nulls = [r for r in rows if r["set"] == "final2 nulls, first 40"]
    first40 = [p[0] for p in generator.trial_plan("final2") if p[1] == "null"][:40]
    assert sorted(r["seed"] for r in nulls) == sorted(first40)
    low = sorted((r["seed"], r["p_value"]) for r in nulls if r["p_value"] < 0.005)
    assert [s for s, _ in low] == [70005, 70054]
    assert low[0][1] == pytest.approx(7.3e-4, rel=0.01) and low[1][1] == pytest.approx(1.25e-3, rel=0.01)
    assert min(r["p_value"] for r in nulls if r["p_value"] >= 0.005) > 0.04
    rec2 = run.load_rows(RES / "final2")
    assert {rec2[s]["variant"] for s, _ in low} == {"no_heating"}
    ratio = sorted(r["sample_mean"] / r["df"] for r in nulls)
    assert ratio[0] == pytest.approx(0.97, abs=0.005) and ratio[-1] == pytest.approx(1.89, abs=0.005)
    assert (ratio[19] + ratio[20]) / 2 == pytest.approx(1.19, abs=0.005)
    sel = {r["seed"]: r for r in rows if r["set"] == "selected"}
    assert sel[80057]["recorded_lof_p"] == pytest.approx(0.099, abs=5e-4) and sel[80057]["p_value"] == pytest.approx(5.4e-5, rel=0.01)
    assert sel[80100]["recorded_lof_p"] == pytest.approx(0.0086, abs=5e-5) and sel[80100]["p_value"] == pytest.approx(0.0037, rel=0.01)
    assert sel[80093]["recorded_lof_p"] == pytest.approx(0.85, abs=5e-3) and sel[80093]["p_value"] == pytest.approx(0.90, abs=5e-3)
    assert sel[70068]["p_value"] == pytest.approx(0.76, abs=5e-3)


def test_the_remainder_round_development_study_as_the_docs_say():
    """docs/diagnostics.md "The remainder round: a development study on the third final run": every
    trial of the third final run that read ``missing_effect`` rerun with ``diagnose(auto=True)``
    (``remainder_dev.py``); the first round repeats the run's answer, the second round's verdicts by
    what the first named, and the third final run's figures under ``remainder_cv_ratio`` = 0.5."""
    generator, run = _runner()
    f3 = run.load_rows(RES / "final3")
    rem = {r["seed"]: r for r in map(json.loads, (RES / "remainder_dev" / "rounds.jsonl").read_text().splitlines())}
    named = sorted(x for x, r in f3.items() if r["verdict"] == "missing_effect")
    assert sorted(rem) == named and len(named) == 40
    from collections import Counter
    table = Counter()
    for x, r in rem.items():
        t = f3[x]
        assert (r["rounds"][0]["verdict"], r["rounds"][0]["top_effect"]) == (t["verdict"], t["top_effect"])
        group = {"alt": "right" if t["correct"] else "wrong", "two": "two", "novel": "novel", "null": "null"}[t["kind"]]
        assert not (t["kind"] == "two" and not t["correct"])
        table[group, r["rounds"][1]["verdict"], t["cv_error_ratio"] > 0.5] += 1
    assert table == {("right", "adequate", False): 13, ("right", "adequate", True): 8, ("right", "unexplained", False): 2,
                     ("wrong", "missing_effect", False): 1, ("wrong", "unexplained", False): 3,
                     ("wrong", "unexplained", True): 2, ("novel", "unexplained", True): 4,
                     ("null", "adequate", True): 1, ("null", "unexplained", True): 1,
                     ("two", "adequate", False): 2, ("two", "unexplained", True): 3}
    kept = sorted(x for x, r in rem.items() if r["rounds"][1]["verdict"] == "unexplained" and f3[x]["correct"]
                  and f3[x]["kind"] == "alt")
    assert kept == [80041, 80104]
    assert f3[80041]["cv_error_ratio"] == pytest.approx(0.48, abs=5e-3) and f3[80104]["cv_error_ratio"] < 0.08
    # the third final run read with the rule (a development figure: the rule was chosen on these trials)
    th = 0.5   # remainder_cv_ratio, the rule's figure for the fourth final run (now remainder_excess_ratio)
    rows = []
    for x, t in f3.items():
        t = dict(t)
        if x in rem and rem[x]["rounds"][1]["verdict"] == "unexplained" and t["cv_error_ratio"] > th:
            t.update(verdict="unexplained", top_effect=None, partial_effect=t["top_effect"])
            t["correct"] = t["kind"] == "novel"   # an alternative form or a null is then not answered right
        rows.append(t)
    s = run.summarise(rows)
    assert _kn(s["novel_unexplained"]) == (10, 24) and _kn(s["novel_wrong_name"]) == (0, 24)
    assert _kn(s["detectable_top1"]) == (19, 27) and _kn(s["detectable_wrong_name"]) == (4, 27)
    assert _kn(s["null_false_either"]) == (5, 120) and _kn(s["null_false_missing_effect"]) == (1, 120)
    assert _kn(s["two_top_in_hidden"]) == (2, 8)
    assert s["unexplained_with_partial_effect"] == {"null": 1, "alt": 2, "novel": 4, "two": 3}
    maxwell = [f3[x]["cv_error_ratio"] for x in rem if f3[x]["kind"] == "alt"
               and f3[x]["hidden"][0][0] == "maxwell_network" and f3[x]["top_effect"] == "second_flow_process"]
    assert len(maxwell) == 4 and 1 - max(maxwell) == pytest.approx(0.53, abs=5e-3)
    assert 1 - min(maxwell) == pytest.approx(0.73, abs=5e-3)
    t = sorted(r["elapsed_s"] for r in rem.values())
    assert round(t[0]) == 40 and round(t[-1]) == 424 and round((t[19] + t[20]) / 2) == 130
    unseen = [r["hidden"][0][0] for r in f3.values() if r["kind"] == "novel" and not r["detectable_oracle"]]
    assert len(unseen) == 9 and unseen.count("rate_locking") == 7 and unseen.count("mullins_damage") == 2


def test_the_fourth_final_run_as_the_docs_say():
    """docs/diagnostics.md "The fourth final run": all 206 trials (116 at 3f39c4e, 11 at 91316fc, 79 at
    5df57f7, the same code), its first 127 as reported when it stopped, every figure of the table,
    the false nulls, the six detectable misses and their causes, and what the remainder rule did."""
    generator, run = _runner()
    res = RES / "final4"
    rows = run.load_rows(res)
    plan = generator.trial_plan("final4")
    assert sorted(rows) == sorted(p[0] for p in plan)                       # 206 trials, none missing
    from collections import Counter
    assert Counter(r["commit"][:7] for r in rows.values()) == {"3f39c4e": 116, "91316fc": 11, "5df57f7": 79}
    first = list(rows.values())[:127]                                        # file order: the first 127 run
    f = run.summarise(first)
    assert _kn(f["null_false_either"]) == (2, 75) and _kn(f["detectable_top1"]) == (11, 13)
    assert _kn(f["novel_unexplained"]) == (7, 14) and round(f["median_cv_error_ratio_confirmed"], 3) == 0.301
    s = run.summarise([rows[p[0]] for p in plan])
    assert _kn(s["null_false_missing_effect"]) == (0, 120) and _kn(s["null_false_unexplained"]) == (2, 120)
    assert s["null_false_either"]["ci95"][0] == pytest.approx(0.002, abs=5e-4)
    assert s["null_false_either"]["ci95"][1] == pytest.approx(0.059, abs=5e-4)
    assert _kn(s["detectable_top1"]) == (16, 22) and _kn(s["detectable_wrong_name"]) == (1, 22)
    assert [round(x, 3) for x in s["detectable_top1"]["ci95"]] == [0.498, 0.893]
    assert _kn(s["all_alt_top1"]) == (25, 54) and _kn(s["oracle_detectable_top1"]) == (23, 31)
    assert _kn(s["novel_unexplained"]) == (14, 24) and _kn(s["novel_wrong_name"]) == (1, 24)
    assert [round(x, 3) for x in s["novel_unexplained"]["ci95"]] == [0.366, 0.779]
    assert s["novel_wrong_name"]["ci95"][1] == pytest.approx(0.211, abs=5e-4)
    assert _kn(s["oracle_detectable_novel_unexplained"]) == (14, 17)
    assert _kn(s["two_top_in_hidden"]) == (6, 8)
    assert s["median_cv_error_ratio_confirmed"] == pytest.approx(0.383, abs=5e-4) and s["n_confirmed"] == 33
    assert s["unexplained_with_partial_effect"] == {"null": 1, "alt": 2, "novel": 3, "two": 1}
    assert round(s["trial_time_s"]["median"]) == 41 and round(s["trial_time_s"]["median_diagnose"]) == 33
    # nulls: both false ones from refits
    false = sorted(r["seed"] for r in rows.values() if r["kind"] == "null" and r["verdict"] != "adequate")
    assert false == [90111, 90116]
    assert [round(rows[x]["lof"]["p_value"], 2) for x in false] == [0.11, 0.40]
    assert rows[90111]["partial_effect"] == "network_temperature" and rows[90116]["partial_effect"] is None
    # the six detectable misses
    missed = sorted(r["seed"] for r in rows.values() if r["kind"] == "alt" and r["detectable"] and not r["correct"])
    assert missed == [90020, 90125, 90139, 90149, 90168, 90189]
    assert all(rows[x]["verdict"] == "adequate" for x in (90020, 90149, 90168))
    assert [round(rows[x]["lof"]["p_value"], 3) for x in (90020, 90149)] == [0.020, 0.134]
    # the noise fitted under the baseline (it calibrates the lack of fit): scatter 3.2 % and 5.3 %
    # (generated 0 and 2.8 %), against 1.1-1.6 % on the 61 nulls without scatter
    assert rows[90020]["noise"]["scatter"] == 0 and round(rows[90149]["noise"]["scatter"], 3) == 0.028
    assert [round(rows[x]["noise_found"]["null_model"]["scatter_percent"], 1) for x in (90020, 90149)] == [3.2, 5.3]
    z = [r["noise_found"]["null_model"]["scatter_percent"] for r in rows.values()
         if r["kind"] == "null" and r["noise"]["scatter"] == 0]
    assert (len(z), round(min(z), 1), round(max(z), 1)) == (61, 1.1, 1.6)
    best = min(rows[90168]["ranking"], key=lambda x: x["p_value"])
    assert best["effect"] == "viscous_network"
    assert round(_ranked(rows[90168], "second_flow_process")["p_value"], 2) == 0.23
    assert [rows[90111]["verdict"], rows[90116]["verdict"]] == ["unexplained", "unexplained"]
    assert round(rows[90168]["clean_misfit_over_noise"], 1) == 3.3
    assert min(x["p_value"] for x in rows[90168]["ranking"]) == pytest.approx(0.144, abs=5e-4)
    assert rows[90125]["partial_effect"] == "viscous_network" and round(_ranked(rows[90125], "viscous_network")["cv_error_ratio"], 2) == 0.88
    assert rows[90189]["partial_effect"] == "network_temperature"
    assert round(_ranked(rows[90189], "network_temperature")["cv_error_ratio"], 3) == 0.516
    assert [f"{rows[x]['remainder']['lof_p']:.1e}" for x in (90125, 90189)] == ["1.9e-08", "4.4e-04"]
    assert rows[90139]["top_effect"] == "pressure_dependent_flow" and round(rows[90139]["cv_error_ratio"], 2) == 0.67
    mx = [r for r in rows.values() if r["kind"] == "alt" and r["detectable"] and r["hidden"][0][0] == "maxwell_network"]
    assert (len(mx), sum(r["correct"] for r in mx)) == (3, 1)
    # novel effects
    assert s["novel_by_effect"]["rate_locking"]["adequate"] == 8
    lock = [r for r in rows.values() if r["kind"] == "novel" and r["hidden"][0][0] == "rate_locking"]
    assert sum(r["detectable_oracle"] for r in lock) == 1
    for eff, (lo, hi) in {"rate_locking": (0.03, 0.29), "back_stress": (0.25, 5.75), "mullins_damage": (0.49, 3.50)}.items():
        m = [r["clean_misfit_over_noise"] for r in rows.values() if r["kind"] == "novel" and r["hidden"][0][0] == eff]
        assert (round(min(m), 2), round(max(m), 2)) == (lo, hi), eff
    named = [r["seed"] for r in rows.values() if r["kind"] == "novel" and r["verdict"] == "missing_effect"]
    assert named == [90148] and rows[90148]["top_effect"] == "viscous_network"
    assert rows[90093]["verdict"] == "adequate"
    part = [r for r in rows.values() if r["kind"] == "novel" and r["partial_effect"]]
    assert {r["partial_effect"] for r in part} == {"second_flow_process"} and len(part) == 3
    assert [round(_ranked(r, "second_flow_process")["cv_error_ratio"], 2) for r in part] == [0.79, 0.81, 0.79]
    # the likelihood-ratio form of the lack of fit (reported only) below 0.005 where the verdict is adequate
    lr = {r["seed"]: float(f"{r['lof']['likelihood_ratio']['p_value']:.2g}") for r in rows.values()
          if r["verdict"] == "adequate" and r["lof"]["likelihood_ratio"]["p_value"] < 0.005}
    assert lr == {90073: 0.0028, 90093: 0.0017, 90128: 0.0038, 90168: 0.00064}
    assert [rows[x]["kind"] for x in sorted(lr)] == ["null", "novel", "alt", "alt"]
    assert rows[90168]["detectable"] and not rows[90128]["detectable"]
    # without the remainder rule (the partial explanation read as the first round's missing_effect)
    def without(r):
        return r["partial_effect"] is not None and r["partial_effect"] in generator.ALT.get(r["hidden"][0][0] if r["hidden"] else "", "-")
    det = [r for r in rows.values() if r["kind"] == "alt" and r["detectable"]]
    assert sum(r["correct"] or without(r) for r in det) == 18
    nov = [r for r in rows.values() if r["kind"] == "novel"]
    assert sum(r["verdict"] == "unexplained" and not r["partial_effect"] for r in nov) == 11
    assert sum(r["verdict"] == "missing_effect" or bool(r["partial_effect"]) for r in nov) == 4
    two = [r for r in rows.values() if r["kind"] == "two"]
    assert sum(r["correct"] or r["partial_effect"] in {generator.ALT[h[0]] for h in r["hidden"]} for r in two) == 7
    on_file = json.loads((res / "summary.json").read_text())
    assert "partial" not in on_file and on_file["n_trials"] == 206 and round(on_file["wall_time_s"]) == 2506
    for k in ("null_false_either", "detectable_top1", "novel_unexplained", "confusion"):
        assert on_file[k] == json.loads(json.dumps(s[k], default=float)), k


def test_the_quick_plan_as_the_docs_say():
    """docs/diagnostics.md, the plans table: the quick plan (24 trials, never run by CI) at 4ac702d."""
    generator, run = _runner()
    res = RES / "quick"
    rows = run.load_rows(res)
    assert sorted(rows) == sorted(p[0] for p in generator.trial_plan("quick"))
    assert {r["commit"][:7] for r in rows.values()} == {"4ac702d"}
    s = run.summarise(list(rows.values()))
    assert _kn(s["null_false_either"]) == (0, 12) and _kn(s["detectable_top1"]) == (5, 6)
    assert _kn(s["novel_unexplained"]) == (2, 3)
    assert round(json.loads((res / "summary.json").read_text())["wall_time_s"]) == 680


def test_the_novel_supplement_as_the_docs_say():
    """docs/diagnostics.md "The novel supplement": 12 trials of a rate-dependent network hardening at
    cab74db with the fourth final run's method, its verdicts, why, and the size of the effect."""
    generator, run = _runner()
    import refsim
    res = RES / "novel_supplement"
    rows = run.load_rows(res)
    assert sorted(rows) == [p[0] for p in generator.trial_plan("novel_supplement")] == list(range(95000, 95012))
    assert {r["commit"][:7] for r in rows.values()} == {"cab74db"}
    s = run.summarise(list(rows.values()))
    assert s["novel_by_effect"] == {"rate_network_hardening": {"adequate": 8, "unexplained": 2, "missing_effect": 2,
                                                               "insufficient_data": 0}}
    named = {x: rows[x]["top_effect"] for x in rows if rows[x]["verdict"] == "missing_effect"}
    assert named == {95001: "temperature_dependent_flow", 95009: "thermal_softening"}
    assert [round(rows[x]["cv_error_ratio"], 2) for x in (95001, 95009)] == [0.57, 0.82]
    assert [rows[x]["remainder"]["verdict"] for x in (95001, 95009)] == ["adequate", "adequate"]
    assert [round(rows[x]["remainder"]["lof_p"], 2) for x in (95001, 95009)] == [0.71, 0.25]
    assert sum(r["detectable"] for r in rows.values()) == 2 and sum(r["detectable_oracle"] for r in rows.values()) == 6
    assert _kn(s["oracle_detectable_novel_unexplained"]) == (1, 6)
    m = sorted(r["clean_misfit_over_noise"] for r in rows.values())
    assert (round(m[0], 2), round(m[-1], 1), sum(x < 1.25 for x in m)) == (0.07, 3.5, 10)
    r7 = rows[95007]
    assert r7["detectable"] and r7["verdict"] == "adequate" and round(r7["lof"]["p_value"], 2) == 0.19
    assert min(x["p_adjusted"] for x in r7["ranking"]) == 1.0
    assert r7["noise"]["scatter"] == 0 and round(r7["noise_found"]["null_model"]["scatter_percent"], 1) == 2.4
    assert rows[95010]["verdict"] == "unexplained" and not rows[95010]["detectable_oracle"]
    assert round(rows[95010]["clean_misfit_over_noise"], 2) == 0.15 and rows[95011]["detectable_oracle"]
    sfp = _ranked(rows[95010], "second_flow_process")
    assert sfp["p_refit"] < 0.005 and round(sfp["cv_error_ratio"], 2) == 1.00
    assert f"{r7['lof']['likelihood_ratio']['p_value']:.1e}" == "8.5e-05"
    assert round(json.loads((res / "summary.json").read_text())["wall_time_s"]) == 656
    # the size quoted: n_h = 0.03 raises the Table 2 stress at 0.1 1/s by 1-10 % (strain 0.05-0.6)
    x = np.array([0.05, 0.6])
    base = refsim.simulate(refsim.RefMaterial({}), "compression", 0.1, x)[0]
    hard = refsim.simulate(refsim.RefMaterial({}, {"rate_network_hardening": {"n_h": 0.03}}), "compression", 0.1, x)[0]
    assert np.round(100 * (hard / base - 1)).tolist() == [1.0, 10.0]


@pytest.mark.parametrize("plan,folder", [("final3", "final3"), ("final4", "final4"), ("quick", "quick"),
                                         ("novel_supplement", "novel_supplement"), ("final", ""),
                                         ("final7", "final7"), ("final8", "final8")])
def test_the_generator_still_draws_every_recorded_trial(plan, folder):
    """The committed results stay reproducible: the generator at this commit draws, for every recorded
    seed, the trial the run recorded (its one-line description: hidden effect and magnitudes, design,
    noise).  Adding an effect to ``generator._magnitude`` once changed every later draw; this fails then."""
    generator, run = _runner()
    rows = run.load_rows(RES / folder if folder else RES)
    specs = [p for p in generator.trial_plan(plan) if p[0] in rows]
    assert len(specs) == len(rows) >= 12
    wrong = [p[0] for p in specs if generator.draw_trial(*p).describe() != rows[p[0]]["describe"]]
    assert wrong == []


def test_the_ninth_plan_is_the_eighth_on_fresh_seeds_and_quick8_a_subset_of_the_eighth():
    """docs/diagnostics.md, the plans table: final9 and final10 draw what final8 draws (kinds, effects and
    their mix), on seeds 140000+ and 150000+ that no other plan uses; quick8 is final8's first 12 nulls and its first
    trial of each alternative form and novel effect."""
    generator, _ = _runner()
    p8, p9 = generator.trial_plan("final8"), generator.trial_plan("final9")
    assert [p[1:] for p in p8] == [p[1:] for p in p9] and len(p9) == 206
    assert [p[0] for p in p9] == list(range(140000, 140206))
    others = set(generator.specs_by_seed("final", "final_run1", "final2", "final3", "final4", "final5", "final6",
                                          "final7", "final8", "dev", "novel_supplement"))
    assert not others & {p[0] for p in p9}
    p10 = generator.trial_plan("final10")
    assert [p[1:] for p in p8] == [p[1:] for p in p10] and [p[0] for p in p10] == list(range(150000, 150206))
    assert not (others | {p[0] for p in p9}) & {p[0] for p in p10}
    q = generator.trial_plan("quick8")
    assert set(q) <= set(p8) and len(q) == 24 and sum(p[1] == "null" for p in q) == 12
    assert sorted(p[2] for p in q if p[1] != "null") == sorted(set(generator.ALT_FINAL6) | set(generator.NOVEL_FINAL8))


def test_the_runner_takes_every_plan_the_generator_draws():
    """run.py --plan offers exactly generator.PLANS, and each of them is a plan trial_plan draws (final10
    was drawn but not offered until 2026-12-21); an unknown name is an argparse error, not a traceback."""
    generator, run = _runner()
    assert all(len(generator.trial_plan(p)) > 0 for p in generator.PLANS)
    with pytest.raises(ValueError, match="unknown plan 'final11'"):
        generator.trial_plan("final11")
    with pytest.raises(SystemExit) as e:
        run.main(["--plan", "final11", "--summary", str(RES / "final9")])
    assert e.value.code == 2
    s = run.main(["--plan", "final10", "--summary", str(RES / "final9")])   # parsed; summary only
    assert s["n_trials"] == 206
    # one table of the seeded plans (SEEDED_PLANS): every committed final run's trials are its plan's
    # (seed and kind), from the plan's first seed on
    for name, (_family, seed0) in generator.SEEDED_PLANS.items():
        plan = {seed: kind for seed, kind, _eff in generator.trial_plan(name)}
        assert min(plan) == seed0 and max(plan) == seed0 + len(plan) - 1, name
        f = RES / name / "trials.jsonl"
        if f.exists():
            rows = [json.loads(x) for x in f.read_text().splitlines() if x.strip()]
            assert all(plan[r["seed"]] == r["kind"] for r in rows), name


def test_the_reversal_probe_adds_one_reversal_and_changes_nothing_else():
    """Plan ``reversal_dev`` (seeds 160000+): each trial is its kind's trial plus one load reversal
    drawn after everything else: the other curves, noise and baseline are bit-identical to the trial
    without it; the reversal is signed (compression from -0.005 to -strain_max, then tension to
    +reverse_to) at the design's lowest compression rate, and its correlated noise runs along the
    path (a point on the way back is not the point on the way down)."""
    generator, _ = _runner()
    plan = generator.trial_plan("reversal_dev")
    assert len(plan) == 24 and all(p[3] == "reversal" for p in plan) and plan[0][0] == 160000
    assert sorted((p[1], p[2]) for p in plan).count(("null", None)) == 12
    assert generator.trial_plan("reversal_dev_without") == [p[:3] for p in plan]
    seed, kind, eff, _ = next(p for p in plan if p[1] == "novel")
    a, b = generator.draw_trial(seed, kind, eff), generator.draw_trial(seed, kind, eff, reversal=True)
    assert b.design[:-1] == a.design and b.baseline_values == a.baseline_values and b.noise == a.noise
    d = b.design[-1]
    assert d.mode == "cyclic" and d.rate == min(x.rate for x in a.design if x.mode == "compression")
    ta, tb = generator.make_testset(a), generator.make_testset(b)
    for c in ta:
        np.testing.assert_array_equal(c.true_stress_Pa, tb[c.test_id].true_stress_Pa)
    c = tb[d.test_id]
    assert c.signed and c.true_strain[0] == -0.005 and c.true_strain[-1] == pytest.approx(d.reverse_to)
    assert c.true_strain.min() == pytest.approx(-d.strain_max) and c.true_strain.size == d.n_points
    assert c.true_stress_Pa[0] < 0 < c.true_stress_Pa[-1]
    s = generator.path_length(d, c.true_strain)
    assert np.all(np.diff(s) > 0) and s[-1] == pytest.approx(2 * d.strain_max + d.reverse_to)
    C = generator.noise_covariance(b, d, c.true_strain)
    k = int(np.argmin(np.abs(c.true_strain[c.true_strain.argmin():] + 0.1))) + int(c.true_strain.argmin())
    j = int(np.argmin(np.abs(c.true_strain[:c.true_strain.argmin()] + 0.1)))
    assert C[j, k] < C[j, j]    # the same strain on the two branches: not the same correlated error


def test_the_reversal_probe_as_the_docs_say():
    """docs/diagnostics.md "A load reversal in the design": the 24 trials of ``reversal_dev`` and the
    same 24 without their reversal (``reversal_dev_without``), both complete at bc66594 (thresholds
    unchanged), paired by seed; then ``reversal_dev2`` (and without) on seeds 160100+ at d725e82."""
    _, run = _runner()
    (w, sw, _), (wo, swo, _) = (_complete_run(name, "bc66594") for name in ("reversal_dev", "reversal_dev_without"))
    assert _kn(sw["null_false_either"]) == (1, 12) and _kn(swo["null_false_either"]) == (1, 12)
    assert _kn(sw["novel_unexplained"]) == (10, 12) and _kn(swo["novel_unexplained"]) == (6, 12)
    assert [round(x, 3) for x in sw["novel_unexplained"]["ci95"]] == [0.516, 0.979]
    assert _kn(sw["novel_wrong_name"]) == (1, 12) and _kn(swo["novel_wrong_name"]) == (1, 12)
    ok = {x: (w[x]["correct"], wo[x]["correct"]) for x in w}
    assert sorted(x for x, (a, b) in ok.items() if a and not b) == [160005, 160006, 160009, 160011, 160020]
    assert sorted(x for x, (a, b) in ok.items() if b and not a) == [160012]
    assert w[160012]["verdict"] == "unexplained" and wo[160009]["top_effect"] == "yield_evolution"
    assert (w[160018]["top_effect"], wo[160005]["top_effect"]) == ("second_flow_process", "yield_evolution")
    # the reversal raises the novel effects' clean misfit over the noise (median over the 12)
    nov = [x for x in w if w[x]["kind"] == "novel"]
    ratio = np.median([w[x]["clean_misfit_over_noise"] / wo[x]["clean_misfit_over_noise"] for x in nov])
    assert round(ratio, 1) == 3.6
    assert round(sw["trial_time_s"]["total"]) == 2531 and round(swo["trial_time_s"]["total"]) == 1240
    assert round(sw["trial_time_s"]["median_diagnose"]) == 70 and round(swo["trial_time_s"]["median_diagnose"]) == 33
    # the one false null with a reversal: a score-significant pressure term that is not confirmed,
    # while the lack of fit is not significant
    r = next(c for c in w[160012]["ranking"] if c["effect"] == "pressure_dependent_flow")
    assert r["p_refit"] < 0.005 and r["cv_error_ratio"] > 0.9 and w[160012]["lof"]["p_value"] > 0.3
    # the second probe (seeds 160100+, d725e82, same method and thresholds), and the two pooled
    (w2, sw2, _), (wo2, swo2, _) = (_complete_run(name, "d725e82") for name in ("reversal_dev2", "reversal_dev2_without"))
    assert [_kn(sw2[k]) for k in ("null_false_either", "novel_unexplained", "novel_wrong_name")] == [(0, 12), (12, 12), (0, 12)]
    assert [_kn(swo2[k]) for k in ("null_false_either", "novel_unexplained", "novel_wrong_name")] == [(0, 12), (9, 12), (1, 12)]
    assert wo2[160100]["top_effect"] == "yield_evolution"
    assert round(sw2["trial_time_s"]["total"]) == 2148 and round(swo2["trial_time_s"]["total"]) == 1207
    W, WO = {**w, **w2}, {**wo, **wo2}
    assert sorted(x for x in W if W[x]["correct"] and not WO[x]["correct"]) == [
        160005, 160006, 160009, 160011, 160020, 160100, 160111, 160120]
    assert sorted(x for x in W if WO[x]["correct"] and not W[x]["correct"]) == [160012]
    pooled = {k: (_kn(sw[k])[0] + _kn(sw2[k])[0], _kn(swo[k])[0] + _kn(swo2[k])[0])
              for k in ("null_false_either", "novel_unexplained", "novel_wrong_name")}
    assert pooled == {"null_false_either": (1, 1), "novel_unexplained": (22, 15), "novel_wrong_name": (1, 2)}
    lo, hi = run.clopper_pearson(22, 24)
    assert [round(lo, 3), round(hi, 3)] == [0.73, 0.99] and round(run.clopper_pearson(1, 24)[1], 3) == 0.211
    nov = [x for x in W if W[x]["kind"] == "novel"]
    assert round(np.median([W[x]["clean_misfit_over_noise"] / WO[x]["clean_misfit_over_noise"] for x in nov]), 1) == 3.3


def test_the_specimen_scatter_prior_check_as_the_docs_say():
    """docs/diagnostics.md "The specimen-scatter prior": 18 trials of the fourth final run diagnosed
    again with a tenth of the scatter prior, and two at the frozen prior as a check of the study."""
    rows = [json.loads(x) for x in (RES / "scatter_dev" / "trials.jsonl").read_text().splitlines() if x.strip()]
    low = {r["seed"]: r for r in rows if r["prior_percent"] == 0.25}
    frozen = {r["seed"]: r for r in rows if r["prior_percent"] == 2.5}
    assert len(low) == 18 and sorted(frozen) == [90020, 90069]
    assert {r["commit"] for r in rows} == {"2a89c55"}
    pa = {s: r for s, r in low.items() if r["kind"] == "alt"}
    assert sorted(pa) == [90017, 90020, 90044, 90059, 90141, 90149]
    assert low[90020]["verdict"] == "unexplained" and f"{low[90020]['lof_p']:.1e}" == "1.5e-12"
    assert low[90149]["verdict"] == "adequate" and round(low[90149]["lof_p"], 3) == 0.023
    assert {s: r["top_effect"] for s, r in pa.items() if r["verdict"] == "missing_effect"} == {90059: "yield_evolution"}
    assert sum(r["verdict"] == "adequate" for s, r in pa.items() if s not in (90020, 90149)) == 3
    nulls = {s: r for s, r in low.items() if r["kind"] == "null"}
    assert len(nulls) == 12 and sum(r["generated_scatter"] > 0 for r in nulls.values()) == 6
    assert all(r["hidden"] == [] for r in nulls.values())
    false = {s: r["verdict"] for s, r in nulls.items() if r["verdict"] != "adequate"}
    assert false == {90069: "missing_effect", 90073: "missing_effect"}
    assert round(nulls[90069]["generated_scatter"], 3) == 0.028
    # the frozen prior gives the fourth final run's verdicts again
    final4 = _runner()[1].load_rows(RES / "final4")
    for s_ in (90020, 90069):
        assert frozen[s_]["verdict"] == final4[s_]["verdict"] == "adequate"
    assert frozen[90020]["lof_p"] == pytest.approx(final4[90020]["lof"]["p_value"], rel=1e-6)
    assert round(frozen[90020]["scatter_null_model_percent"], 2) == 3.16


def test_the_excess_rule_development_study_as_the_docs_say():
    """docs/diagnostics.md "The remainder rule on the lack of fit's excess": the 12 fourth-final-run
    trials whose second round read ``unexplained``, rerun by ``remainder_dev.py``; the first round
    repeats the run's verdict, the excess left (V1, computed here from the recorded statistics) and
    the fourth final run read with (V1) at 0.5 (a development figure)."""
    _generator, run = _runner()
    f4 = run.load_rows(RES / "final4")
    rem = {r["seed"]: r for r in map(json.loads, (RES / "remainder_dev" / "final4_excess.jsonl").read_text().splitlines())}
    studied = sorted(x for x, r in f4.items() if r["remainder"] and r["remainder"]["verdict"] == "unexplained")
    assert sorted(rem) == studied and len(studied) == 12
    left = {}
    for x, r in rem.items():
        first, second = r["rounds"][0], r["rounds"][1]
        assert first["verdict"] == f4[x]["verdict"] and first["top_effect"] == f4[x]["top_effect"]
        assert r["commit"] == "efd8364"
        left[x] = max(second["lof_T"] - second["lof_df"], 0.0) / (first["lof_T"] - first["lof_df"])
    expected = {90010: 0.07, 90041: 0.05, 90189: 0.09, 90125: 0.78, 90006: 0.40, 90096: 0.14, 90195: 0.18,
                90011: 0.58, 90095: 0.94, 90144: 0.90, 90148: 0.15, 90111: 1.03}
    assert {x: round(v, 2) for x, v in left.items()} == expected
    partial4 = {x for x in studied if f4[x]["partial_effect"]}
    assert partial4 == {90189, 90125, 90195, 90011, 90095, 90144, 90111}
    assert _ranked(f4[90189], "network_temperature")["cv_error_ratio"] == pytest.approx(0.516, abs=5e-4)
    assert _ranked(f4[90195], "yield_evolution")["cv_error_ratio"] == pytest.approx(0.67, abs=5e-3)
    assert f4[90148]["top_effect"] == "viscous_network" and f4[90148]["kind"] == "novel"
    # the fourth final run read with (V1) at 0.5
    rows = []
    for x, t in f4.items():
        t = dict(t)
        if x in partial4 and left[x] <= 0.5:
            t.update(verdict="missing_effect", top_effect=t["partial_effect"], partial_effect=None)
            t["correct"] = t["kind"] in ("alt", "two") and t["top_effect"] in t["expected"]
        rows.append(t)
    s = run.summarise(rows)
    assert _kn(s["detectable_top1"]) == (17, 22) and _kn(s["two_top_in_hidden"]) == (7, 8)
    assert _kn(s["null_false_either"]) == (2, 120)
    assert _kn(s["novel_unexplained"]) == (14, 24) and _kn(s["novel_wrong_name"]) == (1, 24)


def test_the_fifth_final_run_as_the_docs_say():
    """docs/diagnostics.md "The fifth final run": all 206 trials at 1f20ead, the table, what (V1) did,
    the false nulls, the five detectable misses and the novel effects."""
    rows, s, on_file = _complete_run("final5", "1f20ead")
    run = _runner()[1]
    assert _kn(s["null_false_missing_effect"]) == (2, 120) and _kn(s["null_false_unexplained"]) == (4, 120)
    assert [round(x, 3) for x in s["null_false_either"]["ci95"]] == [0.019, 0.106]
    assert _kn(s["detectable_top1"]) == (18, 23) and _kn(s["detectable_wrong_name"]) == (0, 23)
    assert [round(x, 3) for x in s["detectable_top1"]["ci95"]] == [0.563, 0.925]
    assert _kn(s["novel_unexplained"]) == (14, 24) and _kn(s["novel_wrong_name"]) == (0, 24)
    assert round(s["novel_wrong_name"]["ci95"][1], 3) == 0.142
    assert _kn(s["oracle_detectable_novel_unexplained"]) == (14, 16) and _kn(s["novel_detectable_unexplained"]) == (6, 6)
    assert _kn(s["two_top_in_hidden"]) == (4, 8)
    assert s["median_cv_error_ratio_confirmed"] == pytest.approx(0.421, abs=5e-4) and s["n_confirmed"] == 30
    assert round(s["trial_time_s"]["median"]) == 42 and round(s["trial_time_s"]["median_diagnose"]) == 34
    assert round(on_file["wall_time_s"]) == 6599 and on_file["n_trials"] == 206
    # (V1): the ten trials with an unexplained second round
    rem = {x: r for x, r in rows.items() if r["remainder"] and r["remainder"]["verdict"] == "unexplained"}
    kept = {x: round(r["remainder"]["excess_left"], 2) for x, r in rem.items() if r["verdict"] == "missing_effect"}
    part = {x: round(r["remainder"]["excess_left"], 2) for x, r in rem.items() if r["partial_effect"]}
    assert kept == {100042: 0.06, 100047: 0.10, 100076: 0.02, 100137: 0.48, 100139: 0.16, 100177: 0.16}
    assert all(rows[x]["correct"] for x in kept) and not rows[100137]["detectable"]
    assert part == {100011: 0.89, 100095: 1.08, 100131: 1.12, 100195: 1.04}
    cv = {x: _ranked(r, r["top_effect"] or r["partial_effect"])["cv_error_ratio"] for x, r in rem.items()}
    assert [x for x in kept if cv[x] > 0.5] == [100076] and round(cv[100076], 2) == 0.62
    # false nulls: from refits; the nulls of final4 and final5 ran the same method
    false = sorted(x for x, r in rows.items() if r["kind"] == "null" and r["verdict"] != "adequate")
    assert false == [100064, 100069, 100091, 100131, 100156, 100183]
    assert [rows[x]["top_effect"] for x in (100069, 100183)] == ["viscous_network", "second_flow_process"]
    assert [round(_ranked(rows[x], rows[x]["top_effect"])["cv_error_ratio"], 2) for x in (100069, 100183)] == [0.24, 0.39]
    assert [f"{_ranked(rows[x], e)['p_refit']:.1e}" for x, e in ((100064, "network_temperature"), (100091, "yield_evolution"),
                                                                  (100156, "second_flow_process"))] == ["3.6e-05", "5.6e-04", "9.2e-07"]
    mixed = [r for r in rows.values() if r["kind"] == "null" and r["noise_type"] == "mixed"]
    assert (len(mixed), sum(r["verdict"] != "adequate" for r in mixed)) == (26, 4)
    f4 = run.load_rows(RES / "final4")
    both = [r for r in list(f4.values()) + list(rows.values()) if r["kind"] == "null"]
    k = sum(r["verdict"] != "adequate" for r in both)
    assert (k, len(both)) == (8, 240) and [round(x, 3) for x in run.clopper_pearson(k, len(both))] == [0.014, 0.065]
    # the five detectable misses
    missed = sorted(x for x, r in rows.items() if r["kind"] == "alt" and r["detectable"] and not r["correct"])
    assert missed == [100020, 100031, 100059, 100135, 100149] and all(rows[x]["verdict"] == "unexplained" for x in missed)
    pdf = [_ranked(rows[x], "pressure_dependent_flow") for x in (100020, 100059, 100149)]
    assert [f"{rows[x]['lof']['p_value']:.1e}" for x in (100020, 100059, 100149)] == ["2.3e-03", "1.7e-06", "2.0e-04"]
    assert [p["p_refit"] == 1.0 for p in pdf] == [True, True, False] and pdf[2]["p_refit"] < 1e-10
    assert [round(p["cv_error_ratio"], 2) for p in pdf] == [1.00, 1.04, 1.37]
    pressure = [r for r in list(f4.values()) + list(rows.values())
                if r["kind"] == "alt" and r["hidden"][0][0] == "pressure_additive" and r["detectable"]]
    assert (len(pressure), [r["seed"] for r in pressure if r["correct"]]) == (6, [100017])
    assert f"{_ranked(rows[100031], 'temperature_dependent_flow')['p_refit']:.1e}" == "1.1e-06"
    assert round(_ranked(rows[100031], "temperature_dependent_flow")["cv_error_ratio"], 2) == 1.57
    assert round(_ranked(rows[100135], "viscous_network")["p_refit"], 3) == 0.038
    # novel effects
    assert s["novel_by_effect"]["back_stress"]["unexplained"] == 8 and s["novel_by_effect"]["mullins_damage"]["unexplained"] == 6
    lock = [r["clean_misfit_over_noise"] for r in rows.values() if r["kind"] == "novel" and r["hidden"][0][0] == "rate_locking"]
    assert s["novel_by_effect"]["rate_locking"]["adequate"] == 8 and (round(min(lock), 2), round(max(lock), 2)) == (0.01, 0.23)
    assert sum(r["detectable_oracle"] for r in rows.values() if r["kind"] == "novel") == 16


OLD_PRESSURE_FORM = """
import numba
from bcpmat.effects import Effect, EffectParameter, register_effect

@numba.njit(cache=True)
def _old_pressure(p, theta, eps_p, pressure, gdot, d_eff, theta_init):
    return max(1.0 + p[0] * pressure / 1e8, 1e-3)

register_effect(Effect(name="multiplicative_pressure_until_final5", kind="flow_factor", hook=_old_pressure,
    parameters=(EffectParameter("alpha_p", 0.0, 0.0, 2.0, "1/(100 MPa)", "old form"),),
    doc="the catalogue's pressure form up to the fifth final run", identifiable_from="-", in_catalogue=False))
"""


def test_the_pressure_forms_differ_on_table_2_as_the_docs_say(tmp_path):
    """docs/diagnostics.md "The fifth final run": on trial 100059's truth the catalogue's pressure form
    of that run (s (1 + alpha_p p / 100 MPa), alpha_p = 0.5, here a user effect) hardly moves the
    quasi-static stress but does move the Hopkinson one, while the generator's additive term (refsim,
    alpha_add = 0.24) moves both; the Bowden-Jukes form that replaced it (``pressure_dependent_flow``,
    tau - alpha_bj p) at alpha_bj = 0.24 moves both as the generator does."""
    import bcpmat
    from bcpmat import drivers
    from bcpmat.params import MaterialParameters
    from fits.diagnostics.catalogue import get_entry

    path = tmp_path / "old_pressure.py"
    path.write_text(OLD_PRESSURE_FORM)
    bcpmat.load_effects_file(path)
    generator, run = _runner()
    tr = generator.draw_trial(*next(p for p in generator.trial_plan("final5") if p[0] == 100059))
    truth = MaterialParameters("truth", dict(tr.truth_values))

    def at(params, mode, rate):
        df = drivers.uniaxial_stress(bcpmat.Material(params), rate, 0.15, mode, temperature=293.0,
                                     thermal="isothermal", at=[0.12])
        return df.iloc[int((df["true_strain_mag"] - 0.12).abs().argmin())]

    base = {(mode, rate): at(truth, mode, rate) for mode in ("compression", "tension") for rate in (1e-4, 1e3)}
    b_qs = base[("compression", 1e-4)]
    assert round(b_qs["true_stress_MPa_mag"], 1) == 3.5 and round(b_qs["pressure_MPa"], 1) == 1.2

    def gain(params, mode, rate):
        return at(params, mode, rate)["true_stress_MPa_mag"] / base[(mode, rate)]["true_stress_MPa_mag"] - 1

    old = truth.with_effect("multiplicative_pressure_until_final5", alpha_p=0.5)
    assert 0.0 < gain(old, "compression", 1e-4) < 0.006 and 0.13 < gain(old, "compression", 1e3) < 0.155
    clean = generator.make_testset(tr, noisy=False)
    pred = run._bcpmat_predict(truth, clean)   # the same truth without the hidden term, bcpmat drivers
    ratio = {c.mode: [] for c in clean}
    for c, q in zip(clean, pred):
        i = int(np.searchsorted(c.true_strain, 0.12))
        ratio[c.mode].append(c.true_stress_Pa[i] / q[i])
    assert tr.hidden[0][0] == "pressure_additive" and round(tr.hidden[0][1]["alpha_add"], 2) == 0.24
    assert all(1.09 < x < 1.13 for x in ratio["compression"]) and all(0.89 < x < 0.93 for x in ratio["tension"])
    new = get_entry("pressure_dependent_flow").apply(truth, alpha_bj=0.24)
    for rate in (1e-4, 1e3):
        assert 0.09 < gain(new, "compression", rate) < 0.13 and -0.11 < gain(new, "tension", rate) < -0.07


def test_the_heldout_rule_development_study_as_the_docs_say():
    """docs/diagnostics.md "A refit that the held-out error does not support" (development figures for
    the run after the sixth, rebuilt from the records of the final runs 3-5, no diagnosis rerun): the
    rebuilt first round repeats every recorded one it rebuilds, and (H1) moves five false nulls to
    ``adequate`` (80055, 90116, 100064, 100091, 100156), one novel back stress that the frozen rule
    does not call detectable (100100) and two detectable alternative forms that read ``unexplained``
    (100031, 100135: wrong either way) to ``adequate``."""
    import heldout_dev

    out = heldout_dev.study()
    assert out == json.loads((RES / "heldout_dev" / "summary.json").read_text())
    rebuilt = {r: (v["check"]["rebuilt"], v["check"]["agrees with the record"]) for r, v in out["runs"].items()}
    assert rebuilt == {"final3": (165, 165), "final4": (166, 166), "final5": (172, 172)}
    moved = {m["seed"]: (m["kind"], m["rule"], m["h1"], m["detectable"]) for v in out["runs"].values() for m in v["moved"]}
    assert {s for s, m in moved.items() if m[0] == "null"} == {80055, 90116, 100064, 100091, 100156}
    assert moved[100100] == ("novel", "unexplained", "adequate", False)
    assert moved[100031] == moved[100135] == ("alt", "unexplained", "adequate", True)
    assert len(moved) == 8 and all(m[1:3] == ("unexplained", "adequate") for m in moved.values())


def test_the_sixth_final_run_so_far_as_the_docs_say():
    """docs/diagnostics.md "The sixth final run": the first 136 of its 206 trials at 5d026da (stopped when
    the session's time ran out; resumable), the table, the pressure trials and the false nulls."""
    import heldout_dev

    generator, run = _runner()
    rows = run.load_rows(RES / "final6")
    plan = generator.trial_plan("final6")
    assert len(rows) == 136 and set(rows) <= {p[0] for p in plan}
    assert {r["commit"][:7] for r in rows.values()} == {"5d026da"}
    s = run.summarise([rows[p[0]] for p in plan if p[0] in rows])
    assert _kn(s["null_false_missing_effect"]) == (2, 80) and _kn(s["null_false_unexplained"]) == (2, 80)
    assert [round(x, 3) for x in s["null_false_either"]["ci95"]] == [0.014, 0.123]
    assert _kn(s["detectable_top1"]) == (14, 14) and round(s["detectable_top1"]["ci95"][0], 3) == 0.768
    assert _kn(s["novel_unexplained"]) == (9, 16) and _kn(s["novel_wrong_name"]) == (0, 16)
    assert _kn(s["two_top_in_hidden"]) == (5, 5)
    assert s["median_cv_error_ratio_confirmed"] == pytest.approx(0.347, abs=5e-4) and s["n_confirmed"] == 22
    press = {x: (r["verdict"], r["top_effect"], r["detectable"]) for x, r in rows.items()
             if r["kind"] == "alt" and r["hidden"][0][0] == "pressure_saturating"}
    assert sorted(v for v in press.values() if v[2]) == [("missing_effect", "pressure_dependent_flow", True)] * 3
    false = sorted(x for x, r in rows.items() if r["kind"] == "null" and r["verdict"] != "adequate")
    assert false == [110015, 110094, 110112, 110115]
    th = load_thresholds()
    assert [x for x in false if heldout_dev.first_round(rows[x], th, True) == "adequate"] == [110115]


def test_the_seventh_final_run_as_the_docs_say():
    """docs/diagnostics.md "The seventh final run": all 206 trials at 39b6216 with rule (H1), the
    table, the false nulls, what (H1) did, the pressure trials, the detectable misses and the novel
    effects."""
    rows, s, on_file = _complete_run("final7", "39b6216")
    assert _kn(s["null_false_missing_effect"]) == (2, 120) and _kn(s["null_false_unexplained"]) == (0, 120)
    assert [round(x, 3) for x in s["null_false_either"]["ci95"]] == [0.002, 0.059]
    assert _kn(s["detectable_top1"]) == (19, 24) and _kn(s["detectable_wrong_name"]) == (1, 24)
    assert [round(x, 3) for x in s["detectable_top1"]["ci95"]] == [0.578, 0.929]
    assert _kn(s["novel_unexplained"]) == (11, 24) and _kn(s["novel_wrong_name"]) == (5, 24)
    assert [round(x, 3) for x in s["novel_unexplained"]["ci95"]] == [0.256, 0.672]
    assert [round(x, 3) for x in s["novel_wrong_name"]["ci95"]] == [0.071, 0.422]
    assert _kn(s["oracle_detectable_novel_unexplained"]) == (11, 18) and _kn(s["novel_detectable_unexplained"]) == (5, 8)
    assert _kn(s["two_top_in_hidden"]) == (4, 8)
    assert s["median_cv_error_ratio_confirmed"] == pytest.approx(0.494, abs=5e-4) and s["n_confirmed"] == 35
    assert round(s["trial_time_s"]["median"]) == 48 and round(s["trial_time_s"]["median_diagnose"]) == 38
    assert {nt: (_kn(d["null_false_either"]), _kn(d["detectable_top1"])) for nt, d in s["per_noise_type"].items()} == {
        "correlated": ((0, 37), (11, 12)), "mixed": ((1, 25), (5, 6)), "scatter": ((1, 25), (2, 4)),
        "white": ((0, 33), (1, 2))}
    assert round(on_file["wall_time_s"]) == 7283 and on_file["n_trials"] == 206
    # false nulls: named by refits the held-out error confirmed
    false = {x: (r["top_effect"], round(_ranked(r, r["top_effect"])["cv_error_ratio"], 2),
                 f"{_ranked(r, r['top_effect'])['p_refit']:.1e}")
             for x, r in rows.items() if r["kind"] == "null" and r["verdict"] != "adequate"}
    assert false == {120032: ("rate_dependent_modulus", 0.87, "3.4e-07"), 120087: ("pressure_dependent_flow", 0.89, "7.9e-04")}
    # (H1) acted on three trials
    h1 = sorted(x for x, r in rows.items() if "did not lower the held-out error" in (r["evidence"] or ""))
    assert h1 == [120012, 120120, 120167] and all(rows[x]["verdict"] == "adequate" for x in h1)
    assert rows[120012]["detectable"] and not rows[120120]["detectable"] and rows[120167]["kind"] == "two"
    # the pressure terms: every detectable one named
    press = [(r["verdict"], r["top_effect"]) for r in rows.values()
             if r["kind"] == "alt" and r["hidden"][0][0] == "pressure_saturating" and r["detectable"]]
    assert press == [("missing_effect", "pressure_dependent_flow")] * 6
    miss = {x: (r["hidden"][0][0], r["verdict"], r["top_effect"]) for x, r in rows.items()
            if r["kind"] == "alt" and r["detectable"] and not r["correct"]}
    assert miss == {120012: ("arrhenius_flow", "adequate", None), 120030: ("maxwell_network", "adequate", None),
                    120104: ("arrhenius_flow", "adequate", None), 120125: ("maxwell_network", "missing_effect", "second_flow_process"),
                    120146: ("arrhenius_flow", "unexplained", None)}
    by = s["novel_by_effect"]
    assert (by["mullins_damage"]["unexplained"], by["back_stress"]["unexplained"], by["rate_locking"]["unexplained"]) == (7, 4, 0)
    assert (by["back_stress"]["missing_effect"], by["back_stress"]["adequate"], by["rate_locking"]["adequate"]) == (3, 1, 7)
    named = {x: r["top_effect"] for x, r in rows.items() if r["kind"] == "novel" and r["verdict"] == "missing_effect"}
    assert set(named.values()) == {"yield_evolution"} and len(named) == 5
    lock = [r["clean_misfit_over_noise"] for r in rows.values() if r["kind"] == "novel" and r["hidden"][0][0] == "rate_locking"
            and r["verdict"] == "adequate"]
    assert round(min(lock), 2) == 0.03 and round(max(lock), 2) == 0.74


def test_the_conditions_development_study_as_the_docs_say():
    """docs/diagnostics.md "Held-out groups by condition: a development study on the seventh final run":
    19 trials of the seventh final run diagnosed again at c9ae39b, paired with their records (the study's
    summary.json is what conditions_dev.study() builds from the two trials.jsonl)."""
    s, rows, seconds = _paired_study("conditions_dev", "conditions_dev")
    assert s["n"] == 19 and s["commit"] == ["c9ae39b"]
    assert s["correct"] == {"alt": [0, 2, 2], "novel": [9, 9, 14], "null": [0, 1, 2], "two": [1, 1, 1]}
    assert _moved(s) == {
        120012: ("adequate", "temperature_dependent_flow"), 120032: ("rate_dependent_modulus", "unexplained"),
        120087: ("pressure_dependent_flow", "adequate"), 120146: ("unexplained", "temperature_dependent_flow")}
    assert round(_ranked(rows[120012], "temperature_dependent_flow")["cv_error_ratio"], 3) == 0.275
    assert round(_ranked(rows[120146], "temperature_dependent_flow")["cv_error_ratio"], 2) == 0.58
    assert round(_ranked(rows[120087], "pressure_dependent_flow")["cv_error_ratio"], 2) == 1.05
    r32 = _ranked(rows[120032], "rate_dependent_modulus")
    assert f"{r32['p_refit']:.1e}" == "3.9e-05" and round(r32["cv_error_ratio"], 2) == 0.99
    assert seconds == (1873, 1724)


def test_the_provisional_development_study_as_the_docs_say():
    """docs/diagnostics.md "A significant refit short of confirmation: a development study on the eighth
    final run": its 24 `unexplained` trials diagnosed again at b4a6677 (rule (H2)), paired with their
    records (summary.json is what provisional_dev.study() builds)."""
    s, rows, seconds = _paired_study("provisional_dev", "provisional_dev")
    assert s["n"] == 24 and s["commit"] == ["b4a6677"]
    assert s["correct"] == {"alt": [0, 3, 5], "novel": [16, 15, 16], "null": [0, 0, 1], "two": [0, 0, 2]}
    assert _moved(s) == {
        130042: ("unexplained", "yield_evolution"), 130082: ("unexplained", "yield_evolution"),
        130120: ("unexplained", "thermal_softening"), 130129: ("unexplained", "thermal_softening")}
    named = {x: (round(rows[x]["remainder"]["excess_left"], 3), round(rows[x]["cv_error_ratio"], 3))
             for x in (130042, 130082, 130120, 130129)}
    assert named == {130042: (0.101, 0.965), 130082: (0.065, 0.963), 130120: (0.033, 0.987), 130129: (0.266, 0.945)}
    # the provisional effects not named (a remainder round without a partial, i.e. confirmed, effect):
    # every one left more than half of its excess; the partial explanations (V1) as before
    left = {x: round(r["remainder"]["excess_left"], 2) for x, r in rows.items()
            if r["verdict"] == "unexplained" and r.get("remainder") and not r.get("partial_effect")}
    assert left == {130011: 0.78, 130022: 0.93, 130095: 0.68, 130113: 0.55, 130148: 1.16, 130200: 1.04}
    assert sorted(x for x, r in rows.items() if r.get("partial_effect")) == [130019, 130100, 130125, 130167, 130173]
    assert seconds == (2114, 2800)


def test_the_whitened_development_study_as_the_docs_say():
    """docs/diagnostics.md "The held-out error in the noise's metric: a development study on the ninth
    final run": the 50 trials with a significant first-round refit diagnosed again at 888f536 with
    cv_whitened_confirm_ratio = 0.9, paired with their records (summary.json is whitened_dev.study())."""

    s, rows, seconds = _paired_study("whitened_dev", "whitened_dev9")
    assert s["n"] == 50 and s["commit"] == ["888f536"]
    # what the rule moved, against the ninth final run without (H2)
    assert s["moved_by_rule"] == {140018: ["unexplained", "yield_evolution", True],
                                  140019: ["unexplained", "yield_evolution", False],
                                  140204: ["adequate", "yield_evolution", False]}
    named = {x: (round(rows[x]["cv_whitened_ratio"], 2), round(rows[x]["cv_error_ratio"], 2)) for x in (140018, 140019, 140204)}
    assert named == {140018: (0.78, 1.12), 140019: (0.89, 0.91), 140204: (0.74, 1.1)}
    assert round(_ranked(rows[140204], "second_flow_process")["cv_whitened_ratio"], 3) == 0.905
    assert rows[140130]["verdict"] == "missing_effect"                # the one null: unchanged
    # the whitened ratio is less contrasted than the NMAD ratio
    both = [(x["cv_error_ratio"], x["cv_whitened_ratio"]) for r in rows.values() for x in r["ranking"]
            if x.get("cv_whitened_ratio") is not None and x.get("cv_error_ratio") is not None]
    assert len(both) == 144 and sum(w < n for n, w in both) == 56
    right = [r for r in rows.values() if r["verdict"] == "missing_effect" and r["correct"]]
    assert len(right) == 33
    assert round(float(np.median([r["cv_whitened_ratio"] for r in right])), 2) == 0.44
    assert round(float(np.median([r["cv_error_ratio"] for r in right])), 2) == 0.32
    assert rows[140012]["top_effect"] == "temperature_dependent_flow"
    assert (round(rows[140012]["cv_error_ratio"], 2), round(rows[140012]["cv_whitened_ratio"], 2)) == (0.10, 0.79)


def test_the_start_shapes_development_study_as_the_docs_say():
    """docs/diagnostics.md "Shared start shapes in the lack of fit: a development study on the ninth
    final run": 16 oracle-detectable `adequate` non-null trials and all 120 nulls diagnosed again at
    888f536 with start_basis.patch (summary.json is start_dev.study())."""

    s, rows, _seconds = _paired_study("start_dev", "start_dev9")
    assert s["n"] == 136 and s["commit"] == ["888f536"]
    assert s["correct"] == {"alt": [0, 0, 9], "novel": [0, 1, 6], "null": [119, 118, 120], "two": [0, 1, 1]}
    assert _moved(s) == {
        140011: ("adequate", "unexplained"), 140107: ("adequate", "second_flow_process"),
        140181: ("adequate", "unexplained"), 140204: ("adequate", "unexplained")}
    assert f"{rows[140011]['lof']['p_value']:.2g}" == "5.5e-09"
    assert rows[140011]["noise_found"]["classes"]["quasi-static"]["start_transient_percent"] < 0.005
    assert round(rows[140107]["cv_error_ratio"], 2) == 0.56
    sfp = _ranked(rows[140204], "second_flow_process")
    assert f"{sfp['p_refit']:.2g}" == "8.2e-25" and round(sfp["cv_error_ratio"], 3) == 0.999
    assert rows[140130]["verdict"] == "missing_effect"                # the run's false null, unchanged
    below_005, below_05, median = _null_lof_calibration(rows, _runner()[1].load_rows(RES / "final9"))
    assert below_005 == (0, 0) and below_05 == (2, 1)
    assert median == (0.57, 0.60)
    assert (RES / "start_dev9" / "start_basis.patch").read_text().count("start*{name}") == 1
    # the five right names at risk (remainder round unexplained, kept by V1): all kept
    n, named, _seconds = _paired_study("start_dev", "start_dev9_named", by_folder=True)
    assert n["n"] == 5 and n["moved"] == {} and all(p["correct_after"] for p in n["trials"].values())
    left = {x: round(r["remainder"]["excess_left"], 3) for x, r in named.items()}
    assert left == {140010: 0.007, 140012: 0.063, 140082: 0.206, 140141: 0.209, 140146: 0.012}
    assert named[140012]["remainder"]["verdict"] == "adequate"


def test_the_start_shapes_study_on_all_206_trials_as_the_docs_say():
    """docs/diagnostics.md, the same study's end: the other 65 non-null trials rerun with the patch at
    4b610a7 (start_dev9_rest/), the two losses diagnosed again without it (start_dev9_control/), and
    the goal figures of all 206 trials against the ninth run read without (H2)."""
    import start_dev

    s, rows, _seconds = _paired_study("start_dev", "start_dev9_rest", by_folder=True)
    assert s["n"] == 65 and s["commit"] == ["4b610a7"]
    assert s["correct"] == {"alt": [22, 21, 40], "novel": [10, 13, 18], "two": [5, 5, 7]}
    moved = _moved(s)
    # (H2)'s four names, taken out after the ninth run, and the patch's one loss
    assert moved == {140019: ("yield_evolution", "unexplained"), 140057: ("yield_evolution", "unexplained"),
                     140179: ("yield_evolution", "unexplained"), 140079: ("second_flow_process", "unexplained"),
                     140163: ("viscous_network", "adequate")}
    before = _runner()[1].load_rows(RES / "final9")
    assert rows[140163]["detectable"] and round(rows[140163]["oracle_noncentrality"]) == 710
    vn_b, vn_a = _ranked(before[140163], "viscous_network"), _ranked(rows[140163], "viscous_network")
    assert (f"{vn_b['p_value']:.2g}", f"{vn_a['p_value']:.2g}") == ("0.00066", "0.0023")
    # without the patch both losses read what the ninth run read
    c, crow, _ = _paired_study("start_dev", "start_dev9_control", by_folder=True)
    assert c["commit"] == ["4b610a7"] and c["moved"] == {} and sorted(crow) == [140163, 140181]
    assert crow[140163]["top_effect"] == "viscous_network" and crow[140181]["verdict"] == "adequate"
    # all 206 trials with the patch
    pooled = start_dev.pooled_rows()
    assert sorted(pooled) == sorted(before)
    g = _runner()[1].summarise(list(pooled.values()))
    assert _kn(g["null_false_either"]) == (2, 120) and _kn(g["detectable_top1"]) == (21, 27)
    assert _kn(g["novel_unexplained"]) == (14, 24) and _kn(g["novel_wrong_name"]) == (0, 24)
    assert _kn(g["two_top_in_hidden"]) == (6, 8)
    # the shipped method: the ninth run with (H2)'s four names read `unexplained`
    assert set(start_dev.H2_NAMES) == set(moved) - {140163}
    b = _runner()[1].summarise(list(start_dev.shipped_rows().values()))
    assert (_kn(b["null_false_either"]), _kn(b["detectable_top1"]), _kn(b["novel_unexplained"]),
            _kn(b["novel_wrong_name"]), _kn(b["two_top_in_hidden"])) == ((1, 120), (22, 27), (13, 24), (0, 24), (5, 8))


def test_the_single_start_column_study_as_the_docs_say():
    """docs/diagnostics.md, "A single start column": all 206 trials of the ninth run diagnosed again at
    4b610a7 with start1_basis.patch (one shared start column, no covariates), against the shipped
    method's reading of the run (start_dev.shipped_rows); not adopted (140173 lost)."""
    import start_dev
    from paired import answer as paired_answer

    s, rows, _seconds = _paired_study("start_dev", "start1_dev9", by_folder=True)
    assert s["n"] == 206 and s["commit"] == ["4b610a7"]
    assert sum(r["kind"] == "null" for r in rows.values()) == 120
    patch = (RES / "start1_dev9" / "start1_basis.patch").read_text()
    assert patch.count('names.append("start*1")') == 1 and "start*{name}" not in patch
    shipped = start_dev.shipped_rows()
    assert set(rows) == set(shipped)
    moved = {x: (paired_answer(shipped[x]), paired_answer(r)) for x, r in rows.items()
             if paired_answer(shipped[x]) != paired_answer(r)}
    assert moved == {140011: ("adequate", "unexplained"), 140107: ("adequate", "second_flow_process"),
                     140204: ("adequate", "unexplained"), 140130: ("pressure_dependent_flow", "adequate"),
                     140173: ("unexplained", "second_flow_process")}
    pr = (_ranked(shipped[140130], "pressure_dependent_flow"), _ranked(rows[140130], "pressure_dependent_flow"))
    assert [f"{r['p_refit']:.2g}" for r in pr] == ["0.00047", "0.0018"]
    # the loss: a novel back stress named by its refit (score p not significant after Holm), under a
    # noise fit whose start transient fell 1.27 % -> 0.30 % and did not converge
    lost = rows[140173]
    assert (lost["noise_type"], lost["design"]["n_curves"], lost["design"]["temperatures"]) == ("white", 6, [253.0, 293.0])
    assert "white 0.27%" in lost["describe"]
    sfp = _ranked(lost, "second_flow_process")
    assert (f"{sfp['p_adjusted']:.2g}", f"{sfp['p_refit']:.2g}", f"{sfp['cv_error_ratio']:.2f}") == ("0.065", "0.00029", "0.62")
    qs = [r["noise_found"]["classes"]["quasi-static"]["start_transient_percent"] for r in (shipped[140173], lost)]
    assert [round(x, 2) for x in qs] == [1.27, 0.30] and lost["noise_found"]["converged"] is False
    # the four-column patch's two losses are not lost
    assert rows[140163]["top_effect"] == "viscous_network" and rows[140181]["verdict"] == "adequate"
    run = _runner()[1]
    a, b = run.summarise(list(rows.values())), run.summarise([shipped[x] for x in rows])
    figs = ("null_false_either", "detectable_top1", "novel_unexplained", "novel_wrong_name", "two_top_in_hidden")
    assert [_kn(b[k]) for k in figs] == [(1, 120), (22, 27), (13, 24), (0, 24), (5, 8)]
    assert [_kn(a[k]) for k in figs] == [(0, 120), (22, 27), (13, 24), (1, 24), (6, 8)]
    below_005, below_05, median = _null_lof_calibration(rows, shipped)
    assert below_005 == (0, 0) and below_05 == (2, 0)
    assert median == (0.57, 0.58)


def test_the_eighth_final_run_as_the_docs_say():
    """docs/diagnostics.md "The eighth final run": all 206 trials at f19f485 (held-out confirmation by
    conditions, trimmed ratio; novel rate hardening), the table, the false nulls, the misses and the
    novel effects."""
    rows, s, on_file = _complete_run("final8", "f19f485")
    assert _kn(s["null_false_missing_effect"]) == (1, 120) and _kn(s["null_false_unexplained"]) == (1, 120)
    assert [round(x, 3) for x in s["null_false_either"]["ci95"]] == [0.002, 0.059]
    assert _kn(s["detectable_top1"]) == (22, 27) and _kn(s["detectable_wrong_name"]) == (1, 27)
    assert [round(x, 3) for x in s["detectable_top1"]["ci95"]] == [0.619, 0.937]
    assert _kn(s["novel_unexplained"]) == (16, 24) and _kn(s["novel_wrong_name"]) == (2, 24)
    assert [round(x, 3) for x in s["novel_unexplained"]["ci95"]] == [0.447, 0.844]
    assert _kn(s["oracle_detectable_novel_unexplained"]) == (16, 19)
    assert _kn(s["two_top_in_hidden"]) == (5, 8)
    assert s["median_cv_error_ratio_confirmed"] == pytest.approx(0.428, abs=5e-4) and s["n_confirmed"] == 35
    assert round(s["trial_time_s"]["median"]) == 38 and round(s["trial_time_s"]["median_diagnose"]) == 30
    assert round(on_file["wall_time_s"]) == 6554 and on_file["n_trials"] == 206
    false = {x: (r["verdict"], r["top_effect"]) for x, r in rows.items() if r["kind"] == "null" and r["verdict"] != "adequate"}
    assert false == {130072: ("unexplained", None), 130187: ("missing_effect", "network_temperature")}
    assert round(rows[130072]["lof"]["p_value"], 4) == 0.004
    assert round(_ranked(rows[130187], "network_temperature")["cv_error_ratio"], 2) == 0.58
    miss = {x: (r["hidden"][0][0], r["verdict"], r["top_effect"]) for x, r in rows.items()
            if r["kind"] == "alt" and r["detectable"] and not r["correct"]}
    assert miss == {130042: ("yield_rational", "unexplained", None), 130061: ("eyring_beta", "adequate", None),
                    130082: ("yield_rational", "unexplained", None), 130125: ("maxwell_network", "unexplained", None),
                    130139: ("maxwell_network", "missing_effect", "second_flow_process")}
    arr = [r["correct"] for r in rows.values() if r["kind"] == "alt" and r["hidden"][0][0] == "arrhenius_flow" and r["detectable"]]
    assert arr == [True] * 5
    by = s["novel_by_effect"]
    assert (by["back_stress"]["unexplained"], by["mullins_damage"]["unexplained"], by["rate_hardening"]["unexplained"]) == (8, 6, 2)
    assert by["rate_hardening"]["adequate"] == 5
    hard = [r["clean_misfit_over_noise"] for r in rows.values() if r["kind"] == "novel"
            and r["hidden"][0][0] == "rate_hardening" and r["verdict"] == "adequate"]
    assert round(min(hard), 2) == 0.12 and round(max(hard), 2) == 0.76


def test_the_ninth_final_run_as_the_docs_say():
    """docs/diagnostics.md "The ninth final run": all 206 trials at 94f3669 (rule (H2) on), the table,
    the false null, the misses, the novel effects, and what the run reads without (H2) (every name
    with a held-out ratio above cv_confirm_ratio came from (H2); without it that trial reads
    `unexplained`), the reason (H2) was taken out again."""
    rows, s, on_file = _complete_run("final9", "94f3669")
    assert _kn(s["null_false_missing_effect"]) == (1, 120) and _kn(s["null_false_unexplained"]) == (0, 120)
    assert [round(x, 3) for x in s["null_false_either"]["ci95"]] == [0.0, 0.046]
    assert _kn(s["detectable_top1"]) == (22, 27) and _kn(s["detectable_wrong_name"]) == (0, 27)
    assert _kn(s["novel_unexplained"]) == (10, 24) and _kn(s["novel_wrong_name"]) == (3, 24)
    assert [round(x, 3) for x in s["novel_unexplained"]["ci95"]] == [0.221, 0.634]
    assert _kn(s["oracle_detectable_novel_unexplained"]) == (10, 19)
    assert _kn(s["novel_detectable_unexplained"]) == (9, 9) and _kn(s["two_top_in_hidden"]) == (5, 8)
    assert s["median_cv_error_ratio_confirmed"] == pytest.approx(0.360, abs=5e-4) and s["n_confirmed"] == 38
    assert round(s["trial_time_s"]["median"]) == 36 and round(s["trial_time_s"]["median_diagnose"]) == 29
    assert round(on_file["wall_time_s"]) == 5570
    false = {x: (r["verdict"], r["top_effect"]) for x, r in rows.items() if r["kind"] == "null" and r["verdict"] != "adequate"}
    assert false == {140130: ("missing_effect", "pressure_dependent_flow")}
    assert round(_ranked(rows[140130], "pressure_dependent_flow")["cv_error_ratio"], 2) == 0.63
    miss = {x: (r["hidden"][0][0], r["verdict"]) for x, r in rows.items() if r["kind"] == "alt" and r["detectable"] and not r["correct"]}
    assert miss == {140030: ("maxwell_network", "unexplained"), 140102: ("rate_power_modulus", "adequate"),
                    140139: ("maxwell_network", "adequate"), 140153: ("eyring_beta", "adequate"),
                    140204: ("eyring_beta", "adequate")}
    by = s["novel_by_effect"]
    assert [(by[k]["unexplained"], by[k]["adequate"], by[k]["missing_effect"]) for k in
            ("back_stress", "mullins_damage", "rate_hardening")] == [(4, 2, 2), (5, 2, 1), (1, 7, 0)]
    # (H2)'s names: a held-out ratio above cv_confirm_ratio = 0.9 (a confirmation needs <= 0.9)
    h2 = {x: (r["top_effect"], r["correct"], round(r["remainder"]["excess_left"], 2)) for x, r in rows.items()
          if r["verdict"] == "missing_effect" and r["cv_error_ratio"] > 0.9}
    assert h2 == {140019: ("yield_evolution", False, 0.46), 140057: ("yield_evolution", False, 0.4),
                  140079: ("second_flow_process", False, 0.0), 140179: ("yield_evolution", False, 0.29)}
    assert {rows[x]["kind"] for x in h2} == {"novel", "alt"} and not any(rows[x]["detectable"] for x in h2)


def test_the_operating_curve_of_alpha_as_the_docs_say():
    """docs/diagnostics.md "The operating curve of alpha": the eighth and ninth runs' records read
    again by verdict.decide at four levels (alpha_dev.py, no diagnosis rerun); the committed summary
    is what the script writes now, the check at the shipped level, and the pooled figures."""
    import alpha_dev
    import start_dev

    s = alpha_dev.study()
    assert json.loads((RES / "alpha_dev" / "summary.json").read_text()) == json.loads(json.dumps(s))
    # at the shipped level the re-reading gives the recorded answers, but for an invalid refit not on
    # file (130088) and the ninth run's (H2) names, which the shipped method reads `unexplained`
    assert s["check"]["final8"]["disagree"] == [130088]
    assert s["check"]["final8"]["trials"] + s["check"]["final9"]["trials"] == 412
    # the two detectable misses whose right name is there but short of the level (the docs' figures)
    shipped = start_dev.shipped_rows()
    near = {x: (f"{c['p_adjusted']:.2g}", f"{c['p_refit']:.2g}", f"{c['cv_error_ratio']:.2f}") for x, c in
            ((140153, _ranked(shipped[140153], "second_flow_process")), (140102, _ranked(shipped[140102], "rate_dependent_modulus")))}
    assert near == {140153: ("0.03", "0.0024", "0.48"), 140102: ("0.081", "0.0095", "0.83")}
    assert s["check"]["final9"]["disagree"] == sorted(start_dev.H2_NAMES)
    pooled = {a: s["by_level"][str(a)]["pooled"] for a in alpha_dev.LEVELS}
    keys = ("null_false_either", "detectable_top1", "detectable_wrong_name", "novel_unexplained", "novel_named")
    assert [pooled[0.005][k] for k in keys] == [[3, 240, 0], [44, 54, 0], [1, 54, 0], [28, 48, 0], [2, 48, 0]]
    assert [pooled[0.01][k] for k in keys] == [[4, 240, 0], [45, 54, 1], [1, 54, 0], [28, 48, 0], [2, 48, 0]]
    assert [pooled[0.02][k] for k in keys] == [[5, 240, 0], [45, 54, 1], [1, 54, 0], [29, 48, 0], [3, 48, 1]]
    assert [pooled[0.05][k] for k in keys] == [[7, 240, 1], [46, 54, 2], [2, 54, 1], [29, 48, 0], [3, 48, 1]]
    # the detectable alternative forms that move at 0.05: two right names (140102 a rate power-law
    # modulus, 140153 an Eyring process) and a wrong one (130061, an Eyring process), none of them
    # with its second round on file
    moved = {m["seed"]: (m["at_level"], m["second_round_known"]) for m in s["moved"]["0.05"]
             if m["kind"] == "alt" and m["detectable"]}
    assert moved == {130061: ("viscous_network", False), 140102: ("rate_dependent_modulus", False),
                     140153: ("second_flow_process", False)}
    # the novel misses of the ninth run are below detection: clean misfit 0.1-1.8 x the noise
    misses = [r for r in shipped.values() if r["kind"] == "novel" and not r["correct"]]
    assert len(misses) == 11 and not any(r["detectable"] for r in misses)
    assert [round(f(r["clean_misfit_over_noise"] for r in misses), 1) for f in (min, max)] == [0.1, 1.8]


def test_the_tenth_final_run_as_the_docs_say():
    """docs/diagnostics.md "The tenth final run": all 206 trials at 3b41707, the shipped method (the
    first 150 in one session, the other 56 resumed from the same commit); the table, the misses, the
    novel names, and the figures pooled with the shipped reading of the eighth and ninth runs."""
    import start_dev

    _, run = _runner()
    rows, s, _ = _complete_run("final10", "3b41707")
    assert _kn(s["null_false_either"]) == (0, 120) and round(s["null_false_either"]["ci95"][1], 3) == 0.030
    assert _kn(s["detectable_top1"]) == (19, 23) and [round(x, 3) for x in s["detectable_top1"]["ci95"]] == [0.612, 0.95]
    assert _kn(s["detectable_wrong_name"]) == (0, 23)
    assert _kn(s["novel_unexplained"]) == (11, 24) and [round(x, 3) for x in s["novel_unexplained"]["ci95"]] == [0.256, 0.672]
    assert _kn(s["novel_wrong_name"]) == (2, 24) and _kn(s["oracle_detectable_novel_unexplained"]) == (11, 19)
    assert _kn(s["novel_detectable_unexplained"]) == (4, 5) and _kn(s["two_top_in_hidden"]) == (7, 8)
    assert s["median_cv_error_ratio_confirmed"] == pytest.approx(0.430, abs=5e-4) and s["n_confirmed"] == 32
    assert round(s["trial_time_s"]["median"]) == 39 and round(s["trial_time_s"]["median_diagnose"]) == 32
    assert round(s["trial_time_s"]["total"]) == 15109
    miss = {x: (r["hidden"][0][0], r["verdict"], r.get("partial_effect")) for x, r in rows.items()
            if r["kind"] == "alt" and r["detectable"] and not r["correct"]}
    assert miss == {150139: ("maxwell_network", "unexplained", "viscous_network"),
                    150153: ("eyring_beta", "unexplained", None),
                    150163: ("maxwell_network", "unexplained", "second_flow_process"),
                    150189: ("network_exp_temperature", "unexplained", None)}
    assert round(rows[150163]["clean_misfit_over_noise"], 1) == 24.3
    named = {x: (r["hidden"][0][0], r["top_effect"], r["detectable"]) for x, r in rows.items()
             if r["kind"] == "novel" and r["verdict"] == "missing_effect"}
    assert named == {150043: ("rate_hardening", "temperature_dependent_flow", False),
                     150057: ("back_stress", "yield_evolution", False)}
    # pooled with the eighth run and the ninth read without (H2) (the shipped method on all three)
    f8 = run.summarise(list(run.load_rows(RES / "final8").values()))
    f9 = run.summarise(list(start_dev.shipped_rows().values()))
    pooled = {k: [sum(_kn(x[k])[i] for x in (f8, f9, s)) for i in (0, 1)]
              for k in ("detectable_top1", "null_false_either", "novel_unexplained", "novel_wrong_name",
                        "detectable_wrong_name")}
    assert pooled == {"detectable_top1": [63, 77], "null_false_either": [3, 360], "novel_unexplained": [40, 72],
                      "novel_wrong_name": [4, 72], "detectable_wrong_name": [1, 77]}
    # Clopper-Pearson 95 % bounds of the pooled figures
    from scipy.stats import beta
    assert [round(beta.ppf(0.025, 63, 15), 3), round(beta.ppf(0.975, 64, 14), 3)] == [0.714, 0.897]
    assert round(beta.ppf(0.975, 4, 357), 3) == 0.024
    # the pooled detectable misses: six of the 14 are Maxwell networks (Limitations)
    shipped = {**run.load_rows(RES / "final8"), **start_dev.shipped_rows(), **rows}
    misses = {x: (r["hidden"][0][0], r["verdict"]) for x, r in shipped.items()
              if r["kind"] == "alt" and r["detectable"] and not r["correct"]}
    assert len(misses) == 14
    assert {x: v for x, (h, v) in misses.items() if h == "maxwell_network"} == {
        130125: "unexplained", 130139: "missing_effect", 140030: "unexplained", 140139: "adequate",
        150139: "unexplained", 150163: "unexplained"}
