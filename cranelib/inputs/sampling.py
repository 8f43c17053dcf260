"""Monte Carlo sampling of the five random inputs (paper Sec. 4.1): the functional face of
:class:`~cranelib.inputs.distribution.InputDistribution`.

``mu_i = mean_i (1 + gamma_i)`` with independent ``gamma_i ~ N(0, sigma^2)``, ``sigma = 0.1``, for the
inputs ``[EI, m_b, m_c, m_p, l]``. Random numbers are drawn outside jitted code, with
``numpy.random.default_rng(seed)``: the same seed gives the same samples.
"""

from __future__ import annotations

import numpy as np

from .._common.validation import as_positive_int, as_real, as_seed, check_memory
from ..physics.params import INPUT_NAMES, CraneParams
from .designs import DESIGNS
from .distribution import SIGMA, InputDistribution

__all__ = ["sample_inputs", "design_inputs"]


def _distribution(mean, sigma) -> InputDistribution:
    sigma = as_real("sigma", sigma, 0, 1, lo_open=True, hi_open=True)
    if mean is not None and not isinstance(mean, CraneParams):
        raise ValueError(f"mean = {mean!r} is invalid; allowed: a CraneParams or None")
    return InputDistribution(CraneParams() if mean is None else mean, sigma)


def sample_inputs(n_samples: int, seed=None, *, mean: CraneParams | None = None, sigma: float = SIGMA,
                  on_nonpositive: str = "raise", design: str = "random") -> np.ndarray:
    """Draw ``n_samples`` input vectors ``[EI, m_b, m_c, m_p, l]``: ``InputDistribution(mean, sigma).sample(...)``.

    Parameters
    ----------
    n_samples : int
        Number of configurations (>= 1; not a bool).
    seed : int, sequence of int, numpy.random.Generator or None
        Seed of ``numpy.random.default_rng`` (an integer >= 0, not a bool); required for reproducibility
        (``None`` draws fresh entropy).
    mean : CraneParams, optional
        Supplies the mean values; default the paper's mean configuration.
    sigma : float
        Standard deviation of the relative perturbations ``gamma_i`` (> 0, < 1). Paper: 0.1.
    on_nonpositive : {"raise", "redraw"}
        A Gaussian can produce a non-positive mass or stiffness (for sigma = 0.1 that needs a 10-sigma
        draw, probability ~1e-23). ``"raise"`` (default) raises ``ValueError``; ``"redraw"`` redraws
        those rows from the same generator (documented truncation of the distribution).
    design : {"random", "lhs", "sobol", "wide"}
        ``"random"`` (default): the i.i.d. normal draws described here. The others are the training designs
        of :meth:`~cranelib.inputs.distribution.InputDistribution.sample` (Latin hypercube or scrambled Sobol'
        mapped through the normal quantile; a Latin hypercube uniform on the ±4 sigma box), seeded by ``seed``.

    Returns
    -------
    ndarray, shape (n_samples, 5)

    Raises
    ------
    ValueError
        A bad argument (one line naming it, its value and the allowed values), or a draw that would not
        fit in the available memory (:class:`cranelib._common.validation.InsufficientMemoryError`).
    """
    n_samples = as_positive_int("n_samples", n_samples)
    seed = as_seed("seed", seed)
    sigma = as_real("sigma", sigma, 0, 1, lo_open=True, hi_open=True)
    if on_nonpositive not in ("raise", "redraw"):
        raise ValueError(f"on_nonpositive = {on_nonpositive!r} is invalid; allowed: 'raise', 'redraw'")
    dist = _distribution(mean, sigma)
    if design == "random":
        k = len(INPUT_NAMES)
        check_memory("sample_inputs", 4.0 * n_samples * k * 8, f"{n_samples} samples x {k} inputs x 8 bytes x 4 arrays",
                     "draw the samples in chunks (one Generator passed as seed to successive calls continues the "
                     "same stream) or use fewer samples")
    return dist.sample(n_samples, seed, design, on_nonpositive=on_nonpositive)


def design_inputs(n_samples: int, seed=None, design: str = "random", *, mean: CraneParams | None = None,
                  sigma: float = SIGMA, width: float = 4.0) -> np.ndarray:
    """``n_samples`` input vectors ``[EI, m_b, m_c, m_p, l]`` of a training design:
    ``InputDistribution(mean, sigma).sample(n_samples, seed, design, width=width)``.

    Parameters
    ----------
    n_samples : int
        Number of configurations (>= 1).
    seed : int, sequence of int, numpy.random.Generator or None
        Seed of the design (``None``: fresh entropy).
    design : {"random", "lhs", "sobol", "wide"}
        See :mod:`cranelib.inputs.distribution`. ``"random"`` is bit-identical to ``sample_inputs(n_samples, seed)``.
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
    if not isinstance(design, str) or design not in DESIGNS:
        raise ValueError(f"design = {design!r} is invalid; allowed: {', '.join(map(repr, DESIGNS))}")
    n_samples = as_positive_int("n_samples", n_samples)
    return _distribution(mean, sigma).sample(n_samples, seed, design, width=width)
