"""Crane parameters: the paper's mean configuration, validation, and the random-input names.

Units are SI throughout: ``EI`` in N·m², ``m_b`` in kg/m, ``m_c`` and ``m_p`` in kg, ``l`` and ``L``
in m, ``v`` in m/s, ``g`` in m/s², angles in rad, times in s.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from .._common.validation import check_finite_rows

#: Names of the five random inputs of the paper (Sec. 4.1), in the column order used everywhere.
INPUT_NAMES: tuple[str, ...] = ("EI", "m_b", "m_c", "m_p", "l")

#: Units of the five random inputs, same order as :data:`INPUT_NAMES`.
INPUT_UNITS: tuple[str, ...] = ("N·m²", "kg/m", "kg", "kg", "m")


def check_positive_inputs(X, name: str = "X") -> None:
    """Refuse a non-positive entry of crane inputs ``X`` (n, 5), columns :data:`INPUT_NAMES`: one line with the
    row, the input's name, value, unit and range (the solver's ``validate_inputs`` says it per sample)."""
    bad = np.argwhere(np.asarray(X) <= 0)
    if bad.size:
        i, j = bad[0]
        raise ValueError(f"{name} row {i}: {INPUT_NAMES[j]} = {float(X[i, j])!r} {INPUT_UNITS[j]} is invalid; allowed "
                         f"range: {INPUT_NAMES[j]} > 0 (a crane's five inputs are positive)")


def time_step(t_end: float, dt_max: float, min_steps: int = 1) -> tuple[float, int]:
    """The project's one time-step rule: ``(dt, n)``, the largest step ``dt <= dt_max`` (s) that divides a crossing
    of ``t_end = L / v`` seconds into ``n`` whole steps, with at least ``min_steps`` steps.

    ``n = max(min_steps, ceil(t_end / dt_max - 1e-9))`` and ``dt = t_end / n``: where ``dt_max`` already divides
    the crossing (the paper's 0.01 s at 0.4 m/s over 6 m) ``dt`` is ``dt_max`` itself; otherwise (0.7 m/s: 8.571 s)
    the step is a little shorter (0.00999 s, 858 steps). The ``1e-9`` keeps a crossing that is a whole number of
    steps up to rounding from gaining a step (the step then exceeds ``dt_max`` by rounding at most).
    """
    t_end, dt_max = float(t_end), float(dt_max)
    if not (math.isfinite(t_end) and t_end > 0):
        raise ValueError(f"t_end = {t_end!r} s is invalid; allowed range: a finite t_end > 0")
    if not (math.isfinite(dt_max) and dt_max > 0):
        raise ValueError(f"dt_max = {dt_max!r} s is invalid; allowed range: a finite dt_max > 0")
    n = max(int(min_steps), math.ceil(t_end / dt_max - 1e-9))
    return t_end / n, n


def check_named_inputs(X, input_names, name: str = "X") -> None:
    """The check of every row of a model's named inputs ``X`` (n, k), the same at fit and at predict: finite, and
    positive when the names are the crane's (:data:`INPUT_NAMES`: stiffness, masses and rope)."""
    check_finite_rows(name, X)
    if tuple(map(str, input_names)) == INPUT_NAMES:
        check_positive_inputs(X, name)


def _check_finite(name: str, value) -> float:
    if isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{name} = {value!r} is invalid; allowed: a finite real number, not a bool")
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise TypeError(f"{name} must be a real number, got {value!r}") from None
    if not math.isfinite(x):
        raise ValueError(f"{name} = {value!r} is not finite; it must be a finite real number")
    return x


@dataclass(frozen=True)
class CraneParams:
    """Parameters of the overhead-crane model (Trinh 2023, Sec. 2 and 4.1).

    The defaults are the paper's mean configuration. All fields are validated on construction; an
    invalid value raises :class:`ValueError` naming the field, its value and the allowed range.

    Parameters
    ----------
    EI : float
        Bending stiffness of the girder, N·m² (> 0). Paper: 4.50e4.
    m_b : float
        Distributed mass of the girder, kg/m (> 0). Paper: 163.2.
    m_c : float
        Trolley mass, kg (> 0). Paper: 97.9.
    m_p : float
        Payload mass, kg (> 0). Paper: 97.9.
    l : float
        Rope length, m (> 0). Paper: 2.
    L : float
        Girder span, m (> 0). Paper: 6.
    v : float
        Trolley speed, m/s (> 0). Paper: 0.4. The trolley moves from x = 0 to x = L.
    g : float
        Gravitational acceleration, m/s² (> 0).
    theta0, dtheta0 : float
        Initial swing angle (rad, ``|theta0| < pi/2``) and angular velocity (rad/s).
    dt : float
        Time step, s (> 0, must divide ``t_end`` into a whole number of steps). Paper: 0.01.
    n_modes : int
        Number of sine modes N of the girder (>= 1). Paper: 10.

    Notes
    -----
    The girder starts at rest and undeflected, ``q(0) = q'(0) = 0``, as in the paper.
    ``t_end = L / v`` (15 s for the defaults) and the grid has ``n_steps + 1`` samples (1501).
    """

    EI: float = 4.50e4
    m_b: float = 163.2
    m_c: float = 97.9
    m_p: float = 97.9
    l: float = 2.0
    L: float = 6.0
    v: float = 0.4
    g: float = 9.81
    theta0: float = -0.01
    dtheta0: float = 0.0
    dt: float = 0.01
    n_modes: int = 10

    def __post_init__(self):
        positive = {
            "EI": "N·m²", "m_b": "kg/m", "m_c": "kg", "m_p": "kg", "l": "m", "L": "m",
            "v": "m/s", "g": "m/s²", "dt": "s",
        }
        for name, unit in positive.items():
            x = _check_finite(name, getattr(self, name))
            if not x > 0.0:
                raise ValueError(f"{name} = {getattr(self, name)!r} {unit} is invalid; allowed range: {name} > 0")
            object.__setattr__(self, name, x)
        th0 = _check_finite("theta0", self.theta0)
        if not abs(th0) < math.pi / 2:
            raise ValueError(f"theta0 = {self.theta0!r} rad is invalid; allowed range: |theta0| < pi/2")
        object.__setattr__(self, "theta0", th0)
        object.__setattr__(self, "dtheta0", _check_finite("dtheta0", self.dtheta0))
        n = self.n_modes
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) and not (
            isinstance(n, float) and float(n).is_integer()
        ):
            raise ValueError(f"n_modes = {n!r} is invalid; allowed: an integer >= 1")
        n = int(n)
        if n < 1:
            raise ValueError(f"n_modes = {n!r} is invalid; allowed range: n_modes >= 1")
        object.__setattr__(self, "n_modes", n)
        ratio = self.t_end / self.dt
        if ratio < 1 - 1e-9:
            raise ValueError(f"dt = {self.dt!r} s is invalid; allowed range: 0 < dt <= t_end = {self.t_end!r} s")
        if abs(ratio - round(ratio)) > 1e-9 * max(1.0, ratio):
            raise ValueError(
                f"dt = {self.dt!r} s is invalid: it must divide t_end = L/v = {self.t_end!r} s into a whole "
                f"number of steps (t_end/dt = {ratio!r}); allowed: e.g. dt = {time_step(self.t_end, self.dt)[0]!r} s, "
                "the largest step below it that does (cranelib.CraneSpec picks it by this rule)"
            )

    # ----------------------------------------------------------------- derived quantities
    @property
    def t_end(self) -> float:
        """Duration of the crossing, ``L / v`` in s."""
        return self.L / self.v

    @property
    def n_steps(self) -> int:
        """Number of time steps, ``t_end / dt``."""
        return int(round(self.t_end / self.dt))

    @property
    def t(self) -> np.ndarray:
        """The time grid, shape ``(n_steps + 1,)``, in s."""
        return np.linspace(0.0, self.n_steps * self.dt, self.n_steps + 1)

    @property
    def pendulum_period(self) -> float:
        """Small-angle period of the payload on a rigid support, ``2 pi sqrt(l/g)`` in s."""
        return 2.0 * math.pi * math.sqrt(self.l / self.g)

    def natural_frequencies(self) -> np.ndarray:
        """Circular frequencies of the bare simply supported girder, rad/s, for modes 1..n_modes."""
        i = np.arange(1, self.n_modes + 1)
        return (i * math.pi / self.L) ** 2 * math.sqrt(self.EI / self.m_b)

    def inputs(self) -> np.ndarray:
        """The five random inputs of this configuration, ``[EI, m_b, m_c, m_p, l]``."""
        return np.array([getattr(self, n) for n in INPUT_NAMES], dtype=float)

    def with_inputs(self, mu) -> "CraneParams":
        """A copy with the five random inputs ``[EI, m_b, m_c, m_p, l]`` replaced (validated)."""
        mu = np.asarray(mu, dtype=float).reshape(-1)
        if mu.shape != (len(INPUT_NAMES),):
            raise ValueError(f"mu must have {len(INPUT_NAMES)} entries {INPUT_NAMES}, got shape {mu.shape}")
        return self.replace(**dict(zip(INPUT_NAMES, map(float, mu))))

    def replace(self, **changes) -> "CraneParams":
        """A validated copy with some fields changed (like :func:`dataclasses.replace`)."""
        unknown = set(changes) - {f.name for f in dataclasses.fields(self)}
        if unknown:
            raise TypeError(f"unknown CraneParams field(s): {sorted(unknown)}")
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict:
        """Plain-dict form (JSON-serialisable)."""
        return dataclasses.asdict(self)
