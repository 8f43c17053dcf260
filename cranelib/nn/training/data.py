"""The data of a training call (:class:`TrainingData`) and MATLAB ``dividerand``'s random division of rows."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["TrainingData", "divide_rows", "split_sizes"]


@dataclass(frozen=True)
class TrainingData:
    """Training, validation and test sets of one training call, with the targets' scale.

    The arrays are checked by the trainer against the network (shapes, finiteness, pairs given
    together; one-line ValueErrors naming ``X_train``, ``Y_val``, ...), and converted to float64.

    Parameters
    ----------
    X_train, Y_train : array_like, shapes (N, n_in), (N, n_out)
        Training inputs and targets (normally normalized). Finite.
    X_val, Y_val : array_like, optional
        Validation set for early stopping; without it, training stops on the other criteria and the
        last epoch is returned.
    X_test, Y_test : array_like, optional
        Test set, only monitored (recorded in :attr:`TrainResult.test_mse`).
    target_scale : array_like, shape (n_out,), optional
        Positive per-output factors; if given, the MSE of the residual times these factors is also
        recorded (``*_mse_orig``): with ``target_scale = data_max - data_min`` of min–max normalized
        targets this is the MSE in the targets' original units. Training itself always minimizes the
        SSE of the targets as given.
    """

    X_train: Any
    Y_train: Any
    X_val: Any = None
    Y_val: Any = None
    X_test: Any = None
    Y_test: Any = None
    target_scale: Any = None

    @classmethod
    def from_rows(cls, X, Y, rows: dict, target_scale=None) -> TrainingData:
        """The sets ``X[rows[k]], Y[rows[k]]`` for ``k`` in ``"train"``, ``"val"``, ``"test"`` (e.g. of
        :func:`divide_rows`); a missing or empty ``"val"`` / ``"test"`` entry gives no such set."""
        def pick(key):
            idx = rows.get(key)
            if idx is None or len(idx) == 0:
                return None, None
            return X[idx], Y[idx]

        if "train" not in rows:
            raise ValueError(f"rows has keys {sorted(rows)}; a 'train' entry is required")
        return cls(X[rows["train"]], Y[rows["train"]], *pick("val"), *pick("test"), target_scale=target_scale)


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

