"""Does a surrogate's stated band hold on fresh configurations and out to 5 sigma? (issue 19, chapter 11)

:func:`band_check` fits a model with a band (an ensemble variant of :mod:`cranelib.studies.tails`, or a ``gp``
one) as replicate 0 of :func:`~cranelib.studies.tails.tail_study` would, and counts its stated band: the share of
held-out curve points inside it, the share of held-out peaks ``u_max`` inside the band's peak interval
``[max_t lo, max_t hi]`` (which holds the peak whenever the band holds the curve), and along random directions at
each Mahalanobis distance the same share with the band's half-width and the mean prediction's error, both relative
to the direct peak. No Monte Carlo of 10⁶ evaluations: a few seconds beyond the fits.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ...inputs import InputDistribution, as_input_distribution
from ...physics.qoi import quantities
from ...physics.simulate import simulate_batch
from ..comparison.study import _streams
from .study import QUICK, VARIANTS, TailSettings, Variant, _band_counts, _design, _fit, _rays

__all__ = ["BandCheck", "band_check"]


@dataclass
class BandCheck:
    """Does the stated band of a model hold, on fresh inputs and out to 5 sigma? (:func:`band_check`)

    ``level`` the stated coverage, ``scale`` the band scale fitted on the calibration rows; ``coverage`` the
    share of the held-out curve points inside the band, ``coverage_u`` of the held-out ``u_max`` inside the
    peak interval ``[max_t lo, max_t hi]``; per Mahalanobis distance ``radii``: ``coverage_u_by_radius`` (over
    the directions), ``half_width_by_radius`` (median half-width of the peak interval relative to the
    direct ``u_max``) and ``err_by_radius`` (median relative error of the predicted ``u_max``); ``n_heldout``,
    ``n_directions``, ``fit_s``, ``inputs`` (the random inputs sampled).
    """

    variant: str
    level: float
    scale: float
    coverage: float
    coverage_u: float
    radii: np.ndarray
    coverage_u_by_radius: np.ndarray
    half_width_by_radius: np.ndarray
    err_by_radius: np.ndarray
    n_heldout: int
    n_directions: int
    fit_s: float
    inputs: InputDistribution | None = None  # the random inputs the check sampled


def band_check(variant="static-ens5", settings: TailSettings = QUICK, *, seed: int = 2023,
               inputs: InputDistribution | None = None, scheme: str = "implicit") -> BandCheck:
    """Fit a model with a band (an ensemble variant, or a ``gp`` one) as replicate 0 of :func:`tail_study`
    would, and count its stated band on fresh configurations and along random directions out to 5 sigma.

    Cheaper than :func:`tail_study` (no Monte Carlo of 10⁶ evaluations): ``settings`` gives ``n_train``,
    ``n_heldout``, ``radii`` and ``n_directions``. Seeds as :func:`tail_study` (replicate 0 of ``seed``); ``inputs``
    the random inputs as there (default the paper's).
    """
    v = VARIANTS[variant] if isinstance(variant, str) and variant in VARIANTS else variant
    if not isinstance(v, Variant):
        raise ValueError(f"variant = {variant!r} is invalid; allowed: a name in VARIANTS or a Variant")
    v.check()
    inputs = as_input_distribution(inputs)
    base = inputs.base
    S = settings
    sim = lambda X: simulate_batch(X, base=base, scheme=scheme)  # noqa: E731
    s_design, s_held, s_fit = _streams(seed, 0)
    Xtr = _design(v, S.n_train, s_design, inputs)
    Rtr = sim(Xtr)
    t = Rtr.t
    t0 = time.perf_counter()
    model = _fit(v, Xtr, Rtr.displacement, t, s_fit, base)
    fit_s = time.perf_counter() - t0
    if not model.has_band:
        raise ValueError(f"variant = {v.name!r} has no band; allowed: an ensemble (n_members > 1) or regressor 'gp'")
    Xh = inputs.sample(S.n_heldout, s_held)
    Ch = sim(Xh).displacement
    uh = quantities(Xh, Ch, t, base=base).u_max
    X_ray = _rays(S.n_directions, S.radii, s_held + 1, inputs)
    u_ray = quantities(X_ray, sim(X_ray).displacement, t, base=base).u_max
    shape = (len(S.radii), S.n_directions)
    cov, cov_u, cov_u_r, (m, lo_r, hi_r) = _band_counts(model, Xh, Ch, uh, X_ray, u_ray, shape)
    half = (0.5 * (hi_r.max(axis=1) - lo_r.max(axis=1)) / u_ray).reshape(shape)
    err = (np.abs(quantities(X_ray, m, t, base=base).u_max - u_ray) / u_ray).reshape(shape)
    return BandCheck(variant=v.name, level=model.band_level, scale=model.band_scale, coverage=cov, coverage_u=cov_u,
                     radii=np.asarray(S.radii, dtype=float), coverage_u_by_radius=cov_u_r,
                     half_width_by_radius=np.median(half, axis=1), err_by_radius=np.median(err, axis=1),
                     n_heldout=S.n_heldout, n_directions=S.n_directions, fit_s=fit_s, inputs=inputs)
