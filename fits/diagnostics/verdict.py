"""Verdicts (``missing_effect``, ``adequate``, ``unexplained``, ``insufficient_data``) from the
ranking, the confirmation refits and the lack-of-fit test, with the thresholds frozen in
``thresholds.json`` (its SHA-256 is held by ``tests/fits/test_diagnostics_thresholds.py``)."""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

__all__ = ["load_thresholds", "decide", "with_remainder", "excess_left", "p_text", "p_eq", "THRESHOLDS_FILE", "VERDICTS"]

VERDICTS = ("missing_effect", "adequate", "unexplained", "insufficient_data")

THRESHOLDS_FILE = Path(__file__).with_name("thresholds.json")


def load_thresholds(path=None, **override) -> dict:
    th = json.loads(Path(path or THRESHOLDS_FILE).read_text())
    th.pop("_doc", None)
    th.update(override)
    return th


def decide(scores, confirmations: dict, lof: dict, th: dict, noise: dict | None = None) -> dict:
    """The verdict.

    * significant = identifiable candidates with Holm-adjusted score-test p < ``alpha``;
    * refitted (in ``core``) = the top ``top_k_refit`` identifiable candidates by score whenever the
      lack-of-fit p or some candidate's unadjusted score p is below ``screen_alpha`` (a screen: it
      only chooses what to refit);
    * confirmed = refitted candidates whose nonlinear likelihood-ratio test after the refit (F on the
      whitened RSS) has p < ``alpha`` / (number refitted) (Bonferroni) and whose cross-validated error
      ratio (held-out NMAD with / without the effect over the held-out groups, without the group
      where the effect gains most and the one where it loses most: ``confirm.trimmed_ratio``,
      ``core._confirmation``) is <= ``cv_confirm_ratio``;
    * ``missing_effect`` if any is confirmed: the top effect is the confirmed one whose refit lowers
      the whitened residual sum of squares most (the nonlinear likelihood-ratio ordering); another
      confirmed candidate whose refitted whitened RSS is within ``ambiguity_rss_gap`` (relative) of
      the top's, or any significant candidate whose projected signature has |cos| >
      ``ambiguity_cos`` with it, "cannot be told apart with these tests";
    * else ``unexplained`` if the misfit is significant (lack-of-fit test at ``lof_alpha``, a
      significant score that no valid refit contradicts, or a refit whose likelihood-ratio p is below
      ``alpha`` / (number refitted) and whose held-out error ratio is below
      ``refit_evidence_cv_ratio`` = 1 but above ``cv_confirm_ratio``), else ``adequate``.
      A refit tests the score's hypothesis without its linearisation, so a valid refit (one that
      ended at or below the baseline's objective: a nested optimum) whose likelihood-ratio test is
      not significant overrules its significant score; the report names it.  So does (H1) a
      significant refit that does not lower the held-out error at all (ratio >= 1): the in-sample
      likelihood ratio of a refit is anti-conservative on correlated noise (the fifth final run's
      four false `unexplained` nulls, held-out 1.02-1.32; ``heldout_dev.py``).  (A rate-dependent
      modulus on a null of the second final run scored p = 3.4e-6 (Holm) from a bootstrap sample
      whose fitted tail was far lighter than chi-square's 0.002, and its refit read p = 0.37.)
      A refit that ended above the baseline's objective did not converge and overrules nothing.

    Every p-value here is calibrated by the parametric bootstrap of the fitted noise (``ranking.py``).
    An ``unexplained`` verdict lists its reasons in ``reasons`` (the evidence is their sentence;
    ``with_remainder`` quotes them).
    """
    sig = [s for s in scores if s.identifiable and not s.error and s.p_adjusted < th["alpha"]]
    m = max(len(confirmations), 1)
    refit_sig = {e for e, c in confirmations.items() if c["p_refit"] < th["alpha"] / m}
    # (H1): a significant refit without held-out gain (ratio >= refit_evidence_cv_ratio, or none) is no evidence
    no_gain = {e for e in refit_sig if not _below(confirmations[e].get("cv_error_ratio"), th["refit_evidence_cv_ratio"])}
    overruled = [s for s in sig if s.effect in confirmations and (s.effect not in refit_sig or s.effect in no_gain)
                 and confirmations[s.effect].get("refit_valid", True)]
    sig_open = [s for s in sig if s not in overruled]
    conf = [s for s in scores if s.effect in refit_sig
            and _below(confirmations[s.effect]["cv_error_ratio"], th["cv_confirm_ratio"], inclusive=True)]
    out = {"significant": [s.effect for s in sig], "confirmed": [s.effect for s in conf],
           "lack_of_fit_significant": bool(lof.get("significant")), "ambiguous_with": [], "evidence": "",
           "reasons": []}
    if conf:
        top = min(conf, key=lambda s: confirmations[s.effect]["rss_ratio_refit"])
        rt = confirmations[top.effect]["cv_error_ratio"]
        rss_top = confirmations[top.effect]["rss_ratio_refit"]
        amb = []
        sig_n = {x.effect for x in sig}
        conf_n = {x.effect for x in conf}
        for s in [x for x in scores if x.effect in sig_n or x.effect in conf_n]:
            if s.effect == top.effect:
                continue
            cos = float(abs(np.dot(s.direction, top.direction))) if s.direction is not None and top.direction is not None else 0.0
            close = s.effect in conf_n and (confirmations[s.effect]["rss_ratio_refit"] - rss_top) <= th["ambiguity_rss_gap"] * rss_top
            if close or cos > th["ambiguity_cos"]:
                amb.append({"effect": s.effect, "cos": cos,
                            "cv_error_ratio": confirmations.get(s.effect, {}).get("cv_error_ratio")})
        out.update(verdict="missing_effect", top_effect=top.effect, ambiguous_with=amb,
                   evidence=(f"score test p {p_eq(top.p_value)} (Holm-adjusted {p_text(top.p_adjusted)}); refitted, "
                             f"likelihood-ratio p {p_eq(confirmations[top.effect]['p_refit'])}; "
                             f"the whitened residual sum of squares falls to {rss_top:.2f} x and the held-out error to {rt:.2f} x "
                             f"the baseline's (over the held-out groups without the best and the worst; median {confirmations[top.effect]['cv_median_ratio']:.2f} x; "
                             f"pooled {confirmations[top.effect]['cv_nmad_ratio']:.2f} x: weighted-mean CV NMAD "
                             f"{confirmations[top.effect]['cv_nmad']:.2f} % vs "
                             f"{confirmations[top.effect]['cv_nmad_baseline']:.2f} %)"))
    elif lof.get("significant") or sig_open or (refit_sig - no_gain):
        why = []
        if lof.get("significant"):
            why.append(f"lack-of-fit test p {p_eq(lof['p_value'])}"
                       + (" (pure error from replicates included)" if lof.get("pure_error") else ""))
        if confirmations:
            why.append("refitted but not confirmed (refit p / held-out ratio): " + ", ".join(
                f"{e} ({p_text(c['p_refit'], '.2g')} / {_ratio_text(c.get('cv_error_ratio'))})" for e, c in confirmations.items()))
        elif sig_open:
            why.append("significant score but not refitted: " + ", ".join(s.effect for s in sig_open))
        out.update(verdict="unexplained", top_effect=None, reasons=why,
                   evidence="significant misfit that no catalogue effect explains: " + "; ".join(why))
    else:
        out.update(verdict="adequate", top_effect=None,
                   evidence=(f"no candidate significant at {th['alpha']:g} (Holm) and no lack of fit "
                             f"(p = {lof.get('p_value', 1.0):.3g}) beyond the noise found in the data"
                             + (f" ({noise['text']})" if noise and noise.get("text") else "")
                             + "".join(f"; the score test of {s.effect} was significant (Holm-adjusted p "
                                       f"{p_eq(s.p_adjusted)}) but its refit was not (likelihood-ratio p "
                                       f"{p_eq(confirmations[s.effect]['p_refit'])})" for s in overruled
                                       if s.effect not in no_gain)
                       + "".join(f"; the refit of {e} was significant (likelihood-ratio p "
                                 f"{p_eq(confirmations[e]['p_refit'])}) but did not lower the held-out error "
                                 f"(ratio {_ratio_text(confirmations[e].get('cv_error_ratio'))})"
                                 for e in sorted(no_gain))))
    out["overruled"] = [s.effect for s in overruled]
    out["refit_without_heldout_gain"] = sorted(no_gain)
    return out


def _below(x, limit: float, inclusive: bool = False) -> bool:
    """``x < limit`` (``<=`` if ``inclusive``) for a held-out ratio that may be missing or not finite
    (then False: no gain)."""
    return x is not None and math.isfinite(x) and (x <= limit if inclusive else x < limit)


def p_text(p, fmt: str = ".3g") -> str:
    """A p-value for a sentence: ``< 1e-300`` when it underflowed to 0 (the tail of the chi-square
    fitted to the bootstrap, ``ranking.tail_pvalue``, is then below double precision), else ``fmt``."""
    if p is None or (isinstance(p, float) and math.isnan(p)):
        return "-"
    return "< 1e-300" if p == 0 else format(p, fmt)


def p_eq(p, fmt: str = ".3g") -> str:
    """``= 0.0123`` or ``< 1e-300`` (see :func:`p_text`): for "p {p_eq(x)}" in a sentence."""
    t = p_text(p, fmt)
    return t if t.startswith("<") else "= " + t


def _ratio_text(x) -> str:
    return f"{x:.2f}" if x is not None and math.isfinite(x) else "not computed"


def excess_left(first_lof: dict, second_lof: dict) -> float:
    """The share of the first round's misfit beyond the noise that remains once its top effect X is added:

        excess_left = max(T_2 - df_2, 0) / (T_1 - df_1)                                         (V1)

    T_1, df_1 the lack-of-fit statistic and its degrees of freedom on the baseline (``ranking.py``,
    T_lof = ||Pi_A e0||^2, whitened by the noise found under it), T_2, df_2 the same on the model with
    X (its own noise).  Under the noise T ~ chi2(df), so T - df estimates the noncentrality: the misfit
    in units of the noise.  Infinite when the first round shows no excess (T_1 <= df_1: X was named on
    its score alone, and nothing says it explains a misfit that the second round finds)."""
    e1 = float(first_lof.get("T", 0.0)) - float(first_lof.get("df", 0))
    if not e1 > 0:
        return math.inf
    return max(float(second_lof.get("T", 0.0)) - float(second_lof.get("df", 0)), 0.0) / e1


def with_remainder(first: dict, second: dict, first_lof: dict, second_lof: dict, cv_ratio: float, th: dict) -> dict:
    """The verdict of the first round once its top effect X has been added: ``second`` is the round on
    the model with X (the catalogue ranked again, ``core.diagnose``), ``first_lof`` / ``second_lof``
    the two rounds' lack-of-fit results, ``cv_ratio`` X's held-out error ratio (reported).

    A named effect must explain the misfit.  X stays the answer (``missing_effect``) when the round
    on the model with it reads ``adequate`` (nothing left), ``missing_effect`` (a second catalogue
    effect, reported as the remainder), or ``unexplained`` while X removed most of the misfit
    (``excess_left`` (V1) <= ``remainder_excess_ratio``; the remainder is reported beside it: a
    catalogue effect in another functional form than the data's leaves a significant remainder of
    the form's difference).  When a significant misfit that no catalogue effect explains remains
    *and* most of it is still there, the verdict is ``unexplained`` and X is reported as a partial
    explanation (``partial_effect``): on the third final run effects outside the catalogue (a back
    stress, Mullins damage) were named as a catalogue effect that lowered the held-out error by
    12-16 % only, while a significant misfit remained.

    The figure was the held-out error ratio (``remainder_cv_ratio`` = 0.5) in the fourth final run;
    the held-out error holds the noise as well as the misfit, and on that run the rule made three
    right names partial, two of which had removed most of the misfit (an exponential network
    temperature: held-out 0.52, excess left 0.09; an Eyring process with a rational yield evolution,
    named by the latter: 0.67, 0.18), while the novel effects it caught left 0.58-0.94 of their
    excess (``remainder_dev.py`` on final4; docs/diagnostics.md).
    """
    out = dict(first)
    left = excess_left(first_lof, second_lof)
    out["remainder"] = {"model": f"+{first['top_effect']}", "verdict": second["verdict"],
                        "top_effect": second.get("top_effect"), "evidence": second.get("evidence", ""),
                        "excess_left": None if math.isinf(left) else left}   # None: no excess in the first round
    if second["verdict"] != "unexplained" or left <= th["remainder_excess_ratio"]:
        return out
    x = first["top_effect"]
    reasons = second.get("reasons", [])
    rest = "; ".join(reasons)
    share = ("the first round's lack of fit showed no excess over the noise for it to explain" if math.isinf(left)
             else f"{100 * left:.0f} % of it remains (more than {th['remainder_excess_ratio']:g} of the first "
                  "round's lack-of-fit excess over its degrees of freedom)")
    out.update(verdict="unexplained", top_effect=None, partial_effect=x, ambiguous_with=[], reasons=reasons,
               evidence=(f"significant misfit that no catalogue effect explains: {x} explains part of it (confirmed; "
                         f"held-out error {cv_ratio:.2f} x the baseline's), and with {x} added the misfit is still "
                         f"significant ({rest}) and {share}. First round: {first['evidence']}"))
    return out

