"""Checks of a simulation call and of its result: choices, positions, the time step against the periods,
and the physical validity of a response (the exceptions and warnings they raise live here too)."""

from __future__ import annotations

import math
import warnings

import numpy as np

__all__ = ["SimulationError", "PhysicalValidityWarning", "PhysicalValidityError", "MAX_DEFLECTION_PER_SPAN",
           "MAX_SWING_ANGLE", "VALIDITY"]

class SimulationError(RuntimeError):
    """The time integration failed (diverged, turned non-finite, or Newton did not converge).

    Attributes
    ----------
    status : int
        The kernel's status code (:data:`cranelib.physics.newmark.STATUS_MESSAGES`), 0 for a validity failure.
    time : float or None
        Time of the failure, s.
    sample : int or None
        Row of the failing configuration in a batch.
    """

    def __init__(self, message, status=0, time=None, sample=None):
        super().__init__(message)
        self.status = status
        self.time = time
        self.sample = sample

    def __reduce__(self):  # keep the attributes across processes
        return (type(self), (str(self), self.status, self.time, self.sample))


class PhysicalValidityWarning(UserWarning):
    """A response left the range the model is derived for (small deflections, taut rope)."""


class PhysicalValidityError(SimulationError):
    """A response left the range of the model and ``validity="raise"`` was asked for."""


#: Physical validity of a response (see :func:`simulate`, ``validity``). The girder is an Euler–Bernoulli
#: beam with the small-deflection curvature ``w''``: it neglects ``w'^2`` against 1. For the sine shape
#: of the first mode the largest slope is ``pi w_max / L``; at ``w_max = L/10`` it is 0.31 and the
#: neglected factor ``(1 + w'^2)^{3/2}`` is already 1.15, a 15 % error in the bending moment (and the
#: trolley's vertical path is no longer the beam's deflection curve). The paper's Monte Carlo
#: (1000 samples, seed 2023) peaks at ``|w| = 0.053 L`` (L/19), so the bound leaves it a factor 1.9.
MAX_DEFLECTION_PER_SPAN = 0.1

#: :mod:`cranelib.paper.derivation` keeps ``sin(theta)`` and ``cos(theta)`` exact, so the equations hold at any
#: angle as long as its rope, a rigid massless link of length ``l``, is in tension. At the end of a
#: swing the tension is ``m_p [(g - w_c'') cos(theta) - x_c'' sin(theta)]``: it vanishes at
#: ``|theta| = pi/2`` (where the kernel stops with a :class:`SimulationError`) and at ``pi/3`` it is
#: already down to half the payload's weight, so a vertical girder acceleration of ``g/2`` at the trolley
#: or a trolley acceleration of ``0.58 g`` would slacken the rope, which the model cannot represent.
#: The paper's Monte Carlo peaks at ``|theta| = 0.011`` rad.
MAX_SWING_ANGLE = math.pi / 3

VALIDITY = ("warn", "raise", "ignore")

MODELS = {"moving_mass": 1.0, "moving_force": 0.0}

#: Time-step resolution checks (steps per fundamental period): refuse below, warn below.
MIN_STEPS_PER_PERIOD = 4
WARN_STEPS_PER_PERIOD = 8


def _check_positions(xs, L):
    if not np.all(np.isfinite(xs)) or xs.min() < 0 or xs.max() > L:
        raise ValueError(f"x = {xs.tolist()!r} m is invalid; allowed range: 0 <= x <= L = {L!r} m")


def _check_choice(name, value, allowed):
    if not isinstance(value, str) or value not in allowed:
        raise ValueError(f"{name} = {value!r} is invalid; allowed: {sorted(allowed)}")


def _check_flag(name, value):
    if not isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{name} = {value!r} is invalid; allowed: True or False")
    return bool(value)


def _periods(EI, m_b, L, l, g):
    """Fundamental girder period and pendulum period, s."""
    return 2 * math.pi / ((math.pi / L) ** 2 * math.sqrt(EI / m_b)), 2 * math.pi * math.sqrt(l / g)


def _check_resolution(dt, EI, m_b, L, l, g, check_dt=True):
    """Refuse a time step that cannot resolve the dynamics; warn when it resolves them only coarsely.

    The average-acceleration rule is unconditionally stable, so a huge ``dt`` does not blow up: it gives
    a smooth but wrong answer. We therefore require at least ``MIN_STEPS_PER_PERIOD`` steps per
    fundamental period of the bare girder, ``T1 = 2 pi / ((pi/L)^2 sqrt(EI/m_b))``, and per pendulum
    period ``2 pi sqrt(l/g)`` (``check_dt=False`` lifts this, e.g. for a deliberately rigid girder), and
    warn below ``WARN_STEPS_PER_PERIOD``.
    """
    T1, Tp = _periods(EI, m_b, L, l, g)
    T = min(T1, Tp)
    which = "fundamental girder period" if T1 <= Tp else "pendulum period"
    if check_dt and dt > T / MIN_STEPS_PER_PERIOD:
        raise ValueError(
            f"dt = {dt!r} s is invalid: the {which} is {T:.4g} s, and the time step must resolve it with at "
            f"least {MIN_STEPS_PER_PERIOD} steps (allowed range: 0 < dt <= {T / MIN_STEPS_PER_PERIOD:.4g} s). "
            f"Newmark's average-acceleration rule does not blow up for large dt; it silently returns a wrong "
            f"response, which is why this is refused (pass check_dt=False to override)."
        )
    if check_dt and dt > T / WARN_STEPS_PER_PERIOD:
        warnings.warn(
            f"dt = {dt!r} s gives fewer than {WARN_STEPS_PER_PERIOD} steps per {which} ({T:.4g} s): the "
            f"response will be inaccurate",
            stacklevel=3,
        )


def _check_options(validity, check_dt):
    _check_choice("validity", validity, VALIDITY)
    return _check_flag("check_dt", check_dt)


def _validity_problems(w, th, L, x, batch=False):
    """Messages for responses beyond :data:`MAX_DEFLECTION_PER_SPAN` or :data:`MAX_SWING_ANGLE`.

    ``w, th``: ``(nt,)`` for one configuration or ``(ns, nt)`` for a batch.
    """
    w2, th2 = np.atleast_2d(w), np.atleast_2d(th)
    wpk = np.maximum(w2.max(axis=1), -w2.min(axis=1))  # peak |.| per row without a temporary array
    thpk = np.maximum(th2.max(axis=1), -th2.min(axis=1))
    return _peak_problems(wpk, thpk, L, x, batch)


def _peak_problems(wpk, thpk, L, x, batch=False):
    """:func:`_validity_problems` from the peaks ``|w|`` and ``|theta|`` per row, ``(ns,)`` each."""
    out = []
    ns = wpk.shape[0]
    wb = MAX_DEFLECTION_PER_SPAN * L
    checks = (
        (wpk, wb, f"peak |deflection| at x = {x:.6g} m", "m",
         f"the small-deflection bound L/{1 / MAX_DEFLECTION_PER_SPAN:g} = {wb:.6g} m of the Euler-Bernoulli girder",
         lambda v: (f" = L/{L / v:.3g}" if v <= L else f" = {v / L:.3g} L") if v > 0 else ""),
        (thpk, MAX_SWING_ANGLE, "peak |swing angle|", "rad",
         f"the bound pi/3 = {MAX_SWING_ANGLE:.4g} rad of the taut-rope (rigid link) payload model",
         lambda v: f" ({math.degrees(v):.3g} deg)"),
    )
    for pk, bound, what, unit, bound_s, extra in checks:
        bad = np.flatnonzero(~(pk <= bound))  # NaN counts as beyond
        if not bad.size:
            continue
        i, j = int(bad[0]), int(bad[np.argmax(pk[bad])])
        if not batch:
            out.append(f"{what} is {pk[i]:.6g} {unit}{extra(pk[i])}, beyond {bound_s}")
        else:
            out.append(f"{what} exceeds {bound_s} in {bad.size} of {ns} samples (first: sample {i}, "
                       f"{pk[i]:.6g} {unit}{extra(pk[i])}; largest: sample {j}, {pk[j]:.6g} {unit})")
    return out


def _check_validity(w, th, L, x, validity, batch=False, peaks=None):
    """Warn or raise (``validity``) for a response outside the model's range: from the curves ``w, th``, or
    from ``peaks = (|w| max, |theta| max)`` per row when given (then ``w, th`` are not read)."""
    if validity == "ignore":
        return
    problems = _validity_problems(w, th, L, x, batch) if peaks is None else _peak_problems(*peaks, L, x, batch)
    if not problems:
        return
    msg = ("; ".join(problems) + ": the response is outside the range the model is derived for "
           "(validity='ignore' silences this check, validity='raise' makes it an error)")
    if validity == "raise":
        raise PhysicalValidityError(msg)
    warnings.warn(msg, PhysicalValidityWarning, stacklevel=3)
