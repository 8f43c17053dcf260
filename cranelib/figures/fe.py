"""Figures of the finite-element chapter (book/14_fe): the OpenSees girder's convergence in elements.

Arrays in, :class:`matplotlib.figure.Figure` out (no pyplot), like :mod:`cranelib.figures.paper`.
"""

from __future__ import annotations

import numpy as np

from .paper import _fig, _label

__all__ = ["fig_fe_convergence"]


def fig_fe_convergence(n_elements, du_max, rel_l2, *, tolerance=None):
    """The FE girder against the modal solver as the mesh is refined: ``|u_max difference|`` and the midspan curve's
    relative L2 difference (both dimensionless) against the number of elements, on log axes; ``tolerance`` (a
    horizontal line) the agreement asked of ``u_max``."""
    n = np.asarray(n_elements, float)
    du, l2 = np.abs(np.asarray(du_max, float)), np.asarray(rel_l2, float)
    fig, axes = _fig(1, 1, size=(5.2, 3.4))
    ax = axes[0]
    floor = 1e-12  # an exact zero on a log axis
    ax.loglog(n, np.maximum(du, floor), "o-", color="tab:blue", label=r"$|u_{max}$ difference$|$")
    ax.loglog(n, np.maximum(l2, floor), "s--", color="tab:orange", label="midspan curve, relative L2")
    if tolerance is not None:
        ax.axhline(tolerance, color="0.5", ls=":", lw=1, label=f"asked: {tolerance:g}")
    ax.set_xlabel("girder elements (OpenSees)")
    ax.set_ylabel("FE against modal solver")
    ax.set_xticks(n)
    ax.set_xticklabels([f"{int(k)}" for k in n])
    ax.legend(fontsize="small")
    _label(ax, "FE mesh convergence")
    return fig
