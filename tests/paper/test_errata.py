"""The chapter-1 errata checks (cranelib.paper.errata): which printed terms of Eqs. (4), (5), (8) are misprinted."""

import dataclasses
import math

import numpy as np
import pytest

import cranelib as cl
from cranelib.paper import errata

P0 = cl.CraneParams()

MISPRINTED = {  # the eight blocks of Eq. (5) that differ from the derivation
    r"$M_{\theta q}$", r"$M_{qq}$", r"$K_{\theta q}$", r"$K_{qq}$ stiffness", r"$K_{qq}$ coupling",
    r"$C_{\theta q}$", r"$C_{q\theta}\,\dot\theta$", r"$P_q$",
}


@pytest.fixture(scope="module", params=[2, 3])
def check(request):
    return errata.errata_check(request.param, seed=2023, params=P0)


def test_eight_of_twelve_terms_misprinted(check):
    assert check.n_terms == 12
    assert check.n_misprinted == 8
    assert {r.term for r in check.rows if r.misprinted} == MISPRINTED
    # the derived formulas agree to rounding (measured <= 2.6e-12 at N = 3: sympy evaluation of
    # ~1e3-term expressions); 1e-10 keeps a factor 10 below the misprint threshold TOL = 1e-9
    assert check.max_derived_err < 1e-10
    # and the misprints are gross, not rounding (smallest measured: 0.28 for M_qq at N = 3)
    assert min(r.err_printed for r in check.rows if r.misprinted) > 0.1


def test_misprints_have_their_closed_form_size(check):
    """The relative error of each misprint follows from the misprint alone (exact, up to rounding)."""
    N = check.n_modes
    g = P0.g
    assert check.row("$P_q$").err_printed == pytest.approx((g - 1) / g, rel=1e-9)  # g missing
    for term in (r"$M_{\theta q}$", r"$K_{\theta q}$", r"$K_{qq}$ coupling"):  # a spurious factor 2
        assert check.row(term).err_printed == pytest.approx(1.0, rel=1e-9)
    i = np.arange(1, N + 1)
    stiff = np.linalg.norm(i**3 - i**4) / np.linalg.norm(i**4)  # i^3 printed for i^4
    assert check.row(r"$K_{qq}$ stiffness").err_printed == pytest.approx(stiff, rel=1e-9)


def test_errata_refuses_one_mode():
    with pytest.raises(ValueError, match=r"n_modes = 1 .*n_modes >= 2") as e:
        errata.errata_check(1)
    assert "\n" not in str(e.value)
    for bad in (0, 2.5, True, "2"):
        with pytest.raises(ValueError, match="n_modes"):
            errata.errata_check(bad)


def test_errata_default_is_two_modes():
    assert errata.errata_check().n_modes == 2


def test_errata_records_are_frozen(check):
    with pytest.raises(dataclasses.FrozenInstanceError):
        check.rows[0].err_printed = 0.0
    with pytest.raises(KeyError):
        check.row("no such term")


def test_eq4_swaps_k_and_c():
    c = errata.eq4_order_check(P0.replace(n_modes=3), seed=2023)
    assert c.n_modes == 3
    assert c.err_ours < 1e-12  # rounding: measured 7.6e-16
    assert c.err_printed > 0.1  # measured 0.79
    assert c.swap_detected


@pytest.mark.parametrize("dt", [0.01, 0.0025])
def test_newmark_constants_a1_a5_misprinted(dt):
    nm = errata.newmark_constants_check(dt=dt)
    assert nm.misprinted == ("a1", "a5")
    a1, a4, a5 = (nm.row(k) for k in ("a1", "a4", "a5"))
    assert a1.printed == pytest.approx(a1.consistent / dt)  # gamma/(beta dt^2) for gamma/(beta dt)
    assert a5.printed == pytest.approx(dt / 2)  # dt/2 (gamma/beta - 1) for dt/2 (gamma/beta - 2) = 0
    assert a4.printed == pytest.approx(a4.consistent, rel=1e-12)
    for r in nm.rows:  # cranelib's constants are the consistent ones
        assert r.ours == pytest.approx(r.consistent, rel=1e-12, abs=1e-15)  # a5 is 0 for beta = 1/4
    assert math.isclose(a4.ours, 1.0)


# --------------------------------------------------------------------------- one count for the whole book
def test_misprinted_rows_are_the_count_and_include_the_missing_g(check):
    rows = check.misprinted_rows
    assert len(rows) == check.n_misprinted
    assert {r.term for r in rows} == MISPRINTED and rows[-1].term == r"$P_q$"
    assert [r.term for r in rows] == [r.term for r in check.rows if r.misprinted]  # the order of Eq. 5


@pytest.mark.parametrize("seed", [0, 1, 7, 2023])
def test_the_count_does_not_depend_on_the_random_state(seed):
    # the front page checks at the default seed, chapter 1 at its own `seed` parameter: both show this count
    assert errata.errata_check(2, seed=seed).n_misprinted == errata.errata_check(2, seed=2023, params=P0).n_misprinted


def test_front_page_box_counts_what_chapter_1_counts():
    from cranelib.book.chapters import ch00_intro

    front = ch00_intro.misprints(errata.errata_check(2), errata.eq4_order_check(), errata.newmark_constants_check())
    ch1 = errata.errata_check(2, seed=2023, params=P0)  # chapter 1's call with its default parameters
    assert front["n_misprinted"] == ch1.n_misprinted == 8
    assert front["eq5"].startswith(f"{ch1.n_misprinted} of the {ch1.n_terms} printed blocks differ")
    for r in ch1.misprinted_rows:  # every misprinted block listed, the missing g of P_q included
        assert r.term in front["eq5"]
    assert r"$P_q$ ($g$ missing)" in front["eq5"]
    assert front["eq4"] == r"swaps $\mathbf K$ and $\mathbf C$"
    assert front["eq8"] == "misprints $a_{1}$ and $a_{5}$"
    for text in (front["eq4"], front["eq5"], front["eq8"]):  # MyST math: every formula opened is closed
        assert text.count("$") % 2 == 0, text


def test_front_page_box_says_so_when_a_check_finds_nothing():
    from types import SimpleNamespace

    from cranelib.book.chapters import ch00_intro

    eq5 = SimpleNamespace(misprinted_rows=(), n_misprinted=0, n_terms=12)
    box = ch00_intro.misprints(eq5, SimpleNamespace(swap_detected=False), SimpleNamespace(misprinted=()))
    assert box["eq5"] == "all 12 printed blocks agree with the derivation" and box["n_misprinted"] == 0
    assert "right places" in box["eq4"] and "swaps" not in box["eq4"]
    assert box["eq8"] == "has the right Newmark constants"
    one = SimpleNamespace(misprinted_rows=(errata.ErrataRow("$X$", "", "", 0.5, 0.0, True),), n_misprinted=1, n_terms=12)
    assert ch00_intro.misprints(one, SimpleNamespace(swap_detected=True),
                                SimpleNamespace(misprinted=("a1",)))["eq5"].endswith("derivation: $X$")
