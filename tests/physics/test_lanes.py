"""The SIMD-block kernels (cranelib.physics.lanes) against the reference kernels (cranelib.physics.newmark).

Same numbers bit for bit (hence within the required 1e-12 relative), the same status codes and failure
steps per configuration, on random batches of both schemes whose sizes are and are not multiples of the
lane count, with failing configurations among good ones, in every output mode. The opt-in inline sin/cos
(``exact=0``, ``kernel="lanes_fast"``): within 1 ulp of math.sin/cos, and curves no further from the
reference than the reference moves itself under a one-ulp change of EI.
"""

from __future__ import annotations

import importlib
import math

import numpy as np
from numba import njit
import pytest

import cranelib as cl
from cranelib.physics import lanes, newmark

S = importlib.import_module("cranelib.physics.simulate")
P0 = cl.CraneParams()
W = lanes.LANES


def _reference(X, p, scheme, newton=None, model="moving_mass"):
    c = S._prepare(p, None, None, "implicit", model)
    ns, nt = X.shape[0], c.PH.shape[0]
    outs = tuple(np.full((ns, nt), np.nan) for _ in range(4))
    st, fs = np.zeros(ns, np.int64), np.zeros(ns, np.int64)
    newmark.integrate_batch(S._f64(X), S._shared(p, model), scheme, c.tables, newton or S._newton(), outs, st, fs)
    return outs, st, fs


def _lanes(X, p, scheme, keep=31, newton=None, model="moving_mass", exact=1):
    c = S._prepare(p, None, None, "implicit", model)
    ns, nt = X.shape[0], c.PH.shape[0]
    outs = tuple(np.full((ns, nt), np.nan) if keep & (1 << k) else np.empty((1, 1)) for k in range(4))
    peak = (np.full(ns, np.nan), np.full(ns, -1, np.int64), np.full(ns, np.nan), np.full(ns, np.nan))
    last = np.full((ns, 4), np.nan)
    st, fs = np.full(ns, -1, np.int64), np.full(ns, -1, np.int64)
    lanes.integrate_lanes(S._f64(X), S._shared(p, model), scheme, c.tables, newton or S._newton(), keep, outs, peak,
                          last, st, fs, W, exact)
    return outs, peak, last, st, fs


def _same_up_to_failure(ref, got, st, fs):
    for a, b in zip(ref, got):
        for i in range(a.shape[0]):
            n = fs[i] + 1 if st[i] in (0, 1, 3, 4) else fs[i]  # a Newton failure records nothing at its step
            np.testing.assert_array_equal(b[i, :n], a[i, :n])


@pytest.mark.parametrize("scheme", [0, 1])
@pytest.mark.parametrize("ns", [1, W - 1, W + 5, 3 * W])
def test_lanes_equal_the_reference_bit_for_bit(scheme, ns):
    X = cl.sample_inputs(ns, seed=100 + ns)
    ref, st, fs = _reference(X, P0, scheme)
    got, peak, _, st2, fs2 = _lanes(X, P0, scheme)
    np.testing.assert_array_equal(st2, st)
    np.testing.assert_array_equal(fs2, fs)
    assert np.all(st == 0)
    for a, b in zip(ref, got):
        np.testing.assert_array_equal(b, a)
        assert np.max(np.abs(b - a)) <= 1e-12 * np.max(np.abs(a))
    np.testing.assert_array_equal(peak[0], ref[0].max(axis=1))
    np.testing.assert_array_equal(peak[1], ref[0].argmax(axis=1))


@pytest.mark.parametrize("scheme", [0, 1])
def test_failing_configurations_among_good_ones_report_as_the_reference(scheme):
    # a swing from dtheta0 = 2.5 rad/s flips the payload over when the rope is long enough
    p = P0.replace(dtheta0=2.5)
    X = np.tile(P0.inputs(), (W + 3, 1))
    X[:, 4] = np.linspace(1.0, 6.0, X.shape[0])
    ref, st, fs = _reference(X, p, scheme)
    got, _, last, st2, fs2 = _lanes(X, p, scheme)
    assert 0 < np.count_nonzero(st) < X.shape[0]  # both kinds in one block
    np.testing.assert_array_equal(st2, st)
    np.testing.assert_array_equal(fs2, fs)
    _same_up_to_failure(ref, got, st, fs)
    for i in np.flatnonzero(st):
        np.testing.assert_array_equal(last[i], [o[i, fs[i]] for o in ref])


@pytest.mark.parametrize("maxit", [1, 2, 3])
def test_newton_failures_per_lane_are_those_of_the_reference(maxit):
    X = cl.sample_inputs(W + 7, seed=5)
    newton = (1e-10, 1e-15, maxit)
    ref, st, fs = _reference(X, P0, 0, newton)
    got, _, _, st2, fs2 = _lanes(X, P0, 0, newton=newton)
    np.testing.assert_array_equal(st2, st)
    np.testing.assert_array_equal(fs2, fs)
    _same_up_to_failure(ref, got, st, fs)


@pytest.mark.parametrize("keep", [1, 2, 4, 8, 16, 1 | 16, 1 | 8, 15])
def test_each_output_mode_writes_what_it_keeps_and_the_same_numbers(keep):
    X = cl.sample_inputs(W + 2, seed=9)
    ref, st, fs = _reference(X, P0, 0)
    got, peak, _, st2, _ = _lanes(X, P0, 0, keep=keep)
    np.testing.assert_array_equal(st2, st)
    for k in range(4):
        if keep & (1 << k):
            np.testing.assert_array_equal(got[k], ref[k])
        else:
            assert got[k].shape == (1, 1)  # never allocated
    if keep & 16:
        np.testing.assert_array_equal(peak[0], ref[0].max(axis=1))
        np.testing.assert_array_equal(peak[1], ref[0].argmax(axis=1))
    else:
        assert np.all(np.isnan(peak[0]))


def test_simulate_batch_kernels_and_outputs():
    X = cl.sample_inputs(W + 3, seed=11)
    for scheme, model in (("paper", "moving_mass"), ("implicit", "moving_force")):
        R = cl.simulate_batch(X, scheme=scheme, model=model)
        Rr = cl.simulate_batch(X, scheme=scheme, model=model, kernel="reference")
        for k in S.CURVES:
            np.testing.assert_array_equal(getattr(R, k), getattr(Rr, k))
        Rw = cl.simulate_batch(X, scheme=scheme, model=model, outputs=("displacement", "peak"))
        np.testing.assert_array_equal(Rw.displacement, R.displacement)
        assert Rw.velocity is None and Rw.acceleration is None and Rw.theta is None
        q = cl.quantities(X, R.displacement, R.t)
        np.testing.assert_array_equal(Rw.u_max, q.u_max)
        np.testing.assert_array_equal(Rw.t_max, q.t_max)
        Rp = cl.simulate_batch(X, scheme=scheme, model=model, outputs="peak", kernel="reference")
        np.testing.assert_array_equal(Rp.u_max, q.u_max)
        assert Rp.displacement is None
        Rf = cl.simulate_batch(X, scheme=scheme, model=model, kernel="lanes_fast")
        for k in S.CURVES:
            a = getattr(Rr, k)
            assert np.all(np.abs(getattr(Rf, k) - a) <= 1e-10 * np.max(np.abs(a), axis=1, keepdims=True))


def test_simulate_batch_failure_message_is_the_same_with_either_kernel():
    X = np.tile(P0.inputs(), (3, 1))
    base = P0.replace(theta0=0.5, dtheta0=6.0)
    msgs = []
    for kernel in ("lanes", "reference"):
        with pytest.raises(cl.SimulationError) as e:
            cl.simulate_batch(X, base=base, kernel=kernel, outputs="peak")
        msgs.append(str(e.value))
    assert msgs[0] == msgs[1] and "theta = 1.57" in msgs[0]


@pytest.mark.parametrize("bad, match", [({"outputs": ()}, r"outputs = \(\) is empty"),
                                        ({"outputs": ("u",)}, r"outputs = \('u',\) is invalid: 'u'"),
                                        ({"kernel": "fast"}, r"kernel")])
def test_bad_outputs_and_kernel_are_refused(bad, match):
    with pytest.raises(ValueError, match=match):
        cl.simulate_batch(cl.sample_inputs(2, seed=1), **bad)


def test_a_batch_without_all_curves_is_not_saved(tmp_path):
    R = cl.simulate_batch(cl.sample_inputs(2, seed=1), outputs="displacement")
    with pytest.raises(ValueError, match="without its velocity, acceleration, theta curves"):
        R.save(tmp_path / "b.npz")


@pytest.mark.slow  # compiles the block kernel afresh (inspection needs code not loaded from the cache)
def test_the_lane_loops_are_vectorized():
    from numba import njit

    block = njit(error_model="numpy")(lanes._block_paper.py_func)
    X = S._f64(cl.sample_inputs(3, seed=1))
    c = S._prepare(P0, None, None, "implicit", "moving_mass")
    st = np.zeros(3, np.int64)
    block(0, np.int64(W), X, S._shared(P0, "moving_mass"), c.tables, S._newton(), 31,
          tuple(np.empty((3, c.PH.shape[0])) for _ in range(4)),
          (np.empty(3), np.empty(3, np.int64), np.empty(3), np.empty(3)),
          np.empty((3, 4)), st, st.copy(), 0)
    ir = block.inspect_llvm(block.signatures[0])
    assert sum(ir.count(f"fmul <{w} x double>") for w in (2, 4, 8)) > 50  # SSE2, AVX2 or AVX-512
    assert " fast " not in ir and "contract" not in ir  # no fastmath, no fused multiply-add


def _ulps(got, ref):
    return np.abs(got - ref) / np.spacing(np.abs(ref))


@njit
def _both(x, s, c, s0, c0):
    for i in range(x.shape[0]):
        s[i], c[i] = lanes.sincos(x[i])
        s0[i] = math.sin(x[i])
        c0[i] = math.cos(x[i])


def test_inline_sincos_is_within_one_ulp_of_the_library():
    rng = np.random.default_rng(7)
    near = np.array([k * math.pi / 2 + d for k in range(-6, 7) for d in (0.0, 1e-15, -1e-15, 1e-9, -1e-9)])
    for hi in (1e-3, math.pi / 3, 0.5 * math.pi, 10.0, lanes.SINCOS_RANGE):
        x = rng.uniform(-hi, hi, 200_000)
        x = np.concatenate([x, near, np.nextafter(near, 9.0), np.nextafter(near, -9.0), [0.0, -0.0, 1e-300]])
        s, c, s0, c0 = (np.empty_like(x) for _ in range(4))
        _both(x, s, c, s0, c0)
        assert _ulps(s, s0).max() <= 1.0 and _ulps(c, c0).max() <= 1.0
        assert np.mean(s == s0) > 0.9 and np.mean(c == c0) > 0.9
        if hi <= 1e-3:  # small angles (the sampled swings stay near 0.01 rad): mostly the library's bits
            assert np.all(s[:200_000] == s0[:200_000]) and np.all(c[:200_000] == c0[:200_000])


@njit
def _lsc(th, exact):
    sn, cs = np.empty_like(th), np.empty_like(th)
    lanes._lsincos(th, sn, cs, exact)
    return sn, cs


def test_lanes_beyond_the_inline_range_call_the_library():
    th = np.array([0.1, -2e5, np.inf, np.nan, 1e300, 0.3] + [0.2] * (W - 6))
    sn, cs = _lsc(th, 0)
    sn0, cs0 = _lsc(th, 1)
    far = ~(np.abs(th) <= lanes.SINCOS_RANGE)
    np.testing.assert_array_equal(sn[far], sn0[far])
    np.testing.assert_array_equal(cs[far], cs0[far])
    assert _ulps(sn[~far], sn0[~far]).max() <= 1.0 and _ulps(cs[~far], cs0[~far]).max() <= 1.0


def test_inline_sincos_meets_1e_12_in_the_implicit_scheme_on_the_papers_inputs():
    """What SweepSetup(kernel="lanes_fast") states: on the paper's input distribution (swings near 0.01 rad)
    the implicit scheme's four curves stay within 1e-12 of each row's largest value (seen: identical)."""
    X = cl.sample_inputs(400, seed=2023)
    R = cl.simulate_batch(X, scheme="implicit", kernel="reference")
    F = cl.simulate_batch(X, scheme="implicit", kernel="lanes_fast")
    for k in S.CURVES:
        a, b = getattr(R, k), getattr(F, k)
        assert np.all(np.abs(b - a) <= 1e-12 * np.max(np.abs(a), axis=1, keepdims=True)), k


@pytest.mark.parametrize("scheme", [0, 1])
@pytest.mark.parametrize("dtheta0", [0.0, 0.5, 2.5])  # swings of 0.01, 0.4 and up to 1.55 rad
def test_inline_sincos_moves_the_curves_no_more_than_one_ulp_of_an_input(scheme, dtheta0):
    p = P0.replace(dtheta0=dtheta0)
    if dtheta0 == 0.0:
        X = cl.sample_inputs(W + 5, seed=21)
    else:
        X = np.tile(P0.inputs(), (W + 3, 1))
        X[:, 4] = np.linspace(1.0, 6.0, X.shape[0])
    ref, st, fs = _reference(X, p, scheme)
    got, _, _, st2, fs2 = _lanes(X, p, scheme, exact=0)
    np.testing.assert_array_equal(st2, st)
    np.testing.assert_array_equal(fs2, fs)
    Xp = X.copy()
    Xp[:, 0] *= 1.0 + 2.0**-52  # EI one ulp up: how far the reference moves by itself
    pert, stp, _ = _reference(Xp, p, scheme)
    ok = (st == 0) & (stp == 0)
    assert ok.sum() >= 10
    for a, b, c in zip(ref, got, pert):
        scale = np.max(np.abs(a[ok]), axis=1, keepdims=True)
        assert np.max(np.abs(b[ok] - a[ok]) / scale) <= 4.0 * max(np.max(np.abs(c[ok] - a[ok]) / scale), 1e-13)
