"""What the surrogate's KL expansion is fitted on: the curves themselves, or the curves scaled by physics.

A *target* is a per-configuration scale ``s(x)`` (units of the curves): :meth:`Surrogate.fit
<cranelib.surrogate.Surrogate.fit>` fits the KL expansion and the regressor on ``curve / s(x)`` and
:meth:`~cranelib.surrogate.Surrogate.predict` multiplies the reconstruction back by ``s(x)``.

* ``"curve"`` (:class:`CurveTarget`, the default): no scaling, ``s = 1``; the surrogate of the paper.
* ``"static"`` (:class:`StaticTarget`): ``s`` = the static midspan deflection of the configuration under the
  trolley and payload weight, ``(m_c + m_p) g L³ / (48 EI)``
  (:func:`cranelib.physics.qoi.static_midspan_deflection`), so that the expansion describes the dynamic
  amplification of the response (its peak is the DAF) and the stiffness and moving mass, which scale the
  whole curve, are exact instead of learnt. ``L`` and ``g`` come from a :class:`~cranelib.physics.params.CraneParams`
  (default the paper's); the inputs must be the crane's five columns ``[EI, m_b, m_c, m_p, l]``.

The target is stored in the surrogate file (keys ``target`` and, for ``"static"``, ``target_coefficient``
``= g L³ / 48`` in m⁴/s²).
"""

from __future__ import annotations

import numpy as np

from ..physics.params import INPUT_NAMES, CraneParams

__all__ = ["TARGETS", "Target", "CurveTarget", "StaticTarget", "make_target"]


class Target:
    """Base class: the per-configuration scale of the curves (see the module docstring)."""

    name: str = ""

    def scale(self, X: np.ndarray) -> np.ndarray | None:
        """Scale ``s(x)`` of each row of ``X`` (shape ``(n,)``), or ``None`` for no scaling."""
        return None

    def check_inputs(self, n_in: int) -> None:
        """Refuse inputs of ``n_in`` columns that this target cannot scale."""

    def to_arrays(self) -> dict:
        """The target's arrays of the surrogate file (keys without the ``target_`` prefix)."""
        return {}

    def __eq__(self, other):
        return type(self) is type(other) and self.to_arrays() == other.to_arrays()

    def __repr__(self):
        return f"{type(self).__name__}()"


class CurveTarget(Target):
    """The curves themselves (``s = 1``): the paper's surrogate."""

    name = "curve"


class StaticTarget(Target):
    """Curves divided by the static midspan deflection ``(m_c + m_p) g L³ / (48 EI)`` of their configuration.

    Parameters
    ----------
    base : CraneParams, optional
        Supplies the span ``L`` (m) and ``g`` (m/s²); default the paper's configuration.
    coefficient : float, optional
        ``g L³ / 48`` (m⁴/s²) directly (as stored in a file); not with ``base``.
    """

    name = "static"

    def __init__(self, base: CraneParams | None = None, *, coefficient: float | None = None):
        if coefficient is None:
            if base is not None and not isinstance(base, CraneParams):
                raise ValueError(f"base = {base!r} is invalid; allowed: a CraneParams or None")
            p = CraneParams() if base is None else base
            coefficient = p.g * p.L ** 3 / 48.0
        elif base is not None:
            raise ValueError("give base or coefficient, not both")
        c = float(coefficient)
        if not (np.isfinite(c) and c > 0):
            raise ValueError(f"coefficient = {coefficient!r} is invalid; allowed range: 0 < coefficient < inf")
        self.coefficient = c

    def check_inputs(self, n_in: int) -> None:
        if n_in != len(INPUT_NAMES):
            raise ValueError(f"target = 'static' needs the crane's {len(INPUT_NAMES)} input columns "
                             f"({', '.join(INPUT_NAMES)}), got {n_in} columns; allowed: target = 'curve'")

    def scale(self, X: np.ndarray) -> np.ndarray:
        """The static deflections (m); refuses a row whose deflection is not positive (fit and predict alike: the
        curves are divided by it, a zero gave NaN curves and a negative one flipped them)."""
        EI = X[:, 0]
        if np.any(EI <= 0):
            i = int(np.flatnonzero(EI <= 0)[0])
            raise ValueError(f"X[{i}] has EI = {float(EI[i])!r} N·m²; allowed range with target = 'static': EI > 0")
        s = (X[:, 2] + X[:, 3]) * self.coefficient / EI
        bad = np.flatnonzero(~(np.isfinite(s) & (s > 0)))
        if bad.size:
            i = int(bad[0])
            inputs = ", ".join(f"{n} = {float(v)!r}" for n, v in zip(INPUT_NAMES, X[i]))
            raise ValueError(f"X[{i}] ({inputs}) has the static deflection (m_c + m_p) g L³ / (48 EI) = "
                             f"{float(s[i])!r} m ({bad.size} such row(s)); allowed range with target = 'static': > 0 "
                             "(the curves are divided by it): m_c + m_p > 0")
        return s

    def to_arrays(self) -> dict:
        return {"coefficient": self.coefficient}

    def __repr__(self):
        return f"StaticTarget(coefficient={self.coefficient!r})"


#: The targets by id (the ids stored in surrogate files).
TARGETS = {c.name: c for c in (CurveTarget, StaticTarget)}


def make_target(target) -> Target:
    """A :class:`Target` from its id (``"curve"``, ``"static"``: the paper's ``L`` and ``g``) or a :class:`Target`."""
    if isinstance(target, Target):
        return target
    if not isinstance(target, str) or target not in TARGETS:
        raise ValueError(f"target = {target!r} is invalid; allowed: {', '.join(map(repr, TARGETS))} "
                         "or a cranelib.surrogate.target.Target object (e.g. StaticTarget(base))")
    return TARGETS[target]()
