"""Quantities of interest of a response curve: what a crane engineer reads off the midspan history.

Per configuration (one row of curves): the peak midspan deflection ``u_max = max_t u(L/2, t)`` (m) and
its time ``t_max`` (s); the static midspan deflection of that configuration under the trolley and
payload weight, ``u_static = (m_c + m_p) g L³ / (48 EI)`` (m); the dynamic amplification factor
``DAF = u_max / u_static``; and, when accelerations are given, the peak ``|acceleration|`` (m/s²),
which is *not* converged in the number of modes (chapter 7): it is reported for completeness and
flagged as such.

:func:`quantities` works on any curves, simulated (``simulate_batch``) or predicted
(``Surrogate.predict``), so that direct and surrogate answers are computed by the same code.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._common.validation import as_2d_finite
from .params import INPUT_NAMES, CraneParams

__all__ = ["Quantities", "quantities", "static_midspan_deflection", "QOI_NAMES"]

#: Names of the per-configuration quantities, in the order of :meth:`Quantities.as_array`.
QOI_NAMES = ("u_max", "t_max", "u_static", "daf")


def static_midspan_deflection(X, base: CraneParams | None = None) -> np.ndarray:
    """``(m_c + m_p) g L³ / (48 EI)`` (m) for each row ``[EI, m_b, m_c, m_p, l]`` of ``X``.

    ``L`` and ``g`` come from ``base`` (default: the paper's configuration).
    """
    p = CraneParams() if base is None else base
    X = as_2d_finite("X", X, len(INPUT_NAMES))
    EI, m_c, m_p = X[:, 0], X[:, 2], X[:, 3]
    if np.any(EI <= 0):
        i = int(np.flatnonzero(EI <= 0)[0])
        raise ValueError(f"X[{i}] has EI = {EI[i]!r} N·m²; allowed range: EI > 0")
    return (m_c + m_p) * p.g * p.L**3 / (48.0 * EI)


@dataclass(frozen=True)
class Quantities:
    """Per-configuration quantities of interest (arrays of shape ``(n,)``).

    Attributes
    ----------
    u_max : peak midspan deflection, m (positive downward, as the curves).
    t_max : time of the peak, s (the first time point where it is reached).
    u_static : static midspan deflection of the configuration, m.
    daf : dynamic amplification factor ``u_max / u_static``.
    a_max : peak ``|acceleration|``, m/s², or None when no accelerations were given. Not converged in
        the number of girder modes (chapter 7): use with care.
    """

    u_max: np.ndarray
    t_max: np.ndarray
    u_static: np.ndarray
    daf: np.ndarray
    a_max: np.ndarray | None = None

    #: The acceleration peak is not converged in the number of modes (see chapter 7).
    a_max_converged = False

    def __len__(self) -> int:
        return self.u_max.size

    def as_array(self) -> np.ndarray:
        """``(n, 4)`` array with columns :data:`QOI_NAMES`."""
        return np.column_stack([self.u_max, self.t_max, self.u_static, self.daf])


def quantities(X, curves, t, *, base: CraneParams | None = None, acceleration=None) -> Quantities:
    """Quantities of interest of midspan displacement ``curves`` (m) of the configurations ``X``.

    Parameters
    ----------
    X : array_like, shape (n, 5)
        Inputs ``[EI, m_b, m_c, m_p, l]`` (N·m², kg/m, kg, kg, m) of each curve.
    curves : array_like, shape (n, nt)
        Midspan deflection histories, m, from ``simulate_batch`` or ``Surrogate.predict``.
    t : array_like, shape (nt,)
        Time grid, s.
    base : CraneParams, optional
        Supplies ``L`` and ``g`` (default the paper's).
    acceleration : array_like, shape (n, nt), optional
        Midspan accelerations, m/s², for ``a_max``.

    Returns
    -------
    Quantities
    """
    X = as_2d_finite("X", X, len(INPUT_NAMES))
    C = as_2d_finite("curves", curves)
    t = np.asarray(t, dtype=np.float64)
    if C.shape[0] != X.shape[0]:
        raise ValueError(f"curves has {C.shape[0]} rows but X has {X.shape[0]}; they must match")
    if t.ndim != 1 or t.size != C.shape[1]:
        raise ValueError(f"t must have shape ({C.shape[1]},) to match curves, got {t.shape}")
    k = np.argmax(C, axis=1)
    u_max = C[np.arange(C.shape[0]), k]
    u_static = static_midspan_deflection(X, base)
    a_max = None
    if acceleration is not None:
        A = as_2d_finite("acceleration", acceleration)
        if A.shape != C.shape:
            raise ValueError(f"acceleration has shape {A.shape}; it must match curves {C.shape}")
        a_max = np.max(np.abs(A), axis=1)
    return Quantities(u_max=u_max, t_max=t[k], u_static=u_static, daf=u_max / u_static, a_max=a_max)
