"""One crane specification: the mean configuration, the inputs' scatter and the time-step rule.

A user's crane reaches every chapter, command and study through :class:`CraneSpec`: built from a mapping (a
book's ``crane:`` block, the command line's options, a Python dict) with :meth:`CraneSpec.from_mapping`,
validated once on construction (one-line ``ValueError`` naming the key, its value and the allowed range), and
carrying the time step chosen for its speed by the project's one rule,
:func:`cranelib.physics.params.time_step` (the largest step not above ``dt_max`` that divides the crossing
``L / v`` into whole steps), so that any speed a user can name runs. :attr:`CraneSpec.params` is the mean
configuration the solver takes and :attr:`CraneSpec.inputs` the :class:`~cranelib.inputs.InputDistribution`
of the five random inputs every study samples from.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Mapping

from .._common.validation import as_real
from ..physics.params import CraneParams, time_step
from .distribution import SIGMA, InputDistribution

__all__ = ["CRANE_KEYS", "CRANE_UNITS", "DT_MAX", "CraneSpec"]

#: The keys of a crane mapping: the span ``L`` (m), the trolley speed ``v`` (m/s), the means of the five random
#: inputs ``EI`` (N·m²), ``m_b`` (kg/m), ``m_c``, ``m_p`` (kg), ``l`` (m), their relative scatter ``sigma``, and the
#: payload's initial swing ``theta0`` (rad) and ``dtheta0`` (rad/s).
CRANE_KEYS = ("L", "v", "EI", "m_b", "m_c", "m_p", "l", "sigma", "theta0", "dtheta0")

#: Units of :data:`CRANE_KEYS` (``""``: dimensionless), as messages and sentences write them after a value.
CRANE_UNITS = {"L": "m", "v": "m/s", "EI": "N·m²", "m_b": "kg/m", "m_c": "kg", "m_p": "kg", "l": "m", "sigma": "",
               "theta0": "rad", "dtheta0": "rad/s"}

#: The paper's time step, s: the default largest step of the time-step rule.
DT_MAX = 0.01

_PAPER = CraneParams()


@dataclass(frozen=True)
class CraneSpec:
    """A crane: its mean configuration, the scatter of its random inputs and the time step for its speed.

    Parameters
    ----------
    L, v : float
        Span, m, and trolley speed, m/s (> 0). Paper: 6 and 0.4.
    EI, m_b, m_c, m_p, l : float
        Means of the five random inputs: stiffness N·m², girder mass kg/m, trolley and payload masses kg,
        rope length m (> 0). Paper: 4.5e4, 163.2, 97.9, 97.9, 2.
    theta0, dtheta0 : float
        Initial swing, rad (``|theta0| < pi/2``), and its rate, rad/s. Paper: -0.01 and 0.
    sigma : float
        Relative standard deviation of the five inputs (0 < sigma < 1). Paper: 0.1.
    dt_max : float
        Largest time step, s (> 0). The step used, :attr:`dt`, is the largest one not above it that divides the
        crossing ``L / v`` into whole steps (:func:`cranelib.physics.params.time_step`). Paper: 0.01.
    n_modes : int
        Girder modes N (>= 1). Paper: 10.

    Attributes
    ----------
    params : CraneParams
        The mean configuration at the chosen step: what the solver takes.
    inputs : InputDistribution
        ``N(mean_i, (sigma mean_i)²)`` around :attr:`params`: what every study samples from.

    Raises
    ------
    ValueError
        One line naming the field, its value and the allowed range (checked by :class:`CraneParams` and
        :class:`InputDistribution`).
    """

    L: float = _PAPER.L
    v: float = _PAPER.v
    EI: float = _PAPER.EI
    m_b: float = _PAPER.m_b
    m_c: float = _PAPER.m_c
    m_p: float = _PAPER.m_p
    l: float = _PAPER.l
    sigma: float = SIGMA
    theta0: float = _PAPER.theta0
    dtheta0: float = _PAPER.dtheta0
    dt_max: float = DT_MAX
    n_modes: int = _PAPER.n_modes
    params: CraneParams = field(init=False, repr=False, compare=False)
    inputs: InputDistribution = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        object.__setattr__(self, "dt_max", as_real("dt_max", self.dt_max, 0.0, None, lo_open=True, unit="s"))
        physical = {k: getattr(self, k) for k in CRANE_KEYS if k != "sigma"}
        # every physical field is checked by CraneParams (its one-line errors), at the step the rule picks
        probe = CraneParams(**physical, n_modes=self.n_modes, dt=_whole_crossing(physical))
        base = probe.replace(dt=time_step(probe.t_end, self.dt_max)[0])
        for k in CRANE_KEYS:
            if k != "sigma":
                object.__setattr__(self, k, getattr(base, k))
        object.__setattr__(self, "n_modes", base.n_modes)
        object.__setattr__(self, "params", base)
        object.__setattr__(self, "inputs", InputDistribution(base, self.sigma))
        object.__setattr__(self, "sigma", self.inputs.sigma)

    # ------------------------------------------------------------------------------- construction
    @classmethod
    def from_mapping(cls, crane: Mapping | None = None, *, dt_max: float = DT_MAX, n_modes: int = _PAPER.n_modes,
                     name: str | None = "crane") -> "CraneSpec":
        """The crane of a mapping of some of :data:`CRANE_KEYS` (SI units; missing keys keep the paper's values,
        ``None`` or ``{}`` is the paper's crane), at the largest step ``dt_max`` (s) and ``n_modes`` modes.

        A key outside :data:`CRANE_KEYS` or a bad value is a one-line ``ValueError`` starting with ``name``
        (``"crane: unknown key 'vv'; allowed: L, v, ..."``)."""
        crane = dict(crane or {})
        unknown = sorted(map(str, set(crane) - set(CRANE_KEYS)))
        if unknown:
            raise ValueError(f"{name + ': ' if name else ''}unknown key {unknown[0]!r}; allowed: {', '.join(CRANE_KEYS)}")
        try:
            return cls(**crane, dt_max=dt_max, n_modes=n_modes)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"{name + ': ' if name else ''}{exc}") from None

    def replace(self, **changes) -> "CraneSpec":
        """A validated copy with some fields changed (like :func:`dataclasses.replace`)."""
        unknown = sorted(set(changes) - set(CRANE_KEYS) - {"dt_max", "n_modes"})
        if unknown:
            raise TypeError(f"unknown CraneSpec field(s): {unknown}")
        return dataclasses.replace(self, **changes)

    # ------------------------------------------------------------------------------- the time grid
    @property
    def t_end(self) -> float:
        """The crossing's duration ``L / v``, s."""
        return self.params.t_end

    @property
    def dt(self) -> float:
        """The time step the rule chose, s (``<= dt_max``, up to rounding)."""
        return self.params.dt

    @property
    def n_steps(self) -> int:
        """The number of time steps over the crossing."""
        return self.params.n_steps

    def step_text(self) -> str:
        """The chosen step in one line, e.g. ``"dt = 0.00999001 s (858 steps over L/v = 8.57143 s; the largest
        step <= 0.01 s that divides the crossing)"``."""
        return (f"dt = {self.dt:.6g} s ({self.n_steps} steps over L/v = {self.t_end:.6g} s; the largest step "
                f"<= {self.dt_max:g} s that divides the crossing)")

    # ------------------------------------------------------------------------------- records
    def block(self) -> dict:
        """The crane as a mapping of all :data:`CRANE_KEYS` (floats, SI units): :meth:`from_mapping` reads it back."""
        return {k: float(getattr(self, k)) for k in CRANE_KEYS}

    def differences(self) -> dict:
        """``{key: (value, the paper's value)}`` for each of :data:`CRANE_KEYS` that differs from the paper's crane
        (``{}`` for the paper's crane)."""
        paper = CraneSpec().block()
        return {k: (x, paper[k]) for k, x in self.block().items() if x != paper[k]}

    @property
    def is_papers(self) -> bool:
        """Whether the crane (its keys, not the step) is the paper's."""
        return not self.differences()


def _whole_crossing(physical: dict):
    """A step that always divides the crossing (the crossing itself), so that :class:`CraneParams` checks the
    other fields first; a non-number is passed on for it to refuse."""
    try:
        return float(physical["L"]) / float(physical["v"])
    except (TypeError, ValueError, ZeroDivisionError):
        return 0.01
