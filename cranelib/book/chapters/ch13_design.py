"""Chapter 13 (designing the girder): the words chosen from the numbers of :func:`cranelib.studies.design.design`,
its peer and its checks, each with its threshold (tested on both sides in ``tests/test_design_wording.py``); the
chapter's held-out check of the design surrogate, the amplification of each design, and its glued numbers."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...physics.simulate import simulate_batch
from ...studies.design import DesignSettings
from ..glue import glue_all, glue_text

__all__ = ["cost_wording", "time_wording", "accuracy_wording", "certified_wording", "curve_wording",
           "inertia_wording", "verdict", "heldout_runs", "design_daf", "design_dafs", "DesignRun", "glue_numbers"]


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


def inertia_wording(daf_mass: float, daf_force: float) -> str:
    """The trolley's and payload's inertia and swing against a moving force: ``"changes it by less than 1 %"``
    within 1 %, else ``"adds 4 % to it"`` / ``"takes 4 % off it"``."""
    r = daf_mass / daf_force - 1
    if abs(r) < 0.01:
        return "changes it by less than 1 %"
    return f"adds {100 * r:.0f} % to it" if r > 0 else f"takes {100 * -r:.0f} % off it"


def verdict(n_certified: int, n: int, cost: str, mass_first: float, mass_last: float, v_first: float,
            v_last: float, time_words: str | None = None) -> str:
    """The "In short" verdict: the certificates, the mass from the slowest to the fastest speed, the cost in direct
    runs and (``time_words`` of :func:`time_wording`) in wall time."""
    c = certified_wording(n_certified, n)
    t = f" and {time_words} it" if time_words else ""
    return (f"{c[0].upper() + c[1:]} by direct simulation; the lightest girder goes from "
            f"{mass_first:.0f} kg/m at {v_first:g} m/s to {mass_last:.0f} kg/m at {v_last:g} m/s, and the surrogate "
            f"route took {cost} bisection on the solver{t}.")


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


def glue_numbers(run: DesignRun, *, sigma: float, span_ratio: float, pf: float, population: int,
                 peer_samples: int) -> str:
    """Glue the chapter's numbers and words; return its verdict (for ``verdict_box``). The other arguments are the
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
    for name, text in dict(cost_words=cost, time_words=time_wording(res.seconds, peer_t * len(D)),
                           heldout_words=accuracy_wording(float(np.max(np.abs(err)))),
                           ver_words=accuracy_wording(acc["max_rel_error"]),
                           certified_words=certified_wording(n_cert, len(D)),
                           curve_words=curve_wording(mass[0], mass[-1]),
                           inertia_words=inertia_wording(daf_mass[-1], daf_force[-1])).items():
        glue_text(name, text)
    return verdict(n_cert, len(D), cost, mass[0], mass[-1], v[0], v[-1], time_wording(res.seconds, peer_t * len(D)))
