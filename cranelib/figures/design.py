"""Figures of the design chapter (book/13_design): the trade-off curve and the surrogate's accuracy.

Arrays in, :class:`matplotlib.figure.Figure` out (no pyplot), like :mod:`cranelib.figures.paper`.
"""

from __future__ import annotations

import numpy as np

from .paper import _fig, _label

__all__ = ["fig_tradeoff", "fig_design_accuracy"]


def fig_tradeoff(v, mass, certified, alpha, daf, daf_force, *, mass_static=None, v_peer=None, mass_peer=None):
    """(a) The girder mass per metre ``163.2 s*²`` (kg/m) of the lightest design against the trolley speed ``v``
    (m/s): filled markers where the direct verification certified the design, open where it did not; the peer's
    designs (``v_peer``, ``mass_peer``) and the static deflection's answer ``mass_static`` for reference.
    (b) Along the curve: the speed parameter ``alpha = v / (2 f_1 L)`` and the amplification factor of the
    mean design, moving mass (``daf``) and moving force (``daf_force``: no trolley or payload inertia, no swing)."""
    v, mass = np.asarray(v, float), np.asarray(mass, float)
    ok = np.asarray(certified, bool)
    fig, axes = _fig(1, 2, size=(8.8, 3.5))
    ax = axes[0]
    ax.plot(v, mass, "-", color="tab:blue", lw=1.2)
    ax.plot(v[ok], mass[ok], "o", color="tab:blue", ms=5, label="verified design")
    if (~ok).any():
        ax.plot(v[~ok], mass[~ok], "o", mfc="white", color="tab:red", ms=5, label="not certified")
    if v_peer is not None and len(v_peer):
        ax.plot(v_peer, mass_peer, "x", color="k", ms=6, label="bisection (peer)")
    if mass_static is not None:
        ax.axhline(mass_static, color="0.5", ls="--", lw=1, label="static deflection alone")
    ax.set_xlabel("trolley speed $v$ (m/s)")
    ax.set_ylabel(r"girder mass $163.2\,s^{*2}$ (kg/m)")
    ax.legend(fontsize="small")
    _label(ax, "(a)")
    ax = axes[1]
    ax.plot(v, daf, "o-", ms=4, color="tab:blue", label="amplification, moving mass")
    ax.plot(v, daf_force, "s--", ms=4, color="tab:orange", label="amplification, moving force")
    ax.set_xlabel("trolley speed $v$ (m/s)")
    ax.set_ylabel("DAF of the mean design")
    tw = ax.twinx()
    tw.plot(v, alpha, ":", color="0.3", lw=1.2, label=r"$\alpha = v/(2 f_1 L)$")
    tw.set_ylabel(r"speed parameter $\alpha$")
    h1, l1 = ax.get_legend_handles_labels()
    h2, l2 = tw.get_legend_handles_labels()
    ax.legend(h1 + h2, l1 + l2, fontsize="small", loc="upper left")
    _label(ax, "(b)")
    for a in axes:
        a.grid(alpha=0.3)
    return fig


def fig_design_accuracy(q_direct, q_surrogate, limit, *, label="peak deflection $u_{max}$ (m)"):
    """The surrogate's quantity against the solver's at held-out points over the design space (log-log),
    with the limit; points off the diagonal's band are the surrogate's errors."""
    q, p = np.asarray(q_direct, float), np.asarray(q_surrogate, float)
    fig, axes = _fig(1, 2, size=(8.4, 3.4))
    ax = axes[0]
    lo, hi = min(q.min(), p.min()) * 0.9, max(q.max(), p.max()) * 1.1
    ax.loglog([lo, hi], [lo, hi], "-", color="0.5", lw=0.8)
    ax.loglog(q, p, ".", ms=4, color="tab:blue")
    ax.axvline(limit, color="tab:red", ls=":", lw=0.8)
    ax.axhline(limit, color="tab:red", ls=":", lw=0.8)
    ax.set_xlabel(f"solver: {label}")
    ax.set_ylabel("surrogate")
    _label(ax, "(a)")
    ax = axes[1]
    err = p / q - 1.0
    ax.semilogx(q, 100 * err, ".", ms=4, color="tab:blue")
    ax.axvline(limit, color="tab:red", ls=":", lw=0.8, label="limit")
    ax.axhline(0.0, color="0.5", lw=0.8)
    ax.set_xlabel(f"solver: {label}")
    ax.set_ylabel("surrogate error (%)")
    ax.legend(fontsize="small")
    _label(ax, "(b)")
    for a in axes:
        a.grid(alpha=0.3, which="both")
    return fig
