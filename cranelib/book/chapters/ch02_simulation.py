"""Chapter 2 (simulation): the paper's mean configuration on its own, the girder's first frequency and the
"In short" verdict."""

from __future__ import annotations

import numpy as np

from ...paper.numbers import PAPER
from ...physics import quantities, simulate

__all__ = ["mean_configuration", "verdict"]


def mean_configuration(base, scheme: str):
    """The quantities of interest (:func:`cranelib.physics.quantities`) of the mean configuration ``base`` (a
    ``CraneParams``) simulated on its own with ``scheme``, and the first frequency of the bare girder, Hz."""
    r0 = simulate(base, scheme=scheme)
    q0 = quantities(base.inputs()[None], r0.displacement[None], r0.t)
    f1 = (np.pi / base.L) ** 2 * np.sqrt(base.EI / base.m_b) / (2 * np.pi)
    return q0, f1


def verdict(n_samples: int, seconds: float, q0) -> str:
    """The chapter's verdict: the batch's size and time (s) against the paper's, and the mean configuration's peak
    (``q0``: :func:`mean_configuration`)."""
    return (f"Reproduced: {n_samples} configurations in {seconds:.2f} s (the paper: about "
            f"{PAPER['t_sim']:.0f} s); the mean configuration peaks at {q0.u_max[0] * 1e3:.1f} mm, "
            f"a dynamic amplification of {q0.daf[0]:.3f}.")
