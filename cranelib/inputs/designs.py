"""Training designs of the five inputs: random (the paper's), Latin hypercube, Sobol', and a wider box.

Every design is a set of relative perturbations ``gamma`` mapped to inputs ``mu_i = mean_i (1 + gamma_i)``
as in :func:`cranelib.inputs.sampling.sample_inputs`:

* ``"random"``: ``gamma ~ N(0, sigma²)`` i.i.d. (exactly :func:`~cranelib.inputs.sampling.sample_inputs`);
* ``"lhs"``: a Latin hypercube (``scipy.stats.qmc.LatinHypercube``) mapped through the normal quantile,
  ``gamma = sigma Phi^-1(u)``: the same normal marginals, each stratified;
* ``"sobol"``: a scrambled Sobol' sequence (``scipy.stats.qmc.Sobol``, the first ``n`` points) mapped
  the same way;
* ``"wide"``: a Latin hypercube *uniform* on the box ``|gamma_i| <= width * sigma`` (default ±4 sigma):
  it covers the far tails of the normal as densely as its centre (a training design, not a sample of the
  input distribution).
"""

from __future__ import annotations

import warnings

import numpy as np

from .._validation import as_positive_int, as_real, as_seed
from ..physics.params import INPUT_NAMES, CraneParams

__all__ = ["DESIGNS", "design_inputs", "design_unit"]

#: The designs :func:`design_inputs` knows.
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


def design_inputs(n_samples: int, seed=None, design: str = "random", *, mean: CraneParams | None = None,
                  sigma: float = 0.1, width: float = 4.0) -> np.ndarray:
    """``n_samples`` input vectors ``[EI, m_b, m_c, m_p, l]`` of a training design.

    Parameters
    ----------
    n_samples : int
        Number of configurations (>= 1).
    seed : int, sequence of int, numpy.random.Generator or None
        Seed of the design (``None``: fresh entropy).
    design : {"random", "lhs", "sobol", "wide"}
        See the module docstring. ``"random"`` is bit-identical to ``sample_inputs(n_samples, seed)``.
    mean : CraneParams, optional
        Supplies the mean values; default the paper's mean configuration.
    sigma : float
        Standard deviation of the relative perturbations (> 0, < 1). Paper: 0.1.
    width : float
        Half-width of the ``"wide"`` box in units of ``sigma`` (> 0, with ``width * sigma < 1`` so that
        every input stays positive). Default 4.

    Returns
    -------
    ndarray, shape (n_samples, 5)
    """
    from scipy.stats import norm

    if design not in DESIGNS:
        raise ValueError(f"design = {design!r} is invalid; allowed: {', '.join(map(repr, DESIGNS))}")
    n_samples = as_positive_int("n_samples", n_samples)
    seed = as_seed("seed", seed)
    sigma = as_real("sigma", sigma, 0.0, 1.0, lo_open=True, hi_open=True)
    if mean is not None and not isinstance(mean, CraneParams):
        raise ValueError(f"mean = {mean!r} is invalid; allowed: a CraneParams or None")
    if design == "random":
        from .sampling import sample_inputs

        return sample_inputs(n_samples, seed, mean=mean, sigma=sigma)
    width = as_real("width", width, 0.0, 1.0 / sigma, lo_open=True, hi_open=True)
    mu = (CraneParams() if mean is None else mean).inputs()
    u = design_unit(n_samples, len(INPUT_NAMES), design, seed)
    gamma = sigma * (width * (2.0 * u - 1.0) if design == "wide" else norm.ppf(u))
    return mu * (1.0 + gamma)
