"""Gaussian process per KL coordinate (scikit-learn ``GaussianProcessRegressor``; id ``"gp"``).

Inputs are standardized with the training rows; each KL coordinate is standardized and gets its own
GP with an anisotropic kernel ``C * Matern(length_scale = one per input, nu) + White``. The
hyper-parameters maximize the log marginal likelihood (L-BFGS-B, ``n_restarts_optimizer`` extra
starts drawn from the bounds). Bounds: signal variance ``1e-2 .. 1e4``, length scales ``length_scale_bounds``
(standardized input units), noise ``noise_bounds``. A length scale at its lower bound means the mode
is fitted as noise; :attr:`GPRegressor.at_bound` lists them.

Starts (``start``): ``"default"`` optimizes every coordinate from scikit-learn's start (all
hyper-parameters 1, the noise 1e-5) plus ``n_restarts_optimizer`` random starts; ``"shared"`` first fits one
kernel shared by all coordinates (the summed log marginal likelihood of the standardized coordinates, one
Cholesky factor per step for all of them, with the ``n_restarts_optimizer`` extra starts), then refines
each coordinate's own kernel from it, a single L-BFGS-B start of at most ``max_iter`` iterations: each
coordinate's likelihood is at least that of the shared kernel, and the refinements start close to their
optimum, so the fit costs about two optimizations instead of ``p x (1 + n_restarts_optimizer)``.

Predictions use the posterior mean ``k(x, X) @ alpha`` with the fitted kernel rebuilt from its
log-hyper-parameters, so a saved and re-loaded regressor predicts bit-identically.
"""

from __future__ import annotations

import warnings

import numpy as np

from ..._validation import as_positive_int
from .base import Regressor, check_training_data, one_blas_thread, standardized_pair

__all__ = ["GPRegressor"]

_AMPLITUDE_BOUNDS = (1e-2, 1e4)  # signal variance, standardized target units
_NUS = (0.5, 1.5, 2.5, np.inf)  # saved as their index (key reg_nu_code)
_STARTS = ("default", "shared")  # saved as their index (key reg_start_code; absent in older files: "default")


def _kernel(d, nu, ls_bounds, noise_bounds):
    from sklearn.gaussian_process.kernels import ConstantKernel, Matern, WhiteKernel

    return (ConstantKernel(1.0, _AMPLITUDE_BOUNDS) * Matern(length_scale=np.ones(d), length_scale_bounds=ls_bounds, nu=nu)
            + WhiteKernel(1e-5, noise_bounds))


def _fit_kernel(kernel, Z, y, restarts, seed, max_iter):
    """scikit-learn's fit of ``kernel``'s hyper-parameters to ``(Z, y)`` (``y`` of shape (n,) or (n, k): one kernel
    for the k targets), from the kernel's own start plus ``restarts`` random ones; returns ``(fitted kernel,
    every start converged)``."""
    import scipy.optimize
    from sklearn.exceptions import ConvergenceWarning
    from sklearn.gaussian_process import GaussianProcessRegressor

    status = []

    def optimizer(obj_func, initial_theta, bounds):
        res = scipy.optimize.minimize(obj_func, initial_theta, method="L-BFGS-B", jac=True, bounds=bounds,
                                      options={"maxiter": max_iter})
        status.append(res.success)
        return res.x, res.fun

    gp = GaussianProcessRegressor(kernel, optimizer=optimizer, normalize_y=False, n_restarts_optimizer=restarts,
                                  random_state=seed)
    with warnings.catch_warnings(), one_blas_thread():
        warnings.simplefilter("ignore", ConvergenceWarning)  # bounds reached: reported by at_bound
        gp.fit(Z, y)
    return gp.kernel_, all(status)


class GPRegressor(Regressor):
    """One scikit-learn GP per KL coordinate.

    Parameters
    ----------
    nu : {0.5, 1.5, 2.5, inf}
        Matérn smoothness (``inf``: squared exponential). Default 2.5.
    n_restarts_optimizer : int
        Extra optimizer starts per coordinate (>= 0). Default 1.
    length_scale_bounds : (float, float)
        Bounds of every length scale, standardized input units. Default ``(1e-2, 1e3)``.
    noise_bounds : (float, float)
        Bounds of the white-noise variance (standardized target units). Default ``(1e-8, 1e-1)``.
    max_iter : int
        L-BFGS-B iterations per optimizer start (>= 1). Default 200; :attr:`not_converged` lists the
        coordinates where a start stopped before converging.
    hyper_rows : int, optional
        Fit the hyper-parameters on this many training rows (a seeded random subset; >= 10), then
        condition the GP on every row with them: the marginal likelihood costs ``O(n³)`` per optimizer
        step. Default None: all rows.
    start : {"default", "shared"}
        Where each coordinate's optimizer starts (see the module docstring). Default ``"default"``
        (files written before this option load with it).
    """

    name = "gp"

    def __init__(self, nu=2.5, n_restarts_optimizer=1, length_scale_bounds=(1e-2, 1e3), noise_bounds=(1e-8, 1e-1),
                 max_iter=200, hyper_rows=None, start="default"):
        if nu not in (0.5, 1.5, 2.5, np.inf):
            raise ValueError(f"nu = {nu!r} is invalid; allowed: 0.5, 1.5, 2.5, inf")
        self.nu = float(nu)
        self.n_restarts_optimizer = as_positive_int("n_restarts_optimizer", n_restarts_optimizer, minimum=0)
        self.length_scale_bounds = tuple(float(b) for b in length_scale_bounds)
        self.noise_bounds = tuple(float(b) for b in noise_bounds)
        for nm, (lo, hi) in (("length_scale_bounds", self.length_scale_bounds), ("noise_bounds", self.noise_bounds)):
            if not 0 < lo < hi < np.inf:
                raise ValueError(f"{nm} = ({lo}, {hi}) is invalid; allowed: 0 < low < high < inf")
        self.max_iter = as_positive_int("max_iter", max_iter)
        self.hyper_rows = None if hyper_rows is None else as_positive_int("hyper_rows", hyper_rows, minimum=10)
        if start not in _STARTS:
            raise ValueError(f"start = {start!r} is invalid; allowed: {', '.join(map(repr, _STARTS))}")
        self.start = start
        self.fitted_ = False

    def fit(self, X, eta, *, seed=None) -> "GPRegressor":
        import scipy.linalg

        X, eta = check_training_data(X, eta)
        Z, Y = standardized_pair(self, X, eta)
        X = np.asarray(X, dtype=np.float64)
        ss_rows, ss_opt = np.random.SeedSequence(seed).spawn(2)
        rngs = ss_opt.generate_state(eta.shape[1])
        n = X.shape[0]
        sub = (np.arange(n) if self.hyper_rows is None or self.hyper_rows >= n
               else np.sort(np.random.default_rng(ss_rows).choice(n, self.hyper_rows, replace=False)))
        thetas, alphas = [], []
        self.not_converged = []   # coordinates whose optimizer warned (a bound reached or no convergence)
        kernel0 = _kernel(X.shape[1], self.nu, self.length_scale_bounds, self.noise_bounds)
        restarts = self.n_restarts_optimizer
        if self.start == "shared":  # one kernel for all coordinates, the start of each coordinate's own
            kernel0, ok = _fit_kernel(kernel0, Z[sub], Y[sub], restarts, int(rngs[0]), self.max_iter)
            self.shared_converged = ok
            restarts = 0
        for j in range(eta.shape[1]):
            kern, ok = _fit_kernel(kernel0, Z[sub], Y[sub, j], restarts, int(rngs[j]), self.max_iter)
            if not ok:
                self.not_converged.append(j)
            thetas.append(kern.theta)
            with one_blas_thread():  # condition on every row with the fitted hyper-parameters (white noise on the diagonal)
                alphas.append(scipy.linalg.cho_solve(scipy.linalg.cho_factor(kern(Z), lower=True), Y[:, j]))
        self.Z_train = Z
        self.thetas = np.array(thetas)
        self.alpha = np.array(alphas).T
        self.fitted_ = True
        self._build()
        return self

    def _build(self):
        base = _kernel(self.Z_train.shape[1], self.nu, self.length_scale_bounds, self.noise_bounds)
        # the posterior mean uses the signal part only (k1 = C * Matern); the white term is 0 off the diagonal
        self._kernels = [base.clone_with_theta(th).k1 for th in self.thetas]

    @property
    def length_scales(self) -> np.ndarray:
        """Fitted length scales, shape ``(p, n_in)`` (standardized input units)."""
        return np.exp(self.thetas[:, 1:-1])

    @property
    def at_bound(self) -> np.ndarray:
        """``(p, n_in)`` bool: length scale within 1 % of its lower bound."""
        return self.length_scales <= 1.01 * self.length_scale_bounds[0]

    def predict(self, X) -> np.ndarray:
        self._check_fitted()
        Z = (np.asarray(X, dtype=np.float64) - self.x_mean) / self.x_std
        Y = np.column_stack([k(Z, self.Z_train) @ self.alpha[:, j] for j, k in enumerate(self._kernels)])
        return Y * self.y_std + self.y_mean

    def to_arrays(self) -> dict:
        self._check_fitted()
        return {"nu_code": np.array(_NUS.index(self.nu)), "n_restarts_optimizer": np.array(self.n_restarts_optimizer),
                "max_iter": np.array(self.max_iter), "hyper_rows": np.array(self.hyper_rows or 0),
                "start_code": np.array(_STARTS.index(self.start)),
                "length_scale_bounds": np.array(self.length_scale_bounds),
                "noise_bounds": np.array(self.noise_bounds), "x_mean": self.x_mean, "x_std": self.x_std,
                "y_mean": self.y_mean, "y_std": self.y_std, "Z_train": self.Z_train, "thetas": self.thetas,
                "alpha": self.alpha}

    @classmethod
    def from_arrays(cls, r) -> "GPRegressor":
        nu = _NUS[r.integer("nu_code", 0, len(_NUS) - 1)]
        try:
            self = cls(nu=nu, n_restarts_optimizer=r.integer("n_restarts_optimizer", 0),
                       length_scale_bounds=tuple(r.positive("length_scale_bounds", (2,))),
                       noise_bounds=tuple(r.positive("noise_bounds", (2,))), max_iter=r.integer("max_iter", 1),
                       hyper_rows=r.integer("hyper_rows", 0) or None,
                       start=_STARTS[r.integer("start_code", 0, len(_STARTS) - 1)] if r.has("start_code") else "default")
        except ValueError as exc:
            r.reraise(exc, "invalid GP settings")
        Z = r.floats("Z_train", ndim=2)
        n, d = Z.shape
        self.x_mean = r.floats("x_mean", (d,))
        self.x_std = r.positive("x_std", (d,))
        p = r.floats("y_mean", ndim=1).size
        self.y_mean = r.floats("y_mean", (p,))
        self.y_std = r.positive("y_std", (p,))
        self.thetas = r.floats("thetas", (p, d + 2))
        self.alpha = r.floats("alpha", (n, p))
        self.Z_train = Z
        self.fitted_ = True
        self._build()
        return self
