"""Chapter 12 (the Monte Carlo as a Dask sweep): the words chosen from the numbers of
:func:`cranelib.studies.sweep.kl_study.summarize`, each with its threshold (tested on both sides in
``tests/test_wording.py``)."""

from __future__ import annotations

import numpy as np

from ..glue import fmt_sci

__all__ = ["slope_wording", "scatter_wording", "phi_wording", "comparison_wording", "texts", "verdict"]


def slope_wording(slope: float) -> str:
    """``"consistent with"`` the Monte Carlo rate -1/2 when ``|slope + 1/2| <= 0.25``, else ``"unlike"``
    (``"so not comparable with"`` for NaN)."""
    if not np.isfinite(slope):
        return "so not comparable with"
    return "consistent with" if abs(slope + 0.5) <= 0.25 else "unlike"


def scatter_wording(eig_rel_max: float, scatter: float) -> str:
    """``"within"`` when the largest eigenvalue deviation is at most twice the Monte Carlo scatter, else ``"beyond"``."""
    return "within" if eig_rel_max <= 2.0 * scatter else "beyond"


def phi_wording(phi_dist_max: float) -> str:
    """``"agree closely with"`` when the largest eigenfunction distance (unit-norm functions) is at most 0.1,
    else ``"differ visibly from"`` (typically a pair of nearly equal eigenvalues whose functions mix)."""
    return "agree closely with" if phi_dist_max <= 0.1 else "differ visibly from"


def comparison_wording(value: float, reference: float, rtol: float = 0.1) -> str:
    """``"smaller than"``, ``"close to"`` (within ``rtol`` relative) or ``"larger than"`` ``reference``."""
    if abs(value - reference) <= rtol * abs(reference):
        return "close to"
    return "smaller than" if value < reference else "larger than"


def texts(numbers: dict) -> dict:
    """The chapter's words for the numbers of :func:`~cranelib.studies.sweep.kl_study.summarize`: ``slope``
    (two decimals, or why it is missing), ``slope_words``, ``scatter_words``, ``phi_words``, ``err_words``,
    ``err_note``, and ``err_small``/``err_large`` in the book's number style."""
    slope = numbers["slope"]
    words = comparison_wording(numbers["err_small"], numbers["err_large"])
    return dict(slope=f"{slope:.2f}" if np.isfinite(slope) else "not measurable (too few sizes)",
                slope_words=slope_wording(slope), scatter_words=scatter_wording(numbers["eig_rel_max"], numbers["scatter"]),
                phi_words=phi_wording(numbers["phi_max"]), err_words=words,
                err_note="holds" if words == "close to" else "is best checked on more curves",
                err_small=fmt_sci(numbers["err_small"]), err_large=fmt_sci(numbers["err_large"]))


def verdict(numbers: dict, n_small: int) -> str:
    """The "In short" verdict: the first ``k`` eigenvalues of the ``n_small`` curves against the sweep's
    Monte Carlo scatter, and ``Err(p)`` against the sweep's."""
    scatter = scatter_wording(numbers["eig_rel_max"], numbers["scatter"])
    words = comparison_wording(numbers["err_small"], numbers["err_large"])
    return (f"the first {numbers['k']} eigenvalues from {n_small} curves are {scatter} twice "
            f"the Monte Carlo scatter of the sweep's; Err({numbers['p']}) is {words} the sweep's.")
