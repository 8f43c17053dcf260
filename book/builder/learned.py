"""The "What we learned" page (``book/learned.md``, written by the builder after the chapters ran): the findings
of the reproduction (chapters 1–8) and beyond the paper (chapters 9–13), one sentence each, read from the values the
chapters glued in this build and linking to their chapter; and the front page's headline results
(``book/headline.md``, included by ``00_intro``), from the same findings.

Each finding chooses its wording from the numbers it states (tested on both sides of each threshold in
``tests/book/test_wording.py``). Where a chapter did not glue a value a finding needs (a chapter not executed, or a
value renamed), the finding falls back on that chapter's own verdict, or says that the chapter was not run: the
page never states a number it did not read.
"""

from __future__ import annotations

import ast
import json
from pathlib import Path

from cranelib.book.glue import fmt_pct, fmt_sci
from cranelib.studies.uq.study import KS_AGREE

__all__ = ["glued_values", "FINDINGS", "HEADLINE", "headline_page", "errata_finding", "claims_finding", "mse_finding",
           "orders_finding", "r2_finding", "cost_finding", "verdict_finding", "model_finding", "kl_quantities_finding", "replicates_finding",
           "design_finding", "uq_finding", "reliability_finding", "scale_finding", "girder_finding", "fe_finding", "learned_page",
           "write_learned_page"]

#: The chapters the page reads, with the title its links show.
CHAPTERS = {"01_model": "chapter 1", "02_simulation": "chapter 2", "03_kl_convergence": "chapter 3",
            "05_training": "chapter 5", "06_prediction": "chapter 6", "08_scorecard": "chapter 8", "09_beyond": "chapter 9", "10_surrogates": "chapter 10", "11_uq": "chapter 11", "12_scale": "chapter 12",
            "13_design": "chapter 13", "14_fe": "chapter 14"}


def glued_values(nb_path) -> dict:
    """``{name: value}`` of every value a chapter glued (myst-nb's records in its executed notebook): numbers and
    strings as Python values, figures and other outputs left out. An absent notebook gives ``{}``."""
    path = Path(nb_path)
    if not path.is_file():
        return {}
    out = {}
    for cell in json.loads(path.read_text()).get("cells", []):
        for o in cell.get("outputs", []):
            name = o.get("metadata", {}).get("scrapbook", {}).get("name")
            text = o.get("data", {}).get("application/papermill.record/text/plain")
            if not name or text is None:
                continue
            try:
                value = ast.literal_eval(text)
            except (ValueError, SyntaxError):  # an object's repr (a figure, a Markdown object): not a value
                continue
            if isinstance(value, (int, float, str)):
                out[name] = value
    return out


def _lower_first(text: str) -> str:
    """``"The wide design ..."`` -> ``"the wide design ..."`` (a sentence continued after a colon or comma)."""
    return text[:1].lower() + text[1:] if text[:2] != text[:2].upper() else text


def _sentence(text: str) -> str:
    text = str(text).strip()
    text = text[0].upper() + text[1:] if text else text
    return text if text.endswith(".") else text + "."


def errata_finding(v: dict) -> str:
    """The printed equations against the derived ones (chapter 1: ``n_errata`` of ``n_terms``, and the mean
    configuration's peak solved as printed, ``pk_printed`` against ``pk_derived``, mm)."""
    n, of = int(v["n_errata"]), int(v["n_terms"])
    d, pr = float(v["pk_derived"]), float(v["pk_printed"])
    ch = pr / d - 1
    head = (f"{n} of the {of} printed terms of the paper's Eq. 5 differ from a symbolic derivation from its own energies"
            if n else f"all {of} printed terms of the paper's Eq. 5 agree with a symbolic derivation")
    if abs(ch) < 0.001:
        return _sentence(f"{head}; solved as printed, the equations give the mean configuration's peak within 0.1 % "
                         f"of the derived one ({d:.1f} mm)")
    return _sentence(f"{head}; solved as printed, they move the mean configuration's peak by {100 * ch:+.1f} % "
                     f"({d:.1f} to {pr:.1f} mm)")


def claims_finding(v: dict) -> str:
    """The scorecard (chapter 8: its verdict, which counts the claims that hold)."""
    return _sentence(f"of the paper's quantitative claims, {_lower_first(v['verdict_box'])}")


def verdict_finding(v: dict) -> str:
    """A chapter's own verdict as the finding: chapter 5's (the sets meeting the paper's MSE bound, by name) and
    chapter 12's (the sweep against the book's sample, both sizes named)."""
    return _sentence(v["verdict_box"])


mse_finding = scale_finding = verdict_finding


def orders_finding(v: dict) -> str:
    """The KL truncation orders (chapter 3: its verdict, the paper's orders against the smallest that suffice)."""
    return _sentence(f"on the KL expansion: {v['verdict_box']}")   # a symbol first (Err(p)): its case kept


def r2_finding(v: dict) -> str:
    """The paper's R² (chapter 6: its verdict)."""
    return _sentence(f"on held-out curves, {_lower_first(v['verdict_box'])}")


def cost_finding(v: dict) -> str:
    """The cost the paper's surrogate is built to save (chapter 6: ``t_sim`` for 1000 simulations, ``ratio_sim``
    against the paper's, ``speedup`` of the surrogate over the solver)."""
    t, r, sp = float(v["t_sim"]), float(v["ratio_sim"]), float(v["speedup"])
    less = (f"{r:,.0f} times less than the paper's" if r >= 2 else "about the paper's time" if r > 0.5
            else f"{1 / r:.2g} times more than the paper's")
    return _sentence(f"the compiled solver simulates 1000 configurations in {t:.2g} s, {less}, and the surrogate "
                     f"predicts them {sp:,.0f} times faster still: at this cost the surrogate pays off only where "
                     "millions of evaluations are needed")


def model_finding(v: dict) -> str:
    """Moving mass against moving force (chapter 9: ``mf_diff``, the largest difference of the midspan histories
    relative to the peak, and ``mf_peak_ratio``, the ratio of the two peaks)."""
    d, r = float(v["mf_diff"]), abs(float(v["mf_peak_ratio"]) - 1.0)
    if d < 0.01:
        return ("A moving force instead of the paper's moving mass changes the midspan deflection by less than 1 % "
                "of its peak: the simpler model would serve.")
    head = f"A moving force instead of the paper's moving mass changes the midspan deflection by up to {fmt_pct(d)} of its peak"
    if r < d / 2:
        return (f"{head}, while the two peaks agree within {fmt_pct(r)}: the inertia and swing of trolley and payload "
                "shape the girder's vibration more than its peak.")
    return f"{head}, and the peak itself by {fmt_pct(r)}."


def kl_quantities_finding(v: dict) -> str:
    """The KL expansion of velocity and acceleration against that of the displacement (chapter 9: ``err_*`` at
    ``p`` terms)."""
    p, e_u, e_v, e_a = int(v["p"]), float(v["err_displacement"]), float(v["err_velocity"]), float(v["err_acceleration"])
    nums = (f"Err({p}) = {fmt_sci(e_u)} for the displacement, {fmt_sci(e_v)} for the velocity, {fmt_sci(e_a)} for "
            "the acceleration")
    if e_v >= 10 * e_u and e_a >= 10 * e_u:
        return (f"The KL expansion that serves the displacement serves its velocity and acceleration far worse "
                f"({nums}): a surrogate of either needs another representation.")
    if e_v <= 10 * e_u and e_a <= 10 * e_u:
        return f"The KL expansion serves the velocity and the acceleration about as well as the displacement ({nums})."
    return f"The KL expansion converges at different rates for the three midspan quantities ({nums})."


def replicates_finding(v: dict) -> str:
    """The paper's network on new samples (chapter 10: ``n_rep``, ``lm_fl_med``, ``paper_position``, ``best``,
    ``best_fl_med``)."""
    n = int(v["n_rep"])
    samples = "1 new Monte Carlo sample" if n == 1 else f"{n} new Monte Carlo samples"
    head = (f"Repeated on {samples}, the paper's network trained as the paper does explains a median "
            f"{fmt_sci(float(v['lm_fl_med']), near_one=True)} of the configuration-to-configuration variation (fluctuation R²), "
            f"and the paper's R² lies {v['paper_position']} of ours")
    best = str(v["best"])
    if best == "lm-mlp":
        return head + "; no other regressor ranks above it."
    return head + f"; {best} ranks first ({fmt_sci(float(v['best_fl_med']), near_one=True)})."


def design_finding(v: dict) -> str:
    """The ±4σ box ("wide") training design against the paper's random one, for every regressor (chapter 10:
    ``wide_effect``, the chapter's sentence)."""
    return _sentence(f"at equal cost and against the paper's random training design, {_lower_first(v['wide_effect'])}")


def uq_finding(v: dict) -> str:
    """The surrogate in uncertainty quantification (chapter 11: ``ks_u``, ``sobol_verdict``, ``tail_summary``)."""
    ks = float(v["ks_u"])
    agree = (f"within the {KS_AGREE:g} taken as agreement" if ks < KS_AGREE
             else f"beyond the {KS_AGREE:g} taken as agreement")
    return (f"In uncertainty quantification the surrogate's distribution of the peak deflection lies {fmt_sci(ks)} "
            f"from the direct one (Kolmogorov–Smirnov distance, {agree}) and the direct and the surrogate's Sobol' "
            f"indices {v['sobol_verdict']}; {v['tail_summary']}.")


def tails_finding(v: dict) -> str:
    """The surrogate in the tails (chapter 11: ``tails_short``, and the ensemble's ``band_short``)."""
    return _sentence(f"in the tails, {v['tails_short']}; {v['band_short']}")


def reliability_finding(v: dict) -> str:
    """Active learning against direct importance sampling (chapter 11: ``rel_verdict``, the chapter's sentence)."""
    return _sentence(v["rel_verdict"])


def girder_finding(v: dict) -> str:
    """Designing the girder (chapter 13: ``certified_words``, ``curve_words``, the speeds and masses, ``cost_words``)."""
    return (f"Designing the girder through the surrogate, {v['certified_words']} by direct simulation; the lightest "
            f"girder's mass {v['curve_words']} from {float(v['v_first']):g} to {float(v['v_last']):g} m/s "
            f"({fmt_sci(float(v['mass_first']))} to {fmt_sci(float(v['mass_last']))} kg/m"
            + (f"; {v['shape_words']}" if v.get("shape_words") else "") + "), and the route took "
            f"{v['cost_words']} bisection on the solver.")


def fe_finding(v: dict) -> str:
    """When the surrogate pays (chapter 14: ``pays_words``, ``be_words``)."""
    return (f"On the girder in OpenSees the surrogate route reached the certified designs in {v['pays_words']}; "
            f"it starts to pay at a cost of {v['be_words']}.")


#: ``(label, chapter, finding)`` in the page's order.
FINDINGS = [
    ("The paper's equations", "01_model", errata_finding),
    ("The paper's claims", "08_scorecard", claims_finding),
    ("The MSE claim", "05_training", mse_finding),
    ("The KL orders", "03_kl_convergence", orders_finding),
    ("The R² claim", "06_prediction", r2_finding),
    ("The cost", "06_prediction", cost_finding),
    ("The model", "09_beyond", model_finding),
    ("Velocity and acceleration", "09_beyond", kl_quantities_finding),
    ("The paper's R²", "10_surrogates", replicates_finding),
    ("Training design", "10_surrogates", design_finding),
    ("Uncertainty", "11_uq", uq_finding),
    ("Tails", "11_uq", tails_finding),
    ("Rare events", "11_uq", reliability_finding),
    ("Scale", "12_scale", scale_finding),
    ("Design", "13_design", girder_finding),
    ("When the surrogate pays", "14_fe", fe_finding),
]


def _finding(fn, chapter: str, values: dict) -> str:
    v = values.get(chapter) or {}
    try:
        return fn(v)
    except (KeyError, TypeError, ValueError):
        if v.get("verdict_box"):
            return _sentence(f"{CHAPTERS[chapter][0].upper()}{CHAPTERS[chapter][1:]} finds: {v['verdict_box']}")
        return f"{CHAPTERS[chapter][0].upper()}{CHAPTERS[chapter][1:]} was not executed in this build."


def learned_page(values: dict, profile: str) -> str:
    """The MyST text of the page: ``values`` is ``{chapter name: glued values}`` (:func:`glued_values`)."""
    seen, items = set(), []
    for label, chapter, fn in FINDINGS:
        link = f"[{CHAPTERS[chapter]}]({chapter}.ipynb)"
        items.append(f"- **{label}.** {_finding(fn, chapter, values)} ({link})")
        seen.add(chapter)
    which = ("the paper's sizes" if profile == "paper"
             else f"the `{profile}` profile's sizes, smaller than the paper's: the numbers, and with them some of the "
                  "words, change in the paper profile")
    return f"""# What we learned

Chapters 1–8 reproduce the paper and check its claims; chapters 9–13 go beyond it. Their findings, one sentence
each, as this build computed them ({which}); each links to the chapter that shows how.

{chr(10).join(items)}
"""


#: The front page's headline results: ``(label, chapter, finding)`` of :data:`FINDINGS`' functions.
HEADLINE = [
    ("Claims held", "08_scorecard", claims_finding),
    ("The printed equations", "01_model", errata_finding),
    ("Where the surrogate fails", "11_uq", uq_finding),
    ("The remedies tried", "11_uq", tails_finding),
    ("Rare events", "11_uq", reliability_finding),
]


def headline_page(values: dict) -> str:
    """The MyST bullets the front page includes (``book/headline.md``): :data:`HEADLINE`, each linked to its
    chapter, and the link to the full list."""
    items = [f"- **{label}.** {_finding(fn, chapter, values)} ([{CHAPTERS[chapter]}]({chapter}.ipynb))"
             for label, chapter, fn in HEADLINE]
    return "\n".join(items) + "\n\nEvery finding, one sentence each: [What we learned](learned.md).\n"


def write_learned_page(src_dir, profile: str) -> Path:
    """Write ``<src_dir>/book/learned.md`` (and the front page's ``headline.md``) from the executed chapters in
    ``src_dir`` and return the page's path."""
    src = Path(src_dir)
    values = {c: glued_values(src / "book" / f"{c}.ipynb") for c in CHAPTERS}
    path = src / "book" / "learned.md"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(learned_page(values, profile))
    (src / "book" / "headline.md").write_text(headline_page(values))
    return path
