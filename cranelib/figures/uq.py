"""Figures of the uncertainty chapter (chapter 11): arrays in, :class:`matplotlib.figure.Figure` out.

Built without pyplot, as in :mod:`cranelib.figures.paper`. Deflections are shown in mm.
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

__all__ = ["fig_uq_distribution", "fig_uq_exceedance", "fig_uq_sobol", "fig_uq_sobol_time", "fig_uq_speed",
           "fig_uq_ray", "fig_uq_trust"]

MM = 1e3
_DIR, _SUR = "tab:blue", "tab:orange"


def _fig(nrows=1, ncols=1, size=(6.4, 3.6), **kw):
    fig = Figure(figsize=size, layout="constrained")
    return fig, fig.subplots(nrows, ncols, squeeze=False, **kw).ravel()


def _ecdf_tail(ax, y, color, label):
    y = np.sort(np.asarray(y))
    p = 1.0 - np.arange(1, y.size + 1) / (y.size + 1.0)
    keep = np.unique(np.geomspace(1, y.size, min(y.size, 4000)).astype(int) - 1)  # thin the plotted points
    keep = np.union1d(keep, np.arange(y.size)[::max(1, y.size // 2000)])
    ax.semilogy(y[keep], p[keep], color=color, lw=1.2, label=label)


def fig_uq_distribution(u_direct, u_surrogate, daf_direct, daf_surrogate):
    """Exceedance curves ``P(Y > y)`` (log scale) of ``u_max`` (m, shown in mm) and DAF, direct and surrogate."""
    fig, (a, b) = _fig(1, 2, size=(7.6, 3.4))
    for ax, d, s, xl in ((a, np.asarray(u_direct) * MM, np.asarray(u_surrogate) * MM, "peak deflection $u_{max}$ (mm)"),
                         (b, daf_direct, daf_surrogate, "DAF = $u_{max}/u_{static}$")):
        _ecdf_tail(ax, d, _DIR, f"direct ({len(d):,} runs)")
        _ecdf_tail(ax, s, _SUR, f"surrogate ({len(s):,} runs)")
        ax.set_xlabel(xl)
        ax.grid(alpha=0.3, which="both")
    a.set_ylabel("P(Y > y)")
    a.legend(fontsize="small")
    return fig


def fig_uq_exceedance(limits, p_direct, lo, hi, p_surrogate, n_surrogate):
    """``P(u_max > u_lim)`` against ``u_lim`` (m, shown in mm): direct with Clopper–Pearson bars, surrogate."""
    fig, (ax,) = _fig(size=(6.4, 3.6))
    x = np.asarray(limits) * MM
    p, lo, hi = map(np.asarray, (p_direct, lo, hi))
    ax.errorbar(x, np.where(p > 0, p, np.nan), yerr=[p - lo, hi - p], fmt="o", color=_DIR, capsize=3,
                label="direct, 95 % Clopper–Pearson")
    ps = np.asarray(p_surrogate, dtype=float)
    ax.plot(x, np.where(ps > 0, ps, np.nan), "s--", color=_SUR, mfc="none", label="surrogate")
    zero = ps == 0
    if zero.any():
        ax.plot(x[zero], np.full(zero.sum(), 0.5 / n_surrogate), "v", color=_SUR, label="surrogate: no exceedance")
    ax.set_yscale("log")
    ax.set_xlabel("limit $u_{lim}$ (mm)")
    ax.set_ylabel("P($u_{max} > u_{lim}$)")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize="small")
    return fig


def fig_uq_sobol(names, direct, surrogate, pce=None):
    """First-order and total Sobol' indices of ``u_max``: direct and surrogate bars with interval whiskers.

    ``direct`` and ``surrogate`` are objects with ``S1, S1_conf, ST, ST_conf`` (arrays of ``len(names)``);
    ``pce`` (optional, ``S1`` and ``ST``) is drawn as diamonds: indices read off a polynomial chaos.
    """
    fig, axes = _fig(1, 2, size=(7.6, 3.2), sharey=True)
    x = np.arange(len(names))
    for ax, key, title in ((axes[0], "S1", "first order $S_i$"), (axes[1], "ST", "total $S_{Ti}$")):
        for off, r, c, lab in ((-0.2, direct, _DIR, "direct"), (0.2, surrogate, _SUR, "surrogate")):
            ax.bar(x + off, getattr(r, key), 0.38, yerr=getattr(r, key + "_conf"), color=c, capsize=3, label=lab)
        if pce is not None:
            ax.plot(x, getattr(pce, key), "D", color="k", ms=5, label="polynomial chaos")
        ax.set_xticks(x, names)
        ax.set_title(title, loc="left", fontsize="medium")
        ax.grid(alpha=0.3, axis="y")
    axes[0].legend(fontsize="small")
    return fig


def fig_uq_sobol_time(t, names, S1_direct, S1_surrogate, agg_names, agg_direct, agg_surrogate):
    """Time-resolved first-order indices ``S_i(t)`` (``(k, d)`` arrays at times ``t``, s) and the generalized
    indices of the whole curve (bars: first order of direct and surrogate with interval whiskers)."""
    fig, (a, b) = _fig(1, 2, size=(8.0, 3.4), gridspec_kw={"width_ratios": [1.6, 1]})
    colors = ["tab:blue", "tab:green", "tab:red", "tab:purple", "tab:brown"]
    for j, n in enumerate(names):
        a.plot(t, S1_direct[:, j], color=colors[j % 5], lw=1.4, label=n)
        a.plot(t, S1_surrogate[:, j], color=colors[j % 5], lw=0, marker="o", ms=3, mfc="none")
    a.set_xlabel("time $t$ (s)")
    a.set_ylabel("$S_i(t)$ of $u(L/2, t)$")
    a.legend(fontsize="small", ncol=2, title="lines: direct, circles: surrogate", title_fontsize="x-small")
    a.grid(alpha=0.3)
    x = np.arange(len(agg_names))
    for off, r, c, lab in ((-0.2, agg_direct, _DIR, "direct"), (0.2, agg_surrogate, _SUR, "surrogate")):
        b.bar(x + off, r.S1, 0.38, yerr=r.S1_conf, color=c, capsize=3, label=lab)
    b.set_xticks(x, agg_names)
    b.set_title("generalized $S_i$ of the curve", loc="left", fontsize="medium")
    b.grid(alpha=0.3, axis="y")
    b.legend(fontsize="small")
    return fig


def fig_uq_speed(alpha, daf_mean, daf_band, levels, daf_force, daf_fryba, alpha_paper):
    """DAF against the speed parameter ``alpha``: mean configuration, Monte Carlo band (lowest to highest
    of ``levels``), the moving-force model against Frýba's series; the paper's speed marked."""
    fig, (ax,) = _fig(size=(6.4, 3.8))
    ax.fill_between(alpha, daf_band[0], daf_band[-1], color=_DIR, alpha=0.2,
                    label=f"random configurations, {levels[0]:.0%}–{levels[-1]:.0%}")
    ax.plot(alpha, daf_mean, "-", color=_DIR, lw=1.6, label="mean configuration (moving mass, payload)")
    ax.plot(alpha, daf_force, "-", color="k", lw=1.0, label="moving force (Newmark)")
    ax.plot(alpha, daf_fryba, "o", color="k", mfc="none", ms=4, label="Frýba's closed form")
    ax.axvline(alpha_paper, color="tab:red", ls="--", lw=1)
    ax.text(alpha_paper, ax.get_ylim()[0], " paper's speed", color="tab:red", va="bottom", fontsize="small")
    ax.set_xscale("log")
    ax.set_xlabel(r"speed parameter $\alpha = v / (2 f_1 L)$")
    ax.set_ylabel("DAF = $u_{max}/u_{static}$")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize="small", loc="upper left")
    return fig


def fig_uq_ray(beta, u_direct, u_surrogate, u_lim, beta_edge=None):
    """``u_max`` (m, shown in mm) along the ray from the mean inputs (``beta = 0``) to the FORM design point,
    direct and surrogate, with the limit ``u_lim`` (m) and, if given, where the ray leaves the training box."""
    fig, (ax,) = _fig(size=(6.4, 3.4))
    ax.plot(beta, np.asarray(u_direct) * MM, "-", color=_DIR, lw=1.6, label="direct")
    ax.plot(beta, np.asarray(u_surrogate) * MM, "--", color=_SUR, lw=1.6, label="surrogate")
    ax.axhline(u_lim * MM, color="k", lw=0.8, ls=":", label="rare limit $u_{lim}$")
    if beta_edge is not None and np.isfinite(beta_edge):
        ax.axvline(beta_edge, color="0.5", lw=1, ls="-.", label="leaves the training inputs' range")
    ax.set_xlabel(r"distance from the mean inputs in the standard normal space, $\beta$")
    ax.set_ylabel("$u_{max}$ (mm)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize="small")
    return fig


def fig_uq_band(radii, half_width, err, coverage, level, n_directions):
    """The stated band out along random directions: its peak half-width and the peak's error (relative, in %)
    against the Mahalanobis distance (left), and the share of the direct peaks inside the band (right) with the
    stated ``level`` and two binomial standard errors of ``n_directions`` below it."""
    r = np.asarray(radii, dtype=float)
    fig, (a, b) = _fig(1, 2, size=(9.0, 3.4))
    a.semilogy(r, 100 * np.asarray(half_width), "o-", color=_SUR, label="band half-width")
    a.semilogy(r, 100 * np.asarray(err), "s--", color=_DIR, label="error of the mean prediction")
    a.set_xlabel("Mahalanobis distance from the mean inputs (sigma)")
    a.set_ylabel("relative to the direct $u_{max}$ (%)")
    a.grid(alpha=0.3, which="both")
    a.legend(fontsize="small")
    se = np.sqrt(level * (1 - level) / n_directions)
    b.plot(r, 100 * np.asarray(coverage), "o-", color=_SUR, label="peaks inside the band")
    b.axhline(100 * level, color="k", lw=0.8, ls=":", label=f"stated {100 * level:g} %")
    b.axhspan(100 * (level - 2 * se), 100 * level, color="0.85", label="within two binomial s.e.")
    b.set_ylim(min(100 * (level - 3 * se), 100 * float(np.min(coverage)) - 2), 101)
    b.set_xlabel("Mahalanobis distance from the mean inputs (sigma)")
    b.set_ylabel("coverage (%)")
    b.grid(alpha=0.3)
    b.legend(fontsize="small", loc="lower left")
    return fig


def fig_uq_trust(distance, rel_err, spacing, outside=None, tol=0.01, n_bins=10, max_points=4000):
    """Where to trust the surrogate: the relative error of ``u_max`` of each Monte Carlo input (``rel_err``, a
    fraction, shown in %) against its distance from the nearest training input (``distance``, standard normal
    space), with the median and 99th percentile over ``n_bins`` equal-count distance bins, the tolerance ``tol``
    (dotted), the training inputs' own median nearest-neighbour distance ``spacing`` (dashed) and, given
    ``outside`` (bool per input), the inputs outside the training box in another colour."""
    d, e = np.asarray(distance, dtype=float), 100 * np.asarray(rel_err, dtype=float)
    if d.shape != e.shape or d.ndim != 1 or d.size < n_bins:
        raise ValueError(f"distance and rel_err of shapes {d.shape} and {e.shape} are invalid; allowed: equal 1-D "
                         f"arrays of at least n_bins = {n_bins} values")
    fig, (ax,) = _fig(size=(6.4, 3.6))
    keep = np.unique(np.linspace(0, d.size - 1, min(d.size, max_points)).astype(int))
    out = np.zeros(d.size, bool) if outside is None else np.asarray(outside, dtype=bool)
    for mask, color, label in ((~out, "tab:gray", "inside the training box"), (out, "tab:red", "outside it")):
        k = keep[mask[keep]]
        if k.size:
            ax.scatter(d[k], np.maximum(e[k], 1e-4), s=3, color=color, alpha=0.4, lw=0, label=label)
    bins = np.array_split(np.argsort(d), n_bins)
    centre = [np.median(d[b]) for b in bins]
    ax.plot(centre, [np.median(e[b]) for b in bins], "-o", color=_DIR, ms=3, label="median per bin")
    ax.plot(centre, [np.quantile(e[b], 0.99) for b in bins], "-s", color=_SUR, ms=3, label="99th percentile per bin")
    ax.axhline(100 * tol, color="k", ls=":", lw=1)
    ax.axvline(spacing, color="k", ls="--", lw=1, label="training inputs' own spacing")
    ax.set_yscale("log")
    ax.set_xlabel("distance to the nearest training input (standard normal space)")
    ax.set_ylabel("relative error of $u_{max}$ (%)")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize="x-small", markerscale=3)
    return fig
