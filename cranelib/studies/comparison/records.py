"""Records of the comparison studies on disk: one ``.npz`` (no pickle) holding every record of a study, with its
fitted surrogates, and the key of the inputs that produced it, so that a long study is run again only when
its inputs changed.

A study's key (:func:`study_key`) is its name, its arguments (the input distribution, the setup without
``jobs``, sizes, replicates and seeds), the digest of the package sources the records depend on (every
``cranelib/**/*.py`` except :mod:`cranelib.book` and :mod:`cranelib.figures`, which the studies never import)
and the versions of the numerical packages. :func:`load_records` returns the records only when the stored key
equals the current one; the surrogates are read back through the surrogate file format and predict
bit-identically.
"""

from __future__ import annotations

import dataclasses
import hashlib
import io
import json
from pathlib import Path

import numpy as np

from ..._common.io import atomic_write

__all__ = ["RECORDS_FORMAT", "NUMERIC_PACKAGES", "package_digest", "study_key", "save_records", "load_records"]

#: Version of the records file layout (part of every key).
RECORDS_FORMAT = 1
#: Packages whose versions are part of a study's key.
NUMERIC_PACKAGES = ("numpy", "scipy", "numba", "torch", "scikit-learn", "chaospy")
_ARRAYS = ("curve_max_error", "distance", "heldout_X", "mode_error_share")
_PACKAGE = Path(__file__).resolve().parents[2]


def package_digest() -> str:
    """SHA-256 over the names and contents of the package sources the studies' records depend on."""
    h = hashlib.sha256()
    for f in sorted(_PACKAGE.rglob("*.py")):
        rel = f.relative_to(_PACKAGE).as_posix()
        if rel.startswith(("book/", "figures/")) or "__pycache__" in rel:
            continue
        h.update(rel.encode() + b"\0" + f.read_bytes() + b"\0")
    return h.hexdigest()


def _plain(v):
    if dataclasses.is_dataclass(v) and not isinstance(v, type):
        return {f.name: _plain(getattr(v, f.name)) for f in dataclasses.fields(v) if f.init}
    if isinstance(v, dict):
        return {str(k): _plain(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, np.generic):
        return v.item()
    return v


def study_key(study: str, **arguments) -> dict:
    """The key of ``study`` (a function name) called with ``arguments`` (``setup.jobs`` left out: the records
    do not depend on it)."""
    from importlib import metadata

    args = {}
    for k, v in sorted(arguments.items()):
        v = _plain(v)
        if k == "setup" and isinstance(v, dict):
            v.pop("jobs", None)
        args[k] = v
    versions = {}
    for name in NUMERIC_PACKAGES:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = None
    return {"format": RECORDS_FORMAT, "study": study, "arguments": args, "package": package_digest(),
            "versions": versions}


def save_records(path, records: list, key: dict, extra=None) -> None:
    """Write ``records`` (and ``extra``, any JSON value, e.g. the velocity study's ``p``) with ``key`` to ``path``
    atomically."""
    from ...surrogate.fileformat import to_arrays

    arrays, meta = {}, []
    for i, rec in enumerate(records):
        scalars = {}
        for k, v in rec.items():
            if k == "surrogate":
                arrays.update({f"r{i}_s_{n}": a for n, a in to_arrays(v).items()})
            elif k in _ARRAYS:
                arrays[f"r{i}_{k}"] = np.asarray(v)
            else:
                scalars[k] = _plain(v)
        meta.append(scalars)
    text = json.dumps({"key": key, "records": meta, "extra": extra}, default=str)
    arrays["meta"] = np.array(text)

    def write(fh):
        buf = io.BytesIO()
        np.savez(buf, **arrays)
        fh.write(buf.getvalue())

    atomic_write(path, write, overwrite=True)


def load_records(path, key: dict):
    """``(records, extra)`` stored at ``path`` with exactly ``key``, or ``None`` (absent, other key, unreadable)."""
    from ...surrogate.fileformat import from_arrays
    from ...surrogate.surrogate import Surrogate

    path = Path(path)
    if not path.is_file():
        return None
    try:
        with np.load(path, allow_pickle=False) as f:
            data = {k: f[k] for k in f.files}
        meta = json.loads(str(data.pop("meta")))
    except (OSError, ValueError, KeyError):
        return None
    if meta.get("key") != json.loads(json.dumps(key, default=str)):
        return None
    records = []
    for i, scalars in enumerate(meta["records"]):
        rec = dict(scalars)
        for k in _ARRAYS:
            if f"r{i}_{k}" in data:
                rec[k] = data[f"r{i}_{k}"]
        prefix = f"r{i}_s_"
        sur = {k[len(prefix):]: v for k, v in data.items() if k.startswith(prefix)}
        if sur:
            rec["surrogate"] = from_arrays(str(path), sur, Surrogate)
        records.append(rec)
    return records, meta.get("extra")
