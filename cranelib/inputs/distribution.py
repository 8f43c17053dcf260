"""The paper's input distribution as one frozen object (paper Sec. 4.1).

The five inputs ``[EI, m_b, m_c, m_p, l]`` are independent normals ``mu_i = mean_i (1 + gamma_i)``,
``gamma_i ~ N(0, sigma²)``, i.e. ``mu_i ~ N(mean_i, (sigma mean_i)²)``, with the means of a base
:class:`~cranelib.physics.params.CraneParams` and ``sigma = 0.1`` in the paper. :class:`InputDistribution`
holds it once: seeded samples and training designs (:meth:`~InputDistribution.sample`), the quantile map
(:meth:`~InputDistribution.ppf`), the map between standard-normal and physical inputs and where it is valid
(:meth:`~InputDistribution.z`, :meth:`~InputDistribution.x`, :meth:`~InputDistribution.valid`), the Mahalanobis
distance (:meth:`~InputDistribution.distance`), and the same distribution for SALib,
OpenTURNS and chaospy (each imported only when asked for).

Designs (``design=``), every one a set of relative perturbations ``gamma`` mapped as above:

* ``"random"``: ``gamma ~ N(0, sigma²)`` i.i.d., drawn with ``numpy.random.default_rng(seed).normal``
  (the paper's Monte Carlo; :func:`cranelib.sample_inputs`);
* ``"lhs"``, ``"sobol"``: a Latin hypercube or the first ``n`` points of a scrambled Sobol' sequence in
  ``(0, 1)^5`` (:func:`cranelib.inputs.designs.design_unit`) mapped through :meth:`~InputDistribution.ppf`:
  the same normal marginals, each stratified;
* ``"wide"``: a Latin hypercube *uniform* on the box ``|gamma_i| <= width * sigma`` (default ±4 sigma), a
  training design that covers the far tails as densely as the centre (not a sample of the distribution).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .._common.validation import as_2d_finite, as_positive_int, as_real, as_seed, check_memory
from ..physics.params import INPUT_NAMES, CraneParams
from .designs import DESIGNS, design_unit

__all__ = ["SIGMA", "InputDistribution", "as_input_distribution"]

#: The paper's relative standard deviation of the inputs.
SIGMA = 0.1


@dataclass(frozen=True)
class InputDistribution:
    """Independent normal inputs ``mu_i ~ N(mean_i, (sigma mean_i)²)`` around a base configuration.

    Parameters
    ----------
    base : CraneParams, optional
        Supplies the means ``mean_i`` of ``[EI, m_b, m_c, m_p, l]`` (N·m², kg/m, kg, kg, m); default the
        paper's configuration. Studies also simulate with it (time grid, modes, speed).
    sigma : float
        Relative standard deviation of every input (0 < sigma < 1, dimensionless). Paper: 0.1.

    Attributes
    ----------
    mean, std : ndarray, shape (5,)
        Means and standard deviations ``sigma * mean`` of the inputs (physical units; read-only).
    names : tuple of str
        The input names, :data:`cranelib.INPUT_NAMES`.
    """

    base: CraneParams = field(default_factory=CraneParams)
    sigma: float = SIGMA
    mean: np.ndarray = field(init=False, repr=False, compare=False)
    std: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        if not isinstance(self.base, CraneParams):
            raise ValueError(f"base = {self.base!r} is invalid; allowed: a CraneParams")
        object.__setattr__(self, "sigma", as_real("sigma", self.sigma, 0, 1, lo_open=True, hi_open=True))
        mean = self.base.inputs()
        std = self.sigma * mean
        mean.flags.writeable = False
        std.flags.writeable = False
        object.__setattr__(self, "mean", mean)
        object.__setattr__(self, "std", std)

    @property
    def names(self) -> tuple:
        return tuple(INPUT_NAMES)

    @property
    def dim(self) -> int:
        """Number of inputs (5)."""
        return len(INPUT_NAMES)

    # ------------------------------------------------------------------------------------- samples
    def sample(self, n_samples: int, seed=None, design: str = "random", *, width: float = 4.0,
               on_nonpositive: str = "raise") -> np.ndarray:
        """``n_samples`` input vectors ``[EI, m_b, m_c, m_p, l]`` of a seeded design.

        Parameters
        ----------
        n_samples : int
            Number of configurations (>= 1; not a bool).
        seed : int, sequence of int, numpy.random.Generator or None
            Seed of ``numpy.random.default_rng`` (an integer >= 0, not a bool; ``None`` draws fresh entropy).
            The same seed gives the same rows; one Generator passed to successive calls continues its stream.
        design : {"random", "lhs", "sobol", "wide"}
            See the module docstring. ``"random"`` is the paper's i.i.d. normal draw.
        width : float
            Half-width of the ``"wide"`` box in units of ``sigma`` (> 0, with ``width * sigma < 1`` so that
            every input stays positive). Default 4. Used by ``"wide"`` only.
        on_nonpositive : {"raise", "redraw"}
            A normal draw can give a non-positive mass or stiffness (for sigma = 0.1 that needs a 10-sigma
            draw, probability ~1e-23). ``"raise"`` (default) raises ``ValueError``; ``"redraw"`` redraws
            those rows of a ``"random"`` design from the same generator (a documented truncation). Another
            design with a non-positive row always raises.

        Returns
        -------
        ndarray, shape (n_samples, 5)

        Raises
        ------
        ValueError
            A bad argument (one line naming it, its value and the allowed values), a non-positive input,
            or a draw that would not fit in memory (:class:`cranelib._common.validation.InsufficientMemoryError`).
        """
        if not isinstance(design, str) or design not in DESIGNS:
            raise ValueError(f"design = {design!r} is invalid; allowed: {', '.join(map(repr, DESIGNS))}")
        n_samples = as_positive_int("n_samples", n_samples)
        seed = as_seed("seed", seed)
        if on_nonpositive not in ("raise", "redraw"):
            raise ValueError(f"on_nonpositive = {on_nonpositive!r} is invalid; allowed: 'raise', 'redraw'")
        k = self.dim
        check_memory("InputDistribution.sample", 4.0 * n_samples * k * 8,
                     f"{n_samples} samples x {k} inputs x 8 bytes x 4 arrays",
                     "draw the samples in chunks (one Generator passed as seed to successive calls continues the "
                     "same stream) or use fewer samples")
        if design == "random":
            return self._normal_draw(n_samples, seed, on_nonpositive)
        if design == "wide":
            width = as_real("width", width, 0.0, 1.0 / self.sigma, lo_open=True, hi_open=True)
        u = design_unit(n_samples, k, design, seed)
        X = self.mean * (1.0 + self.sigma * (width * (2.0 * u - 1.0))) if design == "wide" else self.ppf(u)
        self._check_positive(X, "use a smaller sigma or design='wide'")
        return X

    def _normal_draw(self, n_samples, seed, on_nonpositive):
        mu, sigma, k = self.mean, float(self.sigma), self.dim
        rng = np.random.default_rng(seed)
        X = mu * (1.0 + rng.normal(0.0, sigma, size=(int(n_samples), k)))
        bad = np.any(X <= 0, axis=1)
        if bad.any() and on_nonpositive == "raise":
            self._check_positive(X, "use on_nonpositive='redraw' or a smaller sigma")
        while bad.any():
            X[bad] = mu * (1.0 + rng.normal(0.0, sigma, size=(int(bad.sum()), k)))
            bad = np.any(X <= 0, axis=1)
        return X

    @staticmethod
    def _check_positive(X, advice):
        bad = np.any(X <= 0, axis=1)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            j = int(np.flatnonzero(X[i] <= 0)[0])
            raise ValueError(
                f"sample {i} has {INPUT_NAMES[j]} = {float(X[i, j])!r} <= 0 (allowed range: > 0); {advice}"
            )

    # ---------------------------------------------------------------------- quantiles and distances
    def ppf(self, u) -> np.ndarray:
        """Inputs at the marginal probabilities ``u`` (shape (n, 5), each in the open range (0, 1)):
        ``mean_i (1 + sigma Phi⁻¹(u_i))``, the inverse of the distribution's marginal CDFs."""
        from scipy.stats import norm

        u = as_2d_finite("u", u, self.dim)
        if np.any((u <= 0.0) | (u >= 1.0)):
            bad = float(u[(u <= 0.0) | (u >= 1.0)][0])
            raise ValueError(f"u contains {bad!r}; allowed range: 0 < u < 1")
        return self.mean * (1.0 + self.sigma * norm.ppf(u))

    def cdf(self, X) -> np.ndarray:
        """Marginal probabilities ``Phi(z_i)`` of the inputs ``X`` (shape (n, 5)): the inverse of :meth:`ppf`."""
        from scipy.stats import norm

        return norm.cdf(self.z(X))

    def x(self, z, scale: float = 1.0) -> np.ndarray:
        """Physical inputs ``x_i = mean_i (1 + sigma scale z_i)`` (N·m², kg/m, kg, kg, m) of standard-normal rows
        ``z`` (shape (n, 5) or (5,)): the inverse of :meth:`z`. ``scale`` multiplies ``z`` (``z`` a unit direction,
        ``scale`` a Mahalanobis distance). Rows outside :meth:`valid` give a non-positive input; no check here
        (the studies call this in their inner loops and weigh such rows zero)."""
        return self.mean * (1.0 + self.sigma * scale * np.asarray(z, dtype=float))

    def valid(self, z) -> np.ndarray:
        """Which standard-normal rows ``z`` (shape (n, 5) or (5,)) map to all-positive inputs: ``z_i > -1/sigma``
        for every input (shape (n,) of bool); the model is defined there."""
        return np.all(np.atleast_2d(np.asarray(z)) > -1.0 / self.sigma, axis=1)

    def z(self, X) -> np.ndarray:
        """Standardized deviations ``z_i = (x_i / mean_i - 1) / sigma`` of the inputs ``X`` (shape (n, 5), finite):
        each input's distance from its mean in standard deviations (independent standard normals)."""
        X = as_2d_finite("X", X, self.dim)
        return (X / self.mean - 1.0) / self.sigma

    def distance(self, X) -> np.ndarray:
        """Mahalanobis distance ``|z|`` of each input row from the mean (shape (n,), in standard deviations);
        its square is chi²-distributed with 5 degrees of freedom under the distribution."""
        z = self.z(X)
        return np.sqrt(np.sum(z * z, axis=1))

    # ------------------------------------------------------------------------ the kept libraries
    def to_salib(self) -> dict:
        """The SALib problem: ``{"num_vars", "names", "dists": ["norm"] * 5, "bounds": [[mean_i, std_i], ...]}``."""
        return {"num_vars": self.dim, "names": list(self.names), "dists": ["norm"] * self.dim,
                "bounds": [[float(m), float(s)] for m, s in zip(self.mean, self.std)]}

    def to_openturns(self):
        """The distribution as an ``openturns.JointDistribution`` of ``Normal(mean_i, std_i)`` (described by the
        input names)."""
        import openturns as ot

        d = ot.JointDistribution([ot.Normal(float(m), float(s)) for m, s in zip(self.mean, self.std)])
        d.setDescription(list(self.names))
        return d

    def to_chaospy(self):
        """The distribution as a ``chaospy.J`` of independent ``chaospy.Normal(mean_i, std_i)``."""
        import chaospy

        return chaospy.J(*[chaospy.Normal(float(m), float(s)) for m, s in zip(self.mean, self.std)])


def as_input_distribution(inputs, name: str = "inputs") -> InputDistribution:
    """``inputs`` itself if it is an :class:`InputDistribution`, the paper's distribution if it is None;
    anything else raises a one-line ValueError naming ``name``."""
    if inputs is None:
        return InputDistribution()
    if not isinstance(inputs, InputDistribution):
        raise ValueError(f"{name} = {inputs!r} is invalid; allowed: an InputDistribution or None")
    return inputs
