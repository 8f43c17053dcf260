"""The executed-notebook cache of the book's builder: a chapter's executed notebook stored under its key
(:mod:`builder.key`), reused while the key matches.

Layout: ``<build>/_build/cache/<chapter>/<key[:20]>/`` holds ``entry.json`` (the key, its parts with the
details needed to say what changed, the run's time, the SHA-256 of every file the entry serves), ``notebook.ipynb`` (the executed notebook) and
``artifacts/`` (the files the chapter produces for others, e.g. ``surrogate.npz``, restored on reuse).
An entry is built in a temporary folder (``.tmp-...``, every file written via :mod:`cranelib._common.io`) and
published by one ``os.rename``: an interrupted build leaves no half-written entry, and its temporary folder
is removed by the next build. The newest :data:`KEEP` entries of each chapter are kept (so that switching
between profiles reuses both).

Nothing is served unchecked: a lookup compares the notebook and each artifact with the digests ``entry.json``
records (:meth:`NotebookCache.damage`); an entry that differs (an edited output, a truncated file, an
unreadable ``entry.json``) is named in the build's line, removed, and its chapter executed again.
"""

from __future__ import annotations

import datetime
import json
import os
import re
import shutil
import uuid
from dataclasses import dataclass, field
from pathlib import Path

from cranelib._common.io import atomic_write, write_json_atomic

from .key import CACHE_FORMAT, ChapterKey, code_cells, describe_changes, digest, environment_record, file_digest, input_files

__all__ = ["KEEP", "Lookup", "NotebookCache", "BuildCache", "splice"]

#: Entries kept per chapter (newest first).
KEEP = 4


# ----------------------------------------------------------------------------------- splicing
def splice(source, executed):
    """The executed notebook ``executed`` (same code cells as ``source``) with the markdown and raw cells,
    the cell ids and the cells' tags of ``source``: a prose edit without running anything.

    Raises ValueError if the code cells differ (the key guards against that).
    """
    import copy

    if code_cells(source) != code_cells(executed):
        raise ValueError("the code cells of the cached run differ from the source; it cannot be reused")
    runs = [c for c in executed.cells if c.cell_type == "code"]
    out = copy.deepcopy(executed)
    cells, i = [], 0
    for cell in source.cells:
        if cell.cell_type != "code":
            cells.append(copy.deepcopy(cell))
            continue
        run = copy.deepcopy(runs[i])
        i += 1
        tags = list(cell.get("metadata", {}).get("tags", []))
        run.metadata = copy.deepcopy(dict(cell.get("metadata", {})))
        if "papermill" in runs[i - 1].metadata:
            run.metadata["papermill"] = copy.deepcopy(runs[i - 1].metadata["papermill"])
        run.metadata["tags"] = tags
        if "id" in cell:
            run["id"] = cell["id"]
        cells.append(run)
        # papermill's injected cell follows the parameters cell
        if "parameters" in tags and i < len(runs) and "injected-parameters" in runs[i].metadata.get("tags", []):
            cells.append(copy.deepcopy(runs[i]))
            i += 1
    out.cells = cells
    return out


# ----------------------------------------------------------------------------------- the store
@dataclass
class Lookup:
    """Result of :meth:`NotebookCache.lookup`: ``entry`` (its folder) on a hit, else ``why`` it missed."""

    hit: bool
    entry: Path | None
    why: str
    prose_changed: bool = False
    record: dict = field(default_factory=dict)


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:
        return True
    return True


class NotebookCache:
    """Executed notebooks stored under ``root`` (``<build>/_build/cache``), keyed by :class:`ChapterKey`."""

    def __init__(self, root):
        self.root = Path(root)

    def folder(self, stem: str) -> Path:
        return self.root / Path(stem).name

    def entry_path(self, key: ChapterKey) -> Path:
        return self.folder(key.stem) / key.key[:20]

    def entries(self, stem: str) -> list[tuple[Path, dict]]:
        """Complete entries of chapter ``stem``, newest first."""
        d = self.folder(stem)
        out = []
        for e in d.iterdir() if d.is_dir() else []:
            if e.name.startswith(".") or not (e / "entry.json").is_file():
                continue
            try:
                rec = json.loads((e / "entry.json").read_text())
            except (OSError, ValueError):
                continue
            if isinstance(rec, dict):
                out.append((e, rec))
        return sorted(out, key=lambda er: er[1].get("stored", ""), reverse=True)

    def lookup(self, key: ChapterKey) -> Lookup:
        """A hit when an entry with this key exists and every file it serves matches the digest its ``entry.json``
        records (:meth:`damage`); else the reason, from the newest earlier entry of the chapter. A damaged entry
        is named in the reason and removed (the chapter is executed again and stored anew)."""
        e = self.entry_path(key)
        if e.is_dir():
            rec, damage = self.damage(e)
            if damage:
                shutil.rmtree(e, ignore_errors=True)
                return Lookup(False, None, f"the cached run {e.parent.name}/{e.name} was damaged ({damage}); "
                                           "it was dropped")
            if rec.get("key") == key.key:
                return Lookup(True, e, "", rec.get("render") != key.render, rec)
        earlier = self.entries(key.stem)
        return Lookup(False, None, describe_changes(earlier[0][1] if earlier else None, key))

    @staticmethod
    def damage(entry: Path) -> tuple[dict, str | None]:
        """``(record, None)`` for a sound entry, else ``(record or {}, what is wrong)``: ``entry.json`` missing or
        not a JSON mapping, no recorded digests, or a served file (the notebook, an artifact) missing or not
        matching its recorded SHA-256 (an edit, a truncation, a disk error)."""
        try:
            rec = json.loads((entry / "entry.json").read_text())
        except FileNotFoundError:
            return {}, "entry.json is missing"
        except (OSError, ValueError) as exc:  # ValueError: not JSON, or truncated
            return {}, f"entry.json is unreadable: {type(exc).__name__}: {exc}"
        if not isinstance(rec, dict):
            return {}, "entry.json holds no mapping"
        files = rec.get("files")
        if not isinstance(files, dict) or "notebook.ipynb" not in files:
            return rec, "entry.json records no digest of notebook.ipynb"
        for rel, sha in sorted(files.items()):
            if rel != "notebook.ipynb" and not (rel.startswith("artifacts/") and ".." not in rel):
                return rec, f"entry.json names a file outside the entry: {rel!r}"
            got = file_digest(entry / rel)
            if got is None:
                return rec, f"{rel} is missing"
            if got != sha:
                return rec, f"{rel} does not match the SHA-256 recorded in entry.json"
        if sorted(f"artifacts/{n}" for n in rec.get("artifacts", {})) != sorted(r for r in files if r != "notebook.ipynb"):
            return rec, "entry.json's artifacts and digests disagree"
        return rec, None

    def store(self, key: ChapterKey, notebook: Path, artifacts: dict[str, Path], seconds: float) -> Path:
        """Publish an entry: the executed ``notebook``, the produced ``artifacts`` (``{name: path}``) and
        the key's record, built in a temporary folder and renamed into place (all or nothing)."""
        d = self.folder(key.stem)
        d.mkdir(parents=True, exist_ok=True)
        final = self.entry_path(key)
        tmp = d / f".tmp-{key.key[:20]}-{os.getpid()}-{uuid.uuid4().hex[:8]}"
        tmp.mkdir()
        try:
            _copy_atomic(notebook, tmp / "notebook.ipynb")
            files = {"notebook.ipynb": file_digest(tmp / "notebook.ipynb")}  # what the entry will serve
            produced = {}
            if artifacts:
                (tmp / "artifacts").mkdir()
            for name, path in sorted(artifacts.items()):
                _copy_atomic(path, tmp / "artifacts" / name)
                produced[name] = files[f"artifacts/{name}"] = file_digest(tmp / "artifacts" / name)
            now = datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="microseconds")
            write_json_atomic(tmp / "entry.json", {
                "format": CACHE_FORMAT, "stem": key.stem, "key": key.key, "parts": key.parts,
                "details": key.details, "render": key.render, "seconds": seconds, "stored": now,
                "artifacts": produced, "files": files})
            if final.exists():  # an equal entry published meanwhile (or a damaged one): replace it
                shutil.rmtree(final)
            os.rename(tmp, final)
        finally:
            if tmp.exists():
                shutil.rmtree(tmp, ignore_errors=True)
        self.prune(key.stem)
        return final

    def restore(self, entry: Path, source_nb, dest: Path, artifacts_dir: Path) -> list[str]:
        """Write the cached notebook of ``entry`` to ``dest`` (the markdown of ``source_nb`` spliced in) and
        put back its produced artifacts in ``artifacts_dir`` where they differ; returns the names restored."""
        import nbformat

        rec = json.loads((entry / "entry.json").read_text())
        nb = splice(source_nb, nbformat.read(entry / "notebook.ipynb", as_version=4))
        nb.metadata["cranelib_cache"] = {"reused": True, "key": rec["key"], "stored": rec.get("stored"),
                                         "seconds": rec.get("seconds")}
        dest.parent.mkdir(parents=True, exist_ok=True)
        text = nbformat.writes(nb)
        atomic_write(dest, lambda fh: fh.write(text), overwrite=True, binary=False)
        restored = []
        for name, sha in sorted(rec.get("artifacts", {}).items()):
            target = Path(artifacts_dir) / name
            if file_digest(target) != sha:
                _copy_atomic(entry / "artifacts" / name, target)
                restored.append(name)
        return restored

    def prune(self, stem: str, keep: int = KEEP) -> list[Path]:
        """Remove all but the ``keep`` newest entries of ``stem``; returns the removed folders."""
        old = [e for e, _ in self.entries(stem)[keep:]]
        for e in old:
            shutil.rmtree(e, ignore_errors=True)
        return old

    def remove_stale(self) -> list[Path]:
        """Remove the temporary folders of interrupted stores (their process is gone)."""
        removed = []
        for d in self.root.glob("*/.tmp-*") if self.root.is_dir() else []:
            m = re.match(r"^\.tmp-[0-9a-f]+-(\d+)-", d.name)
            if m and int(m.group(1)) != os.getpid() and not _pid_alive(int(m.group(1))):
                shutil.rmtree(d, ignore_errors=True)
                removed.append(d)
        return removed


def _copy_atomic(src: Path, dst: Path) -> None:
    def write(fh):
        with open(src, "rb") as f:
            shutil.copyfileobj(f, fh, 1 << 20)

    atomic_write(dst, write, overwrite=True)


class BuildCache:
    """The builder's side of the cache: each chapter's key (with the artifacts it reads), reuse or the reason
    to execute, and storing a run with the artifacts it produced.

    Parameters
    ----------
    root : path
        The cache folder (``<build>/_build/cache``).
    repo : path
        The repository: ``<repo>/<chapter>.ipynb`` are the sources, ``<repo>/cranelib`` the package and
        ``<repo>/environment/requirements.txt`` the lock.
    build_dir, artifacts : path
        The build folder (``<build>/_build``) and the artifacts folder the chapters share.
    record : dict
        The build record (``build.json``): an input of the chapters calling ``build_info(`` (its
        ``source_digest`` left out: the introduction does not show it).
    producers, artifact_files : dict
        Parameter -> the chapter producing its files, and parameter -> those files' names.
    reuse : bool
        False: execute every chapter (``--no-cache``), still storing the runs.
    """

    def __init__(self, root, *, repo, build_dir, artifacts, record: dict, producers: dict, artifact_files: dict,
                 reuse: bool = True):
        self.store_ = NotebookCache(root)
        self.repo, self.build_dir, self.artifacts = Path(repo), Path(build_dir), Path(artifacts)
        self.record = {k: v for k, v in record.items() if k != "source_digest"}
        self.producers, self.artifact_files, self.reuse = dict(producers), dict(artifact_files), reuse
        self.environment = environment_record(self.repo / "environment" / "requirements.txt")

    def source(self, stem: str):
        import nbformat

        return nbformat.read(self.repo / f"{stem}.ipynb", as_version=4)

    def key(self, stem: str, params: dict) -> ChapterKey:
        """The key of ``stem``; call it once the producers it waits for have finished (their files are inputs)."""
        nb = self.source(stem)
        name = Path(stem).name
        inputs = {n: file_digest(self.artifacts / n)
                  for n in input_files(params, self.producers, self.artifact_files, name)}
        if any("build_info(" in src for src in code_cells(nb)):
            inputs["build.json"] = digest(self.record)
        return ChapterKey.of(name, nb, params, build_dir=str(self.build_dir), package_root=self.repo / "cranelib",
                             lock=None, inputs=inputs, environment=self.environment)

    def produced(self, stem: str, params: dict) -> dict[str, Path]:
        """The artifacts ``stem`` writes for other chapters (kept with its entry, restored on reuse)."""
        name = Path(stem).name
        return {n: self.artifacts / n for k, prod in self.producers.items() if prod == name and k in params
                for n in self.artifact_files.get(k, ()) if (self.artifacts / n).is_file()}

    def reuse_or_key(self, stem: str, params: dict, src_dir) -> tuple[ChapterKey | None, str]:
        """``(None, "reused (...)")`` after restoring ``stem``'s cached run into ``src_dir`` (and its artifacts),
        else ``(key, why it must be executed)``."""
        key = self.key(stem, params)
        if not self.reuse:
            return key, "--no-cache: executed and stored"
        look = self.store_.lookup(key)
        if not look.hit:
            return key, look.why
        try:
            restored = self.store_.restore(look.entry, self.source(stem), Path(src_dir) / f"{stem}.ipynb",
                                           self.artifacts)
        except (OSError, ValueError) as exc:  # checked by its digests, yet unreadable (e.g. stored damaged)
            shutil.rmtree(look.entry, ignore_errors=True)
            return key, (f"the cached run {look.entry.parent.name}/{look.entry.name} could not be read "
                         f"({type(exc).__name__}: {exc}); it was dropped")
        what = ["code, parameters, package, environment and inputs unchanged"]
        if look.prose_changed:
            what.append("prose changed: the current markdown spliced in")
        if restored:
            what.append(f"restored {', '.join(restored)}")
        return None, f"reused (key {key.key[:12]}, run of {look.record.get('seconds', 0):.1f} s: {'; '.join(what)})"

    def store(self, key: ChapterKey, notebook, params: dict, seconds: float) -> Path:
        """Store the executed ``notebook`` of ``key.stem`` with the artifacts it produced."""
        return self.store_.store(key, Path(notebook), self.produced(key.stem, params), seconds)
