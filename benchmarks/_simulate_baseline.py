"""Time ``simulate_batch`` with the cranelib found first on ``sys.path`` (run by ``bench_simulation.py
--baseline DIR``, once with ``PYTHONPATH=DIR``, the code of an earlier commit, and once with this tree, in
turns): the default kernel and outputs of that code, both schemes, best of ``repeat``.

Prints one JSON line: ``{"cranelib", "paper", "implicit", "paper_checksum", "implicit_checksum"}`` (seconds;
the checksums, sums of ``|displacement|``, tell whether both sides computed the same numbers).
"""

from __future__ import annotations

import json
import os
import sys
import time


def main():
    samples, seed, repeat = (int(v) for v in sys.argv[1:4])
    import numpy as np

    import cranelib as cl

    X = cl.sample_inputs(samples, seed)
    out = {"cranelib": os.path.dirname(os.path.abspath(cl.__file__))}
    for scheme in ("paper", "implicit"):
        cl.simulate_batch(X[:8], scheme=scheme)  # warm-up: the compiled code loaded from its cache
        best = float("inf")
        for _ in range(repeat):
            t0 = time.perf_counter()
            R = cl.simulate_batch(X, scheme=scheme)
            best = min(best, time.perf_counter() - t0)
        out[scheme] = best
        out[scheme + "_checksum"] = float(np.abs(R.displacement).sum())
    print(json.dumps(out))


if __name__ == "__main__":
    main()
