"""The sweep's own ``LocalCluster`` (imported only when one is started: it needs ``distributed``).

Its workers ignore SIGINT. A Ctrl-C in the terminal reaches every process of the group; the driver alone
handles it (it stops the sweep, the completed chunks stay in the store), instead of every worker printing
the traceback of its interrupted task around the driver's one line.
"""

from __future__ import annotations

import logging
import os
import signal
import threading
from contextlib import contextmanager

from distributed import Client, LocalCluster
from distributed.diagnostics.plugin import WorkerPlugin


class IgnoreSigint(WorkerPlugin):
    """Worker plugin: SIGINT ignored (set in the worker's main thread, where its event loop runs)."""

    name = "cranelib-ignore-sigint"

    def setup(self, worker):
        if threading.current_thread() is threading.main_thread():
            signal.signal(signal.SIGINT, signal.SIG_IGN)


def local_client():
    """``(client, cluster)``: one single-threaded worker process per core, SIGINT ignored by the workers
    (inherited at their start, and set again by :class:`IgnoreSigint` in any worker a nanny restarts)."""
    main = threading.current_thread() is threading.main_thread()
    old = signal.signal(signal.SIGINT, signal.SIG_IGN) if main else None  # inherited by the spawned workers
    try:
        # the workers log nothing below CRITICAL: a stopped sweep's cancelled tasks and the transfers its
        # shutdown cuts ("failed during get data", seen in CI) are no news, the driver says what happened; a
        # task's own error reaches the driver as its exception, a lost worker as the scheduler's. The dashboard
        # on a free port (the default one may be taken by another cluster)
        cluster = LocalCluster(n_workers=os.cpu_count() or 1, threads_per_worker=1, processes=True,
                               dashboard_address=":0", silence_logs=logging.CRITICAL)
    finally:
        if main:
            signal.signal(signal.SIGINT, signal.SIG_DFL if old is None else old)
    client = Client(cluster)
    client.register_plugin(IgnoreSigint())
    return client, cluster


def stop_now(client, cluster) -> None:
    """Stop a cluster of :func:`local_client` at once (after a Ctrl-C): its worker processes are terminated in
    the middle of their tasks instead of the nanny's graceful close, which waits for the running tasks (a chunk
    takes seconds). A completed chunk is in the store already (each is written whole, then renamed into
    place); what a worker was writing is left in a temporary folder that the next run removes."""
    log = logging.getLogger("distributed")  # the scheduler here would log each comm the stop cuts, with traces
    level = log.level
    log.setLevel(logging.CRITICAL)
    try:
        for nanny in list(getattr(cluster, "workers", {}).values()):
            proc = getattr(getattr(nanny, "process", None), "process", None)
            if proc is not None and proc.is_alive():
                proc.terminate()
        for closing in (client.close, cluster.close):
            try:
                closing(timeout=2)
            except Exception:  # a close that times out or finds its peer gone: the processes are stopped anyway
                pass
    finally:
        log.setLevel(level)


@contextmanager
def own_cluster():
    """The client of a :func:`local_client` cluster, closed on leaving; after a Ctrl-C, stopped at once
    (:func:`stop_now`), so that the sweep answers it within a second instead of after its running chunks."""
    client, cluster = local_client()
    stopped = False
    try:
        yield client
    except KeyboardInterrupt:
        stopped = True
        stop_now(client, cluster)
        raise
    finally:
        if not stopped:  # done, or another error (a failed configuration, a full disk): the graceful close
            client.close()
            cluster.close()
