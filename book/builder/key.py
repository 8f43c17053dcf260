"""The key of a chapter's cached run (:mod:`builder.cache`): a chapter is executed again only when something its
numbers depend on changed.

A chapter's **key** is a SHA-256 over five parts, each a digest of its own:

``code``
    the source of every code cell, in order, and the kernel's name. Markdown (the prose) is *not* in the
    key: a chapter whose code is unchanged is reused and its new markdown cells are spliced into the
    cached run (:func:`splice`), so a prose edit executes nothing.
``parameters``
    the chapter's resolved parameters (profile, overlay and the builder-set paths, the build folder
    written as ``<build>`` so that the key does not depend on where the build lives).
``package``
    every ``cranelib/**/*.py`` file (name and content), except the per-chapter sentence modules
    ``cranelib/book/chapters/ch*.py``, of which only those the chapter imports count.
``environment``
    the Python version, the machine type, ``environment/requirements.txt`` (the lock) and the installed
    versions of the packages the numbers depend on (:data:`ENV_PACKAGES`).
``inputs``
    the files of other chapters this one reads (:func:`input_files`): e.g. chapter 5's surrogate and results
    for chapters 6, 8 and 11, and the build record (every chapter's parameters) for the introduction.

The Monte Carlo data sets (``mc-<hash>.npz``) are not inputs here: each is a pure function of its settings
(in the parameters) and of the package, and a chapter that does not find one simulates it.
"""

from __future__ import annotations

import hashlib
import json
import os
import platform
import re
import sys
from dataclasses import dataclass
from pathlib import Path

__all__ = ["CACHE_FORMAT", "ENV_PACKAGES", "ChapterKey", "code_cells", "chapter_modules", "package_manifest",
           "environment_record", "input_files", "digest", "file_digest", "describe_changes"]

#: Bumped when the layout of an entry or the meaning of a key part changes (every entry then misses).
CACHE_FORMAT = 2  # 2: entry.json records the digest of every file the entry serves
#: Entries kept per chapter (newest first).
#: Installed packages whose versions are part of the environment part of the key.
ENV_PACKAGES = ("numpy", "scipy", "numba", "llvmlite", "torch", "scikit-learn", "SALib", "openturns", "chaospy",
                "dask", "distributed", "zarr", "matplotlib", "sympy", "papermill", "ipykernel", "myst-nb")
#: A name of a per-chapter sentence module: any mention counts (an import, ``ch.``-style use, a comment), so
#: that no import form is missed; a mention of a module that does not exist is ignored.
_CHAPTER_MODULE = re.compile(r"\b(ch\d\d_\w+)")


def digest(obj) -> str:
    """SHA-256 (hex) of ``obj`` as canonical JSON (sorted keys), or of ``bytes`` as given."""
    data = obj if isinstance(obj, bytes) else json.dumps(obj, sort_keys=True, default=str).encode()
    return hashlib.sha256(data).hexdigest()


def file_digest(path: Path) -> str | None:
    if not path.is_file():
        return None
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


# ----------------------------------------------------------------------------------- the key parts
def code_cells(nb) -> list[str]:
    """The sources of the code cells of notebook ``nb`` (an ``nbformat`` node), in order, without
    papermill's injected-parameters cell."""
    return [c.source for c in nb.cells
            if c.cell_type == "code" and "injected-parameters" not in c.get("metadata", {}).get("tags", [])]


def chapter_modules(sources: list[str], package_root: Path) -> list[str]:
    """The per-chapter sentence modules (``cranelib/book/chapters/chNN_*.py``, relative paths) that the code
    ``sources`` name, with those these name in turn (conservative: a mention counts as an import)."""
    folder = Path(package_root) / "book" / "chapters"
    todo = [m for s in sources for m in _CHAPTER_MODULE.findall(s)]
    found: set[str] = set()
    while todo:
        name = todo.pop()
        path = folder / f"{name}.py"
        if name in found or not path.is_file():
            continue
        found.add(name)
        todo += _CHAPTER_MODULE.findall(path.read_text())
    return sorted(f"cranelib/book/chapters/{n}.py" for n in found)


def package_manifest(package_root: Path, chapter_sources: list[str]) -> dict[str, str]:
    """``{relative path: SHA-256}`` of the package files a chapter depends on (see the module docstring)."""
    root = Path(package_root)
    mine = set(chapter_modules(chapter_sources, root))
    out = {}
    for f in sorted(root.rglob("*.py")):
        rel = f"cranelib/{f.relative_to(root).as_posix()}"
        if rel.startswith("cranelib/book/chapters/ch") and rel not in mine:
            continue
        if "__pycache__" in rel:
            continue
        out[rel] = file_digest(f)
    return out


def environment_record(lock: Path | None) -> dict:
    """The interpreter, machine type, lock file digest and installed versions of :data:`ENV_PACKAGES`."""
    from importlib import metadata

    versions = {}
    for name in ENV_PACKAGES:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = None
    return {"python": sys.version.split()[0], "machine": platform.machine(),
            "lock": file_digest(Path(lock)) if lock else None, "packages": versions}


def input_files(params: dict, producers: dict[str, str], files: dict[str, tuple], stem: str) -> list[str]:
    """Names of the artifacts ``stem`` reads that another chapter produces: for each parameter it declares
    that names such a file (``producers``: parameter -> producing chapter; ``files``: parameter -> file
    names), unless ``stem`` is the producer itself."""
    out = []
    for key, prod in producers.items():
        if key in params and prod != stem:
            out += list(files.get(key, ()))
    return sorted(set(out))


def _normalised(params: dict, build_dir: str) -> dict:
    out = {}
    for k, v in params.items():
        if isinstance(v, str) and build_dir and (v == build_dir or v.startswith(build_dir + os.sep)):
            v = "<build>" + v[len(build_dir):]
        out[k] = v
    return out


@dataclass
class ChapterKey:
    """The key of one chapter and the records behind its parts (for :func:`describe_changes`)."""

    stem: str
    parts: dict            # part name -> digest
    details: dict          # part name -> what was hashed (parameters, manifest, environment, inputs)
    render: str            # digest of the markdown cells and the cells' tags (not in the key)

    @property
    def key(self) -> str:
        return digest({"format": CACHE_FORMAT, **self.parts})

    @classmethod
    def of(cls, stem: str, nb, params: dict, *, build_dir: str, package_root: Path, lock: Path | None,
           inputs: dict[str, str | None], environment: dict | None = None) -> "ChapterKey":
        """The key of chapter ``stem`` (source notebook ``nb``) executed with ``params``; ``inputs``:
        ``{artifact name: SHA-256 or None when absent}`` of the files it reads."""
        code = code_cells(nb)
        kernel = nb.metadata.get("kernelspec", {}).get("name")
        manifest = package_manifest(package_root, code)
        env = environment if environment is not None else environment_record(lock)
        p = _normalised(params, build_dir)
        details = {"parameters": p, "package": manifest, "environment": env, "inputs": dict(inputs)}
        parts = {"code": digest({"kernel": kernel, "cells": code}), "parameters": digest(p),
                 "package": digest(manifest), "environment": digest(env), "inputs": digest(details["inputs"])}
        render = digest([[c.cell_type, c.source if c.cell_type != "code" else "",
                          c.get("metadata", {}).get("tags", [])] for c in nb.cells])
        return cls(stem, parts, details, render)


def _changed_keys(old: dict, new: dict) -> list[str]:
    return sorted(k for k in set(old) | set(new) if old.get(k, "<absent>") != new.get(k, "<absent>"))


def describe_changes(old: dict | None, new: ChapterKey) -> str:
    """Why ``new`` misses: the parts that differ from the newest earlier entry ``old`` (its ``entry.json``), in
    words, e.g. ``"parameters changed (n_samples: 80 -> 100)"``; ``"no cached run"`` without one."""
    if old is None:
        return "no cached run"
    if old.get("format") != CACHE_FORMAT:
        return "the cache format changed"
    reasons = []
    op, od = old.get("parts", {}), old.get("details", {})
    if op.get("code") != new.parts["code"]:
        reasons.append("code cells changed")
    if op.get("parameters") != new.parts["parameters"]:
        a, b = od.get("parameters", {}), new.details["parameters"]
        ch = [f"{k}: {a.get(k, '(default)')!r} -> {b.get(k, '(default)')!r}" for k in _changed_keys(a, b)]
        reasons.append("parameters changed (" + ", ".join(ch[:4]) + (", ..." if len(ch) > 4 else "") + ")")
    if op.get("package") != new.parts["package"]:
        ch = _changed_keys(od.get("package", {}), new.details["package"])
        reasons.append("cranelib changed (" + ", ".join(ch[:3]) + (f" and {len(ch) - 3} more" if len(ch) > 3 else "")
                       + ")")
    if op.get("environment") != new.parts["environment"]:
        a, b = od.get("environment", {}), new.details["environment"]
        ch = [k for k in ("python", "machine", "lock") if a.get(k) != b.get(k)]
        ch += [f"{k} {a.get('packages', {}).get(k)} -> {v}" for k, v in b["packages"].items()
               if a.get("packages", {}).get(k) != v]
        reasons.append("environment changed (" + ", ".join(ch[:4]) + ")")
    if op.get("inputs") != new.parts["inputs"]:
        ch = _changed_keys(od.get("inputs", {}), new.details["inputs"])
        reasons.append("inputs changed (" + ", ".join(ch) + ")")
    return "; ".join(reasons) or "the key changed"
