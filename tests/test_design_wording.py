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
                 "at 0.4 m/s to 948 kg/m at 3 m/s, and the surrogate route took 4.8 times fewer direct runs than "
                 "bisection on the solver.")
    v = ch.verdict(1, 2, "4.8 times fewer direct runs than", 893.9, 947.9, 0.4, 3.0, ch.time_wording(73.5, 32.6))
    assert v.startswith("1 of the 2 designs is certified") and v.endswith("bisection on the solver and more wall "
                                                                           "time than it.")
