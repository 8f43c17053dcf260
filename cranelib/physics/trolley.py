"""Prescribed trolley motions ``x_c(t)`` along the girder.

A motion is any object with a method ``kinematics(t) -> (x, v, a)`` returning position (m), velocity
(m/s) and acceleration (m/s²) arrays on the time grid ``t`` (s). The paper's case is
:class:`ConstantSpeed` from ``x = 0``; :class:`AtRest` parks the trolley (used for energy checks).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ConstantSpeed:
    """Trolley moving at constant speed ``v`` (m/s) from ``x0`` (m): ``x_c = x0 + v t``."""

    v: float
    x0: float = 0.0

    def kinematics(self, t):
        t = np.asarray(t, dtype=float)
        return self.x0 + self.v * t, np.full_like(t, self.v), np.zeros_like(t)


@dataclass(frozen=True)
class AtRest:
    """Trolley parked at ``x`` (m) for the whole run."""

    x: float

    def kinematics(self, t):
        t = np.asarray(t, dtype=float)
        return np.full_like(t, self.x), np.zeros_like(t), np.zeros_like(t)


def trolley_kinematics(motion, t, L):
    """Evaluate ``motion`` on ``t`` and check that the trolley stays on the girder ``0 <= x <= L``."""
    if not hasattr(motion, "kinematics"):
        raise TypeError(f"trolley must have a kinematics(t) method, got {motion!r}")
    x, v, a = (np.ascontiguousarray(np.broadcast_to(np.asarray(z, dtype=float), np.shape(t))) for z in motion.kinematics(t))
    for name, z in (("position", x), ("velocity", v), ("acceleration", a)):
        if not np.all(np.isfinite(z)):
            raise ValueError(f"trolley {name} is not finite on the time grid")
    tol = 1e-9 * L
    if x.min() < -tol or x.max() > L + tol:
        raise ValueError(
            f"trolley position leaves the girder: x_c in [{x.min()!r}, {x.max()!r}] m, allowed range [0, L = {L!r}] m"
        )
    return np.clip(x, 0.0, L), v, a
