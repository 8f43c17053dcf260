"""Chapter 3 (KL convergence): the sentences chosen from the truncation orders (ours, the paper's, those of
the variants), tested on both sides in ``tests/test_wording.py``."""

from __future__ import annotations

__all__ = ["orders_text", "printed_verdict", "variants_note", "orders_verdict", "verdict"]


def orders_text(orders) -> str:
    """``"3, 5, unreachable"``: truncation orders, ``None`` (no order reaches the tolerance) as "unreachable"."""
    return ", ".join("unreachable" if o is None else str(o) for o in orders)


def printed_verdict(printed_orders, paper_orders) -> str:
    """Whether the orders of the curves of the printed Eq. 5 are the paper's."""
    return ("reproduce the paper's orders: the misprints would explain them" if printed_orders == paper_orders
            else "do not reproduce the paper's orders either, so what produced them is not found here")


def variants_note(variants: dict, orders) -> str:
    """Whether the variants of our computation (``{name: orders}``; the printed equations' left out) change our orders."""
    ours = {k: v for k, v in variants.items() if "printed" not in k}
    if all(v == orders for v in ours.values()):
        return ("show that neither the discretization of the eigenproblem (quadrature weights or the plain "
                "covariance matrix) nor the time-integration scheme changes them: they are a property of the response itself")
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
    the smallest orders that suffice here."""
    return ("Err(p) < tolerance at the paper's orders: "
            + ", ".join(f"p = {q}: {'holds' if q is not None and q <= kl.rank and kl.err(q) < tol else 'does not hold'}"
                        for tol, q in zip(tolerances, paper_orders) if q is not None)
            + "; the smallest orders that suffice here are " + ", ".join("–" if o is None else str(o) for o in orders)
            + " (the paper names " + ", ".join(str(q) for q in paper_orders if q is not None) + ").")
