"""The Zarr store of a sweep (:mod:`cranelib.studies.sweep.run`): arrays, settings, and the moments of finished tree nodes.

A node of the reduction tree covers the chunks ``[a, b)``; its moments (count, mean, the upper triangle of the
centred cross-products, ``m2_upper``; nodes of earlier versions hold all of it, ``m2``, and read the same) are a
small Zarr group ``moments/cAAAAAAAAAA-BBBBBBBBBB``, written under a temporary name
and published by renaming the folder (atomic on a POSIX file system), so a node that exists is complete.
A node is written only after the rows of its chunks are, which makes the node folders the record of
completed chunks. A merged node replaces its children.

The arrays' fill value is NaN, which no stored input, QoI or curve can be: a Zarr chunk file that is
missing (deleted, never flushed) reads as NaN instead of passing for zeros. :func:`damaged_blocks` reads
every block of the completed chunks back and names those that are missing or cannot be decoded;
:func:`cranelib.studies.sweep.run.open_sweep` refuses a damaged store with their array and rows, and a
resumed sweep recomputes their rows (the rows of a block are a pure function of the seed, so the
recomputed ones equal the lost ones to the bit, and the stored moments stay valid).
"""

from __future__ import annotations

import errno
import os
import re
import shutil
import uuid
from contextlib import contextmanager

import numpy as np

from ...kl.covariance import MomentAccumulator
from ...physics.params import INPUT_NAMES
from ...physics.qoi import QOI_NAMES

FORMAT = "cranelib-sweep/1"
_NODE = re.compile(r"^c(\d{10})-(\d{10})$")


def open_group(store: str, mode: str):
    import zarr

    return zarr.open_group(store, mode=mode)


def moments_dir(store: str) -> str:
    return os.path.join(store, "moments")


def node_path(store: str, a: int, b: int) -> str:
    return os.path.join(moments_dir(store), f"c{a:010d}-{b:010d}")


def stored_nodes(store: str) -> list[tuple[int, int]]:
    """The ranges ``(a, b)`` of the node folders present in ``store``, sorted."""
    folder = moments_dir(store)
    if not os.path.isdir(folder):
        return []
    out = []
    for name in os.listdir(folder):
        m = _NODE.match(name)
        if m:
            out.append((int(m.group(1)), int(m.group(2))))
    return sorted(out)


def write_node(store: str, a: int, b: int, acc: MomentAccumulator) -> None:
    """Publish the moments of node ``[a, b)``; a node already there (a rerun task) holds the same numbers."""
    final = node_path(store, a, b)
    if os.path.isdir(final):
        return
    tmp = os.path.join(moments_dir(store), f".tmp-{uuid.uuid4().hex}")
    try:
        g = open_group(tmp, "w")
        g.create_array("mean", data=acc.mean)
        packed = acc.packed_m2()  # the upper triangle: half the bytes of M2 (nodes of older sweeps hold all of it)
        g.create_array("m2_upper", data=packed, chunks=packed.shape)
        g.attrs["n"] = int(acc.n)
        try:
            os.rename(tmp, final)
        except OSError:  # another task published it first
            if not os.path.isdir(final):
                raise
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def read_node(store: str, a: int, b: int) -> MomentAccumulator:
    g = open_group(node_path(store, a, b), "r")
    if "m2_upper" in g:
        return MomentAccumulator.from_packed(int(g.attrs["n"]), g["mean"][:], g["m2_upper"][:])
    return MomentAccumulator.from_moments(int(g.attrs["n"]), g["mean"][:], g["m2"][:])  # a node of an older sweep


def drop_covered(store: str, a: int, b: int, *, strays: bool = False) -> None:
    """Remove node folders strictly inside ``[a, b)`` (once node ``[a, b)`` is written); with ``strays``
    also the temporary folders a killed writer left behind (only when no task is writing)."""
    for a2, b2 in stored_nodes(store):
        if a <= a2 and b2 <= b and (a2, b2) != (a, b):
            shutil.rmtree(node_path(store, a2, b2), ignore_errors=True)
    if strays:
        for name in os.listdir(moments_dir(store)):
            if name.startswith(".tmp-"):
                shutil.rmtree(os.path.join(moments_dir(store), name), ignore_errors=True)


def completed_chunks(store) -> np.ndarray:
    """Indices of the chunks whose rows and moments are stored in the sweep store ``store``."""
    done = set()
    for a, b in stored_nodes(os.fspath(store)):
        done.update(range(a, b))
    return np.array(sorted(done), dtype=np.int64)


def is_sweep_store(store: str) -> bool:
    try:
        return open_group(store, "r").attrs.get("cranelib_sweep", {}).get("format") == FORMAT
    except Exception:  # not a Zarr group at all
        return False


def settings_of(store: str) -> dict:
    return dict(open_group(store, "r").attrs["cranelib_sweep"])


@contextmanager
def disk(store: str, what: str):
    """Turn a full disk while doing ``what`` into one line naming the store (and saying what is kept)."""
    try:
        yield
    except OSError as exc:
        if exc.errno not in (errno.ENOSPC, errno.EDQUOT):
            raise
        raise OSError(exc.errno, f"no space left on the device of store = {store!r} while writing {what}; the "
                                 "completed chunks are kept: free some space and run the same sweep again to resume"
                      ) from None


def check_store(store: str, settings: dict, overwrite: bool) -> str:
    """What :func:`prepare_store` will do with ``store`` (``"create"``, ``"replace"`` or ``"resume"``),
    raising its errors, without touching anything: call it before any cluster or work exists."""
    if not os.path.lexists(store):
        folder = os.path.dirname(os.path.abspath(store))
        if not os.path.isdir(folder):
            raise FileNotFoundError(f"folder {folder!r} of store = {store!r} does not exist; create it first")
        return "create"
    if not is_sweep_store(store):
        if os.path.isdir(store) and not os.listdir(store):
            return "replace"
        raise FileExistsError(f"store = {store!r} exists and is not a cranelib sweep store; "
                              "refusing to touch it (give another path)")
    if overwrite:
        return "replace"
    old = settings_of(store)
    diff = sorted(k for k in set(old) | set(settings) if old.get(k) != settings.get(k))
    if not diff:
        return "resume"
    if not stored_nodes(store):  # another sweep, but not one chunk of it completed: nothing to lose
        return "replace"
    raise FileExistsError(
        f"store = {store!r} holds another sweep with {completed_chunks(store).size} completed chunk(s) (differs in "
        f"{', '.join(diff)}); resuming needs the same settings: give another path, or overwrite it "
        "(overwrite=True, --force)")


def prepare_store(store: str, settings: dict, nt: int, t, overwrite: bool) -> bool:
    """Create the store, or check that an existing one holds this very sweep; return True when resuming.

    An existing store of other settings is replaced without ``overwrite`` when none of its chunks was
    completed (e.g. a sweep that failed at once on a bad option)."""
    action = check_store(store, settings, overwrite)
    if action == "resume":
        return True
    if action == "replace":
        shutil.rmtree(store) if os.path.isdir(store) and not os.path.islink(store) else os.unlink(store)
    with disk(store, "the empty arrays"):
        g = open_group(store, "w")
        n, blk = settings["n_samples"], settings["block"]
        nan = float("nan")  # the fill value: a missing chunk reads as NaN, never as data
        g.create_array("X", shape=(n, len(INPUT_NAMES)), chunks=(blk, len(INPUT_NAMES)), dtype="f8", fill_value=nan,
                       attributes={"columns": list(INPUT_NAMES)})
        g.create_array("qoi", shape=(n, len(QOI_NAMES)), chunks=(blk, len(QOI_NAMES)), dtype="f8", fill_value=nan,
                       attributes={"columns": list(QOI_NAMES)})
        g.create_array("t", data=np.asarray(t, dtype=np.float64), fill_value=nan)
        if settings["store_curves"]:
            g.create_array("curves", shape=(n, nt), chunks=(blk, nt), dtype="f4" if settings["float32"] else "f8",
                           fill_value=nan, attributes={"quantity": settings["quantity"]})
        g.create_group("moments")
        g.attrs["cranelib_sweep"] = settings  # last: a store without it is not a sweep store yet
    return False


def _rows_of_chunks(settings: dict, chunks) -> list[tuple[int, int]]:
    """The row ranges ``[a, b)`` of the given chunks, contiguous runs merged."""
    n, c = settings["n_samples"], settings["chunk"]
    out = []
    for k in sorted(int(k) for k in chunks):
        a, b = k * c, min(n, (k + 1) * c)
        if out and out[-1][1] == a:
            out[-1] = (out[-1][0], b)
        else:
            out.append((a, b))
    return out


def _bad_blocks(arr, a: int, b: int, blk: int, slab: int = 64):
    """``(block, reason)`` of the blocks of rows ``[a, b)`` of ``arr`` that are missing (fill value NaN) or
    cannot be decoded; read ``slab`` blocks at once, block by block only where a slab is not clean."""
    out = []
    for s0 in range(a, b, slab * blk):
        s1 = min(b, s0 + slab * blk)
        try:
            if np.all(np.isfinite(arr[s0:s1])):
                continue
        except Exception:  # noqa: BLE001 - any codec or I/O failure: find the block below
            pass
        for r0 in range(s0, s1, blk):
            try:
                ok = np.all(np.isfinite(arr[r0:min(s1, r0 + blk)]))
                reason = "missing (its Zarr chunk reads as the NaN fill value)"
            except Exception as exc:  # noqa: BLE001
                ok, reason = False, f"unreadable ({type(exc).__name__}: {exc})"
            if not ok:
                out.append((r0 // blk, reason))
    return out


def damaged_blocks(store: str, chunks=None) -> list[tuple[str, int, int, int, str]]:
    """Blocks of the completed chunks (or of ``chunks``) whose rows cannot be read back intact.

    Returns ``[(array, block, first_row, last_row, reason), ...]`` (rows inclusive) over the arrays ``X``,
    ``qoi`` and ``curves`` (when stored); ``("t", 0, 0, nt - 1, reason)`` for a damaged time grid."""
    settings = settings_of(store)
    g = open_group(store, "r")
    chunks = completed_chunks(store) if chunks is None else chunks
    n, blk = settings["n_samples"], settings["block"]
    out = []
    try:
        t_ok = np.all(np.isfinite(g["t"][:]))
        t_why = "missing (its Zarr chunk reads as the NaN fill value)"
    except Exception as exc:  # noqa: BLE001
        t_ok, t_why = False, f"unreadable ({type(exc).__name__}: {exc})"
    if not t_ok:
        out.append(("t", 0, 0, int(g["t"].shape[0]) - 1, t_why))
    names = ["X", "qoi"] + (["curves"] if settings["store_curves"] else [])
    for name in names:
        arr = g[name]
        for a, b in _rows_of_chunks(settings, chunks):
            for blk_i, why in _bad_blocks(arr, a, b, blk):
                out.append((name, blk_i, blk_i * blk, min(n, (blk_i + 1) * blk) - 1, why))
    return out


def describe_damage(store: str, damage) -> str:
    """One line on the damaged blocks of ``store`` (the first named in full, then how many more)."""
    name, blk, r0, r1, why = damage[0]
    more = f"; {len(damage) - 1} more damaged block(s)" if len(damage) > 1 else ""
    return f"store = {store!r} is damaged: array {name!r} rows {r0}..{r1} (block {blk}) are {why}{more}"
