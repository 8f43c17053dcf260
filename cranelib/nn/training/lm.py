"""Training of the surrogate network: Levenberg–Marquardt (MATLAB ``trainlm``) and Adam.

The paper trains its network with MATLAB's ``trainlm`` (Sec. 3.2, Eq. 18),

    w_{k+1} = w_k - (J^T J + mu I)^{-1} J^T e,

with the default ``trainlm`` settings and early stopping on a validation set (Sec. 4.2, Fig. 7a).
:func:`train_lm` reproduces that algorithm; :func:`cranelib.nn.training.adam.train_adam` is a
first-order baseline with the same set-up, stopping rule and best-validation logic (shared in
:mod:`cranelib.nn.training.loop`).

Conventions
-----------
* The residual vector ``e`` stacks ``net(theta, X) - Y`` over all samples and outputs
  (length ``N * n_out``, sample-major). ``J`` is its Jacobian with respect to the flat parameter
  vector ``theta`` (shape ``(N * n_out, n_params)``); ``J^T J`` and ``J^T e`` come from
  :mod:`cranelib.nn.training.gauss_newton` (by default layer-wise, without forming ``J``; exact).
* **MSE** is ``SSE / (N * n_out)``, the mean over all samples *and* outputs of the squared error
  on the targets as given. In :class:`cranelib.surrogate.Surrogate` the targets are the min–max
  normalized KL coordinates (Eq. 19), so ``train_mse`` / ``val_mse`` / ``test_mse`` are on
  normalized targets. MATLAB by default reports the performance after reversing its output
  normalization; pass ``TrainingData(..., target_scale=data_max - data_min)`` to also record that
  (``*_mse_orig``, in the units of ``eta``), as the surrogate does.
* The gradient whose norm is compared with ``min_grad`` is ``g = J^T e``, the gradient of
  ``SSE / 2``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from ..._common.validation import check_real
from ..network import MLP
from .data import TrainingData
from .gauss_newton import _gn_function, _LayerwiseGN
from .loop import _Session, check_type, run_epochs
from .records import TrainResult
from .stop import StopRule

__all__ = ["LMSettings", "LM_STOP", "DampingLog", "train_lm", "MU_MIN"]

#: Lower bound on mu after a successful step (as MATLAB's trainlm).
MU_MIN = 1e-20

#: The stopping rule of :func:`train_lm`: MATLAB ``trainlm``'s defaults (1000 epochs, ``min_grad`` 1e-7,
#: ``max_fail`` 6, goal 0, no time limit).
LM_STOP = StopRule()

JACOBIANS = ("layerwise", "jacrev", "jacfwd")


@dataclass(frozen=True)
class LMSettings:
    """The damping schedule of :func:`train_lm` (MATLAB ``trainlm``'s defaults) and how ``J^T J`` is computed.

    Checked on construction (one-line ValueErrors naming the field).

    Parameters
    ----------
    mu : float
        Initial damping (> 0). MATLAB default 1e-3.
    mu_dec : float
        Factor applied to ``mu`` after an accepted step (0 < mu_dec < 1). Default 0.1.
    mu_inc : float
        Factor applied to ``mu`` after a rejected trial step (> 1). Default 10.
    mu_max : float
        Training stops when ``mu > mu_max`` (> mu). Default 1e10.
    jacobian : {"layerwise", "jacrev", "jacfwd"}
        How ``J^T J`` and ``J^T e`` are computed, see :func:`cranelib.nn.training.gauss_newton.gauss_newton`.
        All are exact; the default ``"layerwise"`` never forms ``J`` and is the fastest.
    """

    mu: float = 1e-3
    mu_dec: float = 0.1
    mu_inc: float = 10.0
    mu_max: float = 1e10
    jacobian: str = "layerwise"

    def __post_init__(self):
        mu = check_real("mu", self.mu, 0.0, lo_open=True)
        checked = dict(mu=mu, mu_dec=check_real("mu_dec", self.mu_dec, 0.0, 1.0, lo_open=True, hi_open=True),
                       mu_inc=check_real("mu_inc", self.mu_inc, 1.0, lo_open=True),
                       mu_max=check_real("mu_max", self.mu_max, mu, lo_open=True))
        for name, value in checked.items():
            object.__setattr__(self, name, value)
        if self.jacobian not in JACOBIANS:
            raise ValueError(f"jacobian = {self.jacobian!r} is invalid; allowed: 'layerwise', 'jacrev', 'jacfwd'")

    def options(self) -> dict:
        return dict(mu=self.mu, mu_dec=self.mu_dec, mu_inc=self.mu_inc, mu_max=self.mu_max)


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


# ---------------------------------------------------------------------------------- LM
def train_lm(net: MLP, data: TrainingData, stop: StopRule = LM_STOP, settings: LMSettings = LMSettings(), *,
             theta0=None, seed=0, record_params: bool = False, num_threads: int | str | None = 1,
             verbose: bool = False) -> TrainResult:
    """Levenberg–Marquardt training with early stopping, as MATLAB's ``trainlm``.

    Parameters
    ----------
    net : MLP
        Architecture.
    data : TrainingData
        Training set, optional validation set (early stopping) and test set (only monitored), and the
        optional ``target_scale`` of the ``*_mse_orig`` records.
    stop : StopRule
        When to stop; default :data:`LM_STOP` (``trainlm``'s: 1000 epochs, ``min_grad`` 1e-7, ``max_fail`` 6).
    settings : LMSettings
        Damping schedule (``mu``, ``mu_dec``, ``mu_inc``, ``mu_max``) and Jacobian method; default ``trainlm``'s.
    theta0 : array_like, shape (n_params,), optional
        Initial parameters; default ``net.init_params(seed)`` (Nguyen–Widrow).
    seed : int or None
        Seed of the initialization when ``theta0`` is None.
    record_params : bool
        Keep the parameters of every epoch in :attr:`TrainResult.theta_history`.
    num_threads : int, "auto" or None
        Torch intra-op threads during the call (restored afterwards); None leaves them as is.
        Default 1: the same seed then gives bit-identical weights on any load, because with two
        threads BLAS orders its floating-point sums differently (the trajectories differ at the
        1e-8 level after a few epochs and then diverge). ``"auto"``: 2 threads for large problems
        (``N * n_out * n_params >= 1e6``; the paper's is 3.8e6) on an idle machine, else 1 (see
        :func:`cranelib.nn.training.resolve_threads`): faster, reproducible only per thread count.
        The number used is in ``options["num_threads"]``.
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
    session = _Session(net, data, theta0, seed)
    check_type("stop", stop, StopRule)
    check_type("settings", settings, LMSettings)
    stepper = _LMStepper(net, _gn_function(net, settings.jacobian), session, settings)
    options = dict(**settings.options(), **stop.options(), jacobian=settings.jacobian, seed=seed)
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
    """The Levenberg–Marquardt part of :func:`train_lm` (a stepper of :func:`cranelib.nn.training.loop.run_epochs`).

    Holds, between :meth:`evaluate` and :meth:`step`, ``J^T J``, ``J^T e`` and the SSE at the current
    parameters; the damping and its per-epoch record are a :class:`DampingLog`.
    """

    def __init__(self, net: MLP, gn, session: _Session, settings: LMSettings):
        self.net, self.gn, self.X, self.Y, self.n_res = net, gn, session.X, session.Y, session.n_res
        # the layer-wise Gauss-Newton matrix is solved in its own parameter order (no 500x500 gather)
        self.inv_perm = gn.inv_perm if isinstance(gn, _LayerwiseGN) else None
        self.mu_dec, self.mu_inc = settings.mu_dec, settings.mu_inc
        self.damping = DampingLog(settings.mu, settings.mu_max)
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
