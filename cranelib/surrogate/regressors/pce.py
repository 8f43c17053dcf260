"""Polynomial chaos expansion of every KL coordinate on the input distribution (chaospy; id ``"pce"``).

The inputs are independent normals ``X_i ~ N(m_i, s_i^2)`` (for the crane: ``m_i`` the paper's mean,
``s_i = 0.1 m_i``); with ``Z_i = (X_i - m_i) / s_i`` the basis is chaospy's orthonormal (probabilists')
Hermite polynomials of total degree <= ``max_degree`` in ``Z``. Each KL coordinate gets its own total
degree, the one of ``1 .. max_degree`` with the smallest leave-one-out error of its least-squares fit
(closed form through the hat matrix), among degrees with at most ``max_terms_ratio * n`` terms.

Why chaospy rather than OpenTURNS: a chaospy expansion is a numpoly polynomial whose exponents and
coefficients are plain integer/float arrays, so a fitted chaos goes into the surrogate's safe ``.npz``
file as arrays (OpenTURNS results are saved through its own study files), and the orthonormal basis on a
given distribution is one call (:func:`chaospy.generate_expansion`). Sobol indices follow from the
coefficients (:meth:`PCERegressor.sobol_indices`), for the KL coordinates or any linear map of them
(the curves).
"""

from __future__ import annotations

import numpy as np

from ..._common.validation import as_2d_finite, as_positive_int, as_real
from .base import Regressor, check_training_data, one_blas_thread

__all__ = ["PCERegressor"]


def _basis(d: int, degree: int):
    """``(exponents (K, d), A (m, K), multi_index (m, d))``: polynomial ``k`` = ``sum_j A[k, j] prod Z**exponents[j]``."""
    import chaospy

    E = chaospy.generate_expansion(degree, chaospy.Iid(chaospy.Normal(0.0, 1.0), d), normed=True)
    exps = np.asarray(E.exponents, dtype=np.int64)
    A = np.ascontiguousarray(np.asarray(E.coefficients, dtype=np.float64).T)
    mi = np.array([exps[np.abs(row) > 0].max(axis=0) for row in A])
    return exps, A, mi


class PCERegressor(Regressor):
    """Least-squares polynomial chaos, one total degree per KL coordinate.

    Parameters
    ----------
    dist_mean, dist_std : array_like, shape (n_in,), optional
        Means and standard deviations of the independent normal inputs (physical units). Default: the
        mean and standard deviation of the training rows (use the true ones where they are known).
    max_degree : int
        Largest total degree tried (>= 1). Default 6.
    max_terms_ratio : float
        A degree is tried only if its number of terms is at most this fraction of the training rows
        (0 < r <= 1). Default 0.5.
    """

    name = "pce"

    def __init__(self, dist_mean=None, dist_std=None, max_degree=6, max_terms_ratio=0.5):
        self.dist_mean = None if dist_mean is None else np.asarray(dist_mean, dtype=np.float64)
        self.dist_std = None if dist_std is None else np.asarray(dist_std, dtype=np.float64)
        if self.dist_std is not None and not np.all(self.dist_std > 0):
            raise ValueError(f"dist_std = {dist_std!r} is invalid; allowed: positive standard deviations")
        self.max_degree = as_positive_int("max_degree", max_degree)
        self.max_terms_ratio = as_real("max_terms_ratio", max_terms_ratio, 0.0, 1.0, lo_open=True)
        self.fitted_ = False

    def fit(self, X, eta, *, seed=None) -> "PCERegressor":
        X, eta = check_training_data(X, eta)
        X = as_2d_finite("X", X)
        eta = as_2d_finite("eta", eta)
        n, d = X.shape
        m = X.mean(axis=0) if self.dist_mean is None else self.dist_mean
        s = X.std(axis=0) if self.dist_std is None else self.dist_std
        if m.shape != (d,) or s.shape != (d,):
            raise ValueError(f"dist_mean/dist_std must have shape ({d},), got {m.shape} and {s.shape}")
        self.dist_mean, self.dist_std = m, s
        self.exponents, self.A, self.multi_index = _basis(d, self.max_degree)
        with one_blas_thread():
            self._fit_degrees(self._phi(X), eta)
        self.fitted_ = True
        return self

    def _fit_degrees(self, Phi, eta):
        n = Phi.shape[0]
        tdeg = self.multi_index.sum(axis=1)
        self.degrees = np.zeros(eta.shape[1], dtype=np.int64)
        self.coefficients = np.zeros((len(self.A), eta.shape[1]))
        self.loo_error = np.full(eta.shape[1], np.inf)
        for deg in range(1, self.max_degree + 1):
            cols = np.flatnonzero(tdeg <= deg)
            if cols.size > self.max_terms_ratio * n:
                break
            Q, R = np.linalg.qr(Phi[:, cols])
            c = np.linalg.solve(R, Q.T @ eta)
            h = np.sum(Q * Q, axis=1)                      # leverages
            loo = np.mean(((eta - Phi[:, cols] @ c) / (1.0 - h)[:, None]) ** 2, axis=0)
            better = loo < self.loo_error
            self.loo_error[better] = loo[better]
            self.degrees[better] = deg
            self.coefficients[:, better] = 0.0
            self.coefficients[np.ix_(cols, np.flatnonzero(better))] = c[:, better]
        if not np.all(self.degrees > 0):
            raise ValueError(f"the training set has {n} rows: too few for a degree-1 chaos in "
                             f"{self.multi_index.shape[1]} inputs with max_terms_ratio = {self.max_terms_ratio}")

    def _phi(self, X):
        Z = (np.asarray(X, dtype=np.float64) - self.dist_mean) / self.dist_std
        mono = np.ones((Z.shape[0], len(self.exponents)))
        for i in range(Z.shape[1]):
            for k in range(1, int(self.exponents[:, i].max()) + 1):
                mono[:, self.exponents[:, i] == k] *= (Z[:, i] ** k)[:, None]
        return mono @ self.A.T

    def predict(self, X) -> np.ndarray:
        self._check_fitted()
        return self._phi(X) @ self.coefficients

    def sobol_indices(self, weights=None):
        """First-order and total Sobol indices from the chaos coefficients.

        Parameters
        ----------
        weights : array_like, shape (p, k), optional
            Outputs ``y = eta @ weights`` (e.g. ``sqrt(lambda_i) phi_i(t)`` for the curves). Default: the KL
            coordinates themselves.

        Returns
        -------
        first, total : ndarray, shape (k, n_in)
            NaN for an output with zero variance.
        """
        self._check_fitted()
        C = self.coefficients if weights is None else self.coefficients @ np.asarray(weights, dtype=np.float64)
        nz = self.multi_index > 0                      # (m, d)
        c2 = C ** 2                                    # (m, k)
        var = c2[nz.any(axis=1)].sum(axis=0)
        only = nz & (nz.sum(axis=1, keepdims=True) == 1)
        with np.errstate(invalid="ignore", divide="ignore"):
            first = (only.T.astype(float) @ c2).T / var[:, None]
            total = (nz.T.astype(float) @ c2).T / var[:, None]
        return first, total

    def to_arrays(self) -> dict:
        self._check_fitted()
        return {"dist_mean": self.dist_mean, "dist_std": self.dist_std, "max_degree": np.array(self.max_degree),
                "max_terms_ratio": np.array(self.max_terms_ratio), "degrees": self.degrees,
                "coefficients": self.coefficients, "loo_error": self.loo_error}

    @classmethod
    def from_arrays(cls, r) -> "PCERegressor":
        m = r.floats("dist_mean", ndim=1)
        try:
            self = cls(m, r.positive("dist_std", m.shape), r.integer("max_degree", 1, 20),
                       float(r.positive("max_terms_ratio", ())))
        except ValueError as exc:
            r.reraise(exc, "invalid PCE settings")
        self.exponents, self.A, self.multi_index = _basis(m.size, self.max_degree)
        self.coefficients = r.floats("coefficients", (len(self.A), None))
        p = self.coefficients.shape[1]
        self.degrees = r.ints("degrees")
        if self.degrees.shape != (p,) or not np.all((self.degrees >= 1) & (self.degrees <= self.max_degree)):
            raise r.fail(f"'reg_degrees' must be {p} degrees in 1..{self.max_degree}")
        self.loo_error = r.floats("loo_error", (p,))
        self.fitted_ = True
        return self
