"""Designing the girder under uncertainty: the lightest section for each trolley speed, verified by the solver.

The problem is stated in :mod:`.problem` (:class:`GirderFamily`, :class:`Requirement`): girders scaled by
``s`` (mean ``EI = 4.5e4 s⁴`` N·m², ``m_b = 163.2 s²`` kg/m), five inputs scattered by 10 %, the trolley speed
``v`` in [0.2, 3.0] m/s, and ``P(u_max > L/600) <= 1e-3``; ``s*(v)`` is the smallest ``s`` meeting it.

The surrogate route (:func:`design`)
    One GP of ``log(u_max / u_static)`` over ``(log s, v, z)`` (:mod:`.surrogate`, on the engine of :mod:`cranelib.studies.reliability.engine`), learned actively
    at the limit states of all the candidate designs at once: for each speed the root ``s`` of the GP's
    ``log P(s) = log pf`` (``scipy.optimize.brentq``), and the solver run where the GP is least sure of the
    side of the limit (AK-IS's U function) until every speed's expected misclassified share is small and its
    root has stopped moving. Then each answer is verified by direct importance sampling
    (:func:`verify_design`): at ``s_design`` the interval's upper end is ``<= pf`` and at ``0.995 s_design``
    its lower end is ``> pf``. ``P`` is continuous in ``s``, so the exact root cannot be certified: the
    reported ``s_design = s_root / sqrt(0.995)`` sits a quarter of a per cent above the estimated root, the
    check point as far below it. A verification that fails moves the root along the secant of its two
    direct estimates (common random numbers) and verifies again.

The peer (:func:`brute_force`)
    Bisection on ``log s`` with direct importance sampling at each step, the same draws at every step (common
    random numbers), centred at the FORM design point (OpenTURNS, on the solver) moved to the target
    reliability index; it stops when the bracket is 0.5 % wide, and the ends ``s_design`` and
    ``0.995 s_design`` carry its certificates.
"""

from __future__ import annotations

import math
import time

import numpy as np
from scipy.stats import norm, qmc

from ..._common.validation import as_positive_int, as_seed
from .problem import (CHECK_RATIO, BruteForceDesign, DesignResult, DesignSettings, GirderFamily, Requirement,
                             SpeedDesign, Verification, _limit_state, _Runs, _say, as_design_model, solver_model,
                      static_root)
from ..reliability import engine
from ..reliability.engine import is_weights
from ..uq.rare import design_point
from .surrogate import DesignGP, NoDesignError, surrogate_root

__all__ = ["Requirement", "GirderFamily", "DesignSettings", "DesignResult", "SpeedDesign", "Verification",
           "BruteForceDesign", "NoDesignError", "CHECK_RATIO", "solver_model", "static_root", "design",
           "verify_design", "brute_force", "check_speeds"]


def check_speeds(speeds, family: GirderFamily) -> tuple:
    """The speeds (m/s) as a tuple of floats, each inside ``family.v_range`` (a one-line error names the first bad one)."""
    vals = np.atleast_1d(np.asarray(speeds, dtype=object)).tolist()
    if not vals:
        raise ValueError("speeds = [] is invalid; allowed: one or more speeds in m/s")
    return tuple(family.check_speed(v, "speed") for v in vals)


def _box(family, req):
    """The scales of the space-filling start: around the static root for ``u_max`` (the amplification factor
    of the family lies between 1 and 1.6, a factor up to 1.13 on ``s``), the whole range for ``"daf"``."""
    lo, hi = family.s_range
    s0 = static_root(family, req)
    if not math.isfinite(s0):
        return lo, hi, math.sqrt(lo * hi)
    if s0 > hi:
        raise NoDesignError(f"no girder scale s in [{lo:g}, {hi:g}] meets {req.text()}: the static deflection alone "
                            f"needs s >= {s0:.4g} (widen s_range or relax the requirement)")
    return max(lo, 0.98 * s0), min(hi, 1.25 * s0), min(hi, max(lo, 1.04 * s0))


# ------------------------------------------------------------------------------------------------ verification
def _estimate(w, fail, z):
    """``(p, lo, hi)``: the importance-sampling estimate and its normal interval ``p -+ z sd`` (``lo`` at least 0)."""
    p, sd = engine.estimate(w, fail)
    p, sd = float(p), float(sd)
    return p, float(max(0.0, p - z * sd)), float(p + z * sd)


def _verify(runs, family, req, v, s_design, centre, rng, n_block, n_max):
    """Direct importance sampling from ``Normal(centre, I)`` at ``s_design`` and ``0.995 s_design``, the same draws,
    in blocks until both certificates are decided (or one fails) or ``n_max`` draws; also returns the draws and
    the quantities there (for the surrogate's accuracy)."""
    z = norm.ppf(0.5 + req.conf / 2)
    s_check = CHECK_RATIO * s_design
    n0 = runs.n
    U = np.empty((0, 5))
    qd, qc = np.empty(0), np.empty(0)
    while True:
        B = centre + rng.standard_normal((min(n_block, n_max - len(U)), 5))
        U = np.vstack([U, B])
        qd, qc = np.append(qd, runs(s_design, v, B)), np.append(qc, runs(s_check, v, B))
        ok = family.valid(U)
        w = is_weights(U, centre, ok)
        p, lo, hi = _estimate(w, np.where(ok, qd, 0) > req.limit, z)
        pc, loc, hic = _estimate(w, np.where(ok, qc, 0) > req.limit, z)
        feasible, lightest = hi <= req.pf, loc > req.pf
        decided = (feasible or lo > req.pf) and (lightest or hic <= req.pf)
        if (feasible and lightest) or decided or lo > req.pf or hic <= req.pf or len(U) >= n_max:
            break
    ver = Verification(v=float(v), s_design=float(s_design), s_check=float(s_check), prob=p, lo=lo, hi=hi,
                       prob_check=pc, lo_check=loc, hi_check=hic, n_samples=int(len(U)), n_direct=int(runs.n - n0),
                       feasible=bool(feasible), lightest=bool(lightest))
    return ver, U, qd, qc


def _meta_side(runs, gp, ls, req, v, s, centre, rng, st, z):
    """Meta-model importance sampling of ``P`` at scale ``s`` (see :func:`verify_meta`): ``(p, lo, hi, U, q)``."""
    E = centre + rng.standard_normal((st.meta_population, centre.size))
    ok = runs.family.valid(E)
    m, sd = gp.predict(gp.features(s, v, E))
    pi = np.where(ok, norm.cdf(ls(s, E, m) / np.maximum(sd, st.meta_spread)), 0.0)  # the GP's P(the point fails)
    w = is_weights(E, centre, ok)
    p_eps, sd_eps = (float(x) for x in engine.estimate(w, pi))  # the augmented probability, GP predictions only
    if p_eps <= 0:
        return 0.0, 0.0, 0.0, E[:0], np.empty(0)
    draw = w * pi / np.sum(w * pi)  # the quasi-optimal density phi(u) pi(u) / p_eps, on the population
    idx, q = np.empty(0, int), np.empty(0)
    while True:
        new = rng.choice(E.shape[0], min(st.meta_block, st.n_verify - idx.size), p=draw)
        uniq, inv = np.unique(new, return_inverse=True)  # a point drawn twice runs once
        idx, q = np.append(idx, new), np.append(q, runs(s, v, E[uniq])[inv])
        ratio = (q > req.limit) / pi[idx]
        alpha = float(ratio.mean())
        cov = math.hypot(sd_eps / p_eps, ratio.std(ddof=1) / math.sqrt(idx.size) / alpha) if alpha > 0 else math.inf
        p = p_eps * alpha
        lo, hi = (max(0.0, p - z * p * cov), p + z * p * cov) if alpha > 0 else (0.0, math.inf)
        if hi <= req.pf or lo > req.pf or idx.size >= st.n_verify:
            return p, float(lo), float(hi), E[idx], q


def verify_meta(runs, gp, family, req, v, s_design, centre, rng, st):
    """Verify ``s_design`` by meta-model importance sampling (meta-IS: Dubourg, Sudret & Deheeger 2013), with the
    learned limit state as the density.

    At each scale ``s`` (``s_design``, then ``0.995 s_design``) the GP gives every point of a population drawn
    from ``Normal(centre, I)`` its probability of failing, ``pi(u) = Phi(g(u) / max(sd(u), st.meta_spread))``; the density
    ``phi(u) pi(u) / p_eps`` (``p_eps = E[pi]``, GP predictions only) is drawn from that population, and
    ``P = p_eps alpha`` with the correction ``alpha = E[1(g_model > 0) / pi]`` estimated by the model's runs
    at its draws, in blocks of ``st.meta_block`` until the interval (normal, the two errors combined) is
    decided against ``pf`` or ``st.n_verify`` draws. Where the GP is right ``alpha`` is near 1 with a small
    spread, so a few dozen runs decide; its one assumption is that the GP gives every truly failing point a
    ``pi`` above zero: its error bars cover the limit state, and ``st.meta_spread`` (a floor under them, in
    ``log u_max``) keeps the density over the points a confident GP misplaces (without it the interval on a closed
    form held only the sampling error and missed the exact value by 0.03 %, a 0.9 % bias). Returns the :class:`Verification` and the
    draws and quantities of both scales (for the surrogate's accuracy)."""
    z = norm.ppf(0.5 + req.conf / 2)
    ls, n0 = _limit_state(family, req), runs.n
    s_check = CHECK_RATIO * s_design
    p, lo, hi, Ud, qd = _meta_side(runs, gp, ls, req, v, s_design, centre, rng, st, z)
    pc, loc, hic, Uc, qc = _meta_side(runs, gp, ls, req, v, s_check, centre, rng, st, z)
    ver = Verification(v=float(v), s_design=float(s_design), s_check=float(s_check), prob=p, lo=lo, hi=hi,
                       prob_check=pc, lo_check=loc, hi_check=hic, n_samples=int(qd.size + qc.size),
                       n_direct=int(runs.n - n0), feasible=bool(hi <= req.pf), lightest=bool(loc > req.pf))
    return ver, [(s_design, v, Ud, qd), (s_check, v, Uc, qc)]


def _secant(ver: Verification, pf: float) -> float:
    """The root of ``log P = log pf`` on the line through the two direct estimates (``log P`` against ``log s``),
    or a step of 1 % the right way where the line is not defined."""
    if ver.prob > 0 and ver.prob_check > ver.prob:
        slope = (math.log(ver.prob_check) - math.log(ver.prob)) / (math.log(ver.s_check) - math.log(ver.s_design))
        return math.exp(math.log(ver.s_design) + (math.log(pf) - math.log(ver.prob)) / slope)
    return ver.s_design * 1.01 if ver.prob > pf else ver.s_check / 1.01


def verify_design(s_design, v, requirement: Requirement | None = None, *, family: GirderFamily | None = None,
                  centre=None, model=None, seed=0, n_block: int = 1000, n_max: int = 16_000) -> Verification:
    """Check a design by direct importance sampling: ``P <= pf`` at ``s_design`` (the interval's upper end) and
    ``P > pf`` at ``0.995 s_design`` (its lower end), the same draws at both.

    Parameters
    ----------
    s_design : float
        Girder scale (> 0).
    v : float
        Trolley speed, m/s (inside ``family.v_range``).
    requirement : Requirement, optional
        Default ``P(u_max > L/600) <= 1e-3``.
    family : GirderFamily, optional
        Default the paper's girder family.
    centre : array_like, shape (5,), optional
        Centre of the sampling density in the standard normal space; default the FORM design point at
        ``s_design`` (OpenTURNS, on the model), moved to the target reliability index; the origin where the
        mean configuration already exceeds the limit; where FORM fails far in the tail (a very safe design),
        FORM from the static design point, or that point's own ray.
    model : Simulator or callable, optional
        As in :func:`design`: a crane simulator or ``(X (n, 5), params) -> u_max (n,)`` in m instead of the solver.
    seed : int
        Seeds the draws.
    n_block, n_max : int
        Draws per block and at most (two model runs per draw).

    Returns
    -------
    Verification
    """
    req = Requirement() if requirement is None else requirement
    family = GirderFamily() if family is None else family
    s_design, v = family.check_scale(s_design, "s_design"), family.check_speed(v)
    # at least DesignSettings' 100 draws: with 10 an estimate of 3.4 (a "probability") came out of a poor centre
    n_block, n_max = as_positive_int("n_block", n_block, 100), as_positive_int("n_max", n_max, 100)
    runs = _Runs(as_design_model(model), family, req)
    c = _form_centre(runs, family, req, s_design, v) if centre is None else np.asarray(centre, dtype=float)
    return _verify(runs, family, req, v, s_design, c, np.random.default_rng(as_seed("seed", seed)), n_block, n_max)[0]


def _static_point(family, req, s):
    """The design point (standard space) of the static limit state ``limit EI - (m_c + m_p) g L³/48 <= 0`` of
    girder ``s``, linear in the inputs' standard normals (exact); ``None`` for ``"daf"`` or where the mean
    configuration already fails it."""
    if req.quantity != "u_max":
        return None
    mu, sg, b = family.mean_inputs(s), family.sigma, family.base
    k = b.g * b.L ** 3 / 48.0
    a0 = req.limit * mu[0] - k * (mu[2] + mu[3])
    a = sg * np.array([req.limit * mu[0], 0.0, -k * mu[2], -k * mu[3], 0.0])
    return -a0 * a / float(a @ a) if a0 > 0 else None


def _form_centre(runs, family, req, s, v):
    """The centre of the verification's sampling density: FORM's design point on the model at ``(s, v)``
    (OpenTURNS, from the mean inputs), moved along its ray to ``beta = Phi^-1(1 - pf)``.

    Where FORM fails (its steps reach non-physical inputs, e.g. a negative stiffness: OpenTURNS' "model returned
    nan"), which happens for a design far from the lightest: the origin where the mean configuration already
    exceeds the limit (plain Monte Carlo decides such a design at once); else FORM again from the static design
    point, and where that fails too, the static design point's own ray (a very safe design)."""
    inputs = family.inputs(s, v)
    static = _static_point(family, req, s)

    def curves(X):
        q = runs(s, v, inputs.z(np.asarray(X)))
        return np.column_stack([np.zeros_like(q), q])

    u = None
    for k, start in enumerate((None, static)):
        if k == 1:  # FORM from the mean inputs failed
            if runs(s, v, np.zeros((1, 5)))[0] > req.limit:
                return np.zeros(5)
            if static is None:
                break
        try:
            u = design_point(curves, np.array([0.0, 1.0]), req.limit, inputs=inputs, start=start).u
        except RuntimeError:  # OpenTURNS' "model returned nan": a step left the physical inputs
            continue
        if np.all(np.isfinite(u)) and np.linalg.norm(u) > 0:
            break
        u = None
    if u is None:
        if static is None:
            raise ValueError(f"FORM found no design point at s_design = {s:g}, v = {v:g} m/s (its steps left the "
                             "physical inputs) and the requirement has no static counterpart to fall back on: "
                             "give centre= (a point of the standard space near the failure region)")
        u = static
    return u / np.linalg.norm(u) * norm.isf(req.pf)


# ------------------------------------------------------------------------------------------------ surrogate route
def _start(gp, runs, family, rng, n_init, s_box, v_box):
    """A Latin hypercube over ``(log s, v, z)`` (``z`` out to 4.5 in each input): the GP's first training set."""
    H = qmc.LatinHypercube(7, seed=rng).random(n_init)
    S = np.exp(np.log(s_box[0]) + H[:, 0] * (np.log(s_box[1]) - np.log(s_box[0])))
    V = v_box[0] + H[:, 1] * (v_box[1] - v_box[0])
    U = engine.start_points(H[:, 2:], 4.5)
    F, y = [], []
    for s, v, u in zip(S, V, U):
        q = runs(s, v, u[None])
        F.append(gp.features(s, v, u[None])[0])
        y.append(runs.log_daf(s, v, u[None], q)[0])
    gp.add(np.array(F), np.array(y))


def _pick(root, batch):
    """The ``batch`` population points of smallest U, a little apart from each other."""
    return root.U[engine.pick(root.U, root.u_values, batch)]


def _learn(gp, runs, family, req, speeds, s_guess, rngs, st, progress):
    """Active learning of the GP at every speed's current root; returns the roots and the history."""
    ls = _limit_state(family, req)
    E = [r.standard_normal((st.n_population, 5)) for r in rngs]
    s = [s_guess] * len(speeds)
    centres = [None] * len(speeds)
    prev = [None] * len(speeds)
    history = []
    while True:
        roots = [surrogate_root(gp, ls, v, s[k], E[k], family.s_range, req.pf, valid=family.valid, start=centres[k])
                 for k, v in enumerate(speeds)]
        s = [r.s for r in roots]
        centres = [r.centre for r in roots]
        history.append((runs.n, [float(x) for x in s], [float(r.misclassified) for r in roots]))
        todo = [k for k, r in enumerate(roots) if not (r.misclassified <= st.misclassified and prev[k] is not None
                                                       and abs(r.s / prev[k] - 1) <= st.s_rtol)]
        _say(progress, f"design: {runs.n} runs; s = " + ", ".join(f"{x:.5f}" for x in s) + "; misclassified "
             + ", ".join(f"{r.misclassified:.3g}" for r in roots))
        if not todo or runs.n + st.batch * len(todo) > st.max_train:
            return roots, history, not todo
        prev = list(s)
        F, y = [], []
        for k in todo:
            U = _pick(roots[k], st.batch)
            q = runs(s[k], speeds[k], U)
            F.append(gp.features(s[k], speeds[k], U))
            y.append(runs.log_daf(s[k], speeds[k], U, q))
        gp.add(np.vstack(F), np.concatenate(y))


def _accuracy(gp, family, req, samples):
    """Relative errors of the GP's quantity and its side of the limit at the verification draws."""
    ls = _limit_state(family, req)
    err, agree = [], []
    for s, v, U, q in samples:
        ok = family.valid(U) & np.isfinite(q)
        g_pred = ls(s, U[ok], gp.predict(gp.features(s, v, U[ok]), std=False))
        g_true = np.log(q[ok]) - math.log(req.limit)
        err.append(np.expm1(g_pred - g_true))
        agree.append((g_pred > 0) == (g_true > 0))
    e = np.concatenate(err) if err else np.zeros(0)
    a = np.concatenate(agree) if agree else np.zeros(0, bool)
    return dict(n_points=int(e.size), rms_rel_error=float(np.sqrt(np.mean(e * e))) if e.size else math.nan,
                max_rel_error=float(np.max(np.abs(e))) if e.size else math.nan,
                side_agreement=float(np.mean(a)) if a.size else math.nan)


def design(speeds, requirement: Requirement | None = None, *, family: GirderFamily | None = None, model=None,
           seed=0, settings: DesignSettings | None = None, progress: bool = False) -> DesignResult:
    """The lightest girder scale ``s*(v)`` meeting ``requirement`` at each speed, by the surrogate route
    (see the module docstring), every answer verified by direct importance sampling.

    Parameters
    ----------
    speeds : sequence of float
        Trolley speeds, m/s, inside ``family.v_range`` (default [0.2, 3.0]).
    requirement : Requirement, optional
        Default ``P(u_max > L/600) <= 1e-3``.
    family : GirderFamily, optional
        Default the paper's girder family.
    model : Simulator or callable, optional
        Instead of the modal solver: a crane simulator (:mod:`cranelib.physics.simulator`, e.g.
        :class:`cranelib.fe.FESimulator`, moved to each configuration by its ``with_base``; ``u_max`` the peak of
        its midspan curve) or a callable ``(X (n, 5), params) -> u_max (n,)`` in m (tests use closed forms).
    seed : int
        Seeds every random draw.
    settings : DesignSettings, optional
        The route's sizes.
    progress : bool
        A progress line per step on stderr.

    Returns
    -------
    DesignResult

    Raises
    ------
    NoDesignError
        No scale in ``family.s_range`` meets the requirement at some speed (or all of them do).
    """
    req = Requirement() if requirement is None else requirement
    family = GirderFamily() if family is None else family
    st = DesignSettings() if settings is None else settings
    speeds = check_speeds(speeds, family)
    seed = as_seed("seed", seed)
    s_lo, s_hi, s_guess = _box(family, req)
    runs = _Runs(as_design_model(model), family, req)
    ss = np.random.SeedSequence(seed)
    r_init, r_pop, r_ver = ss.spawn(3)
    t0 = time.perf_counter()
    gp = DesignGP((s_lo, s_hi), (min(speeds), max(speeds)), seed=int(ss.generate_state(1)[0]))
    _start(gp, runs, family, np.random.default_rng(r_init), st.n_init, (s_lo, s_hi), (min(speeds), max(speeds)))
    roots, history, converged = _learn(gp, runs, family, req, speeds, s_guess,
                                       [np.random.default_rng(c) for c in r_pop.spawn(len(speeds))], st, progress)
    n_train, t_learn = runs.n, time.perf_counter() - t0
    t0 = time.perf_counter()
    out, samples = [], []
    for k, (v, root, rv) in enumerate(zip(speeds, roots, r_ver.spawn(len(speeds)))):
        rng = np.random.default_rng(rv)
        s_root, vers = root.s, []
        for _ in range(st.max_rounds):
            if st.certificate == "meta":
                ver, drawn = verify_meta(runs, gp, family, req, v, s_root / math.sqrt(CHECK_RATIO), root.centre, rng, st)
            else:
                ver, U, qd, qc = _verify(runs, family, req, v, s_root / math.sqrt(CHECK_RATIO), root.centre, rng,
                                         st.n_block, st.n_verify)
                drawn = [(ver.s_design, v, U, qd), (ver.s_check, v, U, qc)]
            vers.append(ver)
            samples += drawn
            _say(progress, f"design: v = {v:g} m/s, s = {ver.s_design:.5f}: P = {ver.prob:.3g} [{ver.lo:.3g}, "
                           f"{ver.hi:.3g}], at 0.995 s: {ver.prob_check:.3g} [{ver.lo_check:.3g}, {ver.hi_check:.3g}]"
                           f" ({ver.n_direct} runs){'' if ver.certified else ': not certified'}")
            if ver.certified:
                break
            s_root = _secant(ver, req.pf)
        lo, hi = root.interval(req.conf)
        s_d = vers[-1].s_design
        daf = float(np.exp(gp.predict(gp.features(s_d, v, np.zeros((1, 5))), std=False)[0]))
        out.append(SpeedDesign(v=v, s_root=float(root.s), p_root=root.prob, p_root_lo=lo, p_root_hi=hi,
                               s_design=s_d, mass=family.mass(s_d), alpha=family.alpha(s_d, v), daf_mean=daf,
                               verifications=tuple(vers)))
    return DesignResult(requirement=req, designs=tuple(out), n_train=n_train, n_verify=runs.n - n_train,
                        seconds_learning=t_learn, seconds_verification=time.perf_counter() - t0,
                        accuracy={**_accuracy(gp, family, req, samples), "converged": bool(converged)},
                        history=tuple(history), surrogate=gp)


# ------------------------------------------------------------------------------------------------ the peer
def brute_force(speeds, requirement: Requirement | None = None, *, family: GirderFamily | None = None, model=None,
                seed=0, n_samples: int = 4000, progress: bool = False) -> tuple:
    """The peer: bisection on ``log s`` with direct importance sampling of ``n_samples`` draws at each step, the
    same draws at every step (common random numbers), from the bracket the surrogate route starts from.

    Parameters are those of :func:`design`; ``n_samples`` draws per step. Returns a tuple of
    :class:`BruteForceDesign`, one per speed.
    """
    req = Requirement() if requirement is None else requirement
    family = GirderFamily() if family is None else family
    speeds = check_speeds(speeds, family)
    n_samples = as_positive_int("n_samples", n_samples, 100)
    a0, b0, _ = _box(family, req)
    z = norm.ppf(0.5 + req.conf / 2)
    out = []
    for v, sv in zip(speeds, np.random.SeedSequence(as_seed("seed", seed)).spawn(len(speeds))):
        runs = _Runs(as_design_model(model), family, req)
        t0 = time.perf_counter()
        c = _form_centre(runs, family, req, math.sqrt(a0 * b0), v)
        n_form = runs.n
        U = c + np.random.default_rng(sv).standard_normal((n_samples, 5))
        ok = family.valid(U)
        w = is_weights(U, c, ok)
        steps = [0]

        def est(s):
            steps[0] += 1
            return _estimate(w, np.where(ok, runs(s, v, U), 0) > req.limit, z)

        a, b = a0, b0
        ea, eb = est(a), est(b)
        while ea[0] <= req.pf or eb[0] > req.pf:
            if ea[0] <= req.pf:
                if a <= family.s_range[0]:
                    raise NoDesignError(f"every girder scale s in [{family.s_range[0]:g}, {family.s_range[1]:g}] "
                                        f"meets {req.text()} at v = {v:g} m/s; lower s_range's lower end")
                a = max(family.s_range[0], a / 1.1)
                ea = est(a)
            else:
                if b >= family.s_range[1]:
                    raise NoDesignError(f"no girder scale s in [{family.s_range[0]:g}, {family.s_range[1]:g}] meets "
                                        f"{req.text()} at v = {v:g} m/s (widen s_range or relax the requirement)")
                b = min(family.s_range[1], b * 1.1)
                eb = est(b)
        while b * CHECK_RATIO > a:
            m = math.sqrt(a * b)
            em = est(m)
            if em[0] > req.pf:
                a, ea = m, em
            else:
                b, eb = m, em
        s_check = CHECK_RATIO * b
        ec = ea if s_check == a else est(s_check)
        ver = Verification(v=v, s_design=b, s_check=s_check, prob=eb[0], lo=eb[1], hi=eb[2], prob_check=ec[0],
                           lo_check=ec[1], hi_check=ec[2], n_samples=n_samples, n_direct=runs.n - n_form,
                           feasible=eb[2] <= req.pf, lightest=ec[1] > req.pf)
        out.append(BruteForceDesign(v=v, s_design=b, steps=steps[0], n_samples=n_samples, n_form=n_form,
                                    n_direct=runs.n, seconds=time.perf_counter() - t0, verification=ver))
        _say(progress, f"brute force: v = {v:g} m/s, s = {b:.5f} after {steps[0]} steps, {runs.n} runs"
                       f"{'' if ver.certified else ': not certified'}")
    return tuple(out)
