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
    assert edge.startswith("no single")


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
