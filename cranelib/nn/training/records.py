"""The record of a training run (:class:`TrainResult`) and the stop reasons (:data:`STOP_REASONS`)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["STOP_REASONS", "TrainResult"]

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
        MSE per epoch (see the :mod:`cranelib.nn.training.lm` docstring); ``None`` for a set that was not given.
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
