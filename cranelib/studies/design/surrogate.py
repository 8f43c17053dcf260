"""The surrogate of the girder design study: one Gaussian process over design and random inputs together.

The target is ``y = log(u_max / u_static)``, the log of the dynamic amplification factor, with
``u_static = (m_c + m_p) g L³ / (48 EI)`` the static midspan deflection of the scattered inputs: a stiff
girder's curves are 30 times smaller than the paper's, but its amplification factor is of the same order
(1.0 to 1.6 over the family), so one GP covers every design. Its inputs are ``log s`` and ``v`` (each
mapped to [-2, 2] over the box of the study) and the five standard normal coordinates ``z`` of the
scattered inputs. The GP (scikit-learn) sits on a least-squares linear trend, as in
:mod:`cranelib.studies.reliability`'s ``"active"`` method (the engine of
:mod:`cranelib.studies.reliability.engine`, used by both).

The limit state of a candidate design ``(s, v)`` is ``g = y + log u_static(s, z) - log limit`` (the peak
deflection) or ``g = y - log limit`` (the amplification factor); ``log u_static`` is exact, so only the
amplification is learned. :func:`surrogate_root` finds, for one speed, the scale whose importance-sampling
estimate of ``P(g > 0)`` on the GP mean equals the target probability (``scipy.optimize.brentq`` on
``log P(s) - log pf``, the population's draws held fixed so that ``P(s)`` is one monotone function of
``s``), and the population's expected misclassified share (the U learning function of AK-IS) says where
the solver should be run next.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import optimize
from scipy.stats import norm

from ..reliability.engine import TrendGP, design_point, estimate, interval, is_weights, misclassified, u_function

__all__ = ["DesignGP", "SurrogateRoot", "NoDesignError", "surrogate_root", "MAX_STEPS"]

#: at most this many fixed-point steps of :func:`surrogate_root` (design point, population, root)
MAX_STEPS = 8


class NoDesignError(ValueError):
    """No girder scale in the searched range meets the requirement (or every one does)."""


class DesignGP(TrendGP):
    """A GP of ``y = log(u_max / u_static)`` over ``(log s, v, z)``: the engine's
    :class:`~cranelib.studies.reliability.engine.TrendGP` (a linear trend plus a Matérn GP, the residual normalised
    here for the fast mean-only predictions) on the features below.

    Parameters
    ----------
    s_box, v_box : tuple of float
        The scales (dimensionless) and speeds (m/s) of the study, mapped to [-2, 2]; a degenerate box
        (one speed) maps to 0.
    seed : int
        Seed of the GP optimizer's restarts.
    """

    def __init__(self, s_box, v_box, seed=0):
        super().__init__(seed, scale_here=True, purpose="the design study")
        self.s_box = (math.log(s_box[0]), math.log(s_box[1]))
        self.v_box = (float(v_box[0]), float(v_box[1]))
        self.F = np.empty((0, 7))
        self.y = np.empty(0)

    @staticmethod
    def _scale(x, box):
        w = box[1] - box[0]
        return np.zeros_like(x) if w <= 0 else 4.0 * (x - box[0]) / w - 2.0

    def features(self, s, v, U) -> np.ndarray:
        """Rows ``[scaled log s, scaled v, z_1..z_5]`` for scales ``s``, speeds ``v`` (scalars or per row), ``U``."""
        U = np.atleast_2d(np.asarray(U, dtype=float))
        n = U.shape[0]
        ls = np.broadcast_to(np.log(np.asarray(s, dtype=float)), (n,))
        vv = np.broadcast_to(np.asarray(v, dtype=float), (n,))
        return np.column_stack([self._scale(ls, self.s_box), self._scale(vv, self.v_box), U])

    def add(self, F, y) -> "DesignGP":
        """Add training rows (``features``, ``log(u_max/u_static)``) and refit on all of them."""
        self.F = np.vstack([self.F, np.atleast_2d(F)])
        self.y = np.append(self.y, y)
        return self.fit(self.F, self.y)

    @property
    def n_train(self) -> int:
        return int(self.y.size)


class SurrogateRoot:
    """The surrogate's answer at one speed: the root ``s`` of ``P(s) = pf``, the population's design point
    ``centre`` (standard space), the estimate ``prob`` at ``s`` with the sampling standard deviation ``sd`` and
    the expected misclassified share ``misclassified`` (relative to ``prob``), and the U values of the population
    (``U``, ``u_values``) from which the next solver runs are picked; ``moves``, the relative move of the root at
    each fixed-point step (the search stopped at the first one at most its ``rtol``, or after :data:`MAX_STEPS`)."""

    def __init__(self, s, centre, prob, sd, misclassified, U, u_values, moves=()):
        self.s, self.centre, self.prob, self.sd = s, centre, prob, sd
        self.misclassified, self.U, self.u_values, self.moves = misclassified, U, u_values, tuple(moves)

    def interval(self, conf=0.95):
        """``(lo, hi)``: sampling error at ``conf`` plus the expected misclassified share, as in AK-IS."""
        return interval(self.prob, self.sd, self.misclassified, norm.ppf(0.5 + conf / 2))


def _design_point(gfun, start, beta_t, h=1e-4):
    """The engine's :func:`~cranelib.studies.reliability.engine.design_point` on ``gfun(U)[0] = 0`` inside the box
    ``|u_i| <= 8``, the constraint's gradient by forward differences in one vectorised call; ``start`` None: along
    the gradient at the origin, at ``beta_t``."""
    d = 5
    eye = np.eye(d)

    def val_grad(u):
        g = gfun(np.vstack([u, u + h * eye]))
        return g[0], (g[1:] - g[0]) / h

    if start is None:
        g0, grad = val_grad(np.zeros(d))
        start = grad / max(np.linalg.norm(grad), 1e-12) * beta_t
    return design_point(lambda u: val_grad(u)[0], np.clip(start, -8, 8), jac=lambda u: val_grad(u)[1][None],
                        bounds=[(-8.0, 8.0)] * d)


def surrogate_root(gp: DesignGP, limit_state, v, s_guess, E, s_range, pf, *, valid, start=None,
                   rtol: float = 1e-4):
    """The scale ``s`` at speed ``v`` where the GP's importance-sampling estimate of ``P(g > 0)`` is ``pf``.

    Parameters
    ----------
    gp : DesignGP
    limit_state : callable
        ``limit_state(s, U, y) -> g`` (``g > 0`` fails) from the GP's ``y`` at the scale ``s`` and the rows ``U``.
    v : float
        Trolley speed, m/s.
    s_guess : float
        Starting scale.
    E : ndarray, shape (n, 5)
        Standard normal draws of the population (held fixed: common random numbers over ``s``).
    s_range : tuple of float
        The searched scales; outside it :class:`NoDesignError`.
    pf : float
        Target probability.
    valid : callable
        ``valid(U) -> bool array``: rows whose physical inputs are all positive.
    start : ndarray, optional
        Starting point of the design-point search.
    rtol : float
        Relative tolerance on ``s`` of the fixed-point iteration: each step re-centres the population at the design
        point of the current ``s`` and solves for the root again; it stops at the first step that moves the root
        by at most ``rtol`` (relative), or after :data:`MAX_STEPS` steps (the moves: ``SurrogateRoot.moves``).

    Returns
    -------
    SurrogateRoot
    """
    lo_s, hi_s = s_range
    beta_t = float(norm.isf(pf))
    s, centre, h = float(s_guess), start, 1e-3
    moves = []  # |s_new / s - 1| of each step, measured before s is updated
    for _ in range(MAX_STEPS):
        def gvec(U, s=s):
            return limit_state(s, U, gp.predict(gp.features(s, v, U), std=False))

        c = _design_point(gvec, centre, beta_t)
        if c is None:  # the GP's limit state is not reached near there: start from the gradient instead
            c = _design_point(gvec, None, beta_t)
        centre = (np.zeros(5) if centre is None else centre) if c is None else c
        U = centre + E
        w = is_weights(U, centre, valid(U))
        g0 = gvec(U)  # the limit state at s and its slope in log s, per population point
        slope = (limit_state(s * (1 + h), U, gp.predict(gp.features(s * (1 + h), v, U), std=False)) - g0) / math.log1p(h)

        def logp(x):
            g = g0 + slope * (math.log(x) - math.log(s))
            return math.log(max(float(np.mean(w * (g > 0))), 1e-300)) - math.log(pf)

        if logp(hi_s) > 0 or logp(lo_s) < 0:
            edge = hi_s if logp(hi_s) > 0 else lo_s
            if s == edge:
                what = "no girder scale s" if edge == hi_s else "every girder scale s"
                fix = "widen s_range or relax the requirement" if edge == hi_s else \
                    "the lightest lies below the range: lower s_range's lower end"
                raise NoDesignError(f"{what} in [{lo_s:g}, {hi_s:g}] meets the requirement at v = {v:g} m/s: the "
                                    f"surrogate's P at s = {edge:g} is {pf * math.exp(logp(edge)):.3g} "
                                    f"{'>' if edge == hi_s else '<='} pf = {pf:g} ({fix})")
            s_new = edge
        else:
            s_new = optimize.brentq(logp, lo_s, hi_s, xtol=1e-7 * s, rtol=1e-12)
        moves.append(abs(s_new / s - 1))
        s = s_new
        if moves[-1] <= rtol:
            break
    U = centre + E
    ok = valid(U)
    w = is_weights(U, centre, ok)
    m, sd = gp.predict(gp.features(s, v, U))
    g = limit_state(s, U, m)
    p, p_sd = estimate(w, g > 0)
    uval = np.where(ok, u_function(g, sd), np.inf)
    return SurrogateRoot(s=s, centre=centre, prob=float(p), sd=float(p_sd), misclassified=misclassified(w, uval, p),
                         U=U, u_values=uval, moves=tuple(moves))
