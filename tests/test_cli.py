"""Command line: simulate and reproduce (quick profile)."""

import json
import subprocess
import sys

import numpy as np
import pytest

import cranelib as cl
from cranelib.__main__ import main
from cranelib.studies.reproduce import load_results

REQUIRED = {"kl_err_p10", "kl_err_p12", "kl_err_p15", "nn_mse_train", "nn_mse_val", "nn_mse_test", "nn_best_epoch",
            "r2_heldout", "sim_time_1000_s", "nn_train_time_s", "nn_predict_time_1000_s"}


def test_simulate_writes_runs_and_refuses_overwrite(tmp_path, capsys):
    out = tmp_path / "runs.npz"
    assert main(["simulate", "--samples", "6", "--seed", "7", "--out", str(out), "--quiet"]) == 0
    d = cl.BatchResponse.load(out)
    X = cl.sample_inputs(6, seed=7)
    assert np.array_equal(d.X, X) and d.t.shape == (1501,)
    assert np.array_equal(d.displacement, cl.simulate_batch(X).displacement)
    assert d.meta["seed"] == 7 and d.meta["cranelib_version"] == cl.__version__
    assert d.meta["base_params"]["EI"] == 4.5e4
    before = out.read_bytes()
    assert main(["simulate", "--samples", "3", "--out", str(out), "--quiet"]) == 2
    assert "refusing to overwrite" in capsys.readouterr().err
    assert out.read_bytes() == before
    assert main(["simulate", "--samples", "3", "--out", str(out), "--quiet", "--force"]) == 0
    assert cl.BatchResponse.load(out).X.shape == (3, 5)


def test_simulate_bad_value_is_a_clear_error(tmp_path, capsys):
    assert main(["simulate", "--samples", "3", "--dt", "-0.007", "--out", str(tmp_path / "r.npz")]) == 2
    assert "--dt = -0.007 is invalid" in capsys.readouterr().err
    assert main(["simulate", "--samples", "3", "--dt", "0.007", "--out", str(tmp_path / "r.npz")]) == 0  # any step:
    assert "dt = 0.00699953 s (2143 steps" in capsys.readouterr().err  # the largest <= 0.007 s dividing 15 s


def test_console_entry_point_runs(tmp_path):
    out = tmp_path / "r.npz"
    r = subprocess.run([sys.executable, "-m", "cranelib", "simulate", "--samples", "2", "--out", str(out)],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert "simulated 2 configurations" in r.stdout


@pytest.fixture(scope="module")
def quick_results(tmp_path_factory):
    path = tmp_path_factory.mktemp("repro") / "results.json"
    assert main(["reproduce", "--profile", "quick", "--json", str(path), "--quiet"]) == 0
    return path


def test_reproduce_quick_writes_claims(quick_results, capsys):
    res = load_results(quick_results)
    assert res["profile"] == "quick"
    ids = {c["id"] for c in res["claims"]}
    assert REQUIRED <= ids
    by = {c["id"]: c for c in res["claims"]}
    # the values are measurements: consistent with their own 'holds'
    assert by["kl_err_p10"]["holds"] == (by["kl_err_p10"]["value"] < 1e-3)
    assert 0 < by["r2_heldout"]["value"] <= 1
    assert by["r2_heldout"]["value"] <= by["r2_heldout_kl_projection"]["value"] + 1e-6
    assert res["timings"]["simulation_s"] > 0
    json.dumps(res)  # serialisable
    assert main(["reproduce", "--profile", "quick", "--json", str(quick_results), "--quiet"]) == 2
    assert "refusing to overwrite" in capsys.readouterr().err


def test_load_results_rejects_foreign_json(tmp_path):
    p = tmp_path / "x.json"
    p.write_text(json.dumps({"claims": []}))
    with pytest.raises(ValueError, match="not a cranelib results file"):
        load_results(p)


def test_simulate_file_is_a_batch_file(tmp_path):
    out = tmp_path / "runs.npz"
    assert main(["simulate", "--samples", "4", "--seed", "11", "--scheme", "paper", "--out", str(out), "--quiet"]) == 0
    R = cl.BatchResponse.load(out)
    assert isinstance(R, cl.BatchResponse) and len(R) == 4 and R.scheme == "paper" and R.model == "moving_mass"
    assert R.base == cl.CraneParams() and R.x == 3.0 and R.meta["seed"] == 11 and R.meta["sigma"] == 0.1
    assert np.array_equal(R.displacement, cl.simulate_batch(cl.sample_inputs(4, seed=11), scheme="paper").displacement)


def test_bad_seed_and_samples_are_clean_one_line_errors(tmp_path, capsys):
    out = str(tmp_path / "r.npz")
    assert main(["simulate", "--seed", "-1", "--out", out]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: --seed = -1 is invalid; allowed: None, an integer >= 0") and err.count("\n") == 1
    assert main(["simulate", "--samples", "0", "--out", out]) == 2
    assert "--samples = 0 is invalid; allowed range: --samples >= 1" in capsys.readouterr().err
    with pytest.raises(SystemExit) as e:
        main(["simulate", "--samples", "x", "--out", out])
    assert e.value.code == 2
    err = capsys.readouterr().err
    assert "invalid int value: 'x'" in err and err.count("\n") == 1
    assert not (tmp_path / "r.npz").exists()


@pytest.mark.parametrize("limit, message", [("-0.2", "limit = -0.2 is invalid"), ("nan", "limit = nan m is invalid"),
                                            ("L/x", "--limit = 'L/x' is invalid"), ("100", "limit = 100.0 m is beyond"),
                                            ("L/0", "--limit = 'L/0' is invalid"), ("L/-600", "finite n > 0")])
def test_reliability_bad_limits_are_one_line_errors(limit, message, capsys):
    assert main(["reliability", "--limit", limit, "--quiet"]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1, err


@pytest.mark.slow
def test_reliability_command_writes_its_estimate(tmp_path, capsys):
    out = tmp_path / "rel.json"
    assert main(["reliability", "--limit", "L/20", "--json", str(out), "--quiet", "--seed", "4"]) == 0
    d = json.loads(out.read_text())
    assert d["limit"] == pytest.approx(6.0 / 20) and d["method"] == "active"
    assert d["lo"] <= d["prob"] <= d["hi"] and 0 < d["n_direct"] <= 1000
    assert "direct simulations" in capsys.readouterr().out
    before = out.read_bytes()  # a second run refuses to overwrite it
    assert main(["reliability", "--limit", "L/20", "--json", str(out), "--quiet"]) == 2
    assert out.read_bytes() == before


def _reliability_until_running(*args):
    """Start ``python -m cranelib reliability`` (crude Monte Carlo on the solver, long) with the default SIGINT
    disposition a terminal gives (see test_simulate_safety), and return it with its stderr once it has run
    a first block of direct simulations (its bar reads ``1001/``) or, quiet, after a few seconds."""
    import os
    import select
    import signal
    import time

    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    env = dict(os.environ, PYTHONPATH=root + os.pathsep + os.environ.get("PYTHONPATH", ""))
    p = subprocess.Popen([sys.executable, "-m", "cranelib", "reliability", "--limit", "0.35", "--method", "direct",
                          "--max-direct", "1000000", *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, cwd=root,
                         env=env, preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    err, deadline = b"", time.monotonic() + (8 if "--quiet" in args else 120)
    while time.monotonic() < deadline and p.poll() is None and b"1001/" not in err:
        if select.select([p.stderr], [], [], 0.1)[0]:
            err += os.read(p.stderr.fileno(), 65536)
    return p, err


@pytest.mark.parametrize("quiet", [False, True])
def test_reliability_ctrl_c_stops_at_once_with_one_line(quiet):
    import os
    import signal
    import time

    p, err = _reliability_until_running(*(["--quiet"] if quiet else []))
    try:
        assert p.poll() is None, err
        if not quiet:
            assert b"P(u_max > 0.35 m), direct:" in err and b"run/s" in err  # the bar (tqdm, the [progress] extra)
        t0 = time.perf_counter()
        p.send_signal(signal.SIGINT)
        latency, rest = None, b""
        while True:  # the time to the one line (the interpreter's exit after it is not the command's)
            chunk = os.read(p.stderr.fileno(), 65536)
            if not chunk:
                break
            rest += chunk
            if latency is None and b"interrupted" in rest:
                latency = time.perf_counter() - t0
        p.wait(timeout=30)
    finally:
        p.kill()
    text = (err + rest).decode()
    assert p.returncode == 130 and latency is not None and latency < 3.0, (latency, text[-500:])  # as simulate's test
    assert text.count("\n") == 1 and text.endswith("interrupted; no output file was written\n"), text[-500:]
    assert text.rsplit("\r", 1)[-1] == "interrupted; no output file was written\n"  # the bar was cleared first
    if quiet:
        assert text == "interrupted; no output file was written\n"
