#!/usr/bin/env python
"""Build the book: execute every chapter of ``_toc.yml`` with papermill, then render HTML with Jupyter Book.

    python book/build.py --profile paper                 # what `make book` runs
    python book/build.py --profile quick                 # small sizes, under a minute
    python book/build.py --profile paper --params my.yaml   # overlay your own values

Parameters
    A named profile is the pipeline sizes of ``cranelib.studies.reproduce.PROFILES[<name>]`` (their one
    source, shared with ``python -m cranelib reproduce``) overlaid with the chapter-only values of
    ``book/profiles/<name>.yaml``; a profile given as a path is that YAML file alone. A profile maps
    parameter names to values. A top-level
    key is given to every chapter whose parameters cell declares it; a key named after a chapter
    (e.g. ``05_training:``) holding a mapping sets values for that chapter only. ``--params FILE``
    is overlaid on the profile the same way. A key that no chapter declares, or a value that breaks
    its spec in ``cranelib.book.params.SPECS``, stops the build before anything runs. The builder
    itself sets ``artifacts_dir``, ``surrogate_path``, ``results_path`` and ``profile``.

Cache
    A chapter is executed only when its key changed: its code cells, its resolved parameters, the cranelib
    sources it depends on, the environment (Python, the lock, installed versions) or the artifacts of other
    chapters it reads (:mod:`cranelib.book.nbcache`). Otherwise the executed notebook of ``cache/`` is reused,
    with the current markdown spliced in (a prose edit executes nothing). The build prints one line per
    chapter: ``executed (why)`` or ``reused``. ``--no-cache`` executes every chapter (and refreshes the cache).

Layout (all under ``<output>/_build``, ``<output>`` = the repository root by default)
    ``html/``       the book (open ``html/index.html``)
    ``src/``        the executed notebooks and the configuration Jupyter Book renders
    ``artifacts/``  files chapters pass along: the Monte Carlo data set, the trained surrogate
                    (``surrogate.npz`` from chapter 5, read by chapter 6), timings and the reproduce
                    results (``results.json``, written by chapter 8), chapter 10's study records
                    (``study-<name>-<hash>.npz``, reused when their inputs match); ``build.json`` records
                    the parameters of every chapter
    ``cache/``      the executed-notebook cache: ``<chapter>/<key>/`` with ``notebook.ipynb``, ``entry.json``
                    (the key's parts) and the artifacts the chapter produced for others
    ``logs/``       one papermill log per chapter, ``sphinx.log`` and ``sphinx-warnings.log``

MathJax
    The pages use a local MathJax 2.7 (Debian's ``libjs-mathjax``, ``/usr/share/javascript/mathjax``,
    or the folder named by ``$CRANELIB_MATHJAX_DIR``), copied into ``html/_static/mathjax``. If it is
    missing the build stops at once with instructions: there is no silent fallback to a CDN.

Sphinx warnings fail the build (``-W --keep-going``); they are collected in ``logs/sphinx-warnings.log``.
"""

from __future__ import annotations

import argparse
import ast
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import threading
import time
from concurrent.futures import FIRST_COMPLETED, ThreadPoolExecutor, wait
from pathlib import Path

import nbformat
import yaml

ROOT = Path(__file__).resolve().parents[2]
BOOK = ROOT / "book"
PROFILES = BOOK / "profiles"
MATHJAX_DEFAULT = Path("/usr/share/javascript/mathjax")
#: Parameters the builder sets itself (a profile may not).
BUILDER_SET = ("artifacts_dir", "surrogate_path", "results_path", "profile")
#: The chapters that run longest in the paper profile (measured 2026-12-24 on 2 cores, record
#: benchmarks/results/bench_book_20261224T131204Z.json: 10_surrogates 510 s, 11_uq 204 s, 12_scale 87 s,
#: 13_design 46 s; every other chapter under 40 s), in seconds: with no earlier build's
#: times at hand, the ready chapters start longest first (with the chapters waiting for them), so that the longest
#: is not left to start last. Only the order changes, never a chapter's numbers.
EXPECTED_SECONDS = {"10_surrogates": 510.0, "11_uq": 204.0, "12_scale": 87.0, "13_design": 46.0}
#: Chapters that must finish before another starts (a chapter's parameter -> the chapter writing it).
PRODUCERS = {"surrogate_path": "05_training", "results_path": "05_training"}
#: The artifacts behind each of those parameters: part of a consumer's cache key, kept with the producer's entry.
ARTIFACT_FILES = {"surrogate_path": ("surrogate.npz", "surrogate.npz.json"), "results_path": ("results.json",)}

from cranelib._io import write_json_atomic
from cranelib.book.params import ParameterError, check_values, crane_note, validate
from cranelib.studies.reproduce import PROFILES as RUN_PROFILES

from .cache import BuildCache
from .downloads import BUDGET_BYTES, downloads_list, size_words, total_bytes, write_downloads
from .learned import write_learned_page
from .pages import machine_rows, software_rows, write_get_code_page


class BuildError(RuntimeError):
    """The build cannot go on; the message says why."""


# --------------------------------------------------------------------------------- chapters
#: Pages of ``_toc.yml`` the builder writes itself (after executing the chapters).
GENERATED = ("book/execution", "book/get_code", "book/learned")


def toc_chapters(toc_path: Path) -> list[str]:
    """The executed chapters of ``_toc.yml`` (notebooks), in reading order, e.g. ``["book/00_intro", ...]``."""
    return [f for f in toc_pages(toc_path) if f not in GENERATED and not (toc_path.parent / f"{f}.md").is_file()]


def toc_pages(toc_path: Path) -> list[str]:
    """Every page of ``_toc.yml`` in reading order (root first): chapters, static and generated pages."""
    toc = yaml.safe_load(toc_path.read_text())
    files = [toc["root"]]

    def walk(entries):
        for e in entries or []:
            if "file" in e:
                files.append(e["file"])
            walk(e.get("sections"))
            walk(e.get("chapters"))

    walk(toc.get("chapters"))
    for part in toc.get("parts", []) or []:
        walk(part.get("chapters"))
    return [re.sub(r"\.(ipynb|md)$", "", f) for f in files]


def declared_parameters(nb_path: Path) -> dict:
    """Names and default values assigned in the cell tagged ``parameters``."""
    nb = nbformat.read(nb_path, as_version=4)
    cells = [c for c in nb.cells if "parameters" in c.get("metadata", {}).get("tags", [])]
    if len(cells) != 1:
        raise BuildError(f"{nb_path}: expected exactly one cell tagged 'parameters', found {len(cells)}")
    out = {}
    for name, value, _ in parameter_assignments(cells[0].source):
        try:
            out[name] = ast.literal_eval(value)
        except ValueError:
            out[name] = None
    return out


def parameter_assignments(source: str) -> list[tuple[str, ast.expr, str | None]]:
    """``(name, value node, annotation or None)`` of each assignment in a parameters cell
    (``n_samples: int = 1000`` or ``n_samples = 1000``)."""
    out = []
    for node in ast.parse(source).body:
        if isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name) and node.value is not None:
            out.append((node.target.id, node.value, ast.unparse(node.annotation)))
        elif isinstance(node, ast.Assign):
            out += [(t.id, node.value, None) for t in node.targets if isinstance(t, ast.Name)]
    return out


def source_digest() -> str:
    """SHA-1 over every source the book is built from (library, chapters, profiles, configuration): a
    build records it, so that a stale build can be told from a current one."""
    import hashlib

    files = sorted([*ROOT.glob("cranelib/**/*.py"), *BOOK.glob("*.ipynb"), *BOOK.glob("*.md"), *BOOK.glob("*.bib"),
                    *PROFILES.glob("*.yaml"), *(BOOK / "_static").glob("*"), *(BOOK / "_templates").glob("*"), *(BOOK / "builder").glob("*.py"),
                    ROOT / "_config.yml", ROOT / "_toc.yml", BOOK / "build.py"])
    h = hashlib.sha1()
    for f in files:
        h.update(str(f.relative_to(ROOT)).encode() + b"\0" + f.read_bytes() + b"\0")
    return h.hexdigest()


# --------------------------------------------------------------------------------- parameters
class _UniqueKeyLoader(yaml.SafeLoader):
    """YAML's safe loader, refusing a key given twice in one mapping (plain YAML keeps the last value)."""

    def construct_mapping(self, node, deep=False):
        seen = {}
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)
            if key in seen:
                raise yaml.constructor.ConstructorError(
                    None, None, f"key {key!r} is given twice (lines {seen[key] + 1} and {key_node.start_mark.line + 1}); "
                    "give each parameter once", key_node.start_mark)
            seen[key] = key_node.start_mark.line
        return super().construct_mapping(node, deep=deep)


def load_yaml(path: Path, what: str) -> dict:
    if not path.is_file():
        raise BuildError(f"{what} file not found: {path}")
    try:
        data = yaml.load(path.read_text(), Loader=_UniqueKeyLoader) or {}
    except yaml.YAMLError as exc:
        raise BuildError(f"{what} file {path} is not valid YAML: {exc}") from None
    if not isinstance(data, dict):
        raise BuildError(f"{what} file {path} must hold a mapping of parameter names to values")
    return data


def profile_path(profile: str) -> Path:
    p = Path(profile)
    if p.suffix in (".yaml", ".yml") or p.is_file():
        return p.resolve()
    path = PROFILES / f"{profile}.yaml"
    if not path.is_file():
        names = sorted(q.stem for q in PROFILES.glob("*.yaml"))
        raise BuildError(f"unknown profile {profile!r}; available: {', '.join(names)} (or give a path to a YAML file)")
    return path


def chapter_parameters(chapters: dict[str, dict], layers: list[tuple[str, dict]]) -> dict[str, dict]:
    """Resolve the values each chapter gets from the profile and overlay layers.

    ``chapters``: ``{stem: declared defaults}``; ``layers``: ``[(label, mapping), ...]`` applied in order.
    Raises BuildError naming the file and key for unknown keys and bad values.
    """
    declared_any = {k for d in chapters.values() for k in d}
    out = {stem: {} for stem in chapters}
    for label, data in layers:
        for key, value in data.items():
            if key in chapters:  # a per-chapter section
                if not isinstance(value, dict):
                    raise BuildError(f"{label}: section {key!r} must be a mapping of parameter names to values")
                for k, v in value.items():
                    if k not in chapters[key]:
                        raise BuildError(f"{label}: chapter {key} has no parameter {k!r}; it accepts: "
                                         f"{', '.join(sorted(set(chapters[key]) - set(BUILDER_SET)))}")
                    out[key][k] = _checked(label, f"{key}.{k}", k, v)
                continue
            if key in BUILDER_SET:
                raise BuildError(f"{label}: {key!r} is set by the builder and cannot be given in a profile")
            if key not in declared_any:
                import difflib

                near = difflib.get_close_matches(key, sorted(declared_any | set(chapters)), n=1)
                hint = f" (did you mean {near[0]!r}?)" if near else ""
                raise BuildError(f"{label}: unknown parameter {key!r}{hint}; no chapter declares it. Known: "
                                 f"{', '.join(sorted(declared_any - set(BUILDER_SET)))}")
            v = _checked(label, key, key, value)
            for stem, decl in chapters.items():
                if key in decl:
                    out[stem][key] = v
    for stem, values in out.items():  # values checked together: the crane block with the chapter's dt
        try:
            check_values({**chapters[stem], **values})
        except ParameterError as exc:
            raise BuildError(f"{layers[-1][0]}: chapter {stem}: {exc}") from None
    return out


def resolve_profile(profile: str, declared: dict[str, dict], params_file: str | None = None):
    """``(profile path, {chapter: parameters})``: the values each chapter gets from ``profile`` (the pipeline sizes
    of ``cranelib.studies.reproduce.PROFILES`` overlaid with ``book/profiles/<name>.yaml``) and ``params_file``;
    ``declared``: ``{chapter: declared defaults}`` (:func:`declared_parameters`)."""
    ppath = profile_path(profile)
    layers = []
    if ppath.parent == PROFILES and ppath.stem in RUN_PROFILES:  # the pipeline sizes: one source
        declared_any = {k for d in declared.values() for k in d}
        layers.append((f"cranelib.studies.reproduce.PROFILES[{ppath.stem!r}]",
                       {k: v for k, v in RUN_PROFILES[ppath.stem].items() if k in declared_any}))
    layers.append((f"profile {ppath.name}", load_yaml(ppath, "profile")))
    if params_file:
        layers.append((f"params {params_file}", load_yaml(Path(params_file), "params")))
    return ppath, chapter_parameters(declared, layers)


def _checked(label, where, name, value):
    try:
        return validate(name, value)
    except ParameterError as exc:
        raise BuildError(f"{label}: {where}: {exc}") from None


# --------------------------------------------------------------------------------- MathJax
def find_mathjax() -> Path:
    env = os.environ.get("CRANELIB_MATHJAX_DIR")
    d = Path(env) if env else MATHJAX_DEFAULT
    if not (d / "MathJax.js").is_file() or not (d / "config" / "TeX-AMS_CHTML.js").is_file():
        raise BuildError(
            f"no local MathJax 2 found at {d} (MathJax.js and config/TeX-AMS_CHTML.js). The book "
            f"serves MathJax from a local copy so that it works offline. Install it with "
            f"`apt-get install libjs-mathjax` (Debian/Ubuntu), or point CRANELIB_MATHJAX_DIR at an unpacked "
            f"MathJax 2.7 folder."
        )
    return d


def copy_mathjax(src: Path, html: Path) -> Path:
    dst = html / "_static" / "mathjax"
    if dst.exists():
        shutil.rmtree(dst)
    ignore = shutil.ignore_patterns("unpacked", "test")  # the unminified duplicate and MathJax's own tests
    shutil.copytree(src, dst, ignore=ignore, symlinks=False)
    return dst


# --------------------------------------------------------------------------------- execution
def run_chapter(stem: str, params: dict, src_dir: Path, logs: Path, cwd: Path, live: bool) -> float:
    """Execute one chapter with papermill into the staging folder; return seconds; raise on failure."""
    nb_in = ROOT / f"{stem}.ipynb"
    nb_out = src_dir / f"{stem}.ipynb"
    nb_out.parent.mkdir(parents=True, exist_ok=True)
    pfile = logs / f"{Path(stem).name}.params.yaml"
    pfile.write_text(yaml.safe_dump(params, sort_keys=True))
    cmd = [sys.executable, "-m", "papermill", str(nb_in), str(nb_out), "-f", str(pfile), "-k", "python3",
           "--cwd", str(cwd), "--log-output", "--no-progress-bar"]
    log = logs / f"{Path(stem).name}.log"
    # one OpenBLAS thread: multithreaded BLAS inside a Jupyter kernel, next to numba's and torch's threads,
    # thrashes on a small machine (a 1501 x 1501 eigh went from 0.5 s to 7 s on 2 cores)
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""),
               MPLBACKEND="Agg", PYDEVD_DISABLE_FILE_VALIDATION="1", OPENBLAS_NUM_THREADS="1")
    t0 = time.perf_counter()
    with open(log, "w") as fh:
        # a session of its own: a terminal's Ctrl-C is the builder's to handle, which stops the chapter with all
        # its descendants at once (stop_chapters)
        proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, env=env, text=True, bufsize=1,
                                start_new_session=True)
        with _RUNNING_LOCK:
            RUNNING.add(proc)
        try:
            for line in proc.stdout:
                fh.write(line)
                if live:
                    sys.stdout.write(f"  {line}")
            rc = _wait_counting_cpu(proc, stem)
        finally:
            with _RUNNING_LOCK:
                RUNNING.discard(proc)
    secs = time.perf_counter() - t0
    if rc != 0:
        raise BuildError(f"chapter {stem} failed after {secs:.1f} s: {_failure_summary(log)}\n"
                         f"  full log: {log}\n  executed notebook (with the error): {nb_out}")
    return secs


#: The chapters' processes now running, each in a session of its own (see :func:`stop_chapters`).
RUNNING: set = set()
_RUNNING_LOCK = threading.Lock()


def stop_chapters() -> None:
    """Stop every running chapter at once: papermill and every process descended from it
    (the kernel runs in a session of its own, jupyter_client's choice, and would go only when its parent poll
    noticed, about a second later; then the processes the kernel started), by SIGKILL: a stopped run is thrown
    away, never stored in the cache, and what a chapter writes is written atomically, so nothing needs its
    goodbye."""
    import psutil

    with _RUNNING_LOCK:
        procs = [p for p in RUNNING if p.returncode is None]  # a reaped one's ids may be another's by now
    victims = []
    for proc in procs:  # all of them listed before any goes (an orphan is no longer papermill's descendant)
        try:
            top = psutil.Process(proc.pid)
            victims += [top, *top.children(recursive=True)]
        except psutil.Error:
            pass
    for v in victims:
        try:
            v.kill()
        except psutil.Error:  # gone already
            pass


#: CPU seconds (user, system) of each chapter executed in this process: papermill, its kernel and the processes
#: the kernel waited for (the replicates' workers, a Dask cluster), from ``os.wait4``; written to timings.json.
CPU_SECONDS: dict = {}


def wait_with_cpu(proc) -> tuple[int, dict | None]:
    """Wait for the child ``proc`` (a ``subprocess.Popen``): its exit code and its CPU seconds ``{"user",
    "system"}`` with those of the descendants it waited for (``os.wait4``; None if it was already reaped)."""
    try:
        _, status, ru = os.wait4(proc.pid, 0)
    except ChildProcessError:  # already reaped (not expected): no CPU record
        return proc.wait(), None
    proc.returncode = os.waitstatus_to_exitcode(status)
    return proc.returncode, {"user": ru.ru_utime, "system": ru.ru_stime}


def _wait_counting_cpu(proc, stem: str) -> int:
    """Wait for ``proc`` and record its CPU time (with its waited-for descendants) in :data:`CPU_SECONDS`."""
    rc, cpu = wait_with_cpu(proc)
    if cpu is not None:
        CPU_SECONDS[stem] = {k: round(v, 1) for k, v in cpu.items()}
    return rc


def _failure_summary(log: Path) -> str:
    text = log.read_text(errors="replace")
    m = re.findall(r"^(\w*(?:Error|Exception)): (.+)$", text, flags=re.M)
    if m:
        return f"{m[-1][0]}: {m[-1][1]}"
    return text.strip().splitlines()[-1] if text.strip() else "no output"


def finish_notebook(path: Path) -> None:
    """Hide papermill's injected-parameters cell in the rendered page; refuse error outputs."""
    nb = check_notebook(path)
    for cell in nb.cells:
        tags = cell.metadata.setdefault("tags", [])
        if "injected-parameters" in tags and "remove-cell" not in tags:
            tags.append("remove-cell")
    nbformat.write(nb, path)


def check_notebook(path: Path):
    """The executed notebook at ``path``; raise BuildError if a cell has an error output."""
    nb = nbformat.read(path, as_version=4)
    for cell in nb.cells:
        for out in cell.get("outputs", []):
            if out.get("output_type") == "error":
                raise BuildError(f"{path}: a cell raised {out.get('ename')}: {out.get('evalue')}")
    return nb


def expected_seconds(chapters: list[str], logs: Path) -> dict:
    """Each chapter's expected run time, s: its time in the last build that executed it (``logs/timings.json``),
    else :data:`EXPECTED_SECONDS`, else 0."""
    last = {}
    try:
        last = json.loads((logs / "timings.json").read_text()).get("chapters", {})
    except (OSError, ValueError, AttributeError):
        pass
    out = {}
    for c in chapters:
        t = last.get(c)
        out[c] = float(t) if isinstance(t, (int, float)) and t > 0 else EXPECTED_SECONDS.get(Path(c).name, 0.0)
    return out


def execute(chapters: list[str], params: dict[str, dict], src_dir: Path, logs: Path, cwd: Path, jobs: int,
            cache: BuildCache | None = None) -> dict:
    """Run the chapters, ``jobs`` at a time, respecting the producer -> consumer order; with a ``cache``, a
    chapter whose key matches a cached run is reused instead (its time is 0 in the returned timings)."""
    needs = {}
    for stem in chapters:
        needs[stem] = {s for k, prod in PRODUCERS.items() if k in params[stem]
                       for s in chapters if Path(s).name == prod and s != stem}
    timings, done, running, keys = {}, set(), {}, {}
    expected = expected_seconds(chapters, logs)
    # a chapter's rank: its own time plus the longest chain of chapters waiting for it (a producer of a long
    # consumer starts early); the ready ones start highest rank first (a stable sort: reading order on ties)
    rank = {}

    def chain(c):
        if c not in rank:
            rank[c] = expected[c] + max((chain(d) for d in chapters if c in needs[d]), default=0.0)
        return rank[c]

    todo = sorted(chapters, key=lambda c: -chain(c))
    live = jobs == 1
    try:
        from tqdm import tqdm

        bar = tqdm(total=len(chapters), desc="chapters", unit="ch", disable=live, file=sys.stdout)
    except ImportError:  # pragma: no cover
        bar = None

    def say(msg):
        if bar is not None and not live:
            bar.write(msg)
            bar.update(1)
        else:
            print(msg, flush=True)

    with ThreadPoolExecutor(max_workers=jobs) as pool:
        try:
            while todo or running:
                ready = [s for s in todo if needs[s] <= done]
                for stem in ready:  # reuse first: it frees the consumers early
                    if stem in keys:
                        continue
                    key, why = (None, "no cache") if cache is None else cache.reuse_or_key(stem, params[stem], src_dir)
                    if key is None and cache is not None:
                        todo.remove(stem)
                        done.add(stem)
                        timings[stem] = 0.0
                        say(f"  {stem}: {why}")
                        continue
                    keys[stem] = (key, why)
                if any(needs[s] <= done and s not in keys for s in todo):
                    continue  # a reuse made more chapters ready
                for stem in [s for s in todo if needs[s] <= done][: max(0, jobs - len(running))]:
                    todo.remove(stem)
                    if live:
                        print(f"[{len(done) + len(running) + 1}/{len(chapters)}] executing {stem} "
                              f"({keys[stem][1]})", flush=True)
                    running[pool.submit(run_chapter, stem, params[stem], src_dir, logs, cwd, live)] = stem
                if not running:
                    if not todo:
                        break
                    raise BuildError(f"cannot order the chapters (dependency cycle among {todo})")
                finished = ()
                while not finished:  # in short waits: a Ctrl-C reaches this thread within a tenth of a second
                    finished, _ = wait(running, timeout=0.1, return_when=FIRST_COMPLETED)
                for fut in finished:
                    stem = running.pop(fut)
                    timings[stem] = fut.result()  # re-raises BuildError
                    key, why = keys.pop(stem)
                    if cache is not None and key is not None:
                        check_notebook(src_dir / f"{stem}.ipynb")  # a run with an error output is never stored
                        cache.store(key, src_dir / f"{stem}.ipynb", params[stem], timings[stem])
                    done.add(stem)
                    cpu = CPU_SECONDS.get(stem)
                    used = f", CPU {cpu['user'] + cpu['system']:.0f} s" if cpu else ""
                    say(f"  {stem}: executed in {timings[stem]:.1f} s{used} ({why})")
        except KeyboardInterrupt:  # stop the running chapters now (the pool's exit would wait for them)
            stop_chapters()
            pool.shutdown(wait=True, cancel_futures=True)
            if bar is not None:
                bar.close()
            raise
    if bar is not None:
        bar.close()
    return timings


def render(src_dir: Path, out_root: Path, logs: Path) -> float:
    """Run Jupyter Book on the staged sources; warnings fail the build."""
    build = out_root / "_build"
    for d in (build / "html", build / ".doctrees", build / "jupyter_execute"):
        if d.exists():
            shutil.rmtree(d)
    jb = Path(sys.executable).with_name("jupyter-book")
    cmd = [str(jb) if jb.exists() else "jupyter-book", "build", str(src_dir), "--path-output", str(out_root),
           "--builder", "html", "--all", "-W", "--keep-going"]
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True, env=dict(os.environ, PYTHONPATH=str(ROOT)))
    log = re.sub(r"\x1b\[[0-9;]*m", "", proc.stdout + proc.stderr)  # no terminal colours in the logs
    (logs / "sphinx.log").write_text(log)
    warnings = [ln for ln in log.splitlines() if re.search(r"\b(WARNING|ERROR|CRITICAL)\b", ln)]
    (logs / "sphinx-warnings.log").write_text("\n".join(warnings) + ("\n" if warnings else ""))
    if proc.returncode != 0 or warnings:
        shown = "\n  ".join(warnings[:20]) or log.strip()[-2000:]
        raise BuildError(f"Jupyter Book/Sphinx reported {len(warnings)} warning(s) (exit {proc.returncode}); "
                         f"the book must build cleanly:\n  {shown}\n  full log: {logs / 'sphinx.log'}")
    return time.perf_counter() - t0


# --------------------------------------------------------------------------------- execution page
def _commit() -> str:
    try:
        head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True, text=True, timeout=10)
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=ROOT,
                               capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return "unknown (no git)"
    if head.returncode != 0:
        return "unknown (not a git checkout)"
    return head.stdout.strip() + (" with uncommitted changes" if dirty.stdout.strip() else "")


def write_execution_page(src_dir: Path, chapters: list[str], artifacts: Path, info: dict) -> Path:
    """``src/book/execution.md``: when, from which code, on which machine and software, each chapter's run
    time and status (from papermill's record in the executed notebook), and the downloads."""
    import datetime

    rows = []
    for c in chapters:
        nb_path = src_dir / f"{c}.ipynb"
        meta = nbformat.read(nb_path, as_version=4).metadata if nb_path.is_file() else {}
        pm = meta.get("papermill", {})
        status = ("failed" if pm.get("exception") else "ok") if pm else "not executed in this build"
        if meta.get("cranelib_cache", {}).get("reused") and status == "ok":
            status = f"ok (reused: run of {str(pm.get('start_time', ''))[:16].replace('T', ' ')} UTC, same key)"
        dur = f"{pm['duration']:.1f} s" if isinstance(pm.get("duration"), (int, float)) else "–"
        name = Path(c).name
        link = f"{{download}}`{name}.ipynb <{name}.ipynb>`" if nb_path.is_file() else "–"
        rows.append(f"| {name} | {status} | {dur} | {link} |")
    down = src_dir / "book" / "downloads"
    built = (info.get("chapters") or {}).values()
    samples = {(p["n_samples"], p["seed"]) for p in built if "n_samples" in p and "seed" in p}
    downloads = write_downloads(artifacts, down, samples=samples if built else None)
    notebooks = [src_dir / f"{c}.ipynb" for c in chapters if (src_dir / f"{c}.ipynb").is_file()]
    total, data = total_bytes(downloads, notebooks), total_bytes(downloads)
    if total > BUDGET_BYTES:
        print(f"book: warning: the downloads total {size_words(total)}, over the budget of {size_words(BUDGET_BYTES)}",
              flush=True)
    now = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    table = lambda pairs: "\n".join(f"| {k} | {v} |" for k, v in pairs)  # noqa: E731
    text = f"""# Execution and downloads

Every number in this book was computed by the build described here. Timings quoted in the chapters are
measured on this machine, in this build.

| build | |
|:--|:--|
| date | {now} |
| profile | `{info['profile']}`{' + `' + str(info['params_file']) + '`' if info.get('params_file') else ''} |
| cranelib commit | `{_commit()}` |
| source digest | `{info['source_digest'][:16]}` |

| machine | |
|:--|:--|
{table(machine_rows())}

| software | version |
|:--|:--|
{table(software_rows())}

## The chapters

| chapter | status | run time | executed notebook |
|:--|:--|--:|:--|
{chr(10).join(rows)}

## Downloads

The data this build produced, each file with what it holds. With the executed notebooks above, the downloads
of this site come to {size_words(total)} ({size_words(data)} of data, {size_words(total - data)} of notebooks).
A Monte Carlo batch with all four curves (deflection, velocity, acceleration, swing angle; float64) is not
offered: `python -m cranelib simulate --samples N --seed SEED --scheme SCHEME --out batch.npz` recomputes it.

{downloads_list(downloads)}
"""
    path = src_dir / "book" / "execution.md"
    path.write_text(text)
    return path


# --------------------------------------------------------------------------------- main
def check_only(only, chapters: list[str]) -> None:
    """Refuse an ``--only`` name that is no chapter (before anything runs), naming the chapters."""
    names = {Path(c).name for c in chapters}
    unknown = [o for o in only or [] if o not in names and o not in chapters]
    if unknown:
        import difflib

        near = difflib.get_close_matches(unknown[0], sorted(names), n=1)
        hint = f" (did you mean {near[0]!r}?)" if near else ""
        raise BuildError(f"--only {unknown[0]!r} is no chapter{hint}; allowed: {', '.join(sorted(names))}")


def build(profile: str, params_file: str | None = None, output: str | None = None, jobs: int = 2,
          only: list[str] | None = None, use_cache: bool = True) -> Path:
    t_start = time.perf_counter()
    out_root = Path(output).resolve() if output else ROOT
    chapters = toc_chapters(ROOT / "_toc.yml")
    check_only(only, chapters)
    mathjax = find_mathjax()
    missing = [c for c in toc_pages(ROOT / "_toc.yml") if c not in GENERATED and not (ROOT / f"{c}.ipynb").is_file()
               and not (ROOT / f"{c}.md").is_file()]
    if missing:
        raise BuildError(f"_toc.yml names chapters that do not exist: {missing}")
    declared = {Path(c).name: declared_parameters(ROOT / f"{c}.ipynb") for c in chapters}
    ppath, per_name = resolve_profile(profile, declared, params_file)

    build_dir = out_root / "_build"
    src_dir, artifacts, logs = build_dir / "src", build_dir / "artifacts", build_dir / "logs"
    # executed notebooks and logs are per build (kept for the chapters not rerun under --only); artifacts
    # are never deleted up front: each is replaced atomically once its successor exists, and a cached one
    # (the Monte Carlo data keyed by its settings, the surrogate keyed in surrogate.npz.json) is reused
    # by the chapters when its settings match the current ones
    for d in (src_dir, logs):
        if d.exists() and not only:
            shutil.rmtree(d)
        d.mkdir(parents=True, exist_ok=True)
    artifacts.mkdir(parents=True, exist_ok=True)
    kept = sorted(f.name for f in artifacts.iterdir() if f.is_file() and not f.name.startswith("."))
    if kept:
        print(f"book: earlier artifacts kept (reused where their settings match, else rebuilt): {', '.join(kept)}",
              flush=True)
    pname = ppath.stem
    params = {}
    for c in chapters:
        name = Path(c).name
        p = dict(per_name[name])
        auto = {"artifacts_dir": str(artifacts), "surrogate_path": str(artifacts / "surrogate.npz"),
                "results_path": str(artifacts / "results.json"), "profile": pname}
        for k, v in auto.items():
            if k in declared[name]:
                p[k] = v
        params[c] = p
    record = {"profile": pname, "profile_file": str(ppath), "params_file": params_file,
              "source_digest": source_digest(), "chapters": {Path(c).name: params[c] for c in chapters}}
    write_json_atomic(artifacts / "build.json", record, overwrite=True)
    cache = BuildCache(build_dir / "cache", repo=ROOT, build_dir=build_dir, artifacts=artifacts, record=record,
                       producers=PRODUCERS, artifact_files=ARTIFACT_FILES, reuse=use_cache)
    cache.store_.remove_stale()
    for f in ("_config.yml", "_toc.yml"):
        shutil.copy2(ROOT / f, src_dir / f)
    # _static: style sheets and scripts (Jupyter Book adds every .css in the source's _static); _templates: the
    # theme components the book overrides (templates_path in _config.yml). Kept by an --only build.
    for folder in ("_static", "_templates"):
        if (BOOK / folder).is_dir():
            shutil.copytree(BOOK / folder, src_dir / folder, dirs_exist_ok=True)
    for f in BOOK.iterdir():  # static assets of the chapters (images, bibliography), not the sources
        if f.is_file() and f.suffix not in (".ipynb", ".py") and f.name != "README.md":
            (src_dir / "book").mkdir(exist_ok=True)
            shutil.copy2(f, src_dir / "book" / f.name)
    run = [c for c in chapters if not only or Path(c).name in only or c in only]
    print(f"book: profile {pname}" + (f" + {params_file}" if params_file else "") +
          f", {len(run)} chapter(s), output {build_dir}", flush=True)
    if any(crane_note(params[c].get("crane")) for c in chapters):  # another crane: say where it does not reach
        print(f"book: the crane block reaches every chapter but {', '.join(n for n, d in declared.items() if 'crane' not in d)}"
              " (the paper's crane)", flush=True)
    CPU_SECONDS.clear()  # this build's chapters only (a reused chapter has no CPU record)
    timings = execute(run, params, src_dir, logs, artifacts, jobs,
                      cache=cache)
    for c in run:
        finish_notebook(src_dir / f"{c}.ipynb")
    write_execution_page(src_dir, chapters, artifacts, {"profile": pname, "params_file": params_file,
                                                        "source_digest": source_digest(), "chapters": record["chapters"]})
    write_get_code_page(src_dir, chapters, ROOT / "_config.yml", pname, params_file,
                        [n for n, d in declared.items() if "crane" in d])
    write_learned_page(src_dir, pname)
    if only and len(run) < len(chapters):
        print("book: --only given; skipping the HTML build", flush=True)
        return build_dir
    t_html = render(src_dir, out_root, logs)
    copy_mathjax(mathjax, build_dir / "html")
    total = time.perf_counter() - t_start
    write_json_atomic(logs / "timings.json", {"chapters": timings, "html": t_html, "total": total,
                                             "cpu": {c: CPU_SECONDS[c] for c in run if c in CPU_SECONDS}},
                      overwrite=True)
    n_reused = sum(1 for c in run if timings.get(c) == 0.0)
    print(f"book: executed {len(run) - n_reused} chapters in {sum(timings.values()):.1f} s, reused {n_reused} from "
          f"{build_dir / 'cache'}, HTML in {t_html:.1f} s, "
          f"total {total:.1f} s\nbook: open {build_dir / 'html' / 'index.html'}", flush=True)
    return build_dir


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[1], formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--profile", default="paper", help="profile name in book/profiles (paper, quick) or a YAML path")
    ap.add_argument("--params", default=None, help="YAML file overlaid on the profile")
    ap.add_argument("--output", default=None, help="folder that receives _build/ (default: the repository root)")
    ap.add_argument("--jobs", type=int, default=int(os.environ.get("BOOK_JOBS", "2")),
                    help="chapters executed at once (default 2, or $BOOK_JOBS); with 1 every chapter's output, "
                         "progress bars included, is streamed to the terminal, otherwise it goes to _build/logs")
    ap.add_argument("--only", nargs="+", default=None, help="execute only these chapters (no HTML)")
    ap.add_argument("--no-cache", action="store_true",
                    help="execute every chapter even where its cached run matches (the cache is refreshed)")
    a = ap.parse_args(argv)
    if a.params == "":
        a.params = None

    def terminated(signum, frame):  # a kill of the builder alone: the chapters (their own groups) stop with it
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, terminated)
    try:
        build(a.profile, a.params, a.output, max(1, a.jobs), a.only, use_cache=not a.no_cache)
    except BuildError as exc:
        print(f"book: error: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("book: interrupted; the running chapters were stopped, the finished ones are kept in the build cache "
              "(the same command reuses them), the HTML was not built", file=sys.stderr)
        return 130
    return 0


if __name__ == "__main__":
    sys.exit(main())
