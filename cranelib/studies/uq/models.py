"""Models for uncertainty quantification: anything that maps inputs ``(n, 5)`` to curves ``(n, nt)``.

A *model* here is a plain callable ``model(X) -> curves``: the direct solver (:func:`direct_model`,
``simulate_batch`` underneath) or a surrogate (``Surrogate.predict``). :func:`evaluate` runs a model in
chunks and keeps only the quantities of interest (and, on request, a few time points or the KL
coordinates of each curve), so that 10⁶ evaluations never hold 10⁶ curves in memory; :func:`sample_qoi`
draws the inputs of a Monte Carlo chunk by chunk from one seeded generator (the same seed gives the same
inputs whatever the chunk size).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..._validation import as_2d_finite, as_positive_int, as_seed
from ...physics.params import INPUT_NAMES, CraneParams
from ...physics.qoi import quantities

__all__ = ["QoISample", "direct_model", "evaluate", "sample_qoi", "DEFAULT_CHUNK"]

#: Rows per chunk: 10⁴ direct simulations hold 4 arrays of 10⁴ × 1501 float64 (about 0.5 GB).
DEFAULT_CHUNK = 10_000


@dataclass(frozen=True)
class QoISample:
    """Quantities of interest of ``n`` evaluated configurations.

    Attributes
    ----------
    X : (n, 5) inputs ``[EI, m_b, m_c, m_p, l]`` (N·m², kg/m, kg, kg, m).
    u_max : (n,) peak midspan deflection, m.
    t_max : (n,) time of the peak, s.
    daf : (n,) dynamic amplification factor ``u_max / u_static``.
    at_times : (n, k) deflection (m) at the requested time indices, or None.
    eta : (n, p) KL coordinates of each curve, or None.
    """

    X: np.ndarray
    u_max: np.ndarray
    t_max: np.ndarray
    daf: np.ndarray
    at_times: np.ndarray | None = None
    eta: np.ndarray | None = None

    def __len__(self) -> int:
        return self.u_max.size


def direct_model(base: CraneParams | None = None, *, scheme: str = "implicit", model: str = "moving_mass"):
    """The direct solver as a model: ``X -> simulate_batch(X, base=base, ...).displacement`` (m)."""
    from ...physics.simulate import simulate_batch

    p = CraneParams() if base is None else base

    def run(X):
        return simulate_batch(X, base=p, scheme=scheme, model=model).displacement

    return run


def _check_chunk(chunk) -> int:
    return as_positive_int("chunk", chunk)


def _model_output(out, a: int, b: int, nt: int) -> np.ndarray:
    """The curves a model returned for rows ``a..b-1``, checked: real numbers, shape ``(b - a, nt)``, finite."""
    raw = np.asarray(out)
    if raw.dtype.kind not in "biuf":
        raise ValueError(f"model returned an array of dtype {raw.dtype} (shape {raw.shape}) for rows {a}..{b - 1}; "
                         "allowed: real numbers (curves in m)")
    C = raw.astype(np.float64, copy=False)
    if C.shape != (b - a, nt):
        raise ValueError(f"model returned shape {C.shape} for {b - a} inputs; expected ({b - a}, {nt})")
    if not np.all(np.isfinite(C)):
        i, j = np.argwhere(~np.isfinite(C))[0]
        n_bad = int(np.sum(~np.isfinite(C)))
        raise ValueError(f"model returned {float(C[i, j])!r} for input row {a + int(i)} at time index {int(j)} "
                         f"({n_bad} non-finite value(s) in rows {a}..{b - 1}); allowed: finite curves")
    return C


def evaluate(model, X, t, *, base: CraneParams | None = None, chunk: int = DEFAULT_CHUNK,
             time_index=None, kl=None, p: int | None = None) -> QoISample:
    """Evaluate ``model`` on ``X`` in chunks of ``chunk`` rows and keep the quantities of interest.

    Parameters
    ----------
    model : callable
        ``model(X) -> curves``, ``(m, 5) -> (m, nt)``, midspan deflection in m.
    X : array_like, shape (n, 5)
        Inputs ``[EI, m_b, m_c, m_p, l]``.
    t : array_like, shape (nt,)
        Time grid of the curves, s.
    base : CraneParams, optional
        Supplies ``L`` and ``g`` of the static deflection (default the paper's).
    chunk : int
        Rows evaluated at once (>= 1).
    time_index : array_like of int, optional
        Indices into ``t`` whose deflections are kept (``at_times``).
    kl : KLExpansion or TruncatedKL, optional
        With ``p``: the first ``p`` KL coordinates of each curve are kept (``eta``).

    Returns
    -------
    QoISample
    """
    X = as_2d_finite("X", X, len(INPUT_NAMES))
    chunk = _check_chunk(chunk)
    t = np.asarray(t, dtype=np.float64)
    n = X.shape[0]
    u_max, t_max, daf = np.empty(n), np.empty(n), np.empty(n)
    idx = None if time_index is None else np.asarray(time_index, dtype=np.int64)
    if idx is not None and (idx.ndim != 1 or idx.size == 0 or idx.min() < 0 or idx.max() >= t.size):
        raise ValueError(f"time_index = {time_index!r} is invalid; allowed: indices in 0..{t.size - 1}")
    at = None if idx is None else np.empty((n, idx.size))
    if (kl is None) != (p is None):
        raise ValueError(f"kl and p must be given together (got kl={kl!r}, p={p!r})")
    eta = None if kl is None else np.empty((n, int(p)))
    for a in range(0, n, chunk):
        b = min(n, a + chunk)
        C = _model_output(model(X[a:b]), a, b, t.size)
        q = quantities(X[a:b], C, t, base=base)
        u_max[a:b], t_max[a:b], daf[a:b] = q.u_max, q.t_max, q.daf
        if at is not None:
            at[a:b] = C[:, idx]
        if eta is not None:
            eta[a:b] = kl.transform(C, int(p))
    return QoISample(X=X, u_max=u_max, t_max=t_max, daf=daf, at_times=at, eta=eta)


def sample_qoi(model, n: int, seed, t, *, base: CraneParams | None = None, sigma: float = 0.1,
               chunk: int = DEFAULT_CHUNK, **kw) -> QoISample:
    """Monte Carlo: draw ``n`` inputs (:func:`cranelib.sample_inputs`, one generator seeded by ``seed``)
    chunk by chunk and :func:`evaluate` ``model`` on them.

    The inputs depend only on ``seed`` (not on ``chunk``); ``base`` supplies the mean configuration and
    ``sigma`` the relative standard deviation of the inputs. Extra keywords go to :func:`evaluate`.
    """
    from ...inputs.sampling import sample_inputs

    n = as_positive_int("n", n)
    chunk = _check_chunk(chunk)
    rng = np.random.default_rng(as_seed("seed", seed))
    X = np.vstack([sample_inputs(min(chunk, n - a), seed=rng, mean=base, sigma=sigma) for a in range(0, n, chunk)])
    return evaluate(model, X, t, base=base, chunk=chunk, **kw)
