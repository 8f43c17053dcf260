"""Figures of the sweep chapter (book/12_scale): Fig. 4 of Trinh (2023) extended to large samples.

Arrays in, :class:`matplotlib.figure.Figure` out (no pyplot), like :mod:`cranelib.figures.paper`.
"""

from __future__ import annotations

import numpy as np

from .paper import _fig, _label

__all__ = ["fig_covariance_convergence", "fig_kl_small_vs_large"]


def fig_covariance_convergence(ns, cov_norms, n_mark=None):
    """(a) ``Cov(Ns) = ||C(Ns)||_F`` (m², Eq. 14) against ``Ns``; (b) its relative distance from the value at
    the largest ``Ns``, with an ``Ns^(-1/2)`` reference line; ``n_mark`` (e.g. the paper's 1000) is marked."""
    ns = np.asarray(ns, dtype=float)
    cov = np.asarray(cov_norms, dtype=float)
    fig, axes = _fig(1, 2, size=(8.4, 3.4))
    ax = axes[0]
    ax.semilogx(ns, cov, "o-", ms=3, color="tab:blue")
    ax.set_xlabel("number of realizations $N_s$")
    ax.set_ylabel(r"Cov($N_s$) = $\|\tilde C(N_s)\|_F$ (m²)")
    _label(ax, "(a)")
    ax = axes[1]
    rel = np.abs(cov[:-1] / cov[-1] - 1.0)
    keep = rel > 0
    ax.loglog(ns[:-1][keep], rel[keep], "o-", ms=3, color="tab:blue", label=f"|Cov($N_s$)/Cov({int(ns[-1])}) − 1|")
    if keep.any():
        c = np.exp(np.median(np.log(rel[keep] * np.sqrt(ns[:-1][keep]))))
        ax.loglog(ns[:-1], c / np.sqrt(ns[:-1]), "--", color="0.4", lw=1, label=r"$\propto N_s^{-1/2}$")
    ax.set_xlabel("number of realizations $N_s$")
    ax.set_ylabel("relative distance")
    ax.legend(fontsize="small")
    _label(ax, "(b)")
    for a in axes:
        if n_mark is not None:
            a.axvline(n_mark, color="tab:red", lw=0.8, ls=":")
        a.grid(alpha=0.3, which="both")
    return fig


def fig_kl_small_vs_large(p_values, err_large, err_small, t, phi_large, phi_small, n_large, n_small):
    """(a) ``Err(p)`` (Eq. 15) of the KL from ``n_large`` and from ``n_small`` curves; (b) their first
    eigenfunctions (columns of ``phi_*``, s^(-1/2)), solid for ``n_large``, dashed for ``n_small``."""
    fig, axes = _fig(1, 2, size=(8.4, 3.4))
    ax = axes[0]
    ax.semilogy(p_values, err_large, "o-", ms=3, color="tab:blue", label=f"$N_s$ = {n_large}")
    ax.semilogy(p_values, err_small, "s--", ms=3, color="tab:orange", label=f"$N_s$ = {n_small}")
    ax.set_xlabel("truncation order p")
    ax.set_ylabel("Err(p)")
    ax.legend(fontsize="small")
    ax.grid(alpha=0.3, which="both")
    _label(ax, "(a)")
    ax = axes[1]
    phi_large, phi_small = np.asarray(phi_large), np.asarray(phi_small)
    for i in range(phi_large.shape[1]):
        line, = ax.plot(t, phi_large[:, i], lw=1.4, label=rf"$\varphi_{{{i + 1}}}$")
        sign = 1.0 if phi_small[:, i] @ phi_large[:, i] >= 0 else -1.0
        ax.plot(t, sign * phi_small[:, i], "--", lw=1.0, color=line.get_color())
    ax.set_xlabel("time t (s)")
    ax.set_ylabel(r"$\varphi_i(t)$ (s$^{-1/2}$)")
    ax.legend(fontsize="small", ncol=phi_large.shape[1], loc="lower left")
    ax.grid(alpha=0.3)
    _label(ax, f"(b) solid: {n_large} curves, dashed: {n_small}")
    return fig
