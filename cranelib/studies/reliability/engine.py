"""The active-learning engine of the reliability studies (AK-IS: Echard, Gayton & Lemaire 2011; Echard et al. 2013).

Written once, used by the ``"active"`` method of :func:`cranelib.studies.reliability.reliability` (a GP of
``log u_max`` over the five standard normals) and by :mod:`cranelib.studies.design` (a GP of ``log(u_max /
u_static)`` over the girder scale, the speed and the five standard normals):

- :func:`start_points`: a space-filling start, a unit-cube design mapped to the normal space out to a radius;
- :class:`TrendGP`: a Gaussian process (scikit-learn, Matérn 5/2 with white noise) on top of a least-squares
  linear trend;
- :func:`is_weights`, :func:`is_population`: importance sampling from ``Normal(centre, I)`` in the standard
  normal space, zero weight where a physical input would not be positive;
- :func:`estimate`: the importance-sampling estimate and its standard deviation;
- :func:`u_function`, :func:`misclassified`: the U learning function ``|g| / std`` and the expected share of the
  estimate carried by population points on the wrong side of the limit; :func:`interval`: the two together;
- :func:`pick`: the points of smallest U, a little apart from each other (where the solver runs next);
- :func:`design_point`: FORM on a limit-state function, the point of least norm on ``g(u) = 0`` (scipy SLSQP).
"""

from __future__ import annotations

import math
import warnings

import numpy as np
from scipy import optimize
from scipy.stats import norm

from ..._common.validation import require

__all__ = ["start_points", "TrendGP", "is_weights", "is_population", "estimate", "u_function", "misclassified",
           "interval", "pick", "design_point"]


def start_points(H, radius: float = 4.5) -> np.ndarray:
    """Points of a unit-cube design ``H`` (e.g. a Latin hypercube) in the standard normal space, each coordinate
    mapped through the normal quantile of the range that keeps it within ``radius``."""
    return norm.ppf(0.5 + (H - 0.5) * (1 - 2 * norm.sf(radius)))


class TrendGP:
    """A GP of a response over feature rows ``F``: a least-squares linear trend plus a Matérn 5/2 GP of the residual.

    Parameters
    ----------
    seed : int
        Seed of the GP optimizer's restarts.
    scale_here : bool
        False: scikit-learn normalises the residual (``normalize_y=True``); True: it is normalised here, so that
        :meth:`predict` with ``std=False`` can skip scikit-learn's variance (the design study's many mean-only
        calls). The two give the same mean; their standard deviations differ in the last bit.
    purpose : str
        What needs scikit-learn, named by the one-line error when the ``[surrogates]`` extra is missing.
    """

    def __init__(self, seed=0, *, scale_here: bool = False, purpose: str = "method='active'"):
        self.seed, self.scale_here, self.purpose = seed, bool(scale_here), purpose
        self.r_mean, self.r_std = 0.0, 1.0

    def fit(self, F, y) -> "TrendGP":
        """Fit the trend and the GP to the rows ``F`` (n, d) and the responses ``y`` (n,)."""
        sk = require("sklearn.gaussian_process", "surrogates", self.purpose)
        kernels = require("sklearn.gaussian_process.kernels", "surrogates", self.purpose)
        A = np.column_stack([np.ones(len(F)), F])
        self.coef = np.linalg.lstsq(A, y, rcond=None)[0]
        kernel = (kernels.ConstantKernel(1.0, (1e-6, 1e4))
                  * kernels.Matern(np.full(F.shape[1], 3.0), (1e-1, 1e3), nu=2.5)
                  + kernels.WhiteKernel(1e-10, (1e-14, 1e-5)))
        r = y - A @ self.coef
        if self.scale_here:
            self.r_mean, self.r_std = float(r.mean()), float(r.std()) or 1.0
            r = (r - self.r_mean) / self.r_std
        self.gp = sk.GaussianProcessRegressor(kernel, normalize_y=not self.scale_here, n_restarts_optimizer=1,
                                              random_state=self.seed)
        with warnings.catch_warnings():  # a length scale at its bound means a nearly linear input: the trend has it
            warnings.simplefilter("ignore", category=require("sklearn.exceptions", "surrogates", "").ConvergenceWarning)
            self.gp.fit(F, r)
        return self

    def predict(self, F, std: bool = True, chunk: int = 50_000):
        """The mean at the rows ``F`` (and its standard deviation, at least 1e-12, with ``std``), in chunks."""
        F = np.atleast_2d(F)
        m = np.empty(len(F))
        s = np.empty(len(F)) if std else None
        for a in range(0, len(F), chunk):
            Fa = F[a:a + chunk]
            if std:
                mm, ss = self.gp.predict(Fa, return_std=True)
                s[a:a + chunk] = ss * self.r_std if self.scale_here else ss
            elif self.scale_here:  # the posterior mean alone: sklearn's predict also solves for the variance
                mm = self.gp.kernel_(Fa, self.gp.X_train_) @ self.gp.alpha_
            else:
                mm = self.gp.predict(Fa)
            if self.scale_here:  # (the sums in this order: the numbers of the studies, bit for bit)
                m[a:a + chunk] = self.r_mean + self.r_std * mm + self.coef[0] + Fa @ self.coef[1:]
            else:
                m[a:a + chunk] = mm + self.coef[0] + Fa @ self.coef[1:]
        return (m, np.maximum(s, 1e-12)) if std else m

    def mean(self, u) -> float:
        """The mean at one row ``u``."""
        return float(self.predict(u[None])[0][0])


def is_weights(U, centre, valid):
    """Importance weights ``phi(u) / phi(u - centre)`` of the rows of ``U`` drawn from ``Normal(centre, I)``,
    zero where ``valid`` is False (a non-positive physical input)."""
    logw = -np.asarray(U) @ centre + 0.5 * centre @ centre
    return np.where(valid, np.exp(logw), 0.0)


def is_population(rng, centre, n: int, valid):
    """``n`` points of ``Normal(centre, I)`` drawn from ``rng`` and their :func:`is_weights` (``valid(U)`` says
    which rows have physical inputs)."""
    U = centre + rng.standard_normal((n, centre.size))
    return U, is_weights(U, centre, valid(U))


def estimate(w, fail):
    """The importance-sampling estimate ``mean(w 1[fail])`` and the standard deviation of the estimator."""
    y = w * fail
    return y.mean(), y.std(ddof=1) / math.sqrt(y.size)


def u_function(g, sd):
    """The U learning function ``|g| / sd``: how many standard deviations the predicted limit state ``g`` is from
    its sign change."""
    return np.abs(g) / sd


def misclassified(w, u, p) -> float:
    """The expected misclassified share of the estimate ``p``: ``sum(w Phi(-U)) / n / p`` (inf where ``p = 0``)."""
    return float(np.sum(w * norm.sf(u)) / w.size / p) if p > 0 else math.inf


def interval(p, sd, mis, z):
    """``(lo, hi)`` of AK-IS: the estimate ``p`` -+ (``z`` sampling standard deviations ``sd`` + the expected
    misclassified share ``mis`` of ``p``), ``lo`` at least 0."""
    half = z * sd + mis * p
    return max(0.0, float(p - half)), float(p + half)


def pick(P, u, batch: int, spacing: float = 0.1) -> list:
    """Indices of ``batch`` rows of ``P`` with the smallest ``u`` (among the ``50 batch`` smallest), each more than
    ``spacing`` from those already picked."""
    out = []
    for i in np.argsort(u)[: 50 * batch]:
        if all(np.linalg.norm(P[i] - P[j]) > spacing for j in out):
            out.append(i)
        if len(out) == batch:
            break
    return out


def design_point(g, start, *, jac=None, bounds=None):
    """FORM: the point of least norm with ``g(u) = 0`` (scipy SLSQP from ``start``; ``jac`` the constraint's
    gradient, by SLSQP's differences where None; ``bounds`` per coordinate), or None where SLSQP fails or stops
    more than 1e-4 off the limit state."""
    con = {"type": "eq", "fun": g}
    if jac is not None:
        con["jac"] = jac
    res = optimize.minimize(lambda u: 0.5 * u @ u, start, jac=lambda u: u, method="SLSQP", bounds=bounds,
                            constraints=[con], options={"maxiter": 200, "ftol": 1e-10})
    if not res.success or abs(g(res.x)) > 1e-4:
        return None
    return res.x
