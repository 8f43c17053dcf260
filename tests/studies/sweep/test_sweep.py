"""Dask sweeps (cranelib.studies.sweep.run): seeded blocks, streaming KL, Zarr store, resume, faults.

The tests start their own LocalCluster (2 worker processes, one thread each) and need nothing else.
"""

import os
import pickle
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

import cranelib as cl
from cranelib.studies.sweep import run as sw
from cranelib.kl.covariance import MomentAccumulator

distributed = pytest.importorskip("distributed")
cloudpickle = pytest.importorskip("cloudpickle")
cloudpickle.register_pickle_by_value(sys.modules[__name__])  # the fault injection below runs on the workers

SMALL = dict(chunk=40, block=20)  # 200 configurations: 5 chunks of 2 blocks
SETUP_KEYS = {f.name for f in __import__("dataclasses").fields(sw.SweepSetup)}


def run_sweep(n_samples, seed, **kw):
    """``sw.sweep`` with the SweepSetup fields and the input distribution's base/sigma given flat."""
    setup = sw.SweepSetup(**{k: kw.pop(k) for k in list(kw) if k in SETUP_KEYS})
    if "base" in kw or "sigma" in kw:
        kw["inputs"] = cl.InputDistribution(kw.pop("base", None) or cl.CraneParams(), kw.pop("sigma", 0.1))
    return sw.sweep(n_samples, seed, setup=setup, **kw)


@pytest.fixture(scope="module")
def client():
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None)
    c = distributed.Client(cluster)
    yield c
    c.close()
    cluster.close()


@pytest.fixture(scope="module")
def reference(client):
    """The uninterrupted, store-less sweep every other run is compared with."""
    return run_sweep(200, 11, client=client, **SMALL)


def _same(a, b):
    """Bitwise-identical results (inputs, QoIs, moments)."""
    assert np.array_equal(np.asarray(a.X[:]), np.asarray(b.X[:]))
    assert np.array_equal(np.asarray(a.qoi[:]), np.asarray(b.qoi[:]))
    assert a.kl.n_samples == b.kl.n_samples
    assert np.array_equal(a.kl.mean, b.kl.mean)
    assert np.array_equal(a.kl.covariance, b.kl.covariance)


# --------------------------------------------------------------------------- no cluster needed
def test_block_seed_is_the_spawned_child():
    kids = np.random.SeedSequence(2023).spawn(7)
    for b in (0, 3, 6):
        assert np.array_equal(sw.block_seed(2023, b).generate_state(4), kids[b].generate_state(4))
    assert not np.array_equal(sw.block_seed(2023, 1).generate_state(4), kids[2].generate_state(4))


def test_merge_equals_update_and_one_pass():
    rng = np.random.default_rng(0)
    x = rng.normal(size=(50, 6)) + 3.0
    a, b, whole = MomentAccumulator(6), MomentAccumulator(6), MomentAccumulator(6)
    a.update(x[:20])
    b.update(x[20:])
    whole.update(x)
    seq = MomentAccumulator(6)
    seq.update(x[:20])
    seq.update(x[20:])
    a.merge(b)
    assert a.n == 50 and np.array_equal(a.m2, seq.m2) and np.array_equal(a.mean, seq.mean)
    np.testing.assert_allclose(a.covariance(), np.cov(x.T), rtol=1e-12)
    assert b.n == 30  # the merged-in accumulator is left alone
    with pytest.raises(ValueError, match="nt = 3"):
        a.merge(MomentAccumulator(3))


def test_sample_is_per_block_not_sample_inputs():
    plan = sw._make_plan(50, 4, sw.SweepSetup(chunk=20, block=10), cl.InputDistribution(cl.CraneParams(), 0.1))
    X = np.concatenate([sw.block_inputs(plan, b) for b in range(plan.n_blocks)])
    assert X.shape == (50, 5)
    assert np.array_equal(sw.block_inputs(plan, 2), cl.sample_inputs(10, np.random.default_rng(sw.block_seed(4, 2))))
    assert not np.allclose(X, cl.sample_inputs(50, 4))  # documented: another stream than sample_inputs


@pytest.mark.parametrize("kw, match", [
    (dict(seed=-1), "seed = -1"), (dict(seed=True), "seed = True"), (dict(n_samples=0), "n_samples = 0"),
    (dict(chunk=30, block=20), "chunk = 30 .* multiple of block = 20"), (dict(quantity="strain"), "quantity = 'strain'"),
    (dict(store_curves=True), "store_curves = True needs a store"), (dict(sigma=1.5), "sigma"),
    (dict(n_samples=1), r"n_samples = 1 is invalid; allowed range: n_samples >= 2"),
    (dict(weights="simpson"), "weights = 'simpson' is invalid"),
    (dict(kernel="fast"), "kernel = 'fast' is invalid; allowed: 'lanes', 'reference', 'lanes_fast'"),
    (dict(base=cl.CraneParams(dt=0.5)), r"dt = 0.5 s is invalid: the fundamental girder period"),
])
def test_bad_arguments_are_refused_before_any_work(kw, match):
    args = dict(n_samples=10, seed=1, chunk=20, block=10) | kw
    with pytest.raises(ValueError, match=match):
        run_sweep(args.pop("n_samples"), args.pop("seed"), client=object(), **args)


def test_simulation_error_pickles_with_index_and_inputs():
    e = pickle.loads(pickle.dumps(sw.SweepSimulationError("boom", 12, {"EI": 1.0})))
    assert isinstance(e, cl.SimulationError) and e.index == 12 and e.inputs == {"EI": 1.0} and str(e) == "boom"


def _small_and_big():
    rng = np.random.default_rng(1)
    t = np.linspace(0, 1, 30)
    base = np.vstack([np.sin(np.pi * t), np.sin(2 * np.pi * t), np.sin(3 * np.pi * t)])
    big = cl.KLExpansion.fit(rng.normal(size=(4000, 3)) * [3, 2, 1] @ base, t)
    small = cl.KLExpansion.fit(rng.normal(size=(100, 3)) * [3, 2, 1] @ base, t)
    return small, big


def test_compare_kl_and_the_numbers_of_chapter_12():
    from cranelib.studies.sweep.kl_study import compare_kl, distance_slope, summarize

    small, big = _small_and_big()
    same = compare_kl(big, big, k=3)
    assert np.all(same["eig_rel"] == 0) and np.all(same["phi_dist"] == 0)
    d = compare_kl(small, big, k=2)
    assert d["scatter"] == pytest.approx(np.sqrt(2 / 100)) and np.all(d["eig_rel"] > 0) and np.all(d["phi_dist"] < 0.5)
    with pytest.raises(ValueError, match="k = 5"):
        compare_kl(small, big, k=5)
    numbers = summarize(small, big, [50, 100, 1000, 4000], [1.2, 1.1, 1.01, 1.0], k=2, p=2)
    assert numbers["ns_near"] == 100 and numbers["cov_dev"] == pytest.approx(0.1)
    assert numbers["eig_rel_max"] == d["eig_rel"].max() and numbers["scatter"] == d["scatter"]
    ns = np.array([100, 200, 400, 800, 1600, 10**7])
    assert distance_slope(ns, 1 + 1 / np.sqrt(ns)) == pytest.approx(-0.5, abs=0.01)
    assert np.isnan(distance_slope(ns[-3:], 1 + 1 / np.sqrt(ns[-3:])))


def test_sweep_figures():
    from cranelib.figures import sweep as figures_sweep

    ns = np.array([100, 200, 400, 1000])
    f = figures_sweep.fig_covariance_convergence(ns, [1.1, 0.95, 1.02, 1.0], n_mark=200)
    assert len(f.axes) == 2 and len(f.axes[1].lines) == 3  # the distance, the Ns^-1/2 line, the mark
    t = np.linspace(0, 1, 5)
    g = figures_sweep.fig_kl_small_vs_large([1, 2], [0.1, 0.01], [0.1, 0.02], t, np.eye(5)[:, :2], -np.eye(5)[:, :2], 9, 3)
    assert len(g.axes) == 2 and np.array_equal(g.axes[1].lines[1].get_ydata(), np.eye(5)[:, 0])  # sign aligned


# --------------------------------------------------------------------------- on the cluster
def test_kl_equals_one_shot_fit_on_the_stored_curves(client, reference, tmp_path, capsys):
    r = run_sweep(200, 11, client=client, store=tmp_path / "s.zarr", store_curves=True, progress=True,
                 cov_norms=True, **SMALL)
    assert "100%" in capsys.readouterr().out  # Dask's progress bar
    curves = r.curves[:]
    assert curves.shape == (200, 1501) and r.n_computed == 5
    one = cl.KLExpansion.fit(curves, r.t)
    np.testing.assert_allclose(r.kl.mean, one.mean, rtol=1e-13, atol=1e-16)
    scale = np.abs(one.covariance).max()
    assert np.abs(r.kl.covariance - one.covariance).max() < 1e-12 * scale
    np.testing.assert_allclose(r.kl.eigenvalues[:5], one.eigenvalues[:5], rtol=1e-10)
    np.testing.assert_allclose(np.abs(r.kl.eigenfunctions[:, :3]), np.abs(one.eigenfunctions[:, :3]), atol=1e-8)
    ns, norms = r.cov_norms  # Eq. 14 along the way: every block of chunk 0, then the tree's left spine
    assert ns.tolist() == [20, 40, 80, 160, 200]
    np.testing.assert_allclose(norms, cl.covariance_norm_curve(curves, ns), rtol=1e-12)
    q = cl.quantities(r.X[:], curves, r.t)
    assert np.array_equal(r.qoi[:], q.as_array())
    _same(r, reference)  # a store changes nothing
    assert np.array_equal(sw.completed_chunks(r.store), np.arange(5))


def test_the_time_is_measured_per_phase(client, reference, tmp_path):
    from cranelib.studies.sweep.timers import PHASES, PhaseTimer

    T = reference.timings
    assert set(T) == {"compute_s", "kl_s", *PHASES}
    assert T["store_s"] == 0.0 and all(T[k] > 0 for k in ("compute_s", "kl_s", "simulate_s", "accumulate_s", "qoi_s"))
    r = run_sweep(200, 11, client=client, store=tmp_path / "t.zarr", **SMALL)
    assert r.timings["store_s"] > 0 and r.timings["simulate_s"] > 0
    # each task's seconds counted once: on 2 workers they sum to at most twice the wall time
    assert sum(r.timings[k] for k in PHASES) <= 2 * r.timings["compute_s"] + 0.05
    again = run_sweep(200, 11, client=client, store=tmp_path / "t.zarr", **SMALL)  # nothing left to compute
    assert again.n_computed == 0
    assert again.timings["simulate_s"] == again.timings["accumulate_s"] == again.timings["qoi_s"] == 0.0
    with pytest.raises(ValueError, match="phase = 'nap' is invalid; allowed: simulate_s"):
        with PhaseTimer()("nap"):
            pass


def test_result_does_not_depend_on_chunk_size(client, reference):
    r = run_sweep(200, 11, client=client, chunk=100, block=20)
    assert np.array_equal(r.X, reference.X) and np.array_equal(r.qoi, reference.qoi)
    scale = np.abs(reference.kl.covariance).max()
    assert np.abs(r.kl.covariance - reference.kl.covariance).max() < 1e-13 * scale
    other_seed = run_sweep(40, 12, client=client, **SMALL)
    assert not np.allclose(other_seed.X, reference.X[:40])


def test_float32_store_and_other_quantity(client, tmp_path):
    r = run_sweep(40, 3, client=client, store=tmp_path / "f.zarr", store_curves=True, float32=True,
                 quantity="velocity", chunk=20, block=20)
    assert r.curves.dtype == np.float32
    one = cl.KLExpansion.fit(r.curves[:].astype(np.float64), r.t)
    np.testing.assert_allclose(r.kl.eigenvalues[0], one.eigenvalues[0], rtol=1e-5)  # float32 rounding of the curves
    direct = cl.simulate_batch(r.X[:])
    np.testing.assert_allclose(r.curves[:], direct.velocity, rtol=1e-6, atol=1e-6 * np.abs(direct.velocity).max())


def test_kernels_of_the_same_bits_share_a_store_the_inline_sincos_does_not(client, reference, tmp_path):
    path = tmp_path / "k.zarr"
    exact = run_sweep(200, 11, client=client, store=path, kernel="reference", **SMALL)
    _same(exact, reference)  # the reference kernel and the lanes: the same sweep, bit for bit
    assert "kernel" not in exact.settings
    assert run_sweep(200, 11, client=client, store=path, **SMALL).n_computed == 0  # resumed, nothing left
    with pytest.raises(FileExistsError, match="differs in kernel"):
        run_sweep(200, 11, client=client, store=path, kernel="lanes_fast", **SMALL)
    fast = run_sweep(200, 11, client=client, kernel="lanes_fast", **SMALL)
    assert fast.settings["kernel"] == "lanes_fast"
    np.testing.assert_array_equal(np.asarray(fast.X[:]), np.asarray(reference.X[:]))  # the same sample
    # the criterion for another arithmetic: the same numbers to 1e-12 relative
    scale = np.abs(reference.kl.covariance).max()
    assert np.abs(fast.kl.covariance - reference.kl.covariance).max() <= 1e-12 * scale
    np.testing.assert_allclose(np.asarray(fast.qoi[:]), np.asarray(reference.qoi[:]), rtol=1e-12, atol=0)


def test_store_of_other_settings_is_refused(client, tmp_path):
    path = tmp_path / "s.zarr"
    run_sweep(40, 3, client=client, store=path, chunk=20, block=20)
    with pytest.raises(FileExistsError, match="differs in seed"):
        run_sweep(40, 4, client=client, store=path, chunk=20, block=20)
    again = run_sweep(40, 3, client=client, store=path, chunk=20, block=20)
    assert again.n_computed == 0  # finished store: nothing recomputed
    other = tmp_path / "notes"
    other.mkdir()
    (other / "keep.txt").write_text("x")
    with pytest.raises(FileExistsError, match="not a cranelib sweep store"):
        run_sweep(40, 3, client=client, store=other, chunk=20, block=20, overwrite=True)
    assert (other / "keep.txt").exists()


def _inject_failure(target_ei):
    """On a worker: make simulate_batch fail for the configuration whose EI is ``target_ei`` (fault injection)."""
    sm = sys.modules["cranelib.physics.simulate"]  # (the attribute cranelib.physics.simulate is the function)

    orig = getattr(sm, "_test_original", sm.simulate_batch)
    sm._test_original = orig

    def failing(X, *a, **k):
        hit = np.flatnonzero(np.asarray(X)[:, 0] == target_ei)
        if hit.size:
            raise sm.SimulationError(f"simulation of sample {int(hit[0])} failed (injected by the test)")
        return orig(X, *a, **k)

    sm.simulate_batch = failing
    sys.modules["cranelib.studies.sweep.run"].simulate_batch = failing  # the sweep's own name of it


def _remove_failure():
    sm = sys.modules["cranelib.physics.simulate"]  # (the attribute cranelib.physics.simulate is the function)

    if hasattr(sm, "_test_original"):
        sm.simulate_batch = sm._test_original
        sys.modules["cranelib.studies.sweep.run"].simulate_batch = sm._test_original
        del sm._test_original


def test_failing_chunk_reports_configuration_keeps_completed_chunks_and_resumes(client, reference, tmp_path):
    plan = sw._make_plan(200, 11, sw.SweepSetup(chunk=40, block=20), cl.InputDistribution(cl.CraneParams(), 0.1))
    target = sw.block_inputs(plan, 6)[10]  # global row 130, in chunk 3 of 5
    path = tmp_path / "s.zarr"
    client.run(_inject_failure, float(target[0]))
    try:
        with pytest.raises(cl.SimulationError, match=r"configuration 130 .*4 of 5 chunks are complete") as info:
            run_sweep(200, 11, client=client, store=path, **SMALL)
    finally:
        client.run(_remove_failure)
    assert info.value.index == 130 and info.value.inputs["EI"] == target[0]
    assert np.array_equal(sw.completed_chunks(path), [0, 1, 2, 4])
    resumed = run_sweep(200, 11, client=client, store=path, **SMALL)  # the interrupted sweep, resumed
    assert resumed.n_computed == 1
    _same(resumed, reference)


@pytest.mark.slow
def test_killed_driver_then_resume_equals_uninterrupted_run(client, reference, tmp_path):
    path = tmp_path / "s.zarr"
    code = (f"import cranelib.studies.sweep.run as s; s.sweep(200, 11, store={str(path)!r}, setup=s.SweepSetup(chunk=40, block=20))")
    proc = subprocess.Popen([sys.executable, "-c", code], start_new_session=True)
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and proc.poll() is None:
            if path.exists() and sw.completed_chunks(path).size >= 1:
                break
            time.sleep(0.02)
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)  # the driver and its LocalCluster, without warning
    finally:
        proc.wait()
    done = sw.completed_chunks(path).size
    if done == 5:
        pytest.skip("the sweep finished before it could be interrupted (machine too fast for this size)")
    assert done >= 1
    resumed = run_sweep(200, 11, client=client, store=path, **SMALL)
    assert resumed.n_computed == 5 - done
    _same(resumed, reference)


@pytest.mark.slow
def test_worker_killed_mid_sweep_gives_the_identical_result():
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None)
    c = distributed.Client(cluster)
    try:
        ref = run_sweep(2000, 5, client=c, chunk=200, block=100)
        pids = c.run(os.getpid)  # {worker address: process id}
        out = {}
        th = threading.Thread(target=lambda: out.setdefault("r", run_sweep(2000, 5, client=c, chunk=200, block=100)))
        th.start()
        busy, deadline = [], time.monotonic() + 60
        while time.monotonic() < deadline and not busy:
            busy = [w for w, keys in c.processing().items() if any("sweep-chunk" in str(k) for k in keys)]
            time.sleep(0.01)
        assert busy, "no chunk started"
        time.sleep(0.1)  # inside simulate_batch of that chunk
        os.kill(pids[busy[0]], signal.SIGKILL)
        th.join(180)
        assert not th.is_alive()
        assert pids[busy[0]] not in c.run(os.getpid).values()  # the worker really died (and was replaced)
        _same(out["r"], ref)
    finally:
        c.close()
        cluster.close()


def test_command_line_refuses_other_settings_and_resumes(client, tmp_path, capsys):
    from cranelib.__main__ import main

    out = str(tmp_path / "cli.zarr")
    args = ["sweep", "--samples", "40", "--seed", "3", "--out", out, "--chunk", "20", "--block", "20",
            "--scheduler", client.scheduler.address]
    assert main(args) == 0
    assert "(2 of 2 chunks computed now)" in capsys.readouterr().out
    assert main(args[:4] + ["4"] + args[5:]) == 2  # another seed on the same store
    assert "differs in seed" in capsys.readouterr().err and sw.open_sweep(out).settings["seed"] == 3
    assert main(args) == 0 and "(0 of 2 chunks computed now)" in capsys.readouterr().out  # same settings: resumed
    assert main(args[:4] + ["4"] + args[5:] + ["--force", "--quiet"]) == 0
    assert sw.open_sweep(out).settings["seed"] == 4
    assert main(args[:2] + ["0"] + args[3:]) == 2 and "n_samples = 0" in capsys.readouterr().err


@pytest.mark.slow
def test_command_line_on_its_own_local_cluster(tmp_path):
    out = tmp_path / "own.zarr"
    r = subprocess.run([sys.executable, "-m", "cranelib", "sweep", "--samples", "40", "--seed", "3", "--out", str(out),
                        "--chunk", "20", "--block", "20", "--store-curves", "--float32"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    res = sw.open_sweep(out)
    assert res.curves.dtype == np.float32 and res.n_samples == 40 and "swept 40 configurations" in r.stdout


# --------------------------------------------------------------------------- issue 23: nothing silently wrong
def test_bad_store_or_model_is_refused_before_a_store_or_cluster_exists(tmp_path):
    path = tmp_path / "s.zarr"
    with pytest.raises(ValueError, match=r"dt = 0.5 s is invalid"):
        run_sweep(40, 3, client=object(), store=path, base=cl.CraneParams(dt=0.5), chunk=20, block=20)
    assert not path.exists()  # nothing left behind to block the corrected command
    with pytest.raises(FileNotFoundError, match="does not exist; create it first"):
        run_sweep(40, 3, client=object(), store=tmp_path / "no" / "s.zarr", chunk=20, block=20)


def test_cli_checks_its_options_before_connecting_to_the_scheduler(tmp_path, capsys):
    from cranelib.__main__ import main

    t0 = time.perf_counter()  # 10.255.255.1 does not answer: connecting would wait for distributed's 30 s timeout
    for bad, msg in ((["--samples", "1"], "n_samples = 1 is invalid"), (["--samples", "40", "--dt", "0.5"], "dt = 0.5 s"),
                     (["--samples", "40", "--chunk", "30"], "chunk = 30 is invalid")):
        rc = main(["sweep", *bad, "--out", str(tmp_path / "s.zarr"), "--block", "20", "--scheduler", "tcp://10.255.255.1:8786"])
        assert rc == 2 and msg in capsys.readouterr().err
    assert time.perf_counter() - t0 < 20 and not (tmp_path / "s.zarr").exists()


def test_unused_store_of_other_settings_is_replaced_without_force(client, tmp_path):
    from cranelib.studies.sweep import store as st

    path = str(tmp_path / "s.zarr")
    old = sw._make_plan(40, 9, sw.SweepSetup(chunk=20, block=20), cl.InputDistribution(cl.CraneParams(dt=0.02), 0.1))
    st.prepare_store(path, old.settings(), old.base.n_steps + 1, old.base.t, False)  # created, no chunk completed
    r = run_sweep(40, 3, client=client, store=path, chunk=20, block=20)
    assert r.n_computed == 2 and r.settings["seed"] == 3
    with pytest.raises(FileExistsError, match=r"holds another sweep with 2 completed chunk\(s\) \(differs in seed\)"):
        run_sweep(40, 4, client=client, store=path, chunk=20, block=20)


@pytest.mark.parametrize("store", [False, True])
def test_n_samples_the_block_does_not_divide(client, tmp_path, store):
    # 50 rows in blocks of 20 and chunks of 40: chunk 1 ends with a partial block of 10 rows
    kw = dict(store=tmp_path / "p.zarr", store_curves=True) if store else {}
    r = run_sweep(50, 6, client=client, chunk=40, block=20, **kw)
    plan = sw._make_plan(50, 6, sw.SweepSetup(chunk=40, block=20), cl.InputDistribution(cl.CraneParams(), 0.1))
    X = np.concatenate([sw.block_inputs(plan, b) for b in range(plan.n_blocks)])
    assert plan.n_blocks == 3 and X.shape == (50, 5)
    assert np.array_equal(np.asarray(r.X[:]), X) and r.kl.n_samples == 50
    direct = cl.simulate_batch(X)
    assert np.array_equal(np.asarray(r.qoi[:]), cl.quantities(X, direct.displacement, direct.t).as_array())
    one = cl.KLExpansion.fit(direct.displacement, direct.t)
    np.testing.assert_allclose(r.kl.mean, one.mean, rtol=1e-12, atol=1e-16)
    assert np.abs(r.kl.covariance - one.covariance).max() < 1e-12 * np.abs(one.covariance).max()
    if store:
        assert np.array_equal(r.curves[:], direct.displacement)


def _chunk_file(path, array, block):
    return path / array / "c" / str(block) / "0"


@pytest.mark.parametrize("array, block, damage, why", [
    ("qoi", 3, "delete", r"missing \(its Zarr chunk reads as the NaN fill value\)"),
    ("X", 7, "garble", r"unreadable \(.*\)"),
    ("curves", 0, "delete", r"missing \(.*\)"),
])
def test_a_damaged_chunk_is_named_on_open_and_recomputed_on_resume(client, reference, tmp_path, array, block, damage, why):
    path = tmp_path / "s.zarr"
    run_sweep(200, 11, client=client, store=path, store_curves=True, **SMALL)
    f = _chunk_file(path, array, block)
    assert f.is_file()
    if damage == "delete":
        f.unlink()
    else:
        f.write_bytes(b"\x28\xb5\x2f\xfd" + bytes(range(256)) * 4)  # a zstd magic number, then garbage
    rows = rf"rows {block * 20}\.\.{block * 20 + 19} \(block {block}\) are {why}"
    with pytest.raises(ValueError, match=rf"^store = .* is damaged: array '{array}' {rows}; run the same sweep again"):
        sw.open_sweep(path)
    resumed = run_sweep(200, 11, client=client, store=path, store_curves=True, **SMALL)
    assert resumed.n_computed == 0 and resumed.repaired == [(array, block * 20, block * 20 + 19)]
    _same(resumed, reference)
    again = sw.open_sweep(path)
    _same(again, reference)
    np.testing.assert_array_equal(again.curves[:], cl.simulate_batch(reference.X).displacement)


def test_cli_reports_the_recomputed_block(client, tmp_path, capsys):
    from cranelib.__main__ import main

    out = tmp_path / "cli.zarr"
    args = ["sweep", "--samples", "40", "--seed", "3", "--out", str(out), "--chunk", "20", "--block", "20",
            "--scheduler", client.scheduler.address]
    assert main(args) == 0
    _chunk_file(out, "qoi", 1).unlink()
    capsys.readouterr()
    assert main(args) == 0
    assert "(0 of 2 chunks computed now, 1 damaged block(s) of stored rows recomputed)" in capsys.readouterr().out
    assert np.all(np.isfinite(sw.open_sweep(out).qoi[:]))


def test_full_disk_names_the_store_and_the_rows(tmp_path, monkeypatch):
    import errno

    from cranelib.studies.sweep import store as st

    path = str(tmp_path / "s.zarr")
    plan = sw._make_plan(40, 3, sw.SweepSetup(chunk=20, block=20), cl.InputDistribution(cl.CraneParams(), 0.1))
    st.prepare_store(path, plan.settings(), plan.base.n_steps + 1, plan.base.t, False)

    class Full:
        def __getitem__(self, name):
            return self

        def __setitem__(self, key, value):
            raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(st, "open_group", lambda store, mode: Full())
    with pytest.raises(OSError, match=rf"^\[Errno 28\] no space left on the device of store = '{path}' while writing "
                                      r"rows 20\.\.39 \(block 1\); the completed chunks are kept"):
        sw._run_chunk(plan, 1, path, 1)


@pytest.mark.slow
def test_ctrl_c_is_answered_within_a_second_while_chunks_run_for_seconds(tmp_path):
    """Chunks of 20000 configurations (seconds each): the sweep's own workers are stopped mid-task, not waited for
    (the graceful close took 2.4 s); the store then resumes to the uninterrupted sweep's numbers."""
    out = tmp_path / "k.zarr"
    cmd = [sys.executable, "-m", "cranelib", "sweep", "--samples", "100000", "--out", str(out), "--quiet"]
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True,
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        deadline = time.monotonic() + 240
        while time.monotonic() < deadline and p.poll() is None and not (out.exists() and sw.completed_chunks(out).size):
            time.sleep(0.02)
        assert p.poll() is None, p.communicate()
        t0 = time.monotonic()
        os.killpg(p.pid, signal.SIGINT)
        _, err = p.communicate(timeout=60)
        answered = time.monotonic() - t0
    finally:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGKILL)
    assert p.returncode == 130 and "interrupted; the completed chunks are kept" in err, err[-3000:]
    assert answered <= 1.0, f"Ctrl-C answered after {answered:.2f} s"
    done = sw.completed_chunks(out).size
    assert 1 <= done < 5
    assert subprocess.run(cmd, capture_output=True, text=True, timeout=300).returncode == 0  # resumed
    resumed = sw.open_sweep(out)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as c, \
            distributed.Client(c) as client:
        whole = sw.sweep(100000, 2023, client=client)
    _same(resumed, whole)


@pytest.mark.slow
def test_ctrl_c_of_the_command_line_prints_one_line(tmp_path):
    out = tmp_path / "c.zarr"
    p = subprocess.Popen([sys.executable, "-m", "cranelib", "sweep", "--samples", "4000", "--out", str(out), "--chunk",
                          "200", "--block", "100", "--quiet"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         start_new_session=True, preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        deadline = time.monotonic() + 240
        while time.monotonic() < deadline and p.poll() is None and not (out.exists() and sw.completed_chunks(out).size):
            time.sleep(0.05)
        assert p.poll() is None, p.communicate()
        os.killpg(p.pid, signal.SIGINT)  # what a terminal does on Ctrl-C: the whole process group
        _, err = p.communicate(timeout=120)
    finally:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGKILL)
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert p.returncode == 130, err[-3000:]
    assert lines == [f"interrupted; the completed chunks are kept in {str(out)!r}: run the same command to resume"], err[-3000:]


def test_moments_are_exactly_symmetric_and_reading_them_midway_changes_nothing():
    """Only the upper triangle of M2 is accumulated and mirrored when read: reading it between updates (as the
    covariance-norm curve does) leaves the same bits as not reading it, M2 is exactly symmetric, and the
    covariance is np.cov's."""
    rng = np.random.default_rng(1)
    x = rng.normal(size=(70, 9)) * np.linspace(1.0, 3.0, 9) + 2.0
    read, quiet = MomentAccumulator(9), MomentAccumulator(9)
    for a, b in ((0, 7), (7, 40), (40, 41), (41, 70)):
        read.update(x[a:b])
        read.covariance()
        quiet.update(x[a:b])
    assert np.array_equal(read.m2, quiet.m2) and np.array_equal(quiet.m2, quiet.m2.T)
    np.testing.assert_allclose(quiet.covariance(), np.cov(x.T), rtol=1e-12)
    merged = MomentAccumulator.from_moments(read.n, read.mean, read.m2).merge(quiet)
    both = MomentAccumulator(9)
    both.update(x)
    both.update(x)
    np.testing.assert_allclose(merged.covariance(), both.covariance(), rtol=1e-12)
    assert np.array_equal(merged.m2, merged.m2.T)


def test_a_node_keeps_half_of_m2_and_a_node_of_an_older_sweep_still_reads(tmp_path):
    """Nodes store the upper triangle of M2 (``m2_upper``); a node written whole (``m2``, earlier versions) reads
    back the same; a packed M2 of the wrong length is refused naming both sizes."""
    from cranelib.studies.sweep import store as _store

    rng = np.random.default_rng(3)
    acc = MomentAccumulator(7)
    acc.update(rng.normal(size=(12, 7)))
    acc.update(rng.normal(size=(5, 7)) + 1.0)
    os.makedirs(_store.moments_dir(str(tmp_path)), exist_ok=True)
    _store.write_node(str(tmp_path), 0, 1, acc)
    g = _store.open_group(_store.node_path(str(tmp_path), 0, 1), "r")
    assert "m2" not in g and g["m2_upper"].shape == (28,)
    new = _store.read_node(str(tmp_path), 0, 1)
    old = _store.open_group(_store.node_path(str(tmp_path), 1, 2), "w")
    old.create_array("mean", data=acc.mean)
    old.create_array("m2", data=acc.m2, chunks=acc.m2.shape)
    old.attrs["n"] = acc.n
    back = _store.read_node(str(tmp_path), 1, 2)
    for r in (new, back):
        assert r.n == 17 and np.array_equal(r.mean, acc.mean) and np.array_equal(r.m2, acc.m2)
    with pytest.raises(ValueError, match=r"packed M2 must have shape \(28,\) for a mean of 7 points, got \(27,\)"):
        MomentAccumulator.from_packed(17, acc.mean, np.zeros(27))
