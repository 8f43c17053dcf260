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
log-hyper-parameters, so a saved and re-loaded regressor predicts bit-identically. :meth:`GPRegressor.predict_std`
gives the posterior standard deviation of each coordinate (of a new observation: the white-noise variance
included), from the Cholesky factor of the training kernel matrix, computed from the same stored arrays on
first use (not stored: ``p n²`` numbers), so that it too is bit-identical after a reload.
"""

from __future__ import annotations

import warnings

import numpy as np

from ..._common.validation import as_positive_int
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


class _Likelihood:
    """Negative log marginal likelihood of ``C * Matern(nu, one length scale per input) + White`` and its
    gradient in the log-hyper-parameters ``theta = [log C, log l_1..l_d, log noise]`` (scikit-learn's order and
    bounds), for targets ``Y`` of shape (n, k) sharing the kernel (the k likelihoods summed). The same
    function as scikit-learn's ``log_marginal_likelihood`` (with its ``alpha = 1e-10`` jitter), computed from
    the squared input differences once per fit and one ``n x n`` gradient weight per step instead of an
    ``n x n x (d + 2)`` kernel-gradient tensor: many times faster."""

    def __init__(self, Z, Y, nu):
        n, d = Z.shape
        self.D = ((Z[:, None, :] - Z[None, :, :]) ** 2).reshape(n * n, d)  # squared differences, one row per pair
        self.Y = Y.reshape(Y.shape[0], -1)
        self.nu = nu
        self.n, self.k = self.Y.shape

    def _shape(self, r):
        """``f(r)`` and ``g(r) = -f'(r) / r`` of the Matérn correlation (``g = 0`` at ``r = 0`` for nu = 0.5)."""
        nu = self.nu
        if nu == 0.5:
            e = np.exp(-r)
            with np.errstate(divide="ignore", invalid="ignore"):
                g = np.where(r > 0, e / r, 0.0)
            return e, g
        if nu == 1.5:
            e = np.exp(-np.sqrt(3.0) * r)
            return (1.0 + np.sqrt(3.0) * r) * e, 3.0 * e
        if nu == 2.5:
            e = np.exp(-np.sqrt(5.0) * r)
            return (1.0 + np.sqrt(5.0) * r + 5.0 / 3.0 * r * r) * e, 5.0 / 3.0 * (1.0 + np.sqrt(5.0) * r) * e
        e = np.exp(-0.5 * r * r)
        return e, e

    def __call__(self, theta):
        """``(-log marginal likelihood, its gradient)`` at ``theta``; ``(inf, 0)`` where K is not positive definite."""
        import scipy.linalg
        import scipy.linalg.lapack

        c, ls2, noise = np.exp(theta[0]), np.exp(2.0 * theta[1:-1]), np.exp(theta[-1])
        n = self.n
        r = np.sqrt(self.D @ (1.0 / ls2)).reshape(n, n)
        f, g = self._shape(r)
        K = c * f
        K.flat[::n + 1] += noise + 1e-10
        L, info = scipy.linalg.lapack.dpotrf(K, lower=1, clean=1)
        if info != 0:
            return np.inf, np.zeros_like(theta)
        alpha = scipy.linalg.cho_solve((L, True), self.Y)
        lml = (-0.5 * np.einsum("ik,ik->", self.Y, alpha) - self.k * np.log(np.diag(L)).sum()
               - 0.5 * n * self.k * np.log(2.0 * np.pi))
        Kinv, info = scipy.linalg.lapack.dpotri(L, lower=1)  # lower triangle of K^-1
        Kinv = np.tril(Kinv) + np.tril(Kinv, -1).T
        W = alpha @ alpha.T
        W -= self.k * Kinv
        grad = np.empty_like(theta)
        grad[0] = 0.5 * c * np.einsum("ij,ij->", W, f)
        grad[1:-1] = 0.5 * c * ((W * g).reshape(-1) @ self.D) / ls2
        grad[-1] = 0.5 * noise * np.trace(W)
        return -lml, -grad


def _fit_theta(lik, theta0, bounds, restarts, rng, max_iter):
    """L-BFGS-B on ``lik`` from ``theta0`` and ``restarts`` starts drawn uniformly in the log-bounds; the best
    ``(theta, every start converged)``."""
    import scipy.optimize

    starts = [np.asarray(theta0, dtype=np.float64)] + [rng.uniform(bounds[:, 0], bounds[:, 1]) for _ in range(restarts)]
    best, ok = None, True
    for th in starts:
        res = scipy.optimize.minimize(lik, th, method="L-BFGS-B", jac=True, bounds=bounds,
                                      options={"maxiter": max_iter})
        ok &= bool(res.success)
        if best is None or res.fun < best.fun:
            best = res
    return best.x, ok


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
    start : {"shared", "default"}
        Where each coordinate's optimizer starts (see the module docstring). Default ``"shared"`` (issue 21:
        at 950 curves and 300 hyper rows the same held-out R² as ``"default"`` to 1e-8, several times faster);
        files written before this option load with ``"default"``, the start they were fitted with.
    """

    name = "gp"

    def __init__(self, nu=2.5, n_restarts_optimizer=1, length_scale_bounds=(1e-2, 1e3), noise_bounds=(1e-8, 1e-1),
                 max_iter=200, hyper_rows=None, start="shared"):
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
        if self.start == "shared":
            thetas, ok_all = self._shared_thetas(kernel0, Z[sub], Y[sub], rngs)
        for j in range(eta.shape[1]):
            if self.start == "shared":
                kern, ok = kernel0.clone_with_theta(thetas[j]), ok_all[j]
            else:
                kern, ok = _fit_kernel(kernel0, Z[sub], Y[sub, j], self.n_restarts_optimizer, int(rngs[j]), self.max_iter)
                thetas.append(kern.theta)
            if not ok:
                self.not_converged.append(j)
            with one_blas_thread():  # condition on every row with the fitted hyper-parameters (white noise on the diagonal)
                alphas.append(scipy.linalg.cho_solve(scipy.linalg.cho_factor(kern(Z), lower=True), Y[:, j]))
        self.Z_train = Z
        self.thetas = np.array(thetas)
        self.alpha = np.array(alphas).T
        self.fitted_ = True
        self._factors = {}
        self._build()
        return self

    def _shared_thetas(self, kernel0, Z, Y, rngs):
        """start="shared": one kernel for all coordinates (``n_restarts_optimizer`` extra starts), then each
        coordinate's own from it (one start); returns (thetas, converged per coordinate)."""
        bounds = kernel0.bounds
        with one_blas_thread():
            shared, ok0 = _fit_theta(_Likelihood(Z, Y, self.nu), kernel0.theta, bounds, self.n_restarts_optimizer,
                                     np.random.default_rng(int(rngs[0])), self.max_iter)
            self.shared_theta = shared
            out = [_fit_theta(_Likelihood(Z, Y[:, j], self.nu), shared, bounds, 0, None, self.max_iter)
                   for j in range(Y.shape[1])]
        return [th for th, _ in out], [ok0 and ok for _, ok in out]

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

    def predict_std(self, X, chunk: int = 4096) -> np.ndarray:
        """Posterior standard deviation of each KL coordinate at ``X``, shape ``(n, p)`` (units of ``eta``):
        ``y_std sqrt(c + noise - k(x, X) K⁻¹ k(X, x))`` per coordinate, ``K`` the training kernel matrix with its
        white-noise diagonal, ``c`` the signal variance. The coordinates' GPs are independent: their joint
        posterior has no correlations. The variance is at least ``noise`` (as it is exactly; the subtraction
        loses digits where the posterior is that sure). Rows are done ``chunk`` at a time (memory
        ``chunk x n_train``); the ``p`` Cholesky factors are kept after the first call (``p n_train²`` floats)."""
        import scipy.linalg

        self._check_fitted()
        Z = (np.asarray(X, dtype=np.float64) - self.x_mean) / self.x_std
        out = np.empty((Z.shape[0], self.thetas.shape[0]))
        with one_blas_thread():
            for j, k in enumerate(self._kernels):
                L = self._factor(j)
                noise = np.exp(self.thetas[j, -1])
                prior = np.exp(self.thetas[j, 0]) + noise
                for a in range(0, Z.shape[0], chunk):
                    v = scipy.linalg.solve_triangular(L, k(self.Z_train, Z[a:a + chunk]), lower=True, check_finite=False)
                    out[a:a + chunk, j] = np.sqrt(np.maximum(prior - np.einsum("ij,ij->j", v, v), noise))
        return out * self.y_std

    def _factor(self, j):
        """Lower Cholesky factor of coordinate ``j``'s training kernel matrix (white noise on the diagonal), cached."""
        import scipy.linalg

        cache = self.__dict__.setdefault("_factors", {})
        if j not in cache:
            kern = _kernel(self.Z_train.shape[1], self.nu, self.length_scale_bounds,
                           self.noise_bounds).clone_with_theta(self.thetas[j])
            with one_blas_thread():
                cache[j] = scipy.linalg.cholesky(kern(self.Z_train), lower=True)
        return cache[j]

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
