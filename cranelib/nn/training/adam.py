"""Full-batch Adam: the first-order baseline of :func:`cranelib.nn.training.lm.train_lm`.

Same set-up, stopping rule and best-validation logic as the Levenberg–Marquardt trainer (shared in
:mod:`cranelib.nn.training.loop`); the update is that of ``torch.optim.Adam``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch

from ..._common.validation import check_real
from ..network import MLP
from .data import TrainingData
from .loop import _Session, check_type, run_epochs
from .records import TrainResult
from .stop import StopRule

__all__ = ["AdamSettings", "ADAM_STOP", "train_adam"]

#: The stopping rule of :func:`train_adam`: ``trainlm``'s except ``max_fail = 50`` (Adam's small steps
#: make single-epoch stalls common, where LM's default is 6).
ADAM_STOP = StopRule(max_fail=50)


@dataclass(frozen=True)
class AdamSettings:
    """The step rule of :func:`train_adam`; checked on construction (one-line ValueErrors naming the field).

    Parameters
    ----------
    lr : float
        Learning rate (> 0). Default 1e-2.
    betas : (float, float)
        Adam moment coefficients, each in [0, 1). Default (0.9, 0.999).
    eps : float
        Denominator offset (> 0). Default 1e-8.
    """

    lr: float = 1e-2
    betas: tuple[float, float] = (0.9, 0.999)
    eps: float = 1e-8

    def __post_init__(self):
        object.__setattr__(self, "lr", check_real("lr", self.lr, 0.0, lo_open=True))
        try:
            b1, b2 = (float(b) for b in self.betas)
        except (TypeError, ValueError):
            raise ValueError(f"betas = {self.betas!r} is invalid; allowed: two numbers in [0, 1)") from None
        check_real("betas[0]", b1, 0.0, 1.0, hi_open=True)
        check_real("betas[1]", b2, 0.0, 1.0, hi_open=True)
        object.__setattr__(self, "betas", (b1, b2))
        object.__setattr__(self, "eps", check_real("eps", self.eps, 0.0, lo_open=True))

    def options(self) -> dict:
        return dict(lr=self.lr, betas=self.betas, eps=self.eps)


def train_adam(net: MLP, data: TrainingData, stop: StopRule = ADAM_STOP, settings: AdamSettings = AdamSettings(), *,
               theta0=None, seed=0, record_params: bool = False, num_threads: int | str | None = 1,
               verbose: bool = False) -> TrainResult:
    """Full-batch Adam on the training MSE, with the same stopping and best-validation logic as
    :func:`cranelib.nn.training.lm.train_lm`.

    The update is that of ``torch.optim.Adam`` (bias-corrected first and second moments),
    written out so that no optimizer object is needed (the first ``torch.optim`` optimizer of a
    process pays for slow imports).

    Parameters
    ----------
    net, data, theta0, seed, record_params, num_threads, verbose
        As in :func:`cranelib.nn.training.lm.train_lm`.
    stop : StopRule
        Default :data:`ADAM_STOP`; ``min_grad`` is compared with ``||grad(SSE/2)||`` (the scale of LM's
        ``||J^T e||``), one epoch is one full-batch step.
    settings : AdamSettings
        Learning rate, moment coefficients, denominator offset.

    Returns
    -------
    TrainResult
        ``mu``, ``n_rejected`` and ``accepted`` are None.
    """
    session = _Session(net, data, theta0, seed)
    check_type("stop", stop, StopRule)
    check_type("settings", settings, AdamSettings)
    options = dict(**settings.options(), **stop.options(), seed=seed)
    b1, b2 = settings.betas
    return run_epochs(session, _AdamStepper(net, session, settings.lr, b1, b2, settings.eps), stop, options,
                      method="adam", num_threads=num_threads, record_params=record_params, verbose=verbose)


class _AdamStepper:
    """Full-batch Adam (Kingma & Ba 2015, as ``torch.optim.Adam`` without weight decay); a stepper
    of :func:`cranelib.nn.training.loop.run_epochs`."""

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
