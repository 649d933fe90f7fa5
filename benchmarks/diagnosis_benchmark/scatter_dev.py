"""Development study: does the specimen-scatter prior hide a misfit that acts as a whole-curve scale?

    python benchmarks/diagnosis_benchmark/scatter_dev.py --out FILE.jsonl --prior 0.25 SEED [SEED ...]

Per seed (of any plan of ``generator.trial_plan``): the trial's noisy test set and baseline
(``generator``), then ``fits.diagnostics.diagnose`` with the frozen thresholds except
``scatter_prior_percent`` (the centre of the weak prior on the specimen scatter, 2.5 % frozen;
``fits/diagnostics/noise.py``).  One JSON line per seed and prior: the verdict, top effect, lack-of-fit
p and the scatter of the noise fitted under the baseline.  The question (docs/diagnostics.md, "The
fourth final run"): were the additive pressure terms 90020 and 90149 missed because a per-curve
scale, pulled towards 2.5 % by the prior, takes up the offset between tension and compression?
A development study: it changes no threshold.  Seeds already in FILE with the same prior are skipped.
"""
from __future__ import annotations

import one_thread  # noqa: F401 - first, before numpy: one BLAS/numba thread per process

import argparse  # noqa: E402
import json  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parents[1]))

PLANS = ("final4", "novel_supplement", "final3")


def _spec(seed: int):
    import generator as g

    spec = g.specs_by_seed(*PLANS).get(seed)
    if spec is None:
        raise SystemExit(f"scatter_dev: seed {seed} is in none of the plans {', '.join(PLANS)}")
    return spec


def one(seed: int, prior: float, commit: str) -> dict:
    import generator as g
    from fits.diagnostics import diagnose

    spec = _spec(seed)
    t0 = time.perf_counter()
    tr = g.draw_trial(*spec)
    d = diagnose(g.make_testset(tr, noisy=True), g.baseline_params(tr), progress=None, suggest=False,
                 thresholds={"scatter_prior_percent": prior})
    st = d.steps[0] if d.steps else None
    return {"seed": seed, "prior_percent": prior, "commit": commit, "kind": tr.kind,
            "hidden": [h for h, _ in tr.hidden], "expected": tr.expected, "generated_scatter": tr.noise["scatter"],
            "verdict": d.verdict, "top_effect": d.top_effect, "partial_effect": d.partial_effect,
            "lof_p": st.lof.get("p_value") if st else None,
            "scatter_null_model_percent": (st.noise or {}).get("null_model", {}).get("scatter_percent") if st else None,
            "scatter_percent": (st.noise or {}).get("scatter_percent") if st else None,
            "elapsed_s": time.perf_counter() - t0}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True)
    ap.add_argument("--prior", type=float, required=True, help="scatter_prior_percent for this run (frozen: 2.5)")
    ap.add_argument("seeds", nargs="+", type=int)
    a = ap.parse_args(argv)
    out = Path(a.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    done = set()
    if out.is_file():
        done = {(r["seed"], r["prior_percent"]) for r in map(json.loads, out.read_text().splitlines()) if r}
    todo = [s for s in a.seeds if (s, a.prior) not in done]
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                            cwd=HERE.parents[1]).stdout.strip()
    print(f"{len(todo)} of {len(a.seeds)} seeds to run at scatter prior {a.prior} % (commit {commit})", flush=True)
    for k, s in enumerate(todo):
        r = one(s, a.prior, commit)
        with out.open("a") as f:
            f.write(json.dumps(r) + "\n")
        print(f"[{k + 1}/{len(todo)}] {s} {r['kind']} {r['hidden']}: {r['verdict']} {r['top_effect'] or ''} "
              f"(lof p {r['lof_p']:.3g}, null-model scatter {r['scatter_null_model_percent']:.2f} %, "
              f"{r['elapsed_s']:.0f} s)", flush=True)


if __name__ == "__main__":
    main()
