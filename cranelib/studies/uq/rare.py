"""Rare exceedance probabilities with OpenTURNS: FORM design point, then importance sampling around it.

The limit state is ``u_max(X) > u_lim`` with ``X`` the paper's independent normal inputs. FORM
(``ot.FORM``, Abdo–Rackwitz) finds the design point ``u*`` (the most probable failure point in the standard
normal space) and the first-order estimate ``Phi(-beta)``; importance sampling (``ot.ProbabilitySimulationAlgorithm``
with an ``ot.ImportanceSamplingExperiment`` drawing from ``Normal(u*, I)``) then gives an unbiased estimate
with its confidence interval. Any model ``X -> curves`` works: the surrogate for the estimate, the direct
solver for the check (its value at the design point, and the same estimator with a smaller budget).

The inputs' OpenTURNS distribution is :meth:`cranelib.inputs.InputDistribution.to_openturns`. OpenTURNS draws
from its own global generator: each function here seeds it with ``seed`` first.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.stats import norm

from ..._common.validation import as_positive_int, as_real
from ...inputs import InputDistribution, as_input_distribution
from ...physics.params import INPUT_NAMES
from .models import DEFAULT_CHUNK, UQSetup, as_uq_setup, evaluate

__all__ = ["DesignPoint", "design_point", "limit_for_probability", "RareEstimate", "along_ray",
           "importance_sampling"]


def _event(model, t, u_lim, inputs, chunk):
    import openturns as ot

    t = np.asarray(t, dtype=float)

    def g(S):
        return evaluate(model, np.asarray(S), t, base=inputs.base, chunk=chunk).u_max[:, None]

    f = ot.PythonFunction(len(INPUT_NAMES), 1, func_sample=g)
    dist = inputs.to_openturns()
    # finite-difference steps of 1e-3 standard deviations: far above the solver's Newton tolerance
    steps = ot.Point([1e-3 * dist.getMarginal(i).getStandardDeviation()[0] for i in range(len(INPUT_NAMES))])
    f.setGradient(ot.CenteredFiniteDifferenceGradient(steps, f.getEvaluation()))
    Y = ot.CompositeRandomVector(f, ot.RandomVector(dist))
    return ot.ThresholdEvent(Y, ot.Greater(), float(u_lim)), dist


@dataclass(frozen=True)
class DesignPoint:
    """FORM result: design point ``x`` (physical, ``[EI, m_b, m_c, m_p, l]``) and ``u`` (standard space),
    reliability index ``beta``, first-order probability ``p_form = Phi(-beta)``, limit ``u_lim`` (m)."""

    x: np.ndarray
    u: np.ndarray
    beta: float
    p_form: float
    u_lim: float


def design_point(model, t, u_lim: float, *, inputs: InputDistribution | None = None, start=None,
                 chunk: int = DEFAULT_CHUNK) -> DesignPoint:
    """FORM design point of ``u_max > u_lim`` (m) for ``model`` on the time grid ``t`` (s), the inputs
    distributed as ``inputs`` (default the paper's distribution).

    ``start`` is the starting point in the standard space (default its origin, the mean inputs); a start
    near the answer (e.g. the design point of a nearby limit) keeps the optimizer's first steps away
    from non-physical inputs (a negative stiffness) when the limit is far in the tail.
    """
    import openturns as ot

    u_lim = as_real("u_lim", u_lim, 0.0, None, lo_open=True, unit="m")
    event, dist = _event(model, t, u_lim, as_input_distribution(inputs), chunk)
    solver = ot.AbdoRackwitz()
    u_start = ot.Point(np.zeros(len(INPUT_NAMES)) if start is None else np.asarray(start, dtype=float))
    solver.setStartingPoint(dist.getInverseIsoProbabilisticTransformation()(u_start))  # FORM starts in physical space
    algo = ot.FORM(solver, event)
    algo.run()
    r = algo.getResult()
    return DesignPoint(x=np.array(r.getPhysicalSpaceDesignPoint()), u=np.array(r.getStandardSpaceDesignPoint()),
                       beta=float(r.getHasoferReliabilityIndex()), p_form=float(r.getEventProbability()),
                       u_lim=u_lim)


def limit_for_probability(model, t, p_target: float, *, inputs: InputDistribution | None = None,
                          tol: float = 1e-3, max_iter: int = 20, chunk: int = DEFAULT_CHUNK) -> DesignPoint:
    """The FORM design point of the limit ``u_lim`` (m) whose FORM probability is ``p_target``.

    Secant iterations on ``beta(log u_lim)`` from ``1.2`` and ``1.4`` times ``u_max`` of the mean
    configuration, each FORM started from the last design point scaled to the target reliability index
    (a continuation into the tail); stops when ``|beta - beta_target| < tol``.
    """
    p_target = as_real("p_target", p_target, 0.0, 0.5, lo_open=True, hi_open=True)
    inputs = as_input_distribution(inputs)
    u0 = float(evaluate(model, inputs.mean[None], t, base=inputs.base).u_max[0])
    beta_t = float(-norm.ppf(p_target))
    kw = dict(inputs=inputs, chunk=chunk)
    pts = [design_point(model, t, 1.2 * u0, **kw)]
    pts.append(design_point(model, t, 1.4 * u0, start=pts[-1].u, **kw))
    for _ in range(as_positive_int("max_iter", max_iter)):
        a, b = pts[-2], pts[-1]
        if abs(b.beta - beta_t) < tol:
            return b
        la, lb = np.log(a.u_lim), np.log(b.u_lim)
        step = (beta_t - b.beta) * (lb - la) / (b.beta - a.beta)
        u_next = float(np.exp(lb + np.clip(step, -0.15, 0.15)))  # at most a 16 % change per iteration
        start = b.u * min(beta_t / max(b.beta, 1e-3), 1.5)
        pts.append(design_point(model, t, u_next, start=start, **kw))
    raise RuntimeError(f"limit_for_probability did not reach beta = {beta_t:.4g} within {max_iter} iterations "
                       f"(last beta = {pts[-1].beta:.4g} at u_lim = {pts[-1].u_lim:.4g} m)")


@dataclass(frozen=True)
class RareEstimate:
    """Importance-sampling estimate ``pf`` of ``P(u_max > u_lim)`` with its ``conf`` interval ``[lo, hi]``
    (OpenTURNS' normal interval, clipped at 0), coefficient of variation ``cov``, ``n_runs`` model runs."""

    pf: float
    lo: float
    hi: float
    cov: float
    n_runs: int
    conf: float
    design: DesignPoint


def importance_sampling(model, t, design: DesignPoint, seed: int, *, inputs: InputDistribution | None = None,
                        setup: UQSetup | None = None, n_max: int = 20_000, block: int = 1000) -> RareEstimate:
    """Importance sampling of ``u_max > design.u_lim`` from ``Normal(design.u, I)`` in the standard space of
    ``inputs`` (default the paper's distribution).

    Stops at ``n_max`` runs (in blocks of ``block``) or when the coefficient of variation reaches
    ``setup.cov_target``; ``setup`` (default :class:`UQSetup`) also gives ``conf`` and ``chunk``.
    OpenTURNS' generator is seeded with ``seed``.
    """
    import openturns as ot

    setup = as_uq_setup(setup)
    n_max, block = as_positive_int("n_max", n_max), as_positive_int("block", block)
    cov_target, conf = setup.cov_target, setup.conf
    ot.RandomGenerator.SetSeed(as_positive_int("seed", seed, 0))
    event, _ = _event(model, t, design.u_lim, as_input_distribution(inputs), setup.chunk)
    d = len(INPUT_NAMES)
    exp = ot.ImportanceSamplingExperiment(ot.Normal(ot.Point(design.u), ot.Point([1.0] * d), ot.CorrelationMatrix(d)))
    algo = ot.ProbabilitySimulationAlgorithm(ot.StandardEvent(event), exp)
    algo.setBlockSize(min(block, n_max))
    algo.setMaximumOuterSampling(max(1, n_max // min(block, n_max)))
    algo.setMaximumCoefficientOfVariation(cov_target)
    algo.run()
    r = algo.getResult()
    ci = r.getProbabilityDistribution().computeBilateralConfidenceInterval(conf)
    pf = float(r.getProbabilityEstimate())
    return RareEstimate(pf=pf, lo=max(0.0, float(ci.getLowerBound()[0])), hi=float(ci.getUpperBound()[0]),
                        cov=float(r.getCoefficientOfVariation()),
                        n_runs=int(r.getOuterSampling() * r.getBlockSize()), conf=conf, design=design)


def along_ray(model, t, design: DesignPoint, fractions, *, inputs: InputDistribution | None = None):
    """``u_max`` (m) of ``model`` at the inputs ``x(s) = T⁻¹(s u*)`` (``T`` the iso-probabilistic transform of
    ``inputs``) for each fraction ``s`` of the way from the mean (s = 0) to the design point (s = 1);
    returns ``(beta_s, x_s, u_max)``, ``beta_s = s beta``."""
    inputs = as_input_distribution(inputs)
    s = np.asarray(fractions, dtype=float).reshape(-1)
    T_inv = inputs.to_openturns().getInverseIsoProbabilisticTransformation()
    X = np.array(T_inv(np.outer(s, design.u)))
    return s * design.beta, X, evaluate(model, X, t, base=inputs.base).u_max
