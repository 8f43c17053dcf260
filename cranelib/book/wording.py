"""Sentences the chapters fill in from numbers: each chooses its wording from the numbers it states, so
that it stays true for any numbers a chapter can produce (tested on both sides of every threshold in
``tests/book/test_wording.py``)."""

from __future__ import annotations

import numpy as np

from .glue import fmt_pct, fmt_sci

__all__ = ["order_phrase", "stop_phrase", "worst_coordinate_phrase", "dominance_phrase", "error_share_phrase",
           "verdict_word", "speed_phrase", "accuracy_phrase", "two_values_phrase", "largest_share_phrase",
           "scheme_matters_phrase"]

#: How far an observed convergence order may be from a theoretical one and still be called "that order".
ORDER_TOLERANCE = 0.3
#: The share of a set's squared error above which one configuration "dominates" it.
DOMINANCE_SHARE = 0.5


def order_phrase(observed: float, expected: float = 2.0) -> str:
    """``"keeps the second order (2.02)"`` or ``"shows an observed order of 0.69, not 2"``."""
    names = {1.0: "first", 2.0: "second", 3.0: "third", 4.0: "fourth"}
    if abs(observed - expected) <= ORDER_TOLERANCE:
        name = names.get(float(expected), f"{expected:g}th")
        return f"keeps the {name} order ({observed:.2f})"
    return f"falls to an observed order of {observed:.2f} (not {expected:g})"


_STOPS = {
    "validation": "early stopping: the validation error had not improved for {max_fail} epochs in a row",
    "epochs": "the cap of {epochs} epochs was reached",
    "min_grad": "the gradient fell below its minimum",
    "mu_max": "the damping μ exceeded its maximum (no further descent step)",
    "goal": "the error goal was reached",
    "time": "the time limit was reached",
}


def stop_phrase(reason: str, *, max_fail: int = 6, epochs: int = 1000) -> str:
    """Why a training run stopped, in words (the trainer's ``stop_reason`` code otherwise)."""
    text = _STOPS.get(reason)
    return text.format(max_fail=max_fail, epochs=epochs) if text else f"stop reason {reason!r}"


def worst_coordinate_phrase(r2_per_coordinate) -> str:
    """``"the last one 0.041, which is also the worst"`` or ``"the last one 0.52 (the worst: coordinate 7,
    0.041)"`` for per-coordinate R² values (coordinates numbered from 1)."""
    r2 = np.asarray(r2_per_coordinate, dtype=float)
    k = int(np.argmin(r2))
    last = f"the last one {r2[-1]:.3g}"
    if k == r2.size - 1:
        return f"{last}, which is also the worst"
    return f"{last} (the worst: coordinate {k + 1}, {r2[k]:.3g})"


def largest_share_phrase(shares) -> str:
    """Which KL coordinate carries the largest share of an error, without repeating a number: ``"KL coordinate 1
    carries the largest share, 96 %"``, or ``"KL coordinate 3 carries the largest share, 41 % (the first
    coordinate 30 %)"`` (coordinates numbered from 1; shares are fractions)."""
    s = np.asarray(shares, dtype=float)
    if s.ndim != 1 or s.size == 0 or not np.all(np.isfinite(s)):
        raise ValueError(f"shares = {shares!r} is invalid; allowed: a non-empty 1-D array of finite fractions")
    k = int(np.argmax(s))
    head = f"KL coordinate {k + 1} carries the largest share, {fmt_pct(s[k])}"
    return head if k == 0 else f"{head} (the first coordinate {fmt_pct(s[0])})"


def dominance_phrase(row_errors, labels, set_name: str = "testing") -> str:
    """Whether one row carries most of a set's squared error, naming it and the set's MSE without it.

    ``row_errors``: squared error of each row (e.g. the mean over its KL coordinates); ``labels``: how to
    name each row (e.g. ``"configuration 412, 3.6 σ from the mean"``).
    """
    e = np.asarray(row_errors, dtype=float)
    k = int(np.argmax(e))
    share = e[k] / e.sum() if e.sum() > 0 else 0.0
    mse = e.mean()
    if e.size == 1:  # no rest to compare with (it read "... and nan without it")
        return f"the {set_name} set holds one configuration, {labels[k]}: its MSE is {fmt_sci(mse)}"
    rest = np.delete(e, k).mean()
    pct = f"{share:.0%}" if f"{share:.0%}" != f"{DOMINANCE_SHARE:.0%}" else f"{share:.1%}"  # 50.4 %: "dominates"
    if share > DOMINANCE_SHARE:
        return (f"one configuration dominates the {set_name} error: {labels[k]} carries {pct} of it; the "
                f"{set_name} MSE is {fmt_sci(mse)} with it and {fmt_sci(rest)} without it")
    return (f"no single configuration dominates the {set_name} error: the largest share, {pct}, belongs "
            f"to {labels[k]} (the {set_name} MSE is {fmt_sci(mse)} with it, {fmt_sci(rest)} without it)")


def error_share_phrase(r2: float, r2_projection: float) -> str:
    """How the remaining error ``1 - r2`` splits between the KL truncation (``1 - r2_projection``) and the
    network."""
    total, trunc = 1.0 - r2, 1.0 - r2_projection
    if total <= 0:
        return "no error remains"
    share = min(max(trunc / total, 0.0), 1.0)
    if share < 0.2:
        return f"almost all of the remaining error is the network's (the truncation's share is {share:.0%})"
    if share > 0.8:
        return f"almost all of the remaining error is the truncation's ({share:.0%}), not the network's"
    return f"the truncation carries {share:.0%} of the remaining error and the network the rest"


def verdict_word(value: float, threshold: float, *, higher_is_better: bool = True) -> str:
    """``"meets"`` or ``"falls short of"`` a threshold."""
    ok = value >= threshold if higher_is_better else value <= threshold
    return "meets" if ok else "falls short of"


def speed_phrase(seconds: float, reference_s: float, reference: str) -> str:
    """How ``seconds`` compares with ``reference_s`` of ``reference``: "4.2 times faster than ...",
    "about as fast as ..." (within 10 %) or "1.3 times slower than ..."."""
    if not (seconds > 0 and reference_s > 0):
        raise ValueError(f"seconds = {seconds!r} and reference_s = {reference_s!r} must be positive")
    r = reference_s / seconds
    if 1 / 1.1 <= r <= 1.1:
        return f"about as fast as {reference}"
    return f"{r:.2g} times faster than {reference}" if r > 1 else f"{1 / r:.2g} times slower than {reference}"


def accuracy_phrase(value: float, reference: float, reference_name: str) -> str:
    """Compare two R² (higher is better) by their errors ``1 - R²``: "a 3.1 times smaller error than ...",
    "about the error of ..." (within 10 %) or "a 2 times larger error than ..."."""
    e, e_ref = 1.0 - value, 1.0 - reference
    if not (e > 0 and e_ref > 0):
        return "the same R² as " + reference_name if e == e_ref else (
            "a smaller error than " + reference_name if e < e_ref else "a larger error than " + reference_name)
    r = e_ref / e
    if 1 / 1.1 <= r <= 1.1:
        return f"about the error of {reference_name}"
    return (f"a {r:.2g} times smaller error than {reference_name}" if r > 1
            else f"a {1 / r:.2g} times larger error than {reference_name}")


def two_values_phrase(what: str, labels, values, fmt=fmt_sci) -> str:
    """Two values of one quantity without printing a number twice: ``"the implicit scheme and the paper scheme give
    the same Err(10), 1.37 × 10⁻⁵"`` when both print alike by ``fmt``, else ``"the implicit scheme gives Err(10) =
    1.37 × 10⁻⁵ and the paper scheme 1.41 × 10⁻⁵"``."""
    (la, lb), (a, b) = labels, values
    fa, fb = fmt(a), fmt(b)
    if fa == fb:
        return f"{la} and {lb} give the same {what}, {fa}"
    return f"{la} gives {what} = {fa} and {lb} {fb}"


def scheme_matters_phrase(curve_diff: float, err_a: float, err_b: float) -> str:
    """Whether the time scheme matters for the surrogate: its curves differ by ``curve_diff`` (relative to the largest
    deflection) and the KL truncation errors are ``err_a`` and ``err_b``. Immaterial when the curves differ by less
    than 1 % and the errors by less than 10 % of the larger; otherwise which of the two shows."""
    e = abs(err_a - err_b) / max(abs(err_a), abs(err_b)) if max(abs(err_a), abs(err_b)) > 0 else 0.0
    if curve_diff < 0.01 and e < 0.1:
        return "the choice of scheme is immaterial for the surrogate"
    what = [w for w, bad in (("the curves", curve_diff >= 0.01), ("the truncation errors", e >= 0.1)) if bad]
    return f"the choice of scheme shows in {' and '.join(what)}, which the surrogate learns"
