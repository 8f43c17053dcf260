"""The regressor protocol shared by every surrogate regressor, and the checked reader of its saved arrays.

A regressor maps the ``n_in`` inputs (physical units, one configuration per row) to the ``p`` KL
coordinates ``eta`` (unit variance each, :meth:`cranelib.kl.KLExpansion.transform`). It has

* ``name`` (class attribute): its registry id, stored in the surrogate file (key ``regressor``);
* ``fit(X, eta, *, seed)``: train on all the rows given; returns ``self``;
* ``predict(X)``: ``(n, p)`` coordinates, a pure function of the fitted arrays;
* ``to_arrays()``: every fitted quantity as plain numeric/string arrays (no object arrays);
* ``from_arrays(reader)`` (class method): rebuild it from those arrays, checking each through the
  :class:`ArrayReader` (a bad array raises the file format's one-line error). A regressor rebuilt
  from its arrays predicts bit-identically to the fitted one.
"""

from __future__ import annotations

import numpy as np

from ..._validation import as_2d_finite

__all__ = ["Regressor", "ArrayReader", "check_training_data", "standardize_fit", "standardized_pair",
           "one_blas_thread"]

#: A column whose spread (max - min) is at most this fraction of its magnitude is constant: what is left
#: is rounding (e.g. 5.7e-14 around 97.9), not variation a regressor can learn from.
CONSTANT_SPREAD = 1e-12


class Regressor:
    """Base class of the surrogate regressors (see the module docstring for the protocol)."""

    name: str = ""
    #: Whether :meth:`cranelib.surrogate.Surrogate.fit` hands this regressor the paper's
    #: train/validation/test division (early stopping) instead of all rows.
    uses_split: bool = False

    def fit(self, X, eta, *, seed=None) -> "Regressor":  # pragma: no cover - interface
        raise NotImplementedError

    def predict(self, X) -> np.ndarray:  # pragma: no cover - interface
        raise NotImplementedError

    def to_arrays(self) -> dict:  # pragma: no cover - interface
        raise NotImplementedError

    @classmethod
    def from_arrays(cls, reader: "ArrayReader") -> "Regressor":  # pragma: no cover - interface
        raise NotImplementedError

    def _check_fitted(self):
        if not getattr(self, "fitted_", False):
            raise ValueError(f"regressor {self.name!r} is not fitted; call fit(X, eta) first")


class ArrayReader:
    """Checked access to the ``reg_*`` arrays of a surrogate file.

    Parameters
    ----------
    arrays : dict of ndarray
        The regressor's arrays, keys without the ``reg_`` prefix.
    fail : callable
        ``fail(why)`` returns the file format's ``ValueError`` (``"not a cranelib surrogate file: ..."``).
    """

    def __init__(self, arrays: dict, fail):
        self.arrays = arrays
        self.fail = fail

    def _need(self, key):
        if key not in self.arrays:
            raise self.fail(f"missing key 'reg_{key}'")
        return self.arrays[key]

    def floats(self, key, shape=None, ndim=None) -> np.ndarray:
        """A finite float64 array of the given ``shape`` (``None`` entries: any length) or ``ndim``."""
        v = self._need(key)
        if v.dtype != np.float64:
            raise self.fail(f"'reg_{key}' must be float64, got {v.dtype}")
        if ndim is not None and v.ndim != ndim:
            raise self.fail(f"'reg_{key}' must be {ndim}-D, got shape {v.shape}")
        if shape is not None and (len(shape) != v.ndim or any(s is not None and s != n for s, n in zip(shape, v.shape))):
            raise self.fail(f"'reg_{key}' has shape {v.shape}, expected {tuple(shape)}")
        if not np.all(np.isfinite(v)):
            raise self.fail(f"'reg_{key}' contains NaN or inf")
        return v

    def positive(self, key, shape=None, ndim=None) -> np.ndarray:
        v = self.floats(key, shape, ndim)
        if not np.all(v > 0):
            raise self.fail(f"'reg_{key}' must be positive")
        return v

    def integer(self, key, lo=None, hi=None) -> int:
        v = self._need(key)
        if v.shape != () or v.dtype.kind not in "iu":
            raise self.fail(f"'reg_{key}' must be an integer scalar, got dtype {v.dtype} shape {v.shape}")
        i = int(v)
        if (lo is not None and i < lo) or (hi is not None and i > hi):
            raise self.fail(f"'reg_{key}' = {i} out of range {lo}..{hi}")
        return i

    def ints(self, key, ndim=1) -> np.ndarray:
        v = self._need(key)
        if v.ndim != ndim or (v.size and v.dtype.kind not in "iu"):
            raise self.fail(f"'reg_{key}' must be a {ndim}-D integer array, got dtype {v.dtype} shape {v.shape}")
        return v.astype(np.int64)

    def text(self, key, allowed=None) -> str:
        v = self._need(key)
        if v.shape != () or v.dtype.kind != "U":
            raise self.fail(f"'reg_{key}' must be a string scalar, got dtype {v.dtype} shape {v.shape}")
        s = str(v)
        if allowed is not None and s not in allowed:
            raise self.fail(f"'reg_{key}' = {s!r}, allowed {sorted(allowed)}")
        return s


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
