"""Machinery shared by the trainers of :mod:`cranelib.nn.lm`: set-up, stopping rule, records.

:class:`_Session` checks and converts the data, the initial parameters and the target scale;
:class:`StopRule` holds the stopping criteria (max epochs, ``min_grad``, ``max_fail`` on the
validation set, goal, time) and checks them in MATLAB's order; :func:`run_epochs` runs the
epoch loop of a *stepper* (the method-specific part: Levenberg–Marquardt or Adam) under the
requested torch thread count, with :class:`_Tracker` recording the histories and the
best-validation weights, and returns the :class:`TrainResult`.

A stepper has ``evaluate(theta) -> (train_mse, grad_norm)`` at the current parameters,
``stop_reason() -> str | None`` (a method-specific stop checked right after the goal, e.g. LM's
``mu > mu_max``), ``step(theta, epoch) -> (theta, train_mse or None)`` (``None``: the training
MSE of the new parameters is the one the next ``evaluate`` returns), ``describe(epoch,
train_mse, grad_norm, tracker) -> str`` (the verbose line) and ``records() -> dict`` (extra
:class:`TrainResult` fields).
"""

from __future__ import annotations

import math
import os
import time
from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager
from dataclasses import dataclass, field

import numpy as np
import torch

from ..._validation import as_2d_finite, as_positive_int, check_real
from ..network import MLP

#: Possible values of :attr:`TrainResult.stop_reason`, with MATLAB's wording.
STOP_REASONS: dict[str, str] = {
    "goal": "Performance goal met.",
    "mu_max": "Maximum MU reached.",
    "min_grad": "Minimum gradient reached.",
    "epochs": "Maximum epoch reached.",
    "time": "Maximum time elapsed.",
    "validation": "Validation stop.",
}


@dataclass
class TrainResult:
    """Outcome and record of a training run.

    Attributes
    ----------
    theta : ndarray, shape (n_params,)
        Parameters of the best epoch: the epoch with the lowest validation MSE when a validation
        set was given, otherwise the last epoch. This is what the trainers return as "the network".
    theta_final : ndarray, shape (n_params,)
        Parameters at the last epoch.
    best_epoch : int
        Epoch of :attr:`theta` (0 = initial parameters).
    epochs : int
        Number of epochs run; histories have ``epochs + 1`` entries (entry 0 = initial).
    stop_reason : str
        One of the keys of :data:`STOP_REASONS`.
    train_mse, val_mse, test_mse : ndarray or None
        MSE per epoch (see the :mod:`cranelib.nn.lm` docstring); ``None`` for a set that was not given.
    grad_norm : ndarray
        ``||J^T e||`` (LM) or the equivalent ``||grad(SSE/2)||`` (Adam) at each epoch's parameters.
    mu : ndarray or None
        LM only: ``mu[0]`` the initial damping, ``mu[k]`` the value after epoch ``k``.
    n_rejected : ndarray of int or None
        LM only: number of rejected trial steps (``mu <- mu * mu_inc``) in epoch ``k``
        (``n_rejected[0] = 0``).
    accepted : ndarray of bool or None
        LM only: whether epoch ``k`` found a step that lowered the training SSE.
    wall_time_s : float
        Wall-clock time of the whole call.
    method : str
        ``"lm"`` or ``"adam"``.
    theta_history : ndarray or None
        Parameters at every epoch, shape ``(epochs + 1, n_params)``, if ``record_params=True``.
    train_mse_orig, val_mse_orig, test_mse_orig : ndarray or None
        If ``target_scale`` was given: the MSE of ``(net - Y) * target_scale`` per epoch, i.e. in
        the original units of min–max normalized targets (``target_scale = data_max - data_min``).
    options : dict
        The hyper-parameters used.
    """

    theta: np.ndarray
    theta_final: np.ndarray
    best_epoch: int
    epochs: int
    stop_reason: str
    train_mse: np.ndarray
    val_mse: np.ndarray | None
    test_mse: np.ndarray | None
    grad_norm: np.ndarray
    wall_time_s: float
    method: str
    mu: np.ndarray | None = None
    n_rejected: np.ndarray | None = None
    accepted: np.ndarray | None = None
    theta_history: np.ndarray | None = None
    train_mse_orig: np.ndarray | None = None
    val_mse_orig: np.ndarray | None = None
    test_mse_orig: np.ndarray | None = None
    options: dict = field(default_factory=dict)

    @property
    def stop_message(self) -> str:
        """MATLAB-style description of :attr:`stop_reason`."""
        return STOP_REASONS[self.stop_reason]

    @property
    def history(self) -> dict[str, np.ndarray]:
        """Per-epoch records as a dict (only those that exist): ``epoch``, ``train_mse``,
        ``val_mse``, ``test_mse``, ``grad_norm``, ``mu``, ``n_rejected``, ``*_mse_orig``."""
        out = {"epoch": np.arange(self.epochs + 1), "train_mse": self.train_mse, "grad_norm": self.grad_norm}
        for name in ("val_mse", "test_mse", "mu", "n_rejected", "train_mse_orig", "val_mse_orig", "test_mse_orig"):
            v = getattr(self, name)
            if v is not None:
                out[name] = v
        return out

    def __repr__(self):
        best = f"val_mse={self.val_mse[self.best_epoch]:.3e}, " if self.val_mse is not None else ""
        return (
            f"TrainResult(method={self.method!r}, epochs={self.epochs}, best_epoch={self.best_epoch}, "
            f"stop_reason={self.stop_reason!r}, train_mse={self.train_mse[self.best_epoch]:.3e}, {best}"
            f"wall_time_s={self.wall_time_s:.3f})"
        )


def usable_cores() -> int:
    """The cores this process may run on (its CPU affinity), at least 1.

    The trainers' threads never spin while they wait (the waits are Python futures and every torch
    kernel runs on one thread), so using all of them on a loaded machine costs nothing measurable.
    """
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


def split_sizes(n: int, split) -> tuple[int, int, int]:
    """Row counts ``(n_train, n_val, n_test)`` of MATLAB ``dividerand`` for ``n`` rows and fractions ``split``.

    ``n_val = round(f_val n)``, ``n_test = round(f_test n)``, the rest train (950 -> 760 / 95 / 95).
    """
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


def divide_rows(n: int, split, seed) -> dict[str, np.ndarray]:
    """MATLAB ``dividerand``: ``{"train", "val", "test"}`` sorted row indices of a random division of ``n`` rows.

    ``split`` are the fractions (:func:`split_sizes`); ``seed`` an int, a ``numpy.random.SeedSequence`` or a
    generator seed: the rows are ``default_rng(seed).permutation(n)`` cut in this order.
    """
    n_train, n_val, _ = split_sizes(n, split)
    perm = np.random.default_rng(seed).permutation(n)
    return {"train": np.sort(perm[:n_train]), "val": np.sort(perm[n_train:n_train + n_val]),
            "test": np.sort(perm[n_train + n_val:])}


def run_restarts(jobs, n_workers: int, score):
    """Run independent trainings and pick the best: the restart runner of both surrogate MLPs.

    Parameters
    ----------
    jobs : sequence of callable
        One zero-argument callable per restart, returning its :class:`TrainResult`.
    n_workers : int
        Threads (>= 1). With more than one, the jobs run side by side with every torch kernel on one thread
        (torch releases the GIL in its kernels), set once here for the process: the jobs must not set the
        thread count themselves (``num_threads=None``). With one, they run in order in the calling thread.
    score : callable
        ``score(result) -> float``; the lowest wins (the first of equal ones).

    Returns
    -------
    results : list of TrainResult
    scores : ndarray, shape (len(jobs),)
    best : int
        Index of the kept run.
    """
    n_workers = as_positive_int("n_workers", n_workers)
    if n_workers > 1 and len(jobs) > 1:
        with torch_threads(1), ThreadPoolExecutor(min(n_workers, len(jobs))) as pool:
            results = list(pool.map(lambda job: job(), jobs))
    else:
        results = [job() for job in jobs]
    scores = np.array([score(r) for r in results])
    best = min(range(len(results)), key=lambda i: scores[i])
    return results, scores, best


class DampingLog:
    """The per-epoch record of a damped Gauss–Newton (Levenberg–Marquardt) stepper, shared by composition.

    Holds the damping ``mu`` (and its cap ``mu_max``) and, per epoch, ``mu`` after the epoch, the rejected
    trial steps and whether a step was accepted; gives the stepper's ``stop_reason``, verbose line and
    :class:`TrainResult` records.
    """

    def __init__(self, mu: float, mu_max: float):
        self.mu, self.mu_max = mu, mu_max
        self.mu_hist, self.rej_hist, self.acc_hist = [mu], [0], [True]

    def log(self, mu: float, rejected: int, accepted: bool) -> None:
        """Record one epoch that ended with damping ``mu``."""
        self.mu = mu
        self.mu_hist.append(mu)
        self.rej_hist.append(rejected)
        self.acc_hist.append(accepted)

    def stop_reason(self):
        return "mu_max" if self.mu > self.mu_max else None

    def describe(self, epoch, perf, gnorm, tracker) -> str:
        v = tracker.val_mse[-1]
        return (f"epoch {epoch:5d}  mse {perf:.4e}  val {v if v is None else f'{v:.4e}'}  "
                f"grad {gnorm:.3e}  mu {self.mu:.1e}")

    def records(self) -> dict:
        return dict(mu=np.asarray(self.mu_hist), n_rejected=np.asarray(self.rej_hist, dtype=np.int64),
                    accepted=np.asarray(self.acc_hist, dtype=bool))


#: With ``num_threads="auto"``, problems with fewer Jacobian entries (N * n_out * n_params) than
#: this train on one thread: their BLAS calls are too small to gain from a second thread.
AUTO_THREADS_MIN_SIZE = 1_000_000


def _resolve_threads(num_threads, net: MLP, n_rows: int):
    """Number of torch threads for a training call (None: leave the setting alone).

    ``"auto"``: 2 threads (at most the current setting and the CPUs available) for problems with
    at least :data:`AUTO_THREADS_MIN_SIZE` Jacobian entries *and* an idle machine (1-minute load
    average below ``n_cpu - 1.5``, i.e. 0.5 on 2 CPUs), else 1. On a busy machine every
    multi-threaded BLAS call can wait a scheduler time slice for its partner thread, which makes
    two threads many times slower than one.
    """
    if num_threads is None:
        return None
    if isinstance(num_threads, str):
        if num_threads != "auto":
            raise ValueError(f"num_threads = {num_threads!r} is invalid; allowed: 'auto', None or an integer >= 1")
        if n_rows * net.n_out * net.n_params < AUTO_THREADS_MIN_SIZE:
            return 1
        try:
            n_cpu = len(os.sched_getaffinity(0))
        except (AttributeError, OSError):
            n_cpu = os.cpu_count() or 1
        n = max(1, min(2, torch.get_num_threads(), n_cpu))
        try:
            load = os.getloadavg()[0]
        except (AttributeError, OSError):
            load = 0.0
        return n if load < n_cpu - n + 0.5 else 1
    return as_positive_int("num_threads", num_threads)


@contextmanager
def torch_threads(n):
    """Context manager: torch intra-op threads set to ``n`` inside (restored after); ``None`` leaves them alone."""
    if n is None:
        yield
        return
    old = torch.get_num_threads()
    if n != old:
        torch.set_num_threads(n)
    try:
        yield
    finally:
        if n != old:
            torch.set_num_threads(old)


def _prep_data(net: MLP, X_train, Y_train, X_val, Y_val, X_test, Y_test):
    out = []
    for tag, X, Y, required in (
        ("train", X_train, Y_train, True),
        ("val", X_val, Y_val, False),
        ("test", X_test, Y_test, False),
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


# ------------------------------------------------------------------------ set-up, stopping
class _Session:
    """Set-up shared by the trainers: the clock, the checked data sets, ``theta0`` and the scale."""

    def __init__(self, net: MLP, X_train, Y_train, X_val, Y_val, X_test, Y_test, theta0, seed, target_scale):
        self.t0 = time.perf_counter()
        self.net = net
        self.train, self.val, self.test = _prep_data(net, X_train, Y_train, X_val, Y_val, X_test, Y_test)
        self.theta0 = _prep_theta(net, theta0, seed)
        self.scale = _prep_scale(net, target_scale)
        self.X, self.Y = self.train
        self.n_res = self.Y.numel()


@dataclass(frozen=True)
class StopRule:
    """Stopping criteria shared by the trainers (see :func:`cranelib.nn.lm.train_lm`)."""

    epochs: int
    min_grad: float
    max_fail: int
    goal: float
    max_time: float

    @classmethod
    def checked(cls, epochs, min_grad, max_fail, goal, max_time) -> StopRule:
        """Validate the arguments (one-line ValueErrors naming them) and build the rule."""
        return cls(
            epochs=as_positive_int("epochs", epochs, 0),
            min_grad=check_real("min_grad", min_grad, 0.0),
            max_fail=as_positive_int("max_fail", max_fail, 1),
            goal=check_real("goal", goal, 0.0),
            max_time=check_real("max_time", max_time, 0.0, lo_open=True),
        )

    def options(self) -> dict:
        return dict(epochs=self.epochs, min_grad=self.min_grad, max_fail=self.max_fail, goal=self.goal,
                    max_time=self.max_time)

    def reason(self, epoch, train_mse, grad_norm, t0, val_fail, method_reason=None):
        """The key of :data:`STOP_REASONS` that stops training at the start of ``epoch``, or None.

        MATLAB's order: goal, the method's own reason (LM: ``mu_max``), ``min_grad``, epochs,
        time, validation failures (``val_fail`` is None without a validation set).
        """
        if train_mse <= self.goal:
            return "goal"
        if method_reason is not None:
            return method_reason
        if grad_norm < self.min_grad:
            return "min_grad"
        if epoch >= self.epochs:
            return "epochs"
        if time.perf_counter() - t0 > self.max_time:
            return "time"
        if val_fail is not None and val_fail >= self.max_fail:
            return "validation"
        return None


def run_epochs(session: _Session, stepper, stop: StopRule, options: dict, *, method: str, num_threads,
               record_params: bool, verbose: bool) -> TrainResult:
    """Train with ``stepper`` from ``session.theta0`` until ``stop`` says so; the shared loop."""
    n_threads = _resolve_threads(num_threads, session.net, session.X.shape[0])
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
