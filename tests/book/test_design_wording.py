"""Chapter 13's sentences, each on both sides of its thresholds."""

from __future__ import annotations

from cranelib.book.chapters import ch13_design as ch


def test_cost_wording():
    assert ch.cost_wording(1000, 1500) == "1.5 times fewer direct runs than"
    assert ch.cost_wording(1000, 1490) == "about as many direct runs as"
    assert ch.cost_wording(1500, 1000) == "1.5 times more direct runs than"
    assert ch.cost_wording(1490, 1000) == "about as many direct runs as"
    assert ch.cost_wording(0, 10) == "an unmeasured number of direct runs against"


def test_time_wording():
    assert ch.time_wording(7.9, 10.0) == "less wall time than"
    assert ch.time_wording(8.0, 10.0) == "about the wall time of"
    assert ch.time_wording(12.5, 10.0) == "about the wall time of"
    assert ch.time_wording(12.6, 10.0) == "more wall time than"


def test_accuracy_wording():
    assert ch.accuracy_wording(0.01) == "within 1 %"
    assert ch.accuracy_wording(0.011) == "within 5 %"
    assert ch.accuracy_wording(0.05) == "within 5 %"
    assert ch.accuracy_wording(0.071) == "off by up to 7 %"
    assert ch.accuracy_wording(float("nan")) == "not measured"


def test_certified_and_curve_wording():
    assert ch.certified_wording(8, 8) == "every one of the 8 designs is certified"
    assert ch.certified_wording(1, 1) == "the design is certified"
    assert ch.certified_wording(7, 8) == "7 of the 8 designs are certified"
    assert ch.certified_wording(1, 3) == "1 of the 3 designs is certified"
    assert ch.curve_wording(100.0, 101.9) == "is nearly flat"
    assert ch.curve_wording(100.0, 106.0) == "rises by 6 %"
    assert ch.curve_wording(100.0, 95.0) == "falls by 5 %"


def test_inertia_wording_and_verdict():
    assert ch.inertia_wording(1.009, 1.0) == "changes it by less than 1 %"
    assert ch.inertia_wording(1.04, 1.0) == "adds 4 % to it"
    assert ch.inertia_wording(0.96, 1.0) == "takes 4 % off it"
    v = ch.verdict(2, 2, "4.8 times fewer direct runs than", 893.9, 947.9, 0.4, 3.0)
    assert v == ("Every one of the 2 designs is certified by direct simulation; the lightest girder goes from 894 kg/m "
                 "at 0.4 m/s to 948 kg/m at 3 m/s; the surrogate route took 4.8 times fewer direct runs than "
                 "bisection on the solver.")
    t = ch.time_sentence(53.0, 16.0, 3, 8)
    v = ch.verdict(1, 2, "4.8 times fewer direct runs than", 893.9, 947.9, 0.4, 3.0, t, "the mass rises with every step")
    assert v.startswith("1 of the 2 designs is certified") and "3 m/s; the mass rises with every step; the surrogate" in v
    assert v.endswith("bisection on the solver, in 53 s of wall time against the peer's 128 s (2.4 times shorter; "
                      "the peer's measured at 3 of the 8 speeds and scaled to all 8).")


def test_time_sentence_states_both_times_and_how_the_peers_was_obtained():
    # 53 s against 3 speeds x 16 s scaled to 3 speeds: 48 s -> 1.1 times as long, not "about the wall time"
    assert ch.time_sentence(53.0, 16.0, 3, 3) == ("53 s of wall time against the peer's 48 s (1.1 times as long; "
                                                  "the peer's measured at every speed)")
    assert "(about as long;" in ch.time_sentence(52.0, 16.0, 3, 3)        # 52 / 48 = 1.083, within 10 %
    assert "(about as long;" in ch.time_sentence(44.0, 16.0, 3, 3)        # 44 / 48 = 0.917
    assert "(1.1 times shorter;" in ch.time_sentence(43.0, 16.0, 3, 3)    # 43 / 48 = 0.896
    assert "scaled to all 8" in ch.time_sentence(53.0, 16.0, 3, 8)
    assert ch.time_sentence(0.0, 16.0, 3, 8) == "an unmeasured wall time"


def test_overhead_wording_on_both_sides():
    # 400 runs of 0.5 ms in 50 s: the solver 0.4 %, the GP more than 99 %
    assert ch.overhead_wording(50.0, 0.2) == "the GP's own fitting and prediction take more than 99 % of the learning time"
    assert ch.overhead_wording(50.0, 0.6) == ("the GP's own fitting and prediction take 99 % of the learning time, the "
                                              "solver's runs the rest")   # 1.2 % solver: not "more than 99 %"
    assert ch.overhead_wording(50.0, 5.0).startswith("the GP's own fitting and prediction take 90 %")
    assert ch.overhead_wording(50.0, 40.0) == "the solver's runs take 80 % of the learning time, the GP's own work the rest"
    assert ch.overhead_wording(50.0, 60.0).startswith("the solver's runs take 100 %")
    assert ch.overhead_wording(0.0, 1.0) == "the split of the learning time was not measured"


def test_timed_model_splits_the_solver_time_by_runs():
    import numpy as np

    m = ch.TimedModel(lambda X, params: np.ones(len(X)))
    for n in (3, 3, 4):
        m(np.zeros((n, 5)), None)
    assert m.runs == 10 and [r for r, _ in m.calls] == [3, 3, 4]
    assert m.seconds(6) == m.calls[0][1] + m.calls[1][1] and m.seconds() == sum(s for _, s in m.calls)
    assert m.seconds(0) == 0.0


def test_shape_wording_names_a_lighter_faster_design_and_the_governing_one():
    v = [0.2, 1.0, 2.5, 3.0]
    rising = ch.shape_wording(v, [890, 900, 940, 948])
    assert rising == "the mass rises with every speed step and the fastest design, the heaviest, governs"
    # 2.5 m/s heavier than 3.0 m/s by 0.42 %: inside the 1.0 % the certificates leave
    dip = ch.shape_wording(v, [890, 900, 952, 948])
    assert dip.startswith("not at every step (2.5 m/s needs 0.4 % more than 3 m/s, within the 1.0 % the certificates")
    assert dip.endswith("), and the design at 2.5 m/s (952 kg/m), the heaviest, governs")
    # a 2 % step down: outside the tolerance, said so
    big = ch.shape_wording(v, [890, 900, 967, 948])
    assert "needs 2.0 % more than 3 m/s, more than the 1.0 %" in big and "at 2.5 m/s (967 kg/m), the heaviest" in big
    assert ch.shape_wording([0.4], [900]) == "the fastest design, the heaviest, governs"
    # the largest step down is named, not the first
    assert "1 m/s needs 3.0 % more than 3 m/s" in ch.shape_wording(v, [890, 970, 950, 941.7])
    assert abs(1 / 0.995 ** 2 - 1 - 0.01005) < 1e-4     # the tolerance the sentence prints as 1.0 %
