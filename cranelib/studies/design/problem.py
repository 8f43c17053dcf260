"""The girder design problem (issue 20): the family, the requirement, the model and the result records.

:mod:`cranelib.studies.design` solves it; this module states it.

The problem (issue 20)
    Geometrically similar girders scaled by ``s > 0``: mean ``EI(s) = 4.5e4 s⁴`` N·m², mean
    ``m_b(s) = 163.2 s²`` kg/m (``s = 1`` is the paper's girder); trolley, payload and cable as in the paper.
    Each of the five inputs scattered as ``x_i = mean_i (1 + 0.1 z_i)``, ``z ~ N(0, I)``. The trolley crosses
    the span at ``v`` in [0.2, 3.0] m/s; the pass lasts ``L / v`` (the time grid of each speed covers it:
    ``dt = (L/v) / ceil((L/v) / dt_max)``). Requirement: ``P(u_max > L/600) <= 1e-3`` (:class:`Requirement`:
    the limit, the probability and the quantity, ``u_max`` or the amplification factor). Answer: ``s*(v)``,
    the smallest ``s`` meeting it.
"""

from __future__ import annotations

import math
import sys
from dataclasses import asdict, dataclass, field, replace

import numpy as np
from scipy import optimize
from scipy.stats import norm

from ..._common.validation import as_positive_int, as_real
from ...physics.params import CraneParams, time_step
from ...physics.qoi import static_midspan_deflection
from ...inputs import SIGMA, InputDistribution
from ...physics.simulate import simulate_batch
from ...physics.simulator import is_simulator, peak_model
from ..reliability.methods import MIN_PROBABILITY

__all__ = ["QUANTITIES", "CERTIFICATES", "CHECK_RATIO", "Requirement", "GirderFamily", "Verification", "SpeedDesign", "DesignResult",
           "BruteForceDesign", "DesignSettings", "solver_model", "as_design_model", "static_root"]

QUANTITIES = ("u_max", "daf")
#: how the design study verifies its answers (:class:`DesignSettings`)
CERTIFICATES = ("is", "meta")
#: the check point's ratio to the design: the design is within 0.5 % of the lightest
CHECK_RATIO = 0.995


@dataclass(frozen=True)
class Requirement:
    """``P(quantity > limit) <= pf``.

    Attributes
    ----------
    limit : float
        The limit: m for ``"u_max"`` (default ``L/600`` of the paper's span, 0.01 m), dimensionless for ``"daf"``.
    pf : float
        Target probability, in (0, 1).
    quantity : {"u_max", "daf"}
        The peak midspan deflection over the pass, or it divided by the static deflection of the same inputs.
    conf : float
        Confidence of the verification intervals (two-sided).
    """

    limit: float = 6.0 / 600
    pf: float = 1e-3
    quantity: str = "u_max"
    conf: float = 0.95

    def __post_init__(self):
        if self.quantity not in QUANTITIES:
            raise ValueError(f"quantity = {self.quantity!r} is invalid; allowed: {', '.join(map(repr, QUANTITIES))}")
        unit = "m" if self.quantity == "u_max" else ""
        object.__setattr__(self, "limit", as_real("limit", self.limit, 0.0, None, lo_open=True, unit=unit))
        pf = as_real("pf", self.pf, 0.0, 1.0, lo_open=True, hi_open=True)
        if pf < MIN_PROBABILITY:
            raise ValueError(f"pf = {pf!r} is invalid; allowed range: {MIN_PROBABILITY:.1e} <= pf < 1 (beyond a "
                             "reliability index of 8 the normal inputs leave the model's physical range)")
        object.__setattr__(self, "pf", pf)
        object.__setattr__(self, "conf", as_real("conf", self.conf, 0.0, 1.0, lo_open=True, hi_open=True))

    def text(self) -> str:
        unit = " m" if self.quantity == "u_max" else ""
        return f"P({self.quantity} > {self.limit:.6g}{unit}) <= {self.pf:g}"


@dataclass(frozen=True)
class GirderFamily:
    """The girders ``s > 0`` around ``base`` (whose ``EI`` and ``m_b`` are those of ``s = 1``), the scatter
    ``sigma``, the speeds ``v_range`` (m/s) the family covers, the searched scales ``s_range`` and the largest
    time step ``dt_max`` (s)."""

    base: CraneParams = CraneParams()
    sigma: float = SIGMA  # the paper's, from the input floor
    v_range: tuple = (0.2, 3.0)
    s_range: tuple = (0.5, 4.0)
    dt_max: float = 0.01

    def __post_init__(self):
        object.__setattr__(self, "sigma", as_real("sigma", self.sigma, 0.0, 0.3, lo_open=True))
        object.__setattr__(self, "dt_max", as_real("dt_max", self.dt_max, 0.0, 0.05, lo_open=True, unit="s"))
        for name in ("v_range", "s_range"):
            r = tuple(getattr(self, name))
            if len(r) != 2 or not 0 < float(r[0]) < float(r[1]) or not all(map(math.isfinite, map(float, r))):
                raise ValueError(f"{name} = {r!r} is invalid; allowed: (lo, hi) with 0 < lo < hi")
            object.__setattr__(self, name, (float(r[0]), float(r[1])))
        s_top = 2 * math.pi / ((math.pi / self.base.L) ** 2 * math.sqrt(self.base.EI / self.base.m_b)) / (20 * self.dt_max)
        if self.s_range[1] > s_top:  # the fundamental period falls as 1/s: keep 20 steps in it
            raise ValueError(f"s_range = {self.s_range!r} is invalid; allowed: an upper end <= {s_top:.3g} (the "
                             f"stiffest girder's fundamental period must hold 20 steps of dt_max = {self.dt_max} s)")
        object.__setattr__(self, "_unit", InputDistribution(self.base, self.sigma))  # the map's validity: s-free

    def check_speed(self, v, name: str = "v") -> float:
        lo, hi = self.v_range
        x = as_real(name, v, unit="m/s")
        if not lo <= x <= hi:
            raise ValueError(f"{name} = {v!r} m/s is invalid; allowed range: {lo:g} <= {name} <= {hi:g} m/s (the "
                             "trolley speeds the girder family covers)")
        return x

    def check_scale(self, s, name: str = "s") -> float:
        return as_real(name, s, 0.0, None, lo_open=True)

    def mean_inputs(self, s) -> np.ndarray:
        """``[EI(s), m_b(s), m_c, m_p, l]``: N·m², kg/m, kg, kg, m."""
        mu = self.base.inputs()
        return mu * np.array([s ** 4, s ** 2, 1.0, 1.0, 1.0])

    def params(self, s, v) -> CraneParams:
        """The mean configuration of girder ``s`` at speed ``v``; its ``dt`` is the project's one rule's
        (:func:`cranelib.physics.params.time_step`: the largest step <= ``dt_max`` dividing the pass ``L/v``)."""
        s, v = self.check_scale(s), self.check_speed(v)
        dt, _ = time_step(self.base.L / v, self.dt_max)
        return self.base.with_inputs(self.mean_inputs(s)).replace(v=v, dt=dt)

    def inputs(self, s, v=None) -> InputDistribution:
        """The random inputs of girder ``s``: ``mean(s) (1 + sigma z)``; their base is :meth:`params` at speed ``v``
        (the family's base speed and time step where ``v`` is None)."""
        base = self.base.with_inputs(self.mean_inputs(self.check_scale(s))) if v is None else self.params(s, v)
        return InputDistribution(base, self.sigma)

    def physical(self, s, U) -> np.ndarray:
        """Inputs ``mean(s) (1 + sigma z)`` for the rows ``z`` of ``U`` (:meth:`InputDistribution.x`)."""
        return self.inputs(s).x(np.atleast_2d(U))

    def valid(self, U) -> np.ndarray:
        """Rows whose inputs are all positive (``z_i > -1/sigma``; :meth:`InputDistribution.valid`)."""
        return self._unit.valid(U)

    def u_static(self, s, U) -> np.ndarray:
        """Static midspan deflection ``(m_c + m_p) g L³ / (48 EI)`` of the rows ``U``, m (finite for every row: a
        non-positive stiffness, ``z_1 <= -1/sigma``, counts as a tiny one; such rows carry no weight)."""
        X = self.mean_inputs(s) * np.maximum(1.0 + self.sigma * np.atleast_2d(U), 1e-12)  # x(U), floored above 0
        b = self.base
        return (X[:, 2] + X[:, 3]) * b.g * b.L ** 3 / (48.0 * X[:, 0])

    def mass(self, s) -> float:
        """Girder mass per metre ``163.2 s²``, kg/m."""
        return float(self.base.m_b * s * s)

    def f1(self, s) -> float:
        """Fundamental frequency of the bare girder, Hz."""
        return float((math.pi / self.base.L) ** 2 * math.sqrt(self.base.EI / self.base.m_b) * s / (2 * math.pi))

    def alpha(self, s, v) -> float:
        """The moving-load speed parameter ``alpha = v / (2 f_1 L)``."""
        return float(v / (2 * self.f1(s) * self.base.L))


def solver_model(scheme: str = "implicit"):
    """The solver as the design study's model: ``(X (n, 5), params) -> u_max (n,)``, m (the peak alone)."""

    def run(X, params):
        return simulate_batch(X, base=params, scheme=scheme, validity="ignore", outputs="peak").u_max

    return run


def as_design_model(model):
    """The design study's model ``(X (n, 5), params) -> u_max (n,)`` (m): the modal solver for None, a simulator's
    peaks on each configuration (:func:`cranelib.physics.simulator.peak_model`, e.g. :class:`cranelib.fe.FESimulator`),
    or the callable itself."""
    if model is None:
        return solver_model()
    if is_simulator(model):
        return peak_model(model, per_params=True)
    if not callable(model):
        raise TypeError(f"model must be a simulator or a callable (X, params) -> u_max, got {model!r}")
    return model


class _Runs:
    """Counts the direct runs of a model ``(X, params) -> u_max`` and returns the requirement's quantity."""

    def __init__(self, model, family, req):
        self.model, self.family, self.req, self.n = model, family, req, 0

    def __call__(self, s, v, U):
        """The quantity at the rows ``U`` of girder ``s`` at speed ``v`` (``nan`` where an input is not positive)."""
        U = np.atleast_2d(U)
        ok = self.family.valid(U)
        q = np.full(len(U), np.nan)
        if ok.any():
            inputs = self.family.inputs(s, v)
            X = inputs.x(U[ok])
            u = np.asarray(self.model(X, inputs.base), dtype=float).reshape(-1)
            if u.shape != (int(ok.sum()),) or not np.all(np.isfinite(u)) or np.any(u <= 0):
                raise ValueError(f"the model returned {u.shape} values for {int(ok.sum())} inputs, or a non-finite or "
                                 "non-positive one; expected positive peak deflections (m)")
            self.n += u.size
            q[ok] = u if self.req.quantity == "u_max" else u / static_midspan_deflection(X, self.family.base)
        return q

    def log_daf(self, s, v, U, q):
        """``log(u_max / u_static)`` from the quantity ``q``."""
        return np.log(q) - (np.log(self.family.u_static(s, U)) if self.req.quantity == "u_max" else 0.0)


def _limit_state(family, req):
    log_lim = math.log(req.limit)
    if req.quantity == "daf":
        return lambda s, U, y: y - log_lim
    return lambda s, U, y: y + np.log(family.u_static(s, U)) - log_lim


def static_root(family: GirderFamily, req: Requirement) -> float:
    """The scale where ``P(u_static > limit) = pf`` (exact: ``(m_c + m_p) g L³/48 - limit EI`` is normal), a
    starting guess for ``"u_max"`` (the amplification factor adds to it); ``nan`` for ``"daf"``."""
    if req.quantity != "u_max":
        return math.nan
    b, sg = family.base, family.sigma
    k = b.g * b.L ** 3 / 48.0
    M, sM = b.m_c + b.m_p, sg * math.hypot(b.m_c, b.m_p)

    def h(s):
        EI = b.EI * s ** 4
        return (k * M - req.limit * EI) / math.hypot(k * sM, req.limit * sg * EI) + norm.isf(req.pf)

    lo, hi = 1e-3, 1e3
    return float(optimize.brentq(h, lo, hi, xtol=1e-12))


# ----------------------------------------------------------------------------------------------- records
@dataclass(frozen=True)
class Verification:
    """Direct importance sampling at ``s_design`` and at ``s_check = 0.995 s_design`` (the same draws).

    ``feasible``: the upper end of the interval at ``s_design`` is ``<= pf``; ``lightest``: the lower end at
    ``s_check`` is ``> pf``; ``certified``: both. ``n_samples`` draws, ``n_direct`` solver runs (two per draw).
    """

    v: float
    s_design: float
    s_check: float
    prob: float
    lo: float
    hi: float
    prob_check: float
    lo_check: float
    hi_check: float
    n_samples: int
    n_direct: int
    feasible: bool
    lightest: bool

    @property
    def certified(self) -> bool:
        return self.feasible and self.lightest


@dataclass(frozen=True)
class SpeedDesign:
    """The answer at one speed ``v`` (m/s): the surrogate's root ``s_root`` and its estimate ``p_root``
    ``[p_root_lo, p_root_hi]``, the reported ``s_design``, its girder mass per metre ``mass`` (kg/m),
    ``alpha = v/(2 f_1 L)`` of the design, the amplification factor of its mean configuration ``daf_mean``, and
    the verifications (the last one is the answer's)."""

    v: float
    s_root: float
    p_root: float
    p_root_lo: float
    p_root_hi: float
    s_design: float
    mass: float
    alpha: float
    daf_mean: float
    verifications: tuple

    @property
    def verification(self) -> Verification:
        return self.verifications[-1]

    @property
    def certified(self) -> bool:
        return self.verification.certified


@dataclass(frozen=True)
class DesignResult:
    """The surrogate route's answers with their cost: ``n_train`` solver runs to learn the GP (its final
    training set), ``n_verify`` to verify, ``seconds_learning`` and ``seconds_verification`` wall time, and the
    GP's accuracy at the verification draws (``accuracy``: relative errors of the quantity and the share of
    draws put on the right side of the limit). ``surrogate`` (the GP) is not written by :meth:`to_dict`."""

    requirement: Requirement
    designs: tuple
    n_train: int
    n_verify: int
    seconds_learning: float
    seconds_verification: float
    accuracy: dict
    history: tuple = field(default=())
    surrogate: object = field(default=None, repr=False, compare=False)

    @property
    def n_direct(self) -> int:
        return self.n_train + self.n_verify

    @property
    def seconds(self) -> float:
        return self.seconds_learning + self.seconds_verification

    @property
    def certified(self) -> bool:
        return all(d.certified for d in self.designs)

    def to_dict(self) -> dict:
        d = {k: v for k, v in asdict(replace(self, surrogate=None)).items() if k != "surrogate"}
        for row, des in zip(d["designs"], self.designs):
            row["certified"] = des.certified
            for vr, ver in zip(row["verifications"], des.verifications):
                vr["certified"] = ver.certified
        d.update(n_direct=self.n_direct, seconds=self.seconds, certified=self.certified,
                 history=[list(h) for h in self.history])
        return d

    @classmethod
    def from_dict(cls, d: dict) -> "DesignResult":
        """The result of :meth:`to_dict` (read back from JSON; its derived keys ``n_direct``, ``seconds``,
        ``certified`` and a command's ``speeds`` are left out): the same record, without the surrogate."""
        def plain(kind, row, drop=("certified",)):
            return kind(**{k: v for k, v in row.items() if k not in drop})

        designs = tuple(SpeedDesign(**{k: v for k, v in row.items() if k not in ("certified", "verifications")},
                                    verifications=tuple(plain(Verification, x) for x in row["verifications"]))
                        for row in d["designs"])
        return cls(requirement=plain(Requirement, d["requirement"], ()), designs=designs, n_train=d["n_train"],
                   n_verify=d["n_verify"], seconds_learning=d["seconds_learning"],
                   seconds_verification=d["seconds_verification"], accuracy=dict(d["accuracy"]),
                   history=tuple(tuple(h) for h in d.get("history", ())))


@dataclass(frozen=True)
class BruteForceDesign:
    """The peer at one speed: bisection with common random numbers. ``steps`` evaluations of ``n_samples`` draws
    each (bracket ends included), ``n_form`` runs of the FORM search, ``s_design`` the bracket's upper end,
    ``verification`` its certificates (the bracket's two ends)."""

    v: float
    s_design: float
    steps: int
    n_samples: int
    n_form: int
    n_direct: int
    seconds: float
    verification: Verification

    @property
    def certified(self) -> bool:
        return self.verification.certified

    def to_dict(self) -> dict:
        d = asdict(self)
        d["certified"] = self.certified
        return d


def _say(progress, text):
    if progress:
        print(text, file=sys.stderr, flush=True)



@dataclass(frozen=True)
class DesignSettings:
    """The surrogate route's sizes.

    Attributes
    ----------
    n_init : int
        Solver runs of the space-filling start (a Latin hypercube over ``log s``, ``v`` and ``z``).
    batch : int
        Solver runs added per unconverged speed and learning step.
    n_population : int
        Importance-sampling population of each speed's surrogate estimate.
    misclassified : float
        Learning stops when every speed's expected misclassified share of ``P`` is at most this ...
    s_rtol : float
        ... and its root has moved by at most this (relative) in the last step.
    max_train : int
        Budget of learning runs (the space-filling start included).
    n_block, n_verify : int
        Verification draws per block and at most per verification (two solver runs per draw).
    max_rounds : int
        Verifications per speed (a failed one moves the root and verifies again).
    certificate : {"is", "meta"}
        How each answer is verified: ``"is"``, direct importance sampling from ``Normal(centre, I)`` (two model
        runs per draw, blocks of ``n_block``); ``"meta"``, meta-model importance sampling (Dubourg, Sudret &
        Deheeger 2013), the density drawn from the learned limit state itself, so that a few dozen model runs
        decide a certificate (for an expensive model, e.g. the FE girder): see :func:`~.search.verify_meta`.
    meta_block, meta_population : int
        ``"meta"``: model runs per block at each of the two scales (at most ``n_verify``), and the population of
        GP predictions the density is drawn from.
    meta_spread : float
        ``"meta"``: the least standard deviation of the GP's limit state (``log u_max``) in the density, a floor
        under the GP's own error bars (default 0.01, twice the GP's rms error at the chapter 13 verification).
    """

    n_init: int = 30
    batch: int = 3
    n_population: int = 20_000
    misclassified: float = 0.02
    s_rtol: float = 2e-4
    max_train: int = 400
    n_block: int = 1000
    n_verify: int = 16_000
    max_rounds: int = 3
    certificate: str = "is"
    meta_block: int = 25
    meta_population: int = 200_000
    meta_spread: float = 0.01

    def __post_init__(self):
        if self.certificate not in CERTIFICATES:
            raise ValueError(f"certificate = {self.certificate!r} is invalid; allowed: "
                             f"{', '.join(map(repr, CERTIFICATES))}")
        for name, lo in (("n_init", 8), ("batch", 1), ("n_population", 1000), ("max_train", 10), ("n_block", 100),
                         ("n_verify", 100), ("max_rounds", 1), ("meta_block", 10), ("meta_population", 1000)):
            object.__setattr__(self, name, as_positive_int(name, getattr(self, name), lo))
        object.__setattr__(self, "misclassified", as_real("misclassified", self.misclassified, 0.0, 1.0, lo_open=True))
        object.__setattr__(self, "s_rtol", as_real("s_rtol", self.s_rtol, 0.0, 0.01, lo_open=True))
        object.__setattr__(self, "meta_spread", as_real("meta_spread", self.meta_spread, 0.0, 1.0))
