"""Generated sentences choose their wording from their numbers: both sides of every threshold."""

import numpy as np
import pytest

from cranelib.book import wording as w


@pytest.mark.parametrize("observed, expect", [(2.02, "keeps the second order (2.02)"), (1.71, "keeps the second"),
                                              (0.69, "falls to an observed order of 0.69 (not 2)"), (1.69, "observed order of 1.69")])
def test_order_phrase(observed, expect):
    assert expect in w.order_phrase(observed, 2.0)


def test_stop_phrase_is_words_not_a_code():
    assert w.stop_phrase("validation", max_fail=6) == ("early stopping: the validation error had not improved for 6 "
                                                        "epochs in a row")
    assert "cap of 150 epochs" in w.stop_phrase("epochs", epochs=150)
    assert "'weird'" in w.stop_phrase("weird")


def test_worst_coordinate_phrase_does_not_repeat_itself():
    assert w.worst_coordinate_phrase([0.99, 0.5, 0.041]) == "the last one 0.041, which is also the worst"
    s = w.worst_coordinate_phrase([0.99, 0.041, 0.5])
    assert s == "the last one 0.5 (the worst: coordinate 2, 0.041)" and s.count("0.041") == 1


def test_dominance_phrase_both_sides():
    labels = [f"configuration {i}" for i in range(4)]
    one = w.dominance_phrase([1.0, 1.0, 1.0, 97.0], labels)
    assert one.startswith("one configuration dominates") and "configuration 3 carries 97%" in one
    assert "25.0 with it and 1.00 without it" in one
    none = w.dominance_phrase([1.0, 1.0, 1.0, 2.0], labels)
    assert none.startswith("no single configuration dominates") and "40%" in none
    edge = w.dominance_phrase([1.0, 1.0], labels[:2])  # exactly half: not "dominates"
    assert edge.startswith("no single") and "50.0%" in edge
    just = w.dominance_phrase([0.496, 0.504], labels[:2])  # more than half, though it rounds to 50 %
    assert just.startswith("one configuration dominates") and "carries 50.4% of it" in just
    single = w.dominance_phrase([2.0], labels[:1])  # a one-row set: no "nan without it"
    assert single == "the testing set holds one configuration, configuration 0: its MSE is 2.00" and "nan" not in single


@pytest.mark.parametrize("r2, r2_kl, start", [(0.9999, 0.99999, "almost all of the remaining error is the network's"),
                                              (0.9999, 0.99991, "almost all of the remaining error is the truncation's"),
                                              (0.9999, 0.99995, "the truncation carries 50%")])
def test_error_share_phrase(r2, r2_kl, start):
    assert w.error_share_phrase(r2, r2_kl).startswith(start)


def test_verdict_word():
    assert w.verdict_word(0.99971, 0.9997) == "meets" and w.verdict_word(0.99969, 0.9997) == "falls short of"
    assert w.verdict_word(0.9997, 0.9997) == "meets"
    assert w.verdict_word(5.0, 4.0, higher_is_better=False) == "falls short of"


@pytest.mark.parametrize("x, text", [(5.58e-5, "5.58 × 10⁻⁵"), (9.999e-5, "1.00 × 10⁻⁴"), (0.0171, "0.0171"),
                                     (0.125, "0.125"), (192.08, "192"), (1234.5, "1234"), (12345.0, "1.23 × 10⁴"),
                                     (-3.2e-7, "-3.20 × 10⁻⁷"), (0.0, "0")])
def test_one_number_style(x, text):
    from cranelib.book.glue import fmt_sci

    assert fmt_sci(x) == text and "e-" not in fmt_sci(x) and "e+" not in fmt_sci(x)


def test_scorecard_note_on_r2_follows_the_kl_projection():
    from cranelib.book.scorecard import scorecard_notes

    def notes(kl):
        return scorecard_notes({"claims": [{"id": "r2_heldout", "holds": False, "value": 0.9977},
                                           {"id": "r2_heldout_kl_projection", "holds": None, "value": kl}]})
    assert "exceeds it, so the shortfall is the network's" in notes(0.99971)
    assert "even the KL projection alone" in notes(0.99969)
    assert scorecard_notes({"claims": [{"id": "r2_heldout", "holds": True, "value": 0.9999}]}) == "Every claim holds."


def _claims_of(**values):
    """A results dict judged on the paper's criteria: every judged claim holds (half its threshold for "<",
    the threshold for ">="), the others 1.0, unless given."""
    from test_claims import CONTEXT

    from cranelib.paper.numbers import CLAIMS
    from cranelib.studies.reproduce import claims_table

    v = {c.id: (c.threshold * (0.5 if c.op == "<" else 1.0) if c.op else 1.0) for c in CLAIMS}
    return {"claims": claims_table({**v, **values}, CONTEXT)}


def test_scorecard_counts_claims_only_and_sets_the_times_apart():
    from cranelib.book import scorecard as sc

    res = _claims_of(kl_err_p10=0.5, nn_mse_test=1.0, sim_time_1000_s=1e5)
    hold, judged, context = sc.claim_counts(res)
    assert (hold, judged) == (9, 11)  # Err(10) and the test MSE fail; the times, however slow, are not judged
    assert sc.count_sentence(res) == (f"{hold} of the 11 claims hold; {context} rows are context, and the 3 times "
                                      "are set apart (measurements, not claims).")
    assert not any(r["id"].startswith(("sim_time", "nn_train_time")) for r in sc.claim_rows(res))
    assert "sim_time_1000_s" not in sc.scorecard_table(res) and "kl_cov_last_step" in sc.scorecard_table(res)
    tab = sc.timing_table(res)
    assert "| 800 s | **100000 s** | 120 |" in tab  # ours / paper from the numbers
    fast = sc.timing_table(_claims_of(sim_time_1000_s=0.2695, nn_predict_time_1000_s=2.27e-3))
    assert "| 800 s | **270 ms** | 3.4 × 10⁻⁴ |" in fast and "| 300 ms | **2.27 ms** | 7.6 × 10⁻³ |" in fast
    # a results file from before the times became context (a timing row that "holds") is still not counted
    old = {"claims": [dict(c, holds=True) if sc.is_timing(c) else c for c in res["claims"]]}
    assert sc.claim_counts(old) == (hold, judged, context)
    assert "Every claim holds." == sc.scorecard_notes({"claims": [dict(c, holds=False) for c in sc.timing_rows(res)]})


def test_scorecard_statements_use_the_book_number_style():
    from cranelib.book.scorecard import _pretty

    assert _pretty("Err(15) < 1e-05; 1.5e+03; 0.001") == "Err(15) < 1 × 10⁻⁵; 1.5 × 10³; 0.001"


@pytest.mark.parametrize("s, ref, expect", [(2.0, 8.0, "4 times faster than X"), (2.0, 2.1, "about as fast as X"),
                                            (3.0, 2.0, "1.5 times slower than X"), (1.0, 0.95, "about as fast as X")])
def test_speed_phrase_both_sides(s, ref, expect):
    assert w.speed_phrase(s, ref, "X") == expect


def test_speed_phrase_refuses_non_positive_times():
    with pytest.raises(ValueError, match="must be positive"):
        w.speed_phrase(0.0, 1.0, "X")


@pytest.mark.parametrize("v, ref, expect", [(0.9999, 0.999, "a 10 times smaller error than X"),
                                            (0.999, 0.9999, "a 10 times larger error than X"),
                                            (0.99990, 0.999905, "about the error of X"),
                                            (1.0, 0.999, "a smaller error than X")])
def test_accuracy_phrase_both_sides(v, ref, expect):
    assert w.accuracy_phrase(v, ref, "X") == expect


# ------------------------------------------------------------------ chapter 10 (cranelib.book.chapters.ch10_surrogates)
def test_ch10_wording_follows_the_numbers_on_both_sides():
    from cranelib.book.chapters import ch10_surrogates as ch10

    assert ch10.paper_position_phrase(0.0) == "below every replicate"
    assert ch10.paper_position_phrase(1.0) == "above every replicate"
    assert ch10.paper_position_phrase(0.25) == "above 25% of the replicates"
    assert ch10.design_phrase(1.0, 0.5) == "lowers"
    assert ch10.design_phrase(1.0, 0.95) == "does not lower"
    assert ch10.design_phrase(1.0, float("nan")) == "cannot be compared on"


def test_ch10_failure_sentence_on_both_sides():
    from cranelib.book.chapters import ch10_surrogates as ch10

    assert ch10.failure_sentence([]) == "no held-out curve has a largest error above 5 times the median curve's"
    one = [{"row": 4, "max_error": 2e-4, "distance": 3.5, "z": {"m_c": 3.5}, "extreme_input": "m_c", "outside": []}]
    assert ch10.failure_sentence(one).startswith("1 held-out curve has a largest error above 5 times")
    assert "0.2 mm" in ch10.failure_sentence(one) and "m_c lies +3.50 σ" in ch10.failure_sentence(one)
    assert ch10.failure_sentence(one).endswith("inside the training domain")
    one[0]["outside"] = ["m_c", "l"]
    assert ch10.failure_sentence(one).endswith("outside the training domain in m_c, l")
    assert ch10.failure_sentence(one * 2).startswith("2 held-out curves have")


def test_ch10_verdict_text_on_both_sides():
    from cranelib.book.chapters import ch10_surrogates as ch10

    v = ch10.verdict_text([0.9998, 0.9999], 0.9997, "lm-mlp", 0.9995, 0.9995)
    assert v.startswith("Over 2 replicates") and "reaches R² ≥ 0.9997 in every one" in v
    assert v.endswith("the paper's training ranks first")
    v = ch10.verdict_text([0.9990, 0.9999, 0.9980], 0.9997, "gp", 0.9996, 0.9990)
    assert "in 1 of them" in v and v.endswith("gp ranks first (0.99960) ahead of the paper's training")
    assert "in none" in ch10.verdict_text([0.99], 0.9997, "gp", 0.9, 0.8)


def _records():
    recs = []
    for rep in range(3):
        for n, base in (("gp", 0.9), ("rbf", 0.8)):
            recs.append({"regressor": n, "replicate": rep, "r2": base + rep / 100, "fit_s": 1.0 + rep,
                         "max_error": 1e-3 * (rep + 1) * (2 if n == "rbf" else 1), "distance": np.array([1.0, 4.0]) + rep,
                         "mode_error_share": np.array([0.5, 0.3, 0.2])})
    return recs


def test_ch10_record_selections():
    from cranelib.book.chapters import ch10_surrogates as ch10

    rep = _records()
    assert ch10.values(rep, "r2", "gp") == [r["r2"] for r in rep if r["regressor"] == "gp"]
    assert ch10.values(rep, "r2", replicate=1) == [0.91, 0.81]
    assert ch10.per_regressor(rep, "fit_s", ["rbf", "gp"]) == {"rbf": [1.0, 2.0, 3.0], "gp": [1.0, 2.0, 3.0]}
    np.testing.assert_array_equal(ch10.pooled(rep, "distance", ["gp"])["gp"], [1, 4, 2, 5, 3, 6])
    assert ch10.medians(rep, "fit_s", ["gp"]) == {"gp": 2.0}
    assert ch10.one_per_regressor(rep, "r2", replicate=0) == {"gp": 0.9, "rbf": 0.8}
    assert ch10.worst_record(rep, "rbf")["replicate"] == 2


def test_ch10_tables_have_a_row_per_regressor():
    from cranelib.book.chapters import ch10_surrogates as ch10

    rep = _records()
    s = {n: {"median": 0.99, "q05": 0.98, "q95": 0.995, "worst": 0.97} for n in ("gp", "rbf")}
    for t in (ch10.summary_table(["gp", "rbf"], s, s, s), ch10.mode_share_table(rep, ["gp", "rbf"], p=3, k=2),
              ch10.learning_table([30, 60], {"gp": [0.1, 0.01], "rbf": [0.2, 0.1]}, {"gp": 60, "rbf": None}, ["gp", "rbf"]),
              ch10.velocity_table([{"regressor": "gp", "r2_fluctuation": 0.9, "r2": 0.99, "max_error": 1e-3},
                                   {"regressor": "rbf", "r2_fluctuation": 0.95, "r2": 0.99, "max_error": 1e-3}],
                                  {"gp": 0.99, "rbf": 0.98}),
              ch10.timing_table(["gp", "rbf"], {"gp": 1.0, "rbf": 0.5}, {"gp": 0.01, "rbf": 0.02}, 60, 3)):
        lines = t.splitlines()
        assert len(lines) == 4 and lines[2].startswith("| `") and lines[3].startswith("| `"), t
    assert "| 50% | 50% |" in ch10.mode_share_table(rep, ["gp"], p=3, k=1)   # mode 1, then modes 2–3 together
    assert "more than 60" in ch10.learning_table([30, 60], {"rbf": [0.2, 0.1]}, {"rbf": None}, ["rbf"])
    lines = ch10.velocity_table([{"regressor": "gp", "r2_fluctuation": 0.9, "r2": 0.99, "max_error": 1e-3},
                                 {"regressor": "rbf", "r2_fluctuation": 0.95, "r2": 0.99, "max_error": 1e-3}],
                                {"gp": 0.99, "rbf": 0.98}).splitlines()
    assert lines[2].startswith("| `rbf`")   # best velocity R² first


@pytest.mark.parametrize("kw, message", [
    (dict(p=10, n_samples=80, n_heldout=70, sizes=[30], design_n=40), "n_heldout = 70 is invalid"),
    (dict(p=30, n_samples=80, n_heldout=20, sizes=[30, 60], design_n=40), "p = 30 is invalid"),
])
def test_ch10_check_parameters_is_a_parameter_error(kw, message):
    from cranelib.book import ParameterError
    from cranelib.book.chapters import ch10_surrogates as ch10

    with pytest.raises(ParameterError, match=message):
        ch10.check_parameters(**kw)
    ch10.check_parameters(**{**kw, "p": 4, "n_heldout": 20})


# ------------------------------------------------------------------ chapter 11 (cranelib.book.chapters.ch11_uq)
def test_ch11_interval_verdict_both_sides():
    from cranelib.book.chapters import ch11_uq as ch11

    assert ch11.interval_verdict(1.0, 0.5, 1.5) == "inside"
    assert ch11.interval_verdict(1.6, 0.5, 1.5) == "outside"
    assert ch11.interval_verdict(0.4, 0.5, 1.5) == "outside"


def test_ch11_interaction_and_peak_wording_both_sides():
    from cranelib.book.chapters import ch11_uq as ch11

    assert ch11.interaction_wording(0.96) == "the inputs barely interact"
    assert ch11.interaction_wording(0.90) == "the inputs interact noticeably"
    assert ch11.peak_wording([1.0, 1.5, 1.2]) == "falls beyond it"
    assert ch11.peak_wording([1.0, 1.2, 1.5]) == "keeps growing to the end of the range"


def test_ch11_rare_and_estimate_wording_every_branch():
    from cranelib.book.chapters import ch11_uq as ch11

    assert ch11.rare_wording(1e-6, 2e-6, 1.5e-6, 0.3, 0.4).startswith("inside the direct interval, so")
    assert ch11.rare_wording(1e-6, 2e-6, 1e-9, 0.3, 0.4).startswith("far below the direct interval, because")
    assert ch11.rare_wording(1e-6, 2e-6, 1e-9, 0.5, 0.4) == "below the direct interval"
    assert ch11.rare_wording(1e-6, 2e-6, 1e-5, 0.5, 0.4) == "above the direct interval"
    assert ch11.estimate_wording(0.0, 0.0, 0.0, 4000) == "no exceedance in its 4,000 runs"
    assert ch11.estimate_wording(1e-6, 8e-7, 1.2e-6, 10, lambda x: f"{x:.1e}") == "P = 1.0e-06 (95 %: 8.0e-07 to 1.2e-06)"


def test_ch11_departure_wording_every_branch():
    from cranelib.book.chapters import ch11_uq as ch11

    assert ch11.departure_wording(np.nan, 3.0).startswith("never departs")
    assert "still inside" in ch11.departure_wording(2.0, 3.0)
    assert "still inside" in ch11.departure_wording(2.0, np.nan)
    assert "only after" in ch11.departure_wording(4.0, 3.0)


def test_ch11_summary_wording_both_sides():
    from cranelib.book.chapters import ch11_uq as ch11
    from cranelib.studies.uq import study

    good = ch11.summary_wording(0.003, True, True, 1e-6, 1.1e-6)
    assert good.startswith("The surrogate reproduces") and " and the ranking" in good and "agrees" in good
    bad = ch11.summary_wording(0.05, True, False, 1e-6, 0.0)
    assert "does not reproduce" in bad and " but the ranking" in bad and "finds no exceedance" in bad
    mixed = ch11.summary_wording(0.003, False, False, 1e-6, 1e-9)
    assert " but not the ranking" in mixed and "estimates 1e-09" in mixed
    assert "does not reproduce" in ch11.summary_wording(study.KS_AGREE, True, True, 1, 1)


def test_ch11_speed_regime_and_faster_wording_both_sides():
    from cranelib.book.chapters import ch11_uq as ch11

    assert ch11.speed_regime_wording(0.046) == "quasi-static"
    assert ch11.speed_regime_wording(0.3) == "dynamic"
    assert ch11.speed_regime_wording(0.9) == "near the first critical speed"
    assert ch11.speed_regime_wording(2.0) == "dynamic"
    assert ch11.faster_wording(1e-4, 1e-5) == "faster"
    assert ch11.faster_wording(1e-5, 1e-4) == "not faster"


def test_ch11_sobol_and_tail_wording_both_sides():
    from cranelib.book.chapters import ch11_uq as ch11

    assert ch11.sobol_wording([]) == "agree within their intervals for every input"
    assert ch11.sobol_wording(["m_b", "l"]) == "differ beyond their intervals for m_b, l"
    assert ch11.tail_summary(True) == "in the rare tail it held up here, and only the check shows that"
    assert ch11.tail_summary(False) == "in the rare tail it is wrong, and only the check shows it"


@pytest.mark.parametrize("kw, message", [
    (dict(n_heldout=990), "n_heldout = 990 is invalid"),
    (dict(n_uq_direct=200), "n_uq_direct = 200 is invalid"),
    (dict(sobol_n_base=100), "100"),
])
def test_ch11_check_parameters_is_a_parameter_error(kw, message):
    import cranelib as cl
    from cranelib.book import ParameterError
    from cranelib.book.chapters import ch11_uq as ch11

    good = dict(n_samples=1000, n_heldout=50, n_uq_direct=100, n_uq_surrogate=100, sobol_n_base=64, uq_seed=1)
    ch11.check_parameters(cl.InputDistribution(), **good)
    with pytest.raises(ParameterError, match=message):
        ch11.check_parameters(cl.InputDistribution(), **{**good, **kw})


# ------------------------------------------------------------------ chapter 12 (cranelib.book.chapters.ch12_scale)
def test_ch12_words_on_both_sides():
    from cranelib.book.chapters.ch12_scale import comparison_wording, phi_wording, scatter_wording, slope_wording

    assert scatter_wording(0.099, 0.05) == "within" and scatter_wording(0.101, 0.05) == "beyond"
    assert slope_wording(-0.3) == "consistent with" and slope_wording(-0.2) == "unlike"
    assert slope_wording(-0.8) == "unlike" and slope_wording(float("nan")) == "so not comparable with"
    assert phi_wording(0.09) == "agree closely with" and phi_wording(0.11) == "differ visibly from"
    assert comparison_wording(0.5, 1.0) == "smaller than" and comparison_wording(0.95, 1.0) == "close to"
    assert comparison_wording(1.2, 1.0) == "larger than"


def test_ch12_texts_and_verdict_follow_summarize():
    from test_sweep import _small_and_big

    from cranelib.book.chapters import ch12_scale as ch12
    from cranelib.studies.sweep.kl_study import compare_kl, summarize

    small, big = _small_and_big()
    d = compare_kl(small, big, k=2)
    numbers = summarize(small, big, [50, 100, 1000, 4000], [1.2, 1.1, 1.01, 1.0], k=2, p=2)
    texts = ch12.texts(numbers)
    verdict = ch12.verdict(numbers, small.n_samples, big.n_samples, [2, 3], [2, 4])
    assert texts["scatter_words"] == ch12.scatter_wording(d["eig_rel"].max(), d["scatter"])
    assert verdict.startswith(f"From {small.n_samples} to {big.n_samples} curves, Err(2) ")
    assert ch03_err(numbers) in verdict and "orders rise (2, 3 to 2, 4)" in verdict and "from 100 curves" in verdict
    assert texts["err_small"] == w.fmt_sci(numbers["err_small"]) and texts["slope"] == "not measurable (too few sizes)"
    assert texts["err_note"] == ("holds" if texts["err_words"] == "close to" else "is best checked on more curves")


def ch03_err(numbers):
    from cranelib.book.chapters.ch03_kl_convergence import err_change

    return err_change(numbers["err_small"], numbers["err_large"])


@pytest.mark.parametrize("before, after, expect", [
    (1.37e-5, 1.05e-4, "rises by a factor of 7.7"), (3.3e-5, 1.0e-4, "rises by a factor of 3"),
    (1.0e-4, 3.3e-5, "falls by a factor of 3"), (1.0e-4, 1.09e-4, "stays within 10%"),
    (1.0e-4, 0.92e-4, "stays within 10%"), (1.0e-4, 1.12e-4, "rises by a factor of 1.1"),
    (0.0, 1e-6, "rises from zero"), (0.0, 0.0, "stays within 10%")])
def test_err_change_on_both_sides(before, after, expect):
    from cranelib.book.chapters.ch03_kl_convergence import err_change

    assert err_change(before, after) == expect


def test_err_change_refuses_nan():
    from cranelib.book.chapters.ch03_kl_convergence import err_change

    with pytest.raises(ValueError, match="Err\\(p\\) = nan -> 0.1 is invalid"):
        err_change(float("nan"), 0.1)


@pytest.mark.parametrize("before, after, expect", [
    ([8, 9, 11], [9, 11, 13], "rise"), ([8, 9, 11], [8, 9, 12], "rise"), ([9, 11, 13], [8, 9, 11], "fall"),
    ([8, 9, 11], [8, 9, 11], "stay the same"), ([8, 10, 11], [9, 9, 11], "move both ways"),
    ([8, 9, None], [8, 9, 30], "fall"), ([8, 9, 30], [8, 9, None], "rise"), ([8, None], [8, None], "stay the same")])
def test_orders_change_on_both_sides(before, after, expect):
    from cranelib.book.chapters.ch03_kl_convergence import orders_change

    assert orders_change(before, after) == expect


def test_ch12_scale_sentence_never_claims_a_change_its_numbers_do_not_show():
    from cranelib.book.chapters import ch12_scale as ch12

    same = dict(p=10, err_small=1.0e-4, err_large=1.05e-4)
    s = ch12.scale_sentence(same, 1000, 100000, [9, 11, 14], [9, 11, 14])
    assert s == ("from 1000 to 100000 curves, Err(10) stays within 10% (1.00 × 10⁻⁴ to 1.05 × 10⁻⁴) and the "
                 "smallest orders stay the same (9, 11, 14 to 9, 11, 14)")
    s = ch12.scale_sentence(dict(p=10, err_small=3.3e-5, err_large=1.0e-4), 1000, 100000, [8, 10, 12], [9, 11, 14])
    assert "rises by a factor of 3 " in s and "orders rise (8, 10, 12 to 9, 11, 14)" in s
    s = ch12.scale_sentence(dict(p=10, err_small=1.37e-5, err_large=1.05e-4), 200, 2000, [8, 9, 11], [9, 11, 13])
    assert "rises by a factor of 7.7" in s and "factor of 3" not in s


def test_ch12_time_table_and_words():
    from cranelib.book.chapters import ch12_scale as ch12

    T = dict(compute_s=5.0, kl_s=0.5, simulate_s=6.0, accumulate_s=2.0, qoi_s=1.0, store_s=1.0)
    assert ch12.time_words(T) == "simulation (inputs and simulate_batch) takes most of the workers' time (60%)"
    T2 = {**T, "simulate_s": 3.0, "store_s": 2.5}
    assert ch12.time_words(T2) == "simulation (inputs and simulate_batch) is the largest share of the workers' time (35%)"
    assert ch12.time_words({**T, "simulate_s": 0.5, "store_s": 7.0}).startswith("storage (Zarr rows and moment nodes) takes most")
    tab = ch12.time_table(T)
    assert "| simulation (inputs and simulate_batch) | workers | 6\u00a0s | 60% |" in tab
    assert "| eigen-solve (Eq. 10, the sweep's KL) | driver | 500\u00a0ms | – |" in tab
    assert "| quantities of interest | workers | 40\u00a0ms | < 1% |" in ch12.time_table({**T, "qoi_s": 0.04})
    assert "| 0\u00a0ms | 0% |" in ch12.time_table({**T, "qoi_s": 0.0})
    with pytest.raises(ValueError, match="phases with some measured time"):
        ch12.time_words(dict.fromkeys(T, 0.0))


# ------------------------------------------------------------------ chapter 5 (cranelib.book.chapters.ch05_training)
def test_ch05_defaults_labels_and_verdict():
    import inspect

    from cranelib.book.chapters import ch05_training as ch05
    from cranelib.nn import LM_STOP, LMSettings, train_lm
    from cranelib.paper.numbers import PAPER

    sig = inspect.signature(train_lm).parameters  # what train_lm uses when given no settings
    settings, stop = sig["settings"].default, sig["stop"].default
    assert settings == LMSettings() and stop == LM_STOP
    assert ch05.lm_defaults() == {"mu": settings.mu, "mu_inc": settings.mu_inc, "max_fail": stop.max_fail}
    assert ch05.lm_defaults() == {"mu": 1e-3, "mu_inc": 10.0, "max_fail": 6}  # MATLAB trainlm's documented defaults
    assert ch05.row_labels({"index": [412], "z_max": [3.61], "z_input": ["m_c"]}) == [
        "configuration 412 (3.6 σ from the mean in m_c)"]
    bound = PAPER["mse_max"]
    mse = {"train": bound / 2, "val": bound * 2, "test": bound}   # the bound is strict: equal does not meet it
    assert ch05.n_meeting(mse) == 1
    v = ch05.verdict(mse, {k: bound / 10 for k in mse}, 7)
    assert "holds on the training set alone in KL" in v and "on all 3 sets on the normalized scale" in v and "best epoch 7" in v
    assert ch05.sets_phrase({"train": bound / 2, "val": bound * 2, "test": bound / 2}) == "the training and testing sets"
    assert ch05.sets_phrase({"train": bound, "val": bound, "test": bound}) == "none of the 3 sets"


# ------------------------------------------------------------------ the verdict box and the chapter plumbing
def test_verdict_box_glues_one_line_under_its_key(monkeypatch):
    import importlib

    g = importlib.import_module("cranelib.book.glue")   # the module (cranelib.book.glue the name is the function)

    seen = {}
    monkeypatch.setattr(g, "glue_text", lambda name, text: seen.update({name: text}))
    assert g.verdict_box("three of four hold.") is None   # a cell ending with it displays nothing
    assert seen == {g.VERDICT_KEY: "three of four hold."} and g.VERDICT_KEY == "verdict_box"
    g.verdict_box("gp ranks first (0.97)")                # a full stop added; a regressor's name keeps its case
    assert seen[g.VERDICT_KEY] == "gp ranks first (0.97)."
    for bad in ("", "  ", "two\nlines"):
        with pytest.raises(ValueError, match="verdict = .* is invalid"):
            g.verdict_box(bad)


def test_every_chapter_box_places_the_one_verdict_and_builds_it_once():
    import json
    from pathlib import Path

    from cranelib.book import VERDICT_KEY

    for path in sorted((Path(__file__).resolve().parents[2] / "book").glob("[01][0-9]_*.ipynb")):
        if path.stem == "00_intro":
            continue
        cells = json.loads(path.read_text())["cells"]
        md = "".join("".join(c["source"]) for c in cells if c["cell_type"] == "markdown")
        code = "".join("".join(c["source"]) for c in cells if c["cell_type"] == "code")
        assert ":::{admonition} In short\n:class: tip\n" in md and f"**Verdict** {{glue:text}}`{VERDICT_KEY}`" in md, path.name
        assert code.count("bu.verdict_box(") == 1 and '"verdict_box"' not in code, path.name


def test_parameter_errors_and_check_split():
    from cranelib.book import ParameterError, check_split, parameter_errors

    with pytest.raises(ParameterError, match="n_heldout = 1 is invalid"):
        check_split(100, 1)
    check_split(100, 50)
    with pytest.raises(ParameterError, match="^boom$"):
        with parameter_errors():
            raise ValueError("boom")
    with pytest.raises(TypeError):   # only a ValueError is the reader's
        with parameter_errors():
            raise TypeError("not a parameter")


def test_results_for_reads_the_build_file_or_says_where_it_came_from(tmp_path, monkeypatch):
    from cranelib.book import artifacts

    path = tmp_path / "results.json"
    fake = {"profile": "quick", "claims": [], "timings": {}, "settings": {}}
    monkeypatch.setattr(artifacts, "reproduce", lambda profile, seed, progress, crane: dict(fake, seed=seed,
                                                                                              crane=crane))
    res, origin = artifacts.results_for(str(path), "quick", 5, crane={})
    assert res["seed"] == 5 and res["crane"] == {} and origin == "computed here by `cranelib.studies.reproduce(profile='quick')`"
    assert path.is_file()   # written for the chapters after
    res, origin = artifacts.results_for(str(path), "quick", 5)
    assert origin == "read from the results file of this build (chapter 5's run)" and res["seed"] == 5
    res, origin = artifacts.results_for("", "quick", 6)
    assert res["seed"] == 6 and origin.startswith("computed here")


def test_surrogate_for_loads_a_matching_file_or_trains(tmp_path, monkeypatch):
    from types import SimpleNamespace

    from cranelib.book import artifacts

    calls = []
    monkeypatch.setattr(artifacts, "run_pipeline", lambda seed, progress, **s: calls.append((seed, progress, s))
                        or SimpleNamespace(surrogate="trained", timings={"train_s": 1.0}))
    monkeypatch.setattr(artifacts, "load_surrogate", lambda path, key: ("loaded", {"train_s": 2.0}) if path else (None, None))
    got = artifacts.surrogate_for({"p": 4}, 3, "", progress=True)
    assert (got.surrogate, got.timings, got.trained_here) == ("trained", {"train_s": 1.0}, True)
    assert calls == [(3, True, {"p": 4})] and got.origin == "trained in this chapter: no matching file from chapter 5"
    got = artifacts.surrogate_for({"p": 4}, 3, str(tmp_path / "s.npz"))
    assert (got.surrogate, got.trained_here, got.origin) == ("loaded", False, "loaded from the file chapter 5 saved")


# ------------------------------------------------------------------ chapter 3 (cranelib.book.chapters.ch03_kl_convergence)
def test_ch03_sentences_on_both_sides():
    from types import SimpleNamespace

    from cranelib.book.chapters import ch03_kl_convergence as ch03

    assert ch03.orders_text([3, None, 7]) == "3, unreachable, 7"
    assert ch03.printed_verdict([3, 5], [3, 5]).startswith("reproduce the paper's orders")
    assert ch03.printed_verdict([3, 6], [3, 5]).startswith("do not reproduce the paper's orders either")
    same = {"plain": [2, 3], "the paper scheme's curves": [2, 3], "the printed Eq. 5's curves": [9, 9]}
    assert ch03.variants_note(same, [2, 3]).endswith("on these curves they are set by the response, not by the numerics")
    assert ch03.variants_note({**same, "plain": [2, 4]}, [2, 3]).startswith("show how much")
    assert ch03.orders_verdict([3, 5], [3, 5]) == "agree with the paper's"
    assert ch03.orders_verdict([2, 4], [3, 5]) == "are smaller than the paper's"
    assert ch03.orders_verdict([2, 6], [3, 5]) == "differ from the paper's"
    assert ch03.orders_verdict([None, 4], [3, 5]) == "differ from the paper's"
    kl = SimpleNamespace(rank=8, n_samples=200, err=lambda q: {3: 1e-3, 5: 1e-5}[q])
    v = ch03.verdict(kl, [1e-2, 1e-4], [2, None], [3, 5])
    assert v == ("Err(p) < tolerance at the paper's orders: p = 3: holds, p = 5: holds; the smallest orders that "
                 "suffice on these 200 curves are 2, – (the paper names 3, 5; chapter 12 shows how they move with "
                 "the number of curves).")
    v = ch03.verdict(kl, [1e-4, 1e-6], [4, 9], [3, 5])
    assert "p = 3: does not hold, p = 5: does not hold" in v
    assert "p = 9: does not hold" in ch03.verdict(kl, [1e-2], [2], [9])   # beyond the rank


# ------------------------------------------------------------------ chapter 11: every departure, active learning
def test_ch11_outside_wording_names_every_departure():
    from cranelib.book.chapters import ch11_uq as ch11
    from cranelib.studies.uq.study import OutsideDirect

    none = OutsideDirect(exceedance_limits=(), n_limits=8, quantiles=(), ks={"u_max": 0.01, "daf": 0.004},
                         ks_daf_bound=0.01, rare=False)
    assert not none.any
    assert ch11.outside_wording(none).startswith("Every surrogate answer here lies inside the direct interval")
    some = OutsideDirect(exceedance_limits=(0.27, 0.31), n_limits=8, quantiles=(("u_max", 0.999), ("daf", 0.01),
                         ("daf", 0.99)), ks={"u_max": 0.01, "daf": 0.0513}, ks_daf_bound=0.01, rare=True)
    w = ch11.outside_wording(some)
    assert some.any and "at 2 of the 8 limits (270, 310 mm)" in w and "the 99.9 % quantile of the peak deflection" in w
    assert "the 1 %, 99 % quantiles of the DAF" in w and "its estimate at the rare limit" in w and "0.0513" in w
    assert "the bound is 0.01)" in w
    # the DAF's distance alone makes a departure
    ks_only = OutsideDirect((), 8, (), {"u_max": 0.0, "daf": 0.02}, 0.01, None)
    assert ks_only.any and ch11.outside_wording(ks_only).startswith("Every surrogate answer")


def test_ch11_reliability_verdict_both_sides():
    from types import SimpleNamespace as E

    from cranelib.book.chapters import ch11_uq as ch11

    d = E(prob=1e-3, lo=0.95e-3, hi=1.05e-3, n_direct=20000)
    good = E(prob=1.02e-3, lo=0.97e-3, hi=1.07e-3, n_direct=120)
    far = E(prob=1.2e-3, lo=1.1e-3, hi=1.3e-3, n_direct=100)       # 20 % off
    disjoint = E(prob=1.08e-3, lo=1.06e-3, hi=1.1e-3, n_direct=90)  # within 10 %, intervals apart
    v = ch11.reliability_verdict([(0.3, d, good), (0.35, d, good)])
    assert v.startswith("active learning agrees") and "at most 120 direct runs" in v and "at least 167 times" in v
    v = ch11.reliability_verdict([(0.3, d, good), (0.35, d, far), (0.41, d, disjoint)])
    assert v.startswith("active learning misses") and "at 2 of 3 limits (350, 410 mm)" in v
    assert "agrees with direct importance sampling at its limit (" in ch11.reliability_verdict([(0.3, d, good)])
    assert ch11.reliability_sentence([(0.3, d, good)]).startswith("Active learning agrees") and \
        ch11.reliability_sentence([(0.3, d, good)]).endswith(".")


def test_ch11_tails_sentence_both_sides():
    from cranelib.book.chapters import ch11_uq as ch11

    def row(fewest, q999, ks, err, p=10, trunc=0.02):
        return {"n_inside": {"fewest": fewest, "of": 8}, "targets": {"q999": q999}, "ks_daf": {"worst": ks},
                "max_rel_err_mc": {"worst": err}, "p": p, "ks_daf_truncation": {"worst": trunc}}

    s = ch11.tails_sentence({"paper": row(4, 0.0, 0.04, 0.22), "static": row(8, 1.0, 0.023, 0.02)})
    assert "at 8 of 8 limits (on the curves themselves: 4 of 8)" in s and "99.9 % quantile inside" in s
    assert "falls from 22 % to 2 %" in s and ("0.023 from the direct one (closer than the 0.04 of the same training on the curves themselves), "
                                                    "above the bound of 0.01") in s
    assert "the KL order alone (10 coordinates, exact) puts it 0.02 away." in s and "wider network" not in s
    s = ch11.tails_sentence({"paper": row(4, 0.0, 0.04, 0.02), "static": row(7, 0.5, 0.008, 0.03),
                             "static-p20-wide": row(6, 0.0, 0.012, 0.05, p=20, trunc=0.0063)})
    assert "99.9 % quantile outside" in s and "0.008 from the direct one (closer than the 0.04" in s and "below the bound of 0.01" in s
    assert "at 7 of 8 limits" in s and "rises from 2 % to 3 %" in s
    assert ("With 20 coordinates and a wider network the DAF distribution is 0.012 away, above the bound (the KL "
            "order alone: 0.0063), the exceedance inside at 6 of 8 limits and the 99.9 % quantile outside the direct "
            "interval.") in s
    several = {k: dict(v, n_replicates=20) for k, v in (("paper", row(3, 0.65, 0.08, 1.5)),
                                                         ("static", row(5, 0.95, 0.08, 0.13)))}
    s = ch11.tails_sentence(several)
    assert "before the KL (the worst of 20 replicates unless counted)," in s
    assert "its 99.9 % quantile inside the direct interval in 19 of 20 replicates, and" in s and "outside" not in s


def test_ch11_band_sentence_holds_fails_and_names_the_radii():
    from cranelib.book.chapters import ch11_uq as ch11
    from cranelib.studies.tails import BandCheck

    def bc(cov, cov_r):
        r = np.arange(6.0)
        return BandCheck("e", 0.95, 1.5, cov, 0.956, r, np.asarray(cov_r), np.linspace(5e-4, 3e-3, 6),
                         np.linspace(1e-4, 5e-4, 6), 500, 40, 1.0)

    s = ch11.band_sentence(bc(0.946, [1, 1, 0.925, 1, 0.95, 1]))
    assert s.startswith("The ensemble's stated 95 % band covers 94.6 % of the fresh curves' points (about as stated) "
                        "and 95.6 % of their peaks; along the rays its half-width grows from 0.1 % to 0.3 %")
    assert "covers at least 92.5 % of the peaks out to 5 sigma." in s
    assert "covers every peak out to 5 sigma." in ch11.band_sentence(bc(0.946, [1] * 6))
    assert ch11.band_scale_words(1.52) == "widens the members' spread 1.52 times"
    assert ch11.band_scale_words(0.823) == "narrows the members' spread to 0.823 of itself"
    # two binomial s.e. of 40 directions below 95 %: 88.1 %; the radius at 0 (one point) is not counted
    s = ch11.band_sentence(bc(0.90, [0.5, 1, 0.9, 0.875, 0.95, 0.80]))
    assert "(less than stated)" in s and s.endswith("covers too few peaks at 3, 5 sigma (less than 88.1 %).")
    assert "(more than stated)" in ch11.band_sentence(bc(0.99, [1] * 6))


# ------------------------------------------------------------------ chapter 7 (cranelib.book.chapters.ch07_verification)
def test_ch07_regimes_phrase_on_both_sides():
    from cranelib.book.chapters import ch07_verification as ch7
    from cranelib.paper.verification import OrderFit

    one = ch7.regimes_phrase((OrderFit(2.01, 0.0025, 0.04, 4),))
    assert one == "keeps the second order (2.01) over every step, Δt = 0.04 to 0.0025 s (4 pairs of steps)"
    off = ch7.regimes_phrase((OrderFit(1.5, 0.0025, 0.04, 4),))
    assert off.startswith("shows an observed order of 1.50 (not 2) over every step")
    two = ch7.regimes_phrase((OrderFit(2.01, 0.005, 0.04, 3), OrderFit(0.69, 0.0025, 0.005, 1)))
    assert two == ("has second order (2.01) from Δt = 0.04 to 0.005 s (3 pairs of steps), then falls to an "
                   "observed order of 0.69 from 0.005 to 0.0025 s (one pair of steps only)")
    up = ch7.regimes_phrase((OrderFit(1.0, 0.005, 0.04, 3), OrderFit(2.0, 0.0025, 0.005, 1)))
    assert "then rises to second order (2.00)" in up and up.startswith("has an observed order of 1.00")
    assert ch7.regimes_phrase(()) == "has no error above round-off to fit an order to"
    v = ch7.verdict_text((OrderFit(2.0, 0.0025, 0.04, 4),), (OrderFit(2.01, 0.005, 0.04, 3), OrderFit(0.69, 0.0025, 0.005, 1)))
    assert v.startswith("The implicit scheme keeps the second order (2.00)") and "the paper's scheme has second" in v


def test_ch07_scheme_phrase_says_it_once_or_per_quantity():
    from cranelib.book.chapters import ch07_verification as ch7
    from cranelib.paper.verification import OrderFit

    a, b = (OrderFit(2.00, 0.0025, 0.04, 4),), (OrderFit(2.01, 0.0025, 0.04, 4),)
    assert ch7.scheme_phrase(a, b) == ("keeps the second order over every step, Δt = 0.04 to 0.0025 s (4 pairs of "
                                       "steps): 2.00 for the displacement, 2.01 for the swing angle")
    two = (OrderFit(2.02, 0.01, 0.04, 2), OrderFit(1.25, 0.0025, 0.01, 2))
    s = ch7.scheme_phrase(a, two)
    assert s.startswith("keeps the second order (2.00) over every step") and "for the swing angle it has second" in s
    off = (OrderFit(1.0, 0.0025, 0.04, 4),)
    assert ch7.scheme_phrase(off, off).startswith("shows an observed order of 1.00 (not 2)")


def test_ch07_round_off_and_vibration_phrases():
    from cranelib.book.chapters import ch07_verification as ch7

    assert ch7.round_off_phrase({"a": [1e-3, 1e-5]}, 1e-12) == "none is here"
    assert ch7.round_off_phrase({"a": [1e-3, 1e-13], "b": [1e-12]}, 1e-12) == "2 are here"
    assert ch7.round_off_phrase({"a": [1e-13]}, 1e-12) == "1 is here"
    s = ch7.static_vibration_phrase(8.12e-5, 0.192, 0.61, 0.72)
    assert s.startswith("at most 0.081 mm (4.23 × 10⁻⁴ of the static deflection), strongest at 0.61 Hz, below")
    assert "at or above the bare girder's" in ch7.static_vibration_phrase(8.1e-5, 0.192, 0.8, 0.72)
    t = ch7.local_order_table([0.04, 0.02, 0.01], {"a": [16.0, 4.0, 2.0]})
    assert "| a | 2.00 | 1.00 |" in t and "0.04 → 0.02" in t


def test_ch10_paired_phrases_on_both_sides():
    from cranelib.book.chapters import ch10_surrogates as ch10
    from cranelib.studies.comparison import PairedInterval

    ahead = PairedInterval(0.02, 0.01, 0.03, 20, 0.95)
    covers = PairedInterval(0.02, -0.01, 0.05, 20, 0.95)
    behind = PairedInterval(-0.02, -0.03, -0.01, 20, 0.95)
    one = PairedInterval(0.02, float("nan"), float("nan"), 1, 0.95)
    assert ch10.paired_phrase(ahead) == "ahead by 0.02 (95 % interval 0.01 to 0.03)"
    assert ch10.paired_phrase(covers).startswith("not distinguishable at these replicates (difference 0.02")
    assert ch10.paired_phrase(behind).startswith("behind by 0.02")
    assert ch10.paired_phrase(one) == "one replicate, no interval (difference 0.02)"
    t = ch10.ranking_table(["gp", "rbf", "pce"], {("gp", "rbf"): ahead, ("rbf", "pce"): covers})
    assert "| `gp` − `rbf` | 0.02 | 0.01 to 0.03 | ahead |" in t
    assert "| `rbf` − `pce` | 0.02 | -0.01 to 0.05 | not distinguishable at these replicates |" in t
    v = ch10.verdict_text([0.99], 0.9997, "gp", 0.99, 0.9, "rbf", covers)
    assert v.endswith("paired over the replicates, gp against rbf: not distinguishable at these replicates "
                      "(difference 0.02, 95 % interval -0.01 to 0.05)")


def test_ch10_design_effects_on_both_sides():
    from cranelib.book.chapters import ch10_surrogates as ch10
    from cranelib.studies.comparison import PairedInterval

    r = {"lm-mlp-fast": PairedInterval(3.0, 2.0, 4.5, 5, 0.95), "gp": PairedInterval(1.6, 1.2, 2.1, 5, 0.95),
         "lm-mlp": PairedInterval(0.95, 0.92, 0.98, 5, 0.95), "rbf": PairedInterval(1.3, 0.8, 2.0, 5, 0.95),
         "pce": PairedInterval(0.5, 0.4, 0.7, 5, 0.95)}
    assert [ch10.design_effect_word(r[n]) for n in r] == ["lowers", "lowers", "barely changes",
                                                          "not distinguishable at these replicates", "raises"]
    s = ch10.design_effect_sentence("wide", r)
    assert s.startswith("The wide design lowers the far-tail error for lm-mlp-fast (3.00×, 95 % interval "
                        "2.00–4.50×), gp (1.60×")
    assert "; raises it for pce (0.50×" in s and "; barely changes it for lm-mlp (0.95×" in s and s.endswith(".")
    assert "; is not distinguishable from the random design at these replicates for rbf (1.30×" in s
    single = ch10.design_effect_sentence("sobol", {"gp": PairedInterval(2.0, float("nan"), float("nan"), 1, 0.95)})
    assert single == "The sobol design lowers the far-tail error for gp (2.00×)."
    worse = ch10.design_effect_sentence("lhs", {"gp": PairedInterval(0.5, 0.4, 0.6, 3, 0.95)})
    assert worse.startswith("The lhs design raises the far-tail error for gp (0.50×")
    assert "cannot be compared" in ch10.design_effect_sentence("lhs", {})
    t = ch10.design_table(["gp", "rbf"], ("random", "wide"), {"gp": np.array([0.002, 0.001]),
                                                             "rbf": np.array([0.004, 0.002])},
                          ["random", "wide"], {"wide": {"gp": r["gp"]}})
    assert "| `gp` | 2 | 1.60× (1.20–2.10) |" in t and "| `rbf` | 4 | no far-tail input |" in t


def test_ch10_mode_shares_are_means_that_add_to_one():
    from cranelib.book.chapters import ch10_surrogates as ch10

    rep = [{"regressor": "gp", "mode_error_share": np.array([0.9, 0.05, 0.05])},
           {"regressor": "gp", "mode_error_share": np.array([0.1, 0.1, 0.8])},
           {"regressor": "gp", "mode_error_share": np.array([0.2, 0.7, 0.1])}]
    # medians 0.2, 0.1, 0.1 (sum 0.4); means 0.4, 0.283, 0.317 (sum 1)
    t = ch10.mode_share_table(rep, ["gp"], 3)
    assert "| `gp` | 40% | 28% | 32% |" in t
    t2 = ch10.mode_share_table(rep, ["gp"], 3, k=1)
    assert "| `gp` | 40% | 60% |" in t2


def test_ch10_learning_replicates_and_truncation_phrases():
    from cranelib.book.chapters import ch10_surrogates as ch10

    both = ch10.learning_replicates_phrase([50, 100, 200, 400, 950], 5, [950], 20)
    assert both.startswith("at 50, 100, 200 and 400 simulations, 5 replicates of the learning curve's own (in "
                           "each, nested training sets")
    assert both.endswith("; at 950, the replicate study's 20 replicates above (the same fits, so the same "
                         "numbers; not fitted again)")
    alone = ch10.learning_replicates_phrase([30, 60], 1, [], 2)
    assert alone.startswith("at each size, 1 replicate of the learning curve's own (") and "replicate study's" not in alone
    only = ch10.learning_replicates_phrase([60], 1, [60], 1)
    assert only == "at 60, the replicate study's 1 replicate above (the same fits, so the same numbers; not fitted again)"
    assert ch10.learning_replicates_phrase([30, 60], 3, [30], 2).startswith("at 60 simulations, 3 replicates of the")
    rec = [{"n_train": n, "replicate": k, "regressor": g} for n, ks in ((30, [0]), (60, [0, 1, 2])) for k in ks
           for g in ("gp", "rbf")]
    assert ch10.replicate_counts(rec, [30, 60]) == [1, 3]
    t = ch10.learning_table([30, 60], {"gp": [0.1, 0.01]}, {"gp": 60}, ["gp"], [1, 3])
    assert "R² fl. at 30 (median of 1) | R² fl. at 60 (median of 3) |" in t
    assert "(median of 5)" in ch10.learning_table([30, 60], {"gp": [0.1, 0.01]}, {"gp": 60}, ["gp"], 5)
    with pytest.raises(ValueError, match="n_lc"):
        ch10.learning_table([30, 60], {"gp": [0.1, 0.01]}, {"gp": 60}, ["gp"], [1])
    assert ch10.truncation_phrase(16, 8, 10) == ("p = 16 KL terms for the velocity and p = 8 for the displacement on "
                                                 "the same training curves; the displacement surrogates above use "
                                                 "p = 10, more terms than the rule gives, the chapter's parameter")
    assert ch10.truncation_phrase(16, 10, 10).endswith("p = 10, the order the rule gives")
    assert "fewer terms" in ch10.truncation_phrase(16, 8, 4)


# ------------------------------------------------------------------ the number style and the "What we learned" page
@pytest.mark.parametrize("x, text", [(0.99949, "0.99949"), (0.9987, "0.9987"), (0.966, "0.966"), (0.700, "0.700"),
                                     (0.93678, "0.937"), (1.0, "1.00"), (1.2e-5, "1.20 × 10⁻⁵")])
def test_near_one_keeps_the_distance_from_one(x, text):
    from cranelib.book.glue import fmt_sci

    assert fmt_sci(x, near_one=True) == text


def test_fmt_pct():
    from cranelib.book.glue import fmt_pct

    assert fmt_pct(0.0829) == "8.3 %" and fmt_pct(0.000377) == "0.038 %" and fmt_pct(0.5) == "50 %"


def test_two_values_phrase_prints_a_number_once():
    same = w.two_values_phrase("Err(10)", ("the implicit scheme", "the paper scheme"), (1.3696e-5, 1.3679e-5))
    assert same == "the implicit scheme and the paper scheme give the same Err(10), 1.37 × 10⁻⁵"
    diff = w.two_values_phrase("Err(10)", ("the implicit scheme", "the paper scheme"), (1.37e-5, 1.41e-5))
    assert diff == "the implicit scheme gives Err(10) = 1.37 × 10⁻⁵ and the paper scheme 1.41 × 10⁻⁵"


def test_ch11_estimate_wording_does_not_repeat_the_stated_count():
    from cranelib.book.chapters import ch11_uq as ch11

    assert ch11.estimate_wording(0.0, 0.0, 0.0, 4000, runs_stated=4000) == "no exceedance in any of them"
    assert ch11.estimate_wording(0.0, 0.0, 0.0, 3100, runs_stated=4000) == "no exceedance in its 3,100 runs"


def test_ch05_verdict_is_a_capitalized_sentence_with_the_bound_as_given():
    from cranelib.book.chapters import ch05_training as ch05

    v = ch05.verdict({"a": 1.0, "b": 1.0, "c": 1.0}, {"a": 0.0, "b": 0.0, "c": 0.0}, 3)
    assert v.startswith("The paper's MSE < 1 × 10⁻⁴ holds on none of the 3 sets") and v.endswith(".")


def test_learned_model_finding_both_sides():
    from builder import learned as L

    small = L.model_finding({"mf_diff": 0.004, "mf_peak_ratio": 1.001})
    assert "less than 1 %" in small and "simpler model would serve" in small
    vib = L.model_finding({"mf_diff": 0.0829, "mf_peak_ratio": 0.99962})
    assert "up to 8.3 % of its peak" in vib and "agree within 0.038 %" in vib and "vibration more than its peak" in vib
    peak = L.model_finding({"mf_diff": 0.05, "mf_peak_ratio": 0.96})
    assert "and the peak itself by 4.0 %" in peak and "vibration" not in peak


def test_learned_kl_quantities_finding_every_branch():
    from builder import learned as L

    worse = L.kl_quantities_finding({"p": 10, "err_displacement": 1e-5, "err_velocity": 2e-3, "err_acceleration": 0.18})
    assert "far worse" in worse and "Err(10) = 1.00 × 10⁻⁵" in worse
    alike = L.kl_quantities_finding({"p": 8, "err_displacement": 1e-5, "err_velocity": 2e-5, "err_acceleration": 5e-5})
    assert "about as well" in alike and "far worse" not in alike
    mixed = L.kl_quantities_finding({"p": 8, "err_displacement": 1e-5, "err_velocity": 2e-5, "err_acceleration": 5e-3})
    assert "different rates" in mixed


def test_learned_replicates_and_design_findings():
    from builder import learned as L

    v = {"n_rep": 1, "lm_fl_med": 0.99949, "paper_position": "above 40% of the replicates", "best": "gp",
         "best_fl_med": 0.99987}
    s = L.replicates_finding(v)
    assert "1 new Monte Carlo sample," in s and "0.99949" in s and "gp ranks first (0.99987)" in s
    s = L.replicates_finding({**v, "n_rep": 5, "best": "lm-mlp"})
    assert "5 new Monte Carlo samples" in s and "no other regressor ranks above it" in s
    d = L.design_finding({"wide_effect": "The wide design lowers the far-tail error for lm-mlp (3.10×); raises it "
                                         "for gp (0.62×)."})
    assert d == ("At equal cost and against the paper's random training design, the wide design lowers the far-tail "
                 "error for lm-mlp (3.10×); raises it for gp (0.62×).")
    with pytest.raises(KeyError):  # the old values of chapter 10 are not read: the page falls back on its verdict
        L.design_finding({"wide_verdict": "does not lower", "tail_wide_mm": 61.6, "tail_random_mm": 58.4})


def test_learned_uq_finding_both_sides():
    from builder import learned as L

    v = {"ks_u": 0.004, "sobol_verdict": "agree within their intervals for every input",
         "tail_summary": "in the rare tail it held up here, and only the check shows that"}
    assert "within the 0.01 taken as agreement" in L.uq_finding(v)
    assert "beyond the 0.01 taken as agreement" in L.uq_finding({**v, "ks_u": 0.02})


def test_learned_tails_finding_from_the_chapters_clauses():
    from builder import learned as L
    from cranelib.book.chapters import ch11_uq as ch11
    from cranelib.studies.tails import BandCheck

    def row(ks, p):
        return {"n_inside": {"fewest": 8, "of": 8}, "ks_daf": {"worst": ks}, "p": p}

    short = ch11.tails_short({"static": row(0.023, 10), "static-p20-wide": row(0.0073, 20)})
    assert short == ("dividing the curves by their static deflection puts the exceedance inside the direct interval at "
                     "8 of 8 limits; the DAF distribution lies 0.023 from the direct one with 10 KL coordinates, "
                     "0.0073 from the direct one with 20 KL coordinates (agreement: below 0.01)")
    bc = BandCheck("e", 0.95, 1.5, 0.946, 0.956, np.arange(6.0), np.ones(6), np.ones(6), np.ones(6), 500, 40, 1.0)
    f = L.tails_finding({"tails_short": short, "band_short": ch11.band_short(bc)})
    assert f.startswith("In the tails, dividing the curves") and f.endswith(
        "an ensemble's stated 95 % band covers 94.6 % of fresh curves' points and 95.6 % of their peaks.")


def test_learned_girder_finding_and_the_chapters_own_sentences():
    from builder import learned as L

    g = L.girder_finding({"certified_words": "1 of the 3 designs is certified", "curve_words": "is nearly flat",
                          "v_first": 0.4, "v_last": 3.0, "mass_first": 893.9, "mass_last": 899.0,
                          "cost_words": "about as many direct runs as"})
    assert "1 of the 3 designs is certified" in g and "mass is nearly flat from 0.4 to 3 m/s (894 to 899 kg/m)" in g
    assert L.reliability_finding({"rel_verdict": "active learning misses it"}) == "Active learning misses it."
    assert L.scale_finding({"n_sweep": 2000, "verdict_box": "From 200 to 2000 curves, Err(10) rises"}) == (
        "From 200 to 2000 curves, Err(10) rises.")


def test_learned_page_falls_back_without_stating_a_number_it_did_not_read():
    from builder import learned as L

    page = L.learned_page({"09_beyond": {"verdict_box": "the chapter's own verdict"}}, "quick")
    assert "Chapter 9 finds: the chapter's own verdict." in page
    assert "Chapter 13 was not executed in this build." in page and "[chapter 13](13_design.ipynb)" in page
    assert page.count("\n- **") == len(L.FINDINGS)
    assert "`quick` profile" in L.learned_page({}, "quick") and "paper's sizes" in L.learned_page({}, "paper")


def test_learned_reads_glued_values_from_an_executed_notebook(tmp_path):
    import json

    from builder import learned as L

    rec = "application/papermill.record/"
    cells = [{"cell_type": "code", "outputs": [
        {"output_type": "display_data", "metadata": {"scrapbook": {"name": "mf_diff", "mime_prefix": rec}},
         "data": {rec + "text/plain": "0.0829"}},
        {"output_type": "display_data", "metadata": {"scrapbook": {"name": "best", "mime_prefix": rec}},
         "data": {rec + "text/plain": "'gp'"}},
        {"output_type": "display_data", "metadata": {"scrapbook": {"name": "fig", "mime_prefix": rec}},
         "data": {rec + "text/plain": "<IPython.core.display.Image object>"}}]}]
    (tmp_path / "nb.ipynb").write_text(json.dumps({"cells": cells}))
    assert L.glued_values(tmp_path / "nb.ipynb") == {"mf_diff": 0.0829, "best": "gp"}
    assert L.glued_values(tmp_path / "absent.ipynb") == {}


def test_largest_share_phrase_names_the_first_coordinate_only_when_it_is_not_the_largest():
    assert w.largest_share_phrase([0.96, 0.03, 0.01]) == "KL coordinate 1 carries the largest share, 96 %"
    s = w.largest_share_phrase([0.30, 0.29, 0.41])
    assert s == "KL coordinate 3 carries the largest share, 41 % (the first coordinate 30 %)"
    with pytest.raises(ValueError, match="shares"):
        w.largest_share_phrase([np.nan, 0.5])


def test_needed_words_on_every_side():
    from cranelib.book.chapters import ch10_surrogates as ch10
    from cranelib.studies.comparison import paired_interval

    assert ch10.needed_words(paired_interval([0.4])) == "–"
    assert ch10.needed_words(paired_interval([1.0, -1.0])) == "more than 100,000"
    assert ch10.needed_words(paired_interval([5.0, 5.1, 4.9, 5.05])) == "decided at 4"
    assert ch10.needed_words(paired_interval([0.3, -0.5, 1.2, 0.1, -0.2])).startswith("about ")
