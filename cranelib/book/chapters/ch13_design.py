"""Chapter 13 (designing the girder): the words chosen from the numbers of :func:`cranelib.studies.design.design`,
its peer and its checks, each with its threshold (tested on both sides in ``tests/test_design_wording.py``)."""

from __future__ import annotations

import math

__all__ = ["cost_wording", "time_wording", "accuracy_wording", "certified_wording", "curve_wording",
           "inertia_wording", "verdict"]


def cost_wording(n_surrogate: int, n_peer: int) -> str:
    """``"7.5 times fewer direct runs than"`` when the peer needs at least 1.5 times the surrogate route's runs,
    ``"2.0 times more direct runs than"`` when the route needs at least 1.5 times the peer's, else
    ``"about as many direct runs as"``."""
    if n_surrogate <= 0 or n_peer <= 0:
        return "an unmeasured number of direct runs against"
    r = n_peer / n_surrogate
    if r >= 1.5:
        return f"{r:.1f} times fewer direct runs than"
    if r <= 1 / 1.5:
        return f"{1 / r:.1f} times more direct runs than"
    return "about as many direct runs as"


def time_wording(t_surrogate: float, t_peer: float) -> str:
    """``"less wall time than"`` (below 0.8 times the peer's), ``"more wall time than"`` (above 1.25 times), else
    ``"about the wall time of"``."""
    if t_surrogate < 0.8 * t_peer:
        return "less wall time than"
    if t_surrogate > 1.25 * t_peer:
        return "more wall time than"
    return "about the wall time of"


def accuracy_wording(max_rel_error: float) -> str:
    """``"within 1 %"``, ``"within 5 %"`` or ``"off by up to 12 %"`` (the largest relative error), ``"not measured"``
    for NaN."""
    if not math.isfinite(max_rel_error):
        return "not measured"
    for bound in (0.01, 0.05):
        if max_rel_error <= bound:
            return f"within {100 * bound:g} %"
    return f"off by up to {100 * max_rel_error:.0f} %"


def certified_wording(n_certified: int, n: int) -> str:
    """``"every one of the 8 designs is certified"`` or ``"6 of the 8 designs are certified"``."""
    if n_certified == n:
        return f"every one of the {n} designs is certified" if n > 1 else "the design is certified"
    return f"{n_certified} of the {n} designs {'is' if n_certified == 1 else 'are'} certified"


def curve_wording(mass_first: float, mass_last: float) -> str:
    """``"is nearly flat"`` when the mass at the fastest speed is within 2 % of that at the slowest, else
    ``"rises by 6 %"`` (or ``"falls by ..."``)."""
    r = mass_last / mass_first - 1
    if abs(r) < 0.02:
        return "is nearly flat"
    return f"{'rises' if r > 0 else 'falls'} by {100 * abs(r):.0f} %"


def inertia_wording(daf_mass: float, daf_force: float) -> str:
    """The trolley's and payload's inertia and swing against a moving force: ``"changes it by less than 1 %"``
    within 1 %, else ``"adds 4 % to it"`` / ``"takes 4 % off it"``."""
    r = daf_mass / daf_force - 1
    if abs(r) < 0.01:
        return "changes it by less than 1 %"
    return f"adds {100 * r:.0f} % to it" if r > 0 else f"takes {100 * -r:.0f} % off it"


def verdict(n_certified: int, n: int, cost: str, mass_first: float, mass_last: float, v_first: float,
            v_last: float, time_words: str | None = None) -> str:
    """The "In short" verdict: the certificates, the mass from the slowest to the fastest speed, the cost in direct
    runs and (``time_words`` of :func:`time_wording`) in wall time."""
    c = certified_wording(n_certified, n)
    t = f" and {time_words} it" if time_words else ""
    return (f"{c[0].upper() + c[1:]} by direct simulation; the lightest girder goes from "
            f"{mass_first:.0f} kg/m at {v_first:g} m/s to {mass_last:.0f} kg/m at {v_last:g} m/s, and the surrogate "
            f"route took {cost} bisection on the solver{t}.")
