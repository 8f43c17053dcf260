"""Chapter 13 (designing the girder): the words chosen from the numbers of :func:`cranelib.studies.design.design`,
its peer and its checks, each with its threshold (tested on both sides in ``tests/book/test_design_wording.py``); the
chapter's held-out check of the design surrogate, the amplification of each design, and its glued numbers."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...physics.simulate import simulate_batch
from ...studies.design import DesignSettings
from ..glue import glue_all, glue_text

__all__ = ["cost_wording", "time_wording", "time_sentence", "overhead_wording", "accuracy_wording",
           "certified_wording", "curve_wording", "shape_wording", "governing", "inertia_wording", "verdict",
           "MASS_TOLERANCE", "TimedModel", "heldout_runs", "design_daf", "design_dafs", "DesignRun", "glue_numbers"]

#: The certificates put the lightest girder's s in (0.995 s_design, s_design] (P > p_f at 0.995 s_design, P <= p_f
#: at s_design), so its mass per metre, proportional to s², in (0.995² m, m]: two reported masses whose ratio is
#: below 1 / 0.995² may be in either order.
MASS_TOLERANCE = 1 - 0.995


def cost_wording(n_surrogate: int, n_peer: int) -> str:
    """``"7.5 times fewer direct runs than"`` when the peer needs at least 1.5 times the surrogate route's runs,
    ``"2.0 times more direct runs than"`` when the route needs at least 1.5 times the peer's, else
    ``"about as many direct runs as"``."""
    if n_surrogate <= 0 or n_peer <= 0:
        return "an unmeasured number of direct runs against"
    r = n_peer / n_surrogate
    if r >= 1.5:
        return f"{r:.1f} times fewer direct runs than"
    if r <= 1 / 1.5:
        return f"{1 / r:.1f} times more direct runs than"
    return "about as many direct runs as"


def time_wording(t_surrogate: float, t_peer: float) -> str:
    """``"less wall time than"`` (below 0.8 times the peer's), ``"more wall time than"`` (above 1.25 times), else
    ``"about the wall time of"``."""
    if t_surrogate < 0.8 * t_peer:
        return "less wall time than"
    if t_surrogate > 1.25 * t_peer:
        return "more wall time than"
    return "about the wall time of"


def time_sentence(t_route: float, t_peer_per_speed: float, n_peer_speeds: int, n_speeds: int) -> str:
    """The route's wall time against the peer's, with both numbers and how the peer's was obtained: ``"53 s of wall
    time against the peer's 48 s (1.1 times as long; the peer's measured at 3 speeds and scaled to 8)"``; within
    10 % ``"about as long"``."""
    t_peer = t_peer_per_speed * n_speeds
    if not (t_route > 0 and t_peer > 0):
        return "an unmeasured wall time"
    r = t_route / t_peer
    how = ("about as long" if 1 / 1.1 <= r <= 1.1 else f"{r:.2g} times as long" if r > 1
           else f"{1 / r:.2g} times shorter")
    src = ("measured at every speed" if n_peer_speeds >= n_speeds
           else f"measured at {n_peer_speeds} of the {n_speeds} speeds and scaled to all {n_speeds}")
    return f"{t_route:.0f} s of wall time against the peer's {t_peer:.0f} s ({how}; the peer's {src})"


def overhead_wording(t_learning: float, t_solver: float) -> str:
    """What the GP itself costs in the learning time, from the time the solver's own calls took in it (``t_solver``,
    measured around each call by :class:`TimedModel`): ``"the GP's own fitting and prediction take more than 99 % of
    the learning time"``, ``"... take 62 % of it, the solver's runs the rest"``, or, when the solver takes most of
    it, ``"the solver's runs take 80 % of the learning time, the GP's own work the rest"``."""
    if not (t_learning > 0 and t_solver >= 0):
        return "the split of the learning time was not measured"
    solver = min(t_solver / t_learning, 1.0)
    gp = 1.0 - solver
    if gp > 0.99:
        return "the GP's own fitting and prediction take more than 99 % of the learning time"
    if gp >= 0.5:
        return f"the GP's own fitting and prediction take {100 * gp:.0f} % of the learning time, the solver's runs the rest"
    return f"the solver's runs take {100 * solver:.0f} % of the learning time, the GP's own work the rest"


class TimedModel:
    """A design model ``(X, params) -> u_max`` that records the runs and wall time of each call (``calls``: a list of
    ``(runs, seconds)`` in order), so that the solver's share of a phase can be read off the run counts."""

    def __init__(self, model):
        self.model, self.calls = model, []

    def __call__(self, X, params):
        import time

        t0 = time.perf_counter()
        u = self.model(X, params)
        self.calls.append((len(X), time.perf_counter() - t0))
        return u

    def seconds(self, first_runs: int | None = None) -> float:
        """Wall time of the calls that make up the first ``first_runs`` runs (all calls when None)."""
        total, n = 0.0, 0
        for runs, secs in self.calls:
            if first_runs is not None and n >= first_runs:
                break
            total, n = total + secs, n + runs
        return total

    @property
    def runs(self) -> int:
        return sum(r for r, _ in self.calls)


def accuracy_wording(max_rel_error: float) -> str:
    """``"within 1 %"``, ``"within 5 %"`` or ``"off by up to 12 %"`` (the largest relative error), ``"not measured"``
    for NaN."""
    if not math.isfinite(max_rel_error):
        return "not measured"
    for bound in (0.01, 0.05):
        if max_rel_error <= bound:
            return f"within {100 * bound:g} %"
    return f"off by up to {100 * max_rel_error:.0f} %"


def certified_wording(n_certified: int, n: int) -> str:
    """``"every one of the 8 designs is certified"`` or ``"6 of the 8 designs are certified"``."""
    if n_certified == n:
        return f"every one of the {n} designs is certified" if n > 1 else "the design is certified"
    return f"{n_certified} of the {n} designs {'is' if n_certified == 1 else 'are'} certified"


def curve_wording(mass_first: float, mass_last: float) -> str:
    """``"is nearly flat"`` when the mass at the fastest speed is within 2 % of that at the slowest, else
    ``"rises by 6 %"`` (or ``"falls by ..."``)."""
    r = mass_last / mass_first - 1
    if abs(r) < 0.02:
        return "is nearly flat"
    return f"{'rises' if r > 0 else 'falls'} by {100 * abs(r):.0f} %"


def governing(v, mass) -> int:
    """Index of the governing design: the heaviest girder of the curve (a crane that runs at every speed of the
    curve needs it); the fastest of equal masses."""
    m = [float(x) for x in mass]
    k = max(range(len(m)), key=lambda i: (m[i], float(v[i])))
    return k


def shape_wording(v, mass, tol: float = MASS_TOLERANCE) -> str:
    """Whether the lightest girder's mass grows with the speed along the whole curve, and which design governs.

    ``"rises with every speed step"``; or, where a faster speed needs a lighter girder, the largest such step
    and whether it lies within the certificates' tolerance (the lightest girder's mass lies in ``((1 - tol)² m, m]``,
    so a ratio below ``1 / (1 - tol)²`` may be in either order), ``"not at every step: 2.5 m/s needs 0.4 % more
    than 3 m/s, within the 1.0 % ..."``; then ``"the governing design (the heaviest) is the one at 3 m/s, 948
    kg/m"``; then which design governs (the heaviest: :func:`governing`)."""
    v, m = [float(x) for x in v], [float(x) for x in mass]
    if len(v) != len(m) or not v:
        raise ValueError(f"v and mass = {len(v)} and {len(m)} values are invalid; allowed: equal, non-empty lists")
    k = governing(v, m)
    gov = ("the fastest design, the heaviest, governs" if k == len(v) - 1 else
           f"the design at {v[k]:g} m/s ({m[k]:.0f} kg/m), the heaviest, governs")
    if len(v) == 1:
        return gov
    drops = [(m[i] / m[j] - 1, i, j) for i in range(len(v)) for j in range(i + 1, len(v)) if m[j] < m[i]]
    if not drops:
        return f"the mass rises with every speed step and {gov}"
    d, i, j = max(drops)
    band = 1 / (1 - tol) ** 2 - 1
    within = (f"within the {100 * band:.1f} % the certificates leave between two masses" if d < band
              else f"more than the {100 * band:.1f} % the certificates leave between two masses")
    return f"not at every step ({v[i]:g} m/s needs {100 * d:.1f} % more than {v[j]:g} m/s, {within}), and {gov}"


def inertia_wording(daf_mass: float, daf_force: float) -> str:
    """The trolley's and payload's inertia and swing against a moving force: ``"changes it by less than 1 %"``
    within 1 %, else ``"adds 4 % to it"`` / ``"takes 4 % off it"``."""
    r = daf_mass / daf_force - 1
    if abs(r) < 0.01:
        return "changes it by less than 1 %"
    return f"adds {100 * r:.0f} % to it" if r > 0 else f"takes {100 * -r:.0f} % off it"


def verdict(n_certified: int, n: int, cost: str, mass_first: float, mass_last: float, v_first: float,
            v_last: float, time_words: str | None = None, shape_words: str | None = None) -> str:
    """The "In short" verdict: the certificates, the mass from the slowest to the fastest speed (``shape_words`` of
    :func:`shape_wording`: whether it rises at every step, the governing design), the cost in direct runs and
    (``time_words`` of :func:`time_sentence`) in wall time."""
    c = certified_wording(n_certified, n)
    t = f", in {time_words}" if time_words else ""
    shape = f"; {shape_words}" if shape_words else ""
    return (f"{c[0].upper() + c[1:]} by direct simulation; the lightest girder goes from "
            f"{mass_first:.0f} kg/m at {v_first:g} m/s to {mass_last:.0f} kg/m at {v_last:g} m/s{shape}; the "
            f"surrogate route took {cost} bisection on the solver{t}.")


# ------------------------------------------------------------------------------------ the chapter's checks
def heldout_runs(gp, family, speeds, n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """The held-out check of the design surrogate ``gp`` (``design(...).surrogate``): ``n`` solver runs over the
    design space it covers (the scale s log-uniform in its box, the speed v uniform over the range of
    ``speeds`` (m/s), z ~ N(0, I); seed ``seed + 1``) and its predictions there: ``(q_direct, q_sur)``, peak
    midspan deflections, m."""
    rng = np.random.default_rng(seed + 1)
    S = np.exp(rng.uniform(gp.s_box[0], gp.s_box[1], n))
    V = rng.uniform(min(speeds), max(speeds), n) if len(set(speeds)) > 1 else np.full(n, speeds[0])
    Z = rng.standard_normal((n, 5))
    q_direct = np.array([simulate_batch(family.physical(s, z[None]), base=family.params(s, v), validity="ignore",
                                        outputs="peak").u_max[0] for s, v, z in zip(S, V, Z)])
    q_sur = np.array([math.exp(gp.predict(gp.features(s, v, z[None]), std=False)[0]) * family.u_static(s, z[None])[0]
                      for s, v, z in zip(S, V, Z)])
    return q_direct, q_sur


def design_daf(family, d, model: str) -> float:
    """The dynamic amplification factor of design ``d``'s mean configuration under ``model`` (``"moving_mass"``,
    the book's, or ``"moving_force"``): its peak midspan deflection over its static deflection."""
    p = family.params(d.s_design, d.v)
    return float(simulate_batch(p.inputs()[None], base=p, model=model, validity="ignore", outputs="peak").u_max[0]
                 / family.u_static(d.s_design, np.zeros((1, 5)))[0])


def design_dafs(family, designs) -> tuple[np.ndarray, np.ndarray]:
    """``(moving mass, moving force)`` amplification factors of each design (:func:`design_daf`)."""
    return (np.array([design_daf(family, d, "moving_mass") for d in designs]),
            np.array([design_daf(family, d, "moving_force") for d in designs]))


@dataclass
class DesignRun:
    """What chapter 13 computed: the design route ``res`` and its peer ``peer`` for ``family`` and requirement
    ``req``, the route's wall time (s), the static design scale, the held-out check (:func:`heldout_runs`, m) and
    the designs' amplification factors (:func:`design_dafs`)."""

    res: object
    peer: list
    family: object
    req: object
    seconds: float
    s_static: float
    q_direct: np.ndarray
    q_sur: np.ndarray
    daf_mass: np.ndarray
    daf_force: np.ndarray


def glue_numbers(run: DesignRun, solver: "TimedModel", *, sigma: float, span_ratio: float, pf: float,
                 population: int, peer_samples: int) -> str:
    """Glue the chapter's numbers and words; return its verdict (for ``verdict_box``). ``solver`` is the
    :class:`TimedModel` the route ran (the solver's own time inside it). The other arguments are the
    chapter's parameters (``sigma``, ``design_span_ratio``, ``design_pf``, ``design_population``,
    ``design_peer_samples``)."""
    res, peer, family, req = run.res, run.peer, run.family, run.req
    gp, D = res.surrogate, res.designs
    v, mass = np.array([d.v for d in D]), np.array([d.mass for d in D])
    err = run.q_sur / run.q_direct - 1
    daf_mass, daf_force, s_static = run.daf_mass, run.daf_force, run.s_static
    n_cert = sum(d.certified for d in D)
    peer_runs = float(np.mean([b.n_direct for b in peer]))
    peer_t = float(np.mean([b.seconds for b in peer]))
    peer_total = peer_runs * len(D)
    cost = cost_wording(res.n_direct, peer_total)
    i_paper = int(np.argmin(np.abs(v - 0.4)))
    s_p = D[i_paper].s_design
    u1 = float(family.u_static(1.0, np.zeros((1, 5)))[0])
    acc = res.accuracy
    st = DesignSettings()
    glue_all(ei1=family.base.EI, mb1=family.base.m_b, m_c=family.base.m_c, m_p=family.base.m_p, l=family.base.l,
             L=family.base.L, sigma=sigma, v_min=family.v_range[0], v_max=family.v_range[1], span_ratio=span_ratio,
             pf=pf, limit_mm=1e3 * req.limit, margin_pct=100 * (1 / math.sqrt(0.995) - 1),
             n_init=st.n_init, batch=st.batch, mis_pct=100 * st.misclassified, s_rtol=st.s_rtol,
             design_population=population, s_box_lo=math.exp(gp.s_box[0]), s_box_hi=math.exp(gp.s_box[1]),
             s_static=s_static, mass_static=family.mass(s_static),
             n_speeds=len(D), n_cert=n_cert, n_train=res.n_train, n_verify=res.n_verify, n_route=res.n_direct,
             n_train_final=gp.n_train, t_route=res.seconds, t_learning=res.seconds_learning,
             t_verification=res.seconds_verification, t_chapter=run.seconds,
             peer_n_speeds=len(peer), peer_runs=peer_runs, peer_t=peer_t, peer_total=peer_total,
             peer_t_total=peer_t * len(D), peer_samples=peer_samples,
             peer_steps=float(np.mean([b.steps for b in peer])), peer_form=float(np.mean([b.n_form for b in peer])),
             peer_certified=sum(b.certified for b in peer),
             heldout_n=len(run.q_direct), heldout_rms=100 * float(np.sqrt(np.mean(err ** 2))),
             heldout_max=100 * float(np.max(np.abs(err))), ver_points=acc["n_points"],
             ver_rms=100 * acc["rms_rel_error"], ver_max=100 * acc["max_rel_error"], ver_agree=100 * acc["side_agreement"],
             v_first=v[0], v_last=v[-1], mass_first=mass[0], mass_last=mass[-1], s_first=D[0].s_design,
             s_last=D[-1].s_design, alpha_first=D[0].alpha, alpha_last=D[-1].alpha, daf_first=daf_mass[0],
             daf_last=daf_mass[-1], daf_force_last=daf_force[-1], f1_last=family.f1(D[-1].s_design),
             Tp=family.base.pendulum_period, pass_last=family.base.L / v[-1], pass_first=family.base.L / v[0],
             static_ratio=family.base.L / u1, paper_factor=u1 / req.limit, v_paper=v[i_paper], s_paper=s_p,
             ei_factor=s_p ** 4, mass_factor=s_p ** 2, mass_paper=family.mass(s_p))
    time_words = time_sentence(res.seconds, peer_t, len(peer), len(D))
    shape_words = shape_wording(v, mass)
    for name, text in dict(cost_words=cost, time_words=time_words, shape_words=shape_words,
                           overhead_words=overhead_wording(res.seconds_learning, solver.seconds(res.n_train)),
                           heldout_words=accuracy_wording(float(np.max(np.abs(err)))),
                           ver_words=accuracy_wording(acc["max_rel_error"]),
                           certified_words=certified_wording(n_cert, len(D)),
                           curve_words=curve_wording(mass[0], mass[-1]),
                           inertia_words=inertia_wording(daf_mass[-1], daf_force[-1])).items():
        glue_text(name, text)
    glue_all(t_run_ms=1e3 * solver.seconds() / solver.runs)
    return verdict(n_cert, len(D), cost, mass[0], mass[-1], v[0], v[-1], time_words, shape_words)
