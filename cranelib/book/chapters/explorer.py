"""The explorer page (``book/explorer.ipynb``): the surrogate's page element, its inputs table and its verdict.

The page element is a ``<div class="crane-explorer">`` that ``book/_static/crane-explorer.js`` fills in, and the
model (:func:`cranelib.surrogate.browser.browser_json`) in a ``<script type="application/json">`` beside it:
the page needs no kernel, no server and no file of its own.
"""

from __future__ import annotations

import html
import json

from ..glue import fmt_sci, table

__all__ = ["widget_html", "inputs_table", "agreement", "verdict"]

#: Relative agreement (max |difference| / max |curve|) the page's curve must reach with ``Surrogate.predict``.
TOLERANCE = 1e-9


def widget_html(model_json: str, element_id: str = "crane-explorer") -> str:
    """The HTML the explorer script mounts on: the element and the model, the JSON made safe inside a
    ``<script>`` element (``<``, ``>`` and ``&`` escaped as JSON ``\\u`` sequences)."""
    json.loads(model_json)  # a malformed model fails here, not in the reader's browser
    safe = model_json.replace("<", "\\u003c").replace(">", "\\u003e").replace("&", "\\u0026")
    eid = html.escape(element_id, quote=True)
    return (f'<div class="crane-explorer" id="{eid}" data-model="{eid}-model">'
            "<noscript>The explorer needs JavaScript (it runs in the page, nothing is sent anywhere).</noscript>"
            f'</div>\n<script type="application/json" id="{eid}-model">{safe}</script>')


def inputs_table(model: dict, means) -> str:
    """A Markdown table of the inputs: name, unit, the paper's mean and the training range."""
    rows = []
    for inp, mu in zip(model["inputs"], means):
        name = inp["name"].replace("_", "_{", 1) + "}" if "_" in inp["name"] else inp["name"]
        rows.append([f"${name}$", inp["unit"] or "", fmt_sci(mu, 3), fmt_sci(inp["min"], 3), fmt_sci(inp["max"], 3)])
    return table(["input", "unit", "paper's mean", "training min", "training max"], rows, ["l", "l", "r", "r", "r"])


def agreement(reference, page) -> float:
    """``max |page - reference| / max |reference|`` over all points of all curves."""
    import numpy as np

    ref, got = np.asarray(reference, dtype=np.float64), np.asarray(page, dtype=np.float64)
    if ref.shape != got.shape:
        raise ValueError(f"page curves have shape {got.shape}, reference {ref.shape}; they must match")
    scale = float(np.max(np.abs(ref)))
    if not scale > 0:
        raise ValueError("the reference curves are all zero; a relative agreement is undefined")
    return float(np.max(np.abs(got - ref))) / scale


def verdict(rel: float, n: int, size_bytes: int, regressor: str) -> str:
    """One line: whether the exported model reproduces ``Surrogate.predict`` to :data:`TOLERANCE`."""
    kb = f"{size_bytes / 1000:.0f} kB"
    if rel <= TOLERANCE:
        return (f"The page's model ({regressor}, {kb} of JSON) reproduces Surrogate.predict at {n} random inputs "
                f"to {fmt_sci(rel, 1)} of the largest deflection, within the {fmt_sci(TOLERANCE, 0)} asked.")
    return (f"The page's model ({regressor}, {kb} of JSON) differs from Surrogate.predict by {fmt_sci(rel, 1)} of "
            f"the largest deflection at {n} random inputs, more than the {fmt_sci(TOLERANCE, 0)} asked.")
