"""Chapter 1's displayed derivation (cranelib.book.chapters.ch01_model): broken into whole pieces that fit a
390 px column, and still equal to the derivation."""

import re

import pytest
import sympy as sp

from cranelib.book.chapters import ch01_model as c
from cranelib.paper.derivation import derive


@pytest.fixture(scope="module", params=[2, 3])  # the range of the chapter's n_modes_derivation
def d(request):
    return derive(request.param)


def test_pack_lines_keeps_whole_parts_within_the_budget():
    assert c.pack_lines(["a", "b", "c", "d"], [10, 10, 10, 30], budget=25) == ["a + b", "c", "d"]
    assert c.pack_lines(["a", "-b"], [5, 5], budget=25) == ["a - b"]
    assert c.pack_lines(["wide"], [99], budget=25) == ["wide"]  # a part wider than the budget: a line of its own
    with pytest.raises(ValueError, match="differ in length"):
        c.pack_lines(["a"], [1, 2])


def _lines(display):
    body = display.split(r"\begin{aligned}")[1].split(r"\end{aligned}")[0]
    return [ln.strip() for ln in body.split(r"\\") if ln.strip()]


@pytest.mark.parametrize("make", [c.kinetic_energy_display, c.mass_matrix_display, c.payload_equation_display],
                         ids=lambda f: f.__name__)
def test_displays_are_aligned_on_equals_and_break_into_lines(d, make):
    display = make(d)
    assert display.startswith("$$\n\\begin{aligned}") and display.endswith("\\end{aligned}\n$$")
    lines = _lines(display)
    assert len(lines) >= 3, lines
    for ln in lines:  # every line either starts a row ("lhs &= ...") or continues one ("&\quad +/- ...")
        assert re.match(r"^[^&]+ &= \S", ln) or re.match(r"^&\\quad [+-] \S", ln), ln
        assert r"\left(" not in ln or ln.count(r"\left(") == ln.count(r"\right)")  # no bracket split across lines


def test_kinetic_energy_display_spells_out_the_trolley_velocity(d):
    display = c.kinetic_energy_display(d)
    rows = [ln for ln in _lines(display) if "&=" in ln]
    assert [r.split("&=")[0].strip() for r in rows] == [r"\dot u_c", "T"]


def test_mass_matrix_display_has_the_upper_triangle(d):
    rows = [ln for ln in _lines(c.mass_matrix_display(d)) if "&=" in ln]
    n = d.n_modes + 1
    assert len(rows) == n * (n + 1) // 2


def test_a_layout_that_changes_the_expression_raises():
    with pytest.raises(RuntimeError, match="does not equal"):
        c._check(sp.Symbol("a"), sp.Symbol("b"), "a test")
