"""Regressors of the KL coordinates for :class:`cranelib.surrogate.Surrogate`, one module each.

=========== ======================================================== ===================
id          regressor                                                module
=========== ======================================================== ===================
lm-mlp-fast the paper's MLP, our faster LM, curve-weighted (default) :mod:`.lm_mlp_fast`
lm-mlp      the paper's MLP, MATLAB ``trainlm``, early stopping      :mod:`.lm_mlp`
mlp-lbfgs   the same MLP, L-BFGS on standardized data                :mod:`.mlp_lbfgs`
gp          scikit-learn GP per coordinate, anisotropic Matérn       :mod:`.gp`
pce         chaospy polynomial chaos on the input distribution       :mod:`.pce`
rbf         scipy ``RBFInterpolator`` on standardized inputs         :mod:`.rbf`
=========== ======================================================== ===================

The protocol (``fit``, ``predict``, ``to_arrays`` / ``from_arrays``) is in :mod:`.base`.
"""

from __future__ import annotations

import inspect
import time

import numpy as np

from .base import ArrayReader, FormatError, Regressor, check_training_data
from .gp import GPRegressor
from .lm_mlp import DEFAULT_SPLIT, LMMLPRegressor
from .lm_mlp_fast import FastLMMLPRegressor
from .mlp_lbfgs import MLPLBFGSRegressor
from .pce import PCERegressor
from .rbf import RBFRegressor
from ...nn.training import divide_rows, split_sizes

__all__ = ["REGRESSORS", "Regressor", "ArrayReader", "FormatError", "make_regressor", "fit_on_rows", "check_split", "DEFAULT_SPLIT",
           "GPRegressor", "LMMLPRegressor", "FastLMMLPRegressor", "MLPLBFGSRegressor", "PCERegressor", "RBFRegressor"]

#: Registry: id -> class (the ids stored in surrogate files).
REGRESSORS = {c.name: c for c in (FastLMMLPRegressor, LMMLPRegressor, MLPLBFGSRegressor, GPRegressor, PCERegressor, RBFRegressor)}


def make_regressor(regressor, options=None) -> Regressor:
    """An unfitted regressor from its id (with ``options`` for its constructor) or a :class:`Regressor` instance."""
    if isinstance(regressor, Regressor):
        if options:
            raise ValueError("regressor options cannot be given with a regressor object; set them on the object")
        return regressor
    if not isinstance(regressor, str) or regressor not in REGRESSORS:
        raise ValueError(f"regressor = {regressor!r} is invalid; allowed: {', '.join(map(repr, REGRESSORS))} "
                         "or a cranelib.surrogate.regressors.Regressor object")
    cls = REGRESSORS[regressor]
    params = inspect.signature(cls.__init__).parameters
    allowed = [k for k, v in params.items() if k != "self" and v.kind is not inspect.Parameter.VAR_KEYWORD]
    open_kw = any(v.kind is inspect.Parameter.VAR_KEYWORD for v in params.values())
    bad = [k for k in (options or {}) if k not in allowed]
    if bad and not open_kw:
        raise ValueError(f"regressor_options key {bad[0]!r} is invalid for regressor {regressor!r}; allowed: "
                         f"{', '.join(allowed)}")
    return cls(**(options or {}))


def fit_on_rows(reg: Regressor, X, eta, split, seed, eigenvalues=None):
    """Fit ``reg`` and return ``(split_indices or None, training rows, record)``.

    A regressor with ``uses_split`` gets all rows and the ``split`` fractions (default :data:`DEFAULT_SPLIT`)
    and divides them itself; any other trains on all rows, or on the training rows of a seeded ``split``
    division. ``eigenvalues`` (the KL eigenvalues of the ``p`` coordinates) go to regressors with
    ``uses_eigenvalues``. The record holds ``train_time_s`` and, for a trained network, its epochs, stop
    reason and restarts.
    """
    X, eta = check_training_data(X, eta)
    Ns = X.shape[0]
    kw = {"seed": seed, "eigenvalues": eigenvalues} if reg.uses_eigenvalues else {"seed": seed}
    t0 = time.perf_counter()
    if reg.uses_split:
        reg.fit(X, eta, split=DEFAULT_SPLIT if split is None else split, **kw)
        idx = reg.split_indices
        rows = idx["train"]
    else:
        idx, rows = None, np.arange(Ns)
        if split is not None:
            idx = divide_rows(Ns, split, np.random.SeedSequence(seed).spawn(2)[0])
            rows = idx["train"]
        reg.fit(X[rows], eta[rows], **kw)
    record = {"train_time_s": time.perf_counter() - t0}
    res = getattr(reg, "train_result", None)
    if res is not None:  # a trained network: its epochs, stop reason and restarts
        record.update(history=res.history, best_epoch=res.best_epoch, n_epochs=res.epochs,
                      stop_reason=res.stop_reason, trainer=res.method, restart_index=reg.restart_index,
                      restart_val_mse=reg.restart_scores)
    return idx, rows, record


def check_split(regressor: Regressor, n_rows: int, split) -> None:
    """Refuse a ``split`` that ``regressor`` cannot use on ``n_rows`` rows (before any fitting)."""
    if split is not None or regressor.uses_split:
        split_sizes(n_rows, DEFAULT_SPLIT if split is None else split)
