"""Chapter 10 (surrogates side by side): the sentences chosen from the records of
:mod:`cranelib.studies.comparison` (tested on both sides in ``tests/book/test_wording.py``), the selections of
those records the chapter states, and its tables."""

from __future__ import annotations

import numpy as np

from ...studies.comparison import MAX_REPLICATES_NEEDED, paired_difference, paired_ratio
from ...studies.reproduce import check_heldout
from ...paper.numbers import PAPER
from ...studies.comparison import percentile_of
from ..glue import fmt_pct, fmt_sci, fmt_time, glue_text, table
from ..params import parameter_errors

__all__ = ["paper_position_phrase", "design_phrase", "failure_sentence", "verdict_text", "check_parameters", "values",
           "per_regressor", "pooled", "medians", "one_per_regressor", "worst_record", "summary_table",
           "mode_share_table", "learning_table", "velocity_table", "timing_table", "paired_phrase", "ranking_table",
           "design_effect_word", "design_effect_sentence", "design_table", "replicate_counts",
           "learning_replicates_phrase", "truncation_phrase", "needed_words",
           "rank_intervals", "design_ratios", "mode_share_sentence", "mean_mode_shares", "raised_by_designs",
           "shortfalls_sentence"]


def paper_position_phrase(share_below: float) -> str:
    """Where the paper's R² falls in a replicate distribution, from the share of replicates below it."""
    if share_below <= 0.0:
        return "below every replicate"
    if share_below >= 1.0:
        return "above every replicate"
    return f"above {share_below:.0%} of the replicates"


def design_phrase(tail_random: float, tail_design: float) -> str:
    """Whether a design lowers the far-tail error of the random design (by more than 10 %)."""
    if not (np.isfinite(tail_random) and np.isfinite(tail_design)):
        return "cannot be compared on"
    return "lowers" if tail_design < 0.9 * tail_random else "does not lower"


def failure_sentence(fails: list, factor: float = 5.0) -> str:
    """A sentence on :func:`failing_configurations` (its ``factor``): how many, and the worst one."""
    if not fails:
        return f"no held-out curve has a largest error above {factor:g} times the median curve's"
    f = fails[0]
    n = len(fails)
    head = f"{n} held-out curve{'s' if n > 1 else ''} ha{'ve' if n > 1 else 's'} a largest error above {factor:g} times"
    where = (f"outside the training domain in {', '.join(f['outside'])}" if f.get("outside")
             else "inside the training domain")
    return (f"{head} the median curve's; the worst, {f['max_error'] * 1e3:.3g} mm, is a configuration at Mahalanobis "
            f"distance {f['distance']:.3g} whose {f['extreme_input']} lies {f['z'][f['extreme_input']]:+.2f} σ from its "
            f"mean, {where}")


def verdict_text(r2_values, paper_r2: float, best: str, best_fl: float, lm_fl: float, second: str | None = None,
                 lead=None, *, lead_lm=None) -> str:
    """The chapter's one-line verdict: in how many replicates the paper's network with the paper's training
    (``lm-mlp``) reaches the paper's R² (``r2_values``, its replicates' paper-R²), and which regressor ranks
    first by the fluctuation R²; with ``second`` and ``lead`` (the paired interval of ``best`` minus
    ``second``, :func:`cranelib.studies.comparison.stats.paired_difference`) whether that first place is
    distinguishable at these replicates; with ``lead_lm`` (the paired interval of ``best`` minus ``lm-mlp``, when
    ``best`` is not ``lm-mlp`` and ``lm-mlp`` is not ``second``) against the paper's training too."""
    v = np.asarray(r2_values, dtype=float)
    k, n = int(np.sum(v >= paper_r2)), v.size
    how = "in every one" if k == n else ("in none" if k == 0 else f"in {k} of them")
    lead_words = ("the paper's training ranks first" if best == "lm-mlp"
                  else f"{best} ranks first ({fmt_sci(best_fl, near_one=True)}) ahead of the paper's training")
    out = (f"Over {n} replicates the paper's network trained as the paper does (lm-mlp) reaches "
           f"R² ≥ {paper_r2:g} {how} (median fluctuation R² {fmt_sci(lm_fl, near_one=True)}); by the fluctuation "
           f"R², {lead_words}")
    if second is not None and lead is not None:
        out += f"; paired over the replicates, {best} against {second}: {paired_phrase(lead)}"
    if lead_lm is not None and best != "lm-mlp" and second != "lm-mlp":
        out += f"; {best} against lm-mlp: {paired_phrase(lead_lm)}"
    return out


def mean_mode_shares(records, ranked) -> dict:
    """``{regressor: mean over its replicates of the per-mode share of the regression error}`` (each adds to 1)."""
    return {n: np.mean(values(records, "mode_error_share", n), axis=0) for n in ranked}


def mode_share_sentence(shares: dict) -> str:
    """Which KL coordinate carries the largest share of each regressor's error (``shares``: :func:`mean_mode_shares`),
    grouped: ``"KL coordinate 1 carries the largest share of the error for every regressor (from 85 % to 95 %)"``, or
    per coordinate ``"KL coordinate 1 for lm-mlp, gp (85 % to 91 %) and KL coordinate 3 for rbf (41 %)"``."""
    groups: dict = {}
    for n, s in shares.items():
        s = np.asarray(s, dtype=float)
        k = int(np.argmax(s))
        groups.setdefault(k, []).append((n, float(s[k])))

    def span(items):
        lo, hi = fmt_pct(min(x for _, x in items)), fmt_pct(max(x for _, x in items))
        return lo if lo == hi else f"from {lo} to {hi}"

    if len(groups) == 1:
        (k, items), = groups.items()
        who = "every regressor" if len(items) > 1 else items[0][0]
        return f"KL coordinate {k + 1} carries the largest share of the error for {who} ({span(items)})"
    parts = [f"KL coordinate {k + 1} for {', '.join(n for n, _ in items)} ({span(items)})"
             for k, items in sorted(groups.items())]
    return "the largest share of the error lies on " + "; ".join(parts)


def raised_by_designs(ratios: dict) -> list:
    """``[(design, regressor, PairedInterval)]`` where a training design raises the far-tail error
    (:func:`design_effect_word`; ``ratios``: :func:`design_ratios`)."""
    return [(d, n, iv) for d, per in ratios.items() for n, iv in per.items() if design_effect_word(iv) == "raises"]


def shortfalls_sentence(share_lm, tail_ratio: float, n_small: int, small_fl: float, raised, v_fl: dict,
                        d_fl: float) -> str:
    """Where the chapter's surrogates fail, in one clause for the verdict: the KL coordinate that carries the paper
    network's error (``share_lm``, its mean shares), the far-tail curves' error against the others' (``tail_ratio``;
    NaN leaves it out), the paper's network with the fewest simulations (``small_fl``, its fluctuation R² at
    ``n_small``), every design that raises a far-tail error (``raised``, :func:`raised_by_designs`), and the velocity
    surrogates' fluctuation R² range (``v_fl``) beside the displacement's ``d_fl``."""
    share = np.asarray(share_lm, dtype=float)
    k = int(np.argmax(share))
    parts = [f"KL coordinate {k + 1} carries {fmt_pct(share[k])} of lm-mlp's error"]
    if np.isfinite(tail_ratio):
        if tail_ratio > 1.1:
            parts.append(f"its far-tail curves err {tail_ratio:.2g} times as much as the others (median)")
        elif tail_ratio < 1 / 1.1:
            parts.append(f"its far-tail curves err less than the others ({tail_ratio:.2g} times, median)")
        else:
            parts.append("its far-tail curves err about as much as the others (median)")
    parts.append(f"with {n_small} simulations lm-mlp reaches a fluctuation R² of {fmt_sci(small_fl, near_one=True)}")
    if raised:
        parts.append("; ".join(f"the {d} design raises {n}'s far-tail error ({iv.mean:.2f}×)" for d, n, iv in raised))
    else:
        parts.append("no training design raises a far-tail error")
    lo, hi = min(v_fl.values()), max(v_fl.values())
    vel = (f"a fluctuation R² of {fmt_sci(hi, near_one=True)}" if f"{lo:.3g}" == f"{hi:.3g}"
           else f"fluctuation R² from {fmt_sci(lo, near_one=True)} to {fmt_sci(hi, near_one=True)}")
    parts.append(f"the velocity surrogates reach {vel} (the displacement {fmt_sci(d_fl, near_one=True)})")
    return "where it falls short: " + "; ".join(parts)


# ------------------------------------------------------------------ parameters
def check_parameters(p: int, n_samples: int, n_heldout: int, sizes, design_n: int) -> None:
    """The chapter's size checks (a :class:`~cranelib.book.ParameterError` naming the bad value): the
    hold-out of :func:`~cranelib.studies.reproduce.check_heldout`, and ``p`` below every training size."""
    with parameter_errors():
        check_heldout(n_samples, n_heldout)
        if min(list(sizes) + [n_samples - n_heldout, design_n]) <= p:
            raise ValueError(f"p = {p} is invalid; allowed range: p < every training size (cmp_sizes, cmp_design_n, "
                             "n_samples - n_heldout)")


# ------------------------------------------------------------------ selections of the study records
def values(records, key: str, regressor: str | None = None, **where) -> list:
    """``r[key]`` of every record of ``regressor`` (any when None) whose fields equal ``where``, in order."""
    return [r[key] for r in records if (regressor is None or r["regressor"] == regressor)
            and all(r[k] == v for k, v in where.items())]


def per_regressor(records, key: str, regressors) -> dict:
    """``{regressor: values(records, key, regressor)}`` in the order of ``regressors``."""
    return {n: values(records, key, n) for n in regressors}


def pooled(records, key: str, regressors) -> dict:
    """``{regressor: one array}``: the per-record arrays ``r[key]`` of each regressor concatenated."""
    return {n: np.concatenate(values(records, key, n)) for n in regressors}


def medians(records, key: str, regressors) -> dict:
    """``{regressor: median of r[key]}`` over its records (e.g. the fit times of the replicates)."""
    return {n: float(np.median(values(records, key, n))) for n in regressors}


def one_per_regressor(records, key: str, **where) -> dict:
    """``{regressor: r[key]}`` of the records whose fields equal ``where`` (one record per regressor)."""
    return {r["regressor"]: r[key] for r in records if all(r[k] == v for k, v in where.items())}


def worst_record(records, regressor: str, key: str = "max_error") -> dict:
    """The record of ``regressor`` with the largest ``key``."""
    return max((r for r in records if r["regressor"] == regressor), key=lambda r: r[key])


def rank_intervals(records, ranked, key: str = "r2_fluctuation") -> dict:
    """``{(a, b): PairedInterval of a - b}`` of ``key`` for each regressor and the next in ``ranked``, paired on
    the replicate."""
    return {(a, b): paired_difference(records, key, {"regressor": a}, {"regressor": b})
            for a, b in zip(ranked[:-1], ranked[1:])}


def design_ratios(records, ranked, designs, key: str = "tail_max_error") -> dict:
    """``{design: {regressor: PairedInterval of random / design}}`` of ``key`` paired on the replicate, for
    every design but ``"random"``; a regressor is left out where no replicate has finite values of both."""
    out = {}
    for d in designs:
        if d == "random":
            continue
        out[d] = {}
        for n in ranked:
            try:
                out[d][n] = paired_ratio(records, key, {"regressor": n, "design": "random"},
                                         {"regressor": n, "design": d})
            except ValueError:
                continue
    return out


# ------------------------------------------------------------------ tables (Markdown)
def summary_table(ranked, s_fl: dict, s_r2: dict, s_err: dict) -> str:
    """Per regressor (in ``ranked`` order): fluctuation R² (median, 5–95 %, worst), the paper's R² median and
    the largest error (median, worst; mm), from :func:`cranelib.studies.comparison.summarize` dicts."""
    rows = [[f"`{n}`", f"{s_fl[n]['median']:.5f}", f"{s_fl[n]['q05']:.5f} – {s_fl[n]['q95']:.5f}", f"{s_fl[n]['worst']:.5f}",
             f"{s_r2[n]['median']:.6f}", f"{s_err[n]['median'] * 1e3:.3g}", f"{s_err[n]['worst'] * 1e3:.3g}"] for n in ranked]
    return table(["regressor", "R² fl. median", "5–95 %", "worst", "paper's R² median", "max err. median (mm)",
                  "max err. worst (mm)"], rows, ["l"] + ["r"] * 6)


def mode_share_table(records, ranked, p: int, k: int = 4) -> str:
    """Mean share over the replicates of the regression error carried by each of the first ``min(p, k)`` KL
    coordinates (and the rest together), per regressor: each replicate's shares add to 1 over the ``p``
    coordinates, and so do their means (medians need not)."""
    k = min(p, k)
    shares = {n: np.mean(values(records, "mode_error_share", n), axis=0) for n in ranked}
    return table(["regressor"] + [f"mode {i + 1}" for i in range(k)] + [f"modes {k + 1}–{p}"] * (p > k),
                 [[f"`{n}`"] + [f"{v:.0%}" for v in shares[n][:k]] + [f"{shares[n][k:].sum():.0%}"] * (p > k)
                  for n in ranked], ["l"] + ["r"] * (k + (p > k)))


def replicate_counts(records, levels, by: str = "n_train") -> list:
    """The number of replicates (distinct ``replicate`` fields) in ``records`` at each of ``levels`` of ``by``."""
    return [len({r["replicate"] for r in records if r[by] == lev}) for lev in levels]


def learning_table(levels, med: dict, reach: dict, ranked, n_lc=None) -> str:
    """Median fluctuation R² at each training size (``med`` holds ``1 - R²``) and the size that matches
    ``lm-mlp`` at the largest (``reach``), per regressor; ``n_lc`` the replicates behind each median (one
    number for every size, or one per size: where the replicate study's records stand for a size,
    :func:`~cranelib.studies.comparison.with_reused`, its count)."""
    counts = [n_lc] * len(levels) if n_lc is None or np.ndim(n_lc) == 0 else list(n_lc)
    if len(counts) != len(levels):
        raise ValueError(f"n_lc = {n_lc!r} is invalid; allowed: one count, or one per size of {list(levels)!r}")
    head = (["regressor"] + [f"R² fl. at {n}" + (f" (median of {k})" if k else "") for n, k in zip(levels, counts)]
            + [f"simulations to match lm-mlp at {levels[-1]}"])
    rows = [[f"`{n}`"] + [f"{1 - e:.4f}" for e in med[n]]
            + [str(reach[n]) if reach[n] else f"more than {levels[-1]}"] for n in ranked]
    return table(head, rows, ["l"] + ["r"] * (len(head) - 1))


def _sizes_words(sizes) -> str:
    s = [str(n) for n in sizes]
    return s[0] if len(s) == 1 else ", ".join(s[:-1]) + " and " + s[-1]


def learning_replicates_phrase(levels, n_lc: int, reused, n_rep: int) -> str:
    """Which replicates make each learning-curve point: the learning curve's own ``n_lc`` at every size of
    ``levels`` but those in ``reused``, where the ``n_rep`` records of the replicate study stand (the same
    fits, not repeated)."""
    reused = [n for n in levels if n in set(reused)]
    own = [n for n in levels if n not in set(reused)]

    def reps(k):
        return f"{k} replicate{'s' if k != 1 else ''}"

    parts = []
    if own:
        where = "each size" if not reused else f"{_sizes_words(own)} simulations"
        parts.append(f"at {where}, {reps(n_lc)} of the learning curve's own (in each, nested training sets, the "
                     "first n rows of one pool, and one held-out set; seeded apart from the replicate study)")
    if reused:
        parts.append(f"at {_sizes_words(reused)}, the replicate study's {reps(n_rep)} above (the same fits, so the "
                     "same numbers; not fitted again)")
    return "; ".join(parts)


def truncation_phrase(p_vel: int, p_disp: int, p: int) -> str:
    """The orders ``Err(p) < tol`` needs for the velocity and the displacement (one rule, the same training
    curves) against the order ``p`` the chapter's displacement surrogates use."""
    use = ("the order the rule gives" if p == p_disp else
           f"{'more' if p > p_disp else 'fewer'} terms than the rule gives, the chapter's parameter")
    return (f"p = {p_vel} KL terms for the velocity and p = {p_disp} for the displacement on the same training "
            f"curves; the displacement surrogates above use p = {p}, {use}")


def paired_phrase(iv, scale: float = 1.0, unit: str = "") -> str:
    """A paired comparison in words (``iv`` a :class:`~cranelib.studies.comparison.stats.PairedInterval`
    of a difference, shown times ``scale`` in ``unit``): ahead or behind when its interval excludes 0, "not
    distinguishable at these replicates" when it covers 0, no interval from one replicate."""
    m = f"{iv.mean * scale:.2g}{unit}"
    if not iv.has_interval:
        return f"one replicate, no interval (difference {m})"
    ci = f"{iv.level * 100:.0f} % interval {iv.lo * scale:.2g} to {iv.hi * scale:.2g}{unit}"
    if iv.covers(0.0):
        return f"not distinguishable at these replicates (difference {m}, {ci})"
    return f"{'ahead' if iv.mean > 0 else 'behind'} by {abs(iv.mean) * scale:.2g}{unit} ({ci})"


def ranking_table(ranked, intervals: dict) -> str:
    """Markdown: each regressor against the next in ``ranked``, the paired difference of the fluctuation R²
    over the replicates (``intervals[(a, b)]``, a ``PairedInterval`` of ``a - b``) and its verdict."""
    rows = []
    for a, b in zip(ranked[:-1], ranked[1:]):
        iv = intervals[(a, b)]
        ci = f"{iv.lo:.2g} to {iv.hi:.2g}" if iv.has_interval else "none (one replicate)"
        word = ("one replicate" if not iv.has_interval else "not distinguishable at these replicates"
                if iv.covers(0.0) else ("ahead" if iv.mean > 0 else "behind"))
        rows.append([f"`{a}` − `{b}`", f"{iv.mean:.2g}", ci, word, needed_words(iv)])
    return table(["pair (ranked by median)", "mean paired difference of R² fl.", "95 % interval", "verdict",
                  "replicates that would decide it (estimate)"], rows, ["l", "r", "r", "l", "r"])


def needed_words(iv) -> str:
    """:meth:`~cranelib.studies.comparison.stats.PairedInterval.replicates_needed` in words: ``"about 37"``,
    ``"decided at 12"`` (this many or fewer), ``"more than 100,000"``, ``"–"`` without an interval."""
    n = iv.replicates_needed()
    if n != n:
        return "–"
    if n == float("inf"):
        return f"more than {MAX_REPLICATES_NEEDED:,}"
    if not iv.covers(0.0 if not iv.ratio else 1.0) and n <= iv.n:
        return f"decided at {iv.n}"
    return f"about {int(n):,}"


def design_effect_word(iv) -> str:
    """What a design does to the far-tail error, from the paired ratio random / design (``PairedInterval``
    of :func:`~cranelib.studies.comparison.stats.paired_ratio`): "lowers" (ratio above 1/0.9), "raises"
    (below 0.9) or "barely changes"; "not distinguishable at these replicates" when its interval covers 1."""
    if iv.covers(1.0):
        return "not distinguishable at these replicates"
    if iv.mean > 1 / 0.9:
        return "lowers"
    if iv.mean < 0.9:
        return "raises"
    return "barely changes"


def design_effect_sentence(design: str, ratios: dict) -> str:
    """One sentence on a training design for every regressor: ``ratios[regressor]`` the paired ratio of the
    far-tail error, random design over ``design`` (``PairedInterval``; > 1: the design lowers it)."""
    groups: dict = {}
    for name, iv in ratios.items():
        groups.setdefault(design_effect_word(iv), []).append(name)

    def item(name):
        iv = ratios[name]
        ci = (f", {iv.level * 100:.0f} % interval {iv.lo:.2f}–{iv.hi:.2f}×" if iv.has_interval else "")
        return f"{name} ({iv.mean:.2f}×{ci})"

    verbs = {"lowers": "lowers {it} for", "raises": "raises {it} for", "barely changes": "barely changes {it} for",
             "not distinguishable at these replicates": "is not distinguishable from the random design at these "
                                                         "replicates for"}
    parts = [verbs[w].format(it="the far-tail error" if not k else "it") + " " + ", ".join(item(n) for n in groups[w])
             for k, w in enumerate(w for w in verbs if w in groups)]
    if not parts:
        return f"The {design} design cannot be compared on the far tail (no held-out input lies there)."
    return f"The {design} design " + "; ".join(parts) + "."


def design_table(ranked, designs, d_tail: dict, order, ratios: dict) -> str:
    """Markdown: per regressor the median far-tail error of the random design (mm) and, per other design,
    the paired factor random / design (> 1: the design lowers the error) with its interval."""
    others = [d for d in designs if d != "random"]
    rows = []
    for n in ranked:
        row = [f"`{n}`", f"{d_tail[n][order.index('random')] * 1e3:.3g}"]
        for d in others:
            iv = ratios[d].get(n)
            row.append("no far-tail input" if iv is None else
                       f"{iv.mean:.2f}×" + (f" ({iv.lo:.2f}–{iv.hi:.2f})" if iv.has_interval else ""))
        rows.append(row)
    return table(["regressor", "random: far-tail error (mm)"] + [f"{d}: factor" for d in others], rows,
                 ["l"] + ["r"] * (1 + len(others)))


def velocity_table(vel, d_fl: dict) -> str:
    """The velocity study's records (best fluctuation R² first) beside the displacement's ``d_fl``."""
    return table(["regressor", "velocity: R² fl.", "velocity: paper's R²", "velocity: max err. (mm/s)", "displacement: R² fl."],
                 [[f"`{r['regressor']}`", f"{r['r2_fluctuation']:.4f}", f"{r['r2']:.5f}", f"{r['max_error'] * 1e3:.3g}",
                   f"{d_fl[r['regressor']]:.4f}"] for r in sorted(vel, key=lambda r: -r["r2_fluctuation"])],
                 ["l", "r", "r", "r", "r"])


def timing_table(ranked, fit_med: dict, t_pred: dict, n_train: int, n_replicates: int) -> str:
    """Median fit time over ``n_replicates`` (``n_train`` curves) and the time to predict 1000 curves."""
    return table(["regressor", f"fit on {n_train} curves (median of {n_replicates})", "predict 1000 curves"],
                 [[f"`{n}`", fmt_time(fit_med[n]), fmt_time(t_pred[n])] for n in ranked], ["l", "r", "r"])


def glue_ranking(records, ranked, rank_iv: dict, lm_r2) -> tuple:
    """Glue the ranking's words (the first and second regressors, their paired interval, the error's mode shares,
    where the paper's R² falls among lm-mlp's replicates ``lm_r2``); return ``(lead_lm, shares)``: the paired
    interval of the first minus lm-mlp (None where lm-mlp is first) and :func:`mean_mode_shares`."""
    glue_text("best", ranked[0])
    glue_text("second", ranked[1])
    glue_text("lead_paired", paired_phrase(rank_iv[(ranked[0], ranked[1])]))
    lead_lm = None if ranked[0] == "lm-mlp" else paired_difference(records, "r2_fluctuation", {"regressor": ranked[0]},
                                                                   {"regressor": "lm-mlp"})
    shares = mean_mode_shares(records, ranked)
    glue_text("mode_words", mode_share_sentence(shares))
    glue_text("paper_position", paper_position_phrase(percentile_of(PAPER["r2"], lm_r2)))
    return lead_lm, shares
