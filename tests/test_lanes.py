"""The SIMD-block kernels (cranelib.physics.lanes) against the reference kernels (cranelib.physics.newmark).

Same numbers bit for bit (hence within the required 1e-12 relative), the same status codes and failure
steps per configuration, on random batches of both schemes whose sizes are and are not multiples of the
lane count, with failing configurations among good ones, in every output mode.
"""

from __future__ import annotations

import importlib

import numpy as np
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


def _lanes(X, p, scheme, keep=31, newton=None, model="moving_mass"):
    c = S._prepare(p, None, None, "implicit", model)
    ns, nt = X.shape[0], c.PH.shape[0]
    outs = tuple(np.full((ns, nt), np.nan) if keep & (1 << k) else np.empty((1, 1)) for k in range(4))
    peak = (np.full(ns, np.nan), np.full(ns, -1, np.int64))
    last = np.full((ns, 4), np.nan)
    st, fs = np.full(ns, -1, np.int64), np.full(ns, -1, np.int64)
    lanes.integrate_lanes(S._f64(X), S._shared(p, model), scheme, c.tables, newton or S._newton(), keep, outs, peak,
                          last, st, fs, W)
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

    block = njit(error_model="numpy")(lanes._block.py_func)
    X = S._f64(cl.sample_inputs(3, seed=1))
    c = S._prepare(P0, None, None, "implicit", "moving_mass")
    st = np.zeros(3, np.int64)
    block(0, np.int64(W), X, S._shared(P0, "moving_mass"), 1, c.tables, S._newton(), 31,
          tuple(np.empty((3, c.PH.shape[0])) for _ in range(4)), (np.empty(3), np.empty(3, np.int64)),
          np.empty((3, 4)), st, st.copy())
    ir = block.inspect_llvm(block.signatures[0])
    assert ir.count("fmul <4 x double>") + ir.count("fmul <2 x double>") > 50
    assert " fast " not in ir and "contract" not in ir  # no fastmath, no fused multiply-add
