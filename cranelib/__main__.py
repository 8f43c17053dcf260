"""Command line: ``python -m cranelib simulate | reproduce | reliability | sweep ...``.

Installed as the ``cranelib`` console script too. ``reproduce`` (the surrogate) and ``sweep`` (Dask, Zarr) import
their extras only when they run, so that ``simulate`` works with the core install alone.
"""

from __future__ import annotations

import argparse
import importlib.util
import sys
import time

from . import __version__
from ._io import check_output_path, write_json_atomic
from ._validation import as_positive_int, as_seed
from .inputs import InputDistribution, sample_inputs
from .physics import CraneParams, SimulationError, simulate_batch
from .physics.response import CURVES
from .physics.simulate import memory_guard
from .studies.reliability import reliability


def _add_model_options(ap):
    d = CraneParams()
    ap.add_argument("--scheme", default="implicit", choices=["implicit", "paper"], help="Newmark scheme (default implicit)")
    ap.add_argument("--dt", type=float, default=d.dt, help=f"time step, s (default {d.dt})")
    ap.add_argument("--n-modes", type=int, default=d.n_modes, help=f"girder modes N (default {d.n_modes})")
    ap.add_argument("--v", type=float, default=d.v, help=f"trolley speed, m/s (default {d.v})")
    ap.add_argument("--sigma", type=float, default=0.1, help="relative std of the random inputs (default 0.1)")


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (no usage block), like every other error of the command line."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def _checked_common(a):
    """Check the options every command shares, before any work."""
    a.seed = as_seed("--seed", a.seed)


def cmd_simulate(a) -> int:
    _checked_common(a)
    samples = as_positive_int("--samples", a.samples)
    check_output_path(a.out, overwrite=a.force, flag="--force")  # before any work
    base = CraneParams(dt=a.dt, n_modes=a.n_modes, v=a.v)
    memory_guard("simulate", base, ns=samples)
    X = sample_inputs(samples, seed=a.seed, mean=base, sigma=a.sigma)
    t0 = time.perf_counter()
    bar = not a.quiet and samples >= 2000 and importlib.util.find_spec("tqdm") is not None  # tqdm: the [progress] extra
    R = simulate_batch(X, base=base, scheme=a.scheme, progress=bar)
    el = time.perf_counter() - t0
    R.save(a.out, overwrite=a.force, seed=a.seed, sigma=a.sigma, flag="--force")
    if not a.quiet:
        print(f"simulated {samples} configurations x {R.t.size} samples ({a.scheme} scheme) in {el:.3f} s -> {a.out}")
    return 0


def cmd_reproduce(a) -> int:
    from .studies.reproduce import format_table, reproduce  # the surrogate: the [surrogates] extra

    _checked_common(a)
    if a.json:
        check_output_path(a.json, overwrite=a.force, flag="--force")  # before any work
    res = reproduce(profile=a.profile, seed=a.seed, progress=not a.quiet)
    print(format_table(res))
    if a.json:
        write_json_atomic(a.json, res, overwrite=a.force, flag="--force")
        print(f"wrote {a.json}")
    return 0


def _limit(text, base):
    """``--limit``: metres (``0.35``) or a fraction of the span (``L/600``)."""
    t = str(text).strip()
    try:
        if t.upper().startswith("L/"):
            return base.L / float(t[2:])
        return float(t)
    except ValueError:
        raise ValueError(f"--limit = {text!r} is invalid; allowed: a deflection in m (e.g. 0.35) or L/n "
                         "(e.g. L/600)") from None


def cmd_reliability(a) -> int:
    _checked_common(a)
    if a.json:
        check_output_path(a.json, overwrite=a.force, flag="--force")  # before any work
    means = {k: getattr(a, k) for k in ("EI", "m_b", "m_c", "m_p", "l") if getattr(a, k) is not None}
    base = CraneParams(dt=a.dt, n_modes=a.n_modes, v=a.v, **means)
    limit = _limit(a.limit, base)
    r = reliability(limit, method=a.method, inputs=InputDistribution(base, a.sigma), seed=a.seed, conf=a.conf,
                    rel_halfwidth=a.rel_halfwidth, max_direct=a.max_direct, progress=not a.quiet)
    print(f"P(u_max > {limit:.6g} m) = {r.prob:.4g}, {100 * r.conf:g} % interval [{r.lo:.4g}, {r.hi:.4g}] "
          f"({r.method}; {r.n_direct} direct simulations, {r.seconds:.1f} s; crude Monte Carlo would need about "
          f"{r.crude_runs_for_same_interval} for the same interval)")
    if a.json:
        write_json_atomic(a.json, r.to_dict(), overwrite=a.force, flag="--force")
        print(f"wrote {a.json}")
    return 0


def _add_sweep_options(ap) -> None:
    """The options of ``python -m cranelib sweep`` (the model options are added by the caller)."""
    ap.add_argument("--samples", type=int, required=True, help="number of configurations")
    ap.add_argument("--seed", type=int, default=2023, help="root seed (default 2023)")
    ap.add_argument("--out", required=True, help="Zarr store (a folder); an existing one of the same settings is resumed")
    ap.add_argument("--scheduler", help="address of a running Dask scheduler (default: a LocalCluster here)")
    ap.add_argument("--chunk", type=int, default=20000, help="configurations per task (default 20000)")
    ap.add_argument("--block", type=int, default=1000, help="configurations per generator and Zarr chunk (default 1000)")
    ap.add_argument("--store-curves", action="store_true", help="store the curves too")
    ap.add_argument("--float32", action="store_true", help="store the curves as float32")
    ap.add_argument("--quantity", default="displacement", choices=CURVES, help="curves expanded (default displacement)")
    ap.add_argument("--force", action="store_true", help="replace an existing store of other settings")
    ap.add_argument("--quiet", action="store_true")


def cmd_sweep(a) -> int:
    """``python -m cranelib sweep``: every check before any store or cluster exists; a one-line summary."""
    from .studies.sweep import SweepSetup, check_sweep, sweep  # Dask and Zarr: the [sweep] extra

    inputs = InputDistribution(CraneParams(dt=a.dt, n_modes=a.n_modes, v=a.v), a.sigma)
    setup = SweepSetup(chunk=a.chunk, block=a.block, quantity=a.quantity, store_curves=a.store_curves,
                       float32=a.float32, scheme=a.scheme)
    kw = dict(inputs=inputs, setup=setup, store=a.out, overwrite=a.force)
    check_sweep(a.samples, a.seed, **kw)  # before connecting to a scheduler (which may take its 30 s timeout)
    client = None
    if a.scheduler:
        from distributed import Client

        client = Client(a.scheduler)
    try:
        t0 = time.perf_counter()
        r = sweep(a.samples, a.seed, client=client, progress=not a.quiet, **kw)
        el = time.perf_counter() - t0
    except KeyboardInterrupt:
        print(f"interrupted; the completed chunks are kept in {a.out!r}: run the same command to resume", file=sys.stderr)
        return 130
    finally:
        if client is not None:
            client.close()
    if not a.quiet:
        n_chunks, p = -(-r.n_samples // a.chunk), min(10, r.kl.rank)
        fixed = f", {len(r.repaired)} damaged block(s) of stored rows recomputed" if r.repaired else ""
        print(f"swept {r.n_samples} configurations ({r.n_computed} of {n_chunks} chunks computed now{fixed}) in "
              f"{el:.1f} s; lambda_1 = {r.kl.eigenvalues[0]:.4g}, Err({p}) = {r.kl.err(p):.3g} -> {a.out}")
    return 0


def main(argv=None) -> int:

    ap = _Parser(prog="cranelib", description=__doc__.splitlines()[0])
    ap.add_argument("--version", action="version", version=f"cranelib {__version__}")
    sub = ap.add_subparsers(dest="cmd", required=True)
    s = sub.add_parser("simulate", help="Monte Carlo simulation of the paper's setup, saved as .npz "
                                         "(cranelib.BatchResponse.load reads it)")
    s.add_argument("--samples", type=int, default=1000, help="number of configurations (default 1000)")
    s.add_argument("--seed", type=int, default=2023, help="random seed (default 2023)")
    s.add_argument("--out", required=True, help="output .npz file")
    s.add_argument("--force", action="store_true", help="overwrite an existing output file")
    s.add_argument("--quiet", action="store_true")
    _add_model_options(s)
    r = sub.add_parser("reproduce", help="run the whole pipeline and check the paper's claims")
    r.add_argument("--profile", default="paper", choices=["paper", "quick"])
    r.add_argument("--seed", type=int, default=2023)
    r.add_argument("--json", help="write the results to this JSON file")
    r.add_argument("--force", action="store_true", help="overwrite an existing JSON file")
    r.add_argument("--quiet", action="store_true")
    q = sub.add_parser("reliability", help="P(u_max > limit): direct Monte Carlo, importance sampling or active "
                                           "learning, with its interval and the direct runs used")
    q.add_argument("--limit", required=True, help="deflection limit: metres (0.35) or a fraction of the span (L/600)")
    q.add_argument("--method", default="active", choices=["direct", "is", "active"], help="default active")
    q.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    q.add_argument("--conf", type=float, default=0.95, help="confidence of the interval (default 0.95)")
    q.add_argument("--rel-halfwidth", type=float, default=0.1, help="target relative half-width (default 0.1)")
    q.add_argument("--max-direct", type=int, default=1000, help="budget of direct simulations (default 1000)")
    for name, unit in (("EI", "N m^2"), ("m_b", "kg/m"), ("m_c", "kg"), ("m_p", "kg"), ("l", "m")):
        q.add_argument(f"--{name.replace('_', '-')}", dest=name, type=float, help=f"mean {name}, {unit} (default the paper's)")
    q.add_argument("--json", help="write the estimate to this JSON file")
    q.add_argument("--force", action="store_true", help="overwrite an existing JSON file")
    q.add_argument("--quiet", action="store_true")
    _add_model_options(q)
    w = sub.add_parser("sweep", help="Monte Carlo sweep on a Dask cluster into a resumable Zarr store")
    _add_sweep_options(w)
    _add_model_options(w)
    a = ap.parse_args(argv)

    try:
        return {"simulate": cmd_simulate, "reproduce": cmd_reproduce, "reliability": cmd_reliability,
                "sweep": cmd_sweep}[a.cmd](a)
    except (ValueError, OSError) as e:  # bad values, memory refused, existing/missing/unwritable output
        print(f"error: {e}", file=sys.stderr)
        return 2
    except SimulationError as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("interrupted; no output file was written", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
