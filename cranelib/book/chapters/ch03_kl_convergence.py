"""Chapter 3 (KL convergence): the sentences chosen from the truncation orders (ours, the paper's, those of
the variants), tested on both sides in ``tests/book/test_wording.py``."""

from __future__ import annotations

import math

from ...kl.expansion import KLExpansion, truncation_orders
from ..glue import glue_all, glue_text

__all__ = ["orders_text", "order_word", "printed_verdict", "variants_note", "orders_verdict", "verdict", "orders_change",
           "err_change", "ERR_STEADY", "glue_half_estimates"]

#: ``err_change`` calls a relative change of Err(p) within this fraction "about the same".
ERR_STEADY = 0.1


def orders_text(orders) -> str:
    """``"3, 5, unreachable"``: truncation orders, ``None`` (no order reaches the tolerance) as "unreachable"."""
    return ", ".join("unreachable" if o is None else str(o) for o in orders)


def order_word(o) -> str:
    """A truncation order as the tables print it: ``"unreachable"`` for ``None`` (no order reaches the tolerance)."""
    return "unreachable" if o is None else str(o)


def printed_verdict(printed_orders, paper_orders) -> str:
    """Whether the orders of the curves of the printed Eq. 5 are the paper's."""
    return ("reproduce the paper's orders: the misprints would explain them" if printed_orders == paper_orders
            else "do not reproduce the paper's orders either, so what produced them is not found here")


def variants_note(variants: dict, orders) -> str:
    """Whether the variants of our computation (``{name: orders}``; the printed equations' left out) change our orders."""
    ours = {k: v for k, v in variants.items() if "printed" not in k}
    if all(v == orders for v in ours.values()):
        return ("show that neither the discretization of the eigenproblem (quadrature weights or the plain "
                "covariance matrix) nor the time-integration scheme changes them: on these curves they are set by "
                "the response, not by the numerics")
    return "show how much the discretization of the eigenproblem and the time-integration scheme change them"


def orders_verdict(orders, paper_orders) -> str:
    """Our smallest orders against the paper's: "agree with", "are smaller than" or "differ from" the paper's."""
    if all(o == q for o, q in zip(orders, paper_orders)):
        return "agree with the paper's"
    if all(o is not None and q is not None and o < q for o, q in zip(orders, paper_orders)):
        return "are smaller than the paper's"
    return "differ from the paper's"


def verdict(kl, tolerances, orders, paper_orders) -> str:
    """The "In short" verdict: whether ``Err(p) <`` tolerance holds at each of the paper's orders (on ``kl``), and
    the smallest orders that suffice on its ``kl.n_samples`` curves (estimates, chapter 12 follows them)."""
    return ("Err(p) < tolerance at the paper's orders: "
            + ", ".join(f"p = {q}: {'holds' if q is not None and q <= kl.rank and kl.err(q) < tol else 'does not hold'}"
                        for tol, q in zip(tolerances, paper_orders) if q is not None)
            + f"; the smallest orders that suffice on these {kl.n_samples} curves are "
            + ", ".join("–" if o is None else str(o) for o in orders)
            + " (the paper names " + ", ".join(str(q) for q in paper_orders if q is not None)
            + "; chapter 12 shows how they move with the number of curves).")


def _order_key(o) -> float:
    return math.inf if o is None else float(o)


def orders_change(before, after) -> str:
    """How truncation orders move from ``before`` to ``after`` (same tolerances; ``None`` unreachable, above
    any order): ``"rise"`` (none lower, one higher), ``"fall"``, ``"stay the same"`` or ``"move both ways"``."""
    pairs = [(_order_key(a), _order_key(b)) for a, b in zip(before, after, strict=True)]
    up, down = any(b > a for a, b in pairs), any(b < a for a, b in pairs)
    if up and down:
        return "move both ways"
    return "rise" if up else "fall" if down else "stay the same"


def err_change(before: float, after: float) -> str:
    """How ``Err(p)`` moves from ``before`` to ``after``: ``"stays within 10%"`` (:data:`ERR_STEADY`) or
    ``"rises"``/``"falls"`` ``"by a factor of X"`` (two significant figures of the ratio)."""
    before, after = float(before), float(after)
    if not (math.isfinite(before) and math.isfinite(after)) or before < 0 or after < 0:
        raise ValueError(f"Err(p) = {before!r} -> {after!r} is invalid; allowed: finite values >= 0")
    if abs(after - before) <= ERR_STEADY * max(before, after):
        return f"stays within {ERR_STEADY:.0%}"
    if before == 0 or after == 0:
        return "rises from zero" if before == 0 else "falls to zero"
    ratio = after / before
    return f"rises by a factor of {ratio:.2g}" if ratio > 1 else f"falls by a factor of {1 / ratio:.2g}"


def glue_half_estimates(curves, t, tolerances, kl, orders, n_samples: int) -> None:
    """Glue how the estimates move from the first half of the ``curves`` (m, on the times ``t``, s) to all of them:
    Err(p) at the shown order and the truncation orders at ``tolerances`` (``kl``, ``orders``: those of all)."""
    n_part, p_shown = max(2, n_samples // 2), min(10, kl.rank)
    part = KLExpansion.fit(curves[:n_part], t)
    part_orders = truncation_orders(part, tolerances)
    glue_all(n_part=n_part, p_shown=p_shown)
    glue_text("part_err_move", err_change(part.err(min(p_shown, part.rank)), kl.err(p_shown)))
    glue_text("part_orders_move", orders_change(part_orders, orders))
    glue_text("part_orders", orders_text(part_orders))
    glue_text("all_orders", orders_text(orders))
