"""The two final diagnosis-benchmark runs that docs/diagnostics.md ("Results of the final run",
"Results of the second final run") quotes: their committed raw trials, summarised by the runner's
own summary code, give exactly the figures in the docs, every trial of a run ran at one commit, and
each plan is complete.  A rerun that changes a figure fails here until the docs are updated with it."""
from __future__ import annotations

import json
import os
import sys
from pathlib import Path

import pytest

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


@pytest.fixture(scope="module")
def summary():
    generator, run = _runner()
    rows = run.load_rows(RES)
    plan = generator.trial_plan("final")
    assert sorted(rows) == sorted(p[0] for p in plan)                       # 170 trials, none missing
    assert {r["commit"][:7] for r in rows.values()} == {"2adb7c9"}
    return run.summarise([rows[p[0]] for p in plan])


def _kn(x):
    return x["k"], x["n"]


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
