"""Development study: does a significant misfit remain after the top effect is added?

    python benchmarks/diagnosis_benchmark/remainder_dev.py --out FILE.jsonl SEED [SEED ...]

Per seed (of the plans final2, final3, final4 or dev): the trial's noisy test set and baseline
(``generator``), then ``fits.diagnostics.diagnose(..., auto=True)``: the greedy forward selection
that adds the top confirmed effect and ranks the catalogue again on the model with it (at most
``auto_max_steps`` rounds).  One JSON line per seed with every round's verdict, top effect and
lack-of-fit p and statistic (T, df).  The question it answers (docs/diagnostics.md, "The remainder after the top
effect"): when the first round names an effect, is the second round on the model with it
``adequate`` (the effect explains the misfit), ``missing_effect`` (a second effect) or
``unexplained`` (a remainder no catalogue effect explains), for alternative forms of catalogue
effects against effects outside the catalogue?  Seeds already in FILE are skipped (a rerun resumes).
"""
from __future__ import annotations

import one_thread  # noqa: F401 - first, before numpy: one BLAS/numba thread per process

import argparse  # noqa: E402
import json  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parents[1]))


def one(spec) -> dict:
    import generator as g
    from fits.diagnostics import diagnose

    seed, kind, effect = spec
    t0 = time.perf_counter()
    tr = g.draw_trial(seed, kind, effect)
    d = diagnose(g.make_testset(tr, noisy=True), g.baseline_params(tr), auto=True, progress=None, suggest=False)
    rounds = [{"model": st.model.name, "verdict": st.verdict["verdict"], "top_effect": st.verdict.get("top_effect"),
               "lof_p": st.lof.get("p_value"), "lof_T": st.lof.get("T"), "lof_df": st.lof.get("df"),
               "cv_error_ratio": st.confirmations.get(st.verdict.get("top_effect"), {}).get("cv_error_ratio"),
               "confirmed": st.verdict.get("confirmed"), "evidence": st.verdict.get("evidence")}
              for st in d.steps + ([d.remainder] if d.remainder is not None
                                   and all(s is not d.remainder for s in d.steps) else [])]
    import subprocess

    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                            cwd=HERE.parents[1]).stdout.strip()
    return {"seed": seed, "commit": commit, "kind": tr.kind, "hidden": [h for h, _ in tr.hidden], "expected": tr.expected,
            "variant": tr.variant, "noise_type": tr.noise_type, "verdict": d.verdict, "insufficient": d.insufficient,
            "rounds": rounds, "elapsed_s": time.perf_counter() - t0}


def main(argv=None):
    import generator as g

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True)
    ap.add_argument("seeds", nargs="+", type=int)
    a = ap.parse_args(argv)
    plans = g.specs_by_seed("final2", "final3", "final4", "dev")
    unknown = [s for s in a.seeds if s not in plans]
    if unknown:
        sys.exit(f"remainder_dev: seed(s) {unknown} are in none of the plans final2, final3, final4, dev")
    out = Path(a.out)
    done = {json.loads(x)["seed"] for x in out.read_text().splitlines() if x.strip()} if out.exists() else set()
    for seed in a.seeds:
        if seed in done:
            continue
        try:
            row = one(plans[seed])
        except Exception as exc:  # noqa: BLE001 - a study: record the failure and go on
            row = {"seed": seed, "error": f"{type(exc).__name__}: {exc}"}
        with open(out, "a") as fh:
            fh.write(json.dumps(row) + "\n")
        print(seed, row.get("kind"), row.get("expected"), " -> ".join(
            f"{r['verdict']}:{r['top_effect']}" for r in row.get("rounds", [])) or row.get("error"),
            f"({row.get('elapsed_s', 0):.0f} s)", flush=True)


if __name__ == "__main__":
    main()
