"""The paper's printed Eq. 5 integrated by its Eq. 7: the integrator is checked on the derived model first."""

import numpy as np
import pytest

import cranelib as cl
from cranelib.paper.printed import MISPRINTS, integrate_printed


def test_with_no_misprint_it_is_the_paper_scheme_of_the_solver():
    p = cl.CraneParams()
    X = cl.sample_inputs(4, seed=3)
    r = integrate_printed(X, p, "none")
    R = cl.simulate_batch(X, base=p, scheme="paper")
    np.testing.assert_allclose(r["displacement"], R.displacement, rtol=0, atol=1e-10)
    np.testing.assert_allclose(r["theta"], R.theta, rtol=0, atol=1e-10)


def test_the_missing_g_scales_the_deflection_by_about_one_over_g():
    p = cl.CraneParams()
    X = p.inputs()[None]
    full = integrate_printed(X, p, "none")["displacement"][0].max()
    no_g = integrate_printed(X, p, "g_missing")["displacement"][0].max()
    # the girder load drops by g; the pendulum keeps its g, so the ratio is close to, not exactly, 1/g
    assert no_g / full == pytest.approx(1 / p.g, rel=0.02)


def test_the_printed_equations_change_the_response():
    p = cl.CraneParams()
    X = p.inputs()[None]
    derived = integrate_printed(X, p, "none")["displacement"][0]
    printed = integrate_printed(X, p, "as_printed_with_g")["displacement"][0]
    assert np.isfinite(printed).all()
    assert np.abs(printed - derived).max() > 0.01 * derived.max()  # not a rounding-level difference


def test_bad_variant():
    assert set(MISPRINTS) == {"none", "g_missing", "as_printed_with_g", "as_printed"}
    with pytest.raises(ValueError, match=r"variant = 'typo' is invalid; allowed: \['as_printed'"):
        integrate_printed(np.ones((1, 5)), variant="typo")
