"""The Zarr store of a sweep (:mod:`cranelib.studies.sweep.run`): arrays, settings, and the moments of finished tree nodes.

A node of the reduction tree covers the chunks ``[a, b)``; its moments (count, mean, centred
cross-products) are a small Zarr group ``moments/cAAAAAAAAAA-BBBBBBBBBB``, written under a temporary name
and published by renaming the folder (atomic on a POSIX file system), so a node that exists is complete.
A node is written only after the rows of its chunks are, which makes the node folders the record of
completed chunks. A merged node replaces its children.
"""

from __future__ import annotations

import os
import re
import shutil
import uuid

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
        g.create_array("m2", data=acc.m2, chunks=acc.m2.shape)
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
    return MomentAccumulator.from_moments(int(g.attrs["n"]), g["mean"][:], g["m2"][:])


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


def prepare_store(store: str, settings: dict, nt: int, t, overwrite: bool) -> bool:
    """Create the store, or check that an existing one holds this very sweep; return True when resuming."""
    if os.path.lexists(store):
        if not is_sweep_store(store):
            if os.path.isdir(store) and not os.listdir(store):
                os.rmdir(store)
            else:
                raise FileExistsError(f"store = {store!r} exists and is not a cranelib sweep store; "
                                      "refusing to touch it (give another path)")
        elif overwrite:
            shutil.rmtree(store)
        else:
            old = settings_of(store)
            diff = sorted(k for k in set(old) | set(settings) if old.get(k) != settings.get(k))
            if diff:
                raise FileExistsError(
                    f"store = {store!r} holds another sweep (differs in {', '.join(diff)}); resuming needs the same "
                    "settings: give another path, or overwrite it (overwrite=True, --force)")
            return True
    folder = os.path.dirname(os.path.abspath(store))
    if not os.path.isdir(folder):
        raise FileNotFoundError(f"folder {folder!r} of store = {store!r} does not exist; create it first")
    g = open_group(store, "w")
    n, blk = settings["n_samples"], settings["block"]
    g.create_array("X", shape=(n, len(INPUT_NAMES)), chunks=(blk, len(INPUT_NAMES)), dtype="f8",
                   attributes={"columns": list(INPUT_NAMES)})
    g.create_array("qoi", shape=(n, len(QOI_NAMES)), chunks=(blk, len(QOI_NAMES)), dtype="f8",
                   attributes={"columns": list(QOI_NAMES)})
    g.create_array("t", data=np.asarray(t, dtype=np.float64))
    if settings["store_curves"]:
        g.create_array("curves", shape=(n, nt), chunks=(blk, nt), dtype="f4" if settings["float32"] else "f8",
                       attributes={"quantity": settings["quantity"]})
    g.create_group("moments")
    g.attrs["cranelib_sweep"] = settings  # last: a store without it is not a sweep store yet
    return False
