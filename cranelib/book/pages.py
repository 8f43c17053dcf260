"""Pages the book builder writes itself from the build's own record (besides the execution page of
``book/build.py``): "Get the code" (``book/get_code.md``), with the repository named in ``_config.yml`` and
each chapter's run time in this build beside the command that reruns it.
"""

from __future__ import annotations

from pathlib import Path

from .glue import table

__all__ = ["duration", "chapter_durations", "repository_url", "get_code_page", "write_get_code_page"]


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
    """``repository.url`` of the Jupyter Book configuration ``config_path`` (``""`` when unset)."""
    import yaml

    cfg = yaml.safe_load(Path(config_path).read_text()) or {}
    url = (cfg.get("repository") or {}).get("url") or ""
    return str(url).strip()


def get_code_page(url: str, durations: dict, profile: str, params_file: str | None = None) -> str:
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
    """
    if url:
        where = f"The code lives at <{url}> (the `repository.url` of the book's `_config.yml`):"
        clone = f"git clone {url} cranelib"
    else:
        where = ("This copy of the book names no repository: `repository.url` in its `_config.yml` is empty. Clone "
                 "the repository you received the book from:")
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
"""


def write_get_code_page(src_dir, chapters, config_path, profile: str, params_file: str | None = None) -> Path:
    """Write ``<src_dir>/book/get_code.md`` (:func:`get_code_page`) and return its path."""
    text = get_code_page(repository_url(config_path), chapter_durations(src_dir, chapters), profile, params_file)
    path = Path(src_dir) / "book" / "get_code.md"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path
