"""The paper's network trained by our faster Levenberg–Marquardt (id ``"lm-mlp-fast"``, the default).

The same network as the paper's regressor (5 → (10, 10, 10, 10) → p, sigmoid hidden units), trained
by :func:`cranelib.nn.train_lm_fast` and set up for the quantity the surrogate is judged by, the
error of the reconstructed curves:

* inputs standardized with the training rows (mean 0, standard deviation 1);
* targets ``y_j = (eta_j - mean_j) / s_j`` with ``s_j = std_j * sqrt(lambda_1 / lambda_j)`` when the KL
  eigenvalues are given (``Surrogate.fit`` gives them): the network's squared error is then, up to one
  constant factor, the squared error of the reconstructed curves, because a unit error in coordinate
  ``j`` moves the curve by ``sqrt(lambda_j)`` (Eq. 13). The paper's min–max normalization (Eq. 19) weights
  a coordinate carrying 2 × 10⁻⁴ of the variance as much as the first one;
* a random ``val_fraction`` of the rows for early stopping and for choosing among the restarts (the
  paper's third, test, set only monitors, so it is left out and its rows train);
* ``restarts`` independent runs (own validation rows, own initial weights; default 1), trained in
  threads on the usable cores (``n_jobs="auto"``), the lowest validation MSE kept. Every torch kernel
  runs on one thread and the Gauss–Newton sums have a fixed order, so the weights depend neither on
  ``n_jobs`` nor on the machine's load.
"""

from __future__ import annotations

import time
from functools import partial

import numpy as np

from ..._common.validation import as_2d_finite, as_positive_int, as_real
from ...nn import (FAST_LM_STOP, MLP, FastLMSettings, TrainingData, run_restarts, torch_threads, train_lm_fast,
                   usable_cores)
from .base import Regressor, check_training_data, standardize_fit

__all__ = ["FastLMMLPRegressor"]


def _train_run(net, Z, Y, val_rows, ss, epochs, max_fail, num_workers):
    """One restart: its validation rows, its Nguyen–Widrow start, ``train_lm_fast`` on one thread."""
    n = Z.shape[0]
    ss_split, ss_init = ss.spawn(2)
    perm = np.random.default_rng(ss_split).permutation(n)
    val, train = np.sort(perm[:val_rows]), np.sort(perm[val_rows:])
    theta0 = net.init_params(np.random.default_rng(ss_init), input_range=(-2.0, 2.0))
    data = TrainingData.from_rows(Z, Y, {"train": train, "val": val})
    return train_lm_fast(net, data, FAST_LM_STOP.replace(epochs=epochs, max_fail=max_fail),
                         FastLMSettings(num_workers=num_workers), theta0=theta0, num_threads=None)


def _score(r) -> float:
    """Validation MSE at the best epoch (training MSE without validation rows)."""
    h = r.val_mse if r.val_mse is not None else r.train_mse
    return float(h[r.best_epoch])


class FastLMMLPRegressor(Regressor):
    """MLP trained by :func:`cranelib.nn.train_lm_fast` on curve-weighted KL coordinates.

    Parameters
    ----------
    hidden : tuple of int
        Hidden-layer widths. Default the paper's ``(10, 10, 10, 10)``.
    activation : {"sigmoid", "tanh"}
        Default ``"sigmoid"``, the paper's (on the crane data it extrapolates into the sparsely sampled
        corners of the input box more tamely than ``tanh``).
    epochs : int
        Maximum LM epochs per run (>= 1). Default 80. More epochs fit the curves more closely at a
        training time growing in proportion; the default trades the two off. Its held-out accuracy and
        time, next to scikit-learn's MLP and the other regressors, are in the benchmark records
        ``benchmarks/results/bench_surrogates_*.json`` (written by ``benchmarks/bench_surrogates.py``).
    max_fail : int
        Early-stopping patience in epochs (>= 1). Default 50.
    restarts : int
        Independent runs, the lowest validation MSE kept (>= 1). Default 1: the validation MSE of
        about 95 rows is too noisy to pick the better of two good runs reliably.
    val_fraction : float
        Fraction of the rows held for validation, in ``[0, 0.5]``. Default 0.1. With 0, every row
        trains, each run goes to ``epochs`` and the lowest training MSE is kept.
    n_jobs : int or "auto"
        Threads (>= 1): running the restarts side by side, or, for one restart, its Gauss–Newton row
        blocks. ``"auto"`` (default): the usable cores. The weights never depend on it.
    """

    name = "lm-mlp-fast"
    uses_eigenvalues = True

    def __init__(self, hidden=(10, 10, 10, 10), activation="sigmoid", epochs=80, max_fail=50, restarts=1,
                 val_fraction=0.1, n_jobs="auto"):
        self.hidden = tuple(int(h) for h in hidden)
        self.activation = activation
        MLP(n_in=1, n_out=1, hidden=self.hidden, activation=activation)  # validates hidden / activation
        self.epochs = as_positive_int("epochs", epochs)
        self.max_fail = as_positive_int("max_fail", max_fail)
        self.restarts = as_positive_int("restarts", restarts)
        self.val_fraction = as_real("val_fraction", val_fraction, 0.0, 0.5)
        if n_jobs != "auto":
            as_positive_int("n_jobs", n_jobs)
        self.n_jobs = n_jobs
        self.fitted_ = False

    def fit(self, X, eta, *, seed=None, eigenvalues=None) -> "FastLMMLPRegressor":
        """Train on all rows of ``(X, eta)``; ``eigenvalues`` (shape ``(p,)``, positive) weight the coordinates."""
        X, eta = check_training_data(X, eta)
        self.x_mean, self.x_std = standardize_fit(X, "X")
        self.y_mean, std = standardize_fit(eta, "eta")
        weights = np.ones(eta.shape[1])
        if eigenvalues is not None:
            lam = np.asarray(eigenvalues, dtype=np.float64)
            if lam.shape != (eta.shape[1],) or not np.all(np.isfinite(lam)) or not np.all(lam > 0):
                raise ValueError(f"eigenvalues must be {eta.shape[1]} finite positive numbers, got {eigenvalues!r}")
            weights = np.sqrt(lam / lam[0])
        self.y_scale = std / weights
        Z = (X - self.x_mean) / self.x_std
        Y = (eta - self.y_mean) / self.y_scale
        n = X.shape[0]
        val_rows = int(round(self.val_fraction * n))
        if n - val_rows < 2:
            raise ValueError(f"{n} rows leave {n - val_rows} for training with val_fraction = {self.val_fraction}; "
                             "at least 2 are required")
        self.net = MLP(n_in=X.shape[1], n_out=eta.shape[1], hidden=self.hidden, activation=self.activation)
        streams = np.random.SeedSequence(seed).spawn(self.restarts)
        workers = min(usable_cores() if self.n_jobs == "auto" else int(self.n_jobs), self.restarts)
        t0 = time.perf_counter()
        # several restarts: one per thread, each on one core; one restart: its row blocks on the usable cores
        chunk_workers = 1 if workers > 1 else ("auto" if self.n_jobs == "auto" else int(self.n_jobs))
        jobs = [partial(_train_run, self.net, Z, Y, val_rows, ss, self.epochs, self.max_fail, chunk_workers)
                for ss in streams]
        with torch_threads(1):
            results, self.restart_scores, self.restart_index = run_restarts(jobs, workers, _score)
        self.train_time_s = time.perf_counter() - t0
        self.n_jobs_used = workers
        self.train_result = results[self.restart_index]
        self.theta = np.asarray(self.train_result.theta, dtype=np.float64)
        self.fitted_ = True
        return self

    def predict(self, X) -> np.ndarray:
        self._check_fitted()
        Z = (np.asarray(X, dtype=np.float64) - self.x_mean) / self.x_std
        return self.net.forward_numpy(self.theta, Z) * self.y_scale + self.y_mean

    def network_parts(self) -> dict:
        """The network between the standardization maps (see :meth:`Regressor.network_parts`)."""
        self._check_fitted()
        layers = [(W.copy(), b.copy()) for W, b in self.net.unflatten(self.theta)]
        return {"activation": self.activation, "layers": layers,
                "x_shift": self.x_mean.copy(), "x_scale": self.x_std.copy(), "y_shift": self.y_mean.copy(),
                "y_scale": self.y_scale.copy()}

    def to_arrays(self) -> dict:
        self._check_fitted()
        return {"hidden": np.array(self.hidden, dtype=np.int64), "activation": np.array(self.activation),
                "epochs": np.array(self.epochs), "max_fail": np.array(self.max_fail),
                "restarts": np.array(self.restarts), "val_fraction": np.array(self.val_fraction),
                "theta": self.theta, "x_mean": self.x_mean, "x_std": self.x_std, "y_mean": self.y_mean,
                "y_scale": self.y_scale}

    @classmethod
    def from_arrays(cls, r) -> "FastLMMLPRegressor":
        try:
            self = cls(tuple(r.ints("hidden")), r.text("activation", ("sigmoid", "tanh")), r.integer("epochs", 1),
                       r.integer("max_fail", 1), r.integer("restarts", 1), float(r.floats("val_fraction", ())))
        except ValueError as exc:
            r.reraise(exc, "invalid network settings")
        self.x_mean = r.floats("x_mean", ndim=1)
        self.x_std = r.positive("x_std", self.x_mean.shape)
        self.y_mean = r.floats("y_mean", ndim=1)
        self.y_scale = r.positive("y_scale", self.y_mean.shape)
        self.net = MLP(n_in=self.x_mean.size, n_out=self.y_mean.size, hidden=self.hidden, activation=self.activation)
        self.theta = r.floats("theta", (self.net.n_params,))
        self.fitted_ = True
        return self
