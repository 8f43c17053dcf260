"""Chapter 11 (uncertainty quantification): the sentences chosen from the numbers of
:mod:`cranelib.studies.uq.study`, each with its threshold (tested on both sides in ``tests/book/test_wording.py``)."""

from __future__ import annotations

import numpy as np

from ...physics.qoi import quantities
from ...studies.reproduce import check_heldout
from ...studies.uq.models import DEFAULT_CHUNK, draw_in_chunks
from ...studies.uq.sobol import sobol_design
from ...studies.uq.study import KS_AGREE
from ..glue import fmt_sci, glue_all, glue_text
from ..params import parameter_errors

__all__ = ["interval_verdict", "interaction_wording", "peak_wording", "rare_wording", "estimate_wording",
           "departure_wording", "summary_wording", "speed_regime_wording", "faster_wording", "check_parameters",
           "sobol_wording", "tail_summary", "TAIL_VARIANTS", "tails_sentence", "tails_rows", "band_sentence", "tails_short",
           "band_scale_words", "band_short", "answer_rows", "box_verdict", "remedy_wording", "trust_sentence",
           "nearest_distance", "training_spacing", "BOX_VERDICT_WORDS", "glue_monte_carlo", "trust_map"]

#: The most words :func:`box_verdict` may give (the box's two other lines hold 26: at most 120 in all).
BOX_VERDICT_WORDS = 92


def interval_verdict(value: float, lo: float, hi: float) -> str:
    """``"inside"`` if ``lo <= value <= hi``, else ``"outside"`` (the wording of a chapter sentence)."""
    return "inside" if lo <= value <= hi else "outside"


def interaction_wording(sum_first_order: float, threshold: float = 0.95) -> str:
    """Wording for the sum of the first-order indices: at or above ``threshold`` the inputs act additively."""
    return ("the inputs barely interact" if sum_first_order >= threshold
            else "the inputs interact noticeably")


def peak_wording(y) -> str:
    """How a curve ``y`` behaves after its maximum: ``"falls beyond it"`` or ``"keeps growing to the end of
    the range"`` (when the maximum is the last point)."""
    y = np.asarray(y, dtype=float)
    return "keeps growing to the end of the range" if int(np.argmax(y)) == y.size - 1 else "falls beyond it"


def rare_wording(p_direct_lo: float, p_direct_hi: float, p_surrogate: float, u_surrogate_dp: float,
                 u_lim: float) -> str:
    """The verdict on the surrogate's rare-event estimate against the direct interval, and why."""
    if p_direct_lo <= p_surrogate <= p_direct_hi:
        return "inside the direct interval, so the surrogate holds up as far as the design point"
    if p_surrogate < p_direct_lo and u_surrogate_dp < u_lim:
        return ("far below the direct interval, because the surrogate's peak deflection at the design point falls "
                "short of the limit and it misses most of the failure domain")
    side = "below" if p_surrogate < p_direct_lo else "above"
    return f"{side} the direct interval"


def estimate_wording(p: float, lo: float, hi: float, n_runs: int, fmt=str, *, runs_stated: int | None = None) -> str:
    """``"P = p (95 %: lo to hi)"`` with the numbers written by ``fmt``, or, when no run exceeded the limit
    (``p = 0``: the estimator has no interval), ``"no exceedance in its n runs"``; ``runs_stated``: the run count
    the surrounding sentence already gives (``"no exceedance in any of them"`` when it is ``n_runs``)."""
    if p <= 0:
        if runs_stated is not None and int(runs_stated) == int(n_runs):
            return "no exceedance in any of them"
        return f"no exceedance in its {int(n_runs):,} runs"
    return f"P = {fmt(p)} (95 %: {fmt(lo)} to {fmt(hi)})"


def departure_wording(beta_departure: float, beta_edge: float) -> str:
    """Where the surrogate departs from the direct solver relative to where the inputs leave the training range."""
    if not np.isfinite(beta_departure):
        return "never departs from the direct solver by more than 5 % along this line"
    if not np.isfinite(beta_edge) or beta_departure < beta_edge:
        return ("departs from the direct solver by more than 5 % while the inputs are still inside the range of "
                "the training inputs, in its sparsely sampled corner")
    return "departs from the direct solver by more than 5 % only after the inputs leave the range of the training inputs"


def summary_wording(ks_u: float, ranking_same: bool, rare_inside: bool, p_direct: float, p_surrogate: float,
                    fmt=str) -> str:
    """The chapter's one-sentence verdict on the surrogate: bulk distribution, input ranking, rare tail."""
    bulk = ("reproduces the distribution of the peak deflection" if ks_u < KS_AGREE
            else "does not reproduce the distribution of the peak deflection")
    rank = "the ranking of the inputs" if ranking_same else "not the ranking of the inputs"
    joint = "and" if (ks_u < KS_AGREE) == ranking_same else "but"
    head = f"The surrogate {bulk} (Kolmogorov–Smirnov distance {fmt(ks_u)}) {joint} {rank}"
    if rare_inside:
        return head + "; at the rare limit it agrees with the direct solver."
    est = "finds no exceedance" if p_surrogate <= 0 else f"estimates {fmt(p_surrogate)}"
    return head + f"; at the rare limit it {est} where the direct solver finds {fmt(p_direct)}."


def speed_regime_wording(alpha: float) -> str:
    """The regime of a speed parameter ``alpha = v / (2 f_1 L)``: quasi-static below 0.1, resonant near 1."""
    if alpha < 0.1:
        return "quasi-static"
    return "near the first critical speed" if 0.5 <= alpha <= 1.5 else "dynamic"


def faster_wording(seconds_a_per_run: float, seconds_b_per_run: float) -> str:
    """``"faster"`` when ``b`` takes less time per run than ``a``, else ``"not faster"``."""
    return "faster" if seconds_b_per_run < seconds_a_per_run else "not faster"


def check_parameters(inputs, n_samples: int, n_heldout: int, n_uq_direct: int, n_uq_surrogate: int, sobol_n_base: int,
                     uq_seed: int) -> None:
    """The chapter's size checks for the input distribution ``inputs`` (a :class:`~cranelib.book.ParameterError`
    naming the bad value): the hold-out,
    ``n_uq_direct <= n_uq_surrogate`` and the Sobol' base sample (:func:`cranelib.studies.uq.sobol_design`)."""
    with parameter_errors():
        check_heldout(n_samples, n_heldout)
        if n_uq_direct > n_uq_surrogate:
            raise ValueError(f"n_uq_direct = {n_uq_direct} is invalid; allowed range: n_uq_direct <= n_uq_surrogate = {n_uq_surrogate}")
        sobol_design(inputs.to_salib(), sobol_n_base, uq_seed)


def sobol_wording(differ: list) -> str:
    """Whether direct and surrogate Sobol' indices agree (``differ``: the inputs of
    :func:`~cranelib.studies.uq.study.sobol_agreement`)."""
    return ("agree within their intervals for every input" if not differ
            else "differ beyond their intervals for " + ", ".join(differ))


def tail_summary(tail_ok: bool) -> str:
    """The closing clause on the rare tail: whether the surrogate held up there."""
    return ("in the rare tail it held up here, and only the check shows that" if tail_ok
            else "in the rare tail it is wrong, and only the check shows it")


def outside_wording(o, fmt=str) -> str:
    """Every place an :class:`~cranelib.studies.uq.study.OutsideDirect` names, in one sentence (or that there is none)."""
    parts = []
    if o.exceedance_limits:
        mm = ", ".join(f"{1e3 * u:.0f}" for u in o.exceedance_limits)
        parts.append(f"its exceedance probability at {len(o.exceedance_limits)} of the {o.n_limits} limits ({mm} mm)")
    for k, name in (("u_max", "peak deflection"), ("daf", "DAF")):
        levels = [q for kk, q in o.quantiles if kk == k]
        if levels:
            parts.append(f"the {', '.join(f'{100 * q:g} %' for q in levels)} "
                         f"quantile{'s' if len(levels) > 1 else ''} of the {name}")
    if o.rare:
        parts.append("its estimate at the rare limit")
    daf = (f"the DAF distribution is {fmt(o.ks['daf'])} from the direct one (Kolmogorov–Smirnov; the bound is "
           f"{o.ks_daf_bound:g})")
    if not parts:
        return f"Every surrogate answer here lies inside the direct interval; {daf}."
    return "Outside the direct 95 % interval: " + "; ".join(parts) + f". And {daf}."


def reliability_verdict(rows, tol: float = 0.10) -> str:
    """Active learning against direct importance sampling at each limit: ``rows`` of ``(limit_m, direct, active)``
    estimates (``prob``, ``lo``, ``hi``, ``n_direct``); agreement means within ``tol`` and overlapping intervals."""
    bad = [lim for lim, d, a in rows if not (abs(a.prob / d.prob - 1) <= tol and a.lo <= d.hi and d.lo <= a.hi)]
    ratio = min(d.n_direct / a.n_direct for _, d, a in rows)
    most = max(a.n_direct for _, _, a in rows)
    if bad:
        mm = ", ".join(f"{1e3 * u:.0f}" for u in bad)
        return (f"active learning misses the direct estimate (by more than {100 * tol:g} % or with disjoint "
                f"intervals) at {len(bad)} of {len(rows)} limits ({mm} mm)")
    where = f"at all {len(rows)} limits" if len(rows) > 1 else "at its limit"
    return (f"active learning agrees with direct importance sampling {where} (within "
            f"{100 * tol:g} %, overlapping intervals) with at most {most} direct runs, at least {ratio:.0f} times "
            "fewer than direct importance sampling")


def reliability_sentence(rows, tol: float = 0.10) -> str:
    """:func:`reliability_verdict` as a sentence of the verdict box."""
    v = reliability_verdict(rows, tol)
    return v[0].upper() + v[1:] + "."


def reliability_rows(rows, fmt=str) -> list:
    """Table rows of the reliability comparison: limit (mm), direct estimate [interval], its runs, active estimate
    [interval], its runs, the solver's check of the classification."""
    out = []
    for lim, d, a in rows:
        out.append([f"{1e3 * lim:.0f}", f"{fmt(d.prob)} [{fmt(d.lo)}, {fmt(d.hi)}]", f"{d.n_direct:,}",
                    f"{fmt(a.prob)} [{fmt(a.lo)}, {fmt(a.hi)}]", f"{a.n_direct:,}",
                    f"{round(a.check_agreement * a.n_check)} of {a.n_check}"])
    return out


#: The tail study's variants in the chapter, with their labels (``cranelib.studies.tails.VARIANTS``).
TAIL_VARIANTS = {"paper": "curves (default)", "static": "curves / static", "static-p20-wide": "curves / static, wider network"}


def _ks_words(ks: float) -> str:
    return "below" if ks < KS_AGREE else "above"


def tails_sentence(summary: dict) -> str:
    """What dividing the curves by their static deflection changes, and what the KL order costs the DAF
    (``summary``: :func:`cranelib.studies.tails.summarize` of :data:`TAIL_VARIANTS`), in sentences of the verdict box."""
    a, b = summary["paper"], summary["static"]
    n_of = b["n_inside"]["of"]

    def inside(row):
        return f"{row['n_inside']['fewest']:g} of {n_of}"

    def q(row):  # one replicate: inside or outside; several: in how many of them
        n = int(row.get("n_replicates", 1))
        if n == 1:
            return f"{'inside' if row['targets']['q999'] == 1.0 else 'outside'} the direct interval"
        return f"inside the direct interval in {round(row['targets']['q999'] * n)} of {n} replicates"

    ks, ks_a = b["ks_daf"]["worst"], a["ks_daf"]["worst"]
    than = "closer than" if ks < ks_a else "farther than" if ks > ks_a else "as far as"
    ea, eb = a["max_rel_err_mc"]["worst"], b["max_rel_err_mc"]["worst"]
    moves = "falls" if eb < ea else "rises" if eb > ea else "stays"
    n_rep = int(b.get("n_replicates", 1))
    worst = f" (the worst of {n_rep} replicates unless counted)" if n_rep > 1 else ""
    out = (f"With the curves divided by their static deflection before the KL{worst}, the surrogate's exceedance lies "
           f"inside the direct interval at {inside(b)} limits (on the curves themselves: {inside(a)}), its 99.9 % "
           f"quantile {q(b)}, and its largest error in the peak deflection {moves} from "
           f"{100 * ea:.3g} % to {100 * eb:.3g} %; the DAF distribution is {ks:.3g} from the direct one ({than} the "
           f"{ks_a:.3g} of the same training on the curves themselves), {_ks_words(ks)} the bound of {KS_AGREE:g}, and the KL order alone ({b['p']} coordinates, exact) puts it "
           f"{b['ks_daf_truncation']['worst']:.3g} away.")
    c = summary.get("static-p20-wide")
    if c is not None:
        kc = c["ks_daf"]["worst"]
        out += (f" With {c['p']} coordinates and a wider network the DAF distribution is {kc:.3g} away, "
                f"{_ks_words(kc)} the bound (the KL order alone: {c['ks_daf_truncation']['worst']:.3g}), the "
                f"exceedance inside at {inside(c)} limits and the 99.9 % quantile {q(c)}.")
    return out


def tails_short(summary: dict) -> str:
    """The tail study in one clause for the "What we learned" page: limits inside with the scaled target, and the
    DAF's distance with each KL order measured."""
    b = summary["static"]
    parts = [f"dividing the curves by their static deflection puts the exceedance inside the direct interval at "
             f"{b['n_inside']['fewest']:g} of {b['n_inside']['of']} limits"]
    ks = [(summary[k]["p"], summary[k]["ks_daf"]["worst"]) for k in ("static", "static-p20-wide") if k in summary]
    parts.append("the DAF distribution lies " + ", ".join(f"{d:.3g} from the direct one with {p} KL coordinates"
                                                       for p, d in ks) + f" (agreement: below {KS_AGREE:g})")
    return "; ".join(parts)


def band_sentence(bc) -> str:
    """Whether an ensemble's stated band holds on fresh configurations and out along the rays (``bc``: a
    :class:`cranelib.studies.tails.BandCheck`). Fresh inputs: "about as stated" within 2 points of the level;
    a radius covers too few peaks when its share is more than two binomial standard errors of its directions
    below the level."""
    lv = bc.level
    words = ("about as stated" if abs(bc.coverage - lv) <= 0.02 else
             "less than stated" if bc.coverage < lv else "more than stated")
    se = np.sqrt(lv * (1 - lv) / bc.n_directions)
    r = bc.radii[1:] if bc.radii.size > 1 and bc.radii[0] == 0 else bc.radii
    cov = bc.coverage_u_by_radius[-r.size:]
    low = [f"{x:g}" for x, c in zip(r, cov) if c < lv - 2 * se]
    head = (f"The ensemble's stated {100 * lv:g} % band covers {100 * bc.coverage:.3g} % of the fresh curves' points "
            f"({words}) and {100 * bc.coverage_u:.3g} % of their peaks")
    if low:
        return head + (f"; along the rays it covers too few peaks at {', '.join(low)} sigma (less than "
                       f"{100 * (lv - 2 * se):.3g} %).")
    hw, er = bc.half_width_by_radius[-r.size:], bc.err_by_radius[-r.size:]

    def moves(x):
        return "grows" if x[-1] > x[0] else "shrinks" if x[-1] < x[0] else "stays"

    covers = ("every peak" if cov.min() >= 1.0 else f"at least {100 * cov.min():.3g} % of the peaks")
    return head + (f"; along the rays its half-width {moves(hw)} from {100 * hw[0]:.2g} % to {100 * hw[-1]:.2g} % of the "
                   f"peak as the error {moves(er)} from {100 * er[0]:.2g} % to {100 * er[-1]:.2g} %, and it covers "
                   f"{covers} out to {r[-1]:g} sigma.")


def band_short(bc) -> str:
    """The band check in one clause for the "What we learned" page."""
    return (f"an ensemble's stated {100 * bc.level:g} % band covers {100 * bc.coverage:.3g} % of fresh curves' points "
            f"and {100 * bc.coverage_u:.3g} % of their peaks")


def band_scale_words(scale: float) -> str:
    """What the calibration did to the members' spread: ``"widens ... 1.52 times"`` or ``"narrows ... to 0.823 of
    itself"``."""
    if scale > 1:
        return f"widens the members' spread {scale:.3g} times"
    if scale < 1:
        return f"narrows the members' spread to {scale:.3g} of itself"
    return "keeps the members' spread as it is"


def tails_rows(summary: dict) -> list:
    """Table rows of the tail study: per variant of :data:`TAIL_VARIANTS` the KL order, the fluctuation R², the
    largest relative error of the peak deflection over the direct Monte Carlo inputs, the limits inside the direct
    interval, the 99.9 % quantile, the DAF's Kolmogorov–Smirnov distance and that of the KL order alone (exact coordinates)
    (worst over the replicates)."""
    d = summary["_direct"]
    rows = []
    for key, label in TAIL_VARIANTS.items():
        if key not in summary:
            continue
        r = summary[key]
        rows.append([label, f"{r['p']}", f"{r['r2_fluctuation']['worst']:.5f}", f"{100 * r['max_rel_err_mc']['worst']:.3g} %",
                     f"{r['n_inside']['fewest']} of {r['n_inside']['of']}", f"{r['q999_mm']:.1f}",
                     f"{r['ks_daf']['worst']:.3g}", f"{r['ks_daf_truncation']['worst']:.3g}"])
    rows.append(["direct solver", "", "", "", "", f"{d['q999_mm']:.1f} [{d['q999_lo_mm']:.1f}, {d['q999_hi_mm']:.1f}]", "", ""])
    return rows


# ------------------------------------------------------------------ the box, its table and the trust map (issue 32)
def _mark(inside: bool) -> str:
    return "inside" if inside else "**outside**"


def answer_rows(mc, rare_direct, rare_surrogate, sobol_direct, sobol_surrogate, names, fmt=str) -> list:
    """Every answer of the surrogate beside the direct solver's 95 % interval on the same inputs, as table rows
    ``[question, direct [95 %], surrogate, verdict]``: the exceedance probability at each limit (Clopper–Pearson),
    each quantile of u_max (mm) and DAF (order statistics), the rare limit (importance sampling), and each input's
    first-order and total Sobol' index (bootstrap; the verdict of :func:`~cranelib.studies.uq.study.sobol_agreement`:
    apart by more than the two half-widths). The DAF's Kolmogorov–Smirnov distance is the last row, against its
    bound of agreement."""
    rows = []
    e, es = mc.exc_direct, mc.exc_surrogate
    for u, p, lo, hi, ps in zip(mc.limits, e.p, e.lo, e.hi, es.p):
        rows.append([f"P(u_max > {1e3 * u:.0f} mm)", f"{fmt(p)} [{fmt(lo)}, {fmt(hi)}]", fmt(ps), _mark(lo <= ps <= hi)])
    for k, scale, label in (("u_max", 1e3, "u_max (mm)"), ("daf", 1.0, "DAF")):
        d, s_ = mc.quantiles[k]["direct"], mc.quantiles[k]["surrogate"]
        for q, v, lo, hi, vs in zip(d.levels, d.value, d.lo, d.hi, s_.value):
            rows.append([f"{100 * q:g} % quantile of {label}", f"{v * scale:.4g} [{lo * scale:.4g}, {hi * scale:.4g}]",
                         f"{vs * scale:.4g}", _mark(lo <= vs <= hi)])
    if rare_direct is not None and rare_surrogate is not None:
        d, s_ = rare_direct, rare_surrogate
        rows.append(["P at the rare limit (importance sampling)", f"{fmt(d.pf)} [{fmt(d.lo)}, {fmt(d.hi)}]",
                     fmt(s_.pf), _mark(d.lo <= s_.pf <= d.hi)])
    a, b = sobol_direct, sobol_surrogate
    for which, S, C in (("first-order", "S1", "S1_conf"), ("total", "ST", "ST_conf")):
        for i, n in enumerate(names):
            sa, ca, sb, cb = (float(getattr(x, f)[i]) for x, f in ((a, S), (a, C), (b, S), (b, C)))
            rows.append([f"Sobol' {which} index of {n}", f"{sa:.3f} ± {ca:.3f}", f"{sb:.3f} ± {cb:.3f}",
                         _mark(abs(sa - sb) <= ca + cb)])
    ks = float(mc.ks["daf"][0])
    rows.append(["Kolmogorov–Smirnov distance of the DAF", f"agreement: below {KS_AGREE:g}", f"{ks:.3g}",
                 _mark(ks < KS_AGREE)])
    return rows


def _names(items) -> str:
    items = list(items)
    return items[0] if len(items) == 1 else ", ".join(items[:-1]) + " and " + items[-1]


def box_verdict(rows, ks_u: float, ranking_same: bool, sobol_differ, tails: dict, rel_rows, tol: float = 0.10) -> str:
    """The "In short" verdict of chapter 11 in at most :data:`BOX_VERDICT_WORDS` words, whatever the numbers: the
    bulk distribution and the ranking, how many of the answers of ``rows`` (:func:`answer_rows`) lie outside the
    direct intervals and which kinds, the tail study like for like (``tails``: :func:`cranelib.studies.tails.summarize`
    with ``"paper"`` and ``"static"``: the same training set on the curves and on the scaled curves), and active
    learning at the limits of ``rel_rows`` (as :func:`reliability_verdict`)."""
    out = [r for r in rows if r[3] != "inside"]
    kinds = []
    n_exc = sum(r[0].startswith("P(u_max >") for r in out)
    if n_exc:
        n_lim = sum(r[0].startswith("P(u_max >") for r in rows)
        kinds.append(f"exceedance at {n_exc} of {n_lim} limits")
    n_q = sum("quantile" in r[0] for r in out)
    if n_q:
        kinds.append(f"{n_q} quantile{'s' if n_q > 1 else ''}")
    if any(r[0].startswith("P at the rare") for r in out):
        kinds.append("the rare limit")
    if sobol_differ:
        kinds.append(f"Sobol' indices of {_names(sobol_differ)}" if len(sobol_differ) <= 2
                     else f"Sobol' indices of {len(sobol_differ)} inputs")
    if any(r[0].startswith("Kolmogorov") for r in out):
        kinds.append("the DAF distribution")
    bulk = ks_u < KS_AGREE
    verb = "reproduces" if bulk else "misses"
    rank = ("and the input ranking" if bulk == ranking_same else
            "but not the input ranking" if bulk else "but keeps the input ranking")
    head = f"The surrogate {verb} u_max's distribution (KS {ks_u:.2g}) {rank}"
    if out:
        head += f"; {len(out)} of its {len(rows)} answers lie outside the direct 95 % intervals (table below): {_names(kinds)}."
    else:
        head += f"; all {len(rows)} of its answers lie inside the direct 95 % intervals (table below)."
    a, b = tails["paper"], tails["static"]
    ka, kb = a["ks_daf"]["worst"], b["ks_daf"]["worst"]
    moves = "lower" if kb < ka else "raise" if kb > ka else "keep"
    tail = (f" Curves scaled by their static deflection put the exceedance inside at {b['n_inside']['fewest']:g} of "
            f"{b['n_inside']['of']} limits (unscaled: {a['n_inside']['fewest']:g}) and {moves} the DAF's distance from "
            f"{ka:.2g} to {kb:.2g} (same training).")
    bad = [lim for lim, d, x in rel_rows if not (abs(x.prob / d.prob - 1) <= tol and x.lo <= d.hi and d.lo <= x.hi)]
    most = max(x.n_direct for _, _, x in rel_rows)
    rel = (f" Active learning misses direct importance sampling at {len(bad)} of {len(rel_rows)} limits." if bad else
           f" Active learning matches direct importance sampling at "
           f"{'its limit' if len(rel_rows) == 1 else f'all {len(rel_rows)} limits'} with at most {most:,} solver runs.")
    return head + tail + rel


def remedy_wording(u_lim: float, rel_limits, reached: bool) -> str:
    """Where the page answers the rare question another way: the scaled target (next section) and active learning,
    whose limits (``rel_limits``, m) reach the rare limit ``u_lim`` (m) or not (within 1 mm of the largest counts
    as reaching it); ``reached``: whether the scaled target's study evaluates it (it does not: its limits are the
    Monte Carlo's)."""
    top = max(float(x) for x in rel_limits)
    mm = ", ".join(f"{1e3 * float(x):.0f}" for x in rel_limits)
    where = ("up to this limit" if top >= u_lim - 1e-3
             else f"up to {1e3 * top:.0f} mm, short of this limit of {1e3 * u_lim:.0f} mm")
    first = ("the next section's target that knows the statics is checked at this limit" if reached
             else "the next section's target that knows the statics is checked only at the Monte Carlo's limits, not "
                  "at this one")
    return f"{first}; active learning (below) places its solver runs near the limit, at {mm} mm ({where})"


def nearest_distance(Z, Z_train) -> np.ndarray:
    """Euclidean distance (standard normal space) of each row of ``Z`` (n, d) to its nearest row of ``Z_train``."""
    from scipy.spatial import cKDTree

    return cKDTree(np.asarray(Z_train, dtype=float)).query(np.asarray(Z, dtype=float))[0]


def training_spacing(Z_train) -> float:
    """The training inputs' own spacing: the median distance of each row of ``Z_train`` to its nearest other row."""
    from scipy.spatial import cKDTree

    Z = np.asarray(Z_train, dtype=float)
    if Z.ndim != 2 or Z.shape[0] < 2:
        raise ValueError(f"Z_train of shape {Z.shape} is invalid; allowed: (n, d) with n >= 2")
    return float(np.median(cKDTree(Z).query(Z, k=2)[0][:, 1]))


def trust_sentence(distance, rel_err, spacing: float, tol: float = 0.01) -> str:
    """Where the surrogate can be trusted, from the paired relative error ``rel_err`` of u_max against the distance
    to the nearest training input (``distance``, standard normal space; ``spacing``: the training inputs' own median
    nearest-neighbour distance). Inputs are grouped by distance in ten equal-count bins; the sentence names the
    farthest bin edge up to which the 99th percentile of the error stays below ``tol``, and the largest error
    beyond it."""
    d, e = np.asarray(distance, dtype=float), np.asarray(rel_err, dtype=float)
    if d.size != e.size or d.size < 20:
        raise ValueError(f"distance and rel_err = {d.size} and {e.size} values are invalid; allowed: equal, at least 20")
    order = np.argsort(d)
    bins = np.array_split(order, 10)
    ok = 0
    for b in bins:
        if np.quantile(e[b], 0.99) >= tol:
            break
        ok += 1
    pct = f"{100 * tol:g} %"
    if ok == 10:
        return (f"for every input of the Monte Carlo, out to {d.max():.2g} from the nearest training input "
                f"({d.max() / spacing:.2g} times the training inputs' own spacing of {spacing:.2g}), 99 % of the errors "
                f"of u_max stay below {pct} (largest {100 * e.max():.2g} %)")
    if ok == 0:
        return (f"even among the inputs nearest to the training data (within {d[bins[0]].max():.2g} of it) the 99th "
                f"percentile of the error of u_max exceeds {pct} (the largest error: {100 * e.max():.2g} %)")
    edge = d[bins[ok - 1]].max()
    rest = np.concatenate(bins[ok:])
    return (f"up to a distance of {edge:.2g} from the nearest training input ({edge / spacing:.2g} times the training "
            f"inputs' own spacing of {spacing:.2g}; {10 * ok} % of the Monte Carlo's inputs) 99 % of the errors of u_max "
            f"stay below {pct}; beyond it they reach {100 * e[rest].max():.2g} %")


def glue_monte_carlo(mc, n_direct: int, n_surrogate: int) -> None:
    """Glue the numbers of the surrogate's Monte Carlo against the direct one (``mc``:
    :func:`cranelib.studies.uq.study.compare_monte_carlo`, ``n_direct`` and ``n_surrogate`` runs): the KS distances,
    the share of inputs outside the training range and the errors of u_max inside and outside it (%), how many of
    the surrogate's exceedance probabilities lie inside the direct interval (:func:`interval_verdict`), the smallest
    probabilities and the times."""
    e, es, out, err = mc.exc_direct, mc.exc_surrogate, mc.outside, mc.paired_rel_err
    inside = [interval_verdict(a, lo, hi) == "inside" for a, lo, hi in zip(es.p, e.lo, e.hi)]
    glue_all(n_dir=n_direct, n_sur=n_surrogate, ks_u=mc.ks["u_max"][0], ks_daf=mc.ks["daf"][0],
             share_out=100 * out.mean(), err_in=100 * err[~out].max(), err_out=100 * err[out].max() if out.any() else 0.0,
             err_med=100 * np.median(err), n_inside=sum(inside), n_limits=len(inside), t_dir=mc.seconds["direct"],
             t_sur=mc.seconds["surrogate"], share_out_tail=100 * out[mc.u_direct > np.quantile(mc.u_direct, 0.99)].mean())
    glue_text("p_min_dir", fmt_sci(e.p[-1]))
    glue_text("p_min_sur", fmt_sci(es.p[-1]))
    glue_text("tail_verdict", "inside" if inside[-1] else "outside")


def trust_map(inputs, X_train, mc, direct, base, n_direct: int, seed: int) -> tuple[np.ndarray, float]:
    """Where to trust the surrogate: the distance (in standard deviations) of each input of the direct Monte Carlo
    ``mc`` (``n_direct`` rows drawn from ``inputs`` with ``seed``, the same rows whatever the chunk; checked on two
    of them with the model ``direct`` at ``base``) to its nearest training input ``X_train``, and the training
    inputs' own spacing; glues the sentence (:func:`trust_sentence`). Returns ``(distance, spacing)``."""
    X_mc = draw_in_chunks(inputs, n_direct, seed, DEFAULT_CHUNK)
    if not np.allclose(quantities(X_mc[:2], direct(X_mc[:2]), base.t, base=base).u_max, mc.u_direct[:2]):
        raise RuntimeError("the trust map's inputs are not those of the direct Monte Carlo (its draw changed)")
    z_train = inputs.z(X_train)
    d_near, spacing = nearest_distance(inputs.z(X_mc), z_train), training_spacing(z_train)
    glue_text("trust_words", trust_sentence(d_near, mc.paired_rel_err, spacing))
    return d_near, spacing
