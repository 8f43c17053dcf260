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

Processes: with ``ComparisonSetup(jobs=n)`` the replicates of :func:`replicate_study`, :func:`learning_curves`
and :func:`design_comparison` run in ``n`` worker processes (``"spawn"`` context; each replicate seeded as
above, so the records are the same as with ``jobs=1``, in the same order; ``progress`` is then called per
finished replicate).

Reuse: :func:`learning_curves` with ``skip=reusable_sizes(sizes, rep)`` does not fit the sizes at which the
records ``rep`` of :func:`replicate_study` were trained, and :func:`with_reused` puts those records themselves
in their place, so that one training size has one number in both studies.
"""

from __future__ import annotations

import dataclasses
import functools
import multiprocessing
import time
import warnings
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass

import numpy as np

from ...inputs import InputDistribution, as_input_distribution
from ...kl import metrics
from ..._common.validation import as_positive_int
from ...physics.params import INPUT_NAMES
from ...physics.simulate import simulate_batch
from ...kl.expansion import KLExpansion
from ..reproduce import check_heldout
from ...inputs.designs import DESIGNS

__all__ = ["REGRESSOR_IDS", "ComparisonSetup", "regressor_options", "score", "replicate_study", "velocity_study",
           "learning_curves",
           "reusable_sizes", "with_reused", "design_comparison", "summarize", "failing_configurations", "percentile_of"]

#: The regressors compared, in the order of the tables.
REGRESSOR_IDS = ("lm-mlp-fast", "lm-mlp", "mlp-lbfgs", "gp", "pce", "rbf")
#: Held-out inputs at least this Mahalanobis distance from the mean are "far-tail" (the 90 % quantile of
#: the distance for 5 independent standard normals, sqrt of the chi²(5) 0.9 quantile): ``tail_max_error``.
TAIL_DISTANCE = 3.0391


@dataclass(frozen=True)
class ComparisonSetup:
    """How every study of this module fits and scores the surrogates (the input distribution aside).

    Parameters
    ----------
    regressors : tuple of str
        Regressor ids, in the order of the records (default :data:`REGRESSOR_IDS`).
    p : int
        KL truncation order of every surrogate (>= 1; paper: 10). :func:`velocity_study` chooses its own.
    profile : {"paper", "quick"}
        Regressor settings of :func:`regressor_options`.
    scheme : str
        Time integration scheme of the simulations (:func:`cranelib.simulate_batch`).
    overrides : dict, optional
        ``{regressor id: Surrogate.fit keyword arguments}`` replacing those of :func:`regressor_options`.
    jobs : int or "auto"
        Worker processes running the replicates side by side (>= 1; ``"auto"``: the usable cores). The
        records do not depend on it (see the module docstring).
    """

    regressors: tuple = REGRESSOR_IDS
    p: int = 10
    profile: str = "paper"
    scheme: str = "implicit"
    overrides: dict | None = None
    jobs: int | str = 1

    def __post_init__(self):
        if isinstance(self.regressors, str) or not len(self.regressors):
            raise ValueError(f"regressors = {self.regressors!r} is invalid; allowed: a non-empty sequence of "
                             f"{', '.join(map(repr, REGRESSOR_IDS))}")
        object.__setattr__(self, "regressors", tuple(self.regressors))
        object.__setattr__(self, "p", as_positive_int("p", self.p))
        if self.profile not in ("paper", "quick"):
            raise ValueError(f"profile = {self.profile!r} is invalid; allowed: 'paper', 'quick'")
        if self.jobs != "auto":
            object.__setattr__(self, "jobs", as_positive_int("jobs", self.jobs))

    def n_jobs(self, n_tasks: int) -> int:
        """Worker processes for ``n_tasks`` replicates: ``jobs`` (``"auto"``: the usable cores), at most ``n_tasks``."""
        if self.jobs == "auto":
            from ...nn.training.threads import usable_cores

            return max(1, min(usable_cores(), n_tasks))
        return max(1, min(self.jobs, n_tasks))


def _setup(setup) -> ComparisonSetup:
    if setup is None:
        return ComparisonSetup()
    if not isinstance(setup, ComparisonSetup):
        raise ValueError(f"setup = {setup!r} is invalid; allowed: a ComparisonSetup or None")
    return setup


def regressor_options(name: str, profile: str = "paper", inputs: InputDistribution | None = None) -> dict:
    """``Surrogate.fit`` keyword arguments for regressor ``name`` in a ``profile`` (``"paper"`` or ``"quick"``).

    ``lm-mlp-fast``: the defaults (1 run, at most 80 epochs; quick: 40 epochs); ``lm-mlp``: the paper's
    network and training, 3 restarts (in threads on the usable cores), 1000 epochs (quick: 1 restart,
    100 epochs); ``pce``: on
    the true input distribution (``inputs``, default the paper's ``N(mean_i, (0.1 mean_i)²)``); ``gp``: its default shared start (one kernel for
    all coordinates from 2 optimizer starts, then each coordinate's own from it), 200 iterations,
    hyper-parameters on 300 rows (quick: 1 start, 40); ``mlp-lbfgs``: 2000 iterations (quick: 300); ``rbf``: defaults.
    """
    if profile not in ("paper", "quick"):
        raise ValueError(f"profile = {profile!r} is invalid; allowed: 'paper', 'quick'")
    quick = profile == "quick"
    inputs = as_input_distribution(inputs)
    table = {
        "lm-mlp-fast": dict(regressor_options=dict(epochs=40) if quick else {}),
        "lm-mlp": dict(regressor_options=dict(restarts=1 if quick else 3, epochs=100 if quick else 1000)),
        "mlp-lbfgs": dict(regressor_options=dict(max_iter=300 if quick else 2000)),
        "gp": dict(regressor_options=dict(n_restarts_optimizer=0 if quick else 1, max_iter=40 if quick else 200,
                                          hyper_rows=None if quick else 300)),
        "pce": dict(regressor_options=dict(dist_mean=inputs.mean, dist_std=inputs.std)),
        "rbf": dict(regressor_options={}),
    }
    if name not in table:
        raise ValueError(f"regressor = {name!r} is invalid; allowed: {', '.join(map(repr, table))}")
    return {"regressor": name, **table[name]}


def _simulate(X, base, scheme, output="displacement"):
    R = simulate_batch(X, base=base, scheme=scheme)
    return getattr(R, output), R.t


def score(sur, X, curves) -> dict:
    """``r2``, ``r2_fluctuation``, ``max_error`` (m) and ``curve_max_error`` (m, one per curve) of ``sur`` on ``(X, curves)``."""
    pred = sur.predict(X, warn=False)
    return {"r2": metrics.r2_score(curves, pred), "r2_fluctuation": metrics.r2_fluctuation(curves, pred),
            "max_error": metrics.max_abs_error(curves, pred),
            "curve_max_error": np.max(np.abs(curves - pred), axis=1)}


def _fit_and_score(name, train, t, held, seed, inputs, setup, kl=None):
    from ...surrogate.regressors.base import one_blas_thread
    from ...surrogate.surrogate import Surrogate

    (X, C), (Xh, Ch) = train, held
    kw = regressor_options(name, setup.profile, inputs)
    kw["kl"] = kl
    kw.update((setup.overrides or {}).get(name, {}))
    t0 = time.perf_counter()
    with warnings.catch_warnings(), one_blas_thread():
        warnings.simplefilter("ignore", UserWarning)  # e.g. torch/scipy notes; scores say how well it did
        sur = Surrogate.fit(X, C, t, p=setup.p, seed=seed, input_names=INPUT_NAMES, **kw)
    fit_s = time.perf_counter() - t0
    out = score(sur, Xh, Ch)
    out["mode_error_share"] = sur.evaluate(Xh, Ch)["mode_error_share"]
    d = inputs.distance(Xh)
    far = d >= TAIL_DISTANCE
    out.update(regressor=name, fit_s=fit_s, distance=d, surrogate=sur, heldout_X=np.asarray(Xh),
               tail_max_error=float(out["curve_max_error"][far].max()) if far.any() else float("nan"))
    return out


def _fit_all(train, t, held, seed, inputs, setup, extra, records, progress):
    """Every regressor of ``setup`` on one training set ``(X, curves)`` (one KL fit shared), scored on the
    held-out ``(X, curves)``; records appended."""
    from ...surrogate.regressors.base import one_blas_thread

    with one_blas_thread():  # small dense problems: one BLAS thread is faster on a shared machine
        kl = KLExpansion.fit(train[1], t)
    for name in setup.regressors:
        rec = _fit_and_score(name, train, t, held, seed, inputs, setup, kl)
        rec.update(extra)
        records.append(rec)
        if progress:
            progress(rec)


def _check_sizes(n_samples, n_heldout, p):
    check_heldout(as_positive_int("n_samples", n_samples), as_positive_int("n_heldout", n_heldout))
    if n_samples - n_heldout <= p:
        raise ValueError(f"p = {p} is invalid; allowed range: p < n_samples - n_heldout = {n_samples - n_heldout}")


def _check_names(regressors, profile, inputs, designs=()):
    """Every regressor id, the profile and every design name, checked before anything is simulated."""
    if isinstance(regressors, str) or not len(regressors):
        raise ValueError(f"regressors = {regressors!r} is invalid; allowed: a non-empty sequence of "
                         f"{', '.join(map(repr, REGRESSOR_IDS))}")
    for name in regressors:
        regressor_options(name, profile, inputs)
    for d in designs:
        if d not in DESIGNS:
            raise ValueError(f"design = {d!r} is invalid; allowed: {', '.join(map(repr, DESIGNS))}")


def _streams(seed, r):
    """Three integer seeds (sample, hold-out, fit) of replicate ``r``."""
    return [int(s) for s in np.random.SeedSequence([int(seed), int(r)]).generate_state(3)]


def _worker_start(torch_threads: int):
    """In a worker process: one numba thread for the simulations (the processes share the cores; a
    configuration's response does not depend on the thread count) and the parent's torch thread count."""
    import numba
    import torch

    numba.set_num_threads(1)
    torch.set_num_threads(torch_threads)


def _same_torch_state():
    """Set torch's intra-op thread count to its current value at the start of every replicate. A process that
    has never set it computes some kernels with other rounding (about 1e-13 relative) than one that has
    (e.g. after a restart run on one thread): this makes a replicate's numbers independent of what ran
    before it in the process, so that worker processes and the sequential run agree bit for bit."""
    import torch

    torch.set_num_threads(torch.get_num_threads())


def _run_replicates(task, n_replicates, setup, progress) -> list:
    """``task(r, progress)`` (a picklable callable returning replicate ``r``'s records) for every replicate, in
    ``setup.n_jobs`` worker processes or, with one, in order here; records in replicate order."""
    jobs = setup.n_jobs(n_replicates)
    if jobs == 1:
        return [rec for r in range(n_replicates) for rec in task(r, progress)]
    done = {}
    try:
        import torch

        with ProcessPoolExecutor(jobs, mp_context=multiprocessing.get_context("spawn"), initializer=_worker_start,
                                 initargs=(torch.get_num_threads(),)) as pool:
            futures = {pool.submit(task, r, None): r for r in range(n_replicates)}
            for fut in as_completed(futures):
                done[futures[fut]] = fut.result()
                for rec in done[futures[fut]] if progress else ():
                    progress(rec)
    except BrokenProcessPool as exc:
        raise RuntimeError(f"jobs = {setup.jobs!r}: a worker process died or could not start ({exc}). Spawned "
                           "workers import the main script: guard its code with `if __name__ == \"__main__\":`, "
                           "or use jobs=1") from None
    return [rec for r in range(n_replicates) for rec in done[r]]


def _replicate(r, progress, *, inputs, setup, n_samples, n_heldout, seed):
    """Replicate ``r`` of :func:`replicate_study`."""
    _same_torch_state()
    s_sample, s_hold, s_fit = _streams(seed, r)
    X = inputs.sample(n_samples, s_sample)
    C, t = _simulate(X, inputs.base, setup.scheme)
    held = np.random.default_rng(s_hold).permutation(n_samples)[:n_heldout]
    train = np.setdiff1d(np.arange(n_samples), held)
    records = []
    _fit_all((X[train], C[train]), t, (X[held], C[held]), s_fit, inputs, setup,
             dict(replicate=r, n_train=len(train), design="random"), records, progress)
    return records


def replicate_study(*, inputs: InputDistribution | None = None, setup: ComparisonSetup | None = None,
                    n_replicates=20, n_samples=1000, n_heldout=50, seed=2023, progress=None) -> list:
    """The paper's pipeline repeated: per replicate a new Monte Carlo sample of ``n_samples`` from ``inputs``
    (default the paper's distribution; its ``base`` is also the simulated configuration), a new hold-out of
    ``n_heldout``, new divisions and initial weights; every regressor of ``setup`` on the same data of a
    replicate. ``progress(record)`` is called after each fit.

    Returns a list of records (see the module docstring), one per regressor and replicate.
    """
    inputs, setup = as_input_distribution(inputs), _setup(setup)
    n_replicates = as_positive_int("n_replicates", n_replicates)
    _check_names(setup.regressors, setup.profile, inputs)
    _check_sizes(n_samples, n_heldout, setup.p)
    task = functools.partial(_replicate, inputs=inputs, setup=setup, n_samples=n_samples, n_heldout=n_heldout,
                             seed=seed)
    return _run_replicates(task, n_replicates, setup, progress)


def velocity_study(*, inputs: InputDistribution | None = None, setup: ComparisonSetup | None = None,
                   n_samples=1000, n_heldout=50, seed=2023, tol=1e-3, progress=None):
    """The same pipeline for the midspan velocity (m/s), with ``p`` (instead of ``setup.p``) the smallest
    order with ``Err(p) < tol`` of the training curves' KL expansion. Uses the Monte Carlo sample and
    hold-out of replicate 0 of :func:`replicate_study` with the same ``inputs`` and ``seed``. Returns
    ``(records, p)``; errors in m/s."""
    inputs, setup = as_input_distribution(inputs), _setup(setup)
    _check_names(setup.regressors, setup.profile, inputs)
    _check_sizes(n_samples, n_heldout, 1)
    s_sample, s_hold, s_fit = _streams(seed, 0)
    X = inputs.sample(n_samples, s_sample)
    V, t = _simulate(X, inputs.base, setup.scheme, "velocity")
    held = np.random.default_rng(s_hold).permutation(n_samples)[:n_heldout]
    train = np.setdiff1d(np.arange(n_samples), held)
    p = KLExpansion.fit(V[train], t).truncation_order(tol)
    records = []
    _fit_all((X[train], V[train]), t, (X[held], V[held]), s_fit, inputs, dataclasses.replace(setup, p=p),
             dict(replicate=0, n_train=len(train), design="random", output="velocity", p=p), records, progress)
    return records, p


def learning_curves(*, inputs: InputDistribution | None = None, setup: ComparisonSetup | None = None,
                    sizes=(50, 100, 200, 400, 950), n_replicates=5, n_heldout=50, seed=2023, skip=(),
                    progress=None) -> list:
    """Held-out scores against the number of training simulations: per replicate one random pool of
    ``max(sizes)`` training and ``n_heldout`` held-out configurations; the training sets are nested
    (the first ``n`` rows of the pool); sizes not above ``setup.p`` are skipped. Returns records with
    ``n_train``.

    ``skip``: sizes of ``sizes`` not fitted here, because another study's records stand for them (the
    replicate study's at its training size, :func:`with_reused`). The pool, the hold-out and the seeds stay
    those of all ``sizes``, so the records of the other sizes are the same with or without ``skip``.
    """
    inputs, setup = as_input_distribution(inputs), _setup(setup)
    _check_names(setup.regressors, setup.profile, inputs)
    sizes = sorted(as_positive_int("sizes", s, minimum=2) for s in sizes)
    skip = sorted({as_positive_int("skip", s, minimum=2) for s in skip})
    if not set(skip) <= set(sizes):
        raise ValueError(f"skip = {skip!r} is invalid; allowed: sizes among sizes = {sizes!r}")
    as_positive_int("n_heldout", n_heldout, minimum=2)
    task = functools.partial(_learning_replicate, inputs=inputs, setup=setup, sizes=sizes, n_heldout=n_heldout,
                             seed=seed, skip=tuple(skip))
    return _run_replicates(task, as_positive_int("n_replicates", n_replicates), setup, progress)


def _learning_replicate(r, progress, *, inputs, setup, sizes, n_heldout, seed, skip=()):
    """Replicate ``r`` of :func:`learning_curves` (the sizes in ``skip`` not fitted)."""
    _same_torch_state()
    s_sample, _, s_fit = _streams(seed, r)
    X = inputs.sample(sizes[-1] + n_heldout, s_sample)
    C, t = _simulate(X, inputs.base, setup.scheme)
    held = X[sizes[-1]:], C[sizes[-1]:]
    records = []
    for n in sizes:
        if setup.p < n and n not in skip:
            _fit_all((X[:n], C[:n]), t, held, s_fit, inputs, setup,
                     dict(replicate=r, n_train=n, design="random"), records, progress)
    return records


def reusable_sizes(sizes, reused) -> list:
    """The sizes of ``sizes`` at which the records ``reused`` (e.g. :func:`replicate_study`'s) were trained:
    the ``skip`` of :func:`learning_curves` for :func:`with_reused`."""
    trained = {int(r["n_train"]) for r in reused if r.get("design", "random") == "random"}
    return sorted({int(n) for n in sizes} & trained)


def with_reused(records, reused, sizes) -> list:
    """A learning curve whose points at :func:`reusable_sizes` are the records ``reused`` themselves.

    ``records`` are those of :func:`learning_curves` run with ``skip=reusable_sizes(sizes, reused)``;
    ``reused`` another study's records of the same inputs and setup (the replicate study's, whose training
    size is one of ``sizes``). Returns ``records`` followed by the records of ``reused`` at those sizes (the
    same dict objects, in their order; with ``records`` not empty, only those of its regressors): at such a size the learning curve's number and the other study's
    are one number. Raises ``ValueError`` when ``records`` already hold such a size, or when the reused
    records at a size miss one of the regressors of ``records`` or hold out another number of configurations.
    """
    at = reusable_sizes(sizes, reused)
    fitted = {int(r["n_train"]) for r in records}
    if fitted & set(at):
        raise ValueError(f"records hold n_train = {sorted(fitted & set(at))!r}, which reused also holds; allowed: "
                         "run learning_curves with skip=reusable_sizes(sizes, reused)")
    names = {r["regressor"] for r in records}
    extra = [r for r in reused if int(r["n_train"]) in at and r.get("design", "random") == "random"
             and (not names or r["regressor"] in names)]
    held = {len(r["heldout_X"]) for r in records}
    for n in at:
        here = [r for r in extra if int(r["n_train"]) == n]
        missing = names - {r["regressor"] for r in here}
        if missing:
            raise ValueError(f"reused records at n_train = {n} lack regressor(s) {sorted(missing)!r}; allowed: "
                             "records of every regressor of the learning curve")
        other = {len(r["heldout_X"]) for r in here} - held if held else set()
        if other:
            raise ValueError(f"reused records at n_train = {n} hold out {sorted(other)!r} configurations; allowed: "
                             f"the learning curve's {sorted(held)!r}")
    return list(records) + extra


def design_comparison(*, inputs: InputDistribution | None = None, setup: ComparisonSetup | None = None,
                      designs=("random", "lhs", "sobol", "wide"), n_train=200, n_heldout=200, n_replicates=5,
                      seed=2023, width=4.0, progress=None) -> list:
    """Training designs at equal simulation count, scored on one random held-out set (drawn once from
    ``inputs`` with ``seed``). Per replicate each design draws its own ``n_train`` points
    (:meth:`cranelib.inputs.InputDistribution.sample`, ``width`` of the ``"wide"`` box in standard
    deviations). Returns records with ``design``."""
    inputs, setup = as_input_distribution(inputs), _setup(setup)
    _check_names(setup.regressors, setup.profile, inputs, designs)
    as_positive_int("n_heldout", n_heldout, minimum=2)
    if as_positive_int("n_train", n_train) <= setup.p:
        raise ValueError(f"n_train = {n_train} is invalid; allowed range: n_train > p = {setup.p}")
    s_held = int(np.random.SeedSequence([int(seed), 10 ** 6]).generate_state(1)[0])
    Xh = inputs.sample(n_heldout, s_held)
    Ch, t = _simulate(Xh, inputs.base, setup.scheme)
    task = functools.partial(_design_replicate, inputs=inputs, setup=setup, designs=tuple(designs), n_train=n_train,
                             held=(Xh, Ch), t=t, seed=seed, width=width)
    return _run_replicates(task, as_positive_int("n_replicates", n_replicates), setup, progress)


def _design_replicate(r, progress, *, inputs, setup, designs, n_train, held, t, seed, width):
    """Replicate ``r`` of :func:`design_comparison` (every design)."""
    _same_torch_state()
    s_sample, _, s_fit = _streams(seed, r)
    records = []
    for design in designs:
        X = inputs.sample(n_train, s_sample, design, width=width)
        C, _ = _simulate(X, inputs.base, setup.scheme)
        _fit_all((X, C), t, held, s_fit, inputs, setup,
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


def failing_configurations(X, curve_max_error, factor: float = 5.0, inputs: InputDistribution | None = None,
                           domain=None) -> list:
    """Held-out configurations whose largest pointwise error exceeds ``factor`` times the median one.

    Returns a list (worst first) of ``{"row", "max_error" (m), "distance", "z" (dict of the relative
    deviations in standard deviations per input, :meth:`~cranelib.inputs.InputDistribution.z`), "extreme_input" (the input furthest from its mean),
    "outside" (the inputs outside ``domain = (min, max)``, the surrogate's training domain, if given)}``.
    """
    inputs = as_input_distribution(inputs)
    X = np.asarray(X, dtype=np.float64)
    e = np.asarray(curve_max_error, dtype=np.float64)
    z, d = inputs.z(X), inputs.distance(X)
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


def size_to_reach(levels, median_error, target: float):
    """Smallest level (training size) whose median error is at most ``target``; None if none reaches it."""
    for lev, e in zip(levels, median_error):
        if np.isfinite(e) and e <= target:
            return lev
    return None


