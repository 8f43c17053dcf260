"""The paper's regressor: a 5 → (10, 10, 10, 10) → p MLP trained by Levenberg–Marquardt (id ``"lm-mlp"``).

Min–max normalized inputs and targets fitted on the training rows (Eq. 19), the paper's
train / validation / test division with early stopping, MATLAB ``trainlm`` rules
(:func:`cranelib.nn.lm.train_lm`) or Adam, optional restarts with a new division and new initial weights,
the one with the lowest validation MSE kept. :meth:`cranelib.surrogate.Surrogate.fit` calls
:func:`fit_restarts` with exactly the arguments it always had, so its numbers are unchanged.
"""

from __future__ import annotations

import time

import numpy as np

from ...nn.lm import train_adam, train_lm
from ...nn.network import MLP, MinMaxScaler
from ..._validation import as_positive_int
from .base import Regressor, check_training_data

__all__ = ["LMMLPRegressor", "fit_restarts", "split_sizes"]

TRAINERS = ("lm", "adam")


def split_sizes(n: int, split) -> tuple[int, int, int]:
    """Row counts ``(n_train, n_val, n_test)`` of MATLAB ``dividerand`` for ``n`` rows and fractions ``split``."""
    try:
        r = tuple(float(x) for x in split)
    except (TypeError, ValueError):
        raise ValueError(f"split = {split!r} is invalid; allowed: three fractions (train, val, test)") from None
    if len(r) != 3 or not all(np.isfinite(r)) or min(r) < 0 or abs(sum(r) - 1.0) > 1e-9 or r[0] <= 0:
        raise ValueError(
            f"split = {split!r} is invalid; allowed: (train, val, test) fractions >= 0 summing to 1 with train > 0"
        )
    n_val = int(round(r[1] * n))
    n_test = int(round(r[2] * n))
    n_train = n - n_val - n_test
    if n_train < 2:
        raise ValueError(
            f"split = {split!r} leaves {n_train} training rows out of {n}; at least 2 are required"
        )
    return n_train, n_val, n_test


def _train_one(trainer, net, X, Y, Xv, Yv, Xte, Yte, seed_seq, target_scale, options):
    """One training run (module level, so that worker processes can run it)."""
    train_fn = train_lm if trainer == "lm" else train_adam
    return train_fn(net, X, Y, Xv, Yv, Xte, Yte, seed=np.random.default_rng(seed_seq),
                    target_scale=target_scale, **options)


def _restart_workers(n_jobs, n_runs, trainer_options) -> int:
    """Threads for ``n_runs`` restarts: ``n_jobs`` (an int >= 1, or ``"auto"``: the usable cores), at most
    ``n_runs``."""
    from ...nn.lm_fast import usable_cores

    n = usable_cores() if isinstance(n_jobs, str) and n_jobs == "auto" else as_positive_int("n_jobs", n_jobs)
    n = min(n, n_runs)
    nt = trainer_options.get("num_threads", 1)
    if n > 1 and nt not in (1, None):
        raise ValueError(f"num_threads = {nt!r} with n_jobs = {n_jobs!r}: parallel restarts run one torch thread "
                         "each; allowed: num_threads = 1, or n_jobs = 1")
    return n


def _rows(Xn, En, rows):
    """``(Xn[rows], En[rows])``, or ``(None, None)`` for an empty set."""
    if rows.size == 0:
        return None, None
    return Xn[rows], En[rows]


def fit_restarts(net: MLP, X, eta, split, seed, restarts, n_jobs, trainer, trainer_options):
    """Train ``restarts`` runs (each its own division and initial weights) and keep the best.

    Returns ``(train_result, split_indices, x_scaler, eta_scaler, record)``; see
    :meth:`cranelib.surrogate.Surrogate.fit` for the meaning of every argument.
    """
    X, eta = check_training_data(X, eta)
    Ns = X.shape[0]
    n_train, n_val, n_test = split_sizes(Ns, split)
    ss_split, ss_init = np.random.SeedSequence(seed).spawn(2)
    restarts = as_positive_int("restarts", restarts)
    streams = [(ss_split, ss_init)] if restarts == 1 else [tuple(c.spawn(2)) for c in ss_init.spawn(restarts)]
    jobs = []
    for st_split, st_init in streams:
        perm = np.random.default_rng(st_split).permutation(Ns)
        idx = {
            "train": np.sort(perm[:n_train]),
            "val": np.sort(perm[n_train:n_train + n_val]),
            "test": np.sort(perm[n_train + n_val:]),
        }
        x_scaler = MinMaxScaler().fit(X[idx["train"]], "X (training rows)")
        eta_scaler = MinMaxScaler().fit(eta[idx["train"]], "eta (training rows)")
        Xn = x_scaler.transform(X)
        En = eta_scaler.transform(eta)
        Xv, Yv = _rows(Xn, En, idx["val"])
        Xte, Yte = _rows(Xn, En, idx["test"])
        args = (trainer, net, Xn[idx["train"]], En[idx["train"]], Xv, Yv, Xte, Yte, st_init,
                eta_scaler.scale, trainer_options)
        jobs.append((args, idx, x_scaler, eta_scaler))
    n_jobs = _restart_workers(n_jobs, len(jobs), trainer_options)
    t0 = time.perf_counter()
    if n_jobs == 1:
        results = [_train_one(*a) for a, *_ in jobs]
    else:
        from concurrent.futures import ThreadPoolExecutor

        from ...nn.training import _torch_threads

        # threads: torch releases the GIL in its kernels. Every kernel runs on one thread (set once
        # here, not per run: the setting is process-wide), so the weights are bit-identical to n_jobs = 1.
        threaded = [(a[:-1] + ({**a[-1], "num_threads": None},)) for a, *_ in jobs]
        with _torch_threads(1), ThreadPoolExecutor(n_jobs) as pool:
            results = list(pool.map(lambda a: _train_one(*a), threaded))
        for r in results:
            r.options["num_threads"] = 1
    runs = [(res, idx, xs, es) for res, (_, idx, xs, es) in zip(results, jobs)]

    def score(r):
        h = r.val_mse_orig if r.val_mse_orig is not None else r.train_mse_orig
        return float(h[r.best_epoch])

    best = min(range(len(runs)), key=lambda i: score(runs[i][0]))
    res, idx, x_scaler, eta_scaler = runs[best]
    record = {"train_time_s": time.perf_counter() - t0, "restart_index": best,
              "restart_val_mse": np.array([score(r[0]) for r in runs])}
    return res, idx, x_scaler, eta_scaler, record


class LMMLPRegressor(Regressor):
    """The fitted network with its min–max scalers; predicts in numpy (no torch call).

    Parameters
    ----------
    net : MLP
    theta : ndarray, shape (net.n_params,)
    x_scaler, eta_scaler : MinMaxScaler
        Eq. 19 ranges of the inputs and of ``eta`` on the training rows.
    """

    name = "lm-mlp"
    uses_split = True

    def __init__(self, net: MLP, theta, x_scaler: MinMaxScaler, eta_scaler: MinMaxScaler):
        self.net = net
        self.theta = np.array(theta, dtype=np.float64)
        self.theta.flags.writeable = False
        self.x_scaler = x_scaler
        self.eta_scaler = eta_scaler
        self.fitted_ = True
        layers = net.unflatten(self.theta)
        self._WT = [np.ascontiguousarray(W.T) for W, _ in layers]
        self._b = [np.ascontiguousarray(b) for _, b in layers]
        self._xmin = x_scaler.data_min.copy()
        self._xrange = x_scaler.data_max - x_scaler.data_min
        self._emin = eta_scaler.data_min.copy()
        self._erange = eta_scaler.data_max - eta_scaler.data_min

    @property
    def domain(self):
        """``(min, max)`` of every input column over the training rows."""
        return self.x_scaler.data_min, self.x_scaler.data_max

    def predict(self, Xa, out=None) -> np.ndarray:
        """``eta`` for inputs ``Xa`` (2-D float64, checked by the caller); written into ``out`` if given."""
        z = (Xa - self._xmin) / self._xrange
        last = len(self._WT) - 1
        sig = self.net.activation == "sigmoid"
        for k, (WT, b) in enumerate(zip(self._WT, self._b)):
            z = z @ WT
            z += b
            if k < last:
                if sig:
                    with np.errstate(over="ignore"):
                        np.negative(z, out=z)
                        np.exp(z, out=z)
                        z += 1.0
                        np.reciprocal(z, out=z)
                else:
                    np.tanh(z, out=z)
        return np.add(np.multiply(z, self._erange, out=z), self._emin, out=z if out is None else out)
