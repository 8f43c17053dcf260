"""Safety of the solver and its command line: output files, Ctrl-C, memory, validity, failures, cache, batch files."""

import importlib
import os
import pickle
import signal
import subprocess
import sys
import time
import warnings
import zipfile

import numpy as np
import pytest

import cranelib as cl
from cranelib.__main__ import main

simmod = importlib.import_module("cranelib.physics.simulate")
P0 = cl.CraneParams()
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def _cli(*args, **kw):
    env = dict(os.environ, PYTHONPATH=ROOT + os.pathsep + os.environ.get("PYTHONPATH", ""))
    return subprocess.Popen([sys.executable, "-m", "cranelib", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, cwd=ROOT, env=env, **kw)


# ------------------------------------------------------------------------------------------ output files
def test_two_concurrent_writers_one_wins_the_other_gets_a_clear_error(tmp_path):
    out = tmp_path / "runs.npz"
    # both pass the up-front check (no file yet) and race for the name when publishing their result
    procs = [_cli("simulate", "--samples", "1500", "--seed", str(s), "--out", str(out), "--quiet") for s in (1, 2)]
    res = [(p.wait(timeout=120), p.stderr.read()) for p in procs]
    codes = sorted(rc for rc, _ in res)
    assert codes == [0, 2], res
    loser = next(err for rc, err in res if rc == 2)
    assert "already exists; refusing to overwrite it (pass --force" in loser
    assert loser.count("\n") == 1  # one line, no traceback
    R = cl.BatchResponse.load(out)  # complete, from the winner
    winner = R.meta["seed"]
    assert winner in (1, 2) and np.array_equal(R.X, cl.sample_inputs(1500, seed=winner))
    assert [f.name for f in tmp_path.iterdir()] == ["runs.npz"]  # no temporary file left


def test_output_path_checked_before_any_work(tmp_path, monkeypatch, capsys):
    def boom(*a, **k):
        raise AssertionError("the simulation must not start")

    monkeypatch.setattr(simmod, "simulate_batch", boom)
    monkeypatch.setattr(importlib.import_module("cranelib.__main__"), "simulate_batch", boom)  # the CLI's own name
    (tmp_path / "old.npz").write_bytes(b"old")
    assert main(["simulate", "--samples", "3", "--out", str(tmp_path / "old.npz")]) == 2
    assert "refusing to overwrite" in capsys.readouterr().err
    assert (tmp_path / "old.npz").read_bytes() == b"old"
    assert main(["simulate", "--samples", "3", "--out", str(tmp_path / "nope" / "r.npz")]) == 2
    assert "does not exist" in capsys.readouterr().err
    assert main(["simulate", "--samples", "3", "--out", str(tmp_path)]) == 2
    assert "is a folder" in capsys.readouterr().err
    rep = importlib.import_module("cranelib.studies.reproduce")
    monkeypatch.setattr(rep, "reproduce", boom)
    (tmp_path / "res.json").write_text("{}")
    assert main(["reproduce", "--profile", "quick", "--json", str(tmp_path / "res.json"), "--quiet"]) == 2
    assert "refusing to overwrite" in capsys.readouterr().err
    assert main(["reproduce", "--profile", "quick", "--json", str(tmp_path / "no" / "r.json")]) == 2
    assert "does not exist" in capsys.readouterr().err


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only folders")
def test_unwritable_output_folder_is_refused_first(tmp_path, capsys):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    try:
        assert main(["simulate", "--samples", "3", "--out", str(ro / "r.npz")]) == 2
        assert "is not writable" in capsys.readouterr().err
    finally:
        ro.chmod(0o700)


# ------------------------------------------------------------------------------------------------ Ctrl-C
def test_ctrl_c_stops_a_large_batch_within_seconds_and_writes_nothing(tmp_path):
    out = tmp_path / "big.npz"
    # 10000 configurations with 300 modes: ~35 s of work on two cores, 240 MB of outputs. The child gets
    # the default SIGINT disposition, as a command typed in a terminal has: when the suite itself runs as
    # a background job, its shell has set SIGINT to "ignored", which children inherit (POSIX), and a
    # Ctrl-C would then rightly be ignored
    p = _cli("simulate", "--samples", "10000", "--n-modes", "300", "--dt", "0.02", "--seed", "3", "--out", str(out),
             "--quiet", preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    time.sleep(2.5)  # import, sampling and the first chunks
    if p.poll() is not None:
        pytest.skip(f"the batch finished before the signal (rc {p.returncode}): a machine too fast for this test")
    t0 = time.perf_counter()
    p.send_signal(signal.SIGINT)
    try:
        _, err = p.communicate(timeout=20)
    finally:
        p.kill()
    latency = time.perf_counter() - t0
    assert latency < 3.0, latency
    assert p.returncode == 130 and "interrupted; no output file was written" in err
    assert list(tmp_path.iterdir()) == []


def test_chunking_does_not_change_the_numbers(monkeypatch):
    X = cl.sample_inputs(40, seed=5)
    ref = cl.simulate_batch(X, scheme="paper")
    calls = []
    real = simmod.solver.run
    monkeypatch.setattr(simmod, "FIRST_CHUNK_WORK", 1.0)  # one row first, then chunks sized by time
    monkeypatch.setattr(simmod, "CHUNK_SECONDS", 1e-4)
    monkeypatch.setattr(simmod.solver, "run", lambda kind, code, *a: (calls.append(a[0].shape[0]), real(kind, code, *a))[1])
    R = cl.simulate_batch(X, scheme="paper")
    assert len(calls) > 3 and sum(calls) == 40 and calls[0] == 1
    for name in ("displacement", "velocity", "acceleration", "theta"):
        assert np.array_equal(getattr(R, name), getattr(ref, name))


# ------------------------------------------------------------------------------------------------ memory
@pytest.mark.parametrize("kw,what", [
    (dict(v=1e-6), r"600000001 time steps"),
    (dict(dt=1e-7), r"150000001 time steps"),
    (dict(n_modes=10**6), r"N = 1000000 modes"),
])
def test_allocation_guard_single(kw, what):
    t0 = time.perf_counter()
    with pytest.raises(ValueError, match=rf"simulate would need about .* GiB of memory \(.*{what}.*more than the .* "
                                         r"available\); use a larger dt") as e:
        cl.simulate(P0.replace(**kw))
    assert isinstance(e.value, MemoryError)
    assert time.perf_counter() - t0 < 1.0  # refused before allocating


def test_allocation_guard_batch_and_sampling(monkeypatch):
    X = np.broadcast_to(P0.inputs(), (10**7, 5))  # a view: 400 MB if copied
    with pytest.raises(MemoryError, match=r"simulate_batch would need about .* \(10000000 samples x 1501 time steps .* "
                                          r"simulate X in chunks of at most \d+ rows"):
        cl.simulate_batch(X)
    with pytest.raises(MemoryError, match=r"sample_inputs would need about .* TiB"):
        cl.sample_inputs(10**11, seed=1)
    common = importlib.import_module("cranelib._common.validation")
    monkeypatch.setattr(common, "available_memory_bytes", lambda: 2_000_000)
    monkeypatch.setattr(simmod, "MEMORY_CHECK_ABOVE", 0)
    with pytest.raises(MemoryError, match=r"simulate_batch would need about 4.\d+ MiB .* chunks of at most \d+ rows"):
        cl.simulate_batch(cl.sample_inputs(100, seed=1))
    cl.simulate_batch(cl.sample_inputs(5, seed=1))  # a small batch still runs


def test_memory_guard_takes_the_address_space_limit_first(tmp_path):
    # under `ulimit -v` numpy's MemoryError came before the guard, which read only /proc/meminfo
    code = ("import resource; soft = 3 * 2**30; resource.setrlimit(resource.RLIMIT_AS, "
            "(soft, resource.getrlimit(resource.RLIMIT_AS)[1]))\n"
            "import cranelib as cl\nfrom cranelib._common.validation import available_memory_bytes as a\n"
            "assert a() < soft, a()\n"
            "try:\n    cl.simulate_batch(cl.sample_inputs(60000, seed=1))\n"
            "except MemoryError as e:\n    print(type(e).__name__, e)\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr[-2000:]
    assert r.stdout.startswith("InsufficientMemoryError simulate_batch would need about 2.6"), r.stdout
    assert "GiB available" in r.stdout and float(r.stdout.split(" of the ")[1].split()[0]) < 3.0


def test_memory_guard_reads_the_cgroup_limit(tmp_path):
    from cranelib._common import validation as v

    (tmp_path / "cg").write_text("0::/jobs/me\n")
    leaf, parent = tmp_path / "fs" / "jobs" / "me", tmp_path / "fs" / "jobs"
    leaf.mkdir(parents=True)
    (leaf / "memory.max").write_text("max\n")
    (leaf / "memory.current").write_text("100\n")
    (parent / "memory.max").write_text("5000\n")  # the limit is set on the parent: it binds the leaf too
    (parent / "memory.current").write_text("1200\n")
    assert v._cgroup_left(str(tmp_path / "fs"), str(tmp_path / "cg")) == 3800
    (tmp_path / "cg1").write_text("4:memory:/jobs/me\n")  # cgroup v1
    v1 = tmp_path / "fs" / "memory" / "jobs" / "me"
    v1.mkdir(parents=True)
    (v1 / "memory.limit_in_bytes").write_text("9223372036854771712\n")  # v1's "no limit"
    (v1 / "memory.usage_in_bytes").write_text("10\n")
    assert v._cgroup_left(str(tmp_path / "fs"), str(tmp_path / "cg1")) is None
    (v1 / "memory.limit_in_bytes").write_text("1000\n")
    assert v._cgroup_left(str(tmp_path / "fs"), str(tmp_path / "cg1")) == 990


def test_memory_guard_is_the_smallest_of_the_three(monkeypatch):
    from cranelib._common import validation as v

    for vals, want in [((8, 3, 5), 3), ((8, None, 5), 5), ((None, None, None), None), ((4, None, None), 4)]:
        monkeypatch.setattr(v, "_meminfo_available", lambda: vals[0])
        monkeypatch.setattr(v, "_address_space_left", lambda: vals[1])
        monkeypatch.setattr(v, "_cgroup_left", lambda: vals[2])
        assert v.available_memory_bytes() == want


# ---------------------------------------------------------------------------------------------- validity
def test_paper_monte_carlo_is_within_the_model_range():
    X = cl.sample_inputs(1000, seed=2023)
    with warnings.catch_warnings():
        warnings.simplefilter("error", cl.PhysicalValidityWarning)
        R = cl.simulate_batch(X)
    # the measured margins that the bounds are chosen against (module constants of cranelib.physics.simulate)
    assert np.abs(R.displacement).max() / P0.L < 0.06 < simmod.MAX_DEFLECTION_PER_SPAN
    assert np.abs(R.theta).max() < 0.02 < simmod.MAX_SWING_ANGLE


def test_huge_payload_warns_and_can_raise():
    p = P0.replace(m_p=1e7)
    with pytest.warns(cl.PhysicalValidityWarning, match=r"peak \|deflection\| at x = 3 m is 33573.1 m = 5.6e\+03 L, "
                                                        r"beyond the small-deflection bound L/10 = 0.6 m"):
        cl.simulate(p)
    with pytest.raises(cl.PhysicalValidityError, match="peak .deflection"):
        cl.simulate(p, validity="raise")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        cl.simulate(p, validity="ignore")
    with pytest.warns(cl.PhysicalValidityWarning, match=r"peak \|swing angle\| is 1.2 rad .* bound pi/3"):
        cl.simulate(P0.replace(theta0=1.2))


def test_batch_validity_names_samples_and_count():
    X = cl.sample_inputs(30, seed=4)
    X[[4, 9], 3] = [5e3, 2e4]
    with pytest.warns(cl.PhysicalValidityWarning, match=r"in 2 of 30 samples \(first: sample 4, .*largest: sample 9"):
        R = cl.simulate_batch(X, scheme="paper")
    assert np.all(np.isfinite(R.displacement))


@pytest.mark.parametrize("outputs", [("displacement",), "peak", ("velocity", "theta")])
def test_batch_validity_is_checked_whatever_curves_are_kept(outputs):
    """The lanes keep the peaks |w| and |theta| themselves: the same message as from the four curves, and as the
    reference kernel's, when neither curve is kept (before, the check needed both curves)."""
    X = cl.sample_inputs(30, seed=4)
    X[[4, 9], 3] = [5e3, 2e4]
    base = P0.replace(theta0=1.1)  # a swing beyond pi/3 as well
    msgs = []
    for kernel, outs in (("reference", None), ("lanes", None), ("lanes", outputs)):
        kw = {} if outs is None else {"outputs": outs}
        with pytest.warns(cl.PhysicalValidityWarning) as rec:
            cl.simulate_batch(X, base=base, scheme="paper", kernel=kernel, **kw)
        msgs.append([str(w.message) for w in rec if issubclass(w.category, cl.PhysicalValidityWarning)])
    assert msgs[0] == msgs[1] == msgs[2] and len(msgs[0]) == 1
    assert "peak |deflection| at x = 3 m exceeds" in msgs[0][0] and "peak |swing angle| exceeds" in msgs[0][0]
    with pytest.raises(cl.PhysicalValidityError, match="peak .deflection"):
        cl.simulate_batch(X, base=base, scheme="paper", outputs=outputs, validity="raise")


# ---------------------------------------------------------------------------------------------- failures
def test_failure_says_when_a_smaller_dt_helps():
    with pytest.raises(cl.SimulationError, match=r"theta = -3.19\d* rad .* With dt = 0.1724 s the same configuration "
                                                r"runs past that time, so the time step dt = 7.5 s is too large") as e:
        cl.simulate(P0.replace(dt=7.5), check_dt=False)
    assert e.value.status == 3 and e.value.time == 7.5


def test_failure_says_when_the_configuration_is_outside_the_model():
    with pytest.raises(cl.SimulationError, match=r"failed at t = 0.19 s .* swing angle left the physical range "
                                                r"\|theta\| < pi/2: theta = 1.57\d* rad .* it fails too .* the "
                                                r"configuration itself is outside the model's range"):
        cl.simulate(P0.replace(theta0=0.5, dtheta0=6.0))
    X = np.tile(P0.inputs(), (3, 1))
    with pytest.raises(cl.SimulationError, match=r"sample 0 .*3 sample\(s\) failed.*outside the model's range") as e:
        cl.simulate_batch(X, base=P0.replace(theta0=0.5, dtheta0=6.0))
    assert e.value.sample == 0


# ------------------------------------------------------------------------------------------------- cache
def _cache_files(folder, prefix, ext):
    return sorted(os.path.join(d, f) for d, _, fs in os.walk(folder) for f in fs if f.startswith(prefix) and f.endswith(ext))


def test_a_kernel_s_own_error_or_a_compile_error_is_not_taken_for_a_damaged_cache(monkeypatch, capsys):
    """Only a load that fails before anything is compiled counts as a damaged cache: an error raised by the compiled
    code itself, or numba's typing error, propagates and no cache file is removed."""
    from numba import njit

    from cranelib._common import jit as _jit

    removed = []
    monkeypatch.setattr(_jit, "remove_cache_files", lambda folder: removed.append(folder) or ["x"])

    @njit
    def boom(x):
        if x > 0:
            raise ValueError("the kernel's own error")
        return x

    with pytest.raises(ValueError, match="the kernel's own error"):
        _jit.call(boom, (1.0,), "a test kernel", 1.0)
    with pytest.raises(Exception, match="No implementation|Cannot determine|non-precise|Invalid use"):
        _jit.call(njit(lambda x: x.no_such_attribute), (1.0,), "another test kernel", 1.0)
    assert removed == []
    assert capsys.readouterr().err.count("cranelib: compiling a test kernel, once: ~") == 1


@pytest.mark.slow  # compiles the single-run and the lanes kernels twice in a private cache (~30 s on a quiet core)
def test_a_damaged_numba_cache_is_repaired_with_one_warning(tmp_path):
    """A truncated ``.nbc`` (the lanes kernel's) and a scrambled ``.nbi`` (the single run's) made every simulate and
    simulate_batch fail with an UnpicklingError; now one warning names the repair, the kernels are recompiled and
    the cache rewritten (the next run is silent), with the same numbers."""
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"), PYTHONPATH=ROOT)
    code = ("import warnings, cranelib as cl; warnings.simplefilter('always'); p = cl.CraneParams(n_modes=2); "
            "r = cl.simulate(p); b = cl.simulate_batch(cl.sample_inputs(3, seed=1), base=p); "
            "print(repr(r.displacement[750]), repr(b.displacement[1, 700]))")
    run = lambda: subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, env=env,
                                 timeout=600)
    first = run()
    assert first.returncode == 0, first.stderr
    assert first.stderr.count("cranelib: compiling the solver") == 2, first.stderr  # the notice, once per kernel
    nbc = _cache_files(tmp_path / "cache", "lanes._lanes_kernel", ".nbc")
    nbi = _cache_files(tmp_path / "cache", "newmark._single_kernel", ".nbi")
    assert len(nbc) == 1 and len(nbi) == 1, os.listdir(os.path.dirname(nbc[0]))
    os.truncate(nbc[0], 40)
    data = bytearray(open(nbi[0], "rb").read())
    data[len(data) // 3:] = bytes(reversed(data[len(data) // 3:]))
    open(nbi[0], "wb").write(bytes(data))
    for damaged in ("index", "data"):
        second = run()
        assert second.returncode == 0, second.stderr
        assert second.stdout == first.stdout
        assert second.stderr.count("numba's cache of cranelib was unreadable") == 1, second.stderr
        assert "recompiled the solver" in second.stderr
        third = run()  # repaired, the cache rewritten: silent again
        assert third.returncode == 0 and third.stderr == "" and third.stdout == first.stdout, third.stderr
        if damaged == "index":  # now the data file alone, of the kernel the first call loads
            os.truncate(_cache_files(tmp_path / "cache", "newmark._single_kernel", ".nbc")[0], 40)


# ------------------------------------------------------------------------------------------- batch files
def test_batch_file_round_trip(tmp_path):
    R = cl.simulate_batch(cl.sample_inputs(4, seed=9), base=P0.replace(n_modes=4), scheme="paper", x=2.0,
                          model="moving_force")
    path = tmp_path / "b.npz"
    assert R.save(path, seed=9, sigma=0.1) == str(path)
    S = cl.BatchResponse.load(path)
    for k in ("t", "X", "displacement", "velocity", "acceleration", "theta"):
        assert np.array_equal(getattr(S, k), getattr(R, k)), k
    assert (S.base, S.scheme, S.model, S.x, S.input_names) == (R.base, "paper", "moving_force", 2.0, R.input_names)
    assert S.meta["seed"] == 9 and S.meta["sigma"] == 0.1 and S.meta["format"] == "cranelib.batch"
    assert S.meta["format_version"] == 1 and S.meta["cranelib_version"] == cl.__version__
    with np.load(path, allow_pickle=False) as z:  # arrays only
        assert {"format", "format_version", "meta", "X", "t", "theta"} <= set(z.files)
    with pytest.raises(FileExistsError, match="refusing to overwrite"):
        R.save(path)
    S.save(path, overwrite=True)  # keeps the provenance read from the file
    assert cl.BatchResponse.load(path).meta["seed"] == 9


def test_batch_file_rejects_foreign_corrupt_and_pickled_files(tmp_path):
    R = cl.simulate_batch(cl.sample_inputs(2, seed=1))
    good = tmp_path / "good.npz"
    R.save(good)
    cases = {}
    cases["truncated"] = good.read_bytes()[: good.stat().st_size // 2]
    cases["text"] = b"hello"
    np.save(tmp_path / "pickled.npy", np.array([{"a": 1}], dtype=object), allow_pickle=True)
    cases["pickled"] = (tmp_path / "pickled.npy").read_bytes()
    np.savez(tmp_path / "f.npz", a=np.ones(3))
    cases["foreign"] = (tmp_path / "f.npz").read_bytes()
    np.savez(tmp_path / "w.npz", format=np.array("other.format"), format_version=np.array(1))
    cases["wrong_format"] = (tmp_path / "w.npz").read_bytes()
    with zipfile.ZipFile(good) as z, zipfile.ZipFile(tmp_path / "bad.npz", "w") as out:
        for n in z.namelist():
            out.writestr(n, b"\x93NUMPY garbage" if n == "displacement.npy" else z.read(n))
    cases["bad_member"] = (tmp_path / "bad.npz").read_bytes()
    cases["pickle"] = pickle.dumps({"X": np.ones((2, 5))})
    with np.load(good) as z:
        d = {k: z[k] for k in z.files}
    d["meta"] = np.array([{"evil": 1}], dtype=object)
    np.savez(tmp_path / "o.npz", **d)
    cases["npz_with_object_meta"] = (tmp_path / "o.npz").read_bytes()
    for name, data in cases.items():
        p = tmp_path / f"{name}.bin"
        p.write_bytes(data)
        with pytest.raises(ValueError, match=r"^not a cranelib batch file: .*\(.+\)$") as e:
            cl.BatchResponse.load(p)
        assert "unsafely" not in str(e.value) and "allow_pickle" not in str(e.value)  # no advice to unpickle
        if "pickle" in name:
            assert "holds pickled Python objects, which cranelib never loads" in str(e.value)
    with pytest.raises(FileNotFoundError, match="does not exist"):
        cl.BatchResponse.load(tmp_path / "missing.npz")
