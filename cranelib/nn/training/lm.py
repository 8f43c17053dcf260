"""Training of the surrogate network: Levenberg–Marquardt (MATLAB ``trainlm``) and Adam.

The paper trains its network with MATLAB's ``trainlm`` (Sec. 3.2, Eq. 18),

    w_{k+1} = w_k - (J^T J + mu I)^{-1} J^T e,

with the default ``trainlm`` settings and early stopping on a validation set (Sec. 4.2, Fig. 7a).
:func:`train_lm` reproduces that algorithm; :func:`train_adam` is a first-order baseline with the
same set-up, stopping rule and best-validation logic (shared in :mod:`cranelib.nn.training`).

Conventions
-----------
* The residual vector ``e`` stacks ``net(theta, X) - Y`` over all samples and outputs
  (length ``N * n_out``, sample-major). ``J`` is its Jacobian with respect to the flat parameter
  vector ``theta`` (shape ``(N * n_out, n_params)``); ``J^T J`` and ``J^T e`` come from
  :mod:`cranelib.nn.gauss_newton` (by default layer-wise, without forming ``J``; exact).
* **MSE** is ``SSE / (N * n_out)``, the mean over all samples *and* outputs of the squared error
  on the targets as given. In :class:`cranelib.surrogate.Surrogate` the targets are the min–max
  normalized KL coordinates (Eq. 19), so ``train_mse`` / ``val_mse`` / ``test_mse`` are on
  normalized targets. MATLAB by default reports the performance after reversing its output
  normalization; pass ``target_scale = data_max - data_min`` to also record that
  (``*_mse_orig``, in the units of ``eta``), as the surrogate does.
* The gradient whose norm is compared with ``min_grad`` is ``g = J^T e``, the gradient of
  ``SSE / 2``.
"""

from __future__ import annotations

import math

import numpy as np
import torch

from ..._validation import check_real
from .loop import (
    AUTO_THREADS_MIN_SIZE, STOP_REASONS, DampingLog, StopRule, TrainResult, _resolve_threads, _Session, run_epochs
)
from .gauss_newton import _gn_function, _LayerwiseGN, gauss_newton, jacobian  # noqa: F401
from ..network import MLP

__all__ = [
    "TrainResult",
    "train_lm",
    "train_adam",
    "jacobian",
    "gauss_newton",
    "STOP_REASONS",
]

#: Lower bound on mu after a successful step (as MATLAB's trainlm).
MU_MIN = 1e-20


# ---------------------------------------------------------------------------------- LM
# train_lm is long only by its signature and numpydoc (the MATLAB trainParam list); its code is ~11 lines
def train_lm(
    net: MLP,
    X_train,
    Y_train,
    X_val=None,
    Y_val=None,
    X_test=None,
    Y_test=None,
    *,
    theta0=None,
    seed=0,
    mu: float = 1e-3,
    mu_dec: float = 0.1,
    mu_inc: float = 10.0,
    mu_max: float = 1e10,
    epochs: int = 1000,
    min_grad: float = 1e-7,
    max_fail: int = 6,
    goal: float = 0.0,
    max_time: float = math.inf,
    jacobian: str = "layerwise",
    record_params: bool = False,
    target_scale=None,
    num_threads: int | str | None = 1,
    verbose: bool = False,
) -> TrainResult:
    """Levenberg–Marquardt training with early stopping, as MATLAB's ``trainlm``.

    Parameters
    ----------
    net : MLP
        Architecture.
    X_train, Y_train : array_like, shapes (N, n_in), (N, n_out)
        Training inputs and targets (normally min–max normalized). Finite.
    X_val, Y_val : array_like, optional
        Validation set for early stopping; without it, training stops on the other criteria and
        the last epoch is returned.
    X_test, Y_test : array_like, optional
        Test set, only monitored (recorded in :attr:`TrainResult.test_mse`).
    theta0 : array_like, shape (n_params,), optional
        Initial parameters; default ``net.init_params(seed)`` (Nguyen–Widrow).
    seed : int or None
        Seed of the initialization when ``theta0`` is None.
    mu : float
        Initial damping (> 0). MATLAB default 1e-3.
    mu_dec : float
        Factor applied to ``mu`` after an accepted step (0 < mu_dec < 1). Default 0.1.
    mu_inc : float
        Factor applied to ``mu`` after a rejected trial step (> 1). Default 10.
    mu_max : float
        Training stops when ``mu > mu_max`` (> mu). Default 1e10.
    epochs : int
        Maximum number of epochs (>= 0). Default 1000.
    min_grad : float
        Stop when ``||J^T e|| < min_grad`` (>= 0). Default 1e-7.
    max_fail : int
        Stop after ``max_fail`` consecutive epochs without a new best validation MSE (>= 1).
        Default 6.
    goal : float
        Stop when the training MSE is ``<= goal`` (>= 0). Default 0.
    max_time : float
        Stop after this many seconds (> 0). Default: no limit.
    jacobian : {"layerwise", "jacrev", "jacfwd"}
        How ``J^T J`` and ``J^T e`` are computed, see :func:`cranelib.nn.gauss_newton.gauss_newton`.
        All are exact; the default ``"layerwise"`` never forms ``J`` and is the fastest.
    record_params : bool
        Keep the parameters of every epoch in :attr:`TrainResult.theta_history`.
    target_scale : array_like, shape (n_out,), optional
        Positive per-output factors; if given, the MSE of the residual times these factors is
        also recorded (``*_mse_orig``): with ``target_scale = data_max - data_min`` of min–max
        normalized targets this is the MSE in the targets' original units. Training itself always
        minimizes the SSE of the targets as given.
    num_threads : int, "auto" or None
        Torch intra-op threads during the call (restored afterwards); None leaves them as is.
        Default 1: the same seed then gives bit-identical weights on any load, because with two
        threads BLAS orders its floating-point sums differently (the trajectories differ at the
        1e-8 level after a few epochs and then diverge). ``"auto"``: 2 threads for large problems
        (``N * n_out * n_params >= 1e6``; the paper's is 3.8e6) on an idle machine, else 1 (see
        :func:`_resolve_threads`): faster, reproducible only per thread count. The number used is
        in ``options["num_threads"]``.
    verbose : bool
        Print one line per epoch.

    Returns
    -------
    TrainResult
        ``theta`` holds the parameters of the best validation epoch.

    Notes
    -----
    Each epoch, with ``G = J^T J`` and ``g = J^T e`` at the current parameters: solve
    ``(G + mu I) delta = -g`` (Cholesky; if it fails, an LU solve; a non-finite step counts as a
    rejection) and accept ``theta + delta`` if the training SSE decreases, then
    ``mu <- max(mu * mu_dec, 1e-20)``; otherwise ``mu <- mu * mu_inc`` and retry while
    ``mu <= mu_max``. Stopping criteria are checked at the start of each epoch in MATLAB's order:
    goal, ``mu > mu_max``, ``||g|| < min_grad``, ``epochs``, ``max_time``, validation failures.
    A validation failure is an epoch whose validation MSE is not strictly below the best so far;
    hence after a validation stop ``best_epoch == epochs - max_fail``.
    """
    session = _Session(net, X_train, Y_train, X_val, Y_val, X_test, Y_test, theta0, seed, target_scale)
    mu = check_real("mu", mu, 0.0, lo_open=True)
    mu_dec = check_real("mu_dec", mu_dec, 0.0, 1.0, lo_open=True, hi_open=True)
    mu_inc = check_real("mu_inc", mu_inc, 1.0, lo_open=True)
    mu_max = check_real("mu_max", mu_max, mu, lo_open=True)
    stop = StopRule.checked(epochs, min_grad, max_fail, goal, max_time)
    stepper = _LMStepper(net, _gn_function(net, jacobian), session, mu, mu_dec, mu_inc, mu_max)
    options = dict(mu=mu, mu_dec=mu_dec, mu_inc=mu_inc, mu_max=mu_max, **stop.options(), jacobian=jacobian,
                   seed=seed)
    return run_epochs(session, stepper, stop, options, method="lm", num_threads=num_threads,
                      record_params=record_params, verbose=verbose)


def _damped_step(G: torch.Tensor, neg_g: torch.Tensor, mu: float):
    """Solve ``(G + mu I) delta = -g`` (Cholesky, else LU); None if singular or not finite."""
    A = G.clone()
    A.diagonal().add_(mu)
    L, info = torch.linalg.cholesky_ex(A)
    if int(info) == 0:
        delta = torch.cholesky_solve(neg_g[:, None], L)[:, 0]
    else:
        try:
            delta = torch.linalg.solve(A, neg_g)
        except RuntimeError:
            return None
    return delta if bool(torch.all(torch.isfinite(delta))) else None


class _LMStepper:
    """The Levenberg–Marquardt part of :func:`train_lm` (a stepper of :func:`cranelib.nn.training.run_epochs`).

    Holds, between :meth:`evaluate` and :meth:`step`, ``J^T J``, ``J^T e`` and the SSE at the current
    parameters; the damping and its per-epoch record are a :class:`cranelib.nn.training.DampingLog`.
    """

    def __init__(self, net: MLP, gn, session: _Session, mu, mu_dec, mu_inc, mu_max):
        self.net, self.gn, self.X, self.Y, self.n_res = net, gn, session.X, session.Y, session.n_res
        # the layer-wise Gauss-Newton matrix is solved in its own parameter order (no 500x500 gather)
        self.inv_perm = gn.inv_perm if isinstance(gn, _LayerwiseGN) else None
        self.mu_dec, self.mu_inc = mu_dec, mu_inc
        self.damping = DampingLog(mu, mu_max)
        self.stop_reason, self.describe, self.records = (self.damping.stop_reason, self.damping.describe,
                                                         self.damping.records)

    def evaluate(self, theta):
        with torch.no_grad():
            if self.inv_perm is None:
                self.G, self.g, e = self.gn(theta, self.X, self.Y)
            else:
                self.G, self.g, e = self.gn(theta, self.X, self.Y, permute=False)
        self.sse = float(e @ e)
        return self.sse / self.n_res, float(torch.linalg.vector_norm(self.g))

    def step(self, theta, epoch):
        """One epoch: raise ``mu`` until a trial step lowers the training SSE (or ``mu > mu_max``)."""
        mu, sse, inv_perm, mu_max = self.damping.mu, self.sse, self.inv_perm, self.damping.mu_max
        rejected, accepted = 0, False
        neg_g = -self.g
        with torch.no_grad():
            while mu <= mu_max:
                delta = _damped_step(self.G, neg_g, mu)
                if delta is not None:
                    theta2 = theta + (delta if inv_perm is None else delta[inv_perm])
                    r2 = (self.net.forward(theta2, self.X) - self.Y).reshape(-1)
                    sse2 = float(r2 @ r2)  # computed exactly as the next epoch's e @ e
                    if sse2 < sse:
                        theta, sse = theta2, sse2
                        mu = max(mu * self.mu_dec, MU_MIN)
                        accepted = True
                        break
                mu = mu * self.mu_inc
                rejected += 1
        self.damping.log(mu, rejected, accepted)
        return theta, sse / self.n_res


# -------------------------------------------------------------------------------- Adam
def train_adam(
    net: MLP,
    X_train,
    Y_train,
    X_val=None,
    Y_val=None,
    X_test=None,
    Y_test=None,
    *,
    theta0=None,
    seed=0,
    lr: float = 1e-2,
    betas: tuple[float, float] = (0.9, 0.999),
    eps: float = 1e-8,
    epochs: int = 1000,
    min_grad: float = 1e-7,
    max_fail: int = 50,
    goal: float = 0.0,
    max_time: float = math.inf,
    record_params: bool = False,
    target_scale=None,
    num_threads: int | str | None = 1,
    verbose: bool = False,
) -> TrainResult:
    """Full-batch Adam on the training MSE, with the same stopping and best-validation logic as
    :func:`train_lm`.

    The update is that of ``torch.optim.Adam`` (bias-corrected first and second moments),
    written out so that no optimizer object is needed (the first ``torch.optim`` optimizer of a
    process pays for slow imports).

    Parameters
    ----------
    net, X_train, Y_train, X_val, Y_val, X_test, Y_test, theta0, seed
        As in :func:`train_lm`.
    lr : float
        Learning rate (> 0). Default 1e-2.
    betas : (float, float)
        Adam moment coefficients, each in [0, 1).
    eps : float
        Denominator offset (> 0). Default 1e-8.
    epochs : int
        Maximum number of epochs (one full-batch step each, >= 0). Default 1000.
    min_grad : float
        Stop when ``||grad(SSE/2)|| < min_grad`` (same scale as LM's ``||J^T e||``).
    max_fail : int
        Consecutive epochs without a new best validation MSE before stopping (>= 1).
        Default 50: Adam's small steps make single-epoch stalls common, where LM's default is 6.
    goal, max_time, record_params, target_scale, num_threads, verbose
        As in :func:`train_lm`.

    Returns
    -------
    TrainResult
        ``mu``, ``n_rejected`` and ``accepted`` are None.
    """
    session = _Session(net, X_train, Y_train, X_val, Y_val, X_test, Y_test, theta0, seed, target_scale)
    lr = check_real("lr", lr, 0.0, lo_open=True)
    try:
        b1, b2 = (float(b) for b in betas)
    except (TypeError, ValueError):
        raise ValueError(f"betas = {betas!r} is invalid; allowed: two numbers in [0, 1)") from None
    check_real("betas[0]", b1, 0.0, 1.0, hi_open=True)
    check_real("betas[1]", b2, 0.0, 1.0, hi_open=True)
    eps = check_real("eps", eps, 0.0, lo_open=True)
    stop = StopRule.checked(epochs, min_grad, max_fail, goal, max_time)
    options = dict(lr=lr, betas=(b1, b2), eps=eps, **stop.options(), seed=seed)
    return run_epochs(session, _AdamStepper(net, session, lr, b1, b2, eps), stop, options, method="adam",
                      num_threads=num_threads, record_params=record_params, verbose=verbose)


class _AdamStepper:
    """Full-batch Adam (Kingma & Ba 2015, as ``torch.optim.Adam`` without weight decay); a stepper
    of :func:`cranelib.nn.training.run_epochs`."""

    def __init__(self, net: MLP, session: _Session, lr, b1, b2, eps):
        self.net, self.X, self.Y, self.n_res = net, session.X, session.Y, session.n_res
        self.lr, self.b1, self.b2, self.eps = lr, b1, b2, eps
        self.m1 = torch.zeros_like(session.theta0)
        self.m2 = torch.zeros_like(session.theta0)

    def evaluate(self, theta):
        p_ = theta.detach().requires_grad_(True)
        r = self.net.forward(p_, self.X) - self.Y
        loss = torch.mean(r * r)
        (self.grad,) = torch.autograd.grad(loss, p_)
        return float(loss.detach()), float(torch.linalg.vector_norm(self.grad)) * self.n_res / 2.0

    def stop_reason(self):
        return None

    def step(self, theta, epoch):
        b1, b2, grad = self.b1, self.b2, self.grad
        with torch.no_grad():
            self.m1.mul_(b1).add_(grad, alpha=1.0 - b1)
            self.m2.mul_(b2).addcmul_(grad, grad, value=1.0 - b2)
            denom = (self.m2.sqrt() / math.sqrt(1.0 - b2 ** epoch)).add_(self.eps)
            theta = theta - (self.lr / (1.0 - b1 ** epoch)) * self.m1 / denom
        return theta, None  # its training MSE is the next evaluate's

    def describe(self, epoch, perf, gnorm, tracker):
        return f"epoch {epoch:5d}  mse {perf:.4e}  grad {gnorm:.3e}"

    def records(self):
        return {}
