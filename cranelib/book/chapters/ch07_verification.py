"""Chapter 7 (verification): the sentences on the observed convergence orders, chosen from the regimes of
:func:`cranelib.paper.verification.order_regimes` (tested on both sides in ``tests/book/test_wording.py``), and
the table of the local orders."""

from __future__ import annotations

import numpy as np

from ..glue import fmt_sci, table
from ..wording import ORDER_TOLERANCE

__all__ = ["regimes_phrase", "scheme_phrase", "verdict_text", "round_off_phrase", "static_vibration_phrase", "local_order_table"]

_NAMES = {1.0: "first", 2.0: "second", 3.0: "third", 4.0: "fourth"}


def _order_words(order: float, expected: float) -> str:
    if abs(order - expected) <= ORDER_TOLERANCE:
        return f"{_NAMES.get(float(expected), f'{expected:g}th')} order ({order:.2f})"
    return f"an observed order of {order:.2f}"


def _pairs(n: int) -> str:
    return "one pair of steps only" if n == 1 else f"{n} pairs of steps"


def regimes_phrase(regimes, expected: float = 2.0) -> str:
    """How an error sequence converges, from its regimes (``OrderFit`` records, coarsest first): one regime
    ("keeps the second order (2.00) over every step, Δt = 0.04 to 0.0025 s") or several, each with its
    least-squares order and its range of time steps."""
    if not regimes:
        return "has no error above round-off to fit an order to"
    if len(regimes) == 1:
        r = regimes[0]
        head = ("keeps the " + _order_words(r.order, expected) if abs(r.order - expected) <= ORDER_TOLERANCE
                else f"shows {_order_words(r.order, expected)} (not {expected:g})")
        return f"{head} over every step, Δt = {r.dt_max:g} to {r.dt_min:g} s ({_pairs(r.n_pairs)})"
    first, *rest = regimes
    parts = [f"has {_order_words(first.order, expected)} from Δt = {first.dt_max:g} to {first.dt_min:g} s "
             f"({_pairs(first.n_pairs)})"]
    for r in rest:
        change = ("falls to" if r.order < first.order else "rises to")
        parts.append(f"then {change} {_order_words(r.order, expected)} from {r.dt_max:g} to {r.dt_min:g} s "
                     f"({_pairs(r.n_pairs)})")
    return ", ".join(parts)


def scheme_phrase(displacement, swing, expected: float = 2.0) -> str:
    """One scheme's convergence in both quantities (regimes of each): said once when both are a single
    regime of the expected order over the same steps, else quantity by quantity."""
    if (len(displacement) == len(swing) == 1 and displacement[0].dt_min == swing[0].dt_min
            and displacement[0].dt_max == swing[0].dt_max
            and all(abs(r[0].order - expected) <= ORDER_TOLERANCE for r in (displacement, swing))):
        d, s = displacement[0], swing[0]
        return (f"keeps the {_NAMES.get(float(expected), f'{expected:g}th')} order over every step, Δt = {d.dt_max:g} "
                f"to {d.dt_min:g} s ({_pairs(d.n_pairs)}): {d.order:.2f} for the displacement, {s.order:.2f} for "
                "the swing angle")
    return (f"{regimes_phrase(displacement, expected)} for the displacement, and for the swing angle it "
            f"{regimes_phrase(swing, expected)}")


def verdict_text(implicit_regimes, paper_regimes, expected: float = 2.0) -> str:
    """The chapter's verdict: how both schemes converge in the displacement."""
    return (f"The implicit scheme {regimes_phrase(implicit_regimes, expected)} for the displacement; the paper's "
            f"scheme {regimes_phrase(paper_regimes, expected)}; the closed-form checks below state their own errors.")


def round_off_phrase(errors: dict, floor: float) -> str:
    """How many of the errors (``{label: array}``) lie at or below the round-off ``floor`` and were left out."""
    n = int(sum(np.sum(np.asarray(e, dtype=float) <= floor) for e in errors.values()))
    return "none is here" if n == 0 else f"{n} {'is' if n == 1 else 'are'} here"


def static_vibration_phrase(vibration: float, static: float, hz: float, bare_hz: float) -> str:
    """The free vibration on the slow crossing: its largest amplitude (m) against the static deflection
    (m), its strongest frequency and the bare girder's first natural frequency (Hz)."""
    where = ("below" if hz < bare_hz else "at or above")
    return (f"at most {vibration * 1e3:.2g} mm ({fmt_sci(vibration / static)} of the static deflection), strongest at "
            f"{hz:.2g} Hz, {where} the bare girder's first natural frequency ({bare_hz:.2g} Hz)")


def local_order_table(dt, errors: dict) -> str:
    """Markdown: the local order ``log(e_k/e_k+1) / log(dt_k/dt_k+1)`` of every pair of successive steps,
    one row per error sequence (``{label: errors}``)."""
    dt = np.asarray(dt, dtype=float)
    heads = [f"{a:g} → {b:g}" for a, b in zip(dt[:-1], dt[1:])]
    rows = []
    for label, e in errors.items():
        e = np.asarray(e, dtype=float)
        q = np.log(e[:-1] / e[1:]) / np.log(dt[:-1] / dt[1:])
        rows.append([label] + [f"{v:.2f}" for v in q])
    return table(["Δt pair (s)"] + heads, rows, ["l"] + ["r"] * len(heads))
