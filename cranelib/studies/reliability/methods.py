"""Reliability: the probability that the peak midspan deflection exceeds a limit, ``P(u_max > u_lim)``.

Three methods, one signature ``method(model, request, progress)`` (:mod:`.record`) and one result record
(:class:`~.record.ReliabilityEstimate`: probability, interval, direct runs, time):

``"direct"``
    Crude Monte Carlo with the solver, in blocks until the Clopper–Pearson interval is as narrow as asked
    (or the budget is spent).
``"is"``
    FORM on the solver (OpenTURNS, Abdo–Rackwitz, finite differences) for the design point, then importance
    sampling from ``Normal(u*, I)`` in the standard normal space (:mod:`cranelib.studies.uq.rare`).
``"active"``
    Active learning of the limit state on the engine of :mod:`.engine` (AK-IS). A Gaussian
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
import time

import numpy as np
from scipy.stats import norm, qmc

from ..._common.validation import as_positive_int, as_real, as_seed
from ...inputs import InputDistribution, as_input_distribution
from ...physics.checks import MAX_DEFLECTION_PER_SPAN
from ...physics.params import INPUT_NAMES, CraneParams
from ...physics.simulator import is_simulator, peak_model
from ..uq.distribution import clopper_pearson
from ..uq.models import UQSetup
from ..uq.rare import design_point as form_design_point
from ..uq.rare import importance_sampling
from . import engine
from .record import METHODS, MIN_PROBABILITY, Counted, Progress, ReliabilityEstimate, Request, u_max_model

__all__ = ["METHODS", "MIN_PROBABILITY", "ReliabilityEstimate", "reliability", "compare_methods", "u_max_model",
           "direct", "importance", "active", "N_INIT", "BATCH", "N_CHECK"]

#: active learning: the Latin-hypercube start, the solver runs added per refit, the solver's check points
N_INIT, BATCH, N_CHECK = 24, 4, 40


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
    model : Simulator or callable, optional
        Instead of the modal solver: a simulator (:mod:`cranelib.physics.simulator`, e.g.
        :class:`cranelib.fe.FESimulator` or a :class:`~cranelib.physics.CallableSimulator` of one's own model),
        whose ``u_max`` is the peak of its midspan curve and whose configuration is the inputs' base (``inputs``
        default ``InputDistribution(model.base)``; a different crane is refused), or a callable ``X (n, 5) ->
        u_max (n,)`` in m (tests use closed forms).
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
    inputs, model = _with_model(inputs, model)
    base = inputs.base
    req = Request(limit=limit, inputs=inputs, seed=as_seed("seed", seed),
                  conf=as_real("conf", conf, 0.0, 1.0, lo_open=True, hi_open=True),
                  rel_halfwidth=as_real("rel_halfwidth", rel_halfwidth, 0.0, 1.0, lo_open=True),
                  max_direct=as_positive_int("max_direct", max_direct, 10))
    bar = Progress(progress, req.max_direct, f"P(u_max > {limit:.4g} m), {method}")
    try:
        f = Counted(u_max_model(base) if model is None else model, MAX_DEFLECTION_PER_SPAN * base.L, bar)
        u0 = float(f(base.inputs()[None])[0])
        if not np.isfinite(u0) or u0 <= 0:
            raise ValueError(f"the model's u_max at the mean inputs is {u0!r}; a peak deflection > 0 is needed")
        if method != "direct" and limit <= u0:  # the design point's methods are for rare exceedances
            raise ValueError(f"limit = {limit!r} m is invalid for method = {method!r}; allowed range: limit > "
                             f"{u0:.6g} m, u_max at the mean inputs (at or below it the exceedance is not rare: "
                             "P(u_max > limit) is about 1/2 or more; method='direct' estimates it)")
        t0 = time.perf_counter()
        est = {"direct": direct, "is": importance, "active": active}[method](f, req, bar)
    except BaseException:  # Ctrl-C or an error: the bar is taken away, the caller says what happened
        bar.close(interrupted=True)
        raise
    bar.close()
    return ReliabilityEstimate(**{**est, "limit": limit, "method": method, "conf": req.conf, "n_direct": f.n,
                                  "n_beyond_validity": f.beyond, "seconds": time.perf_counter() - t0})


def _with_model(inputs, model):
    """The inputs and the ``X -> u_max`` model: a simulator's peaks on its own crane (see :func:`reliability`)."""
    if not is_simulator(model):
        return as_input_distribution(inputs), model
    sim_base = getattr(model, "base", None)
    if inputs is None and isinstance(sim_base, CraneParams):
        inputs = InputDistribution(sim_base)
    inputs = as_input_distribution(inputs)
    if isinstance(sim_base, CraneParams) and (inputs.base.with_inputs(sim_base.inputs())
                                              .replace(n_modes=sim_base.n_modes) != sim_base):
        raise ValueError("inputs: its base configuration differs from the simulator's (span, speed, time step, ...); "
                         "allowed: InputDistribution(model.base, sigma) or the same crane")
    return inputs, peak_model(model)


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


# ------------------------------------------------------------------------------------------------ direct
def direct(f: Counted, req: Request, progress: Progress) -> dict:
    """Crude Monte Carlo in blocks of 1000 until the Clopper–Pearson interval's half-width is at most
    ``rel_halfwidth`` times the estimate (or ``max_direct`` runs)."""
    inputs = req.inputs
    rng = np.random.default_rng(req.seed)
    k = n = 0
    block = min(req.max_direct, 1000)
    while n < req.max_direct:
        m = min(block, req.max_direct - n)
        U = rng.standard_normal((m, len(INPUT_NAMES)))
        U = U[inputs.valid(U)]
        k += int(np.count_nonzero(f(inputs.x(U)) > req.limit))
        n += m
        lo, hi = (float(np.ravel(b)[0]) for b in clopper_pearson(k, n, req.conf))  # plain floats: the JSON record
        progress.say(f"direct: {n} runs, {k} exceedances")
        if k and (hi - lo) / 2 <= req.rel_halfwidth * k / n:
            break
    p = k / n
    cov = math.sqrt((1 - p) / (n * p)) if k else math.inf
    return dict(prob=p, lo=lo, hi=hi, cov=cov)


# ------------------------------------------------------------------------------------------------ IS
def importance(f: Counted, req: Request, progress: Progress) -> dict:
    """FORM on the solver, then importance sampling around the design point (OpenTURNS)."""
    limit, max_direct = req.limit, req.max_direct
    t = np.array([0.0, 1.0])  # the model returns u_max directly: a two-point "curve" whose maximum is it

    def curves(X):
        u = f(X)
        return np.column_stack([np.zeros_like(u), u])

    try:
        dp = form_design_point(curves, t, limit, inputs=req.inputs)
    except RuntimeError as exc:  # OpenTURNS: a FORM step left the physical inputs (a non-positive stiffness...)
        m = re.search(r"(\w+) = (-?[0-9.eE+-]+) is invalid", str(exc))
        where = f"a step reached {m.group(1)} = {float(m.group(2)):.5g}" if m else "its steps failed"
        raise ValueError(f"limit = {limit!r} m: FORM found no design point after {f.n} direct runs ({where}): a "
                         "limit far in the tail sends its steps out of the physical inputs; allowed: a limit with "
                         f"a probability above {MIN_PROBABILITY:.1e} (method='active' says where that ends)") from None
    progress.say(f"is: FORM design point beta = {dp.beta:.3f} after {f.n} runs")
    if max_direct - f.n < 100:
        raise ValueError(f"max_direct = {max_direct} is too small for method='is': FORM took {f.n} direct runs and "
                         f"the importance sampling needs at least 100 more (allowed here: max_direct >= {f.n + 100})")
    if dp.beta > 8.0:
        raise ValueError(f"limit = {limit!r} m is beyond what the model produces with a probability above "
                         f"{MIN_PROBABILITY:.1e} (FORM reliability index {dp.beta:.2f} > 8)")
    budget = max_direct - f.n
    z = norm.ppf(0.5 + req.conf / 2)
    r = importance_sampling(curves, t, dp, req.seed, inputs=req.inputs, n_max=budget, block=min(1000, budget),
                            setup=UQSetup(cov_target=req.rel_halfwidth / z, conf=req.conf))
    return dict(prob=r.pf, lo=r.lo, hi=r.hi, cov=r.cov, beta=dp.beta, design_u=tuple(map(float, dp.u)))


# ------------------------------------------------------------------------------------------------ active
def _too_far(limit, beta) -> ValueError:
    return ValueError(f"limit = {limit!r} m is beyond what the model produces with a probability above "
                      f"{MIN_PROBABILITY:.1e} (reliability index {beta:.2f} > 8)")


def _design_point(f, gp, U, Y, req, log_lim):
    """The GP's design point, refined with the GP: up to 4 rounds of FORM on the GP mean and a solver run there
    (anchoring the tail), stopping once the solver's response there is within 1e-3 of ``log limit``. Returns the
    point and the training set grown by those runs."""
    inputs = req.inputs
    norm_c = max(np.linalg.norm(gp.coef[1:]), 1e-12)
    start = gp.coef[1:] / norm_c * max(1.0, (log_lim - gp.coef[0]) / norm_c)
    for _ in range(4):
        u_star = engine.design_point(lambda u: gp.mean(u) - log_lim, start)
        if u_star is None:
            break
        if np.linalg.norm(u_star) > 8.0 or not inputs.valid(u_star[None])[0]:
            raise _too_far(req.limit, np.linalg.norm(u_star))
        U = np.vstack([U, u_star])
        Y = np.append(Y, math.log(f(inputs.x(u_star[None]))[0]))
        gp.fit(U, Y)
        if abs(Y[-1] - log_lim) < 1e-3:
            break
        start = u_star
    if u_star is None:
        raise ValueError(f"limit = {req.limit!r} m: no input in the standard normal space reaches it (the learned "
                         "u_max stays below it); allowed: a limit the model can produce")
    return u_star, U, Y


def active(f: Counted, req: Request, progress: Progress) -> dict:
    """AK-IS with a GP of ``log u_max`` (see the module docstring)."""
    inputs, rel_halfwidth = req.inputs, req.rel_halfwidth
    d, n_init, batch, n_check = len(INPUT_NAMES), N_INIT, BATCH, N_CHECK
    rng = np.random.default_rng(req.seed)
    log_lim = math.log(req.limit)
    z = norm.ppf(0.5 + req.conf / 2)
    # 1. a space-filling start: a Latin hypercube mapped to the normal space out to radius ~4.5 in each input
    lhs = qmc.LatinHypercube(d, seed=rng).random(n_init)
    U = engine.start_points(lhs, 4.5)
    U = np.vstack([np.zeros(d), U])
    Y = np.log(f(inputs.x(U)))
    gp = engine.TrendGP(req.seed).fit(U, Y)
    # 2. the design point of the GP, refined along with the GP: a few solver runs at it anchor the tail
    u_star, U, Y = _design_point(f, gp, U, Y, req, log_lim)
    beta = float(np.linalg.norm(u_star))
    if beta > 8.0:
        raise _too_far(req.limit, beta)
    progress.say(f"active: design point beta = {beta:.3f} after {f.n} runs")
    # 3. learning where U is smallest, until the expected misclassified share is below rel_halfwidth / 4
    P, w = engine.is_population(rng, u_star, 20_000, inputs.valid)  # the learning population
    history = []
    stopped = False
    while True:
        m, s = gp.predict(P)
        p, _ = engine.estimate(w, m > log_lim)
        Uf = engine.u_function(m - log_lim, s)
        mis = engine.misclassified(w, Uf, p)
        history.append((f.n, float(p), mis))
        progress.say(f"active: {f.n} runs, P = {p:.4g}, expected misclassified {mis:.3g}")
        if p > 0 and mis <= rel_halfwidth / 4 or stopped:
            break
        if f.n + batch + n_check > req.max_direct:
            stopped = True  # budget spent: this is the last estimate
            continue
        pick = engine.pick(P, np.where(w > 0, Uf, np.inf), batch)
        U = np.vstack([U, P[pick]])
        Y = np.append(Y, np.log(f(inputs.x(P[pick]))))
        gp.fit(U, Y)
    # the estimate: a fresh population, grown (GP predictions only) until its sampling error is small
    n_pop = 50_000
    while True:
        E, we = engine.is_population(rng, u_star, n_pop, inputs.valid)
        me, se = gp.predict(E)
        p, sd = engine.estimate(we, me > log_lim)
        if p == 0 or z * sd / p <= rel_halfwidth / 4 or n_pop >= 2_000_000:
            break
        n_pop = min(2_000_000, int(n_pop * min(8.0, max(2.0, (4 * z * sd / p / rel_halfwidth) ** 2 * 1.2))))
    mis = engine.misclassified(we, engine.u_function(me - log_lim, se), p)
    # 4. the solver's check: fresh population points, half among the predicted exceedances
    fresh, _ = engine.is_population(rng, u_star, 20 * n_check, inputs.valid)
    fm, _ = gp.predict(fresh)
    pf = np.flatnonzero(fm > log_lim)
    ps = np.flatnonzero(fm <= log_lim)
    idx = np.concatenate([rng.choice(pf, min(len(pf), n_check // 2), replace=False),
                          rng.choice(ps, min(len(ps), n_check - min(len(pf), n_check // 2)), replace=False)])
    truth = np.log(f(inputs.x(fresh[idx]))) > log_lim
    agree = float(np.mean(truth == (fm[idx] > log_lim)))
    lo, hi = engine.interval(p, sd, mis, z)
    return dict(prob=float(p), lo=lo, hi=hi, cov=float(sd / p) if p else math.inf,
                beta=beta, design_u=tuple(map(float, u_star)), misclassified=mis, check_agreement=agree,
                n_check=int(idx.size), history=tuple(history))
