"""Command line: ``python -m cranelib simulate | reproduce | reliability | sweep ...``.

Installed as the ``cranelib`` console script too. Each study's command imports its study when it runs, so that
``simulate`` starts light and works with the core install alone (``reproduce`` needs the surrogate's extra,
``sweep`` Dask and Zarr).
"""

from __future__ import annotations

import argparse
import importlib.util
import math
import sys
import time

from ._common.version import __version__
from ._common.io import check_output_path, write_json_atomic
from ._common.validation import as_positive_int, as_seed
from .inputs import CraneSpec, sample_inputs
from .physics import SimulationError, simulate_batch
from .physics.response import CURVES
from .physics.simulate import memory_guard


#: The crane's options of every command (a :class:`~cranelib.inputs.CraneSpec` key each): name, unit, help.
_CRANE_OPTIONS = (("L", "m", "span"), ("v", "m/s", "trolley speed"), ("EI", "N m^2", "mean stiffness"),
                  ("m_b", "kg/m", "mean girder mass"), ("m_c", "kg", "mean trolley mass"),
                  ("m_p", "kg", "mean payload mass"), ("l", "m", "mean rope length"),
                  ("sigma", "", "relative std of the five random inputs"), ("theta0", "rad", "initial swing"))


def _add_model_options(ap, speed: bool = True, scheme: bool = True):
    """The crane (:data:`_CRANE_OPTIONS`, default the paper's) and the numerical options every command shares
    (``design`` takes its speeds with ``--speed`` and runs the implicit scheme)."""
    d = CraneSpec()
    if scheme:
        ap.add_argument("--scheme", default="implicit", choices=["implicit", "paper"], help="Newmark scheme (default implicit)")
    ap.add_argument("--dt", type=float, default=d.dt_max, help=f"largest time step, s (default {d.dt_max}); the step "
                    "used is the largest not above it that divides the crossing L/v")
    ap.add_argument("--n-modes", type=int, default=d.n_modes, help=f"girder modes N (default {d.n_modes})")
    for name, unit, what in _CRANE_OPTIONS:
        if name != "v" or speed:
            ap.add_argument(f"--{name.replace('_', '-')}", dest=name, type=float,
                            help=f"{what}{', ' + unit if unit else ''} (default the paper's {getattr(d, name):g})")


def _crane(a) -> CraneSpec:
    """The one crane of the command's options (every check of :class:`~cranelib.inputs.CraneSpec`, once)."""
    given = {k: getattr(a, k) for k, _, _ in _CRANE_OPTIONS if getattr(a, k, None) is not None}
    try:
        return CraneSpec.from_mapping(given, dt_max=a.dt, n_modes=a.n_modes, name=None)
    except ValueError as exc:  # the message names the key: name the option ("--m-b = -1.0 kg/m is invalid; ...")
        key = str(exc).split(" ", 1)[0]
        known = {k for k, _, _ in _CRANE_OPTIONS} | {"dt_max": "dt", "n_modes": "n_modes"}.keys()
        option = {"dt_max": "dt"}.get(key, key).replace("_", "-")
        raise ValueError(f"--{option}{str(exc)[len(key):]}" if key in known else str(exc)) from None


def _say_step(a, spec: CraneSpec) -> None:
    """State the chosen time step where the rule shortened the asked one (stderr; not with --quiet)."""
    if spec.dt != spec.dt_max and not getattr(a, "quiet", False):
        print(f"time step: {spec.step_text()}", file=sys.stderr)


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
    spec = _crane(a)
    base = spec.params
    _say_step(a, spec)
    memory_guard("simulate", base, ns=samples)
    X = spec.inputs.sample(samples, seed=a.seed)
    t0 = time.perf_counter()
    bar = not a.quiet and samples >= 2000 and importlib.util.find_spec("tqdm") is not None  # tqdm: the [progress] extra
    R = simulate_batch(X, base=base, scheme=a.scheme, progress=bar)
    el = time.perf_counter() - t0
    R.save(a.out, overwrite=a.force, seed=a.seed, sigma=spec.sigma, flag="--force")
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
            n = float(t[2:])
            if not (n > 0 and math.isfinite(n)):
                raise ValueError
            return base.L / n
        return float(t)
    except ValueError:
        raise ValueError(f"--limit = {text!r} is invalid; allowed: a deflection in m (e.g. 0.35) or L/n with a "
                         "finite n > 0 (e.g. L/600)") from None


def cmd_reliability(a) -> int:
    from .studies.reliability import reliability  # a study: imported when its command runs (simulate starts light)

    _checked_common(a)
    if a.json:
        check_output_path(a.json, overwrite=a.force, flag="--force")  # before any work
    spec = _crane(a)
    limit = _limit(a.limit, spec.params)
    _say_step(a, spec)
    r = reliability(limit, method=a.method, inputs=spec.inputs, seed=a.seed, conf=a.conf,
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
    ap.add_argument("--kernel", default="lanes", choices=["lanes", "reference", "lanes_fast"],
                    help="Newmark kernel (default lanes; lanes_fast: inline sin/cos, faster, not bit for bit: see SweepSetup)")
    ap.add_argument("--force", action="store_true", help="replace an existing store of other settings")
    ap.add_argument("--quiet", action="store_true")


def cmd_sweep(a) -> int:
    """``python -m cranelib sweep``: every check before any store or cluster exists; a one-line summary."""
    from .studies.sweep import SweepSetup, check_sweep, sweep  # Dask and Zarr: the [sweep] extra

    spec = _crane(a)
    inputs = spec.inputs
    _say_step(a, spec)
    setup = SweepSetup(chunk=a.chunk, block=a.block, quantity=a.quantity, store_curves=a.store_curves,
                       float32=a.float32, scheme=a.scheme, kernel=a.kernel)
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


def cmd_design(a) -> int:
    from .studies.design import DesignSettings, GirderFamily, Requirement, check_speeds, design  # as reliability

    _checked_common(a)
    if a.json:
        check_output_path(a.json, overwrite=a.force, flag="--force")  # before any work
    spec = _crane(a)
    family = GirderFamily(base=spec.params, sigma=spec.sigma, dt_max=spec.dt_max, s_range=(a.s_min, a.s_max))
    speeds = check_speeds(a.speed, family)
    req = Requirement(limit=_limit(a.limit, family.base), pf=a.pf, quantity=a.quantity)
    r = design(speeds, req, family=family, seed=a.seed, settings=DesignSettings(max_train=a.max_train),
               progress=not a.quiet)
    unit = " m" if req.quantity == "u_max" else ""
    print(f"lightest girder s*(v) meeting P({req.quantity} > {req.limit:.6g}{unit}) <= {req.pf:g}, verified by direct "
          f"importance sampling ({100 * req.conf:g} % intervals):")
    print(f"{'v m/s':>6} {'s_design':>9} {'m_b kg/m':>9} {'alpha':>6}  {'P at s_design':<27} {'P at 0.995 s_design':<27} "
          "certified")
    for d in r.designs:
        x = d.verification
        print(f"{d.v:6.3g} {d.s_design:9.5f} {d.mass:9.1f} {d.alpha:6.3f}  "
              f"{f'{x.prob:.3g} [{x.lo:.3g}, {x.hi:.3g}]':<27} {f'{x.prob_check:.3g} [{x.lo_check:.3g}, {x.hi_check:.3g}]':<27} "
              f"{'yes' if d.certified else 'no'}")
    print(f"{r.n_direct} direct simulations ({r.n_train} to learn the surrogate, {r.n_verify} to verify) in "
          f"{r.seconds:.1f} s")
    if a.json:
        write_json_atomic(a.json, {"speeds": list(speeds), **r.to_dict()}, overwrite=a.force, flag="--force")
        print(f"wrote {a.json}")
    return 0 if r.certified else 1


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
    q.add_argument("--json", help="write the estimate to this JSON file")
    q.add_argument("--force", action="store_true", help="overwrite an existing JSON file")
    q.add_argument("--quiet", action="store_true")
    _add_model_options(q)
    g = sub.add_parser("design", help="the lightest girder s*(v) meeting P(u_max > limit) <= pf at each trolley "
                                      "speed (a surrogate over design and random inputs), verified by the solver")
    g.add_argument("--speed", type=float, nargs="+", required=True, help="trolley speeds, m/s (0.2 to 3.0)")
    g.add_argument("--limit", default="L/600", help="limit: metres (0.01) or a fraction of the span (L/600); "
                                                    "dimensionless with --quantity daf (default L/600)")
    g.add_argument("--pf", type=float, default=1e-3, help="target probability (default 1e-3)")
    g.add_argument("--quantity", default="u_max", choices=["u_max", "daf"], help="default u_max")
    g.add_argument("--s-min", type=float, default=0.5, help="smallest girder scale searched (default 0.5)")
    g.add_argument("--s-max", type=float, default=4.0, help="largest girder scale searched (default 4)")
    g.add_argument("--max-train", type=int, default=400, help="budget of the surrogate's solver runs (default 400)")
    g.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    g.add_argument("--json", help="write the designs to this JSON file")
    g.add_argument("--force", action="store_true", help="overwrite an existing JSON file")
    g.add_argument("--quiet", action="store_true")
    _add_model_options(g, speed=False, scheme=False)
    w = sub.add_parser("sweep", help="Monte Carlo sweep on a Dask cluster into a resumable Zarr store")
    _add_sweep_options(w)
    _add_model_options(w)
    a = ap.parse_args(argv)

    try:
        return {"simulate": cmd_simulate, "reproduce": cmd_reproduce, "reliability": cmd_reliability,
                "design": cmd_design, "sweep": cmd_sweep}[a.cmd](a)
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
