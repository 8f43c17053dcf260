"""Paired comparisons of the records of :mod:`cranelib.studies.comparison`.

The replicates of a study share their data across regressors (replicate ``r`` of every regressor sees the
same Monte Carlo sample, hold-out and seed; in :func:`~cranelib.studies.comparison.design_comparison` every
design of replicate ``r`` also shares the seed and the held-out set), so two regressors (or two designs) are
compared by the per-replicate difference, paired on the replicate, with a Student t interval over the
replicates: the replicate-to-replicate scatter that both share cancels.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import stats

__all__ = ["PairedInterval", "paired_values", "paired_interval", "paired_difference", "paired_ratio",
           "MAX_REPLICATES_NEEDED"]

#: Beyond this many replicates :meth:`PairedInterval.replicates_needed` stops looking (and returns inf).
MAX_REPLICATES_NEEDED = 100_000


@dataclass(frozen=True)
class PairedInterval:
    """``mean`` of the per-replicate differences (or, for :func:`paired_ratio`, their geometric mean ratio),
    its two-sided ``level`` interval ``(lo, hi)`` (NaN with fewer than two replicates), ``n`` replicates and
    ``sd`` the standard deviation of the per-replicate values (of their logarithms for a ratio; NaN with one),
    ``ratio`` whether it is a ratio (:func:`paired_ratio`) rather than a difference."""

    mean: float
    lo: float
    hi: float
    n: int
    level: float
    sd: float = float("nan")
    ratio: bool = False

    def replicates_needed(self) -> float:
        """An estimate of the replicates whose t interval would exclude no difference (0 for a difference, 1 for a
        ratio, whose interval is formed on logarithms), were the mean and the scatter of the per-replicate values
        what these replicates show: the smallest ``n >= 2`` with ``t(n - 1) sd / sqrt(n) < |mean|`` (of the
        logarithms for a ratio). NaN without an interval (one replicate), ``inf`` when the
        mean shows no difference or more than :data:`MAX_REPLICATES_NEEDED` would be needed. A planning figure: the
        observed mean and scatter are themselves estimates."""
        if not self.has_interval or not np.isfinite(self.sd):
            return float("nan")
        gap = abs(float(np.log(self.mean))) if self.ratio else abs(self.mean)
        if gap == 0.0:
            return float("inf")
        if self.sd == 0.0:
            return 2.0
        n = np.arange(2, MAX_REPLICATES_NEEDED + 1)
        ok = stats.t.ppf(0.5 + self.level / 2, n - 1) * self.sd / np.sqrt(n) < gap
        return float(n[np.argmax(ok)]) if ok.any() else float("inf")

    @property
    def has_interval(self) -> bool:
        """Whether an interval could be formed (at least two replicates)."""
        return bool(np.isfinite(self.lo) and np.isfinite(self.hi))

    def covers(self, value: float) -> bool:
        """Whether ``value`` lies in the interval (False when there is no interval)."""
        return self.has_interval and self.lo <= value <= self.hi


def paired_values(records, key: str, a: dict, b: dict, by: str = "replicate"):
    """``(va, vb)``: ``r[key]`` of the records matching ``a`` and of those matching ``b`` (dicts of field
    values, e.g. ``{"regressor": "gp"}``), paired on the field ``by``; pairs where either value is not
    finite are left out. Raises ``ValueError`` when a ``by`` value appears twice in one selection."""
    def pick(where):
        out = {}
        for r in records:
            if all(r[k] == v for k, v in where.items()):
                if r[by] in out:
                    raise ValueError(f"{by} = {r[by]!r} appears twice in the records matching {where}; "
                                     f"allowed: one record per {by}")
                out[r[by]] = float(r[key])
        return out

    xa, xb = pick(a), pick(b)
    common = [k for k in xa if k in xb and np.isfinite(xa[k]) and np.isfinite(xb[k])]
    return np.array([xa[k] for k in common]), np.array([xb[k] for k in common])


def paired_interval(diffs, level: float = 0.95) -> PairedInterval:
    """The mean of ``diffs`` (one per replicate) and its Student t interval at ``level`` (0 < level < 1)."""
    if not 0.0 < level < 1.0:
        raise ValueError(f"level = {level!r} is invalid; allowed range: 0 < level < 1")
    d = np.asarray(diffs, dtype=float)
    if d.ndim != 1 or d.size == 0 or not np.all(np.isfinite(d)):
        raise ValueError(f"diffs = {d.tolist()!r} is invalid; allowed: a non-empty 1-D array of finite values")
    m = float(d.mean())
    if d.size < 2:
        return PairedInterval(m, float("nan"), float("nan"), 1, level)
    sd = float(d.std(ddof=1))
    half = float(stats.t.ppf(0.5 + level / 2, d.size - 1) * sd / np.sqrt(d.size))
    return PairedInterval(m, m - half, m + half, int(d.size), level, sd)


def paired_difference(records, key: str, a: dict, b: dict, by: str = "replicate", level: float = 0.95) -> PairedInterval:
    """Mean and interval of ``value(a) - value(b)`` paired on ``by`` (see :func:`paired_values`)."""
    va, vb = paired_values(records, key, a, b, by)
    if va.size == 0:
        raise ValueError(f"no {by} holds finite {key!r} for both {a} and {b}")
    return paired_interval(va - vb, level)


def paired_ratio(records, key: str, a: dict, b: dict, by: str = "replicate", level: float = 0.95) -> PairedInterval:
    """Geometric mean of the per-replicate ratio ``value(a) / value(b)`` (positive values, e.g. errors) and
    its interval: the t interval of the mean log ratio, exponentiated."""
    va, vb = paired_values(records, key, a, b, by)
    if va.size == 0:
        raise ValueError(f"no {by} holds finite {key!r} for both {a} and {b}")
    if np.any(va <= 0) or np.any(vb <= 0):
        raise ValueError(f"{key!r} must be positive for a ratio; got {min(va.min(), vb.min())!r}")
    iv = paired_interval(np.log(va / vb), level)
    return PairedInterval(float(np.exp(iv.mean)), float(np.exp(iv.lo)), float(np.exp(iv.hi)), iv.n, level, iv.sd,
                          ratio=True)
