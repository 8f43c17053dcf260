"""Time a sweep with the cranelib found first on ``sys.path`` (run by ``bench_sweep.py --baseline DIR`` with
``PYTHONPATH=DIR``: the code of an earlier commit, e.g. the one an issue was filed against).

Prints one JSON line: ``{"compute_s", "kl_s", "cranelib"}``. Works with the sweep API of before and after
``SweepSetup`` (the module ``cranelib.sweep`` with keyword ``chunk``/``block``, or
``cranelib.studies.sweep.run`` with ``setup=``). The cluster has the shape of the benchmark's own (one
single-threaded worker process per core) and is warmed up first (not timed).
"""

from __future__ import annotations

import json
import os
import sys


def main():
    n, chunk, block = (int(v) for v in sys.argv[1:4])
    import cranelib
    from distributed import Client, LocalCluster

    try:
        from cranelib.studies.sweep import run as sw

        def go(k, seed, c, b, client):
            return sw.sweep(k, seed, setup=sw.SweepSetup(chunk=c, block=b), client=client)
    except ImportError:
        import cranelib.sweep as sw

        def go(k, seed, c, b, client):
            return sw.sweep(k, seed, chunk=c, block=b, client=client)

    cluster = LocalCluster(n_workers=os.cpu_count(), threads_per_worker=1, processes=True, dashboard_address=None)
    client = Client(cluster)
    try:
        go(2 * block, 1, block, block, client)  # warm-up: the workers load the compiled code
        r = go(n, 2023, chunk, block, client)
    finally:
        client.close()
        cluster.close()
    print(json.dumps({"compute_s": r.timings["compute_s"], "kl_s": r.timings["kl_s"],
                      "cranelib": os.path.dirname(cranelib.__file__)}))


if __name__ == "__main__":
    main()
