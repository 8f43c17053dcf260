"""Distribution of a scalar quantity of interest: quantiles with intervals, a two-sample distance, exceedance.

- :func:`quantiles`: sample quantiles with distribution-free confidence intervals from order statistics
  (the number of sample points below the true ``q``-quantile is Binomial(n, q));
- :func:`ks_distance`: the two-sample Kolmogorov–Smirnov statistic (``scipy.stats.ks_2samp``);
- :func:`exceedance`: ``P(Y > y_lim)`` over a range of limits with exact (Clopper–Pearson) binomial
  intervals, written with beta quantiles (identical to ``scipy.stats.binomtest(...).proportion_ci``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import stats

from ..._common.validation import as_real

__all__ = ["QuantileTable", "quantiles", "ks_distance", "Exceedance", "exceedance", "clopper_pearson",
           "DEFAULT_LEVELS"]

#: The quantile levels reported by default (50, 95, 99, 99.9 %).
DEFAULT_LEVELS = (0.5, 0.95, 0.99, 0.999)


def _sample(name, y) -> np.ndarray:
    """``y`` as a 1-D float64 sample of at least 2 finite values (one quantity: a 2-D table is refused,
    as pooling its columns would mix quantities)."""
    try:
        y = np.asarray(y, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a 1-D array of real numbers, got {type(y).__name__} "
                         f"of dtype {np.asarray(y).dtype}") from None
    if y.ndim != 1:
        raise ValueError(f"{name} has shape {y.shape}; allowed: a 1-D sample of one quantity, shape (n,) "
                         "(pass one column, e.g. y[:, j])")
    if y.size < 2:
        raise ValueError(f"{name} has {y.size} values; allowed: at least 2")
    bad = np.flatnonzero(~np.isfinite(y))
    if bad.size:
        raise ValueError(f"{name}[{int(bad[0])}] = {float(y[bad[0]])!r} is not finite ({bad.size} non-finite value(s)); "
                         "allowed: finite values only")
    return y


def _conf(conf) -> float:
    return as_real("conf", conf, 0.0, 1.0, lo_open=True, hi_open=True)


@dataclass(frozen=True)
class QuantileTable:
    """Quantiles ``value`` at ``levels`` with a ``conf`` interval ``[lo, hi]`` (units of the sample);
    ``lo = -inf`` / ``hi = +inf`` where the sample is too small to bound the quantile."""

    levels: np.ndarray
    value: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    conf: float
    n: int


def quantiles(y, levels=DEFAULT_LEVELS, conf: float = 0.95) -> QuantileTable:
    """Sample quantiles of ``y`` with distribution-free (order-statistic) confidence intervals.

    Parameters
    ----------
    y : array_like
        The sample (at least 2 finite values).
    levels : sequence of float
        Quantile levels, each in (0, 1).
    conf : float
        Confidence level of the intervals, in (0, 1).

    Returns
    -------
    QuantileTable
        ``value`` from ``numpy.quantile`` (linear interpolation), or the sample's extreme for a level beyond
        the sample (where the interval ends at that extreme, e.g. ``q = 0.999`` with fewer than 26 values at
        95 %; the interpolation would lie outside the level's own interval); the interval is
        ``[y_(j_lo), y_(j_hi)]`` with ``j_lo = Binom(n, q).ppf((1 - conf)/2)`` and
        ``j_hi = Binom(n, q).ppf((1 + conf)/2) + 1`` (1-based order statistics), whose coverage is at
        least ``conf`` for any continuous distribution.
    """
    y = np.sort(_sample("y", y))
    conf = _conf(conf)
    q = np.asarray(levels, dtype=np.float64).reshape(-1)
    if q.size == 0 or not np.all((q > 0) & (q < 1)):
        raise ValueError(f"levels = {levels!r} is invalid; allowed: quantile levels in the range 0 < q < 1")
    n = y.size
    a = (1.0 - conf) / 2.0
    j_lo = stats.binom.ppf(a, n, q).astype(np.int64)
    j_hi = stats.binom.ppf(1.0 - a, n, q).astype(np.int64) + 1
    lo = np.where(j_lo >= 1, y[np.clip(j_lo - 1, 0, n - 1)], -np.inf)
    hi = np.where(j_hi <= n, y[np.clip(j_hi - 1, 0, n - 1)], np.inf)
    # a level beyond the sample (its interval ends at the sample's extreme, e.g. q = 0.999 with 20 values): the
    # linear interpolation would fall outside the level's own interval; the extreme itself is the value there
    value = np.clip(np.quantile(y, q), lo, hi)
    return QuantileTable(levels=q, value=value, lo=lo, hi=hi, conf=conf, n=n)


def ks_distance(a, b) -> tuple[float, float]:
    """Two-sample Kolmogorov–Smirnov statistic ``sup |F_a - F_b|`` and its p-value (``scipy.stats.ks_2samp``)."""
    r = stats.ks_2samp(_sample("a", a), _sample("b", b))
    return float(r.statistic), float(r.pvalue)


def clopper_pearson(k, n, conf: float = 0.95) -> tuple[np.ndarray, np.ndarray]:
    """Exact (Clopper–Pearson) ``conf`` interval of a binomial proportion with ``k`` successes in ``n`` trials.

    ``lo = Beta(k, n - k + 1).ppf((1 - conf)/2)`` (0 for k = 0), ``hi = Beta(k + 1, n - k).ppf((1 + conf)/2)``
    (1 for k = n). Arrays broadcast.
    """
    conf = _conf(conf)
    k = np.asarray(k, dtype=np.float64)
    n = np.asarray(n, dtype=np.float64)
    if np.any(n < 1) or np.any(k < 0) or np.any(k > n) or np.any(k != np.round(k)):
        raise ValueError(f"k = {k!r}, n = {n!r} are invalid; allowed: integers with 0 <= k <= n, n >= 1")
    a = (1.0 - conf) / 2.0
    with np.errstate(invalid="ignore", divide="ignore"):
        lo = np.where(k > 0, stats.beta.ppf(a, np.maximum(k, 1e-300), n - k + 1), 0.0)
        hi = np.where(k < n, stats.beta.ppf(1.0 - a, k + 1, np.maximum(n - k, 1e-300)), 1.0)
    return lo, hi


@dataclass(frozen=True)
class Exceedance:
    """``P(Y > limits)`` estimated from ``n`` samples: ``count`` exceedances, ``p = count / n`` and the
    Clopper–Pearson ``conf`` interval ``[lo, hi]``."""

    limits: np.ndarray
    count: np.ndarray
    p: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    n: int
    conf: float


def exceedance(y, limits, conf: float = 0.95) -> Exceedance:
    """Exceedance probabilities ``P(Y > y_lim)`` of the sample ``y`` for each of ``limits``, with exact intervals."""
    y = np.sort(_sample("y", y))
    lim = np.asarray(limits, dtype=np.float64).reshape(-1)
    if lim.size == 0 or not np.all(np.isfinite(lim)):
        raise ValueError(f"limits = {limits!r} is invalid; allowed: one or more finite values")
    conf = _conf(conf)
    k = y.size - np.searchsorted(y, lim, side="right")
    lo, hi = clopper_pearson(k, y.size, conf)
    return Exceedance(limits=lim, count=k, p=k / y.size, lo=lo, hi=hi, n=y.size, conf=conf)
