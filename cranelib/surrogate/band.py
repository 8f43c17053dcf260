"""The pointwise band of a prediction, shared by :class:`~cranelib.surrogate.Ensemble` and the ``gp`` surrogate.

A band is ``mean ± k z sigma`` pointwise: ``sigma`` the prediction's standard deviation at that point (the
members' spread of an ensemble, the GP posterior carried through the KL basis for a ``gp`` surrogate),
``z = Phi^-1((1 + level) / 2)`` and ``k`` the *band scale*, fitted on rows no fit saw so that the band covers
the share ``level`` of their curve points (:func:`band_scale`). A band whose scale was fitted states only the
level it was fitted at (:func:`band_level`); an uncalibrated one (``k = 1``) any level. Its coverage on other
fresh rows is measured by :func:`coverage`, not assumed.

Measured (``benchmarks/bench_bands.py``, one seed; the paper's crane and inputs, ``target = "static"``, KL order
10; 10 % of the training curves held out for the scale; the ensemble 5 seeds of ``lm-mlp-fast``, the GP on
the same other rows with chapter 10's settings; coverage of all curve points of 500 fresh configurations), for
a stated 95 % band:

======== ============ ============== ================= ====== ======== ===========
curves   ensemble raw ensemble scale ensemble calibr.  GP raw GP scale GP calibr.
======== ============ ============== ================= ====== ======== ===========
200      72.7 %       2.15           94.0 %            97.6 % 0.69     93.7 %
950      81.8 %       1.90           95.5 %            95.7 % 1.01     95.8 %
======== ============ ============== ================= ====== ======== ===========

(curves: training curves, calibration rows included; scale: the band scale fitted on the calibration rows.)
There the members' spread alone covered far less than it stated, the GP's own posterior about what it stated
at 950 curves and more at 200; with 20 calibration curves (of 200) both calibrated bands covered about a point
less than 95 % of the fresh curves' points.
"""

from __future__ import annotations

import numpy as np
from scipy.stats import norm

from .._common.validation import as_real

__all__ = ["band_scale", "coverage", "band_level", "z_of", "running_mean_std"]

#: The level of a band when none is asked for and none was calibrated.
DEFAULT_LEVEL = 0.95


def z_of(level: float) -> float:
    """The normal quantile ``Phi^-1((1 + level) / 2)`` of a two-sided band (1.96 for 0.95)."""
    return float(norm.ppf(0.5 * (1.0 + level)))


def running_mean_std(curves):
    """Mean and standard deviation (``ddof = 1``) of the arrays ``curves`` (an iterable of one shape, at least two),
    accumulated one by one (``d = c - mean; mean += d / k; m2 += d (c - mean)``): the order of operations an
    ensemble's prediction and the page's evaluation of it (:mod:`cranelib.surrogate.browser`) share."""
    mean = m2 = None
    k = 0
    for k, c in enumerate(curves, 1):
        if mean is None:
            mean, m2 = np.array(c, dtype=np.float64), np.zeros_like(c, dtype=np.float64)
            continue
        d = c - mean
        mean += d / k
        m2 += d * (c - mean)
    if k < 2:
        raise ValueError(f"curves has {k} array(s); allowed: at least 2 for a standard deviation")
    return mean, np.sqrt(m2 / (k - 1))


def band_level(level, calibrated_level) -> float:
    """The level of a band: ``level`` checked in (0, 1), or by default the calibrated one (else 0.95).

    A band whose scale was fitted at ``calibrated_level`` (not None) states that level only: another one is
    refused with a one-line ValueError (the scale of one level says nothing of another).
    """
    if level is None:
        return DEFAULT_LEVEL if calibrated_level is None else float(calibrated_level)
    level = as_real("level", level, 0.0, 1.0, lo_open=True, hi_open=True)
    if calibrated_level is not None and level != calibrated_level:
        raise ValueError(f"level = {level!r} is invalid: the band scale was calibrated at level {calibrated_level!r}; "
                         f"allowed: level = None or {calibrated_level!r} (or calibrate again at this level)")
    return level


def _ratio(resid, half):
    """``|resid| / half`` pointwise; 0 where both vanish, inf where only ``half`` does."""
    r = np.abs(resid)
    out = np.full(r.shape, np.inf)
    pos = half > 0
    np.divide(r, half, out=out, where=pos)
    out[~pos & (r == 0)] = 0.0
    return out


def band_scale(curves, mean, spread, level: float = 0.95) -> float:
    """The factor ``k`` by which the band ``mean ± z spread`` must be widened to cover the share ``level``
    of the points of ``curves`` (``z = Phi^-1((1 + level) / 2)``): the ``level`` quantile of
    ``|curve - mean| / (z spread)`` over all points (``numpy.quantile``, method ``"higher"``, so that the
    scaled band covers at least ``level`` of them).

    Parameters
    ----------
    curves, mean, spread : array_like, shape (n, nt)
        Reference curves, predicted mean curves and the predictions' standard deviation (curve units).
    level : float
        Stated coverage of the band, in (0, 1).

    Returns
    -------
    float
        ``k > 0`` (finite: a point with zero spread and nonzero error makes the fit fail with a ValueError).
    """
    level = as_real("level", level, 0.0, 1.0, lo_open=True, hi_open=True)
    C, M, S = (np.asarray(a, dtype=np.float64) for a in (curves, mean, spread))
    if not (C.shape == M.shape == S.shape) or C.size == 0:
        raise ValueError(f"curves, mean and spread must have one shape, got {C.shape}, {M.shape}, {S.shape}")
    k = float(np.quantile(_ratio(C - M, z_of(level) * S), level, method="higher"))
    if not np.isfinite(k):
        raise ValueError("the band cannot be calibrated: more than 1 - level of the calibration points have a "
                         "nonzero error where the stated spread is zero")
    return max(k, np.finfo(float).tiny)


def coverage(curves, lo, hi) -> float:
    """Share of the points of ``curves`` inside ``[lo, hi]`` (all arrays of one shape)."""
    C, L, H = (np.asarray(a, dtype=np.float64) for a in (curves, lo, hi))
    if not (C.shape == L.shape == H.shape) or C.size == 0:
        raise ValueError(f"curves, lo and hi must have one shape, got {C.shape}, {L.shape}, {H.shape}")
    return float(np.mean((C >= L) & (C <= H)))
