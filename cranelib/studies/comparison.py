"""Surrogates side by side: replicates, learning curves, training designs and the tails (seeded studies).

Every study simulates its own data with :func:`cranelib.physics.simulate.simulate_batch`, fits each regressor of
:mod:`cranelib.surrogate.regressors` through :meth:`cranelib.surrogate.Surrogate.fit` and scores it on held-out
configurations the surrogate never saw (neither its KL expansion nor its regressor). A record is a flat
dict: ``regressor``, ``replicate``, ``n_train``, ``design``, ``r2`` (the paper's), ``r2_fluctuation``
(against the pointwise mean curve: the stricter one, by which the comparison ranks), ``max_error``
(m), ``mode_error_share`` (each KL coordinate's share of the regression error, ``Surrogate.evaluate``),
``fit_s`` (wall time of ``Surrogate.fit`` given the KL expansion, which the regressors of one
training set share: the regressor's own cost), ``tail_max_error`` (m, over the held-out inputs beyond
:data:`TAIL_DISTANCE`), the per-held-out-curve ``curve_max_error`` (m) and ``distance`` (Mahalanobis
distance of the input from the input distribution's mean), the held-out inputs ``heldout_X`` and the
fitted ``surrogate``.

Seeds: replicate ``r`` of a study seeded ``seed`` draws everything from
``numpy.random.SeedSequence([seed, r])``: its Monte Carlo sample, its hold-out, and the regressor's
division and initial weights. The same seed gives the same records (timings aside).
"""

from __future__ import annotations

import time
import warnings

import numpy as np

from ..kl import metrics
from .._validation import as_positive_int
from ..physics.params import INPUT_NAMES, CraneParams

__all__ = ["REGRESSOR_IDS", "regressor_options", "distances", "score", "replicate_study", "velocity_study",
           "learning_curves",
           "design_comparison", "summarize", "failing_configurations", "percentile_of"]

#: The regressors compared, in the order of the tables.
REGRESSOR_IDS = ("lm-mlp-fast", "lm-mlp", "mlp-lbfgs", "gp", "pce", "rbf")
SIGMA = 0.1
#: Held-out inputs at least this Mahalanobis distance from the mean are "far-tail" (the 90 % quantile of
#: the distance for 5 independent standard normals, sqrt of the chi²(5) 0.9 quantile): ``tail_max_error``.
TAIL_DISTANCE = 3.0391


def regressor_options(name: str, profile: str = "paper", base: CraneParams | None = None) -> dict:
    """``Surrogate.fit`` keyword arguments for regressor ``name`` in a ``profile`` (``"paper"`` or ``"quick"``).

    ``lm-mlp-fast``: the defaults (1 run, at most 80 epochs; quick: 40 epochs); ``lm-mlp``: the paper's
    network and training, 3 restarts (in threads on the usable cores), 1000 epochs (quick: 1 restart,
    100 epochs); ``pce``: on
    the true input distribution ``N(mean_i, (0.1 mean_i)²)``; ``gp``: 2 optimizer starts, 200 iterations,
    hyper-parameters on 300 rows
    (quick: 1 start, 40); ``mlp-lbfgs``: 2000 iterations (quick: 300); ``rbf``: defaults.
    """
    if profile not in ("paper", "quick"):
        raise ValueError(f"profile = {profile!r} is invalid; allowed: 'paper', 'quick'")
    quick = profile == "quick"
    mu = (base or CraneParams()).inputs()
    table = {
        "lm-mlp-fast": dict(regressor_options=dict(epochs=40) if quick else {}),
        "lm-mlp": dict(restarts=1 if quick else 3, epochs=100 if quick else 1000),
        "mlp-lbfgs": dict(regressor_options=dict(max_iter=300 if quick else 2000)),
        "gp": dict(regressor_options=dict(n_restarts_optimizer=0 if quick else 1, max_iter=40 if quick else 200,
                                          hyper_rows=None if quick else 300)),
        "pce": dict(regressor_options=dict(dist_mean=mu, dist_std=SIGMA * mu)),
        "rbf": dict(regressor_options={}),
    }
    if name not in table:
        raise ValueError(f"regressor = {name!r} is invalid; allowed: {', '.join(map(repr, table))}")
    return {"regressor": name, **table[name]}


def distances(X, base: CraneParams | None = None) -> np.ndarray:
    """Mahalanobis distance of each input row from the mean of the input distribution (independent
    normals, relative standard deviation 0.1): ``|z|`` with ``z_i = (x_i / mean_i - 1) / 0.1``."""
    z = (np.asarray(X, dtype=np.float64) / (base or CraneParams()).inputs() - 1.0) / SIGMA
    return np.sqrt(np.sum(z * z, axis=1))


def _simulate(X, base, scheme, output="displacement"):
    from ..physics.simulate import simulate_batch

    R = simulate_batch(X, base=base, scheme=scheme)
    return getattr(R, output), R.t


def score(sur, X, curves) -> dict:
    """``r2``, ``r2_fluctuation``, ``max_error`` (m) and ``curve_max_error`` (m, one per curve) of ``sur`` on ``(X, curves)``."""
    pred = sur.predict(X, warn=False)
    return {"r2": metrics.r2_score(curves, pred), "r2_fluctuation": metrics.r2_fluctuation(curves, pred),
            "max_error": metrics.max_abs_error(curves, pred),
            "curve_max_error": np.max(np.abs(curves - pred), axis=1)}


def _fit_and_score(name, X, C, t, Xh, Ch, p, seed, profile, base, overrides, kl=None):
    from ..surrogate.regressors.base import one_blas_thread
    from ..surrogate.surrogate import Surrogate

    kw = regressor_options(name, profile, base)
    kw["kl"] = kl
    kw.update((overrides or {}).get(name, {}))
    t0 = time.perf_counter()
    with warnings.catch_warnings(), one_blas_thread():
        warnings.simplefilter("ignore", UserWarning)  # e.g. torch/scipy notes; scores say how well it did
        sur = Surrogate.fit(X, C, t, p=p, seed=seed, input_names=INPUT_NAMES, **kw)
    fit_s = time.perf_counter() - t0
    out = score(sur, Xh, Ch)
    out["mode_error_share"] = sur.evaluate(Xh, Ch)["mode_error_share"]
    d = distances(Xh, base)
    far = d >= TAIL_DISTANCE
    out.update(regressor=name, fit_s=fit_s, distance=d, surrogate=sur, heldout_X=np.asarray(Xh),
               tail_max_error=float(out["curve_max_error"][far].max()) if far.any() else float("nan"))
    return out


def _fit_all(regressors, X, C, t, Xh, Ch, p, seed, profile, base, overrides, extra, records, progress):
    """Every regressor on one training set (one KL fit shared), records appended."""
    from ..kl.expansion import KLExpansion
    from ..surrogate.regressors.base import one_blas_thread

    with one_blas_thread():  # small dense problems: one BLAS thread is faster on a shared machine
        kl = KLExpansion.fit(C, t)
    for name in regressors:
        rec = _fit_and_score(name, X, C, t, Xh, Ch, p, seed, profile, base, overrides, kl)
        rec.update(extra)
        records.append(rec)
        if progress:
            progress(rec)


def _check_sizes(n_samples, n_heldout, p):
    from .reproduce import check_heldout

    check_heldout(as_positive_int("n_samples", n_samples), as_positive_int("n_heldout", n_heldout))
    if n_samples - n_heldout <= p:
        raise ValueError(f"p = {p} is invalid; allowed range: p < n_samples - n_heldout = {n_samples - n_heldout}")


def _check_names(regressors, profile, base, designs=()):
    """Every regressor id, the profile and every design name, checked before anything is simulated."""
    from ..inputs.designs import DESIGNS

    if isinstance(regressors, str) or not len(regressors):
        raise ValueError(f"regressors = {regressors!r} is invalid; allowed: a non-empty sequence of "
                         f"{', '.join(map(repr, REGRESSOR_IDS))}")
    for name in regressors:
        regressor_options(name, profile, base)
    for d in designs:
        if d not in DESIGNS:
            raise ValueError(f"design = {d!r} is invalid; allowed: {', '.join(map(repr, DESIGNS))}")


def _streams(seed, r):
    """Three integer seeds (sample, hold-out, fit) of replicate ``r``."""
    return [int(s) for s in np.random.SeedSequence([int(seed), int(r)]).generate_state(3)]


def replicate_study(regressors=REGRESSOR_IDS, n_replicates=20, n_samples=1000, n_heldout=50, seed=2023, p=10,
                    profile="paper", base=None, scheme="implicit", overrides=None, progress=None) -> list:
    """The paper's pipeline repeated: per replicate a new Monte Carlo sample of ``n_samples``, a new hold-out
    of ``n_heldout``, new divisions and initial weights; every regressor on the same data of a replicate.

    Returns a list of records (see the module docstring), one per regressor and replicate.
    """
    from ..inputs.sampling import sample_inputs

    n_replicates = as_positive_int("n_replicates", n_replicates)
    _check_names(regressors, profile, base)
    _check_sizes(n_samples, n_heldout, p)
    records = []
    for r in range(n_replicates):
        s_sample, s_hold, s_fit = _streams(seed, r)
        X = sample_inputs(n_samples, seed=s_sample, mean=base, sigma=SIGMA)
        C, t = _simulate(X, base, scheme)
        held = np.random.default_rng(s_hold).permutation(n_samples)[:n_heldout]
        train = np.setdiff1d(np.arange(n_samples), held)
        _fit_all(regressors, X[train], C[train], t, X[held], C[held], p, s_fit, profile, base, overrides,
                 dict(replicate=r, n_train=len(train), design="random"), records, progress)
    return records


def velocity_study(regressors=REGRESSOR_IDS, n_samples=1000, n_heldout=50, seed=2023, tol=1e-3, profile="paper",
                   base=None, scheme="implicit", overrides=None, progress=None):
    """The same pipeline for the midspan velocity (m/s), with ``p`` the smallest order with ``Err(p) < tol``
    of the training curves' KL expansion. Uses the Monte Carlo sample and hold-out of replicate 0 of
    :func:`replicate_study` with the same ``seed``. Returns ``(records, p)``; errors in m/s."""
    from ..kl.expansion import KLExpansion
    from ..inputs.sampling import sample_inputs

    _check_names(regressors, profile, base)
    _check_sizes(n_samples, n_heldout, 1)
    s_sample, s_hold, s_fit = _streams(seed, 0)
    X = sample_inputs(n_samples, seed=s_sample, mean=base, sigma=SIGMA)
    V, t = _simulate(X, base, scheme, "velocity")
    held = np.random.default_rng(s_hold).permutation(n_samples)[:n_heldout]
    train = np.setdiff1d(np.arange(n_samples), held)
    p = KLExpansion.fit(V[train], t).truncation_order(tol)
    records = []
    _fit_all(regressors, X[train], V[train], t, X[held], V[held], p, s_fit, profile, base, overrides,
             dict(replicate=0, n_train=len(train), design="random", output="velocity", p=p), records, progress)
    return records, p


def learning_curves(regressors=REGRESSOR_IDS, sizes=(50, 100, 200, 400, 950), n_replicates=5, n_heldout=50,
                    seed=2023, p=10, profile="paper", base=None, scheme="implicit", overrides=None,
                    progress=None) -> list:
    """Held-out scores against the number of training simulations: per replicate one random pool of
    ``max(sizes)`` training and ``n_heldout`` held-out configurations; the training sets are nested
    (the first ``n`` rows of the pool). Returns records with ``n_train``."""
    from ..inputs.sampling import sample_inputs

    _check_names(regressors, profile, base)
    sizes = sorted(as_positive_int("sizes", s, minimum=2) for s in sizes)
    as_positive_int("n_heldout", n_heldout, minimum=2)
    records = []
    for r in range(as_positive_int("n_replicates", n_replicates)):
        s_sample, _, s_fit = _streams(seed, r)
        X = sample_inputs(sizes[-1] + n_heldout, seed=s_sample, mean=base, sigma=SIGMA)
        C, t = _simulate(X, base, scheme)
        Xh, Ch = X[sizes[-1]:], C[sizes[-1]:]
        for n in sizes:
            if p < n:
                _fit_all(regressors, X[:n], C[:n], t, Xh, Ch, p, s_fit, profile, base, overrides,
                         dict(replicate=r, n_train=n, design="random"), records, progress)
    return records


def design_comparison(regressors=REGRESSOR_IDS, designs=("random", "lhs", "sobol", "wide"), n_train=200,
                      n_heldout=200, n_replicates=5, seed=2023, p=10, profile="paper", base=None,
                      scheme="implicit", width=4.0, overrides=None, progress=None) -> list:
    """Training designs at equal simulation count, scored on one random held-out set (the paper's
    distribution, drawn once from ``seed``). Per replicate each design draws its own ``n_train`` points
    (:func:`cranelib.inputs.designs.design_inputs`). Returns records with ``design``."""
    from ..inputs.designs import design_inputs
    from ..inputs.sampling import sample_inputs

    _check_names(regressors, profile, base, designs)
    as_positive_int("n_heldout", n_heldout, minimum=2)
    if as_positive_int("n_train", n_train) <= p:
        raise ValueError(f"n_train = {n_train} is invalid; allowed range: n_train > p = {p}")
    s_held = int(np.random.SeedSequence([int(seed), 10 ** 6]).generate_state(1)[0])
    Xh = sample_inputs(n_heldout, seed=s_held, mean=base, sigma=SIGMA)
    Ch, t = _simulate(Xh, base, scheme)
    records = []
    for r in range(as_positive_int("n_replicates", n_replicates)):
        s_sample, _, s_fit = _streams(seed, r)
        for design in designs:
            X = design_inputs(n_train, s_sample, design, mean=base, sigma=SIGMA, width=width)
            C, _ = _simulate(X, base, scheme)
            _fit_all(regressors, X, C, t, Xh, Ch, p, s_fit, profile, base, overrides,
                     dict(replicate=r, n_train=n_train, design=design), records, progress)
    return records


def summarize(records, key="r2_fluctuation", by=("regressor",)) -> dict:
    """``{group: {"median", "q05", "q95", "worst", "best", "n"}}`` of ``key`` over the records of each group
    (``group`` a tuple of the ``by`` fields, or the single field's value). "worst" is the minimum for the
    R² keys and the maximum for the errors."""
    groups: dict = {}
    for rec in records:
        g = tuple(rec[b] for b in by)
        groups.setdefault(g[0] if len(g) == 1 else g, []).append(float(rec[key]))
    higher_better = key.startswith("r2")
    out = {}
    for g, v in groups.items():
        a = np.array(v)
        out[g] = {"median": float(np.median(a)), "q05": float(np.quantile(a, 0.05)),
                  "q95": float(np.quantile(a, 0.95)), "worst": float(a.min() if higher_better else a.max()),
                  "best": float(a.max() if higher_better else a.min()), "n": int(a.size)}
    return out


def percentile_of(value: float, values) -> float:
    """Share (0..1) of ``values`` below ``value``: where e.g. the paper's 0.9997 falls in a distribution."""
    a = np.asarray(values, dtype=np.float64)
    return float(np.mean(a < value)) if a.size else float("nan")


def failing_configurations(X, curve_max_error, factor: float = 5.0, base: CraneParams | None = None,
                           domain=None) -> list:
    """Held-out configurations whose largest pointwise error exceeds ``factor`` times the median one.

    Returns a list (worst first) of ``{"row", "max_error" (m), "distance", "z" (dict of the relative
    deviations in standard deviations per input), "extreme_input" (the input furthest from its mean),
    "outside" (the inputs outside ``domain = (min, max)``, the surrogate's training domain, if given)}``.
    """
    X = np.asarray(X, dtype=np.float64)
    e = np.asarray(curve_max_error, dtype=np.float64)
    z = (X / (base or CraneParams()).inputs() - 1.0) / SIGMA
    d = np.sqrt(np.sum(z * z, axis=1))
    bad = np.flatnonzero(e > factor * np.median(e))
    out = (np.zeros(X.shape, dtype=bool) if domain is None
           else (X < np.asarray(domain[0])) | (X > np.asarray(domain[1])))
    return [{"row": int(i), "max_error": float(e[i]), "distance": float(d[i]),
             "z": {n: float(v) for n, v in zip(INPUT_NAMES, z[i])},
             "extreme_input": INPUT_NAMES[int(np.argmax(np.abs(z[i])))],
             "outside": [INPUT_NAMES[j] for j in np.flatnonzero(out[i])]}
            for i in bad[np.argsort(-e[bad])]]


def bands(records, key="r2_fluctuation", by="n_train", regressors=None, q=(0.05, 0.95)):
    """``(levels, median, low, high)`` of ``1 - key`` (R² keys) or ``key`` (errors) per regressor over the
    replicates, at each value of ``by`` (sorted); dicts of arrays, NaN where a level was not run."""
    regressors = list(regressors or dict.fromkeys(r["regressor"] for r in records))
    levels = sorted({r[by] for r in records})
    med, lo, hi = ({n: np.full(len(levels), np.nan) for n in regressors} for _ in range(3))
    for n in regressors:
        for i, lev in enumerate(levels):
            v = np.array([r[key] for r in records if r["regressor"] == n and r[by] == lev], dtype=float)
            v = v[np.isfinite(v)]
            if v.size:
                v = 1.0 - v if key.startswith("r2") else v
                med[n][i], lo[n][i], hi[n][i] = np.median(v), np.quantile(v, q[0]), np.quantile(v, q[1])
    return levels, med, lo, hi


# ------------------------------------------------------------------------ wording of the chapter's claims
def paper_position_phrase(share_below: float) -> str:
    """Where the paper's R² falls in a replicate distribution, from the share of replicates below it."""
    if share_below <= 0.0:
        return "below every replicate"
    if share_below >= 1.0:
        return "above every replicate"
    return f"above {share_below:.0%} of the replicates"


def design_phrase(tail_random: float, tail_design: float) -> str:
    """Whether a design lowers the far-tail error of the random design (by more than 10 %)."""
    if not (np.isfinite(tail_random) and np.isfinite(tail_design)):
        return "cannot be compared on"
    return "lowers" if tail_design < 0.9 * tail_random else "does not lower"


def failure_sentence(fails: list, factor: float = 5.0) -> str:
    """A sentence on :func:`failing_configurations` (its ``factor``): how many, and the worst one."""
    if not fails:
        return f"no held-out curve has a largest error above {factor:g} times the median curve's"
    f = fails[0]
    n = len(fails)
    head = f"{n} held-out curve{'s' if n > 1 else ''} ha{'ve' if n > 1 else 's'} a largest error above {factor:g} times"
    where = (f"outside the training domain in {', '.join(f['outside'])}" if f.get("outside")
             else "inside the training domain")
    return (f"{head} the median curve's; the worst, {f['max_error'] * 1e3:.3g} mm, is a configuration at Mahalanobis "
            f"distance {f['distance']:.3g} whose {f['extreme_input']} lies {f['z'][f['extreme_input']]:+.2f} σ from its "
            f"mean, {where}")


def size_to_reach(levels, median_error, target: float):
    """Smallest level (training size) whose median error is at most ``target``; None if none reaches it."""
    for lev, e in zip(levels, median_error):
        if np.isfinite(e) and e <= target:
            return lev
    return None


def verdict_text(r2_values, paper_r2: float, best: str, best_fl: float, lm_fl: float) -> str:
    """The chapter's one-line verdict: in how many replicates the paper's network with the paper's training
    (``lm-mlp``) reaches the paper's R² (``r2_values``, its replicates' paper-R²), and which regressor ranks
    first by the fluctuation R²."""
    v = np.asarray(r2_values, dtype=float)
    k, n = int(np.sum(v >= paper_r2)), v.size
    how = "in every one" if k == n else ("in none" if k == 0 else f"in {k} of them")
    lead = ("the paper's training ranks first" if best == "lm-mlp"
            else f"{best} ranks first ({best_fl:.4f}) ahead of the paper's training")
    return (f"over {n} replicates the paper's network trained as the paper does (lm-mlp) reaches "
            f"R² ≥ {paper_r2:g} {how} (median fluctuation R² {lm_fl:.4f}); by the fluctuation R², {lead}")
