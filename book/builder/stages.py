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
    chapters it reads (:mod:`builder.key`, :mod:`builder.cache`). Otherwise the executed notebook of ``cache/`` is
    reused, with the current markdown spliced in (a prose edit executes nothing), once it and the artifacts it
    restores match the digests its entry recorded (a damaged entry is named, dropped and executed again). The
    build prints one line per chapter: ``executed (why)`` or ``reused``. ``--no-cache`` executes every chapter
    (and refreshes the cache).

Ctrl-C
    A Ctrl-C (or a SIGTERM) stops the running chapters at once, with every process of their sessions, starts no
    other, lets a finished chapter's store complete, prints one line and exits with 130 (:mod:`builder.schedule`).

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
import os
import shutil
import signal
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from cranelib._common.io import write_json_atomic
from cranelib.book.params import crane_note

from .cache import BuildCache
from .chapter import CPU_SECONDS, finish_notebook
from .errors import BuildError
from .learned import write_learned_page
from .pages import write_execution_page, write_get_code_page
from .profiles import builder_values, resolve_profile
from .render import copy_mathjax, find_mathjax, render
from .schedule import ARTIFACT_FILES, PRODUCERS, execute
from .sources import BOOK, ROOT, check_only, declared_parameters, missing_chapters, source_digest, toc_chapters

#: What main() prints on a Ctrl-C (or a SIGTERM) before it exits with 130.
INTERRUPTED = ("book: interrupted; the running chapters were stopped, the finished ones are kept in the build cache "
               "(the same command reuses them), the HTML was not built")


@dataclass
class Plan:
    """What one build does, settled before anything runs (:func:`plan`)."""

    chapters: list[str]          # every executed chapter of _toc.yml, in reading order
    run: list[str]               # those this build executes (all, or --only)
    declared: dict               # {chapter name: its declared parameters}
    params: dict                 # {chapter: its resolved parameters}
    profile: str                 # the profile's name
    profile_file: Path
    params_file: str | None
    out_root: Path               # the folder receiving _build/
    mathjax: Path

    @property
    def build_dir(self) -> Path:
        return self.out_root / "_build"

    @property
    def src_dir(self) -> Path:
        return self.build_dir / "src"

    @property
    def artifacts(self) -> Path:
        return self.build_dir / "artifacts"

    @property
    def logs(self) -> Path:
        return self.build_dir / "logs"

    def record(self) -> dict:
        """The build record (``artifacts/build.json``): the profile and every chapter's parameters."""
        return {"profile": self.profile, "profile_file": str(self.profile_file), "params_file": self.params_file,
                "source_digest": source_digest(), "chapters": {Path(c).name: self.params[c] for c in self.chapters}}


# ------------------------------------------------------------------------------------------- the stages
def plan(profile: str, params_file: str | None, output: str | None, only: list[str] | None) -> Plan:
    """Stage 1: the chapters, their parameters and the tools, checked before anything runs (BuildError)."""
    out_root = Path(output).resolve() if output else ROOT
    chapters = toc_chapters(ROOT / "_toc.yml")
    check_only(only, chapters)
    mathjax = find_mathjax()
    missing = missing_chapters(ROOT / "_toc.yml")
    if missing:
        raise BuildError(f"_toc.yml names chapters that do not exist: {missing}")
    declared = {Path(c).name: declared_parameters(ROOT / f"{c}.ipynb") for c in chapters}
    ppath, per_name = resolve_profile(profile, declared, params_file)
    params = builder_values(declared, per_name, chapters, out_root / "_build" / "artifacts", ppath.stem)
    run = [c for c in chapters if not only or Path(c).name in only or c in only]
    return Plan(chapters, run, declared, params, ppath.stem, ppath, params_file, out_root, mathjax)


def stage(p: Plan, only: bool, use_cache: bool) -> BuildCache:
    """Stage 2: the build folders, the build record, the cache, and the sources Jupyter Book renders besides
    the executed chapters (configuration, style, templates, static assets)."""
    # executed notebooks and logs are per build (kept for the chapters not rerun under --only); artifacts
    # are never deleted up front: each is replaced atomically once its successor exists, and a cached one
    # (the Monte Carlo data keyed by its settings, the surrogate keyed in surrogate.npz.json) is reused
    # by the chapters when its settings match the current ones
    for d in (p.src_dir, p.logs):
        if d.exists() and not only:
            shutil.rmtree(d)
        d.mkdir(parents=True, exist_ok=True)
    p.artifacts.mkdir(parents=True, exist_ok=True)
    kept = sorted(f.name for f in p.artifacts.iterdir() if f.is_file() and not f.name.startswith("."))
    if kept:
        print(f"book: earlier artifacts kept (reused where their settings match, else rebuilt): {', '.join(kept)}",
              flush=True)
    record = p.record()
    write_json_atomic(p.artifacts / "build.json", record, overwrite=True)
    cache = BuildCache(p.build_dir / "cache", repo=ROOT, build_dir=p.build_dir, artifacts=p.artifacts, record=record,
                       producers=PRODUCERS, artifact_files=ARTIFACT_FILES, reuse=use_cache)
    cache.store_.remove_stale()
    for f in ("_config.yml", "_toc.yml"):
        shutil.copy2(ROOT / f, p.src_dir / f)
    # _static: style sheets and scripts (Jupyter Book adds every .css in the source's _static); _templates: the
    # theme components the book overrides (templates_path in _config.yml). Kept by an --only build.
    for folder in ("_static", "_templates"):
        if (BOOK / folder).is_dir():
            shutil.copytree(BOOK / folder, p.src_dir / folder, dirs_exist_ok=True)
    for f in BOOK.iterdir():  # static assets of the chapters (images, bibliography), not the sources
        if f.is_file() and f.suffix not in (".ipynb", ".py") and f.name != "README.md":
            (p.src_dir / "book").mkdir(exist_ok=True)
            shutil.copy2(f, p.src_dir / "book" / f.name)
    return cache


def run_chapters(p: Plan, cache: BuildCache, jobs: int) -> dict:
    """Stage 3: execute (or reuse) the chapters; their timings (0 for a reused one)."""
    print(f"book: profile {p.profile}" + (f" + {p.params_file}" if p.params_file else "") +
          f", {len(p.run)} chapter(s), output {p.build_dir}", flush=True)
    if any(crane_note(p.params[c].get("crane")) for c in p.chapters):  # another crane: where it does not reach
        print(f"book: the crane block reaches every chapter but "
              f"{', '.join(n for n, d in p.declared.items() if 'crane' not in d)} (the paper's crane)", flush=True)
    CPU_SECONDS.clear()  # this build's chapters only (a reused chapter has no CPU record)
    timings = execute(p.run, p.params, p.src_dir, p.logs, p.artifacts, jobs, cache=cache)
    for c in p.run:
        finish_notebook(p.src_dir / f"{c}.ipynb")
    return timings


def write_pages(p: Plan) -> None:
    """Stage 4: the pages the builder writes from the build's record (execution and downloads, get the code,
    what we learned)."""
    write_execution_page(p.src_dir, p.chapters, p.artifacts, {
        "profile": p.profile, "params_file": p.params_file, "source_digest": source_digest(),
        "chapters": {Path(c).name: p.params[c] for c in p.chapters}})
    write_get_code_page(p.src_dir, p.chapters, ROOT / "_config.yml", p.profile, p.params_file,
                        [n for n, d in p.declared.items() if "crane" in d])
    write_learned_page(p.src_dir, p.profile)


def render_html(p: Plan) -> float:
    """Stage 5: the HTML (Jupyter Book) with the local MathJax; seconds."""
    t_html = render(p.src_dir, p.out_root, p.logs)
    copy_mathjax(p.mathjax, p.build_dir / "html")
    return t_html


def report(p: Plan, timings: dict, t_html: float, total: float) -> None:
    """Stage 6: ``logs/timings.json`` and the closing lines."""
    write_json_atomic(p.logs / "timings.json", {"chapters": timings, "html": t_html, "total": total,
                                               "cpu": {c: CPU_SECONDS[c] for c in p.run if c in CPU_SECONDS}},
                      overwrite=True)
    n_reused = sum(1 for c in p.run if timings.get(c) == 0.0)
    print(f"book: executed {len(p.run) - n_reused} chapters in {sum(timings.values()):.1f} s, reused {n_reused} "
          f"from {p.build_dir / 'cache'}, HTML in {t_html:.1f} s, total {total:.1f} s\n"
          f"book: open {p.build_dir / 'html' / 'index.html'}", flush=True)


def build(profile: str, params_file: str | None = None, output: str | None = None, jobs: int = 2,
          only: list[str] | None = None, use_cache: bool = True) -> Path:
    """Build the book (the stages above, in order); returns the ``_build`` folder."""
    t_start = time.perf_counter()
    p = plan(profile, params_file, output, only)
    cache = stage(p, bool(only), use_cache)
    timings = run_chapters(p, cache, jobs)
    write_pages(p)
    if only and len(p.run) < len(p.chapters):
        print("book: --only given; skipping the HTML build", flush=True)
        return p.build_dir
    t_html = render_html(p)
    report(p, timings, t_html, time.perf_counter() - t_start)
    return p.build_dir


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter)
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

    return reporting(lambda: build(a.profile, a.params, a.output, max(1, a.jobs), a.only, use_cache=not a.no_cache))


def reporting(run) -> int:
    """Call ``run()`` and turn its end into the exit status: 0; 1 after a BuildError (its message printed); 130
    after a Ctrl-C or a SIGTERM (:data:`INTERRUPTED` printed)."""
    def terminated(signum, frame):  # a kill of the builder alone: the chapters (their own sessions) stop with it
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, terminated)
    try:
        run()
    except BuildError as exc:
        print(f"book: error: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(INTERRUPTED, file=sys.stderr)
        return 130
    return 0


def leave(status: int) -> None:
    """Exit with ``status``; after a Ctrl-C (130) or a failure (1) at once, without the interpreter's teardown of
    the modules loaded (a second with numba's on a busy machine): every chapter is stopped and every file
    written atomically, so nothing is left to finish, and the terminal is given back now."""
    if status in (1, 130):
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(status)
    sys.exit(status)


if __name__ == "__main__":
    leave(main())
