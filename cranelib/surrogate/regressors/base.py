"""The regressor protocol shared by every surrogate regressor, and the checked reader of its saved arrays.

A regressor maps the ``n_in`` inputs (physical units, one configuration per row) to the ``p`` KL
coordinates ``eta`` (unit variance each, :meth:`cranelib.kl.KLExpansion.transform`). It has

* ``name`` (class attribute): its registry id, stored in the surrogate file (key ``regressor``);
* ``fit(X, eta, *, seed)``: train on all the rows given; returns ``self``;
* ``predict(X)``: ``(n, p)`` coordinates, a pure function of the fitted arrays;
* ``to_arrays()``: every fitted quantity as plain numeric/string arrays (no object arrays);
* ``from_arrays(reader)`` (class method): rebuild it from those arrays, checking each through the
  :class:`ArrayReader` (a bad array raises the file format's one-line :class:`FormatError`). A regressor
  rebuilt from its arrays predicts bit-identically to the fitted one.

Optional: ``uses_split`` (it divides all rows itself and has ``split_indices``), ``uses_eigenvalues``
(``fit`` takes the KL eigenvalues), ``predict_into(X, out)``; a trained network also has ``train_result``,
``restart_index`` and ``restart_scores``; a feed-forward network has ``network_parts()`` (its weights and
the affine maps around them, for :mod:`cranelib.surrogate.browser`).
"""

from __future__ import annotations

import os

import numpy as np

from ..._common.validation import as_2d_finite

__all__ = ["Regressor", "ArrayReader", "FormatError", "check_training_data", "standardize_fit", "standardized_pair",
           "one_blas_thread"]


class FormatError(ValueError):
    """A file is not a readable cranelib surrogate file: ``"not a cranelib surrogate file: <path>: <why>"``
    (``kind = "ensemble"``: ``"not a cranelib ensemble file: ..."``)."""

    def __init__(self, path, why: str, kind: str = "surrogate"):
        super().__init__(f"not a cranelib {kind} file: {os.fspath(path)!r}: {why}")
        self.path, self.why, self.kind = os.fspath(path), why, kind


#: A column whose spread (max - min) is at most this fraction of its magnitude is constant: what is left
#: is rounding (e.g. 5.7e-14 around 97.9), not variation a regressor can learn from.
CONSTANT_SPREAD = 1e-12


class Regressor:
    """Base class of the surrogate regressors (see the module docstring for the protocol)."""

    name: str = ""
    #: Whether :meth:`cranelib.surrogate.Surrogate.fit` hands this regressor all rows and the ``split``
    #: fractions (it divides them itself: the paper's train/validation/test division with early stopping)
    #: instead of the training rows only; it then has ``split_indices`` after ``fit``.
    uses_split: bool = False
    #: Whether ``fit`` takes ``eigenvalues=`` (the KL eigenvalues of the ``p`` coordinates).
    uses_eigenvalues: bool = False

    def fit(self, X, eta, *, seed=None) -> "Regressor":  # pragma: no cover - interface
        raise NotImplementedError

    def predict(self, X) -> np.ndarray:  # pragma: no cover - interface
        raise NotImplementedError

    def predict_into(self, X, out) -> np.ndarray:
        """:meth:`predict` written into ``out`` (shape ``(n, p)``); regressors may do it without a copy."""
        out[...] = np.asarray(self.predict(X), dtype=np.float64)
        return out

    def to_arrays(self) -> dict:  # pragma: no cover - interface
        raise NotImplementedError

    @classmethod
    def from_arrays(cls, reader: "ArrayReader") -> "Regressor":  # pragma: no cover - interface
        raise NotImplementedError

    def network_parts(self) -> dict:
        """The fitted network as plain arrays: ``eta = net((X - x_shift) / x_scale) * y_scale + y_shift``.

        Returns
        -------
        dict
            ``activation`` (``"sigmoid"`` or ``"tanh"``, every hidden layer; the output layer is linear),
            ``layers`` (list of ``(W, b)``, ``W`` of shape ``(n_out, n_in)``: a layer maps ``z`` to
            ``W @ z + b``), ``x_shift``, ``x_scale`` (shape ``(n_in,)``, input units) and ``y_shift``,
            ``y_scale`` (shape ``(p,)``, units of the KL coordinates).

        Raises
        ------
        ValueError
            For a regressor that is not a feed-forward network (``gp``, ``pce``, ``rbf``) or is not fitted.
        """
        raise ValueError(f"regressor = {self.name!r} is not a feed-forward network; allowed: "
                         "'lm-mlp-fast', 'lm-mlp', 'mlp-lbfgs'")

    def _check_fitted(self):
        if not getattr(self, "fitted_", False):
            raise ValueError(f"regressor {self.name!r} is not fitted; call fit(X, eta) first")


class ArrayReader:
    """Checked access to the arrays of a surrogate file: every check failure is one :class:`FormatError`.

    Parameters
    ----------
    arrays : dict of ndarray
        The arrays, keys without ``prefix``.
    path : str or os.PathLike
        The file (named in the errors).
    prefix : str
        Prefix of the keys in the file (``"reg_"`` for a regressor's arrays), used in the messages.
    """

    def __init__(self, arrays: dict, path, prefix: str = "", kind: str = "surrogate"):
        self.arrays = arrays
        self.path = path
        self.prefix = prefix
        self.kind = kind

    def fail(self, why: str) -> FormatError:
        """The :class:`FormatError` of this file for reason ``why`` (to raise)."""
        return FormatError(self.path, why, self.kind)

    def reraise(self, exc: ValueError, what: str):
        """Raise ``exc`` if it is a :class:`FormatError`, else a :class:`FormatError` ``"<what> (<exc>)"``."""
        if isinstance(exc, FormatError):
            raise exc
        raise self.fail(f"{what} ({exc})") from None

    def sub(self, prefix: str) -> "ArrayReader":
        """A reader of the arrays whose keys start with ``prefix`` (the prefix stripped)."""
        n = len(prefix)
        return ArrayReader({k[n:]: v for k, v in self.arrays.items() if k.startswith(prefix)}, self.path,
                           self.prefix + prefix, self.kind)

    def has(self, key) -> bool:
        return key in self.arrays

    def _q(self, key) -> str:
        return repr(self.prefix + key)

    def need(self, key) -> np.ndarray:
        """The array ``key``, whatever its dtype and shape."""
        if key not in self.arrays:
            raise self.fail(f"missing key {self._q(key)}")
        return self.arrays[key]

    def floats(self, key, shape=None, ndim=None) -> np.ndarray:
        """A finite float64 array of the given ``shape`` (``None`` entries: any length) or ``ndim``."""
        v = self.need(key)
        if v.dtype != np.float64:
            raise self.fail(f"{self._q(key)} must be float64, got {v.dtype}")
        if ndim is not None and v.ndim != ndim:
            raise self.fail(f"{self._q(key)} must be {ndim}-D, got shape {v.shape}")
        if shape is not None and (len(shape) != v.ndim or any(s is not None and s != n for s, n in zip(shape, v.shape))):
            raise self.fail(f"{self._q(key)} has shape {v.shape}, expected {tuple(shape)}")
        if not np.all(np.isfinite(v)):
            raise self.fail(f"{self._q(key)} contains NaN or inf")
        return v

    def positive(self, key, shape=None, ndim=None) -> np.ndarray:
        v = self.floats(key, shape, ndim)
        if not np.all(v > 0):
            raise self.fail(f"{self._q(key)} must be positive")
        return v

    def integer(self, key, lo=None, hi=None) -> int:
        v = self.need(key)
        if v.shape != () or v.dtype.kind not in "iu":
            raise self.fail(f"{self._q(key)} must be an integer scalar, got dtype {v.dtype} shape {v.shape}")
        i = int(v)
        if (lo is not None and i < lo) or (hi is not None and i > hi):
            raise self.fail(f"{self._q(key)} = {i} out of range {lo}..{hi}")
        return i

    def ints(self, key, ndim=1) -> np.ndarray:
        v = self.need(key)
        if v.ndim != ndim or (v.size and v.dtype.kind not in "iu"):
            raise self.fail(f"{self._q(key)} must be a {ndim}-D integer array, got dtype {v.dtype} shape {v.shape}")
        return v.astype(np.int64)

    def text(self, key, allowed=None) -> str:
        v = self.need(key)
        if v.shape != () or v.dtype.kind != "U":
            raise self.fail(f"{self._q(key)} must be a string scalar, got dtype {v.dtype} shape {v.shape}")
        s = str(v)
        if allowed is not None and s not in allowed:
            raise self.fail(f"{self._q(key)} = {s!r}, allowed {sorted(allowed)}")
        return s

    def names(self, key, n: int) -> list:
        """``n`` strings (a 1-D string array of length ``n``)."""
        v = self.arrays.get(key)
        if v is None or v.shape != (n,) or v.dtype.kind != "U":
            raise self.fail(f"{self._q(key)} must be {n} strings"
                            + ("" if v is None else f", got dtype {v.dtype} shape {v.shape}"))
        return [str(s) for s in v]


def check_training_data(X, eta):
    """Check the training data of a regressor before it is fitted; return ``(X, eta)`` as float64 arrays.

    Refused, each with a one-line ``ValueError`` naming the rows or columns: non-finite or non-2-D data,
    ``X`` and ``eta`` of different row counts, fewer rows than ``n_in + 1`` (a fit through so few
    points interpolates anything and reports nothing), two identical rows of ``X`` (copies of one
    configuration: after a split they sit on both sides and make the held-out error optimistic; drop
    them, e.g. with ``numpy.unique(X, axis=0, return_index=True)``), and a column of ``X`` or ``eta`` whose
    spread is at most :data:`CONSTANT_SPREAD` of its magnitude (constant but for rounding).
    """
    X = as_2d_finite("X", X)
    eta = as_2d_finite("eta", eta)
    n, d = X.shape
    if eta.shape[0] != n:
        raise ValueError(f"eta has {eta.shape[0]} rows but X has {n}; they must match (one row per configuration)")
    if n < d + 1:
        raise ValueError(f"X has {n} training rows for {d} inputs; allowed: at least n_in + 1 = {d + 1} rows")
    _, inverse, counts = np.unique(X, axis=0, return_inverse=True, return_counts=True)
    if np.any(counts > 1):
        inverse = inverse.reshape(-1)
        g = inverse[int(np.flatnonzero(counts[inverse] > 1)[0])]  # the group of the first copied row
        rows = np.flatnonzero(inverse == g)
        n_dup = int(np.sum(counts[counts > 1] - 1))
        raise ValueError(f"X rows {int(rows[0])} and {int(rows[1])} are identical ({n_dup} duplicated row(s) in all); "
                         "allowed: distinct configurations (drop the copies, e.g. numpy.unique(X, axis=0, "
                         "return_index=True))")
    for name, A in (("X", X), ("eta", eta)):
        spread = A.max(axis=0) - A.min(axis=0)
        scale = np.abs(A).max(axis=0)
        bad = np.flatnonzero(~(spread > CONSTANT_SPREAD * scale))
        if bad.size:
            j = int(bad[0])
            raise ValueError(f"column {j} of {name} (training data) is constant (spread {spread[j]:.3g} around {A[0, j]:.6g}, "
                             f"at most {CONSTANT_SPREAD:g} of its size: rounding only); allowed: columns that vary")
    return X, eta


def standardize_fit(A: np.ndarray, name: str):
    """Column means and standard deviations of ``A`` (ValueError naming a constant column)."""
    mean = A.mean(axis=0)
    std = A.std(axis=0)
    bad = np.flatnonzero(~(std > 0))
    if bad.size:
        raise ValueError(f"column {int(bad[0])} of {name} is constant; allowed: columns with a nonzero spread")
    return mean, std


def one_blas_thread():
    """Context manager limiting BLAS/OpenMP to one thread: the small dense solves of the regressors are
    many times slower with two threads on a loaded machine, and one thread makes their results
    independent of the machine's thread count."""
    from threadpoolctl import threadpool_limits

    return threadpool_limits(limits=1)


def standardized_pair(reg, X, eta):
    """Check ``X`` and ``eta``, store their column means and standard deviations on ``reg``
    (``x_mean, x_std, y_mean, y_std``) and return the standardized ``(Z, Y)``."""
    X = as_2d_finite("X", X)
    eta = as_2d_finite("eta", eta)
    reg.x_mean, reg.x_std = standardize_fit(X, "X")
    reg.y_mean, reg.y_std = standardize_fit(eta, "eta")
    return (X - reg.x_mean) / reg.x_std, (eta - reg.y_mean) / reg.y_std
