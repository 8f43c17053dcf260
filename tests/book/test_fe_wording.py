"""Chapter 14's words and ledger (cranelib.book.chapters.ch14_fe): every sentence on both sides of its threshold,
the break-even cost of one run from a ledger with a known answer, and the convergence figure."""

import math

import numpy as np
import pytest

from cranelib.book.chapters import ch14_fe as ch


@pytest.mark.parametrize("du, within", [(1.9e-3, True), (-1.9e-3, True), (2.1e-3, False), (-2.1e-3, False)])
def test_agreement_wording_on_both_sides_of_the_asked_tolerance(du, within):
    w = ch.agreement_wording(du)
    assert ("within 0.2 %" in w) is within and ("beyond the 0.2 % asked" in w) is (not within)


@pytest.mark.parametrize("diff, within", [(0.099, True), (-0.099, True), (0.101, False), (-0.101, False)])
def test_reliability_wording_on_both_sides_of_ten_per_cent(diff, within):
    w = ch.reliability_wording(diff)
    assert w.startswith("is within 10 %") is within and w.startswith("misses") is (not within)
    assert "no direct reference" in ch.reliability_wording(None)


@pytest.mark.parametrize("ratio, within", [(0.099, True), (0.101, False)])
def test_pays_wording_on_both_sides_of_a_tenth(ratio, within):
    assert ("within the tenth asked" in ch.pays_wording(ratio)) is within


def test_break_even_from_a_ledger_with_a_known_answer():
    # the route: 100 runs of 0.5 s and 40 s of its own work; brute force 10100 runs, no work of its own
    route = ch.LedgerRow("FE", "surrogate route", 100, 40.0 + 100 * 0.5, 0.5)
    c = ch.break_even(route, 10_100)
    assert ch.overhead(route) == pytest.approx(40.0) and c == pytest.approx(40.0 / 10_000)
    # at that cost the two wall times are equal
    assert 40.0 + 100 * c == pytest.approx(10_100 * c)
    assert ch.break_even(route, 50) == math.inf and ch.break_even(route, 50, brute_overhead=100.0) == 0.0


@pytest.mark.parametrize("c_star, where", [(1e-4, "pays on both models"), (5e-3, "pays on the FE model only"),
                                           (1.0, "pays on neither model"), (math.inf, "does not pay at any cost")])
def test_break_even_wording_places_the_cost_between_the_two_models(c_star, where):
    assert where in ch.break_even_wording(c_star, c_modal=1e-3, c_fe=0.1)


def test_verdict_names_every_failure_first():
    ok = ch.verdict("within", True, "is within", True, 3, 3, "0.01", True, "4 ms")
    assert not ok.startswith("Failures")
    bad = ch.verdict("beyond", False, "misses", False, 2, 3, "0.5", False, "4 ms")
    head = bad.split(". ")[0]
    assert head.startswith("Failures on this page:")
    for part in ("u_max is beyond", "reliability misses", "1 of 3 FE designs are not certified", "took 0.5"):
        assert part in head


def test_converged_from_the_first_mesh_of_a_run_within_tolerance():
    assert ch.converged_from([4, 6, 10, 20], [3e-3, 1e-3, 5e-3, 1e-4]) == 20
    assert ch.converged_from([4, 6, 10, 20], [3e-3, 1e-3, 5e-4, 1e-4]) == 6
    assert ch.converged_from([4, 6], [3e-3, 3e-3]) is None


def test_convergence_figure_draws_both_differences():
    from cranelib.figures.fe import fig_fe_convergence

    fig = fig_fe_convergence([4, 8, 16], [1e-3, -2e-4, 0.0], [2e-3, 5e-4, 1e-4], tolerance=2e-3)
    ax = fig.axes[0]
    assert len(ax.lines) == 3 and ax.get_xscale() == "log"
    assert np.all(ax.lines[0].get_ydata() > 0)  # |du| drawn, an exact zero floored on the log axis
