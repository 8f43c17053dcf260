"""Chapter 10 (surrogates side by side): the sentences chosen from the records of
:mod:`cranelib.studies.comparison` (tested on both sides in ``tests/test_wording.py``), the selections of
those records the chapter states, and its tables."""

from __future__ import annotations

import numpy as np

from ...studies.reproduce import check_heldout
from ..glue import fmt_time, table
from ..params import parameter_errors

__all__ = ["paper_position_phrase", "design_phrase", "failure_sentence", "verdict_text", "check_parameters", "values",
           "per_regressor", "pooled", "medians", "one_per_regressor", "worst_record", "summary_table",
           "mode_share_table", "learning_table", "velocity_table", "timing_table"]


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


def verdict_text(r2_values, paper_r2: float, best: str, best_fl: float, lm_fl: float) -> str:
    """The chapter's one-line verdict: in how many replicates the paper's network with the paper's training
    (``lm-mlp``) reaches the paper's R² (``r2_values``, its replicates' paper-R²), and which regressor ranks
    first by the fluctuation R²."""
    v = np.asarray(r2_values, dtype=float)
    k, n = int(np.sum(v >= paper_r2)), v.size
    how = "in every one" if k == n else ("in none" if k == 0 else f"in {k} of them")
    lead = ("the paper's training ranks first" if best == "lm-mlp"
            else f"{best} ranks first ({best_fl:.4f}) ahead of the paper's training")
    return (f"over {n} replicates the paper's network trained as the paper does (lm-mlp) reaches "
            f"R² ≥ {paper_r2:g} {how} (median fluctuation R² {lm_fl:.4f}); by the fluctuation R², {lead}")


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


# ------------------------------------------------------------------ tables (Markdown)
def summary_table(ranked, s_fl: dict, s_r2: dict, s_err: dict) -> str:
    """Per regressor (in ``ranked`` order): fluctuation R² (median, 5–95 %, worst), the paper's R² median and
    the largest error (median, worst; mm), from :func:`cranelib.studies.comparison.summarize` dicts."""
    rows = [[f"`{n}`", f"{s_fl[n]['median']:.5f}", f"{s_fl[n]['q05']:.5f} – {s_fl[n]['q95']:.5f}", f"{s_fl[n]['worst']:.5f}",
             f"{s_r2[n]['median']:.6f}", f"{s_err[n]['median'] * 1e3:.3g}", f"{s_err[n]['worst'] * 1e3:.3g}"] for n in ranked]
    return table(["regressor", "R² fl. median", "5–95 %", "worst", "paper's R² median", "max err. median (mm)",
                  "max err. worst (mm)"], rows, ["l"] + ["r"] * 6)


def mode_share_table(records, ranked, p: int, k: int = 4) -> str:
    """Median share of the regression error carried by each of the first ``min(p, k)`` KL coordinates (and
    the rest together), per regressor."""
    k = min(p, k)
    shares = {n: np.median(values(records, "mode_error_share", n), axis=0) for n in ranked}
    return table(["regressor"] + [f"mode {i + 1}" for i in range(k)] + [f"modes {k + 1}–{p}"] * (p > k),
                 [[f"`{n}`"] + [f"{v:.0%}" for v in shares[n][:k]] + [f"{shares[n][k:].sum():.0%}"] * (p > k)
                  for n in ranked], ["l"] + ["r"] * (k + (p > k)))


def learning_table(levels, med: dict, reach: dict, ranked) -> str:
    """Median fluctuation R² at each training size (``med`` holds ``1 - R²``) and the size that matches
    ``lm-mlp`` at the largest (``reach``), per regressor."""
    return table(["regressor"] + [f"R² fl. at {n}" for n in levels] + [f"simulations to match lm-mlp at {levels[-1]}"],
                 [[f"`{n}`"] + [f"{1 - e:.4f}" for e in med[n]] + [str(reach[n]) if reach[n] else f"more than {levels[-1]}"]
                  for n in ranked], ["l"] + ["r"] * (len(levels) + 1))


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
