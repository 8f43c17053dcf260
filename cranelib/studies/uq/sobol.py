"""Sobol' sensitivity indices with SALib: scalar outputs, time-resolved indices, generalized indices of a curve.

The problem is the inputs' :meth:`cranelib.inputs.InputDistribution.to_salib`; the design is SALib's Saltelli extension of the Sobol' sequence (``SALib.sample.sobol``, no second-order
terms: ``n_base (d + 2)`` model runs), the estimators SALib's (``SALib.analyze.sobol``: Saltelli 2010 for
the first-order, Jansen for the total indices), the intervals SALib's bootstrap. The generalized
(aggregated) indices of a vector output ``Y = (Y_1, ..., Y_k)`` (Gamboa, Janon, Klein & Lagnoux 2014) are

``S_i = sum_k Var(E[Y_k | X_i]) / sum_k Var(Y_k) = sum_k V_k S_i^(k) / sum_k V_k``,

computed here from SALib's per-coordinate indices and their bootstrap replicates (the same resampled rows
for every coordinate). With ``Y_k = <u - mean, phi_k>`` the KL coordinates of a curve (orthonormal basis
of the weighted L² of time), this is the generalized index of the whole curve truncated at ``p`` terms.

:func:`pce_indices` reads the indices off a polynomial chaos expansion (OpenTURNS) fitted to a few runs:
analytic for the fitted polynomial, beside the sampled ones.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from scipy.stats import norm

from ..._common.validation import as_positive_int, as_real
from ...inputs import InputDistribution, as_input_distribution
from ...physics.params import INPUT_NAMES
from .models import UQSetup, as_uq_setup, evaluate

__all__ = ["sobol_design", "SobolIndices", "sobol_indices", "aggregated_indices",
           "SobolStudy", "sobol_study", "pce_indices"]


def _salib_seed(seed) -> int:
    # SALib treats seed = 0 as "no seed": map every seed >= 0 to a positive one, deterministically
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed = {seed!r} is invalid; allowed: an integer >= 0")
    return int(np.random.SeedSequence(int(seed)).generate_state(1)[0]) + 1


def sobol_design(problem: dict, n_base: int, seed) -> np.ndarray:
    """Saltelli design of ``n_base (d + 2)`` rows (``n_base`` a power of 2 >= 4), scrambled and seeded."""
    from SALib.sample import sobol as sobol_sample

    n_base = as_positive_int("n_base", n_base, 4)
    if n_base & (n_base - 1):
        raise ValueError(f"n_base = {n_base!r} is invalid; allowed: a power of 2 >= 4")
    return sobol_sample.sample(problem, n_base, calc_second_order=False, scramble=True, seed=_salib_seed(seed))


@dataclass(frozen=True)
class SobolIndices:
    """First-order ``S1`` and total ``ST`` indices (shape ``(d,)``, or ``(k, d)`` for ``k`` outputs) with the
    half-widths ``S1_conf``, ``ST_conf`` of their ``conf`` bootstrap intervals; ``names`` the inputs."""

    S1: np.ndarray
    S1_conf: np.ndarray
    ST: np.ndarray
    ST_conf: np.ndarray
    names: tuple
    conf: float


def _analyze(problem, y, seed, conf, num_resamples, keep=False):
    from SALib.analyze import sobol as sobol_analyze

    return sobol_analyze.analyze(problem, y, calc_second_order=False, num_resamples=num_resamples,
                                 conf_level=conf, seed=_salib_seed(seed), keep_resamples=keep)


def _checked(problem, Y, conf, num_resamples):
    raw = np.asarray(Y)
    if raw.dtype.kind not in "biuf":
        raise ValueError(f"Y has dtype {raw.dtype} (shape {raw.shape}); allowed: real numbers (the model outputs)")
    Y = raw.astype(np.float64)
    d = problem["num_vars"]
    if Y.ndim not in (1, 2) or Y.shape[0] % (d + 2):
        raise ValueError(f"Y has shape {Y.shape}; allowed: (n_base (d + 2),) or (n_base (d + 2), k), d = {d}")
    if not np.all(np.isfinite(Y)):
        bad = np.argwhere(~np.isfinite(Y.reshape(Y.shape[0], -1)))
        i, j = int(bad[0][0]), int(bad[0][1])
        where = f"Y[{i}]" if Y.ndim == 1 else f"Y[{i}, {j}]"
        raise ValueError(f"{where} = {float(Y.reshape(Y.shape[0], -1)[i, j])!r} (design row {i}; {len(bad)} non-finite "
                         "value(s)); allowed: finite outputs")
    conf = as_real("conf", conf, 0.0, 1.0, lo_open=True, hi_open=True)
    return Y, conf, as_positive_int("num_resamples", num_resamples, 2)


def sobol_indices(problem: dict, Y, *, seed, conf: float = 0.95, num_resamples: int = 200) -> SobolIndices:
    """Sobol' indices of the outputs ``Y`` of a :func:`sobol_design` (one column per output if 2-D).

    A column with zero variance (e.g. the deflection at ``t = 0``) gets NaN indices.
    """
    Y, conf, num_resamples = _checked(problem, Y, conf, num_resamples)
    cols = Y.reshape(Y.shape[0], -1)
    d = problem["num_vars"]
    out = {k: np.full((cols.shape[1], d), np.nan) for k in ("S1", "S1_conf", "ST", "ST_conf")}
    for j in range(cols.shape[1]):
        if np.std(cols[:, j]) > 0:
            r = _analyze(problem, cols[:, j], seed, conf, num_resamples)
            for k in out:
                out[k][j] = r[k]
    if Y.ndim == 1:
        out = {k: v[0] for k, v in out.items()}
    return SobolIndices(names=tuple(problem["names"]), conf=conf, **out)


def aggregated_indices(problem: dict, Y, *, seed, conf: float = 0.95, num_resamples: int = 200) -> SobolIndices:
    """Generalized (aggregated) Sobol' indices of the vector output ``Y`` (rows of a :func:`sobol_design`).

    ``S_i = sum_k V_k S_i^(k) / sum_k V_k`` with ``V_k`` the sample variance of column ``k``; the interval
    half-width is ``z_conf`` times the standard deviation of the same combination of SALib's bootstrap
    replicates (the resampled rows are the same for every column, as SALib seeds them identically).
    """
    Y, conf, num_resamples = _checked(problem, Y, conf, num_resamples)
    if Y.ndim != 2:
        raise ValueError(f"Y has shape {Y.shape}; aggregated indices need a 2-D output (n, k)")
    V = np.var(Y, axis=0)
    keep = V > 0
    if not keep.any():
        raise ValueError("Y has zero variance in every column; the aggregated indices are undefined")
    w = V[keep] / V[keep].sum()
    acc = {k: 0.0 for k in ("S1", "ST", "S1_all", "ST_all")}
    for wk, j in zip(w, np.flatnonzero(keep)):
        r = _analyze(problem, Y[:, j], seed, conf, num_resamples, keep=True)
        acc["S1"] = acc["S1"] + wk * r["S1"]
        acc["ST"] = acc["ST"] + wk * r["ST"]
        acc["S1_all"] = acc["S1_all"] + wk * r["S1_conf_all"]
        acc["ST_all"] = acc["ST_all"] + wk * r["ST_conf_all"]
    z = norm.ppf(0.5 + conf / 2)
    return SobolIndices(S1=np.asarray(acc["S1"]), S1_conf=z * np.std(acc["S1_all"], axis=0, ddof=1),
                        ST=np.asarray(acc["ST"]), ST_conf=z * np.std(acc["ST_all"], axis=0, ddof=1),
                        names=tuple(problem["names"]), conf=conf)


@dataclass(frozen=True)
class SobolStudy:
    """One Sobol' study of a model: indices of ``u_max`` and ``daf``; optionally time-resolved indices at
    ``t_sel`` (s) and the generalized indices of the curve from its first ``p`` KL coordinates;
    ``n_runs`` model evaluations in ``seconds`` (wall clock of the evaluations)."""

    u_max: SobolIndices
    daf: SobolIndices
    t_sel: np.ndarray | None
    time_resolved: SobolIndices | None
    curve: SobolIndices | None
    n_base: int
    n_runs: int
    seconds: float


def sobol_study(model, t, n_base: int, seed, *, inputs: InputDistribution | None = None, setup: UQSetup | None = None,
                n_times: int = 0, kl=None, p: int | None = None) -> SobolStudy:
    """Sobol' indices of ``model`` (``X -> curves``, m) on the time grid ``t`` (s), the inputs distributed as
    ``inputs`` (default the paper's distribution).

    ``n_base`` (a power of 2) base rows give ``7 n_base`` runs; ``n_times`` > 0 adds time-resolved indices of
    the deflection at that many equally spaced times (``t = 0`` excluded); ``kl`` with ``p`` (KL order) adds
    the generalized indices of the whole curve; ``setup`` (default :class:`UQSetup`) gives ``conf``,
    ``num_resamples`` and ``chunk``. The same ``seed`` gives the same design and bootstrap, so two models
    (direct, surrogate) are compared with the same estimator on the same inputs.
    """
    inputs, setup = as_input_distribution(inputs), as_uq_setup(setup)
    problem = inputs.to_salib()
    X = sobol_design(problem, n_base, seed)
    t = np.asarray(t, dtype=np.float64)
    idx = None
    if n_times:
        n_times = as_positive_int("n_times", n_times)
        idx = np.unique(np.linspace(1, t.size - 1, n_times).round().astype(np.int64))
    t0 = time.perf_counter()
    q = evaluate(model, X, t, base=inputs.base, chunk=setup.chunk, time_index=idx, kl=kl, p=p)
    seconds = time.perf_counter() - t0
    kw = dict(seed=seed, conf=setup.conf, num_resamples=setup.num_resamples)
    tr = None if idx is None else sobol_indices(problem, q.at_times, **kw)
    curve = None
    if kl is not None:
        curve = aggregated_indices(problem, q.eta * np.sqrt(kl.eigenvalues[: int(p)]), **kw)
    return SobolStudy(u_max=sobol_indices(problem, q.u_max, **kw), daf=sobol_indices(problem, q.daf, **kw),
                      t_sel=None if idx is None else t[idx], time_resolved=tr, curve=curve,
                      n_base=int(n_base), n_runs=X.shape[0], seconds=seconds)


def pce_indices(X, y, *, inputs: InputDistribution | None = None, degree: int | None = None):
    """Sobol' indices read off a polynomial chaos expansion of ``y`` fitted to the runs ``(X, y)`` (OpenTURNS),
    on the distribution ``inputs`` (default the paper's).

    A full basis of total degree ``degree`` (orthonormal polynomials of the inputs' normal marginals) is fitted
    by least squares (``ot.FunctionalChaosAlgorithm``, ``ot.FixedStrategy``); the indices are the expansion's
    own (``ot.FunctionalChaosSobolIndices``), exact for the fitted polynomial. No interval: ``*_conf`` are NaN.
    ``degree=None`` takes the largest degree up to 3 with at most ``n / 2`` terms (at least 1). Returns
    ``(SobolIndices, degree)``.
    """
    import openturns as ot

    X = np.asarray(X, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64).reshape(-1)
    dist = as_input_distribution(inputs).to_openturns()
    d = dist.getDimension()
    basis = ot.OrthogonalProductPolynomialFactory(
        [ot.StandardDistributionPolynomialFactory(dist.getMarginal(i)) for i in range(d)])
    terms = basis.getEnumerateFunction().getStrataCumulatedCardinal
    if degree is None:
        degree = max([1] + [k for k in (1, 2, 3) if terms(k) <= y.size / 2])
    degree = as_positive_int("degree", degree)
    n_terms = terms(degree)
    if X.ndim != 2 or X.shape != (y.size, d) or y.size < n_terms:
        raise ValueError(f"X has shape {X.shape} and y {y.shape}; allowed: (n, {d}) and (n,) with n >= {n_terms} "
                         f"(the number of terms of degree {degree})")
    algo = ot.FunctionalChaosAlgorithm(ot.Sample(X), ot.Sample(y[:, None]), dist, ot.FixedStrategy(basis, n_terms),
                                       ot.LeastSquaresStrategy())
    algo.run()
    si = ot.FunctionalChaosSobolIndices(algo.getResult())
    S1 = np.array([si.getSobolIndex(i) for i in range(d)])
    ST = np.array([si.getSobolTotalIndex(i) for i in range(d)])
    nan = np.full(d, np.nan)
    return SobolIndices(S1=S1, S1_conf=nan, ST=ST, ST_conf=nan.copy(), names=tuple(INPUT_NAMES),
                        conf=float("nan")), degree
