"""Models for uncertainty quantification: anything that maps inputs ``(n, 5)`` to curves ``(n, nt)``.

A *model* here is a plain callable ``model(X) -> curves``: the direct solver (:func:`direct_model`,
``simulate_batch`` underneath) or a surrogate (``Surrogate.predict``). :func:`evaluate` runs a model in
chunks and keeps only the quantities of interest (and, on request, a few time points or the KL
coordinates of each curve), so that 10⁶ evaluations never hold 10⁶ curves in memory; :func:`sample_qoi`
draws the inputs of a Monte Carlo chunk by chunk from one seeded generator (the same seed gives the same
inputs whatever the chunk size). :class:`UQSetup` holds the estimator settings the studies of this package
share (rows per model call, confidence level, quantile levels, bootstrap size, target coefficient of
variation); the input distribution is a :class:`cranelib.inputs.InputDistribution`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..._common.validation import as_2d_finite, as_positive_int, as_real, as_seed
from ...inputs import InputDistribution, as_input_distribution
from ...physics.params import INPUT_NAMES, CraneParams
from ...physics.qoi import quantities
from .distribution import DEFAULT_LEVELS
from ...physics.simulate import simulate_batch
from ...physics.simulator import is_simulator

__all__ = ["QoISample", "UQSetup", "as_uq_setup", "direct_model", "evaluate", "sample_qoi", "draw_in_chunks",
           "DEFAULT_CHUNK"]

#: Rows per chunk: 10⁴ direct simulations hold 4 arrays of 10⁴ × 1501 float64 (about 0.5 GB).
DEFAULT_CHUNK = 10_000


@dataclass(frozen=True)
class UQSetup:
    """Estimator settings shared by the studies of :mod:`cranelib.studies.uq` (each reads the ones it uses).

    Parameters
    ----------
    chunk : int
        Rows evaluated by one model call (>= 1). Default :data:`DEFAULT_CHUNK`.
    conf : float
        Confidence level of every interval (0 < conf < 1). Default 0.95.
    levels : tuple of float
        Quantile levels of the Monte Carlo comparison. Default :data:`~cranelib.studies.uq.distribution.DEFAULT_LEVELS`.
    p_min : float
        Smallest exceedance probability of the default tail limits (0 < p_min < 0.5). Default 1e-4.
    num_resamples : int
        Bootstrap resamples of the Sobol' intervals (>= 2). Default 200.
    cov_target : float
        Coefficient of variation at which importance sampling stops (0 < cov_target <= 1). Default 0.05.
    """

    chunk: int = DEFAULT_CHUNK
    conf: float = 0.95
    levels: tuple = DEFAULT_LEVELS
    p_min: float = 1e-4
    num_resamples: int = 200
    cov_target: float = 0.05

    def __post_init__(self):
        put = object.__setattr__
        put(self, "chunk", as_positive_int("chunk", self.chunk))
        put(self, "conf", as_real("conf", self.conf, 0.0, 1.0, lo_open=True, hi_open=True))
        put(self, "levels", tuple(float(q) for q in np.asarray(self.levels, dtype=float).reshape(-1)))
        put(self, "p_min", as_real("p_min", self.p_min, 0.0, 0.5, lo_open=True, hi_open=True))
        put(self, "num_resamples", as_positive_int("num_resamples", self.num_resamples, 2))
        put(self, "cov_target", as_real("cov_target", self.cov_target, 0.0, 1.0, lo_open=True))


def as_uq_setup(setup) -> UQSetup:
    """``setup`` itself if it is a :class:`UQSetup`, the defaults if it is None; anything else raises."""
    if setup is None:
        return UQSetup()
    if not isinstance(setup, UQSetup):
        raise ValueError(f"setup = {setup!r} is invalid; allowed: a UQSetup or None")
    return setup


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
    params = CraneParams() if base is None else base

    def run(X):
        return simulate_batch(X, base=params, scheme=scheme, model=model).displacement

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
    model : callable or Simulator
        ``model(X) -> curves``, ``(m, 5) -> (m, nt)``, midspan deflection in m; or a simulator of
        :mod:`cranelib.physics.simulator` (``ModalSimulator``, ``cranelib.fe.FESimulator``, a ``CallableSimulator`` of
        one's own), whose ``run`` is called: every study of this package takes either.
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
    if is_simulator(model):
        model = model.run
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


def sample_qoi(model, n: int, seed, t, *, inputs: InputDistribution | None = None, chunk: int = DEFAULT_CHUNK,
               **kw) -> QoISample:
    """Monte Carlo: draw ``n`` inputs from ``inputs`` (default the paper's distribution; one generator seeded
    by ``seed``) chunk by chunk and :func:`evaluate` ``model`` on them (``base=inputs.base``).

    The inputs depend only on ``seed`` (not on ``chunk``). Extra keywords go to :func:`evaluate`.
    """
    inputs = as_input_distribution(inputs)
    n = as_positive_int("n", n)
    chunk = _check_chunk(chunk)
    X = draw_in_chunks(inputs, n, seed, chunk)
    return evaluate(model, X, t, base=inputs.base, chunk=chunk, **kw)


def draw_in_chunks(inputs: InputDistribution, n: int, seed, chunk: int) -> np.ndarray:
    """``n`` rows of ``inputs.sample`` drawn ``chunk`` at a time from one generator seeded by ``seed``
    (the same rows whatever ``chunk``)."""
    rng = np.random.default_rng(as_seed("seed", seed))
    return np.vstack([inputs.sample(min(chunk, n - a), rng) for a in range(0, n, chunk)])
