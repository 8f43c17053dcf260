"""Pages the book builder writes itself from the build's own record: "Execution and downloads"
(``book/execution.md``: when, from which code, on which machine, each chapter's run time and status, the
downloads) and "Get the code" (``book/get_code.md``), with the repository named in ``_config.yml`` and each
chapter's run time in this build beside the command that reruns it.
"""

from __future__ import annotations

import datetime
import os
import subprocess
import sys
from pathlib import Path

import nbformat

from cranelib.book.glue import table

from .citing import HOW_TO_SET, resolve_repository, write_citing
from .downloads import BUDGET_BYTES, downloads_list, size_words, total_bytes, write_downloads
from .sources import ROOT

__all__ = ["write_execution_page", "software_rows", "machine_rows", "duration", "chapter_durations", "repository_url", "get_code_page",
           "write_get_code_page", "example_section", "EXAMPLE", "timings_note", "checksum_rows", "sha256"]


def software_rows() -> list[tuple[str, str]]:
    """``(name, version)`` of Python and the packages the book is built with (the execution page)."""
    from importlib import metadata

    names = ["numpy", "scipy", "numba", "torch", "matplotlib", "sympy", "scikit-learn", "SALib", "openturns",
             "chaospy", "dask", "distributed", "zarr", "papermill", "jupyter-book", "sphinx", "myst-nb"]
    out = [("Python", sys.version.split()[0])]
    for n in names:
        try:
            out.append((n, metadata.version(n)))
        except metadata.PackageNotFoundError:
            out.append((n, "not installed"))
    return out


def machine_rows() -> list[tuple[str, str]]:
    """``(what, value)`` of the machine: CPU, cores, memory, system (the execution page)."""
    import platform

    cpu = platform.processor() or "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    mem = "unknown"
    try:
        kb = next(int(ln.split()[1]) for ln in Path("/proc/meminfo").read_text().splitlines() if ln.startswith("MemTotal"))
        mem = f"{kb / 2**20:.1f} GiB"
    except (OSError, StopIteration):
        pass
    return [("CPU", cpu), ("cores", str(os.cpu_count())), ("memory", mem), ("system", platform.platform())]


def duration(seconds: float) -> str:
    """A run time in words: ``"8.2 s"``, ``"42 s"``, ``"14 min"``, ``"1 h 05 min"``."""
    s = float(seconds)
    if s < 100:
        return f"{s:.1f} s" if s < 10 else f"{s:.0f} s"
    m = round(s / 60)
    return f"{m} min" if m < 60 else f"{m // 60} h {m % 60:02d} min"


def chapter_durations(src_dir, chapters) -> dict:
    """``{chapter name: seconds or None}`` from papermill's record in each executed notebook of ``src_dir``."""
    import nbformat

    out = {}
    for c in chapters:
        path = Path(src_dir) / f"{c}.ipynb"
        pm = nbformat.read(path, as_version=4).metadata.get("papermill", {}) if path.is_file() else {}
        d = pm.get("duration")
        out[Path(c).name] = float(d) if isinstance(d, (int, float)) and not pm.get("exception") else None
    return out


def repository_url(config_path) -> str:
    """``repository.url`` of the Jupyter Book configuration ``config_path`` (``""`` when unset; the build's URL, with
    the build parameter and the git remote, is :func:`builder.citing.resolve_repository`)."""
    import yaml

    cfg = yaml.safe_load(Path(config_path).read_text()) or {}
    url = (cfg.get("repository") or {}).get("url") or ""
    return str(url).strip()


#: The worked example of the page: a parameters file of the repository (path relative to its root).
EXAMPLE = "book/examples/fast-trolley.yaml"


def example_section(text: str, reached: list[str] | None = None, others: list[str] | None = None) -> str:
    """The page's worked example: the crane block ``text`` (the file :data:`EXAMPLE`), the command that builds the
    book for it, and what changes; ``reached``: the chapters that take the crane block, ``others`` those that do not."""
    chapters = f" ({', '.join(f'`{c}`' for c in reached)})" if reached else ""
    rest = f" ({', '.join(f'`{c}`' for c in others)})" if others else ""
    return f"""## A worked example: your own crane

Every physical input of the crane is a book parameter: the `crane:` block of a parameters file (span `L`, trolley
speed `v`, the means of `EI`, `m_b`, `m_c`, `m_p`, `l`, their relative scatter `sigma`, the payload's initial swing
`theta0` and `dtheta0`; `book/profiles/paper.yaml` lists the paper's values). `{EXAMPLE}` runs the trolley at
1.5 m/s instead of the paper's 0.4 m/s:

```yaml
{text.strip()}
```

```bash
make book PARAMS={EXAMPLE}                  # the paper's sizes
make book PROFILE=quick PARAMS={EXAMPLE}    # the small sizes
```

The block goes to every chapter that declares a `crane` parameter{chapters}; the others{rest} use the paper's crane. It
is checked before anything runs, like every parameter: an unknown key or a bad value stops the build with one line
naming it, and so does a speed whose crossing `L/v` is no whole number of time steps `dt` (at 1.5 m/s, 4 s = 400
steps of 0.01 s). Each chapter built for another crane opens with a note naming the inputs that differ, and its
comparisons with the paper's numbers, the scorecard's included, become context instead of claims. The
executed-notebook cache is keyed on the block: a chapter executed for one crane is never reused for another.
"""


def get_code_page(url: str, durations: dict, profile: str, params_file: str | None = None,
                  example: str = "") -> str:
    """The MyST text of the "Get the code" page.

    Parameters
    ----------
    url : str
        The repository (``_config.yml``'s ``repository.url``); empty: the page says it is not set.
    durations : dict
        ``{chapter name: seconds or None}`` of this build (:func:`chapter_durations`).
    profile : str
        The build's profile; the times are that profile's.
    params_file : str, optional
        The overlay the build was given (``--params``), if any.
    example : str, optional
        The worked example's section (:func:`example_section`); empty: none.
    """
    if url:
        where = f"The code lives at <{url}> (the repository URL of this build):"
        clone = f"git clone {url} cranelib"
    else:
        where = (f"This copy of the book names no repository (to name one, {HOW_TO_SET}). Clone the repository you "
                 "received the book from:")
        clone = "git clone <repository URL> cranelib"
    overlay = f" --params {params_file}" if params_file else ""
    rows, total = [], 0.0
    for name, secs in durations.items():
        total += secs or 0.0
        rows.append([f"`{name}`", duration(secs) if secs is not None else "not run in this build",
                     f"`python book/build.py --profile {profile}{overlay} --only {name}`"])
    times = table(["chapter", f"time ({profile})", "rerun it"], rows, ["l", "r", "l"])
    which = ("These are the paper profile's times, the book as published." if profile == "paper" else
             f"These are the `{profile}` profile's times; `make book` (the paper profile) records its own on "
             "this page.")
    if params_file:
        which += f" This copy was built with `--params {params_file}`, and so are the commands below."
    return f"""# Get the code

{where}

```bash
{clone}
cd cranelib
make book    # the book, in _build/html
make test    # the test suite
```

These are the two commands of the repository's `README.md`: the first creates `.venv`, installs the pinned
environment, executes every chapter and builds the HTML; the second runs the whole test suite in the same
environment. Both need Python 3.11 and the package index.
Everything Python is pinned in `environment/requirements.txt` (installed into `.venv`, with the library
itself from `pyproject.toml`); `environment/system-deps.sh` installs the few Debian packages the book needs
(a local MathJax, and headless Chromium for the tests). `make book PROFILE=quick` is the small, fast build;
`make book PARAMS=my.yaml` overlays your own values (keys as in `book/profiles/paper.yaml`).

## Each chapter: its time and how to rerun it

The time each chapter took in the build of this copy, as the [execution page](execution.md) records it,
beside the command that executes that chapter again inside the build (`--only`: the chapter alone, reusing
the files the other chapters left in `_build/artifacts`; no HTML). {which}

{times}

In all, {duration(total)} of execution in this build, chapters running two at a time (`--jobs`). A chapter
also runs on its own, with the parameters the builder gave it:

```bash
papermill book/<chapter>.ipynb out.ipynb -f _build/logs/<chapter>.params.yaml -k python3
papermill --help-notebook book/<chapter>.ipynb     # its parameters, their types and defaults
```

{example}"""


def write_get_code_page(src_dir, chapters, config_path, profile: str, params_file: str | None = None,
                        reached: list[str] | None = None) -> Path:
    """Write ``<src_dir>/book/get_code.md`` (:func:`get_code_page`, with the worked example :data:`EXAMPLE` of the
    repository beside ``config_path``; ``reached``: the chapters taking a crane block) and return its path."""
    example = Path(config_path).parent / EXAMPLE
    names = [Path(c).name for c in chapters]
    others = [n for n in names if reached is not None and n not in reached]
    section = example_section(example.read_text(), reached, others) if example.is_file() else ""
    url = write_citing(src_dir, Path(config_path).parent, _commit())   # cite page, CITATION.cff, footer; says once if none
    text = get_code_page(url, chapter_durations(src_dir, chapters), profile, params_file, section)
    path = Path(src_dir) / "book" / "get_code.md"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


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


def timings_note(n_reused: int, n_chapters: int) -> str:
    """Where the chapters' timings come from: this build, or, for chapters reused from the cache, the earlier run
    named in their status (the same code, parameters and environment, hence the same key)."""
    if n_reused <= 0:
        return "Timings quoted in the chapters were measured on this machine, in this build."
    which = "every chapter" if n_reused >= n_chapters else f"{n_reused} of the {n_chapters} chapters"
    return (f"This build reused {which} from its cache: the numbers and timings of a reused chapter are those of the "
            "earlier run its status names (the same code, parameters and environment), measured then, not in this "
            "build; the others were executed, and timed, in this build.")


def sha256(path) -> str:
    """The SHA-256 of a file, hex."""
    import hashlib

    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def checksum_rows(paths) -> list[tuple[str, str]]:
    """``(file name, SHA-256)`` of each existing file of ``paths``, in order."""
    return [(Path(x).name, sha256(x)) for x in paths if Path(x).is_file()]


def write_execution_page(src_dir: Path, chapters: list[str], artifacts: Path, info: dict) -> Path:
    """``src/book/execution.md``: when, from which code, on which machine and software, each chapter's run
    time and status (from papermill's record in the executed notebook), and the downloads."""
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
    sums = checksum_rows([down / d.name for d in downloads] + notebooks)
    (down / "SHA256SUMS").write_text("".join(f"{h}  {n}\n" for n, h in sums))
    n_reused = sum(1 for r in rows if "(reused:" in r)
    now = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    table = lambda pairs: "\n".join(f"| {k} | {v} |" for k, v in pairs)  # noqa: E731
    text = f"""# Execution and downloads

Every number in this book was computed by the build described here. {timings_note(n_reused, len(rows))}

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

### Checksums

The SHA-256 of every download and executed notebook of this build (also as {{download}}`SHA256SUMS
<downloads/SHA256SUMS>`, for `sha256sum -c SHA256SUMS` in the folder of the files):

| file | SHA-256 |
|:--|:--|
{chr(10).join(f"| `{n}` | `{h}` |" for n, h in sums)}
"""
    path = src_dir / "book" / "execution.md"
    path.write_text(text)
    return path
