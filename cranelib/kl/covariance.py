"""Sample moments of a discretized random process: the grid and quadrature weights, the streaming
mean and covariance (Chan's pairwise update), and the convergence curve ``Cov(Ns)`` of Eq. 14
(Trinh 2023, Sec. 3.1). :mod:`cranelib.kl.expansion` builds the KL expansion on these.
"""

from __future__ import annotations

import time
from collections.abc import Iterable

import numpy as np

from .._common.jit import lazy_njit
from .._common.validation import as_real_array

__all__ = ["MomentAccumulator", "covariance_norm_curve", "quadrature_weights", "warmup"]


def _check_grid(t) -> np.ndarray:
    t = np.asarray(t)
    if np.iscomplexobj(t):
        raise ValueError(f"t must be real, got dtype {t.dtype}")
    t = np.asarray(t, dtype=np.float64)
    if t.ndim != 1:
        raise ValueError(f"t must be 1-D, shape (nt,), got shape {t.shape}")
    if t.size < 2:
        raise ValueError(f"t must have at least 2 points, got shape {t.shape}")
    if not np.all(np.isfinite(t)):
        raise ValueError(f"t must be finite, got {int(np.sum(~np.isfinite(t)))} NaN/inf entries")
    dt = np.diff(t)
    if not np.all(dt > 0):
        k = int(np.argmin(dt > 0))
        raise ValueError(
            f"t must be strictly increasing, but t[{k}] = {t[k]!r} >= t[{k + 1}] = {t[k + 1]!r}"
        )
    return t


def quadrature_weights(t, weights="trapezoid") -> np.ndarray:
    """Quadrature weights ``w`` (shape ``(nt,)``) on the grid ``t`` for the discrete inner product.

    Parameters
    ----------
    t : array_like, shape (nt,)
        Strictly increasing grid (nt >= 2), e.g. times in s.
    weights : {"trapezoid", "none", None} or array_like, shape (nt,)
        ``"trapezoid"``: trapezoid rule, ``w_0 = (t_1 - t_0)/2``,
        ``w_k = (t_{k+1} - t_{k-1})/2``, ``w_{nt-1} = (t_{nt-1} - t_{nt-2})/2`` (unit of ``t``).
        ``None`` or ``"none"``: all ones (plain Euclidean inner product, dimensionless).
        An array: user-supplied weights, finite and > 0.

    Returns
    -------
    w : ndarray, shape (nt,)
        The weights, all > 0.
    """
    t = _check_grid(t)
    nt = t.size
    if weights is None or (isinstance(weights, str) and weights.lower() == "none"):
        return np.ones(nt)
    if isinstance(weights, str):
        if weights.lower() != "trapezoid":
            raise ValueError(
                f"weights = {weights!r} is invalid; allowed: 'trapezoid', 'none', None or an array of shape ({nt},)"
            )
        dt = np.diff(t)
        w = np.empty(nt)
        w[0] = 0.5 * dt[0]
        w[-1] = 0.5 * dt[-1]
        w[1:-1] = 0.5 * (dt[:-1] + dt[1:])
        return w
    w = np.asarray(weights, dtype=np.float64)
    if w.shape != (nt,):
        raise ValueError(f"weights must have shape ({nt},) matching t, got shape {w.shape}")
    if not np.all(np.isfinite(w)) or not np.all(w > 0):
        raise ValueError(f"weights must be finite and > 0, got min(weights) = {np.min(w)!r}")
    return w.copy()


def _check_curves(curves, nt: int | None, name: str = "curves", *, allow_1d: bool = False) -> np.ndarray:
    """Validate a block of curves, return a float64 array of shape (n, nt) (or (nt,) if 1-D allowed)."""
    x = as_real_array(name, curves)
    want = "(n, nt)" if nt is None else f"(n, {nt})"
    if x.ndim == 1 and allow_1d:
        if nt is not None and x.shape[0] != nt:
            raise ValueError(f"{name} must have shape {want} or ({nt},), got shape {x.shape}")
    elif x.ndim != 2:
        extra = f" or ({nt},)" if allow_1d else ""
        raise ValueError(f"{name} must be 2-D with shape {want}{extra}, got shape {x.shape}")
    elif nt is not None and x.shape[1] != nt:
        raise ValueError(f"{name} must have shape {want} matching t (nt = {nt}), got shape {x.shape}")
    if not np.all(np.isfinite(x)):
        raise ValueError(f"{name} contains {int(np.sum(~np.isfinite(x)))} NaN/inf entries; all must be finite")
    return x


@lazy_njit("the covariance helpers", 0.5, cache=True)
def _add_upper(m2, m2_b, d, dc):
    """``m2[j, i] += m2_b[j, i] + d[j] dc[i]`` on the upper triangle (``i >= j``), in place, one pass."""
    nt = m2.shape[0]
    for j in range(nt):
        dj = d[j]
        for i in range(j, nt):
            m2[j, i] = m2[j, i] + (m2_b[j, i] + dj * dc[i])


@lazy_njit("the covariance helpers", 0.5, cache=True)
def _mirror_upper(m2):
    """Copy the upper triangle of ``m2`` onto its lower one, in place (tiles of 64 x 64 for the cache)."""
    nt = m2.shape[0]
    for j0 in range(0, nt, 64):
        for i0 in range(j0, nt, 64):
            for j in range(j0, min(j0 + 64, nt)):
                for i in range(max(i0, j + 1), min(i0 + 64, nt)):
                    m2[i, j] = m2[j, i]


@lazy_njit("the covariance helpers", 0.5, cache=True)
def _pack_upper(m2):
    """The upper triangle of ``m2``, row by row, as one vector of ``nt (nt + 1) / 2`` values."""
    nt = m2.shape[0]
    out = np.empty(nt * (nt + 1) // 2)
    k = 0
    for j in range(nt):
        for i in range(j, nt):
            out[k] = m2[j, i]
            k += 1
    return out


@lazy_njit("the covariance helpers", 0.5, cache=True)
def _unpack_upper(packed, nt):
    """The ``(nt, nt)`` matrix whose upper triangle :func:`_pack_upper` packed (lower triangle not filled)."""
    m2 = np.empty((nt, nt))
    k = 0
    for j in range(nt):
        for i in range(j, nt):
            m2[j, i] = packed[k]
            k += 1
    return m2


def _gram_upper(xc: np.ndarray) -> np.ndarray:
    """``xc.T @ xc`` with only its upper triangle filled (one BLAS ``dsyrk``, the product NumPy runs for
    ``xc.T @ xc`` before it mirrors it), C-ordered."""
    import scipy.linalg.blas  # lazy: scipy.linalg takes 0.2 s to import

    xc = np.asarray(xc, dtype=np.float64)
    # dsyrk on the F-ordered nt x n view: its lower triangle, transposed, is the C-ordered upper one
    return scipy.linalg.blas.dsyrk(1.0, xc.T, trans=0, lower=1).T


class MomentAccumulator:
    """Running sample count, mean and centred cross-product matrix ``M2 = sum (x - mean)(x - mean)^T``.

    Chunks are merged with the pairwise update of Chan, Golub & LeVeque (1979):
    with chunk statistics ``(n_b, mean_b, M2_b)`` computed by two passes over the chunk,

        ``n = n_a + n_b``, ``delta = mean_b - mean_a``, ``mean = mean_a + delta n_b / n``,
        ``M2 = M2_a + M2_b + delta delta^T n_a n_b / n``.

    Only the upper triangle of ``M2`` is updated (a chunk's ``M2_b`` from one ``dsyrk``, the update in one
    compiled pass); :attr:`m2` mirrors it when read, so it is exactly symmetric. An update and a merge of the
    same chunk give the same bits. Memory is O(nt²) independent of the number of samples.
    """

    def __init__(self, nt: int):
        self.nt = nt
        self.n = 0
        self.mean = np.zeros(nt)
        self.m2 = np.zeros((nt, nt))

    @property
    def m2(self) -> np.ndarray:
        """``M2``, shape ``(nt, nt)``, exactly symmetric."""
        if not self._full:
            _mirror_upper(self._m2)
            self._full = True
        return self._m2

    @m2.setter
    def m2(self, value: np.ndarray) -> None:
        self._m2, self._full = value, True

    def update(self, x: np.ndarray, name: str = "curves") -> None:
        """Add the curves ``x`` (rows, shape ``(nb, nt)``); ``name`` is what an error calls them."""
        nb = x.shape[0]
        if nb == 0:
            return
        mean_b = x.mean(axis=0)
        m2_b = _gram_upper(x - mean_b)
        self._check_overflow(nb, mean_b, m2_b, x, name)
        self._add(nb, mean_b, m2_b)  # a new array: consumed

    def _check_overflow(self, nb: int, mean_b, m2_b, x, name: str) -> None:
        """Refuse, before the moments change, curves whose covariance overflows float64 (its diagonal, sums of
        squared deviations, bounds every entry: finite diagonal, finite matrix)."""
        with np.errstate(over="ignore", invalid="ignore"):
            diag = np.diagonal(m2_b)
            if self.n:
                diag = np.diagonal(self._m2) + diag + (mean_b - self.mean) ** 2 * (self.n * nb / (self.n + nb))
            if np.all(np.isfinite(diag)) and np.all(np.isfinite(mean_b)):
                return
        i, k = np.unravel_index(int(np.argmax(np.abs(x))), x.shape)
        big = float(abs(x[i, k]))
        raise ValueError(f"{name}: the covariance overflows float64 (a sum of squared deviations exceeds "
                         f"{np.finfo(np.float64).max:.3g}): the curves reach |value| = {big:.3g} (row {self.n + i}, "
                         f"point {k}); rescale them (e.g. divide by {big:.3g}) before the KL expansion")

    def _add(self, nb: int, mean_b: np.ndarray, m2_b: np.ndarray) -> None:
        """Chan's pairwise update with the moments ``(nb, mean_b, m2_b)`` of another set (the upper triangle of
        ``m2_b`` is read; a first ``m2_b`` is kept, not copied)."""
        if self.n == 0:
            self.n, self.mean, self._m2, self._full = nb, mean_b, m2_b, False
            return
        na = self.n
        n = na + nb
        delta = mean_b - self.mean
        m2 = self._m2 if self._m2.flags.writeable and self._m2.flags.c_contiguous else np.array(self._m2, order="C")
        _add_upper(m2, np.ascontiguousarray(m2_b), delta, delta * (na * nb / n))
        self._m2, self._full = m2, False
        self.mean = self.mean + delta * (nb / n)  # new array: views handed out earlier stay valid
        self.n = n

    @classmethod
    def from_moments(cls, n: int, mean, m2) -> "MomentAccumulator":
        """An accumulator holding given moments: count ``n``, ``mean`` (nt,), ``m2`` (nt, nt) (copied)."""
        mean = np.array(mean, dtype=np.float64)
        m2 = np.array(m2, dtype=np.float64)
        if mean.ndim != 1 or m2.shape != (mean.size, mean.size):
            raise ValueError(f"m2 must have shape ({mean.size}, {mean.size}) matching mean, got {m2.shape}")
        if int(n) < 0:
            raise ValueError(f"n = {n!r} is invalid; allowed range: n >= 0")
        acc = cls(mean.size)
        acc.n, acc.mean, acc.m2 = int(n), mean, m2
        return acc

    def packed_m2(self) -> np.ndarray:
        """The upper triangle of ``M2`` row by row, shape ``(nt (nt + 1) / 2,)``: what a store keeps (half of M2)."""
        return _pack_upper(np.ascontiguousarray(self._m2))

    @classmethod
    def from_packed(cls, n: int, mean, packed) -> "MomentAccumulator":
        """An accumulator from a count, a mean and the output of :meth:`packed_m2` (checked: its length)."""
        mean = np.array(mean, dtype=np.float64)
        packed = np.require(packed, np.float64, ("C", "A", "W"))  # one compiled type (a store's read-only view too)
        nt = mean.size
        if mean.ndim != 1 or packed.shape != (nt * (nt + 1) // 2,):
            raise ValueError(f"packed M2 must have shape ({nt * (nt + 1) // 2},) for a mean of {nt} points, got "
                             f"{packed.shape}")
        if int(n) < 0:
            raise ValueError(f"n = {n!r} is invalid; allowed range: n >= 0")
        acc = cls.__new__(cls)  # no nt x nt zeros to throw away
        acc.nt, acc.n, acc.mean = nt, int(n), mean
        acc._m2, acc._full = _unpack_upper(packed, nt), False
        return acc

    def merge(self, other: "MomentAccumulator") -> "MomentAccumulator":
        """Merge the moments of ``other`` (another chunk of samples) into ``self``; return ``self``.

        The same pairwise update (Chan et al.) as :meth:`update`, with ``other`` in the role of the
        chunk, so ``a.merge(B)`` equals ``a.update(x)`` when ``B`` holds the moments of ``x``.
        ``other`` is left unchanged.
        """
        if other.nt != self.nt:
            raise ValueError(f"cannot merge moments of nt = {other.nt} points into nt = {self.nt}")
        if other.n:
            self._add(other.n, other.mean.copy(), other.m2.copy())  # copies: other is left unchanged
        return self

    def covariance(self) -> np.ndarray:
        """Unbiased sample covariance ``M2 / (n - 1)``, exactly symmetric."""
        c = self.m2 / (self.n - 1)
        return 0.5 * (c + c.T)


def _iter_chunks(curves):
    """Yield (name, block) from an array, a list of rows, a list of 2-D chunks, or any iterable of chunks."""
    if isinstance(curves, np.ndarray) or hasattr(curves, "__array__"):
        yield "curves", curves
        return
    if isinstance(curves, (list, tuple)):
        ndims = {np.ndim(c) for c in curves}
        if not curves:
            return
        if ndims == {1}:  # a list of rows is one block
            yield "curves", curves
            return
        if ndims != {2}:
            raise ValueError(
                f"curves given as a list/tuple must hold 1-D rows (nt,) or 2-D chunks (n, nt), "
                f"got elements with ndim {sorted(ndims)}"
            )
    if not isinstance(curves, Iterable):
        raise ValueError(f"curves must be an array of shape (Ns, nt) or an iterable of chunks, got {type(curves).__name__}")
    for k, chunk in enumerate(curves):
        yield f"curves chunk {k}", chunk


# --------------------------------------------------------------------------- Eq. 14
def covariance_norm_curve(curves, ns_values, *, norm="fro", t=None, weights=None, return_relative=False):
    """Norm of the sample covariance of the first ``Ns`` curves, ``Cov(Ns) = ||C~(Ns)||`` (Eq. 14).

    Used to choose the number of realizations (the paper's Fig. 4a): ``Cov(Ns)`` levels off once
    the covariance has converged.

    Parameters
    ----------
    curves : array_like, shape (N, nt)
        Realizations, one per row, in the order they are used (first ``Ns`` rows for ``Cov(Ns)``).
    ns_values : int or array_like of int, shape (m,)
        Sample sizes, each ``2 <= Ns <= N``; any order, repeats allowed. Integer-valued floats
        (e.g. from ``numpy.linspace``) are accepted.
    norm : {"fro", 2, "2"}, optional
        ``"fro"`` (default): Frobenius norm; ``2``: spectral norm (largest eigenvalue, since the
        matrix is positive semi-definite).
    t : array_like, shape (nt,), optional
        Grid, needed only for ``weights="trapezoid"``.
    weights : {None, "none", "trapezoid"} or array_like, shape (nt,), optional
        ``None`` (default): the plain covariance matrix ``C`` of the discretized process, as in
        Eq. 14. Otherwise the norm of ``W^{1/2} C W^{1/2}`` (the discretized covariance operator,
        grid-independent); with the trapezoid rule its 2-norm is the leading KL eigenvalue.
    return_relative : bool, optional
        If True also return ``|Cov(Ns) - Cov(Ns_max)| / Cov(Ns_max)``, the relative deviation from
        the value at the largest requested ``Ns``.

    Returns
    -------
    cov_norm : ndarray, shape like ``ns_values``
        ``Cov(Ns)``, in curve unit² (x time unit with trapezoid weights).
    relative : ndarray, shape like ``ns_values``
        Only if ``return_relative``.

    Notes
    -----
    One pass over the data: the curves between consecutive (sorted) sample sizes are merged into
    running moments with the Chan et al. pairwise update (see :class:`KLExpansion`), so the cost is
    that of a single covariance plus one norm per distinct ``Ns`` (O(nt²) for Frobenius, O(nt³)
    for the 2-norm).
    """
    x = _check_curves(curves, None, "curves")
    n_total, nt = x.shape
    if n_total < 2:
        raise ValueError(f"curves must contain at least 2 curves, got shape {x.shape}")
    ns = _check_ns_values(ns_values, n_total)
    if norm not in ("fro", 2, "2"):
        raise ValueError(f"norm = {norm!r} is invalid; allowed: 'fro', 2")
    if weights is None or (isinstance(weights, str) and weights.lower() == "none"):
        s = None
    else:
        if t is None:
            if isinstance(weights, str):
                raise ValueError(f"t is required for weights = {weights!r}; got t = None")
            t = np.arange(nt, dtype=float)  # only used for shape checks of explicit weights
        tt = _check_grid(t)
        if tt.size != nt:
            raise ValueError(f"t must have shape ({nt},) matching curves (nt = {nt}), got shape {tt.shape}")
        s = np.sqrt(quadrature_weights(tt, weights))

    uniq = np.unique(ns)
    values = np.empty(uniq.size)
    acc = MomentAccumulator(nt)
    start = 0
    for j, n in enumerate(uniq):
        acc.update(x[start:n])
        start = n
        c = acc.covariance()
        if s is not None:
            c = s[:, None] * c * s[None, :]
        if norm == "fro":
            values[j] = np.linalg.norm(c, "fro")
        else:
            import scipy.linalg  # lazy: 0.2 s to import

            top = scipy.linalg.eigh(c, eigvals_only=True, subset_by_index=[nt - 1, nt - 1])
            values[j] = max(float(top[0]), 0.0)
    out = values[np.searchsorted(uniq, ns)].reshape(np.shape(ns))
    if not return_relative:
        return out
    ref = values[-1]
    rel = np.abs(out - ref) / ref if ref > 0 else np.zeros_like(out)
    return out, rel


def _check_ns_values(ns_values, n_total: int) -> np.ndarray:
    arr = np.asarray(ns_values)
    if arr.ndim > 1:
        raise ValueError(f"ns_values must be an int or 1-D, got shape {arr.shape}")
    if arr.size == 0:
        raise ValueError("ns_values is empty; give at least one sample size 2 <= Ns <= len(curves)")
    if arr.dtype.kind == "b" or arr.dtype.kind not in "iuf":
        raise ValueError(f"ns_values must be integers, got dtype {arr.dtype}")
    if arr.dtype.kind == "f":
        if not np.all(np.isfinite(arr)) or not np.all(arr == np.round(arr)):
            bad = arr[~(np.isfinite(arr) & (arr == np.round(arr)))].flat[0]
            raise ValueError(f"ns_values must be integers, got {float(bad)!r}")
    arr = arr.astype(np.int64)
    if arr.min() < 2 or arr.max() > n_total:
        bad = arr.min() if arr.min() < 2 else arr.max()
        raise ValueError(f"ns_values contains {int(bad)}, out of range; allowed range: 2 <= Ns <= len(curves) = {n_total}")
    return arr


def warmup() -> float:
    """Compile (or load from numba's cache) the moment helpers, as :func:`cranelib.warmup` does; return the seconds."""
    t0 = time.perf_counter()
    x = np.arange(12.0).reshape(4, 3) ** 2
    acc = MomentAccumulator(3)
    acc.update(x[:2])
    acc.update(x[2:])  # the merge
    MomentAccumulator.from_packed(acc.n, acc.mean, acc.packed_m2()).m2  # noqa: B018 - packing, unpacking, mirroring
    return time.perf_counter() - t0
