"""Reliability: the probability that the peak midspan deflection exceeds a limit, ``P(u_max > u_lim)``.

Three methods, one result record (:class:`ReliabilityEstimate`: probability, interval, direct runs, time):

``"direct"``
    Crude Monte Carlo with the solver, in blocks until the Clopper–Pearson interval is as narrow as asked
    (or the budget is spent).
``"is"``
    FORM on the solver (OpenTURNS, Abdo–Rackwitz, finite differences) for the design point, then importance
    sampling from ``Normal(u*, I)`` in the standard normal space (:mod:`cranelib.studies.uq.rare`).
``"active"``
    Active learning of the limit state (AK-IS: Echard, Gayton & Lemaire 2011; Echard et al. 2013). A Gaussian
    process (scikit-learn) learns ``log u_max`` over the standard normal space, on top of a least-squares
    linear trend (the log deflection is nearly linear in the inputs: ``u_static ∝ (m_c + m_p) / EI``). Its
    design point (FORM on the GP mean, scipy SLSQP) centres an importance-sampling population; the solver
    is run where the GP is least sure on which side of the limit a population point falls (the U learning
    function, ``U = |mean - log u_lim| / std``), a few points at a time, until the expected share of
    misclassified population weight is below a quarter of the asked relative half-width (and the population's
    sampling error below another quarter; the population grows, at the cost of GP predictions only). The last step checks the
    classification with the solver on fresh population points (counted in the direct runs).

Every estimate states its direct simulations (all of them: training, FORM, checks) and the crude Monte Carlo
runs that the same interval would need. Everything random is seeded.
"""

from __future__ import annotations

import math
import re
import sys
import time
import warnings
from dataclasses import asdict, dataclass, field

import numpy as np
from scipy import optimize
from scipy.stats import norm, qmc

from ..._validation import as_positive_int, as_real, as_seed, require
from ...physics.checks import MAX_DEFLECTION_PER_SPAN
from ...physics.params import INPUT_NAMES, CraneParams
from ...physics.simulate import simulate_batch
from ...inputs import InputDistribution, as_input_distribution
from ..uq.distribution import clopper_pearson
from ..uq.models import UQSetup
from ..uq.rare import design_point, importance_sampling

__all__ = ["METHODS", "ReliabilityEstimate", "reliability", "compare_methods", "u_max_model"]

METHODS = ("direct", "is", "active")
#: the smallest probability a request may resolve: beyond a reliability index of 8 the normal inputs leave the
#: model's physical range (10 sigma makes a stiffness zero) long before any sampling could see an exceedance
MIN_PROBABILITY = float(norm.sf(8.0))


@dataclass(frozen=True)
class ReliabilityEstimate:
    """``P(u_max > limit)`` with its ``conf`` interval ``[lo, hi]``.

    Attributes
    ----------
    limit : float
        The deflection limit, m.
    method : str
        ``"direct"``, ``"is"`` or ``"active"``.
    prob, lo, hi, conf : float
        The estimate and its two-sided interval at confidence ``conf``.
    n_direct : int
        Direct simulations used, all included (training, FORM, checks).
    seconds : float
        Wall time of the estimate, s.
    cov : float
        Coefficient of variation of the sampling part of the estimate.
    beta : float or None
        Reliability index of the design point (``"is"``, ``"active"``).
    design_u : tuple or None
        Design point in the standard normal space.
    misclassified : float or None
        ``"active"``: the expected misclassified population weight relative to ``prob``.
    check_agreement : float or None
        ``"active"``: share of the solver's check points on the side of the limit the GP predicted.
    n_check : int
        ``"active"``: solver check points.
    n_beyond_validity : int
        Direct runs whose peak deflection exceeded the model's small-deflection bound ``L/10`` (they count as
        exceedances of any smaller limit; the Euler–Bernoulli girder is not derived for them).
    history : tuple
        ``"active"``: ``(n_direct, prob, misclassified)`` after each refit.
    """

    limit: float
    method: str
    prob: float
    lo: float
    hi: float
    conf: float
    n_direct: int
    seconds: float
    cov: float
    beta: float | None = None
    design_u: tuple | None = None
    misclassified: float | None = None
    check_agreement: float | None = None
    n_check: int = 0
    n_beyond_validity: int = 0
    history: tuple = field(default=())

    @property
    def crude_runs_for_same_interval(self) -> int:
        """Crude Monte Carlo runs whose normal interval would be as narrow: ``z² (1 - p) / (p h²)`` with ``h`` the
        relative half-width ``(hi - lo) / (2 p)``."""
        if self.prob <= 0 or self.hi <= self.lo:
            return 0
        z = norm.ppf(0.5 + self.conf / 2)
        h = (self.hi - self.lo) / (2 * self.prob)
        return int(math.ceil(z * z * (1 - self.prob) / (self.prob * h * h)))

    def to_dict(self) -> dict:
        d = asdict(self)
        d["crude_runs_for_same_interval"] = self.crude_runs_for_same_interval
        d["design_u"] = None if self.design_u is None else list(self.design_u)
        d["history"] = [list(h) for h in self.history]
        return d


class _Progress:
    """What an estimate shows while it runs: with ``on``, a bar of the direct runs against the budget ``total``
    (tqdm, the ``[progress]`` extra; each step's state beside it), or plain lines on stderr where tqdm is
    missing; nothing without ``on``."""

    def __init__(self, on: bool, total: int, desc: str):
        self.on, self.bar = bool(on), None
        if self.on:
            try:
                from tqdm.auto import tqdm
            except ImportError:  # the [progress] extra is not installed: plain lines
                tqdm = None
            if tqdm is not None:
                self.bar = tqdm(total=total, desc=desc, unit="run", dynamic_ncols=True)  # on stderr

    def runs(self, n: int) -> None:
        if self.bar is not None:
            if self.bar.n + n > self.bar.total:  # the last checks may pass the budget
                self.bar.total = self.bar.n + n
            self.bar.update(n)

    def say(self, text: str) -> None:
        if self.bar is not None:
            self.bar.set_postfix_str(text)
        elif self.on:
            print(text, file=sys.stderr, flush=True)

    def close(self, interrupted: bool = False) -> None:
        if self.bar is not None:
            if interrupted:  # leave no half-drawn bar above the caller's one line
                self.bar.leave = False
            else:  # done within the budget: the bar ends full, at the runs used
                self.bar.total = self.bar.n
            self.bar.close()


class _Counter:
    """A model ``X -> u_max`` that counts its runs and those beyond the small-deflection bound ``L/10``."""

    def __init__(self, fn, bound, progress: _Progress | None = None):
        self.fn, self.n, self.beyond, self.bound, self.progress = fn, 0, 0, bound, progress

    def __call__(self, X):
        X = np.atleast_2d(np.asarray(X, dtype=float))
        u = np.asarray(self.fn(X), dtype=float).reshape(-1)
        if u.shape != (X.shape[0],) or not np.all(np.isfinite(u)):
            bad = "shape " + str(u.shape) if u.shape != (X.shape[0],) else f"a non-finite value at row {int(np.flatnonzero(~np.isfinite(u))[0])}"
            raise ValueError(f"model returned {bad} for {X.shape[0]} inputs; expected {X.shape[0]} finite peak deflections (m)")
        self.n += X.shape[0]
        self.beyond += int(np.count_nonzero(u > self.bound))
        if self.progress is not None:
            self.progress.runs(X.shape[0])
        return u


def u_max_model(base: CraneParams | None = None, scheme: str = "implicit"):
    """The solver as a limit-state model: ``X (n, 5) -> u_max (n,)``, peak midspan deflection in m."""
    p = CraneParams() if base is None else base

    def run(X):  # the peak alone (no curve is kept); the runs beyond L/10 are counted by the caller, not warned of
        return simulate_batch(X, base=p, scheme=scheme, validity="ignore", outputs="peak").u_max

    return run


def _to_physical(U, mu, sigma):
    return mu * (1.0 + sigma * np.asarray(U, dtype=float))


def _valid(U, sigma):
    """Rows whose inputs are all positive (``u_i > -1/sigma``): the model is defined there."""
    return np.all(np.asarray(U) > -1.0 / sigma, axis=1)


def reliability(limit: float, *, method: str = "active", inputs: InputDistribution | None = None, seed=0,
                conf: float = 0.95, rel_halfwidth: float = 0.1, max_direct: int = 1000, model=None,
                progress: bool = False) -> ReliabilityEstimate:
    """``P(u_max > limit)`` for random inputs distributed as ``inputs``.

    Parameters
    ----------
    limit : float
        Deflection limit, m (> 0).
    method : {"active", "is", "direct"}
        See the module docstring.
    inputs : InputDistribution, optional
        The random inputs around their base configuration (any trolley speed, girder or time step, any
        scatter); default the paper's.
    seed : int
        Seeds every random draw.
    conf : float
        Confidence of the interval.
    rel_halfwidth : float
        Target relative half-width of the interval (``"direct"``, ``"is"``) or of the sampling part plus the
        expected misclassification (``"active"``).
    max_direct : int
        Budget of direct simulations (besides the one at the mean inputs); ``"direct"`` and ``"is"`` stop there
        (``"is"`` refuses a budget its FORM search leaves fewer than 100 runs of), ``"active"`` stops learning there.
    model : callable, optional
        ``X (n, 5) -> u_max (n,)`` in m instead of the solver (tests use closed forms).
    progress : bool
        Show a progress bar of the direct runs against ``max_direct`` on stderr, each step's state beside it
        (tqdm, the ``[progress]`` extra; without it a plain line per step). Ctrl-C stops the estimate
        (a ``KeyboardInterrupt``, within the solver's chunk of about a quarter second) and takes the bar away.

    Returns
    -------
    ReliabilityEstimate
    """
    limit = as_real("limit", limit, 0.0, None, lo_open=True, unit="m")
    if method not in METHODS:
        raise ValueError(f"method = {method!r} is invalid; allowed: {', '.join(map(repr, METHODS))}")
    inputs = as_input_distribution(inputs)
    base, sigma = inputs.base, inputs.sigma
    seed = as_seed("seed", seed)
    conf = as_real("conf", conf, 0.0, 1.0, lo_open=True, hi_open=True)
    rel_halfwidth = as_real("rel_halfwidth", rel_halfwidth, 0.0, 1.0, lo_open=True)
    max_direct = as_positive_int("max_direct", max_direct, 10)
    bar = _Progress(progress, max_direct, f"P(u_max > {limit:.4g} m), {method}")
    try:
        f = _Counter(u_max_model(base) if model is None else model, MAX_DEFLECTION_PER_SPAN * base.L, bar)
        mu = base.inputs()
        u0 = float(f(mu[None])[0])
        if not np.isfinite(u0) or u0 <= 0:
            raise ValueError(f"the model's u_max at the mean inputs is {u0!r}; a peak deflection > 0 is needed")
        if method != "direct" and limit <= u0:  # the design point's methods are for rare exceedances
            raise ValueError(f"limit = {limit!r} m is invalid for method = {method!r}; allowed range: limit > "
                             f"{u0:.6g} m, u_max at the mean inputs (at or below it the exceedance is not rare: "
                             "P(u_max > limit) is about 1/2 or more; method='direct' estimates it)")
        t0 = time.perf_counter()
        run = {"direct": _crude, "is": _direct_is, "active": _active}[method]
        est = run(f, limit, mu, sigma, seed, conf, rel_halfwidth, max_direct, inputs, bar)
    except BaseException:  # Ctrl-C or an error: the bar is taken away, the caller says what happened
        bar.close(interrupted=True)
        raise
    bar.close()
    return ReliabilityEstimate(**{**est, "limit": limit, "method": method, "conf": conf, "n_direct": f.n,
                                  "n_beyond_validity": f.beyond, "seconds": time.perf_counter() - t0})


def compare_methods(limits, *, inputs: InputDistribution | None = None, seed=0, rel_halfwidth: float = 0.1,
                    max_direct: int = 1000, methods=("is", "active")) -> list:
    """``[(limit, {method: ReliabilityEstimate})]``: each limit (m) estimated by each method with the same settings
    (direct importance sampling gets a budget of ``100 * max_direct`` runs: it is the reference here)."""
    out = []
    for lim in limits:
        est = {}
        for m in methods:
            budget = 100 * max_direct if m != "active" else max_direct
            est[m] = reliability(lim, method=m, inputs=inputs, seed=seed, rel_halfwidth=rel_halfwidth, max_direct=budget)
        out.append((float(lim), est))
    return out


def _say(progress: _Progress, text):
    progress.say(text)


# ------------------------------------------------------------------------------------------------ direct
def _crude(f, limit, mu, sigma, seed, conf, rel_halfwidth, max_direct, inputs, progress):
    """Crude Monte Carlo in blocks; the Clopper–Pearson interval."""
    rng = np.random.default_rng(seed)
    k = n = 0
    block = min(max_direct, 1000)
    while n < max_direct:
        m = min(block, max_direct - n)
        U = rng.standard_normal((m, len(INPUT_NAMES)))
        U = U[_valid(U, sigma)]
        k += int(np.count_nonzero(f(_to_physical(U, mu, sigma)) > limit))
        n += m
        lo, hi = clopper_pearson(k, n, conf)
        _say(progress, f"direct: {n} runs, {k} exceedances")
        if k and (hi - lo) / 2 <= rel_halfwidth * k / n:
            break
    p = k / n
    cov = math.sqrt((1 - p) / (n * p)) if k else math.inf
    return dict(prob=p, lo=lo, hi=hi, cov=cov)


# ------------------------------------------------------------------------------------------------ IS
def _direct_is(f, limit, mu, sigma, seed, conf, rel_halfwidth, max_direct, inputs, progress):
    """FORM on the solver, then importance sampling around the design point (OpenTURNS)."""
    t = np.array([0.0, 1.0])  # the model returns u_max directly: a two-point "curve" whose maximum is it

    def curves(X):
        u = f(X)
        return np.column_stack([np.zeros_like(u), u])

    try:
        dp = design_point(curves, t, limit, inputs=inputs)
    except RuntimeError as exc:  # OpenTURNS: a FORM step left the physical inputs (a non-positive stiffness...)
        m = re.search(r"(\w+) = (-?[0-9.eE+-]+) is invalid", str(exc))
        where = f"a step reached {m.group(1)} = {float(m.group(2)):.5g}" if m else "its steps failed"
        raise ValueError(f"limit = {limit!r} m: FORM found no design point after {f.n} direct runs ({where}): a "
                         "limit far in the tail sends its steps out of the physical inputs; allowed: a limit with "
                         f"a probability above {MIN_PROBABILITY:.1e} (method='active' says where that ends)") from None
    _say(progress, f"is: FORM design point beta = {dp.beta:.3f} after {f.n} runs")
    if max_direct - f.n < 100:
        raise ValueError(f"max_direct = {max_direct} is too small for method='is': FORM took {f.n} direct runs and "
                         f"the importance sampling needs at least 100 more (allowed here: max_direct >= {f.n + 100})")
    if dp.beta > 8.0:
        raise ValueError(f"limit = {limit!r} m is beyond what the model produces with a probability above "
                         f"{MIN_PROBABILITY:.1e} (FORM reliability index {dp.beta:.2f} > 8)")
    budget = max_direct - f.n
    z = norm.ppf(0.5 + conf / 2)
    r = importance_sampling(curves, t, dp, seed, inputs=inputs, n_max=budget, block=min(1000, budget),
                            setup=UQSetup(cov_target=rel_halfwidth / z, conf=conf))
    return dict(prob=r.pf, lo=r.lo, hi=r.hi, cov=r.cov, beta=dp.beta, design_u=tuple(map(float, dp.u)))


# ------------------------------------------------------------------------------------------------ active
class _LogGP:
    """A GP of ``log u_max`` over the standard normal space: linear trend (least squares) plus a Matérn GP."""

    def __init__(self, seed):
        self.seed = seed

    def fit(self, U, logu):
        sk = require("sklearn.gaussian_process", "surrogates", "method='active'")
        kernels = require("sklearn.gaussian_process.kernels", "surrogates", "method='active'")
        A = np.column_stack([np.ones(len(U)), U])
        self.coef = np.linalg.lstsq(A, logu, rcond=None)[0]
        kernel = (kernels.ConstantKernel(1.0, (1e-6, 1e4))
                  * kernels.Matern(np.full(U.shape[1], 3.0), (1e-1, 1e3), nu=2.5)
                  + kernels.WhiteKernel(1e-10, (1e-14, 1e-5)))
        self.gp = sk.GaussianProcessRegressor(kernel, normalize_y=True, n_restarts_optimizer=1,
                                              random_state=self.seed)
        with warnings.catch_warnings():  # a length scale at its bound means a nearly linear input: the trend has it
            warnings.simplefilter("ignore", category=require("sklearn.exceptions", "surrogates", "").ConvergenceWarning)
            self.gp.fit(U, logu - A @ self.coef)
        return self

    def predict(self, U, chunk=50_000):
        U = np.atleast_2d(U)
        m, s = np.empty(len(U)), np.empty(len(U))
        for a in range(0, len(U), chunk):
            mm, ss = self.gp.predict(U[a:a + chunk], return_std=True)
            m[a:a + chunk] = mm + self.coef[0] + U[a:a + chunk] @ self.coef[1:]
            s[a:a + chunk] = ss
        return m, np.maximum(s, 1e-12)

    def mean(self, u):
        return float(self.predict(u[None])[0][0])


def _gp_design_point(gp, log_lim, start):
    """FORM on the GP mean: the point of least norm with ``mean(u) = log u_lim`` (SLSQP), or None."""
    res = optimize.minimize(lambda u: 0.5 * u @ u, start, jac=lambda u: u, method="SLSQP",
                            constraints=[{"type": "eq", "fun": lambda u: gp.mean(u) - log_lim}],
                            options={"maxiter": 200, "ftol": 1e-10})
    if not res.success or abs(gp.mean(res.x) - log_lim) > 1e-4:
        return None
    return res.x


def _is_population(rng, center, n, sigma):
    """``n`` points of ``Normal(center, I)`` with their importance weights ``phi(u) / phi(u - center)``."""
    U = center + rng.standard_normal((n, center.size))
    logw = -U @ center + 0.5 * center @ center
    ok = _valid(U, sigma)
    return U, np.where(ok, np.exp(logw), 0.0)


def _estimate(w, fail):
    """IS estimate and the standard deviation of the estimator."""
    y = w * fail
    return y.mean(), y.std(ddof=1) / math.sqrt(y.size)


#: active learning: the Latin-hypercube start, the solver runs added per refit, the solver's check points
N_INIT, BATCH, N_CHECK = 24, 4, 40


def _active(f, limit, mu, sigma, seed, conf, rel_halfwidth, max_direct, inputs, progress):
    """AK-IS with a GP of ``log u_max`` (see the module docstring)."""
    d, n_init, batch, n_check = len(INPUT_NAMES), N_INIT, BATCH, N_CHECK
    rng = np.random.default_rng(seed)
    log_lim = math.log(limit)
    z = norm.ppf(0.5 + conf / 2)
    # 1. a space-filling start: a Latin hypercube mapped to the normal space out to radius ~4.5 in each input
    lhs = qmc.LatinHypercube(d, seed=rng).random(n_init)
    U = norm.ppf(0.5 + (lhs - 0.5) * (1 - 2 * norm.sf(4.5)))
    U = np.vstack([np.zeros(d), U])
    Y = np.log(f(_to_physical(U, mu, sigma)))
    gp = _LogGP(seed).fit(U, Y)
    # 2. the design point of the GP, refined along with the GP: a few solver runs at it anchor the tail
    start = gp.coef[1:] / max(np.linalg.norm(gp.coef[1:]), 1e-12) * max(1.0, (log_lim - gp.coef[0])
                                                                         / max(np.linalg.norm(gp.coef[1:]), 1e-12))
    for _ in range(4):
        u_star = _gp_design_point(gp, log_lim, start)
        if u_star is None:
            break
        if np.linalg.norm(u_star) > 8.0 or not _valid(u_star[None], sigma)[0]:
            raise ValueError(f"limit = {limit!r} m is beyond what the model produces with a probability above "
                             f"{MIN_PROBABILITY:.1e} (reliability index {np.linalg.norm(u_star):.2f} > 8)")
        U = np.vstack([U, u_star])
        Y = np.append(Y, math.log(f(_to_physical(u_star[None], mu, sigma))[0]))
        gp.fit(U, Y)
        if abs(Y[-1] - log_lim) < 1e-3:
            break
        start = u_star
    if u_star is None:
        raise ValueError(f"limit = {limit!r} m: no input in the standard normal space reaches it (the learned "
                         "u_max stays below it); allowed: a limit the model can produce")
    beta = float(np.linalg.norm(u_star))
    if beta > 8.0:
        raise ValueError(f"limit = {limit!r} m is beyond what the model produces with a probability above "
                         f"{MIN_PROBABILITY:.1e} (reliability index {beta:.2f} > 8)")
    _say(progress, f"active: design point beta = {beta:.3f} after {f.n} runs")
    # 3. the population, grown until its sampling error is small; learning where U is smallest
    P, w = _is_population(rng, u_star, 20_000, sigma)  # the learning population
    history = []
    stopped = False
    while True:
        m, s = gp.predict(P)
        p, _ = _estimate(w, m > log_lim)
        Uf = np.abs(m - log_lim) / s
        mis = float(np.sum(w * norm.sf(Uf)) / w.size / p) if p > 0 else math.inf
        history.append((f.n, float(p), mis))
        _say(progress, f"active: {f.n} runs, P = {p:.4g}, expected misclassified {mis:.3g}")
        if p > 0 and mis <= rel_halfwidth / 4 or stopped:
            break
        if f.n + batch + n_check > max_direct:
            stopped = True  # budget spent: this is the last estimate
            continue
        # the `batch` population points of smallest U (a little apart from each other)
        cand = np.argsort(np.where(w > 0, Uf, np.inf))[: 50 * batch]
        pick = []
        for i in cand:
            if all(np.linalg.norm(P[i] - P[j]) > 0.1 for j in pick):
                pick.append(i)
            if len(pick) == batch:
                break
        U = np.vstack([U, P[pick]])
        Y = np.append(Y, np.log(f(_to_physical(P[pick], mu, sigma))))
        gp.fit(U, Y)
    # the estimate: a fresh population, grown (GP predictions only) until its sampling error is small
    n_pop = 50_000
    while True:
        E, we = _is_population(rng, u_star, n_pop, sigma)
        me, se = gp.predict(E)
        p, sd = _estimate(we, me > log_lim)
        if p == 0 or z * sd / p <= rel_halfwidth / 4 or n_pop >= 2_000_000:
            break
        n_pop = min(2_000_000, int(n_pop * min(8.0, max(2.0, (4 * z * sd / p / rel_halfwidth) ** 2 * 1.2))))
    mis = float(np.sum(we * norm.sf(np.abs(me - log_lim) / se)) / we.size / p) if p > 0 else math.inf
    # 4. the solver's check: fresh population points, half among the predicted exceedances
    fresh, fw = _is_population(rng, u_star, 20 * n_check, sigma)
    fm, _ = gp.predict(fresh)
    pf = np.flatnonzero(fm > log_lim)
    ps = np.flatnonzero(fm <= log_lim)
    idx = np.concatenate([rng.choice(pf, min(len(pf), n_check // 2), replace=False),
                          rng.choice(ps, min(len(ps), n_check - min(len(pf), n_check // 2)), replace=False)])
    truth = np.log(f(_to_physical(fresh[idx], mu, sigma))) > log_lim
    agree = float(np.mean(truth == (fm[idx] > log_lim)))
    half = z * sd + mis * p
    return dict(prob=float(p), lo=max(0.0, float(p - half)), hi=float(p + half), cov=float(sd / p) if p else math.inf,
                beta=beta, design_u=tuple(map(float, u_star)), misclassified=mis, check_agreement=agree,
                n_check=int(idx.size), history=tuple(history))
