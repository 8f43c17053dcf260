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

import numpy as np

from .covariance import (
    _check_curves, _check_grid, _iter_chunks, MomentAccumulator, covariance_norm_curve, quadrature_weights
)

__all__ = ["KLExpansion", "TruncatedKL", "NotFittedError", "covariance_norm_curve", "quadrature_weights",
           "truncation_orders"]

_EPS = np.finfo(np.float64).eps


class NotFittedError(ValueError, AttributeError):
    """Raised when a spectral attribute of a :class:`KLExpansion` is read before :meth:`~KLExpansion.finalize`."""


# --------------------------------------------------------------------------- validation helpers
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


def _readonly(a: np.ndarray) -> np.ndarray:
    v = a.view()
    v.flags.writeable = False
    return v


# --------------------------------------------------------------------------- the KL formulas
class _KLBasis:
    """The formulas of a fitted expansion (Eqs. 11, 13, 15), shared by :class:`KLExpansion` and
    :class:`TruncatedKL`: the only place they are written.

    Subclasses provide ``_spectrum() -> (eigenvalues, eigenfunctions, rank, trace)``, ``_mean_vector()``,
    ``_w`` (quadrature weights), ``nt`` and ``_coordinate_limit() -> (largest order, its name)``.
    """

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
        lam, phi, _, _ = self._spectrum()
        p = self._check_p(p)
        x = _check_curves(curves, self.nt, "curves", allow_1d=True)
        xc = (x - self._mean_vector()) * self._w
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
        lam, phi, _, _ = self._spectrum()
        limit, what = self._coordinate_limit()
        e = np.asarray(eta)
        if np.iscomplexobj(e):
            raise ValueError(f"eta must be real, got dtype {e.dtype}")
        e = np.asarray(e, dtype=np.float64)
        if e.ndim not in (1, 2):
            raise ValueError(f"eta must have shape (Ns, p) or (p,), got shape {e.shape}")
        p = e.shape[-1]
        if p > limit:
            raise ValueError(
                f"eta has p = {p} columns (shape {e.shape}), out of range; allowed range: 0 <= p <= {what} = {limit}"
            )
        if not np.all(np.isfinite(e)):
            raise ValueError(f"eta contains {int(np.sum(~np.isfinite(e)))} NaN/inf entries; all must be finite")
        return self._mean_vector() + (e * np.sqrt(lam[:p])) @ phi[:, :p].T

    def project(self, curves, p: int) -> np.ndarray:
        """``reconstruct(transform(curves, p))``: the p-term KL approximation of ``curves``.

        This is the orthogonal projection (in the weighted inner product) of ``curves - mean``
        onto the first ``p`` eigenfunctions, plus the mean. Shapes as :meth:`transform`.
        """
        return self.reconstruct(self.transform(curves, p))

    def _check_p(self, p) -> int:
        limit, what = self._coordinate_limit()
        if not _is_int(p):
            raise ValueError(f"p = {p!r} is invalid; allowed: an int with 0 <= p <= {what} = {limit}")
        if not 0 <= p <= limit:
            note = " (numerical rank: eigenvalues > lambda_1 * nt * eps)" if what == "rank" else ""
            raise ValueError(f"p = {p!r} is out of range; allowed range: 0 <= p <= {what} = {limit}{note}")
        return int(p)


# --------------------------------------------------------------------------- KL expansion
class KLExpansion(_KLBasis):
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
        Numerical rank: number of eigenvalues ``> eigenvalues[0] * nt * eps`` and above the rounding
        floor of the curves, ``(nt eps)² Ns sum_k w_k E[u_k²]`` (curves identical to rounding: rank 0,
        all eigenvalues 0).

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
        self._acc = MomentAccumulator(self._t.size)
        self._cov = None  # cached covariance, dropped by partial_fit
        self._eig = None  # (eigenvalues, eigenfunctions, rank, trace) from finalize()

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_moments(cls, moments: MomentAccumulator, t, *, weights="trapezoid") -> "KLExpansion":
        """The fitted expansion of curves summarized by their streaming ``moments`` (a
        :class:`~cranelib.kl.covariance.MomentAccumulator` over the grid ``t``, e.g. merged from many workers)."""
        if not isinstance(moments, MomentAccumulator):
            raise ValueError(f"moments of type {type(moments).__name__} is invalid; allowed: a MomentAccumulator")
        kl = cls(t, weights=weights)
        if moments.mean.shape != kl._t.shape:
            raise ValueError(f"moments hold curves of {moments.mean.size} points; the grid t has {kl._t.size}")
        kl._acc = moments
        return kl.finalize()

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
        self._acc.update(x, name)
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
        import scipy.linalg  # lazy: 0.2 s to import

        lam, psi = scipy.linalg.eigh(a)
        lam = np.maximum(lam[::-1], 0.0)
        phi = psi[:, ::-1] / s[:, None]
        phi *= _orientation(phi, self._w)
        # rounding floor of the curves themselves: identical curves leave eigenvalues of order
        # (eps |u|)^2 that are no variance at all (relative to lambda_1 they would look like rank 1)
        floor = (self.nt * _EPS) ** 2 * n * float(self._w @ (self._acc.mean ** 2 + np.diag(self.covariance)))
        rank = int(np.sum(lam > max(lam[0] * self.nt * _EPS, floor))) if lam[0] > 0 else 0
        if rank == 0:  # nothing but rounding: the curves do not vary
            lam, trace = np.zeros_like(lam), 0.0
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

    def _mean_vector(self) -> np.ndarray:
        return self._acc.mean

    def _coordinate_limit(self) -> tuple[int, str]:
        return self.rank, "rank"

    def truncate(self, p: int) -> "TruncatedKL":
        """The part a surrogate needs: the mean, all eigenvalues and the first ``p`` eigenfunctions."""
        p = self._check_p(p)
        return TruncatedKL(self.t.copy(), self.weights.copy(), self.mean.copy(), self.eigenvalues.copy(),
                           np.ascontiguousarray(self.eigenfunctions[:, :p]), self.rank)

    def __repr__(self) -> str:
        kind = "unweighted" if np.all(self._w == 1.0) else "weighted"
        state = f"rank={self._eig[2]}" if self._eig is not None else "not finalized"
        return f"KLExpansion(nt={self.nt}, n_samples={self.n_samples}, {kind}, {state})"


# --------------------------------------------------------------------------- truncated expansion
class TruncatedKL(_KLBasis):
    """The part of a fitted :class:`KLExpansion` a surrogate needs: the mean, all eigenvalues and the
    first ``p`` eigenfunctions (what a saved surrogate stores and a loaded one exposes as ``kl``).

    The same :meth:`transform`, :meth:`reconstruct`, :meth:`project`, :meth:`err` and
    :meth:`truncation_order` as :class:`KLExpansion` (the same code), for orders ``<= p``.

    Parameters
    ----------
    t : ndarray, shape (nt,)
    weights : ndarray, shape (nt,)
        Quadrature weights of the inner product.
    mean : ndarray, shape (nt,)
    eigenvalues : ndarray, shape (n_eig,)
        All eigenvalues, descending (the first ``p`` are needed for prediction; the rest give :meth:`err`).
    eigenfunctions : ndarray, shape (nt, p)
    rank : int
        Numerical rank of the original expansion.
    """

    def __init__(self, t, weights, mean, eigenvalues, eigenfunctions, rank):
        self.t = np.asarray(t, dtype=np.float64)
        self._w = self.weights = np.asarray(weights, dtype=np.float64)
        self.mean = np.asarray(mean, dtype=np.float64)
        self.eigenvalues = np.asarray(eigenvalues, dtype=np.float64)
        self.eigenfunctions = np.asarray(eigenfunctions, dtype=np.float64)
        self.rank = int(rank)
        for a in (self.t, self.weights, self.mean, self.eigenvalues, self.eigenfunctions):
            a.flags.writeable = False

    @property
    def p(self) -> int:
        """Number of stored eigenfunctions."""
        return self.eigenfunctions.shape[1]

    @property
    def nt(self) -> int:
        return self.t.size

    def _spectrum(self):
        return self.eigenvalues, self.eigenfunctions, self.rank, float(self.eigenvalues.sum())

    def _mean_vector(self) -> np.ndarray:
        return self.mean

    def _coordinate_limit(self) -> tuple[int, str]:
        return self.p, "p (stored eigenfunctions)"

    def __repr__(self):
        return f"TruncatedKL(nt={self.nt}, p={self.p}, rank={self.rank})"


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


def truncation_orders(kl, tolerances) -> list:
    """``kl.truncation_order(tol)`` for each tolerance, or ``None`` where the tolerance is unreachable."""
    out = []
    for tol in tolerances:
        try:
            out.append(kl.truncation_order(tol))
        except ValueError:
            out.append(None)
    return out
