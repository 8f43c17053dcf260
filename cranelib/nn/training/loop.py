"""The epoch loop shared by the trainers: set-up, histories, best-validation weights.

:class:`_Session` checks and converts the :class:`TrainingData`, the initial parameters and the
target scale; :func:`run_epochs` runs the epoch loop of a *stepper* (the method-specific part:
Levenberg–Marquardt or Adam) under the requested torch thread count, stops it by a
:class:`StopRule`, with :class:`_Tracker` recording the histories and the best-validation weights,
and returns the :class:`TrainResult`.

A stepper has ``evaluate(theta) -> (train_mse, grad_norm)`` at the current parameters,
``stop_reason() -> str | None`` (a method-specific stop checked right after the goal, e.g. LM's
``mu > mu_max``), ``step(theta, epoch) -> (theta, train_mse or None)`` (``None``: the training
MSE of the new parameters is the one the next ``evaluate`` returns), ``describe(epoch,
train_mse, grad_norm, tracker) -> str`` (the verbose line) and ``records() -> dict`` (extra
:class:`TrainResult` fields).
"""

from __future__ import annotations

import math
import time

import numpy as np
import torch

from ..._common.validation import as_2d_finite
from ..network import MLP
from .data import TrainingData
from .records import TrainResult
from .stop import StopRule
from .threads import resolve_threads, torch_threads


def _prep_data(net: MLP, data: TrainingData):
    out = []
    for tag, X, Y, required in (
        ("train", data.X_train, data.Y_train, True),
        ("val", data.X_val, data.Y_val, False),
        ("test", data.X_test, data.Y_test, False),
    ):
        if X is None and Y is None and not required:
            out.append(None)
            continue
        if X is None or Y is None:
            raise ValueError(f"X_{tag} and Y_{tag} must be given together (got one of them as None)")
        Xa = as_2d_finite(f"X_{tag}", X, net.n_in)
        Ya = as_2d_finite(f"Y_{tag}", Y, net.n_out)
        if Xa.shape[0] != Ya.shape[0]:
            raise ValueError(
                f"X_{tag} and Y_{tag} must have the same number of rows, got {Xa.shape[0]} and {Ya.shape[0]}"
            )
        out.append((torch.from_numpy(np.ascontiguousarray(Xa)), torch.from_numpy(np.ascontiguousarray(Ya))))
    return out


def _prep_theta(net: MLP, theta0, seed) -> torch.Tensor:
    if theta0 is None:
        theta0 = net.init_params(seed)
    try:
        th = np.array(theta0, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"theta0 must be an array of {net.n_params} real numbers") from None
    if th.shape != (net.n_params,):
        raise ValueError(
            f"theta0 must have shape ({net.n_params},) for layer sizes {net.layer_sizes}, "
            f"got shape {np.shape(theta0)}"
        )
    if not np.all(np.isfinite(th)):
        raise ValueError("theta0 contains non-finite values")
    return torch.from_numpy(th)


def _mse(net, theta, data, scale=None):
    """MSE of ``net(theta, X) - Y``, and of the residual times ``scale`` (or None)."""
    if data is None:
        return None, None
    X, Y = data
    r = net.forward(theta, X) - Y
    orig = None if scale is None else float(torch.mean((r * scale) ** 2))
    return float(torch.mean(r * r)), orig


def _prep_scale(net, target_scale):
    if target_scale is None:
        return None
    sc = np.asarray(target_scale, dtype=np.float64)
    if sc.shape != (net.n_out,) or not np.all(np.isfinite(sc)) or not np.all(sc > 0):
        raise ValueError(
            f"target_scale must be {net.n_out} finite positive numbers (data_max - data_min of the targets), "
            f"got {target_scale!r}"
        )
    return torch.from_numpy(sc.copy())


def check_type(name: str, value, cls) -> None:
    """Raise a one-line ValueError unless ``value`` is a ``cls`` (a trainer's data, stop rule or settings)."""
    if not isinstance(value, cls):
        raise ValueError(f"{name} of type {type(value).__name__} is invalid; allowed: a "
                         f"cranelib.nn.training.{cls.__name__}")


class _Session:
    """Set-up shared by the trainers: the clock, the checked data sets, ``theta0`` and the scale."""

    def __init__(self, net: MLP, data: TrainingData, theta0, seed):
        self.t0 = time.perf_counter()
        self.net = net
        check_type("data", data, TrainingData)
        self.train, self.val, self.test = _prep_data(net, data)
        self.theta0 = _prep_theta(net, theta0, seed)
        self.scale = _prep_scale(net, data.target_scale)
        self.X, self.Y = self.train
        self.n_res = self.Y.numel()



def run_epochs(session: _Session, stepper, stop: StopRule, options: dict, *, method: str, num_threads,
               record_params: bool, verbose: bool) -> TrainResult:
    """Train with ``stepper`` from ``session.theta0`` until ``stop`` says so; the shared loop."""
    n_threads = resolve_threads(num_threads, session.net, session.X.shape[0])
    options["num_threads"] = n_threads if n_threads is not None else torch.get_num_threads()
    with torch_threads(n_threads):
        tracker = _Tracker(session.net, session.theta0, session.train, session.val, session.test, record_params,
                           session.scale)
        theta = session.theta0
        epoch, pending = 0, False
        while True:
            perf, gnorm = stepper.evaluate(theta)
            if epoch == 0:
                tracker.log(0, theta, perf, gnorm)
            else:
                tracker.grad[-1] = gnorm  # gradient at this epoch's parameters
                if pending:
                    tracker.train_mse[-1] = perf
            if verbose:
                print(stepper.describe(epoch, perf, gnorm, tracker))
            val_fail = tracker.val_fail if session.val is not None else None
            reason = stop.reason(epoch, perf, gnorm, session.t0, val_fail, stepper.stop_reason())
            if reason is not None:
                break
            epoch += 1
            theta, step_perf = stepper.step(theta, epoch)
            pending = step_perf is None
            tracker.log(epoch, theta, math.nan if pending else step_perf, math.nan)
    return tracker.result(theta, epoch, reason, session.t0, method, options, **stepper.records())


class _Tracker:
    """Per-epoch histories and the best-validation bookkeeping shared by both trainers."""

    def __init__(self, net, theta, train, val, test, record_params, scale=None):
        self.net, self.train, self.val, self.test = net, train, val, test
        self.scale = scale
        self.train_mse, self.val_mse, self.test_mse, self.grad = [], [], [], []
        self.orig = ([], [], [])
        self.record = [] if record_params else None
        self.best_vperf = math.inf
        self.best_epoch = 0
        self.best_theta = theta.clone()
        self.val_fail = 0

    def log(self, epoch, theta, train_mse, grad_norm):
        """Record epoch ``epoch`` at ``theta``; update best-validation state."""
        with torch.no_grad():
            v, v_o = _mse(self.net, theta, self.val, self.scale)
            t, t_o = _mse(self.net, theta, self.test, self.scale)
            if self.scale is not None:
                tr_o = _mse(self.net, theta, self.train, self.scale)[1]
                for lst, val in zip(self.orig, (tr_o, v_o, t_o)):
                    lst.append(val)
        self.train_mse.append(train_mse)
        self.grad.append(grad_norm)
        self.val_mse.append(v)
        self.test_mse.append(t)
        if self.record is not None:
            self.record.append(theta.detach().numpy().copy())
        if self.val is None:
            self.best_epoch, self.best_theta = epoch, theta.detach().clone()
        elif v < self.best_vperf:
            self.best_vperf, self.best_epoch, self.best_theta = v, epoch, theta.detach().clone()
            self.val_fail = 0
        elif epoch > 0:
            self.val_fail += 1

    def result(self, theta_final, epochs, reason, t0, method, options, **extra):
        arr = lambda lst: None if not lst or lst[0] is None else np.asarray(lst, dtype=np.float64)
        return TrainResult(
            theta=self.best_theta.numpy().copy(),
            theta_final=theta_final.detach().numpy().copy(),
            best_epoch=int(self.best_epoch),
            epochs=int(epochs),
            stop_reason=reason,
            train_mse=np.asarray(self.train_mse, dtype=np.float64),
            val_mse=arr(self.val_mse),
            test_mse=arr(self.test_mse),
            grad_norm=np.asarray(self.grad, dtype=np.float64),
            wall_time_s=time.perf_counter() - t0,
            method=method,
            theta_history=None if self.record is None else np.stack(self.record),
            train_mse_orig=arr(self.orig[0]),
            val_mse_orig=arr(self.orig[1]),
            test_mse_orig=arr(self.orig[2]),
            options=options,
            **extra,
        )
