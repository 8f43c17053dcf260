"""Truncated Karhunen–Loève (KL) expansion of a discretized random process (Trinh 2023, Sec. 3.1).

A random process :math:`\\tau(t)` sampled on a grid ``t`` (shape ``(nt,)``) by ``Ns`` realizations
(``curves``, shape ``(Ns, nt)``) is written as (Eqs. 9 and 13)

.. math::

    \\tau(t) \\approx \\bar\\tau(t) + \\sum_{i=1}^{p} \\sqrt{\\lambda_i}\\, \\eta_i\\, \\varphi_i(t),

where :math:`(\\lambda_i, \\varphi_i)` are the eigenpairs of the covariance operator (Eq. 10) and
:math:`\\eta_i = \\langle \\tau - \\bar\\tau, \\varphi_i \\rangle / \\sqrt{\\lambda_i}` are the
reduced coordinates (Eq. 11): centred, uncorrelated and of unit variance.

Discretization
--------------
The covariance function is estimated by the unbiased sample covariance matrix ``C`` (``nt x nt``,
divisor ``Ns - 1``) and the integral of Eq. 10 by a quadrature rule with positive weights ``w``
(trapezoid rule on ``t`` by default), i.e. the Nyström method:
``C W phi = lambda phi`` with ``W = diag(w)``. This is solved as the *symmetric* problem

    ``W^{1/2} C W^{1/2} psi = lambda psi``,  ``phi = W^{-1/2} psi``

with :func:`scipy.linalg.eigh`, so the eigenfunctions are orthonormal in the discrete inner product
``<f, g> = sum_k w_k f_k g_k`` (Eq. 12) and the eigenvalues approximate those of the continuous
operator (units: curve unit² x time unit). With ``weights=None`` the plain matrix eigenproblem
``C phi = lambda phi`` is solved instead (Euclidean orthonormality, what ``eig(cov(X))`` gives in
MATLAB); on a uniform grid its eigenvalues are about ``1/dt`` times larger, and the error map
``Err(p)`` (Eq. 15) is nearly identical for both choices, since it only involves eigenvalue ratios.

Units: ``t`` in s (or any unit), curves in their own unit (m for the girder displacement); the
eigenvalues carry unit² x s with the trapezoid weights and unit² without weights, the reduced
coordinates ``eta`` are dimensionless.
"""

from __future__ import annotations

import numbers
from collections.abc import Iterable

import numpy as np
import scipy.linalg

__all__ = ["KLExpansion", "NotFittedError", "covariance_norm_curve", "quadrature_weights"]

_EPS = np.finfo(np.float64).eps


class NotFittedError(ValueError, AttributeError):
    """Raised when a spectral attribute of a :class:`KLExpansion` is read before :meth:`~KLExpansion.finalize`."""


# --------------------------------------------------------------------------- validation helpers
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
    try:
        x = np.asarray(curves)
    except ValueError as exc:  # ragged nested sequences
        raise ValueError(f"{name} must be a rectangular array of shape (n, nt): {exc}") from None
    if np.iscomplexobj(x):
        raise ValueError(f"{name} must be real, got dtype {x.dtype}")
    try:
        x = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a real numeric array, got dtype {x.dtype}") from None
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


def _is_int(value) -> bool:
    return isinstance(value, numbers.Integral) and not isinstance(value, (bool, np.bool_))


def _check_order(name: str, p, hi: int, what: str):
    """Validate an order (int or integer array) in [0, hi]; return an int or an intp array."""
    if _is_int(p):
        if not 0 <= p <= hi:
            raise ValueError(f"{name} = {p!r} is out of range; allowed range: 0 <= {name} <= {what} = {hi}")
        return int(p)
    arr = np.asarray(p)
    if arr.dtype.kind not in "iu":
        raise ValueError(f"{name} must be an int or an array of ints, got {p!r} (dtype {arr.dtype})")
    if arr.size and (arr.min() < 0 or arr.max() > hi):
        bad = int(arr.min() if arr.min() < 0 else arr.max())
        raise ValueError(f"{name} contains {bad}, out of range; allowed range: 0 <= {name} <= {what} = {hi}")
    return arr.astype(np.intp)


# --------------------------------------------------------------------------- streaming moments
class _MomentAccumulator:
    """Running sample count, mean and centred cross-product matrix ``M2 = sum (x - mean)(x - mean)^T``.

    Chunks are merged with the pairwise update of Chan, Golub & LeVeque (1979):
    with chunk statistics ``(n_b, mean_b, M2_b)`` computed by two passes over the chunk,

        ``n = n_a + n_b``, ``delta = mean_b - mean_a``, ``mean = mean_a + delta n_b / n``,
        ``M2 = M2_a + M2_b + delta delta^T n_a n_b / n``.

    Memory is O(nt²) independent of the number of samples.
    """

    def __init__(self, nt: int):
        self.nt = nt
        self.n = 0
        self.mean = np.zeros(nt)
        self.m2 = np.zeros((nt, nt))

    def update(self, x: np.ndarray) -> None:
        nb = x.shape[0]
        if nb == 0:
            return
        mean_b = x.mean(axis=0)
        xc = x - mean_b
        m2_b = xc.T @ xc
        if self.n == 0:
            self.n, self.mean, self.m2 = nb, mean_b, m2_b
            return
        na = self.n
        n = na + nb
        delta = mean_b - self.mean
        m2_b += np.multiply.outer(delta, delta * (na * nb / n))
        self.m2 += m2_b
        self.mean = self.mean + delta * (nb / n)  # new array: views handed out earlier stay valid
        self.n = n

    def covariance(self) -> np.ndarray:
        """Unbiased sample covariance ``M2 / (n - 1)``, exactly symmetric."""
        c = self.m2 / (self.n - 1)
        return 0.5 * (c + c.T)


def _readonly(a: np.ndarray) -> np.ndarray:
    v = a.view()
    v.flags.writeable = False
    return v


# --------------------------------------------------------------------------- KL expansion
class KLExpansion:
    """Truncated Karhunen–Loève expansion of a discretized random process (Eqs. 9–15).

    Two ways to build one:

    * one shot: ``kl = KLExpansion.fit(curves, t)``;
    * streaming: ``kl = KLExpansion(t)``, then ``kl.partial_fit(chunk)`` for each chunk of curves,
      then ``kl.finalize()``. ``fit`` is exactly this sequence.

    The running mean and covariance (:attr:`mean`, :attr:`covariance`, :attr:`n_samples`) are
    available at any time; the spectral attributes (:attr:`eigenvalues`, :attr:`eigenfunctions`,
    :attr:`rank`, ...) and the methods using them require :meth:`finalize`, which solves the
    eigenproblem for the data seen so far. A later :meth:`partial_fit` invalidates the
    decomposition (reading it raises :class:`NotFittedError`) until :meth:`finalize` is called
    again, so a spectrum can never silently disagree with the data it was computed from.

    Parameters
    ----------
    t : array_like, shape (nt,)
        Strictly increasing time grid (nt >= 2), e.g. in s.
    weights : {"trapezoid", "none", None} or array_like, shape (nt,), optional
        Quadrature weights of the inner product (Eq. 12), see :func:`quadrature_weights`.
        Default ``"trapezoid"`` (Nyström discretization of Eq. 10); ``None``/``"none"`` gives the
        plain matrix eigenproblem ``C phi = lambda phi``.

    Attributes
    ----------
    t : ndarray, shape (nt,)
        The grid.
    weights : ndarray, shape (nt,)
        The quadrature weights ``w`` (all ones for ``weights=None``).
    n_samples : int
        Number of curves accumulated, ``Ns``.
    mean : ndarray, shape (nt,)
        Sample mean curve :math:`\\bar\\tau`.
    covariance : ndarray, shape (nt, nt)
        Unbiased sample covariance ``C`` (divisor ``Ns - 1``), unit of curves squared.
    trace : float
        ``sum_k w_k C_kk`` = trace of ``W^{1/2} C W^{1/2}``; the denominator of Eq. 15 and, in
        exact arithmetic, the sum of all eigenvalues.
    eigenvalues : ndarray, shape (nt,)
        Eigenvalues, descending, ``>= 0`` (see Notes).
    eigenfunctions : ndarray, shape (nt, nt)
        Eigenfunctions ``phi_i`` as columns, ``phi^T W phi = I``.
    rank : int
        Numerical rank: number of eigenvalues ``> eigenvalues[0] * nt * eps``.

    Notes
    -----
    *Clipping.* ``W^{1/2} C W^{1/2}`` is positive semi-definite, but rounding makes its null-space
    eigenvalues come out as ``+-O(eps * lambda_1)``; all negative eigenvalues are set to exactly 0.

    *Rank.* Eigenvalues at or below ``lambda_1 * nt * eps`` (the threshold of
    :func:`numpy.linalg.matrix_rank`) are rounding noise; their eigenfunctions are arbitrary and
    dividing by ``sqrt(lambda_i)`` would amplify noise, so orders ``p > rank`` are rejected by
    :meth:`err`, :meth:`transform` and :meth:`truncation_order`. For ``Ns`` curves
    ``rank <= Ns - 1``.

    *Sign.* Eigenfunctions are defined up to sign. Each ``phi_i`` is oriented so that its integral
    ``sum_k w_k phi_ik`` is positive; if that integral is negligible
    (``|sum w phi| <= 1e-8 sum w |phi|``) the entry of largest ``|phi_ik|`` (first one on ties) is made
    positive instead. The reduced coordinates flip with the eigenfunction, so reconstructions do not
    depend on this choice.
    """

    def __init__(self, t, *, weights="trapezoid"):
        self._t = _check_grid(t)
        self._w = quadrature_weights(self._t, weights)
        self._sqrt_w = np.sqrt(self._w)
        self._acc = _MomentAccumulator(self._t.size)
        self._cov = None  # cached covariance, dropped by partial_fit
        self._eig = None  # (eigenvalues, eigenfunctions, rank, trace) from finalize()

    # ------------------------------------------------------------------ construction
    @classmethod
    def fit(cls, curves, t, *, weights="trapezoid") -> "KLExpansion":
        """Fit the expansion to realizations of the process.

        Parameters
        ----------
        curves : array_like, shape (Ns, nt), or iterable of array_like, shape (Ns_k, nt)
            Realizations, one curve per row (Ns >= 2). An ndarray (or a list/tuple of 1-D rows) is
            used as one block. Any other iterable (a generator, an iterator, a list/tuple of 2-D
            arrays) is consumed chunk by chunk with :meth:`partial_fit`, so memory is O(nt²)
            plus one chunk. Chunked and one-shot fits agree to rounding.
        t : array_like, shape (nt,)
            Strictly increasing grid.
        weights : {"trapezoid", "none", None} or array_like, shape (nt,), optional
            Quadrature weights, see :class:`KLExpansion`.

        Returns
        -------
        KLExpansion
            A finalized expansion.
        """
        kl = cls(t, weights=weights)
        for name, chunk in _iter_chunks(curves):
            kl._accumulate(chunk, name)
        return kl.finalize()

    def partial_fit(self, chunk) -> "KLExpansion":
        """Accumulate a chunk of curves into the running mean and covariance.

        Parameters
        ----------
        chunk : array_like, shape (n, nt)
            Curves, one per row; ``n = 0`` is allowed and ignored. Must be finite.

        Returns
        -------
        KLExpansion
            ``self``. Spectral attributes are invalid until :meth:`finalize` is called.
        """
        return self._accumulate(chunk, "chunk")

    def _accumulate(self, chunk, name: str) -> "KLExpansion":
        x = _check_curves(chunk, self.nt, name)
        self._acc.update(x)
        self._cov = None
        self._eig = None
        return self

    def finalize(self) -> "KLExpansion":
        """Solve the discretized eigenproblem (Eq. 10) for the curves accumulated so far.

        Returns
        -------
        KLExpansion
            ``self``.

        Raises
        ------
        ValueError
            If fewer than 2 curves have been accumulated.
        """
        n = self._acc.n
        if n < 2:
            raise ValueError(
                f"curves: the KL expansion needs at least 2 curves to estimate a covariance, got n_samples = {n}"
            )
        s = self._sqrt_w
        a = s[:, None] * self.covariance * s[None, :]
        trace = float(np.trace(a))
        lam, psi = scipy.linalg.eigh(a)
        lam = np.maximum(lam[::-1], 0.0)
        phi = psi[:, ::-1] / s[:, None]
        phi *= _orientation(phi, self._w)
        rank = int(np.sum(lam > lam[0] * self.nt * _EPS)) if lam[0] > 0 else 0
        self._eig = (lam, phi, min(rank, n - 1), trace)
        return self

    # ------------------------------------------------------------------ attributes
    @property
    def t(self) -> np.ndarray:
        return _readonly(self._t)

    @property
    def weights(self) -> np.ndarray:
        return _readonly(self._w)

    @property
    def nt(self) -> int:
        """Number of grid points."""
        return self._t.size

    @property
    def n_samples(self) -> int:
        return self._acc.n

    @property
    def mean(self) -> np.ndarray:
        if self._acc.n == 0:
            raise NotFittedError("mean is undefined: no curves have been accumulated (call partial_fit)")
        return _readonly(self._acc.mean)

    @property
    def covariance(self) -> np.ndarray:
        if self._acc.n < 2:
            raise NotFittedError(
                f"covariance needs at least 2 curves, got n_samples = {self._acc.n} (call partial_fit)"
            )
        if self._cov is None:
            self._cov = self._acc.covariance()
        return _readonly(self._cov)

    def _spectrum(self):
        if self._eig is None:
            state = "no data" if self._acc.n == 0 else f"{self._acc.n} curves accumulated"
            raise NotFittedError(
                f"the KL eigen-decomposition is not available ({state}); call finalize() after partial_fit()"
            )
        return self._eig

    @property
    def eigenvalues(self) -> np.ndarray:
        return _readonly(self._spectrum()[0])

    @property
    def eigenfunctions(self) -> np.ndarray:
        return _readonly(self._spectrum()[1])

    @property
    def rank(self) -> int:
        return self._spectrum()[2]

    @property
    def trace(self) -> float:
        return self._spectrum()[3]

    def __repr__(self) -> str:
        kind = "unweighted" if np.all(self._w == 1.0) else "weighted"
        state = f"rank={self._eig[2]}" if self._eig is not None else "not finalized"
        return f"KLExpansion(nt={self.nt}, n_samples={self.n_samples}, {kind}, {state})"

    # ------------------------------------------------------------------ convergence (Eq. 15)
    def err(self, p):
        """Relative truncation error ``Err(p) = 1 - sum_{i<=p} lambda_i / tr(C~)`` (Eq. 15).

        Parameters
        ----------
        p : int or array_like of int
            Truncation order(s), ``0 <= p <= rank``.

        Returns
        -------
        float or ndarray
            ``Err(p)`` in ``[0, 1]``, same shape as ``p``; non-increasing in ``p``, ``Err(0) = 1``.

        Notes
        -----
        Evaluated as the tail sum ``sum_{i>p} lambda_i / sum_i lambda_i``, which equals Eq. 15 in
        exact arithmetic (``sum_i lambda_i = tr W^{1/2} C W^{1/2}``) but is non-negative and free of
        cancellation when ``Err`` is tiny. ``Err(rank)`` is rounding-level, not exactly 0.
        """
        lam, _, rank, _ = self._spectrum()
        p = _check_order("p", p, rank, "rank")
        tail = _tail_sums(lam)
        if tail[0] == 0.0:
            raise ValueError("curves have zero variance (trace = 0); Err(p) is undefined")
        out = tail[p] / tail[0]
        return float(out) if np.ndim(out) == 0 else out

    def truncation_order(self, tol: float) -> int:
        """Smallest order ``p`` with ``Err(p) < tol``.

        Parameters
        ----------
        tol : float
            Error tolerance, ``0 < tol < 1`` (the paper: 1e-3 gives p = 10 for the displacement).

        Returns
        -------
        int
            The order, ``1 <= p <= rank``.
        """
        try:
            tol_f = float(tol)
        except (TypeError, ValueError):
            raise ValueError(f"tol = {tol!r} is invalid; allowed range: 0 < tol < 1") from None
        if not 0.0 < tol_f < 1.0:
            raise ValueError(f"tol = {tol!r} is out of range; allowed range: 0 < tol < 1")
        rank = self.rank
        errs = self.err(np.arange(rank + 1))
        ok = np.flatnonzero(errs < tol_f)
        if ok.size == 0:
            raise ValueError(
                f"tol = {tol!r} is not reachable: the smallest attainable error is Err(rank = {rank}) = "
                f"{errs[-1]:.3e}; allowed range for this fit: {errs[-1]:.3e} < tol < 1"
            )
        return int(ok[0])

    # ------------------------------------------------------------------ coordinates (Eqs. 11, 13)
    def transform(self, curves, p: int) -> np.ndarray:
        """Reduced coordinates ``eta_i = <tau - mean, phi_i> / sqrt(lambda_i)`` (Eq. 11), i <= p.

        Parameters
        ----------
        curves : array_like, shape (Ns, nt) or (nt,)
            Curves on the fitted grid.
        p : int
            Truncation order, ``0 <= p <= rank``.

        Returns
        -------
        eta : ndarray, shape (Ns, p) or (p,)
            Dimensionless reduced coordinates. On the fitted data they have sample mean 0 and
            sample covariance (ddof=1) equal to the identity.
        """
        lam, phi, rank, _ = self._spectrum()
        p = self._check_p(p, rank)
        x = _check_curves(curves, self.nt, "curves", allow_1d=True)
        xc = (x - self._acc.mean) * self._w
        return (xc @ phi[:, :p]) / np.sqrt(lam[:p])

    def reconstruct(self, eta) -> np.ndarray:
        """Truncated expansion ``mean + sum_{i<=p} sqrt(lambda_i) eta_i phi_i`` (Eq. 13).

        Parameters
        ----------
        eta : array_like, shape (Ns, p) or (p,)
            Reduced coordinates; ``p = eta.shape[-1]`` must satisfy ``0 <= p <= rank``.

        Returns
        -------
        curves : ndarray, shape (Ns, nt) or (nt,)
        """
        lam, phi, rank, _ = self._spectrum()
        e = np.asarray(eta)
        if np.iscomplexobj(e):
            raise ValueError(f"eta must be real, got dtype {e.dtype}")
        e = np.asarray(e, dtype=np.float64)
        if e.ndim not in (1, 2):
            raise ValueError(f"eta must have shape (Ns, p) or (p,), got shape {e.shape}")
        p = e.shape[-1]
        if p > rank:
            raise ValueError(
                f"eta has p = {p} columns (shape {e.shape}), out of range; allowed range: 0 <= p <= rank = {rank}"
            )
        if not np.all(np.isfinite(e)):
            raise ValueError(f"eta contains {int(np.sum(~np.isfinite(e)))} NaN/inf entries; all must be finite")
        return self._acc.mean + (e * np.sqrt(lam[:p])) @ phi[:, :p].T

    def project(self, curves, p: int) -> np.ndarray:
        """``reconstruct(transform(curves, p))``: the p-term KL approximation of ``curves``.

        This is the orthogonal projection (in the weighted inner product) of ``curves - mean``
        onto the first ``p`` eigenfunctions, plus the mean. Shapes as :meth:`transform`.
        """
        return self.reconstruct(self.transform(curves, p))

    def _check_p(self, p, rank: int) -> int:
        if not _is_int(p):
            raise ValueError(f"p = {p!r} is invalid; allowed: an int with 0 <= p <= rank = {rank}")
        if not 0 <= p <= rank:
            raise ValueError(
                f"p = {p!r} is out of range; allowed range: 0 <= p <= rank = {rank} "
                f"(numerical rank: eigenvalues > lambda_1 * nt * eps)"
            )
        return int(p)


def _orientation(phi: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Signs (shape (nt,)) that orient each column of ``phi`` as documented in :class:`KLExpansion`."""
    integral = w @ phi
    scale = w @ np.abs(phi)
    idx = np.argmax(np.abs(phi), axis=0)
    fallback = np.sign(phi[idx, np.arange(phi.shape[1])])
    sign = np.where(np.abs(integral) > 1e-8 * scale, np.sign(integral), fallback)
    return np.where(sign == 0, 1.0, sign)


def _tail_sums(lam: np.ndarray) -> np.ndarray:
    """``tail[p] = sum_{i >= p} lam[i]`` for p = 0..len(lam) (0-based), summed from the small end."""
    tail = np.zeros(lam.size + 1)
    tail[:-1] = np.cumsum(lam[::-1])[::-1]
    return tail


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
    acc = _MomentAccumulator(nt)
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
