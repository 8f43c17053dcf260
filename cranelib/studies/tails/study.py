"""Is the surrogate right in the tails? Variants of it measured against the direct solver (issue 19).

A *variant* (:class:`Variant`) is a way to build the surrogate: its target (the curves, or the curves divided
by their static deflection, :mod:`cranelib.surrogate.target`), its inputs (the five as they are, or
physically meaningful ones: :func:`physical_features`), its training design (the paper's random sample, a
Latin hypercube, the ±4 sigma box, or a ball in standard-normal space: :func:`ball_design`), its KL order and
an ensemble of several seeds (:class:`cranelib.surrogate.ensemble.Ensemble`, mean prediction and a band
calibrated on held-out training rows). :func:`tail_study` builds each variant on ``n_replicates`` training
sets and reports, per variant and replicate (:class:`TailRecord`):

* held-out R² and fluctuation R² of the curves (fresh Monte Carlo configurations the surrogate never saw);
* the relative error of ``u_max`` against the Mahalanobis distance of the input, out to 5 sigma (random
  directions at fixed distances);
* chapter 11's comparison (:mod:`cranelib.studies.uq.study`): the quantile table of ``u_max`` and DAF and
  their Kolmogorov–Smirnov distances, and the exceedance of ``u_max`` at the 8 limits
  :func:`~cranelib.studies.uq.study.tail_limits` of the direct sample, against the direct Clopper–Pearson
  interval; the direct Monte Carlo is one sample (seed ``uq_seed``) shared by every variant and replicate,
  the surrogate evaluated on ``n_surrogate`` inputs whose first ``n_direct`` are the direct ones;
* what the KL order alone costs: the KS distance of the DAF when every direct curve is replaced by its
  own projection on the variant's first ``p`` KL eigenfunctions (exact coordinates, no regressor), and the KS
  distance of the surrogate on the direct inputs alone (paired: no sampling noise between the two samples);
* for a model with a band (an ensemble, or a ``gp`` surrogate), the share of the held-out curve points inside its
  stated 95 % band, and the share of ``u_max`` inside the band's peak interval ``[max_t lo, max_t hi]`` on the
  held-out inputs and at each Mahalanobis distance: does the band widen where the error grows?

The issue's targets (:func:`targets_met`): every one of the 8 exceedances inside the direct interval, the
99.9 % quantile of ``u_max`` inside the direct interval, and the DAF's KS distance below
:data:`~cranelib.studies.uq.study.KS_AGREE`. Seeds: replicate ``r`` draws its training design, held-out
sample, directions and fits from ``numpy.random.SeedSequence([seed, r])``.

Measured (``benchmarks/bench_tails.py``, record ``bench_tails_20261224T101910Z``: 20 replicates of 950 curves,
10⁵ direct and 10⁶ surrogate runs; medians, worst in brackets): the DAF's KS distance is 0.031 [0.078] for the
paper's surrogate, 0.021 [0.082] with the static target, 0.019 [0.036] for an ensemble of 5 of those, and 0.0053
[0.0079] for ``static-p20-wide`` (20 coordinates, three hidden layers of 20, 3 restarts), the only variant below
0.01 in every replicate; the KL order alone (exact coordinates) gives 0.019–0.020 at 10 coordinates and 0.0062
[0.0070] at 20, so at 10 no regressor can meet the target. ``static-p20-wide`` also keeps all 8 exceedances and
the 99.9 % quantile inside the direct interval in every replicate (the static target: 75 % and 95 % of the
replicates; the paper's: 35 % and 65 %). Without the restarts the same network stopped in a poor fit in one of
five replicates (KS 0.018). The ensemble's stated 95 % band covered 95.1 % of the held-out curve points (median).

"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass, field

import numpy as np

from ..._common.validation import as_positive_int, as_real, check_finite_rows
from ...inputs import InputDistribution, as_input_distribution
from ...inputs.designs import DESIGNS, design_unit
from ...kl import metrics
from ...physics.params import INPUT_NAMES, CraneParams, check_positive_inputs
from ...physics.qoi import quantities
from ...physics.simulate import simulate_batch
from ..comparison.study import _streams
from ..uq.distribution import DEFAULT_LEVELS, exceedance, ks_distance, quantiles
from ..uq.models import evaluate
from ..uq.study import KS_AGREE, tail_limits

__all__ = ["Variant", "VARIANTS", "TailSettings", "QUICK", "FULL", "TailRecord", "TailStudy", "tail_study",
           "ball_design", "physical_features", "targets_met", "summarize"]

def ball_design(n: int, seed, radius: float = 5.0, *, inputs: InputDistribution | None = None):
    """``n`` inputs uniform in the ball ``|z| <= radius`` of the standard-normal space of ``inputs`` (default the
    paper's), ``x = mean (1 + sigma z)`` (:meth:`~cranelib.inputs.InputDistribution.x`).

    A Latin hypercube (:func:`cranelib.inputs.designs.design_unit`) mapped through the normal quantile gives
    the directions; each radius ``r`` is mapped to ``radius F(r²)^(1/5)`` (``F`` the chi² CDF with 5 degrees
    of freedom), which fills the ball evenly. ``radius * sigma < 1`` keeps every input positive.
    """
    from scipy.stats import chi2, norm

    n = as_positive_int("n", n)
    inputs = as_input_distribution(inputs)
    radius = as_real("radius", radius, 0.0, 1.0 / inputs.sigma, lo_open=True, hi_open=True)
    z = norm.ppf(design_unit(n, len(INPUT_NAMES), "lhs", seed))
    r = np.linalg.norm(z, axis=1, keepdims=True)
    z = z / r * (radius * chi2.cdf(r ** 2, z.shape[1]) ** (1.0 / z.shape[1]))
    return inputs.x(z)


def physical_features(X, base: CraneParams | None = None) -> np.ndarray:
    """Physically meaningful inputs of ``[EI, m_b, m_c, m_p, l]``: ``[L³/(48 EI)`` (m/N, the midspan
    flexibility), ``m_b`` (kg/m), ``m_c + m_p`` (kg, the moving mass), ``m_p / (m_c + m_p)`` (the payload's
    share), ``sqrt(g / l) / (2 pi)`` (Hz, the pendulum frequency)``]``; one-to-one with the inputs."""
    p = base or CraneParams()
    X = np.asarray(X, dtype=np.float64)
    if X.ndim != 2 or X.shape[1] != len(INPUT_NAMES):
        raise ValueError(f"X must have shape (n, {len(INPUT_NAMES)}) with columns {INPUT_NAMES}, got {X.shape}")
    check_finite_rows("X", X)
    check_positive_inputs(X)  # a non-positive stiffness or rope has no flexibility or frequency (was a NaN)
    EI, m_b, m_c, m_p, ell = X.T
    M = m_c + m_p
    return np.column_stack([p.L ** 3 / (48.0 * EI), m_b, M, m_p / M, np.sqrt(p.g / ell) / (2.0 * np.pi)])


@dataclass(frozen=True)
class Variant:
    """One way to build the surrogate.

    ``target`` ``"curve"`` or ``"static"``; ``features`` ``"raw"`` (the five inputs) or ``"physical"``
    (:func:`physical_features`, fitted through the regressor; the static scale uses the raw inputs); ``design``
    one of :data:`cranelib.inputs.designs.DESIGNS` or ``"ball"`` (:func:`ball_design`), ``width`` its
    half-width or radius in sigma; ``p`` the KL order; ``regressor`` and ``regressor_options`` as
    :meth:`cranelib.surrogate.Surrogate.fit`; ``n_members`` > 1: an :class:`~cranelib.surrogate.ensemble.Ensemble`
    (its mean predicts), band calibrated on the share ``calibration`` of the training rows.
    """

    name: str
    target: str = "curve"
    features: str = "raw"
    design: str = "random"
    width: float = 4.0
    p: int = 10
    regressor: str = "lm-mlp-fast"
    regressor_options: dict = field(default_factory=dict)
    n_members: int = 1
    calibration: float = 0.1

    def check(self):
        from ...surrogate.target import make_target

        make_target(self.target)
        if self.features not in ("raw", "physical"):
            raise ValueError(f"features = {self.features!r} is invalid; allowed: 'raw', 'physical'")
        if self.design not in DESIGNS + ("ball",):
            raise ValueError(f"design = {self.design!r} is invalid; allowed: {', '.join(map(repr, DESIGNS + ('ball',)))}")
        as_positive_int("p", self.p)
        as_positive_int("n_members", self.n_members)
        return self


#: The variants measured by ``benchmarks/bench_tails.py``: the paper's surrogate and the physics-scaled ones.
VARIANTS = {v.name: v for v in (
    Variant("paper"),
    Variant("static", target="static"),
    Variant("static-physical", target="static", features="physical"),
    Variant("static-p20", target="static", p=20),
    Variant("static-p20-lhs", target="static", p=20, design="lhs"),
    Variant("static-p20-ball5", target="static", p=20, design="ball", width=5.0),
    Variant("static-p20-ens5", target="static", p=20, n_members=5),
    Variant("static-ens5", target="static", n_members=5),
    Variant("static-p20-h20", target="static", p=20, regressor_options={"hidden": (20, 20, 20), "epochs": 200}),
    # the same with 3 restarts (the lowest validation error kept): one run in four of the above stops in a poor fit
    Variant("static-p20-wide", target="static", p=20,
            regressor_options={"hidden": (20, 20, 20), "epochs": 200, "restarts": 3}),
)}


@dataclass(frozen=True)
class TailSettings:
    """Sizes of a tail study: ``n_train`` training curves, ``n_heldout`` fresh held-out ones, ``n_direct`` direct
    and ``n_surrogate`` surrogate Monte Carlo runs (the chapter's: 10⁵ and 10⁶), ``radii`` (Mahalanobis
    distances) with ``n_directions`` each, ``p_min`` of the lowest limit, ``n_replicates``."""

    n_train: int = 950
    n_heldout: int = 500
    n_direct: int = 100_000
    n_surrogate: int = 1_000_000
    radii: tuple = (0.0, 1.0, 2.0, 3.0, 4.0, 5.0)
    n_directions: int = 40
    p_min: float = 1e-4
    n_replicates: int = 20

    def __post_init__(self):
        for name in ("n_train", "n_heldout", "n_direct", "n_surrogate", "n_directions", "n_replicates"):
            as_positive_int(name, getattr(self, name))
        as_real("p_min", self.p_min, 0.0, 1.0, lo_open=True, hi_open=True)
        r = np.asarray(self.radii, dtype=float).reshape(-1)
        if r.size == 0 or not np.all(np.isfinite(r) & (r >= 0)):
            raise ValueError(f"radii = {self.radii!r} is invalid; allowed: one or more finite distances >= 0")


#: The chapter's sizes on 20 replicates (``benchmarks/bench_tails.py``).
FULL = TailSettings()
#: A few seconds per variant and replicate: 3 replicates, small Monte Carlo sizes (the tests).
QUICK = TailSettings(n_train=150, n_heldout=60, n_direct=1500, n_surrogate=3000, n_directions=6, p_min=2e-3,
                     n_replicates=3)


@dataclass
class TailRecord:
    """One variant on one replicate (m for ``u_max``; relative errors as fractions).

    ``r2``, ``r2_fluctuation`` (held-out curves); ``radii``, ``err_median``, ``err_max`` (relative error of
    ``u_max`` at each Mahalanobis distance over the directions); ``max_rel_err_mc`` and ``median_rel_err_mc``
    (paired, over the direct Monte Carlo inputs); ``quantiles`` (``{"u_max"|"daf": {"direct"|"surrogate":
    QuantileTable}}``), ``ks_u``, ``ks_daf``; ``limits``, ``exc_direct``, ``exc_surrogate`` (Exceedance),
    ``inside`` (bool per limit); ``q999_inside``; ``ks_daf_paired`` (the surrogate on the direct inputs only),
    ``ks_daf_truncation`` (the direct curves through the variant's KL at order ``p``: a regressor without error; not a
    lower bound, since a regressor's errors can offset the truncation's);
    ``band_coverage`` (share of held-out curve points in the stated band; models with a band, else None),
    ``band_scale``, ``band_coverage_u`` (held-out ``u_max`` in the band's peak interval) and
    ``band_coverage_u_by_radius`` (the same along the rays, per radius); ``fit_s``.
    """

    variant: str
    replicate: int
    r2: float
    r2_fluctuation: float
    radii: np.ndarray
    err_median: np.ndarray
    err_max: np.ndarray
    max_rel_err_mc: float
    median_rel_err_mc: float
    quantiles: dict
    ks_u: float
    ks_daf: float
    limits: np.ndarray
    exc_direct: object
    exc_surrogate: object
    inside: np.ndarray
    q999_inside: bool
    band_coverage: float | None
    band_scale: float | None
    fit_s: float
    ks_daf_paired: float = float("nan")
    ks_daf_truncation: float = float("nan")
    band_coverage_u: float | None = None
    band_coverage_u_by_radius: np.ndarray | None = None

    @property
    def n_inside(self) -> int:
        return int(np.sum(self.inside))


@dataclass
class TailStudy:
    """Every :class:`TailRecord` of a :func:`tail_study`, and its settings."""

    records: list
    settings: TailSettings
    variants: dict
    inputs: InputDistribution | None = None  # the random inputs the study sampled

    def by_variant(self, name: str) -> list:
        return [r for r in self.records if r.variant == name]


class _Model:
    """A fitted variant as the model ``X -> curves`` of :mod:`cranelib.studies.uq` (the raw five inputs)."""

    def __init__(self, fitted, variant: Variant, base):
        from ...surrogate.target import make_target

        self.fitted, self.variant, self.base = fitted, variant, base
        # with physical features the regressor sees the features, so the scale is applied here
        self.scale = make_target(variant.target).scale if variant.features == "physical" else None

    def _inputs(self, X):
        return physical_features(X, self.base) if self.variant.features == "physical" else X

    def __call__(self, X):
        c = self.fitted.predict(self._inputs(X), warn=False)
        return c if self.scale is None else c * self.scale(np.asarray(X, dtype=np.float64))[:, None]

    @property
    def has_band(self) -> bool:
        """An ensemble, or a surrogate whose regressor has a posterior (``gp``)."""
        f = self.fitted
        return hasattr(f, "members") or getattr(f.regressor, "predict_std", None) is not None

    def kl_and_scale(self):
        """``(kl, p, scale)``: the KL expansion the regressor's coordinates belong to, its order and the curves'
        per-configuration scale (a callable of the raw inputs, or None)."""
        from ...surrogate.target import make_target

        sur = self.fitted.members[0] if hasattr(self.fitted, "members") else self.fitted
        scale = self.scale if self.scale is not None else make_target(self.variant.target).scale
        return sur.kl, sur.p, scale

    @property
    def band_scale(self) -> float:
        """The factor the band's spread was scaled by on calibration rows (1 when uncalibrated)."""
        f = self.fitted
        return float(getattr(f, "scale", None) or getattr(f, "band_scale", None) or 1.0)

    @property
    def band_level(self) -> float:
        """The coverage the band states (an uncalibrated ``gp`` band: 0.95, the default of ``predict``)."""
        f = self.fitted
        return float(getattr(f, "level", None) or getattr(f, "band_level", None) or 0.95)

    def band(self, X):
        """``(mean, lo, hi)`` of an ensemble or a ``gp`` surrogate."""
        m, lo, hi = self.fitted.predict(self._inputs(X), return_band=True, warn=False)
        if self.scale is not None:
            s = self.scale(np.asarray(X, dtype=np.float64))[:, None]
            m, lo, hi = m * s, lo * s, hi * s
        return m, lo, hi


def _fit(variant: Variant, X, C, t, seed, base) -> _Model:
    from ...surrogate import Surrogate
    from ...surrogate.ensemble import Ensemble
    from ...surrogate.regressors.base import one_blas_thread
    from ...surrogate.target import make_target

    target = variant.target
    if variant.features == "physical":
        s = make_target(target).scale(X)
        X, C, target = physical_features(X, base), (C if s is None else C / s[:, None]), "curve"
    kw = dict(regressor=variant.regressor, regressor_options=dict(variant.regressor_options), kl={"target": target})
    with warnings.catch_warnings(), one_blas_thread():
        warnings.simplefilter("ignore", UserWarning)
        if variant.n_members > 1:
            fitted = Ensemble.fit(X, C, t, variant.p, n_members=variant.n_members, calibration=variant.calibration,
                                  seed=seed, **kw)
        else:
            fitted = Surrogate.fit(X, C, t, variant.p, seed=seed, **kw)
    return _Model(fitted, variant, base)


def _design(variant: Variant, n, seed, inputs: InputDistribution):
    if variant.design == "ball":
        return ball_design(n, seed, variant.width, inputs=inputs)
    return inputs.sample(n, seed, variant.design, width=variant.width)


def _rays(n_directions, radii, seed, inputs: InputDistribution):
    """Inputs at each Mahalanobis distance of ``radii`` along ``n_directions`` random directions."""
    d = np.random.default_rng(seed).standard_normal((n_directions, len(INPUT_NAMES)))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    return np.vstack([inputs.x(d, r) for r in radii])


def _truncated_daf(model, C32, X, t, base, chunk: int = 10_000) -> np.ndarray:
    """DAF of the curves ``C32`` (float32 rows, the direct ones) projected on the model's first ``p`` KL
    eigenfunctions and reconstructed: the DAF a regressor with exact coordinates would give."""
    kl, p, scale = model.kl_and_scale()
    out = np.empty(C32.shape[0])
    for a in range(0, C32.shape[0], chunk):
        b = min(C32.shape[0], a + chunk)
        C = C32[a:b].astype(np.float64)
        s = scale(X[a:b])
        rec = kl.reconstruct(kl.transform(C if s is None else C / s[:, None], p))
        out[a:b] = quantities(X[a:b], rec if s is None else rec * s[:, None], t, base=base).daf
    return out


def _peak_band_coverage(lo, hi, u_ref):
    """Whether each ``u_ref`` lies inside ``[max_t lo, max_t hi]`` of a band ``(lo, hi)`` (bools per row)."""
    return (u_ref >= lo.max(axis=1)) & (u_ref <= hi.max(axis=1))


def _band_counts(model, Xh, Ch, uh, X_ray, u_ray, shape):
    """A model's band counted on held-out curves ``Ch`` (peaks ``uh``) and along the rays (peaks ``u_ray``, rows
    ``shape = (radii, directions)``): share of curve points inside, share of held-out peaks inside the peak
    interval, the same per radius, and the band on the rays ``(mean, lo, hi)``. Each band is predicted once."""
    _, lo, hi = model.band(Xh)
    ray = model.band(X_ray)
    by_radius = _peak_band_coverage(ray[1], ray[2], u_ray).reshape(shape).mean(axis=1)
    return (float(np.mean((Ch >= lo) & (Ch <= hi))), float(np.mean(_peak_band_coverage(lo, hi, uh))), by_radius,
            ray)


def _rel_err_u(model, X, u_ref, t, base):
    u = quantities(X, model(X), t, base=base).u_max
    return np.abs(u - u_ref) / np.abs(u_ref)


def tail_study(variants=("paper", "static"), settings: TailSettings = QUICK, *, seed: int = 2023, uq_seed: int = 11,
               inputs: InputDistribution | None = None, scheme: str = "implicit", progress=None) -> TailStudy:
    """Build each variant on ``settings.n_replicates`` training sets and measure it against the direct solver.

    Parameters
    ----------
    variants : sequence of str or Variant
        Names in :data:`VARIANTS` or :class:`Variant` objects.
    settings : TailSettings
        Sizes (:data:`QUICK`: a few seconds per variant and replicate; :data:`FULL`: chapter 11's).
    seed : int
        Seeds the replicates (training designs, held-out samples, directions, fits).
    uq_seed : int
        Seed of the direct Monte Carlo inputs (chapter 11: 11).
    inputs : InputDistribution, optional
        The random inputs (their base: the mean configuration and ``L``, ``g``, ``dt``; their ``sigma``: the
        scatter every sample, design and ray is drawn with); default the paper's.
    scheme : str
        Time integration of the direct solver.
    progress : callable, optional
        Called with each :class:`TailRecord` as it is done.

    Returns
    -------
    TailStudy

    Notes
    -----
    The direct curves are kept in float32 for the KL-order check: ``n_direct x nt x 4`` bytes (600 MB for 10⁵
    curves of 1501 steps).
    """
    inputs = as_input_distribution(inputs)
    base = inputs.base
    vs = {}
    for v in variants:
        if isinstance(v, str) and v not in VARIANTS:
            raise ValueError(f"variants entry {v!r} is invalid; allowed: {', '.join(map(repr, VARIANTS))} or a Variant")
        v = VARIANTS[v] if isinstance(v, str) else v
        if not isinstance(v, Variant):
            raise ValueError(f"variants entry {v!r} is invalid; allowed: a name in VARIANTS or a Variant")
        vs[v.name] = v.check()
    if not vs:
        raise ValueError(f"variants = {variants!r} is empty; allowed: one or more of {', '.join(map(repr, VARIANTS))} "
                         "or Variant objects")
    S = settings
    worst = max(vs.values(), key=lambda v: v.p)
    if S.n_train < worst.p + 1:  # before any simulation: the KL of n curves has rank at most n - 1
        raise ValueError(f"n_train = {S.n_train} is invalid for variant {worst.name!r} (p = {worst.p}); allowed range: "
                         f"n_train >= p + 1 = {worst.p + 1}")
    if S.n_direct > S.n_surrogate or S.n_direct < 2:
        raise ValueError(f"n_direct = {S.n_direct} is invalid; allowed range: 2 <= n_direct <= n_surrogate = "
                         f"{S.n_surrogate}")
    sim = lambda X: simulate_batch(X, base=base, scheme=scheme)  # noqa: E731
    # one direct Monte Carlo for the whole study (chapter 11's): the surrogate sees the same inputs first
    rng = np.random.default_rng(int(uq_seed))
    X_mc = np.vstack([inputs.sample(min(10_000, S.n_surrogate - a), rng) for a in range(0, S.n_surrogate, 10_000)])
    R0 = sim(X_mc[:2])
    t = R0.t
    C_direct = np.empty((S.n_direct, t.size), dtype=np.float32)   # kept for the KL order's own DAF error
    filled = [0]

    def direct(X):
        C = sim(X).displacement
        C_direct[filled[0]: filled[0] + C.shape[0]] = C
        filled[0] += C.shape[0]
        return C

    qd = evaluate(direct, X_mc[: S.n_direct], t, base=base)
    X_direct = X_mc[: S.n_direct]
    limits = tail_limits(qd.u_max, p_min=S.p_min)
    exc_d = exceedance(qd.u_max, limits)
    Q_d = {k: quantiles(getattr(qd, k), DEFAULT_LEVELS) for k in ("u_max", "daf")}
    records = []
    for r in range(S.n_replicates):
        s_design, s_held, s_fit = _streams(seed, r)
        Xh = inputs.sample(S.n_heldout, s_held)
        Ch = sim(Xh).displacement
        uh = quantities(Xh, Ch, t, base=base).u_max
        X_ray = _rays(S.n_directions, S.radii, s_held + 1, inputs)
        u_ray = quantities(X_ray, sim(X_ray).displacement, t, base=base).u_max
        cache = {}
        for name, v in vs.items():
            key = (v.design, v.width)
            if key not in cache:
                Xtr = _design(v, S.n_train, s_design, inputs)
                cache[key] = (Xtr, sim(Xtr).displacement)
            Xtr, Ctr = cache[key]
            t0 = time.perf_counter()
            model = _fit(v, Xtr, Ctr, t, s_fit, base)
            fit_s = time.perf_counter() - t0
            P = model(Xh)
            e_ray = _rel_err_u(model, X_ray, u_ray, t, base).reshape(len(S.radii), S.n_directions)
            qs = evaluate(model, X_mc, t, base=base)
            exc_s = exceedance(qs.u_max, limits)
            Q = {k: {"direct": Q_d[k], "surrogate": quantiles(getattr(qs, k), DEFAULT_LEVELS)} for k in Q_d}
            rel = np.abs(qs.u_max[: S.n_direct] - qd.u_max) / np.abs(qd.u_max)
            cov = scale = cov_u = cov_u_r = None
            if model.has_band:
                scale = model.band_scale
                cov, cov_u, cov_u_r, _ = _band_counts(model, Xh, Ch, uh, X_ray, u_ray, (len(S.radii), S.n_directions))
            daf_trunc = _truncated_daf(model, C_direct, X_direct, t, base)
            qu = Q["u_max"]
            rec = TailRecord(
                variant=name, replicate=r, r2=metrics.r2_score(Ch, P), r2_fluctuation=metrics.r2_fluctuation(Ch, P),
                radii=np.asarray(S.radii, dtype=float), err_median=np.median(e_ray, axis=1), err_max=e_ray.max(axis=1),
                max_rel_err_mc=float(rel.max()), median_rel_err_mc=float(np.median(rel)), quantiles=Q,
                ks_u=ks_distance(qd.u_max, qs.u_max)[0], ks_daf=ks_distance(qd.daf, qs.daf)[0], limits=limits,
                exc_direct=exc_d, exc_surrogate=exc_s, inside=(exc_s.p >= exc_d.lo) & (exc_s.p <= exc_d.hi),
                q999_inside=bool(qu["direct"].lo[-1] <= qu["surrogate"].value[-1] <= qu["direct"].hi[-1]),
                band_coverage=cov, band_scale=scale, fit_s=fit_s,
                ks_daf_paired=ks_distance(qd.daf, qs.daf[: S.n_direct])[0],
                ks_daf_truncation=ks_distance(qd.daf, daf_trunc)[0], band_coverage_u=cov_u,
                band_coverage_u_by_radius=cov_u_r)
            records.append(rec)
            if progress:
                progress(rec)
    return TailStudy(records=records, settings=S, variants=vs, inputs=inputs)


def targets_met(rec: TailRecord) -> dict:
    """The issue's three targets for one record: ``exceedance`` (all limits inside the direct interval),
    ``q999`` (the 99.9 % quantile of ``u_max`` inside the direct interval), ``ks_daf`` (below 0.01)."""
    return {"exceedance": bool(np.all(rec.inside)), "q999": rec.q999_inside, "ks_daf": rec.ks_daf < KS_AGREE}


def summarize(study: TailStudy) -> dict:
    """Per variant: medians (and worst) over the replicates, and the share of replicates meeting each target.

    Keys per variant: ``r2``, ``r2_fluctuation``, ``max_rel_err_mc``, ``median_rel_err_mc``, ``ks_u``,
    ``ks_daf`` (each ``{"median", "worst"}``), ``n_inside`` (median and fewest limits inside, of 8),
    ``err_max_by_radius`` (median over replicates of the worst relative error at each radius), ``targets``
    (share of replicates meeting each target of :func:`targets_met`), ``band_coverage`` (median, ensembles),
    ``q999_mm`` (median of the surrogate's 99.9 % quantile, mm), ``fit_s`` (median); ``ks_daf_paired`` and
    ``ks_daf_truncation`` as ``ks_daf``; ``band_coverage_u`` (median) and ``band_coverage_u_by_radius`` (median per
    radius); the variant's ``p`` and ``hidden`` (its regressor's hidden layers when set, else None).
    """
    out = {}
    for name in study.variants:
        rs = study.by_variant(name)
        if not rs:
            continue
        row = {}
        for k, worst in (("r2", np.min), ("r2_fluctuation", np.min), ("max_rel_err_mc", np.max),
                         ("median_rel_err_mc", np.max), ("ks_u", np.max), ("ks_daf", np.max),
                         ("ks_daf_paired", np.max), ("ks_daf_truncation", np.max)):
            vals = np.array([getattr(r, k) for r in rs], dtype=float)
            row[k] = {"median": float(np.median(vals)), "worst": float(worst(vals))}
        n_in = np.array([r.n_inside for r in rs])
        row["n_inside"] = {"median": float(np.median(n_in)), "fewest": int(n_in.min()), "of": int(rs[0].inside.size)}
        row["err_max_by_radius"] = dict(zip(map(float, rs[0].radii), np.median([r.err_max for r in rs], axis=0).tolist()))
        met = [targets_met(r) for r in rs]
        row["targets"] = {k: float(np.mean([m[k] for m in met])) for k in met[0]}
        row["targets"]["all"] = float(np.mean([all(m.values()) for m in met]))
        cov = [r.band_coverage for r in rs if r.band_coverage is not None]
        row["band_coverage"] = float(np.median(cov)) if cov else None
        cov_u = [r.band_coverage_u for r in rs if r.band_coverage_u is not None]
        row["band_coverage_u"] = float(np.median(cov_u)) if cov_u else None
        cov_r = [r.band_coverage_u_by_radius for r in rs if r.band_coverage_u_by_radius is not None]
        row["band_coverage_u_by_radius"] = (dict(zip(map(float, rs[0].radii), np.median(cov_r, axis=0).tolist()))
                                            if cov_r else None)
        row["q999_mm"] = float(np.median([r.quantiles["u_max"]["surrogate"].value[-1] for r in rs]) * 1e3)
        row["fit_s"] = float(np.median([r.fit_s for r in rs]))
        row["n_replicates"] = len(rs)
        v = study.variants[name]
        row["p"], row["hidden"] = v.p, tuple(v.regressor_options.get("hidden", ())) or None
        out[name] = row
    qd = study.records[0].quantiles["u_max"]["direct"] if study.records else None
    if qd is not None:
        out["_direct"] = {"q999_mm": float(qd.value[-1] * 1e3), "q999_lo_mm": float(qd.lo[-1] * 1e3),
                          "q999_hi_mm": float(qd.hi[-1] * 1e3), "limits_m": study.records[0].limits.tolist(),
                          "p_direct": study.records[0].exc_direct.p.tolist()}
    return out

