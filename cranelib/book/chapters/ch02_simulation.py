"""Chapter 2 (simulation): the paper's mean configuration on its own (:func:`mean_configuration`), and the "In short" verdict, which keeps what is reproduced (the Monte Carlo) apart from what is
not (its cost), with the threshold of :func:`cost_words` (tested on both sides in ``tests/book/test_box_wording.py``)."""

from __future__ import annotations

import numpy as np

from ...physics import quantities, simulate

__all__ = ["mean_configuration", "cost_words", "verdict", "TIMES_NOTE"]

#: Why the book's pages give different times for the same number of simulations (chapters 2, 6 and 8).
TIMES_NOTE = ("Chapters 2, 6 and 8 each time their own simulations (chapter 2 this Monte Carlo, chapter 6 1000 new "
              "configurations, chapter 8 the pipeline run behind the scorecard), in separate processes of the build "
              "while other chapters run on the same cores: their times differ by the machine's load of the moment, "
              "not by the solver")


def mean_configuration(base, scheme: str):
    """The quantities of interest (:func:`cranelib.physics.quantities`) of the mean configuration ``base`` (a
    ``CraneParams``) simulated on its own with ``scheme``, and the first frequency of the bare girder, Hz."""
    r0 = simulate(base, scheme=scheme)
    q0 = quantities(base.inputs()[None], r0.displacement[None], r0.t)
    f1 = (np.pi / base.L) ** 2 * np.sqrt(base.EI / base.m_b) / (2 * np.pi)
    return q0, f1


def cost_words(seconds: float, n: int, paper_seconds: float, paper_n: int) -> str:
    """This run's cost per configuration against the paper's: ``"about the paper's cost per configuration"`` within a
    factor 2, else ``"1,600 times less per configuration than the paper's"`` (or ``"more"``)."""
    if not (seconds > 0 and n > 0 and paper_seconds > 0 and paper_n > 0):
        raise ValueError(f"seconds = {seconds!r}, n = {n!r}, paper_seconds = {paper_seconds!r} and paper_n = "
                         f"{paper_n!r} are invalid; allowed: all positive")
    r = (paper_seconds / paper_n) / (seconds / n)
    if 0.5 <= r <= 2.0:
        return "about the paper's cost per configuration"
    x = r if r > 1 else 1 / r
    x = f"{float(f'{x:.2g}'):,.0f}" if x >= 100 else f"{x:.2g}"   # two significant digits, 1,600 not 1.6e+03
    return f"{x} times {'less' if r > 1 else 'more'} per configuration than the paper's"


def verdict(n: int, seconds: float, paper_seconds: float, paper_n: int, u_max_mm: float, daf: float) -> str:
    """The verdict: the Monte Carlo is run as the paper runs it; its cost is reproduced only within a factor 2."""
    c = cost_words(seconds, n, paper_seconds, paper_n)
    same = c.startswith("about")
    what = "the Monte Carlo and its cost are reproduced" if same else "the Monte Carlo is reproduced, its cost is not"
    return (f"{n} configurations simulated in {seconds:.2f} s, {c} (about {paper_seconds:.0f} s for {paper_n}): {what}; "
            f"the mean configuration peaks at {u_max_mm:.1f} mm, a dynamic amplification of {daf:.3f}.")
