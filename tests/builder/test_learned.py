"""The "What we learned" page's findings of chapters 1–8 and the front page's headline (book/builder/learned.py),
each on both sides of its thresholds."""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "book"))

from builder import learned as L  # noqa: E402


def test_errata_finding_on_both_sides():
    v = {"n_errata": 8, "n_terms": 12, "pk_derived": 200.19, "pk_printed": 208.48}
    assert L.errata_finding(v) == ("8 of the 12 printed terms of the paper's Eq. 5 differ from a symbolic derivation "
                                   "from its own energies; solved as printed, they move the mean configuration's peak "
                                   "by +4.1 % (200.2 to 208.5 mm).")
    assert "by -2.0 %" in L.errata_finding({**v, "pk_printed": 196.19})
    same = L.errata_finding({**v, "n_errata": 0, "pk_printed": 200.3})
    assert same.startswith("All 12 printed terms") and "within 0.1 %" in same


def test_cost_finding_on_both_sides():
    v = {"t_sim": 0.575, "ratio_sim": 1390.4, "speedup": 374.7}
    assert L.cost_finding(v).startswith("The compiled solver simulates 1000 configurations in 0.57 s, 1,390 times less "
                                        "than the paper's, and the surrogate predicts them 375 times faster still")
    assert "about the paper's time" in L.cost_finding({**v, "ratio_sim": 1.5})
    assert "2.5 times more than the paper's" in L.cost_finding({**v, "ratio_sim": 0.4})


def test_chapter_verdict_findings_continue_a_sentence():
    assert L.claims_finding({"verdict_box": "3 of the 11 claims hold; 12 rows are context."}) == (
        "Of the paper's quantitative claims, 3 of the 11 claims hold; 12 rows are context.")
    assert L.r2_finding({"verdict_box": "R² = 0.99774, which falls short"}).startswith("On held-out curves, R² = 0.99774")
    assert L.orders_finding({"verdict_box": "Err(p) < tolerance"}) == "On the KL expansion: Err(p) < tolerance."
    assert L.mse_finding({"verdict_box": "The paper's MSE < 1 × 10⁻⁴ holds on none of the 3 sets"}).endswith("sets.")


def test_learned_page_covers_chapters_1_to_8_and_the_headline_falls_back():
    page = L.learned_page({}, "quick")
    for ch in ("chapter 1", "chapter 3", "chapter 5", "chapter 6", "chapter 8"):
        assert f"[{ch}](" in page
    assert page.count("\n- **") == len(L.FINDINGS) and "Chapters 1–8 reproduce the paper" in page
    head = L.headline_page({"08_scorecard": {"verdict_box": "3 of the 11 claims hold."}})
    assert head.startswith("- **Claims held.** Of the paper's quantitative claims, 3 of the 11 claims hold.")
    assert "Chapter 11 was not executed in this build." in head and "[What we learned](learned.md)" in head
    assert head.count("\n- **") + 1 == len(L.HEADLINE)


def test_girder_finding_names_the_shape_when_glued():
    v = {"certified_words": "every one of the 8 designs is certified", "curve_words": "rises by 6 %", "v_first": 0.2,
         "v_last": 3.0, "mass_first": 894.0, "mass_last": 948.0, "cost_words": "3.2 times fewer direct runs than",
         "shape_words": "not at every step (2.5 m/s needs 0.4 % more than 3 m/s, within the 1.0 %), and the design at "
                        "2.5 m/s (952 kg/m), the heaviest, governs"}
    g = L.girder_finding(v)
    assert "(894 to 948 kg/m; not at every step (2.5 m/s needs 0.4 % more" in g
    assert "(894 to 948 kg/m), and the route" in L.girder_finding({k: x for k, x in v.items() if k != "shape_words"})
