"""The scorecard chapter: the claims table of :func:`cranelib.studies.reproduce.reproduce` as Markdown, and why a
claim does not hold here."""

from __future__ import annotations

import re

from ..paper.numbers import PAPER, claim_spec
from ..inputs import CraneSpec
from .params import crane_differences_text
from .glue import fmt_sci, fmt_time, table

__all__ = ["scorecard_table", "scorecard_notes", "scorecard_verdict", "CLAIM_NOTES", "is_timing", "claim_rows",
           "timing_rows", "claim_counts", "count_sentence", "timing_table", "paper_crane", "as_judged"]


def paper_crane(results: dict) -> bool:
    """Claim or context: the paper's numbers are claims for a run on the paper's crane (its crane block,
    ``settings["crane"]``, empty or equal to the paper's), context for any other crane."""
    return CraneSpec.from_mapping((results.get("settings") or {}).get("crane")).is_papers


def as_judged(results: dict) -> dict:
    """``results`` as the scorecard judges them: unchanged on the paper's crane; on another crane a copy whose
    every claim is context (``holds`` None; the verdict the paper's criterion gives is kept as ``holds_criterion``)."""
    if paper_crane(results):
        return results
    claims = [dict(c, holds=None, holds_criterion=c["holds"]) for c in results["claims"]]
    return dict(results, claims=claims)


def scorecard_verdict(results: dict) -> str:
    """The chapter's verdict: how many judged claims hold, or, on another crane, that none is judged."""
    if paper_crane(results):
        return count_sentence(results)
    return (f"No claim is judged: this run is built for another crane "
            f"({crane_differences_text(results['settings']['crane'])}), so every row sets our value beside the "
            "paper's as context.")


def _fmt_value(v):
    if v is None:
        return "–"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float) and 0.99 < v < 1:
        return f"{v:.6f}"
    if isinstance(v, float):
        return fmt_sci(v, 2) if (abs(v) < 1e-2 or abs(v) >= 1e4) and v != 0 else f"{v:.4g}"
    return str(v)


def is_timing(claim: dict) -> bool:
    """Whether a row of the claims table is one of the paper's times (a measurement on its machine, no bound:
    context, shown apart); decided by the claim's spec (:data:`cranelib.paper.CLAIMS`), so also for a results
    file written before the times became context."""
    try:
        return claim_spec(claim["id"]).measurement
    except KeyError:
        return False


def claim_rows(results: dict) -> list[dict]:
    """The rows of the claims table that are not times: the claims (judged) and the context rows."""
    return [c for c in results["claims"] if not is_timing(c)]


def timing_rows(results: dict) -> list[dict]:
    """The rows of the claims table that are times (:func:`is_timing`)."""
    return [c for c in results["claims"] if is_timing(c)]


def claim_counts(results: dict) -> tuple[int, int, int]:
    """``(holding, judged, context)`` over :func:`claim_rows` (times never counted)."""
    rows = claim_rows(results)
    judged = [c for c in rows if c["holds"] is not None]
    return sum(bool(c["holds"]) for c in judged), len(judged), len(rows) - len(judged)


def count_sentence(results: dict) -> str:
    """``"7 of the 11 claims hold; 12 rows are context, and the 3 times are set apart"``, computed."""
    hold, judged, context = claim_counts(results)
    times = len(timing_rows(results))
    tail = ("" if not times else ", and the time is set apart (a measurement, not a claim)" if times == 1
            else f", and the {times} times are set apart (measurements, not claims)")
    holds = f"{hold} of the {judged} claims hold" if judged != 1 else f"{hold} of the 1 claim holds"
    rows = "1 row is context" if context == 1 else f"{context} rows are context"
    return f"{holds}; {rows}{tail}."


def _seconds(x: float) -> str:
    """A time for the timings table: ``fmt_time`` below 1000 s, whole seconds above."""
    return fmt_time(x) if x < 1000 else f"{x:.0f} s"


def _ratio(r: float) -> str:
    """Two significant figures, in the book's number style outside 0.01..1000."""
    return f"{float(f'{r:.2g}'):g}" if 0.01 <= abs(r) < 1000 else fmt_sci(r, 1)


def timing_table(results: dict) -> str:
    """Markdown table of the times: the paper's (measured on its machine), ours (this build's machine) and
    their ratio, with no verdict."""
    rows = []
    for c in timing_rows(results):
        ours, paper = c["value"], c["paper"]
        ratio = _ratio(ours / paper) if ours is not None and paper else "–"
        rows.append([_pretty(c["statement"]), c.get("where", ""), _seconds(paper),
                     "–" if ours is None else f"**{_seconds(ours)}**", ratio])
    return table(["measurement", "where", "paper (its machine)", "ours (this build)", "ours / paper"], rows,
                 ["l", "l", "r", "r", "r"])


def scorecard_table(results: dict) -> str:
    """Markdown table of the claims and context rows (the times are :func:`timing_table`'s): statement, the
    paper's value, ours, and whether it holds."""
    mark = {True: "✓ holds", False: "✗ **does not hold**", None: "· context"}
    rows = [[f"`{c['id']}`", c.get("where", ""), _pretty(c["statement"]), _pretty(_fmt_value(c["paper"])),
             f"**{_fmt_value(c['value'])}**", _pretty(c.get("criterion", "")), mark[c["holds"]]]
            for c in claim_rows(results)]
    return table(["claim", "where", "statement", "paper", "ours", "criterion", "verdict"], rows,
                 ["l", "l", "l", "r", "r", "l", "l"])


#: Why a claim may fail here, by claim-id prefix (used by :func:`scorecard_notes`).
CLAIM_NOTES = {
    "kl_err": "Err(p) at the paper's orders is computed on our curves; where it is above the tolerance the "
              "expansion converges more slowly than the paper's (chapter 3).",
    "kl_cov": "The row's last step is the one its statement names: the change of Cov(Ns) over the last curves of "
              "its grid, relative to Cov at the largest Ns. Cov(Ns) is a random estimate whose fluctuations shrink "
              "like 1/sqrt(Ns) without reaching a fixed value, so that step can exceed the threshold at any Ns this "
              "build runs (chapter 3 shows the same step on its own curves).",
    "nn_mse": "The paper does not state the scale of its MSE. In units of the unit-variance KL coordinates "
              f"ours is above {PAPER['mse_max']:g}; on the min–max normalized scale of Eq. 19 (the quantity the "
              "training minimizes; the `_normalized` rows) it is far smaller. Where a set still misses the bound "
              "on that scale, one configuration far in the tail of the input distribution, on which the network "
              "must extrapolate, dominates the set's mean (chapter 5). The curves themselves are predicted well "
              "(the R² rows of this table): the poorly predicted coordinates are the ones with small eigenvalues.",
    "r2_heldout": "R² on the held-out curves falls short of the paper's {r2}: {why}.",
}


def _fill(note: str, results: dict) -> str:
    """Fill the run-dependent parts of a note, choosing the wording from the numbers."""
    if "{why}" not in note:
        return note
    by = {c["id"]: c["value"] for c in results["claims"]}
    kl = by.get("r2_heldout_kl_projection")
    if kl is not None and kl >= PAPER["r2"]:
        why = (f"the {kl:.6f} of the KL projection alone (the "
               "`r2_heldout_kl_projection` row) exceeds it, so the shortfall is the network's")
    else:
        why = "even the KL projection alone (the `r2_heldout_kl_projection` row) falls short, so the truncation order limits it"
    return note.format(r2=PAPER["r2"], why=why)


def _pretty(text: str) -> str:
    """``1e-05`` in a statement becomes ``1 × 10⁻⁵``, the book's number style."""
    sup = str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹")
    return re.sub(r"\b(\d(?:\.\d+)?)e([-+]?)0*(\d+)\b",
                  lambda m: f"{m.group(1)} × 10{(m.group(2).replace('+', '') + m.group(3)).translate(sup)}", str(text))


def scorecard_notes(results: dict) -> str:
    """Markdown bullet list: for each claim that does not hold, why (from :data:`CLAIM_NOTES`); on another crane
    than the paper's, that the rows are context."""
    if not paper_crane(results):
        return ("* Every row is context: this run is built for another crane ("
                + crane_differences_text(results["settings"]["crane"])
                + "), and the paper's numbers are those of its own crane.")
    seen, lines = set(), []
    for c in claim_rows(results):
        if c["holds"] is not False:
            continue
        for prefix, note in CLAIM_NOTES.items():
            if c["id"].startswith(prefix) and prefix not in seen:
                seen.add(prefix)
                ids = [d["id"] for d in claim_rows(results) if d["id"].startswith(prefix) and d["holds"] is False]
                lines.append(f"* {', '.join(f'`{i}`' for i in ids)}: {_fill(note, results)}")
    return "\n".join(lines) if lines else "Every claim holds."
