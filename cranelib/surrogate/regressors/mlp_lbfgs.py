"""The paper's network trained by L-BFGS on standardized data (id ``"mlp-lbfgs"``).

The same :class:`cranelib.nn.network.MLP` (default 5 → (10, 10, 10, 10) → p, sigmoid) as the paper's regressor,
but set up as a scikit-learn ``MLPRegressor(solver="lbfgs")`` user would: inputs and KL coordinates
standardized with the training rows, all rows used for training (no validation split), the mean squared
error plus a small L2 penalty ``alpha * |theta|² / (2 n)`` minimized by ``scipy.optimize.minimize``
(L-BFGS-B, gradients by torch on one thread) for at most ``max_iter`` iterations; ``restarts``
independent initial weights (Nguyen–Widrow for inputs in ``[-2, 2]``), the lowest final loss kept.
"""

from __future__ import annotations

import numpy as np

from ..._common.validation import as_positive_int, as_real
from ...nn.network import MLP
from .base import Regressor, check_training_data, standardized_pair

__all__ = ["MLPLBFGSRegressor"]


def _minimize(net: MLP, theta0, Z, Y, alpha, max_iter):
    import scipy.optimize
    import torch

    n_threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        Zt, Yt = torch.from_numpy(Z), torch.from_numpy(Y)
        n = Z.shape[0]

        def f(theta):
            th = torch.from_numpy(theta).requires_grad_(True)
            r = net.forward(th, Zt) - Yt
            loss = torch.mean(r * r) + alpha * torch.sum(th * th) / (2.0 * n)
            (g,) = torch.autograd.grad(loss, th)
            return float(loss.detach()), g.numpy().copy()

        res = scipy.optimize.minimize(f, theta0, jac=True, method="L-BFGS-B",
                                      options={"maxiter": int(max_iter), "maxfun": 2 * int(max_iter),
                                               "ftol": 1e-15, "gtol": 1e-12})
    finally:
        torch.set_num_threads(n_threads)
    return res


class MLPLBFGSRegressor(Regressor):
    """MLP trained by L-BFGS on standardized inputs and targets.

    Parameters
    ----------
    hidden : tuple of int
        Hidden-layer widths. Default the paper's ``(10, 10, 10, 10)``.
    activation : {"sigmoid", "tanh"}
    max_iter : int
        L-BFGS iterations per start (>= 1). Default 2000.
    alpha : float
        L2 penalty (>= 0). Default 1e-5.
    restarts : int
        Independent initial weights (>= 1). Default 1.
    """

    name = "mlp-lbfgs"

    def __init__(self, hidden=(10, 10, 10, 10), activation="sigmoid", max_iter=2000, alpha=1e-5, restarts=1):
        self.hidden = tuple(int(h) for h in hidden)
        self.activation = activation
        MLP(n_in=1, n_out=1, hidden=self.hidden, activation=activation)  # validates hidden / activation
        self.max_iter = as_positive_int("max_iter", max_iter)
        self.alpha = as_real("alpha", alpha, 0.0, None)
        self.restarts = as_positive_int("restarts", restarts)
        self.fitted_ = False

    def fit(self, X, eta, *, seed=None) -> "MLPLBFGSRegressor":
        X, eta = check_training_data(X, eta)
        Z, Y = standardized_pair(self, X, eta)
        X = np.asarray(X, dtype=np.float64)
        self.net = MLP(n_in=X.shape[1], n_out=eta.shape[1], hidden=self.hidden, activation=self.activation)
        best = None
        for k, ss in enumerate(np.random.SeedSequence(seed).spawn(self.restarts)):
            theta0 = self.net.init_params(np.random.default_rng(ss), input_range=(-2.0, 2.0))
            res = _minimize(self.net, theta0, Z, Y, self.alpha, self.max_iter)
            if best is None or res.fun < best.fun:
                best, self.restart_index = res, k
        self.theta = np.asarray(best.x, dtype=np.float64)
        self.final_loss = float(best.fun)
        self.n_iter = int(best.nit)
        self.fitted_ = True
        return self

    def predict(self, X) -> np.ndarray:
        self._check_fitted()
        Z = (np.asarray(X, dtype=np.float64) - self.x_mean) / self.x_std
        return self.net.forward_numpy(self.theta, Z) * self.y_std + self.y_mean

    def network_parts(self) -> dict:
        """The network between the standardization maps (see :meth:`Regressor.network_parts`)."""
        self._check_fitted()
        layers = [(W.copy(), b.copy()) for W, b in self.net.unflatten(self.theta)]
        return {"activation": self.activation, "layers": layers,
                "x_shift": self.x_mean.copy(), "x_scale": self.x_std.copy(), "y_shift": self.y_mean.copy(),
                "y_scale": self.y_std.copy()}

    def to_arrays(self) -> dict:
        self._check_fitted()
        return {"hidden": np.array(self.hidden, dtype=np.int64), "activation": np.array(self.activation),
                "max_iter": np.array(self.max_iter), "alpha": np.array(self.alpha),
                "restarts": np.array(self.restarts), "theta": self.theta, "x_mean": self.x_mean,
                "x_std": self.x_std, "y_mean": self.y_mean, "y_std": self.y_std}

    @classmethod
    def from_arrays(cls, r) -> "MLPLBFGSRegressor":
        try:
            self = cls(tuple(r.ints("hidden")), r.text("activation", ("sigmoid", "tanh")),
                       r.integer("max_iter", 1), float(r.floats("alpha", ())), r.integer("restarts", 1))
        except ValueError as exc:
            r.reraise(exc, "invalid MLP settings")
        self.x_mean = r.floats("x_mean", ndim=1)
        self.x_std = r.positive("x_std", self.x_mean.shape)
        self.y_mean = r.floats("y_mean", ndim=1)
        self.y_std = r.positive("y_std", self.y_mean.shape)
        self.net = MLP(n_in=self.x_mean.size, n_out=self.y_mean.size, hidden=self.hidden, activation=self.activation)
        self.theta = r.floats("theta", (self.net.n_params,))
        self.fitted_ = True
        return self
