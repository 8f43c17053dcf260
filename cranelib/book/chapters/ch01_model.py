"""Chapter 1 (the model): the displayed formulas of the symbolic derivation, broken into lines that fit a page.

A display formula of MathJax 2 is not broken inside an ``aligned`` environment, so every long formula is laid out
here, one whole piece (a term, a matrix entry) per line or several short ones: each line is packed up to
:data:`LINE_BUDGET` characters of sympy's 2-D print (about 8.5 px a character at the book's math size), which
fits the text column of a 390 px phone (358 px) with the left-hand side beside it; at 1400 px nothing is cut.
Every display is checked against the derivation it shows (a layout that changed the expression raises).
"""

from __future__ import annotations

from ..glue import derivation_latex as _latex
from ..glue import fmt_sci

__all__ = ["LINE_BUDGET", "derivation_width", "pack_lines", "kinetic_energy_display", "mass_matrix_display",
           "payload_equation_display", "differs"]

#: Width of one line of a display (characters of sympy's 2-D print, see :func:`derivation_width`).
LINE_BUDGET = 26


def derivation_latex(d, expr) -> str:
    """:func:`cranelib.book.glue.derivation_latex` with folded function brackets (``\\sin \\theta``): narrower."""
    return _latex(d, expr, fold_func_brackets=True)


def derivation_width(d, expr) -> int:
    """Width of ``expr`` (a sympy expression of the derivation ``d``) in characters of sympy's 2-D print, with
    one-character coordinate names: a proxy of its rendered width (fractions count once, not twice)."""
    import sympy as sp

    t = d.t
    names = ["θ"] + [f"q{i}" for i in range(1, d.n_modes + 1)] + ["x"]
    subs = {}
    for c, name in zip(list(d.coords) + [d.x_c], names):
        subs[c.diff(t, 2)] = sp.Symbol(name + "\u0308")   # combining diaeresis: one column, as printed
        subs[c.diff(t)] = sp.Symbol(name + "\u0307")
    expr = expr.subs(subs).subs({c: sp.Symbol(n) for c, n in zip(list(d.coords) + [d.x_c], names)})
    lines = sp.pretty(expr, use_unicode=True).splitlines()
    return max(len(ln.replace("\u0308", "").replace("\u0307", "")) for ln in lines)


def pack_lines(parts, widths, budget: int = LINE_BUDGET) -> list:
    """Group ``parts`` (LaTeX of summands) into lines of at most ``budget`` total width (``widths``, one per
    part); a part wider than the budget gets a line of its own. Returns the lines, each ``" + "``-joined."""
    if len(parts) != len(widths):
        raise ValueError(f"parts and widths differ in length ({len(parts)} != {len(widths)})")
    lines, cur, w = [], [], 0
    for part, width in zip(parts, widths):
        if cur and w + width > budget:
            lines.append(cur)
            cur, w = [], 0
        cur.append(part)
        w += width
    if cur:
        lines.append(cur)
    return [" + ".join(ln).replace("+ -", "- ") for ln in lines]


def _aligned(rows) -> str:
    """``rows``: (lhs, [line, ...]) pairs -> one ``aligned`` display, every row aligned on its "="."""
    out = []
    for lhs, lines in rows:
        out.append(f"{lhs} &= {lines[0]}")
        out += [f"&\\quad {'' if ln.lstrip().startswith('-') else '+ '}{ln}" for ln in lines[1:]]
    return "$$\n\\begin{aligned}\n" + " \\\\\n".join(out) + "\n\\end{aligned}\n$$"


def _sum_lines(d, terms, budget):
    show = [derivation_latex(d, a) for a in terms]
    return pack_lines(show, [derivation_width(d, a) for a in terms], budget)


def _check(shown, expr, what):
    import sympy as sp

    if sp.simplify(sp.expand(shown - expr)) != 0:
        raise RuntimeError(f"the display of {what} does not equal the derivation (a layout bug)")


def kinetic_energy_display(d, budget: int = LINE_BUDGET) -> str:
    """The kinetic energy of the derivation ``d`` (paper Eq. 2 for ``N`` modes) as an aligned display:
    the trolley's vertical velocity ``u_c'`` spelled out, then ``T`` a body a line in terms of it."""
    import sympy as sp

    S, t, th, q, xc = d.symbols, d.t, d.coords[0], d.coords[1:], d.x_c
    phi = [sp.sin((i + 1) * sp.pi * xc / S["L"]) for i in range(d.n_modes)]
    udot = sp.expand(sp.diff(sum(f * qi for f, qi in zip(phi, q)), t))
    U = sp.Symbol(r"\dot u_c")
    dth, dx = th.diff(t), xc.diff(t)
    bodies = [S["m_b"] * S["L"] / 4 * sum(qi.diff(t) ** 2 for qi in q),
              S["m_c"] / 2 * (dx ** 2 + U ** 2),
              S["m_p"] / 2 * (S["l"] * dth * sp.cos(th) + dx) ** 2,
              S["m_p"] / 2 * (U - S["l"] * dth * sp.sin(th)) ** 2]
    _check(sum(bodies).subs(U, udot), d.T, "T")
    u_terms = sp.Add.make_args(udot)
    return _aligned([(r"\dot u_c", _sum_lines(d, u_terms, budget)),
                     ("T", [derivation_latex(d, b) for b in bodies])])


def mass_matrix_display(d, budget: int = LINE_BUDGET) -> str:
    """The entries ``M_ij`` (``i <= j``; ``M`` is symmetric) of the derivation's mass matrix, an entry a line
    (an entry wider than ``budget`` continues on the next line, term by term)."""
    import sympy as sp

    M = sp.simplify(d.mass_matrix)
    if sp.simplify(M - M.T) != sp.zeros(*M.shape):
        raise RuntimeError("the mass matrix of the derivation is not symmetric")
    names = [r"\theta"] + [f"q_{{{i}}}" for i in range(1, d.n_modes + 1)]
    rows = []
    for i in range(M.shape[0]):
        for j in range(i, M.shape[1]):
            e = M[i, j]
            sines = [a for a in e.atoms(sp.Pow) if isinstance(a.base, sp.sin)]
            e = sp.collect(sp.expand(e), sines) if sines else e   # m_c sin² + m_p sin² -> (m_c + m_p) sin²
            _check(e, M[i, j], f"M[{i}, {j}]")
            rows.append((f"M_{{{names[i]} {names[j]}}}", _sum_lines(d, sp.Add.make_args(e), budget)))
    return _aligned(rows)


def payload_equation_display(d, budget: int = LINE_BUDGET) -> str:
    """The payload's equation (the first Lagrange residual divided by ``m_p l``, with ``sin² + cos² = 1``)
    term by term, packed into lines."""
    import sympy as sp

    th = d.coords[0]
    e = sp.expand(d.equations[0] / d.symbols["m_p"] / d.symbols["l"])
    e = sp.collect(sp.expand(e.subs(sp.sin(th) ** 2, 1 - sp.cos(th) ** 2)), [th.diff(d.t, 2)])
    _check(e, d.equations[0] / d.symbols["m_p"] / d.symbols["l"], "the payload equation")
    lines = _sum_lines(d, sp.Add.make_args(e), budget)
    lines[-1] += " = 0"
    return _aligned([(r"\tfrac{1}{m_p l}\,\mathcal{E}_\theta", lines)])


def differs(r) -> str:
    """The column a reader needs first for a row ``r`` of the Eq. 5 check (:func:`cranelib.paper.errata`): does the
    printed block agree, and if not, what differs (and by how much)."""
    if not r.misprinted:
        return "agrees" + (f" ({r.note})" if r.note else "")
    return f"**differs**: {r.note} (by {fmt_sci(r.err_printed)})" if r.note else f"**differs** (by {fmt_sci(r.err_printed)})"
