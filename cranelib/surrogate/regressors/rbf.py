"""Radial basis function interpolation of the KL coordinates (``scipy.interpolate.RBFInterpolator``; id ``"rbf"``).

Inputs are standardized with the training rows (the kernel is isotropic, the inputs have very
different units). Default: thin-plate spline kernel with a degree-1 polynomial tail, exact
interpolation (``smoothing = 0``). The saved file holds the standardized training inputs and
coordinates; loading solves the same interpolation system again (deterministic: same predictions).
"""

from __future__ import annotations

import numpy as np

from ..._common.validation import as_2d_finite, as_real
from .base import Regressor, check_training_data, standardize_fit

__all__ = ["RBFRegressor"]

KERNELS = ("thin_plate_spline", "cubic", "quintic", "linear", "multiquadric", "inverse_multiquadric",
           "inverse_quadratic", "gaussian")


class RBFRegressor(Regressor):
    """``scipy.interpolate.RBFInterpolator`` on standardized inputs.

    Parameters
    ----------
    kernel : str
        One of :data:`KERNELS`. Default ``"thin_plate_spline"``.
    epsilon : float
        Shape parameter (> 0; used by the kernels that are not scale-free). Default 1.0.
    smoothing : float
        Smoothing (>= 0; 0 interpolates). Default 0.
    degree : int
        Degree of the polynomial tail (-1 for none). Default 1.
    """

    name = "rbf"

    def __init__(self, kernel="thin_plate_spline", epsilon=1.0, smoothing=0.0, degree=1):
        if kernel not in KERNELS:
            raise ValueError(f"kernel = {kernel!r} is invalid; allowed: {', '.join(map(repr, KERNELS))}")
        self.kernel = kernel
        self.epsilon = as_real("epsilon", epsilon, 0.0, None, lo_open=True)
        self.smoothing = as_real("smoothing", smoothing, 0.0, None)
        if isinstance(degree, bool) or int(degree) != degree or degree < -1:
            raise ValueError(f"degree = {degree!r} is invalid; allowed: an integer >= -1")
        self.degree = int(degree)
        self.fitted_ = False

    def fit(self, X, eta, *, seed=None) -> "RBFRegressor":
        X, eta = check_training_data(X, eta)
        X = as_2d_finite("X", X)
        eta = as_2d_finite("eta", eta)
        self.x_mean, self.x_std = standardize_fit(X, "X")
        self.Z_train = (X - self.x_mean) / self.x_std
        self.Y_train = eta.copy()
        self._build()
        return self

    def _build(self):
        from scipy.interpolate import RBFInterpolator

        self._rbf = RBFInterpolator(self.Z_train, self.Y_train, kernel=self.kernel, epsilon=self.epsilon,
                                    smoothing=self.smoothing, degree=self.degree)
        self.fitted_ = True

    def predict(self, X) -> np.ndarray:
        self._check_fitted()
        return self._rbf((np.asarray(X, dtype=np.float64) - self.x_mean) / self.x_std)

    def to_arrays(self) -> dict:
        self._check_fitted()
        return {"kernel": np.array(self.kernel), "epsilon": np.array(self.epsilon),
                "smoothing": np.array(self.smoothing), "degree": np.array(self.degree), "x_mean": self.x_mean,
                "x_std": self.x_std, "Z_train": self.Z_train, "Y_train": self.Y_train}

    @classmethod
    def from_arrays(cls, r) -> "RBFRegressor":
        try:
            self = cls(r.text("kernel", KERNELS), float(r.positive("epsilon", ())),
                       float(r.floats("smoothing", ())), r.integer("degree", -1, 10))
        except ValueError as exc:
            r.reraise(exc, "invalid RBF settings")
        Z = r.floats("Z_train", ndim=2)
        self.Z_train = Z
        self.Y_train = r.floats("Y_train", (Z.shape[0], None))
        self.x_mean = r.floats("x_mean", (Z.shape[1],))
        self.x_std = r.positive("x_std", (Z.shape[1],))
        try:
            self._build()
        except (ValueError, np.linalg.LinAlgError) as exc:
            raise r.fail(f"RBF system cannot be solved ({exc})") from None
        return self
