"""The paper's regressor: a 5 → (10, 10, 10, 10) → p MLP trained by Levenberg–Marquardt (id ``"lm-mlp"``).

Min–max normalized inputs and targets fitted on the training rows (Eq. 19), the paper's
train / validation / test division with early stopping, MATLAB ``trainlm`` rules
(:func:`cranelib.nn.training.lm.train_lm`) or Adam, optional restarts with a new division and new initial
weights, the one with the lowest validation MSE (in eta units) kept (:func:`cranelib.nn.training.run_restarts`).
"""

from __future__ import annotations

from functools import partial

import numpy as np

from ...nn import (ACTIVATIONS, MLP, TRAINERS as _NN_TRAINERS, MinMaxScaler, TrainingData, divide_rows,
                   run_restarts, split_sizes, trainer_config, trainer_defaults, usable_cores)
from ...nn.training import RUN_OPTIONS
from ..._common.validation import as_2d_finite, as_positive_int
from .base import Regressor, check_training_data

__all__ = ["LMMLPRegressor", "DEFAULT_SPLIT", "TRAINERS"]

#: The trainers of the network, by id.
TRAINERS = {k: _NN_TRAINERS[k].train for k in ("lm", "adam")}
#: The paper's train / validation / test fractions (MATLAB ``dividerand``: 950 curves -> 760 / 95 / 95).
DEFAULT_SPLIT = (0.8, 0.1, 0.1)
#: Trainer arguments the regressor sets itself.
_SET_BY_FIT = ("data", "X_train", "Y_train", "X_val", "Y_val", "X_test", "Y_test", "seed", "target_scale")


def _trainer_option_names(trainer) -> list:
    """The flat option names of ``trainer``: ``theta0``, its settings and stopping rule, the other run options."""
    return ["theta0", *trainer_defaults(trainer), *(k for k in RUN_OPTIONS if k != "theta0")]


def _score(r) -> float:
    """Validation MSE in eta units at the best epoch (training MSE without a validation set)."""
    h = r.val_mse_orig if r.val_mse_orig is not None else r.train_mse_orig
    return float(h[r.best_epoch])


class LMMLPRegressor(Regressor):
    """The paper's network, min–max scalers and ``trainlm``; predicts in numpy (no torch call).

    Parameters
    ----------
    hidden : tuple of int
        Hidden-layer widths. Paper: ``(10, 10, 10, 10)``.
    activation : {"sigmoid", "tanh"}
    trainer : {"lm", "adam"}
        :func:`cranelib.nn.train_lm` (paper, MATLAB ``trainlm``) or :func:`cranelib.nn.train_adam`.
    restarts : int
        Number of independent trainings (>= 1), each with its own random train / validation / test division
        and initial weights, as MATLAB's ``train`` re-divides the data on every call. The run with the lowest
        validation MSE (in eta units) at its best epoch is kept. Early stopping with ``max_fail = 6`` can end a
        run within its first epochs when the validation set holds an input far in the tail of the distribution
        (the network must extrapolate there, and that one error dominates the validation MSE): a few restarts
        make the result robust.
    n_jobs : int or "auto"
        Train the restarts in this many threads (>= 1; default ``"auto"``: the usable cores,
        :func:`cranelib.nn.training.usable_cores`). Every run computes on one torch thread, so the weights do
        not depend on it or on the machine's load; ``num_threads`` other than 1 needs ``n_jobs = 1``.
    **trainer_options
        Keyword options of the trainer, flat: the fields of its :class:`cranelib.nn.StopRule` and settings
        (:class:`cranelib.nn.LMSettings` or :class:`cranelib.nn.AdamSettings`; e.g. ``epochs``, ``max_fail``,
        ``mu``, ``lr``; see :func:`cranelib.nn.trainer_defaults`) and ``theta0``, ``record_params``,
        ``num_threads``, ``verbose``; the data, ``seed`` and ``target_scale`` are set by :meth:`fit`.

    Attributes
    ----------
    net : MLP
        The network (set by :meth:`fit`, as are the attributes below).
    theta : ndarray, shape (net.n_params,)
    x_scaler, eta_scaler : MinMaxScaler
        Eq. 19 ranges of the inputs and of ``eta`` on the training rows of the kept run.
    split_indices : dict of ndarray
        ``{"train", "val", "test"}`` rows of the kept run's division.
    train_result : TrainResult
        The kept run; ``restart_index`` its index, ``restart_scores`` every run's validation MSE (eta units).
    """

    name = "lm-mlp"
    uses_split = True

    def __init__(self, hidden=(10, 10, 10, 10), activation="sigmoid", trainer="lm", restarts=1, n_jobs="auto",
                 **trainer_options):
        if trainer not in TRAINERS:
            raise ValueError(f"trainer = {trainer!r} is invalid; allowed: {', '.join(map(repr, TRAINERS))}")
        allowed = _trainer_option_names(trainer)
        for key in trainer_options:
            if key in _SET_BY_FIT:
                raise ValueError(f"trainer option {key!r} is set by the regressor's fit and cannot be passed")
            if key not in allowed:
                raise ValueError(f"trainer option {key!r} is invalid for trainer {trainer!r}; allowed: "
                                 f"{', '.join(allowed)}")
        self.hidden = tuple(int(h) for h in hidden)
        self.activation = activation
        MLP(n_in=1, n_out=1, hidden=self.hidden, activation=activation)  # validates hidden / activation
        self.trainer = trainer
        self.restarts = as_positive_int("restarts", restarts)
        if not (isinstance(n_jobs, str) and n_jobs == "auto"):
            as_positive_int("n_jobs", n_jobs)
        self.n_jobs = n_jobs
        self.trainer_options = dict(trainer_options)
        self.stop, self.settings = trainer_config(
            trainer, **{k: v for k, v in trainer_options.items() if k not in RUN_OPTIONS})
        self.fitted_ = False
        self.train_result = None

    @classmethod
    def from_parts(cls, net: MLP, theta, x_scaler: MinMaxScaler, eta_scaler: MinMaxScaler) -> "LMMLPRegressor":
        """A fitted regressor from a network, its parameters and its two min–max scalers."""
        self = cls(hidden=net.hidden, activation=net.activation)
        self._set(net, theta, x_scaler, eta_scaler)
        return self

    def _set(self, net, theta, x_scaler, eta_scaler):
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

    def _workers(self, n_runs: int) -> int:
        n = usable_cores() if isinstance(self.n_jobs, str) else int(self.n_jobs)
        n = min(n, n_runs)
        nt = self.trainer_options.get("num_threads", 1)
        if n > 1 and nt not in (1, None):
            raise ValueError(f"num_threads = {nt!r} with n_jobs = {self.n_jobs!r}: parallel restarts run one torch "
                             "thread each; allowed: num_threads = 1, or n_jobs = 1")
        return n

    def fit(self, X, eta, *, seed=None, split=DEFAULT_SPLIT) -> "LMMLPRegressor":
        """Divide the rows (``split`` fractions, MATLAB ``dividerand``), normalize, train; keep the best restart.

        ``seed`` seeds the divisions and the initial weights (two independent streams of
        ``numpy.random.SeedSequence(seed)``); the same seed reproduces the fit exactly.
        """
        X, eta = check_training_data(X, eta)
        Ns = X.shape[0]
        split_sizes(Ns, split)
        net = MLP(n_in=X.shape[1], n_out=eta.shape[1], hidden=self.hidden, activation=self.activation)
        ss_split, ss_init = np.random.SeedSequence(seed).spawn(2)
        streams = [(ss_split, ss_init)] if self.restarts == 1 else [tuple(c.spawn(2)) for c in ss_init.spawn(self.restarts)]
        n_workers = self._workers(len(streams))
        # parallel runs: the runner sets one torch thread for all (process-wide), so no run sets its own
        run_options = {k: v for k, v in self.trainer_options.items() if k in RUN_OPTIONS}
        if n_workers > 1:
            run_options["num_threads"] = None
        jobs, parts = [], []
        for st_split, st_init in streams:
            idx = divide_rows(Ns, split, st_split)
            x_scaler = MinMaxScaler().fit(X[idx["train"]], "X (training rows)")
            eta_scaler = MinMaxScaler().fit(eta[idx["train"]], "eta (training rows)")
            data = TrainingData.from_rows(x_scaler.transform(X), eta_scaler.transform(eta), idx,
                                          target_scale=eta_scaler.scale)
            jobs.append(partial(TRAINERS[self.trainer], net, data, self.stop, self.settings,
                                seed=np.random.default_rng(st_init), **run_options))
            parts.append((idx, x_scaler, eta_scaler))
        results, self.restart_scores, best = run_restarts(jobs, n_workers, _score)
        if n_workers > 1:
            for r in results:
                r.options["num_threads"] = 1
        self.restart_index = best
        self.train_result = results[best]
        self.split_indices, x_scaler, eta_scaler = parts[best]
        self._set(net, self.train_result.theta, x_scaler, eta_scaler)
        return self

    @property
    def domain(self):
        """``(min, max)`` of every input column over the training rows."""
        return self.x_scaler.data_min, self.x_scaler.data_max

    def predict(self, X, out=None) -> np.ndarray:
        """``eta`` for inputs ``X`` (2-D float64, checked by the caller); written into ``out`` if given."""
        self._check_fitted()
        z = (X - self._xmin) / self._xrange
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

    def predict_into(self, X, out) -> np.ndarray:
        return self.predict(X, out=out)

    def network_parts(self) -> dict:
        """The network between the Eq. 19 min–max maps (see :meth:`Regressor.network_parts`)."""
        self._check_fitted()
        layers = [(W.copy(), b.copy()) for W, b in self.net.unflatten(self.theta)]
        return {"activation": self.activation, "layers": layers,
                "x_shift": self._xmin.copy(), "x_scale": self._xrange.copy(), "y_shift": self._emin.copy(),
                "y_scale": self._erange.copy()}

    def to_arrays(self) -> dict:
        """The network (``hidden``, ``activation``, flat ``theta``), the Eq. 19 ranges and the settings
        ``trainer`` and ``restarts`` (the trainer options are not stored: a loaded regressor predicts, and
        refits with the default options)."""
        self._check_fitted()
        return {"hidden": np.array(self.hidden, dtype=np.int64), "activation": np.array(self.activation),
                "trainer": np.array(self.trainer), "restarts": np.array(self.restarts, dtype=np.int64),
                "theta": np.asarray(self.theta), "x_min": self.x_scaler.data_min, "x_max": self.x_scaler.data_max,
                "eta_min": self.eta_scaler.data_min, "eta_max": self.eta_scaler.data_max}

    @classmethod
    def from_arrays(cls, r) -> "LMMLPRegressor":
        try:
            self = cls(tuple(r.ints("hidden")), r.text("activation", tuple(ACTIVATIONS)),
                       r.text("trainer", tuple(TRAINERS)), r.integer("restarts", 1))
        except ValueError as exc:
            r.reraise(exc, "invalid network settings")
        x_min = r.floats("x_min", ndim=1)
        eta_min = r.floats("eta_min", ndim=1)
        try:
            x_scaler = MinMaxScaler(x_min, r.floats("x_max", x_min.shape))
            eta_scaler = MinMaxScaler(eta_min, r.floats("eta_max", eta_min.shape))
        except ValueError as exc:
            r.reraise(exc, "invalid normalization ranges")
        net = MLP(n_in=x_min.size, n_out=eta_min.size, hidden=self.hidden, activation=self.activation)
        self._set(net, r.floats("theta", (net.n_params,)), x_scaler, eta_scaler)
        return self
