"""Space-filling designs in the unit cube: Latin hypercube and scrambled Sobol' points, seeded.

:class:`cranelib.inputs.distribution.InputDistribution` maps them to inputs (``"lhs"`` and ``"sobol"``
through its normal quantile, ``"wide"`` onto a box of ±``width`` standard deviations); this module knows
nothing of the crane.
"""

from __future__ import annotations

import warnings

import numpy as np

__all__ = ["DESIGNS", "design_unit"]

#: The designs :meth:`cranelib.inputs.InputDistribution.sample` knows (``"random"``: i.i.d. normal draws).
DESIGNS = ("random", "lhs", "sobol", "wide")


def design_unit(n: int, d: int, design: str, seed) -> np.ndarray:
    """``n`` points of a space-filling design in ``(0, 1)^d`` (``design`` ``"lhs"``, ``"sobol"`` or ``"wide"``,
    which is an LHS too), seeded; the same seed gives the same points."""
    from scipy.stats import qmc

    rng = np.random.default_rng(seed)
    if design in ("lhs", "wide"):
        u = qmc.LatinHypercube(d=d, seed=rng).random(n)
    elif design == "sobol":
        with warnings.catch_warnings():  # the first n points of the sequence, n not a power of 2: documented
            warnings.filterwarnings("ignore", message=".*balance properties of Sobol.*")
            u = qmc.Sobol(d=d, scramble=True, seed=rng).random(n)
    else:
        raise ValueError(f"design = {design!r} is invalid; allowed: 'lhs', 'sobol', 'wide'")
    tiny = np.finfo(float).eps
    return np.clip(u, tiny, 1.0 - tiny)
