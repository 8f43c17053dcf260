"""Command line: ``python -m cranelib simulate ...`` and ``python -m cranelib reproduce ...``.

Installed as the ``cranelib`` console script too.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

import numpy as np


def _add_model_options(ap):
    from .params import CraneParams

    d = CraneParams()
    ap.add_argument("--scheme", default="implicit", choices=["implicit", "paper"], help="Newmark scheme (default implicit)")
    ap.add_argument("--dt", type=float, default=d.dt, help=f"time step, s (default {d.dt})")
    ap.add_argument("--n-modes", type=int, default=d.n_modes, help=f"girder modes N (default {d.n_modes})")
    ap.add_argument("--v", type=float, default=d.v, help=f"trolley speed, m/s (default {d.v})")
    ap.add_argument("--sigma", type=float, default=0.1, help="relative std of the random inputs (default 0.1)")


def save_runs(path, R, *, seed, sigma, force=False):
    """Write a batch of simulations to ``path`` (.npz, arrays only; loads with ``allow_pickle=False``)."""
    from . import __version__

    if os.path.exists(path) and not force:
        raise FileExistsError(f"{path} exists; refusing to overwrite it (use --force / force=True)")
    meta = {
        "cranelib_version": __version__, "seed": seed, "sigma": sigma, "scheme": R.scheme, "model": R.model,
        "x": R.x, "base_params": R.base.to_dict(), "input_names": list(R.input_names),
    }
    tmp = path + ".tmp.npz"
    np.savez(tmp, X=R.X, t=R.t, displacement=R.displacement, velocity=R.velocity, acceleration=R.acceleration,
             theta=R.theta, input_names=np.array(R.input_names), meta=np.array(json.dumps(meta)))
    os.replace(tmp, path)


def load_runs(path):
    """Read a file written by :func:`save_runs`: a dict of arrays plus ``meta`` (a dict)."""
    with np.load(path, allow_pickle=False) as z:
        out = {k: z[k] for k in z.files}
    out["meta"] = json.loads(str(out["meta"]))
    return out


def cmd_simulate(a) -> int:
    from .params import CraneParams
    from .sampling import sample_inputs
    from .simulate import simulate_batch

    if os.path.exists(a.out) and not a.force:
        print(f"error: {a.out} exists; refusing to overwrite it (use --force)", file=sys.stderr)
        return 2
    base = CraneParams(dt=a.dt, n_modes=a.n_modes, v=a.v)
    X = sample_inputs(a.samples, seed=a.seed, mean=base, sigma=a.sigma)
    t0 = time.perf_counter()
    R = simulate_batch(X, base=base, scheme=a.scheme, progress=not a.quiet and a.samples >= 2000)
    el = time.perf_counter() - t0
    save_runs(a.out, R, seed=a.seed, sigma=a.sigma, force=a.force)
    if not a.quiet:
        print(f"simulated {a.samples} configurations x {R.t.size} samples ({a.scheme} scheme) in {el:.3f} s -> {a.out}")
    return 0


def cmd_reproduce(a) -> int:
    from .reproduce import format_table, reproduce

    if a.json and os.path.exists(a.json) and not a.force:
        print(f"error: {a.json} exists; refusing to overwrite it (use --force)", file=sys.stderr)
        return 2
    res = reproduce(profile=a.profile, seed=a.seed, progress=not a.quiet)
    print(format_table(res))
    if a.json:
        with open(a.json, "w") as f:
            json.dump(res, f, indent=2)
        print(f"wrote {a.json}")
    return 0


def main(argv=None) -> int:
    from . import __version__

    ap = argparse.ArgumentParser(prog="cranelib", description=__doc__.splitlines()[0])
    ap.add_argument("--version", action="version", version=f"cranelib {__version__}")
    sub = ap.add_subparsers(dest="cmd", required=True)
    s = sub.add_parser("simulate", help="Monte Carlo simulation of the paper's setup, saved as .npz")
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
    a = ap.parse_args(argv)
    try:
        return {"simulate": cmd_simulate, "reproduce": cmd_reproduce}[a.cmd](a)
    except (ValueError, FileExistsError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
