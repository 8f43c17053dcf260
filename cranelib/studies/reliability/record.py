"""The reliability methods' common parts: the request they share, the result record, the counted model and the
progress display.

Every method of :func:`cranelib.studies.reliability.reliability` is called as ``method(model, request, progress)``:
``model`` a :class:`Counted` ``X (n, 5) -> u_max (n,)``, ``request`` a :class:`Request`, ``progress`` a
:class:`Progress`; it returns the fields of its :class:`ReliabilityEstimate` (the record of all three).
"""

from __future__ import annotations

import math
import sys
from dataclasses import asdict, dataclass, field, fields

import numpy as np
from scipy.stats import norm

from ...inputs import InputDistribution
from ...physics.params import CraneParams
from ...physics.simulate import simulate_batch

__all__ = ["METHODS", "MIN_PROBABILITY", "Request", "ReliabilityEstimate", "Progress", "Counted", "u_max_model"]

METHODS = ("direct", "is", "active")
#: the smallest probability a request may resolve: beyond a reliability index of 8 the normal inputs leave the
#: model's physical range (10 sigma makes a stiffness zero) long before any sampling could see an exceedance
MIN_PROBABILITY = float(norm.sf(8.0))


@dataclass(frozen=True)
class Request:
    """What every method is asked (checked by :func:`~cranelib.studies.reliability.reliability`): ``P(u_max >
    limit)`` (m) for the random ``inputs``, every draw seeded by ``seed``, an interval at confidence ``conf`` of
    relative half-width ``rel_halfwidth``, at most ``max_direct`` direct runs."""

    limit: float
    inputs: InputDistribution
    seed: int
    conf: float
    rel_halfwidth: float
    max_direct: int


@dataclass(frozen=True)
class ReliabilityEstimate:
    """``P(u_max > limit)`` with its ``conf`` interval ``[lo, hi]``.

    Attributes
    ----------
    limit : float
        The deflection limit, m.
    method : str
        ``"direct"``, ``"is"`` or ``"active"``.
    prob, lo, hi, conf : float
        The estimate and its two-sided interval at confidence ``conf``.
    n_direct : int
        Direct simulations used, all included (training, FORM, checks).
    seconds : float
        Wall time of the estimate, s.
    cov : float
        Coefficient of variation of the sampling part of the estimate.
    beta : float or None
        Reliability index of the design point (``"is"``, ``"active"``).
    design_u : tuple or None
        Design point in the standard normal space.
    misclassified : float or None
        ``"active"``: the expected misclassified population weight relative to ``prob``.
    check_agreement : float or None
        ``"active"``: share of the solver's check points on the side of the limit the GP predicted.
    n_check : int
        ``"active"``: solver check points.
    n_beyond_validity : int
        Direct runs whose peak deflection exceeded the model's small-deflection bound ``L/10`` (they count as
        exceedances of any smaller limit; the Euler–Bernoulli girder is not derived for them).
    history : tuple
        ``"active"``: ``(n_direct, prob, misclassified)`` after each refit.
    """

    limit: float
    method: str
    prob: float
    lo: float
    hi: float
    conf: float
    n_direct: int
    seconds: float
    cov: float
    beta: float | None = None
    design_u: tuple | None = None
    misclassified: float | None = None
    check_agreement: float | None = None
    n_check: int = 0
    n_beyond_validity: int = 0
    history: tuple = field(default=())

    @property
    def crude_runs_for_same_interval(self) -> int:
        """Crude Monte Carlo runs whose normal interval would be as narrow: ``z² (1 - p) / (p h²)`` with ``h`` the
        relative half-width ``(hi - lo) / (2 p)``."""
        if self.prob <= 0 or self.hi <= self.lo:
            return 0
        z = norm.ppf(0.5 + self.conf / 2)
        h = (self.hi - self.lo) / (2 * self.prob)
        return int(math.ceil(z * z * (1 - self.prob) / (self.prob * h * h)))

    def to_dict(self) -> dict:
        """The record as plain JSON values (floats, ints, lists), with ``crude_runs_for_same_interval``;
        :meth:`from_dict` reads it back."""
        d = _plain(asdict(self))
        d["crude_runs_for_same_interval"] = self.crude_runs_for_same_interval
        return d

    @classmethod
    def from_dict(cls, d: dict) -> "ReliabilityEstimate":
        """The record of :meth:`to_dict` (read back from JSON): the same record, field for field."""
        names = {f.name for f in fields(cls)}
        unknown = sorted(set(d) - names - {"crude_runs_for_same_interval"})
        if unknown:
            raise ValueError(f"a reliability record has no field {unknown[0]!r}; allowed: {', '.join(sorted(names))}")
        kw = {k: v for k, v in d.items() if k in names}
        if kw.get("design_u") is not None:
            kw["design_u"] = tuple(float(x) for x in kw["design_u"])
        kw["history"] = tuple((int(n), float(p), float(m)) for n, p, m in kw.get("history", ()))
        return cls(**kw)


def _plain(v):
    """``v`` with numpy scalars and arrays as Python numbers and lists, tuples as lists."""
    if isinstance(v, dict):
        return {k: _plain(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    if isinstance(v, np.ndarray):
        return _plain(v.tolist()) if v.ndim else v.item()
    if isinstance(v, np.generic):
        return v.item()
    return v


class Progress:
    """What an estimate shows while it runs: with ``on``, a bar of the direct runs against the budget ``total``
    (tqdm, the ``[progress]`` extra; each step's state beside it), or plain lines on stderr where tqdm is
    missing; nothing without ``on``."""

    def __init__(self, on: bool, total: int, desc: str):
        self.on, self.bar = bool(on), None
        if self.on:
            try:
                from tqdm.auto import tqdm
            except ImportError:  # the [progress] extra is not installed: plain lines
                tqdm = None
            if tqdm is not None:
                self.bar = tqdm(total=total, desc=desc, unit="run", dynamic_ncols=True)  # on stderr

    def runs(self, n: int) -> None:
        if self.bar is not None:
            if self.bar.n + n > self.bar.total:  # the last checks may pass the budget
                self.bar.total = self.bar.n + n
            self.bar.update(n)

    def say(self, text: str) -> None:
        if self.bar is not None:
            self.bar.set_postfix_str(text)
        elif self.on:
            print(text, file=sys.stderr, flush=True)

    def close(self, interrupted: bool = False) -> None:
        if self.bar is not None:
            if interrupted:  # leave no half-drawn bar above the caller's one line
                self.bar.leave = False
            else:  # done within the budget: the bar ends full, at the runs used
                self.bar.total = self.bar.n
            self.bar.close()


class Counted:
    """A model ``X -> u_max`` that counts its runs and those beyond the small-deflection bound ``L/10``."""

    def __init__(self, fn, bound, progress: Progress | None = None):
        self.fn, self.n, self.beyond, self.bound, self.progress = fn, 0, 0, bound, progress

    def __call__(self, X):
        X = np.atleast_2d(np.asarray(X, dtype=float))
        u = np.asarray(self.fn(X), dtype=float).reshape(-1)
        if u.shape != (X.shape[0],) or not np.all(np.isfinite(u)):
            bad = "shape " + str(u.shape) if u.shape != (X.shape[0],) else f"a non-finite value at row {int(np.flatnonzero(~np.isfinite(u))[0])}"
            raise ValueError(f"model returned {bad} for {X.shape[0]} inputs; expected {X.shape[0]} finite peak deflections (m)")
        self.n += X.shape[0]
        self.beyond += int(np.count_nonzero(u > self.bound))
        if self.progress is not None:
            self.progress.runs(X.shape[0])
        return u


def u_max_model(base: CraneParams | None = None, scheme: str = "implicit"):
    """The solver as a limit-state model: ``X (n, 5) -> u_max (n,)``, peak midspan deflection in m."""
    p = CraneParams() if base is None else base

    def run(X):  # the peak alone (no curve is kept); the runs beyond L/10 are counted by the caller, not warned of
        return simulate_batch(X, base=p, scheme=scheme, validity="ignore", outputs="peak").u_max

    return run
