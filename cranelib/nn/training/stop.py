"""The stopping rule shared by the trainers (MATLAB ``trainlm``'s criteria, checked in its order)."""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass

from ..._common.validation import as_positive_int, check_real

__all__ = ["StopRule"]


@dataclass(frozen=True)
class StopRule:
    """When a trainer stops; the defaults are MATLAB ``trainlm``'s (the paper's).

    Every field is checked on construction (one-line ValueErrors naming it); derive a variant with
    :meth:`replace`, e.g. ``ADAM_STOP.replace(epochs=10)``. Each trainer has its own default rule
    (:data:`cranelib.nn.training.LM_STOP`, ``ADAM_STOP``, ``FAST_LM_STOP``).

    Parameters
    ----------
    epochs : int
        Maximum number of epochs (>= 0). Default 1000.
    min_grad : float
        Stop when the gradient norm (LM: ``||J^T e||``; Adam: ``||grad(SSE/2)||``) falls below it (>= 0).
        Default 1e-7.
    max_fail : int
        Stop after ``max_fail`` consecutive epochs without a new best validation MSE (>= 1). Default 6.
    goal : float
        Stop when the training MSE is ``<= goal`` (>= 0). Default 0.
    max_time : float
        Stop after this many seconds of wall-clock time (> 0). Default: no limit.
    """

    epochs: int = 1000
    min_grad: float = 1e-7
    max_fail: int = 6
    goal: float = 0.0
    max_time: float = math.inf

    def __post_init__(self):
        checked = dict(
            epochs=as_positive_int("epochs", self.epochs, 0),
            min_grad=check_real("min_grad", self.min_grad, 0.0),
            max_fail=as_positive_int("max_fail", self.max_fail, 1),
            goal=check_real("goal", self.goal, 0.0),
            max_time=check_real("max_time", self.max_time, 0.0, lo_open=True),
        )
        for name, value in checked.items():
            object.__setattr__(self, name, value)

    def replace(self, **changes) -> StopRule:
        """This rule with some fields changed (checked again)."""
        return dataclasses.replace(self, **changes)

    def options(self) -> dict:
        """The fields as a dict (recorded in :attr:`TrainResult.options`)."""
        return dict(epochs=self.epochs, min_grad=self.min_grad, max_fail=self.max_fail, goal=self.goal,
                    max_time=self.max_time)

    def reason(self, epoch, train_mse, grad_norm, t0, val_fail, method_reason=None):
        """The key of :data:`cranelib.nn.training.STOP_REASONS` that stops training at the start of ``epoch``, or None.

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
