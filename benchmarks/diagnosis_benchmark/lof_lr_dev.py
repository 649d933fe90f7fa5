"""Development study of the likelihood-ratio form of the lack of fit (``fits/diagnostics/lof.py``) on
benchmark trials, without the rest of a diagnosis (no refits, no cross-validation).

    python benchmarks/diagnosis_benchmark/lof_lr_dev.py --cache DIR --out FILE.jsonl SEED [SEED ...]

Per seed (of the plans final2, final3 or dev): the trial's noisy test set (``generator``), the
baseline fit as ``diagnose`` makes it (its default free parameters, ``baseline_max_nfev``), the
GLS baseline (``ranking.whitened_baseline``), then ``lack_of_fit_lr`` with the frozen bootstrap settings.
The fits are cached in DIR (pickles), so a changed test statistic is re-evaluated in seconds.  One
JSON line per seed: LR, df, the calibrated and the empirical p-value, the bootstrap sample's mean
and the noise fitted under the baseline alone.  The development results in
``benchmarks/results/diagnostics_v2/lof_lr_dev/`` were made with it (docs/diagnostics.md, section 5).
"""
from __future__ import annotations

import one_thread  # noqa: F401 - first, before numpy: one BLAS/numba thread per process

import argparse  # noqa: E402
import json  # noqa: E402
import pickle  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parents[1]))


def inputs(seed: int, plans: dict, cache: Path):
    """(ns, r, J, B, G) of ``ranking.analyse`` at the GLS baseline of trial ``seed`` (cached)."""
    import generator as g
    from fits.diagnostics import load_thresholds, ranking
    from fits.diagnostics.confirm import fit_model
    from fits.diagnostics.core import default_free
    from fits.diagnostics.problem import Problem

    f = cache / f"{seed}.inputs.pkl"
    if f.exists():
        return pickle.loads(f.read_bytes())
    th = load_thresholds()
    tr = g.draw_trial(*plans[seed])
    ts = g.make_testset(tr, noisy=True)
    start = g.baseline_params(tr)
    P = Problem(ts, None)
    base = fit_model(P, "baseline", start, default_free(start, ts), None, int(th["baseline_max_nfev"]))
    rows = P.rows
    B = ranking.shared_basis(P, int(th["lof_degree"]))[0][rows]
    G = ranking.replicate_basis(P, int(th["replicate_degree"]))[0][rows]
    base = ranking.whitened_baseline(P, base, B, G, th, None, start)
    out = (ranking._noise_structure(P, base.pred, th), base.r[rows],
           ((P.w / P.scale)[:, None] * base.interior_J())[rows], B, G)
    f.write_bytes(pickle.dumps(out))
    return out


def main(argv=None):
    import generator as g
    from fits.diagnostics import load_thresholds
    from fits.diagnostics.lof import lack_of_fit_lr
    from fits.diagnostics.ranking import tail_pvalue

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cache", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("seeds", nargs="+", type=int)
    a = ap.parse_args(argv)
    cache = Path(a.cache)
    cache.mkdir(parents=True, exist_ok=True)
    th = load_thresholds()
    plans = g.specs_by_seed("final2", "final3", "dev")
    with open(a.out, "a") as fh:
        for seed in a.seeds:
            ns, r, J, B, G = inputs(seed, plans, cache)
            t0 = time.perf_counter()
            res = lack_of_fit_lr(ns, r, J, B, G, int(th["bootstrap_replicates"]), int(th["bootstrap_seed"]),
                                 int(th["bootstrap_fisher_steps"]))
            p, pe = tail_pvalue(res.lr["lof"], res.samples["lof"], res.df["lof"], float(th["bootstrap_degenerate_mean"]))
            row = {"seed": seed, "kind": plans[seed][1], "effect": plans[seed][2], "LR": res.lr["lof"], "df": res.df["lof"],
                   "p_value": p, "p_bootstrap": pe, "sample_mean": float(res.samples["lof"].mean()),
                   "null_noise": res.null_noise.text(), "lr_time_s": time.perf_counter() - t0}
            fh.write(json.dumps(row) + "\n")
            fh.flush()
            print(f"{seed} {row['kind']}: LR {row['LR']:.1f}/{row['df']} p {p:.3g} (empirical {pe:.3g}), "
                  f"sample mean {row['sample_mean']:.1f} ({row['lr_time_s']:.0f} s)", flush=True)


if __name__ == "__main__":
    main()
