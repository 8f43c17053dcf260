import math

import numpy as np
import pytest

import cranelib as cl


def test_paper_defaults():
    p = cl.CraneParams()
    assert (p.EI, p.m_b, p.m_c, p.m_p, p.l, p.L, p.v) == (4.5e4, 163.2, 97.9, 97.9, 2.0, 6.0, 0.4)
    assert (p.theta0, p.dtheta0, p.dt, p.n_modes) == (-0.01, 0.0, 0.01, 10)
    assert p.t_end == pytest.approx(15.0) and p.n_steps == 1500 and p.t.shape == (1501,)
    assert p.pendulum_period == pytest.approx(2 * math.pi * math.sqrt(2 / 9.81))


@pytest.mark.parametrize("field,value,match", [
    ("EI", -4.5e4, r"EI = -45000.0 N·m² is invalid; allowed range: EI > 0"),
    ("EI", 0.0, r"EI .* EI > 0"),
    ("m_b", float("nan"), r"m_b = nan is not finite"),
    ("m_c", -1, r"m_c .* > 0"),
    ("m_p", 0, r"m_p .* > 0"),
    ("l", float("inf"), r"l = inf is not finite"),
    ("L", -6, r"L .* > 0"),
    ("v", 0.0, r"v = 0.0 m/s is invalid"),
    ("g", -9.81, r"g .* > 0"),
    ("dt", 0.0, r"dt .* dt > 0"),
    ("dt", 0.007, r"dt = 0.007 s is invalid: it must divide t_end"),
    ("dt", 30.0, r"dt = 30.0 .* 0 < dt <= t_end"),
    ("n_modes", 0, r"n_modes = 0 .* n_modes >= 1"),
    ("n_modes", 2.5, r"n_modes = 2.5"),
    ("theta0", 2.0, r"theta0 = 2.0 rad .* \|theta0\| < pi/2"),
])
def test_invalid_values_name_field_value_and_range(field, value, match):
    with pytest.raises(ValueError, match=match):
        cl.CraneParams(**{field: value})


def test_replace_and_inputs():
    p = cl.CraneParams()
    assert np.array_equal(p.inputs(), [4.5e4, 163.2, 97.9, 97.9, 2.0])
    q = p.with_inputs([1e5, 100, 50, 60, 3])
    assert (q.EI, q.m_b, q.m_c, q.m_p, q.l, q.L) == (1e5, 100, 50, 60, 3, 6.0)
    with pytest.raises(TypeError, match="unknown CraneParams field"):
        p.replace(EJ=1.0)
    with pytest.raises(ValueError, match="EI"):
        p.with_inputs([-1, 100, 50, 60, 3])
    with pytest.raises(dataclasses_error()):
        p.EI = 3.0


def dataclasses_error():
    import dataclasses

    return dataclasses.FrozenInstanceError


def test_sample_inputs_distribution_and_seed():
    X = cl.sample_inputs(20000, seed=2023)
    mu = cl.CraneParams().inputs()
    g = X / mu - 1
    # mean of gamma ~ N(0, 0.1^2/n): 5 sigma = 5 * 0.1 / sqrt(20000) = 0.0035
    assert np.all(np.abs(g.mean(axis=0)) < 0.0035)
    # sample std within 5 sigma (sd of s ~ 0.1/sqrt(2n) = 5e-4)
    assert np.all(np.abs(g.std(axis=0, ddof=1) - 0.1) < 2.5e-3)
    assert np.abs(np.corrcoef(g.T) - np.eye(5)).max() < 5 / math.sqrt(20000)
    assert np.array_equal(cl.sample_inputs(10, seed=1), cl.sample_inputs(10, seed=1))
    assert not np.array_equal(cl.sample_inputs(10, seed=1), cl.sample_inputs(10, seed=2))


def test_sample_inputs_nonpositive_handling():
    with pytest.raises(ValueError, match=r"sample \d+ has .* <= 0"):
        cl.sample_inputs(2000, seed=0, sigma=0.5)
    X = cl.sample_inputs(2000, seed=0, sigma=0.5, on_nonpositive="redraw")
    assert np.all(X > 0)
    with pytest.raises(ValueError, match="n_samples"):
        cl.sample_inputs(0, seed=1)
    with pytest.raises(ValueError, match="sigma"):
        cl.sample_inputs(10, seed=1, sigma=-0.1)


@pytest.mark.parametrize("field", ["EI", "m_b", "m_c", "m_p", "l", "L", "v", "g", "theta0", "dtheta0", "dt", "n_modes"])
def test_booleans_are_refused_where_numbers_are_meant(field):
    with pytest.raises(ValueError, match=rf"^{field} = True is invalid"):
        cl.CraneParams(**{field: True})


@pytest.mark.parametrize("kw,match", [
    (dict(n_samples=True), r"n_samples = True is invalid"),
    (dict(n_samples=3, seed=True), r"seed = True is invalid"),
    (dict(n_samples=3, seed=-1), r"seed = -1 is invalid"),
    (dict(n_samples=3, seed=0.5), r"seed = 0.5 is invalid"),
    (dict(n_samples=3, sigma=False), r"sigma = False is invalid"),
])
def test_sample_inputs_refuses_bools_and_bad_seeds(kw, match):
    with pytest.raises(ValueError, match=match):
        cl.sample_inputs(**kw)


def test_sample_inputs_accepts_generators_and_integral_counts():
    rng = np.random.default_rng(5)
    a = cl.sample_inputs(4, seed=rng)
    b = cl.sample_inputs(4.0, seed=np.random.default_rng(5))
    assert np.array_equal(a, b) and np.array_equal(cl.sample_inputs(3, seed=np.int64(2)), cl.sample_inputs(3, seed=2))
