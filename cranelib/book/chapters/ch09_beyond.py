"""Chapter 9 (beyond the paper): the two Newmark schemes' Monte Carlos side by side, their KL errors and the words
chosen from them (:func:`cranelib.book.wording.scheme_matters_phrase`, tested on both sides in
``tests/book/test_wording.py``)."""

from __future__ import annotations

import numpy as np

from ...kl.expansion import KLExpansion
from ..glue import fmt_pct, glue, glue_text
from ..wording import scheme_matters_phrase, two_values_phrase

__all__ = ["scheme_comparison", "verdict"]


def scheme_comparison(R, R2, p: int, scheme: str, other: str) -> tuple[int, str]:
    """Glue the comparison of the Monte Carlo ``R`` (scheme ``scheme``) with ``R2`` (the same configurations with
    scheme ``other``): the KL order compared (``p``, at most each expansion's rank), the curves' largest difference
    relative to the peak, each scheme's Err(p) and the words; return the order compared and the sentence of the two
    errors."""
    kls = {scheme: KLExpansion.fit(R.displacement, R.t), other: KLExpansion.fit(R2.displacement, R2.t)}
    pp = min(p, *(k.rank for k in kls.values()))
    diff = float(np.abs(R.displacement - R2.displacement).max() / np.abs(R.displacement).max())
    err_a, err_b = kls[scheme].err(pp), kls[other].err(pp)
    glue("p", pp)
    glue("scheme_curve_diff", diff)
    glue("err_a", err_a)
    glue("err_b", err_b)
    glue_text("scheme_a", scheme)
    glue_text("scheme_b", other)
    errs = two_values_phrase(f"Err({pp})", (f"the {scheme} scheme", f"the {other} scheme"), (err_a, err_b))
    glue_text("scheme_errs", errs)
    glue_text("scheme_matters", scheme_matters_phrase(diff, err_a, err_b))
    return pp, errs


def verdict(mass, force, scheme_errs: str) -> str:
    """The "In short" verdict: how much the moving-force idealisation (``force``) changes the moving-mass midspan
    deflection (``mass``), relative to its peak, and the two schemes' errors (:func:`scheme_comparison`)."""
    change = np.abs(mass.displacement - force.displacement).max() / np.abs(mass.displacement).max()
    return (f"The moving-force idealisation changes the midspan deflection by up to {fmt_pct(change)} of its peak; "
            + scheme_errs + ".")
