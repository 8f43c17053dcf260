"""Every bad input we know of, with the exact message fragment it must give.

One table, one row per case: ``(callable, args, exception type, message regex)``. ``args`` is a tuple
(positional) or a dict (keywords). Add rows for new modules at the end of the table; the message must
name the parameter, its value and the allowed range, in one line.
"""

import contextlib
import io
import os
import tempfile

import numpy as np
import pytest

import cranelib as cl
from cranelib.__main__ import main
from cranelib.fe import FESimulator, simulate_fe
from cranelib.physics import CallableSimulator
from cranelib.studies import uq
from cranelib.surrogate.regressors.base import check_training_data

P0 = cl.CraneParams()
X4 = cl.sample_inputs(4, seed=1)


def _with(col, value):
    X = X4.copy()
    X[2, col] = value
    return X


class CLIError(Exception):
    """A command line run that exited non-zero; the message is its exit code and stderr."""


def cli(*argv):
    """Run ``python -m cranelib *argv`` in-process; raise CLIError with the exit code and stderr on failure."""
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            rc = main(list(argv))
        except SystemExit as e:  # argparse
            rc = e.code
    if rc != 0:
        raise CLIError(f"exit {rc}: {err.getvalue().strip()}")


OUT = os.path.join(tempfile.gettempdir(), f"cranelib-bad-inputs-{os.getpid()}-never-written.npz")
MISSING = os.path.join(tempfile.gettempdir(), "cranelib-no-such-folder", "r.npz")

CASES = [
    # ------------------------------------------------------------------------------- CraneParams
    (cl.CraneParams, dict(EI=True), ValueError, r"^EI = True is invalid; allowed: a finite real number, not a bool$"),
    (cl.CraneParams, dict(m_p=False), ValueError, r"^m_p = False is invalid; allowed: a finite real number"),
    (cl.CraneParams, dict(l=np.bool_(True)), ValueError, r"^l = (np\.True_|True) is invalid"),
    (cl.CraneParams, dict(theta0=True), ValueError, r"^theta0 = True is invalid"),
    (cl.CraneParams, dict(dtheta0=True), ValueError, r"^dtheta0 = True is invalid"),
    (cl.CraneParams, dict(dt=True), ValueError, r"^dt = True is invalid"),
    (cl.CraneParams, dict(v=True), ValueError, r"^v = True is invalid"),
    (cl.CraneParams, dict(n_modes=True), ValueError, r"^n_modes = True is invalid; allowed: an integer >= 1$"),
    (cl.CraneParams, dict(n_modes=2.5), ValueError, r"^n_modes = 2.5 is invalid; allowed: an integer >= 1$"),
    (cl.CraneParams, dict(n_modes=0), ValueError, r"^n_modes = 0 is invalid; allowed range: n_modes >= 1$"),
    (cl.CraneParams, dict(EI="stiff"), TypeError, r"^EI must be a real number, got 'stiff'$"),
    (cl.CraneParams, dict(EI=-4.5e4), ValueError, r"^EI = -45000.0 N·m² is invalid; allowed range: EI > 0$"),
    (cl.CraneParams, dict(m_b=float("nan")), ValueError, r"^m_b = nan is not finite"),
    (cl.CraneParams, dict(theta0=2.0), ValueError, r"^theta0 = 2.0 rad is invalid; allowed range: \|theta0\| < pi/2$"),
    (cl.CraneParams, dict(dt=0.007), ValueError, r"^dt = 0.007 s is invalid: it must divide t_end"),
    (P0.with_inputs, ([1.0, 2.0],), ValueError, r"^mu must have 5 entries"),
    (P0.replace, dict(EJ=1.0), TypeError, r"^unknown CraneParams field\(s\): \['EJ'\]$"),
    # ------------------------------------------------------------------------------- sample_inputs
    (cl.sample_inputs, (True,), ValueError, r"^n_samples = True is invalid; allowed: an integer >= 1$"),
    (cl.sample_inputs, (2.5,), ValueError, r"^n_samples = 2.5 is invalid; allowed: an integer >= 1$"),
    (cl.sample_inputs, ("10",), ValueError, r"^n_samples = '10' is invalid; allowed: an integer >= 1$"),
    (cl.sample_inputs, (-3,), ValueError, r"^n_samples = -3 is invalid; allowed range: n_samples >= 1$"),
    (cl.sample_inputs, (0,), ValueError, r"^n_samples = 0 is invalid; allowed range: n_samples >= 1$"),
    (cl.sample_inputs, dict(n_samples=3, seed=True), ValueError, r"^seed = True is invalid; allowed: None, an integer >= 0"),
    (cl.sample_inputs, dict(n_samples=3, seed=1.5), ValueError, r"^seed = 1.5 is invalid; allowed: None, an integer >= 0"),
    (cl.sample_inputs, dict(n_samples=3, seed="2023"), ValueError, r"^seed = '2023' is invalid"),
    (cl.sample_inputs, dict(n_samples=3, seed=-1), ValueError, r"^seed = -1 is invalid; allowed: None, an integer >= 0"),
    (cl.sample_inputs, dict(n_samples=3, seed=[1, -2]), ValueError, r"^seed = \[1, -2\] is invalid"),
    (cl.sample_inputs, dict(n_samples=3, seed=1, sigma=True), ValueError, r"^sigma = True is invalid; allowed: a real number in the range 0 < sigma < 1$"),
    (cl.sample_inputs, dict(n_samples=3, seed=1, sigma="0.1"), ValueError, r"^sigma = '0.1' is invalid"),
    (cl.sample_inputs, dict(n_samples=3, seed=1, sigma=0.0), ValueError, r"^sigma = 0.0 is invalid; allowed range: 0 < sigma < 1$"),
    (cl.sample_inputs, dict(n_samples=3, seed=1, sigma=float("nan")), ValueError, r"^sigma = nan is invalid; allowed: a finite real number"),
    (cl.sample_inputs, dict(n_samples=3, seed=1, on_nonpositive="clip"), ValueError, r"^on_nonpositive = 'clip' is invalid"),
    (cl.sample_inputs, dict(n_samples=3, seed=1, mean="paper"), ValueError, r"^mean = 'paper' is invalid; allowed: a CraneParams or None$"),
    (cl.sample_inputs, dict(n_samples=2000, seed=0, sigma=0.5), ValueError, r"^sample \d+ has \w+ = .* <= 0 \(allowed range: > 0\)"),
    (cl.sample_inputs, (10**11, 1), MemoryError, r"^sample_inputs would need about .* TiB of memory"),
    # ------------------------------------------------------------------------------- simulate
    (cl.simulate, ("paper",), TypeError, r"^params must be a CraneParams, got str$"),
    (cl.simulate, dict(scheme="rk4"), ValueError, r"^scheme = 'rk4' is invalid; allowed: \['implicit', 'paper'\]$"),
    (cl.simulate, dict(scheme=1), ValueError, r"^scheme = 1 is invalid"),
    (cl.simulate, dict(model="beam"), ValueError, r"^model = 'beam' is invalid; allowed: \['moving_force', 'moving_mass'\]$"),
    (cl.simulate, dict(x=True), ValueError, r"^x = True m is invalid; allowed: a real number$"),
    (cl.simulate, dict(x="3"), ValueError, r"^x = '3' m is invalid"),
    (cl.simulate, dict(x=7.0), ValueError, r"^x = \[7.0\] m is invalid; allowed range: 0 <= x <= L = 6.0 m$"),
    (cl.simulate, dict(x=float("nan")), ValueError, r"^x = nan m is invalid; allowed: a finite real number$"),
    (cl.simulate, dict(check_dt="yes"), ValueError, r"^check_dt = 'yes' is invalid; allowed: True or False$"),
    (cl.simulate, dict(validity="loud"), ValueError, r"^validity = 'loud' is invalid; allowed: \['ignore', 'raise', 'warn'\]$"),
    (cl.simulate, (P0.replace(dt=0.5),), ValueError, r"^dt = 0.5 s is invalid: the fundamental girder period is 1.38 s"),
    (cl.simulate, dict(trolley=object()), TypeError, r"^trolley must have a kinematics\(t\) method"),
    (cl.simulate, dict(trolley=cl.ConstantSpeed(v=1.0)), ValueError, r"^trolley position leaves the girder"),
    (cl.simulate, (P0.replace(v=1e-6),), MemoryError, r"^simulate would need about 460 GiB of memory \(600000001 time steps"),
    (cl.simulate, (P0.replace(n_modes=10**6),), MemoryError, r"^simulate would need about .* N = 1000000 modes"),
    (cl.simulate, (P0.replace(m_p=1e7),), None, r"^peak \|deflection\| at x = 3 m is 33573.1 m"),  # a warning, see below
    (cl.simulate, dict(params=P0.replace(m_p=1e7), validity="raise"), cl.PhysicalValidityError, r"^peak \|deflection\| at x = 3 m is 33573.1 m = 5.6e\+03 L, beyond the small-deflection bound L/10 = 0.6 m"),
    (cl.simulate, (P0.replace(theta0=0.5, dtheta0=6.0),), cl.SimulationError, r"^simulation of the configuration failed at t = 0.19 s \(step 19\): the swing angle left the physical range .* a smaller time step does not help"),
    # ------------------------------------------------------------------------------- simulate_batch
    (cl.simulate_batch, (np.ones((3, 5), dtype=bool),), ValueError, r"^X has dtype bool; allowed: an array of real numbers"),
    (cl.simulate_batch, ([["a"] * 5],), ValueError, r"^X has dtype <U1; allowed: an array of real numbers"),
    (cl.simulate_batch, (np.ones((3, 4)),), ValueError, r"^X must have shape \(ns, 5\) with columns"),
    (cl.simulate_batch, (np.ones((0, 5)),), ValueError, r"^X must have shape \(ns, 5\)"),
    (cl.simulate_batch, (_with(0, -1.0),), ValueError, r"^sample 2: EI = -1.0 is invalid; allowed range: EI > 0 and finite"),
    (cl.simulate_batch, (_with(4, np.inf),), ValueError, r"^sample 2: l = inf is invalid"),
    (cl.simulate_batch, (X4, "paper"), TypeError, r"^params must be a CraneParams, got str$"),
    (cl.simulate_batch, dict(X=X4, chunk_size=0), ValueError, r"^chunk_size = 0 is invalid; allowed range: chunk_size >= 1$"),
    (cl.simulate_batch, dict(X=X4, chunk_size=True), ValueError, r"^chunk_size = True is invalid; allowed: an integer >= 1$"),
    (cl.simulate_batch, dict(X=X4, progress="no"), ValueError, r"^progress = 'no' is invalid; allowed: True or False$"),
    (cl.simulate_batch, dict(X=X4, validity=None), ValueError, r"^validity = None is invalid"),
    (cl.simulate_batch, dict(X=X4, base=P0.replace(dt=0.5)), ValueError, r"^dt = 0.5 s is invalid"),
    (cl.simulate_batch, (np.broadcast_to(P0.inputs(), (10**7, 5)),), MemoryError, r"^simulate_batch would need about .* \(10000000 samples x 1501 time steps .* simulate X in chunks of at most \d+ rows"),
    (cl.BatchResponse.load, (os.path.join(tempfile.gettempdir(), "cranelib-no-such-file.npz"),), FileNotFoundError, r"^batch file .* does not exist$"),
    (cl.BatchResponse.load, (os.path.abspath(__file__),), ValueError, r"^not a cranelib batch file: .*test_bad_inputs.py' \("),
    # ------------------------------------------------------------------------------- command line
    (cli, ("simulate", "--seed", "-1", "--out", OUT), CLIError, r"^exit 2: error: --seed = -1 is invalid; allowed: None, an integer >= 0"),
    (cli, ("simulate", "--samples", "0", "--out", OUT), CLIError, r"^exit 2: error: --samples = 0 is invalid; allowed range: --samples >= 1$"),
    (cli, ("simulate", "--samples", "-5", "--out", OUT), CLIError, r"^exit 2: error: --samples = -5 is invalid"),
    (cli, ("simulate", "--samples", "abc", "--out", OUT), CLIError, r"^exit 2: cranelib simulate: error: argument --samples: invalid int value: 'abc' \(see cranelib simulate --help\)$"),
    (cli, ("simulate", "--samples", "3", "--dt", "-0.007", "--out", OUT), CLIError, r"^exit 2: error: --dt = -0.007 is invalid; allowed range: 0.0 < dt_max$"),
    (cli, ("simulate", "--samples", "3", "--n-modes", "0", "--out", OUT), CLIError, r"^exit 2: error: --n-modes = 0 is invalid"),
    (cli, ("simulate", "--samples", "3", "--v", "-1", "--out", OUT), CLIError, r"^exit 2: error: --v = -1.0 m/s is invalid"),
    (cli, ("simulate", "--samples", "3", "--sigma", "2", "--out", OUT), CLIError, r"^exit 2: error: --sigma = 2.0 is invalid; allowed range: 0 < sigma < 1$"),
    (cli, ("simulate", "--samples", "3", "--EI", "-5", "--out", OUT), CLIError, r"^exit 2: error: --EI = -5.0 N·m² is invalid; allowed range: EI > 0$"),
    (cli, ("simulate", "--samples", "3", "--out", MISSING), CLIError, r"^exit 2: error: output folder .* does not exist; create it first$"),
    (cli, ("simulate", "--samples", "10000000000", "--out", OUT), CLIError, r"^exit 2: error: simulate would need about .* TiB of memory"),
    (cli, ("simulate", "--samples", "3", "--v", "1e-6", "--out", OUT), CLIError, r"^exit 2: error: simulate would need about"),
    (cli, ("reproduce", "--seed", "-1"), CLIError, r"^exit 2: error: --seed = -1 is invalid"),
    (cli, ("reproduce", "--profile", "huge"), CLIError, r"^exit 2: cranelib reproduce: error: argument --profile: invalid choice: 'huge'"),
    (cli, ("reproduce", "--json", MISSING), CLIError, r"^exit 2: error: output folder .* does not exist"),
    # ------------------------------------------------------------------------------- issue 23: the newer parts
    (cli, ("sweep", "--samples", "1", "--out", OUT), CLIError, r"^exit 2: error: n_samples = 1 is invalid; allowed range: n_samples >= 2"),
    (cli, ("sweep", "--samples", "40", "--dt", "0.5", "--out", OUT), CLIError, r"^exit 2: error: dt = 0.5 s is invalid"),
    (cli, ("sweep", "--samples", "40", "--out", MISSING), CLIError, r"^exit 2: error: folder .* of store = .* does not exist"),
    (uq.quantiles, (np.ones((50, 3)),), ValueError, r"^y has shape \(50, 3\); allowed: a 1-D sample of one quantity"),
    (uq.exceedance, (np.r_[np.ones(9), np.nan], [0.5]), ValueError, r"^y\[9\] = nan is not finite"),
    (uq.evaluate, (lambda Z: np.full((len(Z), 3), "x"), X4, np.arange(3.0)), ValueError, r"^model returned an array of dtype <U1"),
    (check_training_data, (X4, np.ones((4, 2))), ValueError, r"^X has 4 training rows for 5 inputs; allowed: at least n_in \+ 1 = 6 rows$"),
    (check_training_data, (np.vstack([X4, X4[:3]]), np.arange(14.0).reshape(7, 2)), ValueError, r"^X rows 0 and 4 are identical"),
    # ------------------------------------------------------------------------------- issue 34: the FE girder, simulators
    (simulate_fe, dict(n_elements=1), ValueError, r"^n_elements = 1 is invalid; allowed range: n_elements >= 2$"),
    (simulate_fe, dict(n_elements=True), ValueError, r"^n_elements = True is invalid; allowed: an integer >= 2$"),
    (simulate_fe, dict(model="beam"), ValueError, r"^model = 'beam' is invalid; allowed: one of \('moving_mass', 'moving_force'\)$"),
    (simulate_fe, dict(x=7.0), ValueError, r"^x = 7.0 m is invalid; allowed range: 0 <= x <= L = 6.0 m$"),
    (simulate_fe, dict(mass="diagonal"), ValueError, r"^mass = 'diagonal' is invalid; allowed: one of \('consistent', 'lumped'\)$"),
    (simulate_fe, dict(iteration="newton"), ValueError, r"^iteration = 'newton' is invalid; allowed: one of \('superpose', 'resolve'\)$"),
    (simulate_fe, dict(end_spring=-1.0), ValueError, r"^end_spring = -1.0 N/m is invalid; allowed: None or a finite stiffness > 0$"),
    (simulate_fe, dict(section=lambda x: (np.where(x > 3, -1.0, 1.0), 1.0)), ValueError, r"^EI\[20\] = -45000.0 N·m² is invalid; allowed range: EI > 0 and finite$"),
    (simulate_fe, dict(section=lambda x: (1.0, np.ones(3))), ValueError, r"^m_b has shape \(3,\); allowed: one value or one per element, \(40,\)$"),
    (simulate_fe, dict(section=2.0), TypeError, r"^section must be a callable x -> \(EI_factor, m_b_factor\), got 2.0$"),
    (simulate_fe, dict(rtol=0.0), ValueError, r"^rtol = 0.0 is invalid; allowed range: 0 < rtol < 1$"),
    (simulate_fe, dict(maxit=1), ValueError, r"^maxit = 1 is invalid; allowed: an integer >= 2$"),
    (FESimulator(n_elements=4).run, (X4[:, :4],), ValueError, r"^X has shape \(4, 4\); allowed: \(n >= 1, 5\)"),
    (FESimulator(n_elements=4).run, (_with(0, -1.0),), ValueError, r"^X row 2: EI = -1.0 N·m² is invalid; allowed range: EI > 0"),
    (CallableSimulator, (len, ("a",), ("m",), [0.0]), ValueError, r"^t has shape \(1,\); allowed: a strictly increasing"),
]


def _id(row):
    fn, args, exc, _ = row
    name = getattr(fn, "__qualname__", getattr(fn, "__name__", "fn"))
    a = ",".join(f"{k}={v!r}" for k, v in args.items()) if isinstance(args, dict) else ",".join(map(repr, args))
    return f"{name}({a[:60]})"


@pytest.mark.parametrize("fn,args,exc,match", CASES, ids=[_id(r) for r in CASES])
def test_bad_input_gives_a_clear_one_line_error(fn, args, exc, match):
    call = (lambda: fn(**args)) if isinstance(args, dict) else (lambda: fn(*args))
    if exc is None:  # a warning row: the call completes and warns
        with pytest.warns(UserWarning, match=match):
            call()
        return
    with pytest.raises(exc, match=match) as e:
        call()
    assert "\n" not in str(e.value), str(e.value)
    assert not os.path.exists(OUT)
