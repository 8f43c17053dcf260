"""The direct-against-surrogate Monte Carlo comparison (used by chapter 11 and ``benchmarks/bench_uq.py``).

The surrogate is evaluated on ``n_surrogate`` inputs, the direct solver on the first ``n_direct`` of
them (the same inputs), so that both the distributions and the paired, row-by-row errors can be compared.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass

import numpy as np

from ..._common.validation import as_positive_int, as_real
from ...inputs import InputDistribution, as_input_distribution
from .distribution import Exceedance, QuantileTable, exceedance, ks_distance, quantiles
from ...physics.simulator import is_simulator
from .models import UQSetup, as_uq_setup, draw_in_chunks, evaluate
from .rare import along_ray, importance_sampling, limit_for_probability

__all__ = ["outside_box", "MCComparison", "compare_monte_carlo", "tail_limits", "quantile_rows", "quiet",
           "sobol_agreement", "first_departure", "max_index_difference", "RareCheck", "rare_check",
           "same_ranking", "KS_AGREE", "RANK_FLOOR", "OutsideDirect", "outside_direct"]


def outside_box(X, X_train) -> np.ndarray:
    """Rows of ``X`` (n, 5) outside the per-column range of the training inputs ``X_train`` (bool, (n,))."""
    X, Xt = np.asarray(X, dtype=float), np.asarray(X_train, dtype=float)
    return np.any((X < Xt.min(axis=0)) | (X > Xt.max(axis=0)), axis=1)


def tail_limits(y, n_limits: int = 8, p_min: float = 1e-4) -> np.ndarray:
    """Limits at the sample quantiles ``1 - p`` of ``y``, ``p`` log-spaced from 0.5 down to ``p_min``."""
    n_limits = as_positive_int("n_limits", n_limits, 2)
    p_min = as_real("p_min", p_min, 0.0, 0.5, lo_open=True, hi_open=True)
    return np.quantile(np.asarray(y, dtype=float), 1.0 - np.geomspace(0.5, p_min, n_limits))


@dataclass(frozen=True)
class MCComparison:
    """Direct and surrogate Monte Carlo of ``u_max`` (m) and DAF on the same inputs.

    ``u_direct``, ``daf_direct`` (n_direct,) and ``u_surrogate``, ``daf_surrogate`` (n_surrogate,) are the
    samples; ``quantiles`` maps ``"u_max"``/``"daf"`` to ``{"direct", "surrogate"}`` quantile tables;
    ``ks`` maps them to the Kolmogorov–Smirnov ``(statistic, p-value)``; ``exc_direct``/``exc_surrogate`` the
    exceedance of ``u_max`` over ``limits`` (m); ``paired_rel_err`` the ``|u_sur - u_dir| / u_dir`` of the
    first ``n_direct`` rows; ``outside`` (n_direct,) the rows outside the training box (None without
    training inputs); ``seconds`` the wall times of both evaluations.
    """

    u_direct: np.ndarray
    daf_direct: np.ndarray
    u_surrogate: np.ndarray
    daf_surrogate: np.ndarray
    quantiles: dict
    ks: dict
    limits: np.ndarray
    exc_direct: Exceedance
    exc_surrogate: Exceedance
    paired_rel_err: np.ndarray
    outside: np.ndarray | None
    seconds: dict


def _timed(model, X, t, base, chunk):
    t0 = time.perf_counter()
    with warnings.catch_warnings():  # the surrogate's extrapolation is measured (``outside``), not warned
        warnings.filterwarnings("ignore", message=".*outside the training domain.*")
        q = evaluate(model, X, t, base=base, chunk=chunk)
    return q, time.perf_counter() - t0


def compare_monte_carlo(direct, surrogate, t, n_direct: int, n_surrogate: int, seed, *,
                        inputs: InputDistribution | None = None, setup: UQSetup | None = None, limits=None,
                        X_train=None) -> MCComparison:
    """Monte Carlo of ``u_max`` and DAF by ``surrogate`` (``n_surrogate`` inputs) and ``direct`` (the first
    ``n_direct`` of the same inputs, ``n_direct <= n_surrogate``), both ``X -> curves`` (m) on ``t`` (s).

    The inputs are drawn from ``inputs`` (default the paper's distribution; its ``base`` supplies the static
    deflection of the DAF) with one generator seeded by ``seed``; ``setup`` (default :class:`UQSetup`) gives
    the quantile ``levels``, ``conf``, ``p_min`` and ``chunk``. ``limits`` (m) default to :func:`tail_limits`
    of the direct sample down to ``setup.p_min``; ``X_train`` (the surrogate's training inputs) marks the
    rows outside their box.
    """
    inputs, setup = as_input_distribution(inputs), as_uq_setup(setup)
    base, chunk, levels, conf = inputs.base, setup.chunk, setup.levels, setup.conf
    n_direct, n_surrogate = as_positive_int("n_direct", n_direct, 2), as_positive_int("n_surrogate", n_surrogate, 2)
    if n_direct > n_surrogate:
        raise ValueError(f"n_direct = {n_direct} is invalid; allowed range: 2 <= n_direct <= n_surrogate = "
                         f"{n_surrogate}")
    X = draw_in_chunks(inputs, n_surrogate, seed, chunk)
    qs, ts = _timed(surrogate, X, t, base, chunk)
    qd, td = _timed(direct, X[:n_direct], t, base, chunk)
    lim = tail_limits(qd.u_max, p_min=setup.p_min) if limits is None else np.asarray(limits, dtype=float)
    Q = {k: {"direct": quantiles(getattr(qd, k), levels, conf), "surrogate": quantiles(getattr(qs, k), levels, conf)}
         for k in ("u_max", "daf")}
    return MCComparison(
        u_direct=qd.u_max, daf_direct=qd.daf, u_surrogate=qs.u_max, daf_surrogate=qs.daf, quantiles=Q,
        ks={k: ks_distance(getattr(qd, k), getattr(qs, k)) for k in ("u_max", "daf")}, limits=lim,
        exc_direct=exceedance(qd.u_max, lim, conf), exc_surrogate=exceedance(qs.u_max, lim, conf),
        paired_rel_err=np.abs(qs.u_max[:n_direct] - qd.u_max) / np.abs(qd.u_max),
        outside=None if X_train is None else outside_box(X[:n_direct], X_train),
        seconds={"direct": td, "surrogate": ts})


def quantile_rows(Q: QuantileTable, scale: float = 1.0) -> list:
    """``[(level, value, lo, hi)]`` of a quantile table, values multiplied by ``scale`` (e.g. 1e3 for mm)."""
    return [(float(q), float(v) * scale, float(a) * scale, float(b) * scale)
            for q, v, a, b in zip(Q.levels, Q.value, Q.lo, Q.hi)]


def quiet(model):
    """``model`` (a callable or a simulator) with its extrapolation warnings silenced (the extrapolated rows are
    measured instead)."""
    call = model.run if is_simulator(model) else model

    def run(X):
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message=".*outside the training domain.*")
            return call(X)

    return run


def sobol_agreement(a, b, names) -> list:
    """Names of the inputs whose first-order or total indices of ``a`` and ``b`` (objects with ``S1, S1_conf,
    ST, ST_conf``) differ by more than the sum of their interval half-widths; empty when all agree."""
    bad = (np.abs(a.S1 - b.S1) > a.S1_conf + b.S1_conf) | (np.abs(a.ST - b.ST) > a.ST_conf + b.ST_conf)
    return [n for n, x in zip(names, bad) if x]


def first_departure(x, y_ref, y, rel: float = 0.05) -> float:
    """The first ``x`` at which ``|y - y_ref| > rel |y_ref|`` (NaN if never): where a surrogate leaves the truth."""
    x, y_ref, y = (np.asarray(a, dtype=float) for a in (x, y_ref, y))
    off = np.flatnonzero(np.abs(y - y_ref) > rel * np.abs(y_ref))
    return float(x[off[0]]) if off.size else float("nan")


def max_index_difference(a, b) -> float:
    """The largest ``|S_a - S_b|`` over the first-order and total indices of two results (``S1``, ``ST``)."""
    return float(max(np.max(np.abs(a.S1 - b.S1)), np.max(np.abs(a.ST - b.ST))))


@dataclass(frozen=True)
class RareCheck:
    """A rare limit found by FORM on the direct solver, importance sampling with both models around its design
    point, and ``u_max`` (m) of both along the line from the mean inputs to the design point (reliability
    indices ``beta_line``); ``beta_edge`` where that line leaves the training inputs' range, ``beta_departure``
    where the surrogate first departs from the direct solver by more than 5 % (NaN if never)."""

    design: object
    direct: object
    surrogate: object
    beta_line: np.ndarray
    u_direct: np.ndarray
    u_surrogate: np.ndarray
    beta_edge: float
    beta_departure: float


def rare_check(direct, surrogate, t, p_target: float, seed, *, inputs: InputDistribution | None = None,
               setup: UQSetup | None = None, n_direct: int = 4000, n_surrogate: int = 20_000,
               X_train=None) -> RareCheck:
    """FORM limit of probability ``p_target`` on ``direct``, then importance sampling of ``direct`` (``n_direct``
    runs at most, blocks of 500) and ``surrogate`` (``n_surrogate`` at most) around its design point; the
    inputs distributed as ``inputs`` (default the paper's), the estimators set by ``setup`` (default
    :class:`UQSetup`)."""
    inputs, setup = as_input_distribution(inputs), as_uq_setup(setup)
    dp = limit_for_probability(direct, t, p_target, inputs=inputs, chunk=setup.chunk)
    kw = dict(inputs=inputs, setup=setup)
    is_d = importance_sampling(direct, t, dp, seed, n_max=n_direct, block=min(500, n_direct), **kw)
    is_s = importance_sampling(surrogate, t, dp, seed, n_max=n_surrogate, **kw)
    beta, X_line, u_d = along_ray(direct, t, dp, np.linspace(0.0, 1.2, 49), inputs=inputs)
    u_s = evaluate(surrogate, X_line, t, base=inputs.base, chunk=setup.chunk).u_max
    edge = np.zeros(beta.size, dtype=bool) if X_train is None else outside_box(X_line, X_train)
    return RareCheck(design=dp, direct=is_d, surrogate=is_s, beta_line=beta, u_direct=u_d, u_surrogate=u_s,
                     beta_edge=float(beta[edge][0]) if edge.any() else float("nan"),
                     beta_departure=first_departure(beta, u_d, u_s))


#: Kolmogorov–Smirnov distance below which two distributions are said to agree (CDFs within 1 point).
KS_AGREE = 0.01
#: First-order indices above this count in the ranking of the inputs.
RANK_FLOOR = 0.05


def same_ranking(a, b, floor: float = RANK_FLOOR) -> bool:
    """Whether two sets of first-order indices (``.S1`` with half-widths ``.S1_conf``) rank the inputs alike.

    A pair of inputs (one of them above ``floor``) is ranked differently only if one set orders it beyond its
    intervals (difference larger than the sum of the two half-widths) and the other orders it the other way;
    pairs that neither set separates count as tied.
    """
    A, B = np.asarray(a.S1), np.asarray(b.S1)
    cA, cB = np.asarray(a.S1_conf), np.asarray(b.S1_conf)
    for i in range(A.size):
        for j in range(i + 1, A.size):
            if max(A[i], A[j], B[i], B[j]) <= floor:
                continue
            dA, dB = A[i] - A[j], B[i] - B[j]
            if (abs(dA) > cA[i] + cA[j] and dA * dB < 0) or (abs(dB) > cB[i] + cB[j] and dA * dB < 0):
                return False
    return True




@dataclass(frozen=True)
class OutsideDirect:
    """Where the surrogate's answers lie outside the direct solver's intervals on the same inputs.

    ``exceedance_limits``: the limits (m) whose surrogate exceedance probability is outside the direct
    Clopper–Pearson interval, of ``n_limits``; ``quantiles``: ``(quantity, level)`` pairs whose surrogate quantile
    is outside the direct order-statistic interval; ``ks``: the Kolmogorov–Smirnov distances
    ``{"u_max": D, "daf": D}`` and ``ks_daf_bound`` the DAF's bound; ``rare``: whether the surrogate's rare-limit
    estimate is outside the direct importance-sampling interval (None without a rare check).
    """

    exceedance_limits: tuple
    n_limits: int
    quantiles: tuple
    ks: dict
    ks_daf_bound: float
    rare: bool | None

    @property
    def any(self) -> bool:
        """Whether any answer lies outside (the DAF's distance above its bound counts)."""
        return bool(self.exceedance_limits or self.quantiles or self.ks["daf"] >= self.ks_daf_bound or self.rare)


def outside_direct(mc: MCComparison, rare_direct=None, rare_surrogate=None,
                   ks_daf_bound: float | None = None) -> OutsideDirect:
    """Every place where ``mc``'s surrogate answers leave the direct intervals (exceedance at each limit, each
    quantile of u_max and DAF) and, given the two rare-limit estimates (``.pf``, ``.lo``, ``.hi``), the rare limit."""
    ks_daf_bound = KS_AGREE if ks_daf_bound is None else ks_daf_bound  # the DAF's distributions agree below it
    e, es = mc.exc_direct, mc.exc_surrogate
    limits = tuple(float(u) for u, p, lo, hi in zip(mc.limits, es.p, e.lo, e.hi) if not lo <= p <= hi)
    qs = []
    for k in ("u_max", "daf"):
        d, s_ = mc.quantiles[k]["direct"], mc.quantiles[k]["surrogate"]
        qs += [(k, float(q)) for q, v, lo, hi in zip(d.levels, s_.value, d.lo, d.hi) if not lo <= v <= hi]
    rare = None
    if rare_direct is not None and rare_surrogate is not None:
        rare = not rare_direct.lo <= rare_surrogate.pf <= rare_direct.hi
    return OutsideDirect(exceedance_limits=limits, n_limits=int(np.size(mc.limits)), quantiles=tuple(qs),
                         ks={k: float(v[0]) for k, v in mc.ks.items()}, ks_daf_bound=float(ks_daf_bound), rare=rare)
