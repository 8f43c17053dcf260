"""cranelib.inputs.InputDistribution: the paper's input distribution as one object, and its library forms."""

from __future__ import annotations

import ast
import pathlib

import numpy as np
import pytest
from scipy import stats

import cranelib as cl
from cranelib.inputs import DESIGNS, SIGMA, InputDistribution, as_input_distribution, design_inputs

P0 = cl.CraneParams()
MU = P0.inputs()
PAPER = InputDistribution()


# ----------------------------------------------------------------------------- the object
def test_defaults_are_the_papers_and_the_object_is_frozen_and_hashable():
    assert PAPER.base == P0 and PAPER.sigma == SIGMA == 0.1
    np.testing.assert_array_equal(PAPER.mean, MU)
    np.testing.assert_array_equal(PAPER.std, 0.1 * MU)
    assert PAPER.names == tuple(cl.INPUT_NAMES) and PAPER.dim == 5
    assert PAPER == InputDistribution(cl.CraneParams(), 0.1) and hash(PAPER) == hash(InputDistribution())
    assert PAPER != InputDistribution(sigma=0.2)
    with pytest.raises(AttributeError):
        PAPER.sigma = 0.2
    with pytest.raises(ValueError):
        PAPER.mean[0] = 1.0  # read-only
    assert as_input_distribution(None) == PAPER and as_input_distribution(PAPER) is PAPER


@pytest.mark.parametrize("sigma, match", [
    (0.0, r"^sigma = 0.0 is invalid; allowed range: 0 < sigma < 1$"),
    (1.0, r"^sigma = 1.0 is invalid; allowed range: 0 < sigma < 1$"),
    (-0.1, r"^sigma = -0.1 is invalid; allowed range: 0 < sigma < 1$"),
    (True, r"^sigma = True is invalid; allowed: a real number in the range 0 < sigma < 1$"),
    ("0.1", r"^sigma = '0.1' is invalid"),
    (float("nan"), r"^sigma = nan is invalid; allowed: a finite real number"),
])
def test_bad_sigma_is_refused_by_name(sigma, match):
    with pytest.raises(ValueError, match=match):
        InputDistribution(sigma=sigma)


def test_bad_base_and_bad_inputs_argument():
    with pytest.raises(ValueError, match=r"^base = 'paper' is invalid; allowed: a CraneParams$"):
        InputDistribution("paper")
    with pytest.raises(ValueError, match=r"^inputs = 0.1 is invalid; allowed: an InputDistribution or None$"):
        as_input_distribution(0.1)


# ----------------------------------------------------------------------------- samples
@pytest.mark.parametrize("seed", [0, 1, 2023, [3, 4]])
def test_random_design_is_sample_inputs_bit_for_bit(seed):
    ref = MU * (1.0 + np.random.default_rng(seed).normal(0.0, 0.1, size=(40, 5)))
    np.testing.assert_array_equal(PAPER.sample(40, seed), ref)
    np.testing.assert_array_equal(cl.sample_inputs(40, seed=seed), ref)
    base = P0.replace(m_c=150.0)
    ref_b = base.inputs() * (1.0 + np.random.default_rng(seed).normal(0.0, 0.2, size=(7, 5)))
    np.testing.assert_array_equal(InputDistribution(base, 0.2).sample(7, seed), ref_b)
    np.testing.assert_array_equal(cl.sample_inputs(7, seed=seed, mean=base, sigma=0.2), ref_b)


def test_one_generator_continues_its_stream():
    rng = np.random.default_rng(8)
    parts = np.vstack([PAPER.sample(3, rng), PAPER.sample(4, rng)])
    np.testing.assert_array_equal(parts, cl.sample_inputs(7, seed=8))


@pytest.mark.parametrize("design", DESIGNS)
def test_every_design_is_seeded_and_equals_the_functional_forms(design):
    a, b, c = PAPER.sample(32, 5, design), PAPER.sample(32, 5, design), PAPER.sample(32, 6, design)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c) and a.shape == (32, 5) and np.all(a > 0)
    np.testing.assert_array_equal(a, design_inputs(32, 5, design))
    np.testing.assert_array_equal(a, cl.sample_inputs(32, seed=5, design=design))


def test_space_filling_designs_are_the_unit_designs_mapped_by_ppf():
    from cranelib.inputs.designs import design_unit

    for design in ("lhs", "sobol"):
        np.testing.assert_array_equal(PAPER.sample(20, 3, design), PAPER.ppf(design_unit(20, 5, design, 3)))
    u = design_unit(20, 5, "wide", 3)
    np.testing.assert_array_equal(PAPER.sample(20, 3, "wide", width=2.5), MU * (1.0 + 0.1 * (2.5 * (2.0 * u - 1.0))))


def test_redraw_and_raise_on_nonpositive_draws():
    wide = InputDistribution(sigma=0.5)
    with pytest.raises(ValueError, match=r"^sample \d+ has \w+ = .* <= 0 \(allowed range: > 0\)"):
        wide.sample(2000, 0)
    X = wide.sample(2000, 0, on_nonpositive="redraw")
    assert np.all(X > 0)
    np.testing.assert_array_equal(X, cl.sample_inputs(2000, seed=0, sigma=0.5, on_nonpositive="redraw"))
    with pytest.raises(ValueError, match=r"^sample \d+ has .* <= 0"):  # a design never returns a negative mass
        InputDistribution(sigma=0.9).sample(500, 0, "lhs")


@pytest.mark.parametrize("args, kw, match", [
    ((0, 1), {}, r"^n_samples = 0 is invalid; allowed range: n_samples >= 1$"),
    ((True, 1), {}, r"^n_samples = True is invalid; allowed: an integer >= 1$"),
    ((2.5, 1), {}, r"^n_samples = 2.5 is invalid; allowed: an integer >= 1$"),
    ((3, -1), {}, r"^seed = -1 is invalid; allowed: None, an integer >= 0"),
    ((3, True), {}, r"^seed = True is invalid"),
    ((3, 1.5), {}, r"^seed = 1.5 is invalid"),
    ((3, 1, "grid"), {}, r"^design = 'grid' is invalid; allowed: 'random', 'lhs', 'sobol', 'wide'$"),
    ((3, 1, True), {}, r"^design = True is invalid; allowed: 'random', 'lhs'"),
    ((3, 1, "wide"), dict(width=12.0), r"^width = 12.0 is invalid; allowed range: 0.0 < width < 10.0$"),
    ((3, 1, "wide"), dict(width=0), r"^width = 0.0 is invalid"),
    ((3, 1), dict(on_nonpositive="clip"), r"^on_nonpositive = 'clip' is invalid; allowed: 'raise', 'redraw'$"),
])
def test_bad_sample_arguments_are_refused_by_name(args, kw, match):
    with pytest.raises(ValueError, match=match):
        PAPER.sample(*args, **kw)


def test_a_draw_too_large_for_memory_is_refused_before_allocating():
    with pytest.raises(MemoryError, match=r"^InputDistribution.sample would need about .* TiB of memory"):
        PAPER.sample(10 ** 11, 1)


# ----------------------------------------------------------------------------- quantiles and distances
def test_ppf_cdf_and_z_round_trip():
    u = np.random.default_rng(1).uniform(1e-6, 1 - 1e-6, size=(200, 5))
    X = PAPER.ppf(u)
    np.testing.assert_allclose(PAPER.cdf(X), u, rtol=0, atol=1e-12)
    np.testing.assert_allclose(PAPER.z(X), stats.norm.ppf(u), rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(PAPER.ppf(stats.norm.cdf(PAPER.z(X))), X, rtol=1e-10)
    np.testing.assert_array_equal(PAPER.ppf(np.full((1, 5), 0.5)), MU[None])  # the median is the mean
    with pytest.raises(ValueError, match=r"^u contains 1.0; allowed range: 0 < u < 1$"):
        PAPER.ppf(np.ones((1, 5)))
    with pytest.raises(ValueError, match=r"^u must have 5 columns"):
        PAPER.ppf(np.full((2, 4), 0.5))


def test_z_and_mahalanobis_distance():
    X = np.tile(MU, (3, 1))
    X[1, 2] *= 1.35      # m_c +3.5 sigma
    X[2, 0] *= 0.7       # EI -3 sigma
    X[2, 4] *= 1.4       # l +4 sigma
    z = PAPER.z(X)
    np.testing.assert_allclose(z, [[0] * 5, [0, 0, 3.5, 0, 0], [-3, 0, 0, 0, 4]], atol=1e-12)
    np.testing.assert_allclose(PAPER.distance(X), [0.0, 3.5, 5.0], atol=1e-12)
    # the same formula the studies used before this object: (x / mean - 1) / sigma, bit for bit
    Y = cl.sample_inputs(50, seed=4)
    np.testing.assert_array_equal(PAPER.z(Y), (Y / MU - 1.0) / 0.1)
    d2 = PAPER.distance(cl.sample_inputs(20000, seed=5)) ** 2   # chi² with 5 degrees of freedom
    assert stats.kstest(d2, stats.chi2(5).cdf).pvalue > 1e-3
    with pytest.raises(ValueError, match=r"^X contains a non-finite value"):
        PAPER.z(np.full((1, 5), np.nan))


# ----------------------------------------------------------------------------- library forms
def test_salib_problem():
    prob = InputDistribution(sigma=0.2).to_salib()
    assert prob["num_vars"] == 5 and prob["names"] == list(cl.INPUT_NAMES) and prob["dists"] == ["norm"] * 5
    assert prob["bounds"] == [[float(m), float(0.2 * m)] for m in MU]


def test_salib_openturns_and_chaospy_agree_on_moments_and_quantiles():
    chaospy = pytest.importorskip("chaospy")
    inp = InputDistribution(P0.replace(m_p=60.0), 0.15)
    ot_d, cp_d, prob = inp.to_openturns(), inp.to_chaospy(), inp.to_salib()
    assert list(ot_d.getDescription()) == list(cl.INPUT_NAMES) and ot_d.getDimension() == 5
    np.testing.assert_allclose(np.array(ot_d.getMean()), inp.mean, rtol=1e-14)
    np.testing.assert_allclose(np.array(ot_d.getStandardDeviation()), inp.std, rtol=1e-14)
    np.testing.assert_allclose(chaospy.E(cp_d), inp.mean, rtol=1e-12)
    np.testing.assert_allclose(chaospy.Std(cp_d), inp.std, rtol=1e-12)
    np.testing.assert_allclose([b[0] for b in prob["bounds"]], inp.mean, rtol=0)
    np.testing.assert_allclose([b[1] for b in prob["bounds"]], inp.std, rtol=0)
    for q in (1e-4, 0.05, 0.5, 0.9, 0.999):
        ours = inp.ppf(np.full((1, 5), q))[0]
        ot_q = np.array([ot_d.getMarginal(i).computeQuantile(q)[0] for i in range(5)])
        cp_q = np.array([cp_d[i].inv(q) for i in range(5)]).ravel()
        salib_q = np.array([stats.norm(m, s).ppf(q) for m, s in prob["bounds"]])
        np.testing.assert_allclose(ot_q, ours, rtol=1e-10)
        np.testing.assert_allclose(cp_q, ours, rtol=1e-8)
        np.testing.assert_allclose(salib_q, ours, rtol=1e-12)


def test_salib_design_rows_follow_the_distribution():
    pytest.importorskip("SALib")
    from cranelib.studies import uq

    X = uq.sobol_design(PAPER.to_salib(), 1024, 3)
    np.testing.assert_allclose(X.mean(axis=0) / MU, 1.0, atol=0.01)
    np.testing.assert_allclose(X.std(axis=0) / PAPER.std, 1.0, atol=0.05)


# ----------------------------------------------------------------------------- the floor plan
def test_sampling_and_designs_import_no_circle():
    root = pathlib.Path(cl.__file__).parent / "inputs"

    def intra(name):
        tree = ast.parse((root / f"{name}.py").read_text())
        return {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.level == 1 and n.module}

    assert intra("designs") == set()                      # the unit-cube designs know nothing else of cranelib
    assert intra("distribution") == {"designs"}
    assert intra("sampling") == {"designs", "distribution"}


def test_the_distribution_owns_the_map_between_standard_normal_and_physical_inputs():
    """``x(z) = mean (1 + sigma z)`` inverts ``z(X)``; ``valid(z)`` is exactly where every input is positive; ``scale``
    multiplies z (rays at a Mahalanobis distance), with the arithmetic of ``mean * (1 + sigma * r * d)``."""
    d = InputDistribution(sigma=0.25)
    Z = np.random.default_rng(0).standard_normal((200, 5)) * 2.5
    X = d.x(Z)
    assert np.array_equal(X, d.mean * (1.0 + 0.25 * Z)) and X.shape == (200, 5)
    ok = d.valid(Z)
    assert ok.dtype == bool and 0 < ok.sum() < 200 and np.array_equal(ok, np.all(X > 0, axis=1))
    assert np.allclose(d.z(X[ok]), Z[ok], rtol=0, atol=1e-12)
    assert d.valid(Z[0]).shape == (1,) and d.x(Z[0]).shape == (5,)
    u = Z[:4] / np.linalg.norm(Z[:4], axis=1, keepdims=True)
    assert np.array_equal(d.x(u, 3.0), d.mean * (1.0 + 0.25 * 3.0 * u))
    assert np.array_equal(d.x(u, 1.0), d.x(u))
