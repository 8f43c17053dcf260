"""The explorer page (``book/explorer.ipynb``): the surrogates and the solver in the page, their inputs table, the
corner check and the verdict.

The page element is a ``<div class="crane-explorer">`` that ``book/_static/crane-explorer.js`` fills in, and the
document (:func:`page_json`: the surrogates of :func:`cranelib.surrogate.browser.browser_model` and the crane of
:func:`cranelib.surrogate.browser.solver_model`) in a ``<script type="application/json">`` beside it: the page needs
no kernel, no server and no file of its own. :func:`standalone_html` writes the same element into a page of its own
(the tests and ``benchmarks/bench_explorer.py`` load it in headless Chromium).
"""

from __future__ import annotations

import html
import json
from pathlib import Path

import numpy as np

from ...physics import INPUT_NAMES, quantities, simulate_batch
from ...studies.tails import VARIANTS
from ..glue import fmt_sci, table

__all__ = ["FORMAT", "VERSION", "AGREE", "ENSEMBLE_VARIANT", "widget_html", "page_json", "standalone_html",
           "static_ensemble", "corners", "corner_check", "inputs_table", "agreement", "verdict"]

#: ``format`` and ``version`` of the page's document.
FORMAT, VERSION = "cranelib-explorer", 1
#: Relative agreement (max |difference| / max |curve|) the page's curve must reach with ``Surrogate.predict``.
TOLERANCE = 1e-9
#: A surrogate's u_max within this share of the solver's "agrees" (the page's ``AGREE``, crane-explorer.js).
AGREE = 0.01
#: The tail-right surrogate of chapter 11 (``cranelib.studies.tails.VARIANTS``) that the page runs beside chapter 5's.
ENSEMBLE_VARIANT = "static-ens5"
STATIC = Path(__file__).resolve().parents[3] / "book" / "_static"


def widget_html(doc_json: str, element_id: str = "crane-explorer") -> str:
    """The HTML the explorer script mounts on: the element and the document, the JSON made safe inside a
    ``<script>`` element (``<``, ``>`` and ``&`` escaped as JSON ``\\u`` sequences)."""
    json.loads(doc_json)  # a malformed document fails here, not in the reader's browser
    safe = doc_json.replace("<", "\\u003c").replace(">", "\\u003e").replace("&", "\\u0026")
    eid = html.escape(element_id, quote=True)
    return (f'<div class="crane-explorer" id="{eid}" data-model="{eid}-model">'
            "<noscript>The explorer needs JavaScript (it runs in the page, nothing is sent anywhere).</noscript>"
            f'</div>\n<script type="application/json" id="{eid}-model">{safe}</script>')


def page_json(models, base, **meta) -> str:
    """The page's document: ``models`` (pairs ``(label, Surrogate or Ensemble)``, the first one's inputs and
    training ranges are the page's fields) beside the solver of the crane ``base`` (a
    :class:`~cranelib.CraneParams`: span, speed, time step, modes, g, initial swing).

    ``meta``: ``input_units``, ``defaults``, ``curve_unit`` of :func:`~cranelib.surrogate.browser.browser_model`.
    Every model must predict on the solver's time grid ``base.t`` (else ValueError: the page compares them point
    by point).
    """
    from ...surrogate import browser

    docs = []
    for label, model in models:
        t = np.asarray(model.t, dtype=np.float64)
        if t.shape != base.t.shape or not np.array_equal(t, base.t):
            raise ValueError(f"model {label!r} predicts on {t.size} time points, not on the solver's grid "
                             f"(t = 0 to {base.t_end:g} s in steps of dt = {base.dt!r} s, {base.t.size} points)")
        docs.append({"label": str(label), "model": browser.browser_model(model, **meta)})
    if not docs:
        raise ValueError("models is empty; allowed: one or more (label, surrogate) pairs")
    doc = {"format": FORMAT, "version": VERSION, "solver": browser.solver_model(base), "surrogates": docs}
    return json.dumps(doc, separators=(",", ":"), allow_nan=False, ensure_ascii=False)


def standalone_html(doc_json: str, static_dir=None, title: str = "cranelib explorer") -> str:
    """A page of its own holding the explorer: the book's script and style sheet inlined (``static_dir``, default
    the repository's ``book/_static``), then :func:`widget_html`."""
    d = Path(static_dir) if static_dir else STATIC
    css = (d / "crane-explorer.css").read_text()
    js = (d / "crane-explorer.js").read_text()
    return (f'<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
            f'<meta name="viewport" content="width=device-width, initial-scale=1"><title>{html.escape(title)}</title>'
            f"<style>{css}</style></head><body><main style=\"max-width:46rem;margin:0 auto;padding:0 0.6rem\">"
            f"{widget_html(doc_json)}</main><script>{js}</script></body></html>\n")


def static_ensemble(R, train_idx, base, seed: int, variant: str = ENSEMBLE_VARIANT):
    """Chapter 11's tail-right surrogate (``variant`` of :data:`cranelib.studies.tails.VARIANTS`: the curves divided
    by their static deflection, an ensemble with a band calibrated on a tenth of the rows) fitted on the rows
    ``train_idx`` of the Monte Carlo ``R`` (chapter 5's training rows: the same training box), on the crane
    ``base`` (its ``L`` and ``g`` scale the static target)."""
    from ...surrogate import Ensemble, StaticTarget

    v = VARIANTS[variant]
    if v.features != "raw" or v.n_members < 2 or v.target != "static":
        raise ValueError(f"variant = {variant!r} is invalid; allowed: a static-target ensemble on the raw inputs")
    return Ensemble.fit(R.X[train_idx], R.displacement[train_idx], R.t, v.p, n_members=v.n_members,
                        calibration=v.calibration, seed=seed, regressor=v.regressor,
                        regressor_options=dict(v.regressor_options), kl={"target": StaticTarget(base)},
                        input_names=INPUT_NAMES)


def corners(domain) -> np.ndarray:
    """The ``2^n`` corners of the box ``domain = (lo, hi)`` (input ``j`` at ``hi`` where bit ``j`` of the row is set)."""
    lo, hi = (np.asarray(a, dtype=np.float64) for a in domain)
    n = lo.size
    return np.array([[hi[j] if (c >> j) & 1 else lo[j] for j in range(n)] for c in range(1 << n)])


def corner_check(models, base, domain, scheme: str = "implicit") -> list[dict]:
    """Each model's peak against the solver's at the corners of ``domain``: per model ``label``, ``worst`` (the most
    negative relative difference ``(u_sur - u_sol) / u_sol``, the unsafe side), ``x`` (the corner), ``u`` and
    ``u_solver`` (m) there, and ``largest`` (the largest ``|difference|``)."""
    X = corners(domain)
    R = simulate_batch(X, base=base, scheme=scheme, outputs=("displacement",))
    u0 = quantities(X, R.displacement, R.t, base=base).u_max
    out = []
    for label, model in models:
        u = quantities(X, model.predict(X, warn=False), R.t, base=base).u_max
        d = (u - u0) / u0
        i = int(np.argmin(d))
        out.append({"label": label, "worst": float(d[i]), "x": X[i], "u": float(u[i]), "u_solver": float(u0[i]),
                    "largest": float(np.max(np.abs(d)))})
    return out


def inputs_table(model: dict, means) -> str:
    """A Markdown table of the inputs: name, unit, the paper's mean and the training range."""
    rows = []
    for inp, mu in zip(model["inputs"], means):
        name = inp["name"].replace("_", "_{", 1) + "}" if "_" in inp["name"] else inp["name"]
        rows.append([f"${name}$", inp["unit"] or "", fmt_sci(mu, 3), fmt_sci(inp["min"], 3), fmt_sci(inp["max"], 3)])
    return table(["input", "unit", "paper's mean", "training min", "training max"], rows, ["l", "l", "r", "r", "r"])


def agreement(reference, page) -> float:
    """``max |page - reference| / max |reference|`` over all points of all curves."""
    ref, got = np.asarray(reference, dtype=np.float64), np.asarray(page, dtype=np.float64)
    if ref.shape != got.shape:
        raise ValueError(f"page curves have shape {got.shape}, reference {ref.shape}; they must match")
    scale = float(np.max(np.abs(ref)))
    if not scale > 0:
        raise ValueError("the reference curves are all zero; a relative agreement is undefined")
    return float(np.max(np.abs(got - ref))) / scale


def _side(d: float) -> str:
    if abs(d) <= AGREE:
        return f"within {100 * AGREE:g} % of the solver"
    return f"{100 * abs(d):.1f} % low, on the unsafe side" if d < 0 else f"{100 * d:.1f} % high, on the safe side"


def verdict(checks: list[dict], rel: float, n: int) -> str:
    """The page's verdict: each model's worst peak at the training box's corners against the solver
    (:func:`corner_check`), and whether the exported models reproduce ``predict`` to :data:`TOLERANCE` at ``n``
    random inputs (``rel``)."""
    parts = [f"{c['label']} {_side(c['worst'])} (u_max {c['u'] * 1e3:.0f} mm against the solver's "
             f"{c['u_solver'] * 1e3:.0f} mm)" for c in checks]
    head = (f"At the worst corner of the training box, against the solver that runs beside them in the page: "
            + "; ".join(parts) + ".")
    same = (f"The page's models reproduce predict to {fmt_sci(rel, 1)} at {n} random inputs"
            if rel <= TOLERANCE else
            f"The page's models differ from predict by {fmt_sci(rel, 1)} at {n} random inputs, more than the "
            f"{fmt_sci(TOLERANCE, 0)} asked")
    return head + " " + same + "; the page states each surrogate's difference from the solver for every input."
