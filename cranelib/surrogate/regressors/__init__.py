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

import time

import numpy as np

from .base import ArrayReader, Regressor, check_training_data
from .gp import GPRegressor
from .lm_mlp import LMMLPRegressor
from .lm_mlp_fast import FastLMMLPRegressor
from .mlp_lbfgs import MLPLBFGSRegressor
from .pce import PCERegressor
from .rbf import RBFRegressor

__all__ = ["REGRESSORS", "Regressor", "ArrayReader", "make_regressor", "regressor_for", "fit_on_rows", "GPRegressor", "LMMLPRegressor", "FastLMMLPRegressor",
           "MLPLBFGSRegressor", "PCERegressor", "RBFRegressor"]

#: Registry: id -> class (the ids stored in surrogate files; ``lm-mlp`` is trained by ``Surrogate.fit`` itself).
REGRESSORS = {c.name: c for c in (FastLMMLPRegressor, LMMLPRegressor, MLPLBFGSRegressor, GPRegressor, PCERegressor, RBFRegressor)}


def make_regressor(regressor, options=None) -> Regressor:
    """An unfitted regressor from its id (with ``options`` for its constructor) or a :class:`Regressor` instance."""
    if isinstance(regressor, Regressor):
        if options:
            raise ValueError("regressor options cannot be given with a regressor object; set them on the object")
        return regressor
    if regressor not in REGRESSORS or regressor == "lm-mlp":
        raise ValueError(f"regressor = {regressor!r} is invalid; allowed: {', '.join(map(repr, REGRESSORS))} "
                         "or a cranelib.surrogate.regressors.Regressor object")
    cls = REGRESSORS[regressor]
    import inspect

    allowed = [k for k in inspect.signature(cls.__init__).parameters if k != "self"]
    bad = [k for k in (options or {}) if k not in allowed]
    if bad:
        raise ValueError(f"regressor_options key {bad[0]!r} is invalid for regressor {regressor!r}; allowed: "
                         f"{', '.join(allowed)}")
    return cls(**(options or {}))


_NETWORK_DEFAULTS = {"hidden": (10, 10, 10, 10), "activation": "sigmoid", "trainer": "lm", "restarts": 1, "n_jobs": "auto"}


def regressor_for(regressor, options, trainer_options, **network):
    """``(is_lm, regressor)`` for :meth:`cranelib.surrogate.Surrogate.fit`: ``(True, None)`` for the paper's
    network, else an unfitted regressor; refuses settings that belong to the other kind."""
    is_lm = isinstance(regressor, str) and regressor == "lm-mlp"
    if is_lm:
        if options:
            raise ValueError("regressor_options are for the other regressors; the network takes hidden, "
                             "activation, trainer and trainer options")
        return True, None
    reg = make_regressor(regressor, options)
    if trainer_options:
        raise ValueError(f"trainer options {sorted(trainer_options)} apply to regressor 'lm-mlp' only; "
                         "use regressor_options")
    if isinstance(network.get("hidden"), list):
        network["hidden"] = tuple(network["hidden"])
    given = {k: v for k, v in network.items() if v != _NETWORK_DEFAULTS[k]}
    if given:
        raise ValueError(f"{', '.join(f'{k} = {v!r}' for k, v in given.items())}: network settings of regressor "
                         f"'lm-mlp'; allowed with regressor {reg.name!r}: the defaults (set the regressor's own in "
                         "regressor_options)")
    return False, reg


def fit_on_rows(reg: Regressor, X, eta, split, seed, eigenvalues=None):
    """Fit ``reg`` on all rows, or on the training rows of a seeded ``split`` division; returns
    ``(split_indices or None, training rows, record)``. ``eigenvalues`` (the KL eigenvalues of the
    ``p`` coordinates) go to regressors with ``uses_eigenvalues``."""
    from .lm_mlp import split_sizes

    X, eta = check_training_data(X, eta)
    Ns = X.shape[0]
    idx, rows = None, np.arange(Ns)
    if split is not None:
        n_train, n_val, _ = split_sizes(Ns, split)
        perm = np.random.default_rng(np.random.SeedSequence(seed).spawn(2)[0]).permutation(Ns)
        idx = {"train": np.sort(perm[:n_train]), "val": np.sort(perm[n_train:n_train + n_val]),
               "test": np.sort(perm[n_train + n_val:])}
        rows = idx["train"]
    t0 = time.perf_counter()
    if getattr(reg, "uses_eigenvalues", False):
        reg.fit(X[rows], eta[rows], seed=seed, eigenvalues=eigenvalues)
    else:
        reg.fit(X[rows], eta[rows], seed=seed)
    record = {"train_time_s": time.perf_counter() - t0}
    res = getattr(reg, "train_result", None)
    if res is not None:  # a trained network: its epochs, stop reason and restarts
        record.update(history=res.history, best_epoch=res.best_epoch, n_epochs=res.epochs,
                      stop_reason=res.stop_reason, trainer=res.method, restart_index=reg.restart_index,
                      restart_val_mse=reg.restart_scores)
    return idx, rows, record
