"""Monte Carlo sweeps on a Dask cluster: seeded chunks, a streaming KL, resumable Zarr storage.

:func:`sweep` splits ``n_samples`` configurations into *blocks* of ``block`` rows (default 1000), the unit
of randomness, computation and storage, and *chunks* of whole blocks (``chunk`` rows, default 20000), the
unit of scheduling. Block ``b`` draws its inputs with :func:`cranelib.sample_inputs` from its own generator,
``numpy.random.SeedSequence(seed).spawn(...)[b]``, so the sample depends only on ``(seed, n_samples,
block)`` and not on the chunk size or the number of workers. Note that this is a different stream from
``sample_inputs(n_samples, seed)`` (one generator for all rows): the two samples differ.

Each chunk runs :func:`cranelib.simulate_batch` block by block on one Dask worker (worker memory is a few
blocks plus one ``nt x nt`` accumulator), accumulates the count, mean and centred cross-products of the
curves (:class:`cranelib.kl.covariance.MomentAccumulator`, Chan's pairwise update) and computes the
quantities of interest (:func:`cranelib.physics.qoi.quantities`). The accumulators are merged by a fixed binary
tree over the chunk indices, on the workers; the driver receives only the root. The tree does not depend
on the completion order, so a sweep gives the same numbers on 1 or 100 workers, after a worker died, and
after an interruption and resume. Chunk sizes change only the order of the floating-point sums (results
agree to rounding).

Store layout (a Zarr v3 group, a folder): ``X`` (n, 5) inputs, ``qoi`` (n, 4) with columns
:data:`cranelib.physics.qoi.QOI_NAMES`, ``t`` (nt,), ``curves`` (n, nt) on request (float64, or float32 with
``float32=True``), all chunked by ``block`` rows and compressed with Zarr's default codec; the settings
in the group attributes; and ``moments/``, the accumulators of the finished tree nodes, one small group
per node named by its chunk range (see :mod:`cranelib.studies.sweep.store`): the record of completed chunks.
The arrays' fill value is NaN, so that a lost Zarr chunk never reads as data; :func:`open_sweep` reads
every block back and names a damaged one, a resumed sweep recomputes it.

Example (on a running cluster; without ``client`` a ``LocalCluster`` is started here)::

    from distributed import Client
    from cranelib.studies.sweep.run import sweep, open_sweep

    r = sweep(1_000_000, 2023, client=Client("tcp://10.0.0.1:8786"), store="/shared/sweep.zarr")
    r.kl.err(10), r.qoi[:5]                 # the KL of all curves; QoIs read lazily from the store
    r = open_sweep("/shared/sweep.zarr")    # later, from the store alone
"""

from __future__ import annotations

import dataclasses
import os
import uuid

import numpy as np

from . import store as _st
from ..._common.validation import as_positive_int, as_real, check_memory
from .result import SweepResult, _acc_of, _from_store, _kl_from, open_sweep
from .store import FORMAT, completed_chunks
from .timers import PhaseTimer, timings_of
from ...inputs import InputDistribution, as_input_distribution
from ...kl.covariance import MomentAccumulator, quadrature_weights
from ...kl.expansion import KLExpansion
from ...physics.params import INPUT_NAMES, CraneParams
from ...physics.qoi import QOI_NAMES
from ...physics import SimulationError
from ...physics.response import CURVES
from ...inputs.sampling import sample_inputs
from ...physics.simulate import simulate_batch
from ...physics.qoi import quantities

__all__ = ["SweepSetup", "check_sweep", "sweep", "open_sweep", "completed_chunks", "block_seed", "block_inputs", "SweepResult",
           "SweepSimulationError", "QUANTITIES"]

#: Response fields a sweep can expand (attributes of :class:`cranelib.BatchResponse`).
QUANTITIES = CURVES


class SweepSimulationError(SimulationError):
    """A configuration of a sweep failed to simulate; ``index`` (global row) and ``inputs`` name it."""

    def __init__(self, message: str, index: int, inputs: dict):
        super().__init__(message)
        self.index = int(index)
        self.inputs = dict(inputs)

    def __reduce__(self):  # keep index and inputs across the wire
        return (type(self), (str(self), self.index, self.inputs))


@dataclasses.dataclass(frozen=True)
class _Plan:
    """Everything that determines a sweep's numbers (recorded in the store and compared on resume)."""

    n_samples: int
    seed: int
    chunk: int
    block: int
    quantity: str
    store_curves: bool
    float32: bool
    sigma: float
    scheme: str
    base: CraneParams
    kernel: str = "lanes"

    @property
    def n_blocks(self) -> int:
        return -(-self.n_samples // self.block)

    @property
    def n_chunks(self) -> int:
        return -(-self.n_samples // self.chunk)

    def rows(self, k: int) -> tuple[int, int]:
        return k * self.chunk, min(self.n_samples, (k + 1) * self.chunk)

    def settings(self) -> dict:
        d = {f.name: getattr(self, f.name) for f in dataclasses.fields(self) if f.name not in ("base", "kernel")}
        d["base"] = self.base.to_dict()
        if self.kernel not in EXACT_KERNELS:  # the exact kernels give the same bits: either resumes the other,
            d["kernel"] = self.kernel         # and a store of before this field (all exact) still resumes
        d["format"] = FORMAT
        return d


def block_seed(seed: int, b: int) -> np.random.SeedSequence:
    """The seed of block ``b``: ``SeedSequence(seed).spawn(b + 1)[b]``, built without spawning ``b`` others."""
    return np.random.SeedSequence(seed, spawn_key=(int(b),))


def block_inputs(plan: _Plan, b: int) -> np.ndarray:
    """Inputs ``(rows, 5)`` of block ``b`` of a sweep (its own generator, see the module docstring)."""
    r0 = b * plan.block
    n = min(plan.block, plan.n_samples - r0)
    rng = np.random.default_rng(block_seed(plan.seed, b))
    return sample_inputs(n, rng, mean=plan.base, sigma=plan.sigma)


# --------------------------------------------------------------------------- tasks (run on the workers)
def _outputs(plan: _Plan) -> tuple:
    """The curves a block needs: the expanded quantity and the displacement (the QoIs); the others are never
    written (the model's validity check of ``simulate_batch`` needs none: the kernel keeps the peaks)."""
    return tuple(dict.fromkeys((plan.quantity, "displacement")))


def _simulate_block(plan: _Plan, b: int, X: np.ndarray):
    try:
        return simulate_batch(X, base=plan.base, scheme=plan.scheme, outputs=_outputs(plan), kernel=plan.kernel)
    except SimulationError as exc:
        first = exc
    for i in range(X.shape[0]):  # locate the first failing configuration of the block
        try:
            simulate_batch(X[i:i + 1], base=plan.base, scheme=plan.scheme, outputs=_outputs(plan), kernel=plan.kernel)
        except SimulationError as exc:
            gi = b * plan.block + i
            inputs = dict(zip(INPUT_NAMES, X[i].tolist()))
            raise SweepSimulationError(f"configuration {gi} of the sweep (inputs {inputs}) failed: {exc}",
                                       gi, inputs) from None
    r0 = b * plan.block
    raise SweepSimulationError(f"block {b} (configurations {r0}..{r0 + X.shape[0] - 1}) failed: {first}",
                               r0, dict(zip(INPUT_NAMES, X[0].tolist())))


def _run_chunk(plan: _Plan, k: int, store: str | None, threads: int, plan_norms: bool = False):
    """Simulate chunk ``k``; write its rows (and node) to ``store``; return its accumulator (chunk 0 with
    ``plan_norms``: also ``acc.prefix_norms``, ``||C(Ns)||_F`` after each of its blocks; always
    ``acc.timings``, the chunk's seconds per phase, :mod:`.timers`)."""
    import numba


    numba.set_num_threads(max(1, min(int(threads), numba.config.NUMBA_NUM_THREADS)))
    r0, r1 = plan.rows(k)
    acc = MomentAccumulator(plan.base.n_steps + 1)
    group = None if store is None else _st.open_group(store, "r+")
    parts, norms, clock = [], [], PhaseTimer()
    for b in range(r0 // plan.block, -(-r1 // plan.block)):
        with clock("simulate_s"):
            X = block_inputs(plan, b)
            R = _simulate_block(plan, b, X)
        curves = getattr(R, plan.quantity)
        with clock("accumulate_s"):
            acc.update(curves)
            if k == 0 and plan_norms and acc.n >= 2:
                norms.append((acc.n, float(np.linalg.norm(acc.covariance(), "fro"))))
        with clock("qoi_s"):
            Q = quantities(X, R.displacement, R.t, base=plan.base).as_array()
        if group is None:
            parts.append((X, Q))
            continue
        with clock("store_s"):
            _write_rows(plan, group, store, b, X, Q, curves)
    if norms:
        acc.prefix_norms = norms[:-1]  # the last one is the node's own, computed by _prefix_norm
    acc.timings = clock.totals
    if group is None:
        return acc, np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts])
    with clock("store_s"), _st.disk(store, f"the moments of chunk {k}"):
        _st.write_node(store, k, k + 1, acc)
    return acc


def _write_rows(plan: _Plan, group, store: str, b: int, X, Q, curves) -> None:
    """Store the inputs, QoIs and (on request) curves of block ``b``."""
    r0 = b * plan.block
    s = slice(r0, r0 + X.shape[0])
    with _st.disk(store, f"rows {r0}..{r0 + X.shape[0] - 1} (block {b})"):
        group["X"][s] = X
        group["qoi"][s] = Q
        if plan.store_curves:
            group["curves"][s] = curves.astype(np.float32 if plan.float32 else np.float64)


def _rewrite_blocks(plan: _Plan, store: str, blocks, threads: int) -> list:
    """Recompute and store the rows of ``blocks`` (damaged blocks of completed chunks; their moments are
    already in the tree). The rows are a pure function of the seed: the same numbers as the lost ones."""
    import numba


    numba.set_num_threads(max(1, min(int(threads), numba.config.NUMBA_NUM_THREADS)))
    group = _st.open_group(store, "r+")
    for b in blocks:
        X = block_inputs(plan, b)
        R = _simulate_block(plan, b, X)
        _write_rows(plan, group, store, b, X, quantities(X, R.displacement, R.t, base=plan.base).as_array(),
                    getattr(R, plan.quantity))
    return list(blocks)


def _merge(left, right, a: int, b: int, store: str | None) -> MomentAccumulator:
    """Chan merge of two tree nodes covering chunks ``[a, m)`` and ``[m, b)``; ``acc.timings`` the children's
    and the merge's own seconds per phase."""
    la, ra = _acc_of(left), _acc_of(right)
    clock = PhaseTimer(timings_of(la, ra))
    with clock("accumulate_s"):
        acc = MomentAccumulator.from_moments(la.n, la.mean, la.m2).merge(ra)
    acc.timings = clock.totals
    if store is not None:
        with clock("store_s"):
            with _st.disk(store, f"the moments of chunks {a}..{b - 1}"):
                _st.write_node(store, a, b, acc)
            _st.drop_covered(store, a, b)
    return acc


def _load(store: str, a: int, b: int) -> MomentAccumulator:  # a task, so the driver never holds it
    return _st.read_node(store, a, b)


def _xq(leaf):
    return leaf[1], leaf[2]


def _prefix_norm(node, ns: int) -> list:
    """``[(Ns, ||C(Ns)||_F), ...]`` of a node covering the first ``ns`` curves (and its chunk-0 prefixes)."""
    acc = _acc_of(node)
    own = [(int(ns), float(np.linalg.norm(acc.covariance(), "fro")))] if acc.n >= 2 else []
    return list(getattr(acc, "prefix_norms", [])) + own


def _done(leaf) -> bool:  # a tiny marker, so the driver can wait for every chunk without holding its moments
    return True


# --------------------------------------------------------------------------- the reduction tree
def _build_tree(plan: _Plan, store: str | None, threads: int, token: str, norms: bool = False):
    """The delayed root of the fixed binary tree over the chunks, the chunks to compute, per chunk to
    compute a small delayed (its inputs and QoIs without a store, a marker with one), and with ``norms``
    the delayed ``||C(Ns)||_F`` of the nodes ``[0, 2^L)`` (the first ``chunk x 2^L`` curves)."""
    import dask

    stored = set(_st.stored_nodes(store)) if store is not None else set()
    n = plan.n_chunks
    leaves, parts, spine = [], [], {}

    def node(a: int, size: int):
        d = _node(a, size)
        b = min(a + size, n)
        if a == 0 and norms and b not in spine:
            spine[b] = dask.delayed(_prefix_norm, pure=False)(d, plan.rows(b - 1)[1],
                                                              dask_key_name=f"sweep-norm-{b}-{token}")
        return d

    def _node(a: int, size: int):
        b = min(a + size, n)
        if (a, b) in stored:
            return dask.delayed(_load, pure=False)(store, a, b, dask_key_name=f"sweep-load-{a}-{b}-{token}")
        if b - a == 1:
            leaf = dask.delayed(_run_chunk, pure=False)(plan, a, store, threads, norms,
                                                       dask_key_name=f"sweep-chunk-{a}-{token}")
            leaves.append(a)
            tail = (_xq, "qoi") if store is None else (_done, "done")
            parts.append(dask.delayed(tail[0], pure=False)(leaf, dask_key_name=f"sweep-{tail[1]}-{a}-{token}"))
            return leaf
        half = size // 2
        if a + half >= b:
            return node(a, half)
        return dask.delayed(_merge, pure=False)(node(a, half), node(a + half, half), a, b, store,
                                                dask_key_name=f"sweep-merge-{a}-{b}-{token}")

    size = 1
    while size < n:
        size *= 2
    root = node(0, size)
    return root, leaves, parts, [spine[b] for b in sorted(spine)]


# --------------------------------------------------------------------------- the driver
@dataclasses.dataclass(frozen=True)
class SweepSetup:
    """How a sweep is cut, simulated and kept (checked by :func:`check_sweep`).

    Parameters
    ----------
    chunk : int
        Configurations per task (a multiple of ``block``). Larger chunks: fewer tasks and accumulators
        (each ``nt² x 8`` bytes on the wire), coarser load balance and resume granularity.
    block : int
        Configurations per generator, per ``simulate_batch`` call and per Zarr chunk (bounds the worker
        memory). The sample depends on it; it is recorded in the store.
    quantity : {"displacement", "velocity", "acceleration", "theta"}
        The curves expanded (midspan deflection m, velocity m/s, acceleration m/s², swing angle rad). The
        QoIs always come from the displacement.
    store_curves : bool
        Also store the curves (n_samples x nt values; needs a store).
    float32 : bool
        Store the curves as float32 (the moments are always accumulated in float64).
    scheme : {"implicit", "paper"}
        Newmark scheme of :func:`cranelib.simulate_batch`.
    weights : {"trapezoid", "none", None} or array_like
        Quadrature weights of the KL expansion (:class:`cranelib.KLExpansion`).
    threads_per_task : int
        numba threads of each task's ``simulate_batch`` (1: one per worker thread).
    kernel : {"lanes", "reference", "lanes_fast"}
        The kernel of :func:`cranelib.simulate_batch`: ``"lanes"`` (default) and ``"reference"`` give the same
        bits; ``"lanes_fast"`` evaluates the swing's sin/cos inline (:mod:`cranelib.physics.lanes`), faster and
        not bit for bit: on 1000 to 2000 sampled configurations the implicit scheme's curves were identical
        with the paper's inputs (tested to 1e-12), the paper scheme's deflection within 1.3e-12 of its peak,
        the implicit one's within 2.7e-12 on swings up to 1.4 rad. Recorded in the store (resumes need it).
    """

    chunk: int = 20000
    block: int = 1000
    quantity: str = "displacement"
    store_curves: bool = False
    float32: bool = False
    scheme: str = "implicit"
    weights: object = "trapezoid"
    threads_per_task: int = 1
    kernel: str = "lanes"


#: The kernels of :func:`cranelib.simulate_batch` that give the reference's numbers bit for bit.
EXACT_KERNELS = ("lanes", "reference")
KERNELS = EXACT_KERNELS + ("lanes_fast",)


def _make_plan(n_samples, seed, setup: SweepSetup, inputs) -> _Plan:
    chunk, block, quantity, scheme = setup.chunk, setup.block, setup.quantity, setup.scheme
    n_samples = as_positive_int("n_samples", n_samples)
    if n_samples < 2:
        raise ValueError(f"n_samples = {n_samples!r} is invalid; allowed range: n_samples >= 2 (the KL expansion "
                         "needs at least 2 curves)")
    if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed = {seed!r} is invalid; allowed: an integer >= 0")
    block = as_positive_int("block", block)
    chunk = as_positive_int("chunk", chunk)
    if chunk % block:
        raise ValueError(f"chunk = {chunk!r} is invalid; allowed: a multiple of block = {block}")
    if quantity not in QUANTITIES:
        raise ValueError(f"quantity = {quantity!r} is invalid; allowed: {', '.join(QUANTITIES)}")
    if scheme not in ("implicit", "paper"):
        raise ValueError(f"scheme = {scheme!r} is invalid; allowed: 'implicit', 'paper'")
    kernel = setup.kernel
    if not isinstance(kernel, str) or kernel not in KERNELS:
        raise ValueError(f"kernel = {kernel!r} is invalid; allowed: {', '.join(map(repr, KERNELS))}")
    return _Plan(n_samples, int(seed), chunk, block, quantity, bool(setup.store_curves), bool(setup.float32),
                 float(inputs.sigma), scheme, inputs.base, kernel)




def sweep(n_samples, seed, *, inputs: InputDistribution | None = None, setup: SweepSetup | None = None, store=None,
          client=None, overwrite=False, progress=False, cov_norms=False) -> SweepResult:
    """Monte Carlo sweep of ``n_samples`` configurations on a Dask cluster, with a streaming KL expansion.

    Parameters
    ----------
    n_samples : int
        Number of configurations (>= 2).
    seed : int
        Root seed (>= 0); block ``b`` uses ``SeedSequence(seed).spawn(...)[b]`` (see :func:`block_seed`).
    inputs : InputDistribution, optional
        The random inputs and their base configuration (default the paper's).
    setup : SweepSetup, optional
        Chunks, blocks, the quantity expanded, what is stored, the scheme, the quadrature weights, threads
        (default :class:`SweepSetup`).
    client : dask.distributed.Client, optional
        Where to run. Default: a ``LocalCluster`` on this machine (one worker process per core, one
        thread each), closed at the end.
    store : str or os.PathLike, optional
        Zarr folder for inputs, QoIs, curves (if ``store_curves``) and the record of completed chunks,
        written by the workers: on a cluster of several machines it must be on a file system they share.
        An existing store of the same settings is resumed (only missing chunks are computed, and the rows of
        completed chunks are read back: a block whose Zarr chunk was lost or corrupted is recomputed); one of
        other settings is refused unless ``overwrite`` (or none of its chunks was completed: then it is
        replaced). Without a store the inputs and QoIs come back to the driver.
    overwrite : bool
        Replace an existing sweep store of other settings (or restart one of the same settings).
    progress : bool
        Show Dask's progress bar.
    cov_norms : bool
        Also return ``||C(Ns)||_F`` along the way (see :class:`SweepResult`), computed on the workers.

    Returns
    -------
    SweepResult

    Everything that can be checked without a cluster is checked first (:func:`check_sweep`), before the
    store is created or touched and before a cluster is started or used.

    Raises
    ------
    ValueError, FileExistsError, FileNotFoundError
        A bad argument or store (before any work).
    OSError
        A full disk, naming the store and the rows it was writing (the completed chunks are kept).
    SweepSimulationError
        A configuration failed (its global ``index`` and ``inputs`` are attributes); completed chunks stay
        in the store, and running the same sweep again resumes after fixing nothing else.
    """
    plan, threads, store = check_sweep(n_samples, seed, inputs=inputs, setup=setup, store=store, overwrite=overwrite)
    weights = (setup or SweepSetup()).weights
    repair = []
    if store is not None:
        resuming = _st.prepare_store(store, plan.settings(), plan.base.n_steps + 1, plan.base.t, overwrite)
        if resuming:  # the rows of the completed chunks, read back: a lost or corrupt block is recomputed
            repair = _st.damaged_blocks(store)
    if client is not None:
        return _execute(plan, client, store, weights, progress, threads, bool(cov_norms), repair)
    from ._local import own_cluster  # distributed's LocalCluster, started only when no client is given

    with own_cluster() as client:
        return _execute(plan, client, store, weights, progress, threads, bool(cov_norms), repair)


def check_sweep(n_samples, seed, *, inputs: InputDistribution | None = None, setup: SweepSetup | None = None,
                store=None, overwrite=False):
    """Every check of :func:`sweep` that needs no cluster (arguments as there), before a store or a cluster
    exists: the arguments, the quadrature weights, the memory (without a store), the store (another sweep's,
    a missing folder) and the model (the time step against the stiffest and the shortest-rope
    configurations of the sample, simulated here). Returns ``(plan, threads_per_task, absolute store or None)``."""
    inputs = as_input_distribution(inputs)
    setup = SweepSetup() if setup is None else setup
    if not isinstance(setup, SweepSetup):
        raise ValueError(f"setup = {setup!r} is invalid; allowed: a SweepSetup or None")
    plan = _make_plan(n_samples, seed, setup, inputs)
    threads = as_positive_int("threads_per_task", setup.threads_per_task)
    weights = setup.weights
    if plan.store_curves and store is None:
        raise ValueError("store_curves = True needs a store (store=None keeps nothing but inputs and QoIs)")
    quadrature_weights(plan.base.t, weights)
    if store is None:
        check_memory("sweep", plan.n_samples * (len(INPUT_NAMES) + len(QOI_NAMES)) * 8 * 2,
                     f"{plan.n_samples} x {len(INPUT_NAMES) + len(QOI_NAMES)} inputs and QoIs x 8 bytes x 2",
                     "give a store so that inputs and QoIs go to disk")
    else:
        store = os.path.abspath(os.fspath(store))  # the workers' working folder may differ
        _st.check_store(store, plan.settings(), overwrite)
    _check_model(plan)
    return plan, threads, store


def _check_model(plan: _Plan) -> None:
    """Simulate, here, the sample's configurations with the shortest girder period and the shortest rope:
    a time step too coarse for them (the ``ValueError`` of ``simulate_batch``) stops the sweep before any
    store or worker exists. A configuration that fails to simulate is left to the sweep, which reports it
    with its index and keeps the chunks that complete."""
    best = {}
    for b in range(plan.n_blocks):
        X = block_inputs(plan, b)
        for key, col in (("period", X[:, 1] / X[:, 0]), ("rope", X[:, 4])):
            i = int(np.argmin(col))
            if key not in best or col[i] < best[key][0]:
                best[key] = (float(col[i]), X[i])
    try:
        simulate_batch(np.vstack([best["period"][1], best["rope"][1]]), base=plan.base, scheme=plan.scheme)
    except SimulationError:
        pass


def _execute(plan, client, store, weights, show_progress, threads, norms, repair=()) -> SweepResult:
    from distributed import wait

    import dask
    import time

    t0 = time.perf_counter()
    token = uuid.uuid4().hex[:12]
    root, leaves, parts, spine = _build_tree(plan, store, threads, token, norms)
    if any(d[0] == "t" for d in repair):
        with _st.disk(store, "the time grid"):
            _st.open_group(store, "r+")["t"][:] = plan.base.t
    blocks = sorted({d[1] for d in repair if d[0] != "t"})
    per_chunk = {}
    for b in blocks:
        per_chunk.setdefault(b * plan.block // plan.chunk, []).append(b)
    fixes = [dask.delayed(_rewrite_blocks, pure=False)(plan, store, bs, threads,
                                                      dask_key_name=f"sweep-repair-{k}-{token}")
             for k, bs in sorted(per_chunk.items())]
    futures = client.compute([root] + parts + spine + fixes)
    if fixes:
        futures, fix_futures = futures[:len(futures) - len(fixes)], futures[len(futures) - len(fixes):]
    else:
        fix_futures = []
    if show_progress:
        from distributed import progress

        progress(futures, notebook=False)
    wait(futures + fix_futures)  # every chunk that can finish does, also when another one failed
    try:
        for f in fix_futures:
            f.result()
        acc = _acc_of(futures[0].result())
    except SweepSimulationError as exc:
        done = completed_chunks(store).size if store is not None else 0
        where = f"; {done} of {plan.n_chunks} chunks are complete in {store!r} (run again to resume)" if store else ""
        raise SweepSimulationError(f"{exc}{where}", exc.index, exc.inputs) from None
    compute_s = time.perf_counter() - t0
    cov = None
    if norms:
        pairs = sorted({p for part in client.gather(futures[len(futures) - len(spine):]) for p in part})
        cov = (np.array([p[0] for p in pairs], dtype=np.int64), np.array([p[1] for p in pairs]))
    clock = PhaseTimer(timings_of(acc))  # the workers' seconds, and the driver's writes below
    if store is not None:
        with clock("store_s"):
            _st.write_node(store, 0, plan.n_chunks, acc)  # already there unless nothing was left to compute
            _st.drop_covered(store, 0, plan.n_chunks, strays=True)
    t1 = time.perf_counter()
    kl = _kl_from(acc, plan.base.t, weights)
    kl_s = time.perf_counter() - t1
    if store is None:
        xq = client.gather(futures[1:len(futures) - len(spine)])
        res = SweepResult(kl=kl, X=np.concatenate([p[0] for p in xq]), qoi=np.concatenate([p[1] for p in xq]),
                          curves=None, t=plan.base.t, settings=plan.settings(), store=None, n_computed=len(leaves))
    else:
        res = _from_store(store, acc, weights, len(leaves), kl=kl)
    res.cov_norms = cov
    res.timings = {"compute_s": compute_s, "kl_s": kl_s, **clock.totals}
    res.repaired = [(d[0], d[2], d[3]) for d in repair]
    return res


# --------------------------------------------------------------------------- command line
