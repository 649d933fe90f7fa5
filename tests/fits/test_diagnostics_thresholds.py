"""The decision thresholds are frozen: the file's bytes (SHA-256) and every value are checked, not only
its keys.  They were frozen before the seventh final run of the diagnosis benchmark
(plan final7, docs/diagnostics.md: refit_evidence_cv_ratio added for rule (H1), every other value as in
the fifth and sixth final runs, benchmarks/results/diagnostics_v2/final5 and final6) and the benchmark
uses them unchanged.
Changing any of them means rerunning that benchmark and updating this test and the docs."""
from __future__ import annotations

import hashlib

from fits.diagnostics import load_thresholds
from fits.diagnostics.verdict import THRESHOLDS_FILE

SHA256 = "37e4aadca329f19938faebb934dd3321129017483390680bacbb6734538b9b0e"

FROZEN = {
    "alpha": 0.005, "lof_alpha": 0.005, "lof_degree": 3, "replicate_degree": 4, "noise_dynamic_rate": 100.0,
    "noise_transient_strain": 0.03, "scatter_prior_percent": 2.5, "scatter_prior_dof": 2.0,
    "bootstrap_replicates": 200, "bootstrap_seed": 20260, "bootstrap_fisher_steps": 5, "bootstrap_degenerate_mean": 0.01,
    "lambda_identifiable": 9.0, "score_max_steps": 10.0, "top_k_refit": 3, "screen_alpha": 0.05,
    "polish_iterations": 4, "gls_iterations": 12, "cv_confirm_ratio": 0.9, "refit_evidence_cv_ratio": 1.0, "remainder_excess_ratio": 0.5,
    "ambiguity_cos": 0.9, "ambiguity_rss_gap": 0.05, "auto_max_steps": 3, "baseline_max_nfev": 1000, "refit_max_nfev": 300,
    "cv_max_nfev": 100, "min_overlap_strain": 0.01, "baseline_gn_gain_max": 0.1, "finding_z": 3.0,
    "finding_rel": 0.2, "detectable_k": 2.0,
}


def test_thresholds_file_is_the_frozen_one():
    assert hashlib.sha256(THRESHOLDS_FILE.read_bytes()).hexdigest() == SHA256


def test_threshold_values():
    assert load_thresholds() == FROZEN
