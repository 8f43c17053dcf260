"""The "In short" boxes of chapters 10 and 11 (issue 32): each sentence family on both sides of its thresholds, and
the box's length bounded for any numbers the chapter can produce."""

from __future__ import annotations

import numpy as np
import pytest

from cranelib.book.chapters import ch10_surrogates as ch10
from cranelib.studies.comparison import PairedInterval


def test_ch10_verdict_pairs_the_first_place_against_the_papers_training():
    ahead = PairedInterval(0.02, 0.01, 0.03, 10, 0.95)
    covers = PairedInterval(0.004, -0.001, 0.009, 10, 0.95)
    v = ch10.verdict_text([0.99], 0.9997, "lm-mlp-fast", 0.98, 0.97, "gp", covers, lead_lm=ahead)
    assert v.endswith("; lm-mlp-fast against lm-mlp: ahead by 0.02 (95 % interval 0.01 to 0.03)")
    # lm-mlp second: the pair is already stated once
    v2 = ch10.verdict_text([0.99], 0.9997, "lm-mlp-fast", 0.98, 0.97, "lm-mlp", covers, lead_lm=covers)
    assert v2.count("not distinguishable") == 1 and v2.count("against lm-mlp:") == 1
    # lm-mlp first: nothing to pair it with
    v3 = ch10.verdict_text([0.99], 0.9997, "lm-mlp", 0.97, 0.97, "gp", ahead, lead_lm=ahead)
    assert "against lm-mlp" not in v3


def test_ch10_mode_share_sentence_groups_by_the_largest_coordinate():
    one = ch10.mode_share_sentence({"lm-mlp": [0.91, 0.05, 0.04], "gp": [0.85, 0.1, 0.05]})
    assert one == "KL coordinate 1 carries the largest share of the error for every regressor (from 85 % to 91 %)"
    assert ch10.mode_share_sentence({"gp": [0.2, 0.7, 0.1]}) == ("KL coordinate 2 carries the largest share of the "
                                                                 "error for gp (70 %)")
    mixed = ch10.mode_share_sentence({"lm-mlp": [0.91, 0.05, 0.04], "rbf": [0.3, 0.29, 0.41]})
    assert mixed == "the largest share of the error lies on KL coordinate 1 for lm-mlp (91 %); KL coordinate 3 for rbf (41 %)"
    same = ch10.mode_share_sentence({"a": [0.5, 0.5], "b": [0.6, 0.4]})   # a tie goes to the first coordinate
    assert same.startswith("KL coordinate 1 carries the largest share of the error for every regressor (from 50 %")


def test_ch10_shortfalls_on_both_sides():
    r_up, r_down = PairedInterval(0.6, 0.4, 0.8, 5, 0.95), PairedInterval(2.0, 1.5, 2.5, 5, 0.95)
    raised = ch10.raised_by_designs({"lhs": {"gp": r_up, "rbf": r_down}, "wide": {"gp": r_down}})
    assert [(d, n) for d, n, _ in raised] == [("lhs", "gp")]
    s = ch10.shortfalls_sentence([0.91, 0.06, 0.03], 3.4, 50, 0.25, raised, {"gp": 0.93, "rbf": 0.17}, 0.97)
    assert s.startswith("where it falls short: KL coordinate 1 carries 91 % of lm-mlp's error; its far-tail curves err "
                        "3.4 times as much as the others (median); with 50 simulations lm-mlp reaches a fluctuation R² of 0.250")
    assert "the lhs design raises gp's far-tail error (0.60×)" in s
    assert s.endswith("the velocity surrogates reach fluctuation R² from 0.170 to 0.930 (the displacement 0.970)")
    calm = ch10.shortfalls_sentence([0.2, 0.5, 0.3], 1.05, 50, 0.9, [], {"gp": 0.93}, 0.97)
    assert "KL coordinate 2 carries 50 %" in calm and "err about as much as the others" in calm
    assert "no training design raises a far-tail error" in calm and "reach a fluctuation R² of 0.930" in calm
    assert "err less than the others (0.8 times" in ch10.shortfalls_sentence([1.0], 0.8, 50, 0.9, [], {"gp": 0.9}, 0.9)
    assert "far-tail" not in ch10.shortfalls_sentence([1.0], float("nan"), 50, 0.9, [], {"gp": 0.9}, 0.9).split(";")[1]


# ------------------------------------------------------------------ chapter 11: the short box, its table, the trust map
from types import SimpleNamespace as NS   # noqa: E402

from cranelib.book.chapters import ch11_uq as ch11   # noqa: E402


def _mc(p_sur, q_sur, ks_daf):
    e = NS(p=np.array([0.1, 1e-3]), lo=np.array([0.09, 5e-4]), hi=np.array([0.11, 2e-3]))
    q = NS(levels=np.array([0.5, 0.99]), value=np.array([0.2, 0.3]), lo=np.array([0.19, 0.29]), hi=np.array([0.21, 0.31]))
    qs = NS(levels=q.levels, value=np.asarray(q_sur), lo=q.lo, hi=q.hi)
    return NS(limits=np.array([0.25, 0.35]), exc_direct=e, exc_surrogate=NS(p=np.asarray(p_sur)),
              quantiles={"u_max": {"direct": q, "surrogate": qs}, "daf": {"direct": q, "surrogate": qs}},
              ks={"u_max": (0.004, 0.5), "daf": (ks_daf, 0.1)})


def _sobol(s1, st):
    return NS(S1=np.asarray(s1), S1_conf=np.full(2, 0.01), ST=np.asarray(st), ST_conf=np.full(2, 0.01))


def _tails(ka, kb, na=4, nb=8):
    return {"paper": {"ks_daf": {"worst": ka}, "n_inside": {"fewest": na, "of": 8}},
            "static": {"ks_daf": {"worst": kb}, "n_inside": {"fewest": nb, "of": 8}}}


def _rel(ok=True):
    d = NS(prob=1e-3, lo=0.95e-3, hi=1.05e-3, n_direct=20000)
    a = NS(prob=1.02e-3, lo=0.97e-3, hi=1.07e-3, n_direct=160) if ok else NS(prob=2e-3, lo=1.9e-3, hi=2.1e-3, n_direct=90)
    return [(0.30, d, a), (0.41, d, a)]


def test_ch11_answer_rows_mark_each_answer_by_its_own_interval():
    rare_d, rare_in, rare_out = NS(pf=1e-6, lo=8e-7, hi=1.2e-6), NS(pf=1.1e-6), NS(pf=1e-8)
    a = _sobol([0.9, 0.05], [0.92, 0.06])
    rows = ch11.answer_rows(_mc([0.1, 1e-3], [0.2, 0.3], 0.005), rare_d, rare_in, a, a, ["EI", "l"])
    assert len(rows) == 2 + 4 + 1 + 4 + 1 and all(r[3] == "inside" for r in rows)
    assert rows[0][0] == "P(u_max > 250 mm)" and rows[2] == ["50 % quantile of u_max (mm)", "200 [190, 210]", "200", "inside"]
    b = _sobol([0.9, 0.08], [0.92, 0.06])   # l's S1 0.03 apart, half-widths 0.02: outside
    rows = ch11.answer_rows(_mc([0.1, 3e-3], [0.2, 0.32], 0.03), rare_d, rare_out, a, b, ["EI", "l"])
    bad = [r[0] for r in rows if r[3] != "inside"]
    assert bad == ["P(u_max > 350 mm)", "99 % quantile of u_max (mm)", "99 % quantile of DAF",
                   "P at the rare limit (importance sampling)", "Sobol' first-order index of l",
                   "Kolmogorov–Smirnov distance of the DAF"]
    assert rows[-1][1] == "agreement: below 0.02" or rows[-1][1].startswith("agreement: below")


def test_ch11_box_verdict_like_for_like_and_within_its_words_whatever_the_numbers():
    a = _sobol([0.9, 0.05], [0.92, 0.06])
    good = ch11.answer_rows(_mc([0.1, 1e-3], [0.2, 0.3], 0.005), None, None, a, a, ["EI", "l"])
    v = ch11.box_verdict(good, 0.004, True, [], _tails(0.0179, 0.023), _rel())
    assert v.startswith("The surrogate reproduces u_max's distribution (KS 0.004) and the input ranking; all 11 of its "
                        "answers lie inside")
    # the issue's case: 0.0179 on the curves, 0.023 scaled, same training: a rise, not an improvement
    assert "and raise the DAF's distance from 0.018 to 0.023 (same training)" in v
    assert v.endswith("Active learning matches direct importance sampling at all 2 limits with at most 160 solver runs.")
    assert ch11.box_verdict(good, 0.004, True, [], _tails(0.1, 0.1), _rel()[:1]).endswith(
        "matches direct importance sampling at its limit with at most 160 solver runs.")
    # the page's case: the distribution missed, the ranking kept: one "but", never two
    two_buts = ch11.box_verdict(ch11.answer_rows(_mc([0.5, 0.5], [0.5, 0.5], 0.5), None, None, a, a, ["EI", "l"]),
                                0.021, True, [], _tails(0.036, 0.046), _rel())
    assert two_buts.startswith("The surrogate misses u_max's distribution (KS 0.021) but keeps the input ranking; ")
    assert two_buts.count(" but ") == 1
    assert "lower the DAF's distance from 0.05 to 0.023" in ch11.box_verdict(good, 0.004, True, [], _tails(0.05, 0.023), _rel())
    # the worst case: every answer outside, every kind named, still within the bound
    names = ["EI", "m_b", "m_c", "m_p", "l"]
    s_a, s_b = _sobol([0.9] * 5, [0.9] * 5), _sobol([0.5] * 5, [0.5] * 5)
    s_a.S1_conf = s_a.ST_conf = s_b.S1_conf = s_b.ST_conf = np.full(5, 0.01)
    worst = ch11.answer_rows(_mc([0.5, 0.5], [0.5, 0.5], 0.5), NS(pf=1e-6, lo=8e-7, hi=1.2e-6), NS(pf=0.0), s_a, s_b,
                             names)
    assert all(r[3] != "inside" for r in worst)
    w = ch11.box_verdict(worst, 0.5, False, names, _tails(0.0123456, 0.0654321, 0, 0), _rel(False))
    assert w.startswith("The surrogate misses u_max's distribution (KS 0.5) and the input ranking; 18 of its 18 "
                        "answers lie outside")
    assert "exceedance at 2 of 2 limits, 4 quantiles, the rare limit, Sobol' indices of 5 inputs and the DAF "\
           "distribution." in w
    assert w.endswith("Active learning misses direct importance sampling at 2 of 2 limits.")
    assert len(w.split()) <= ch11.BOX_VERDICT_WORDS
    assert ch11.box_verdict(good, 0.004, False, [], _tails(0.1, 0.1), _rel()).startswith(
        "The surrogate reproduces u_max's distribution (KS 0.004) but not the input ranking;")
    assert "(KS 0.5) but keeps the input ranking" in ch11.box_verdict(good, 0.5, True, [], _tails(0.1, 0.1), _rel())
    two = ch11.box_verdict(worst, 0.5, False, ["m_b", "l"], _tails(0.1, 0.1), _rel())
    assert "Sobol' indices of m_b and l" in two and "keep the DAF's distance from 0.1 to 0.1" in two
    assert len(two.split()) <= ch11.BOX_VERDICT_WORDS


def test_ch11_box_of_the_notebook_is_at_most_120_words():
    import json
    import re
    from pathlib import Path

    nb = json.loads((Path(__file__).resolve().parents[2] / "book" / "11_uq.ipynb").read_text())
    box = "".join(nb["cells"][1]["source"])
    box = box.split(":class: tip\n", 1)[1].split(":::", 1)[0]
    text = re.sub(r"\{glue:text\}`verdict_box`", "", box).replace("**", "")
    assert len(text.split()) + ch11.BOX_VERDICT_WORDS <= 120


def test_ch11_remedy_wording_says_what_reaches_the_rare_limit():
    r = ch11.remedy_wording(0.411, [0.30, 0.35, 0.41], reached=False)
    assert r.startswith("the next section's target that knows the statics is checked only at the Monte Carlo's limits")
    assert r.endswith("at 300, 350, 410 mm (up to this limit)")          # 410 mm within 1 mm of 411 mm
    far = ch11.remedy_wording(0.450, [0.30, 0.35, 0.41], reached=False)
    assert far.endswith("(up to 410 mm, short of this limit of 450 mm)")
    assert ch11.remedy_wording(0.35, [0.35], reached=True).startswith("the next section's target that knows the statics "
                                                                      "is checked at this limit")


def test_ch11_trust_sentence_every_branch():
    d = np.linspace(0.1, 3.0, 1000)
    calm = ch11.trust_sentence(d, np.full(1000, 0.002), spacing=0.5)
    assert calm.startswith("for every input of the Monte Carlo, out to 3 from the nearest training input (6 times")
    assert "99 % of the errors of u_max stay below 1 %" in calm
    grows = ch11.trust_sentence(d, np.where(d > 2.0, 0.05, 0.002), spacing=0.5)
    assert grows.startswith("up to a distance of 1.8 from the nearest training input") and "60 % of the Monte" in grows
    assert grows.endswith("beyond it they reach 5 %")
    near = ch11.trust_sentence(d, np.full(1000, 0.03), 0.5)
    assert near.startswith("even among the inputs nearest to the training data (within 0.39 of it) the 99th percentile")
    assert near.endswith("exceeds 1 % (the largest error: 3 %)")
    with pytest.raises(ValueError, match="distance and rel_err"):
        ch11.trust_sentence(d[:10], np.zeros(10), 0.5)
    z = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 3.0]])
    np.testing.assert_allclose(ch11.nearest_distance([[0.0, 1.0]], z), [1.0])
    assert ch11.training_spacing(z) == 1.0     # nearest others: 1, 1, 3


def test_fig_uq_trust_draws_and_refuses_bad_shapes():
    from cranelib.figures.uq import fig_uq_trust

    rng = np.random.default_rng(0)
    d = rng.uniform(0, 3, 500)
    fig = fig_uq_trust(d, 1e-3 * (1 + d ** 3), 0.6, outside=d > 2.5)
    assert fig.axes[0].get_yscale() == "log" and len(fig.axes[0].lines) >= 2
    with pytest.raises(ValueError, match="distance and rel_err"):
        fig_uq_trust(d, d[:10], 0.6)


# ------------------------------------------------------------------ chapter 2: the Monte Carlo reproduced, not its cost
def test_ch02_cost_words_and_verdict_on_both_sides():
    from cranelib.book.chapters import ch02_simulation as ch02

    assert ch02.cost_words(0.5, 1000, 800.0, 1000) == "1,600 times less per configuration than the paper's"
    assert ch02.cost_words(0.17, 200, 800.0, 1000).startswith("940 times less")       # per configuration
    assert ch02.cost_words(401.0, 1000, 800.0, 1000) == "about the paper's cost per configuration"   # factor 1.995
    assert ch02.cost_words(399.0, 1000, 800.0, 1000).startswith("2 times less")
    assert ch02.cost_words(1601.0, 1000, 800.0, 1000) == "2 times more per configuration than the paper's"
    with pytest.raises(ValueError, match="seconds = 0"):
        ch02.cost_words(0, 1000, 800.0, 1000)
    v = ch02.verdict(1000, 0.5, 800.0, 1000, 200.19, 1.0422)
    assert v.startswith("1000 configurations simulated in 0.50 s") and "the Monte Carlo is reproduced, its cost is not" in v
    assert not v.startswith("Reproduced") and v.endswith("peaks at 200.2 mm, a dynamic amplification of 1.042.")
    assert "the Monte Carlo and its cost are reproduced" in ch02.verdict(1000, 600.0, 800.0, 1000, 200.0, 1.04)


# ------------------------------------------------------------------ the scorecard: one definition of the covariance's last step
def test_scorecard_defines_the_covariance_step_once_as_its_row_does():
    import json
    from pathlib import Path

    from cranelib.book.scorecard import CLAIM_NOTES
    from cranelib.paper.numbers import CLAIMS

    row = next(c for c in CLAIMS if c.id == "kl_cov_last_step")
    statement = row.describe(n_step=50, n_last=1000)
    assert "over its last 50 curves, to Ns = 1000" in statement
    note = CLAIM_NOTES["kl_cov"]
    assert "the one its statement names" in note and "over the last curves of its grid" in note
    assert "quick profile" not in note      # the note holds whatever the profile
    nb = json.loads((Path(__file__).resolve().parents[2] / "book" / "08_scorecard.ipynb").read_text())
    md = "".join("".join(c["source"]) for c in nb["cells"] if c["cell_type"] == "markdown")
    assert "over the last curves of its grid (the step its statement names)" in md


# ------------------------------------------------------------------ chapters 1 and 7: one account of the paper scheme's order
def test_chapters_1_and_7_state_the_paper_schemes_order_alike():
    import json
    from pathlib import Path

    book = Path(__file__).resolve().parents[2] / "book"

    def md(name):
        nb = json.loads((book / name).read_text())
        import re

        return re.sub(r"\s+", " ", " ".join("".join(c["source"]) for c in nb["cells"] if c["cell_type"] == "markdown"))

    ch1, ch7 = md("01_model.ipynb"), md("07_verification.ipynb")
    for text in (ch1, ch7):   # the measured orders (2 at coarse steps, lower at fine ones) contradict "only first order"
        assert "only first-order consistent for this time-varying system" in text
        assert "only first order for" not in text
    assert "at coarse steps the second-order term still dominates" in ch1


# ------------------------------------------------------------------ chapter 9: the schemes' errors said once, the verdict from them
def test_ch09_scheme_sentences_on_both_sides():
    from cranelib.book.wording import scheme_matters_phrase, two_values_phrase

    same = two_values_phrase("Err(10)", ("the implicit scheme", "the paper scheme"), (1.3696e-5, 1.3679e-5))
    assert same == "the implicit scheme and the paper scheme give the same Err(10), 1.37 × 10⁻⁵"   # not twice
    assert scheme_matters_phrase(3.2e-4, 1.3696e-5, 1.3679e-5) == "the choice of scheme is immaterial for the surrogate"
    assert scheme_matters_phrase(0.011, 1.0, 1.0) == "the choice of scheme shows in the curves, which the surrogate learns"
    assert scheme_matters_phrase(0.001, 1.0, 0.89).endswith("shows in the truncation errors, which the surrogate learns")
    assert "immaterial" in scheme_matters_phrase(0.0099, 1.0, 0.91)
    assert "the curves and the truncation errors" in scheme_matters_phrase(0.02, 1.0, 0.5)
    import json
    from pathlib import Path

    nb = json.loads((Path(__file__).resolve().parents[2] / "book" / "09_beyond.ipynb").read_text())
    md = "".join("".join(c["source"]) for c in nb["cells"] if c["cell_type"] == "markdown")
    assert "{glue:text}`err_a_sci` and {glue:text}`err_b_sci`" not in md and "{glue:text}`scheme_errs`" in md


# ------------------------------------------------------------------ chapter 12: one wall time, split into the table's parts
def test_ch12_wall_split_on_both_sides():
    from cranelib.book.chapters import ch12_scale as ch12

    t = {"compute_s": 16.9, "kl_s": 2.91}
    assert ch12.wall_split(34.5, t) == ("34.5 s in all: 16.9 s on the cluster, 2.91 s for the eigen-solve on the driver "
                                        "and 14.7 s starting and stopping the LocalCluster and its store")
    assert ch12.wall_split(20.5, t) == "20.5 s in all: 16.9 s on the cluster and 2.91 s for the eigen-solve on the driver"
    assert "starting and stopping" in ch12.wall_split(20.9, t)     # a rest of 1.09 s: 5.2 % of the total
    with pytest.raises(ValueError, match="total_s = 0"):
        ch12.wall_split(0.0, t)
