"""The repository URL as a build setting, and the citation pages and files that use it.

Where the URL comes from, first found wins: the build parameter ``$CRANELIB_REPOSITORY_URL`` (an environment
variable: ``CRANELIB_REPOSITORY_URL=https://host/owner/cranelib make book``), then
``repository.url`` of ``_config.yml``, then the ``origin`` remote of the git checkout (an ``https://``, ``ssh://`` or
``git@host:owner/name`` address, written as ``https://host/owner/name``; a local path is no URL). With none, the
build says so once and the pages show how to set it.

The build fills in (:func:`write_citing`): ``book/cite.md`` of the staged sources (the page's ``{{repository}}``,
``{{commit}}``, ``{{authors}}`` and ``{{bibtex}}``), a ``CITATION.cff`` among the downloads with ``repository-code``
and the commit, and the footer's link (``html_context.cranelib_repository`` of the staged ``_config.yml``). The
authors come from one file, the repository's ``CITATION.cff``.
"""

from __future__ import annotations

import os
import re
import subprocess
from pathlib import Path

import yaml

__all__ = ["ENV", "HOW_TO_SET", "resolve_repository", "remote_url", "authors", "bibtex_entry", "write_citing"]

#: The build parameter that names the repository.
ENV = "CRANELIB_REPOSITORY_URL"
#: How to set it, in the words the pages and the build's message use.
HOW_TO_SET = (f"set `repository.url` in `_config.yml`, or set the environment variable `{ENV}` to the URL when "
              "running `make book`; by default the build reads the `origin` remote of its git checkout")


def remote_url(text: str) -> str:
    """A git remote as a browsable ``https://`` address: ``git@github.com:o/r.git`` -> ``https://github.com/o/r``;
    ``""`` for what is not a network address (a local path)."""
    t = text.strip()
    m = re.match(r"^(?:ssh://)?git@([^:/]+)[:/](.+?)(?:\.git)?/?$", t)
    if m:
        return f"https://{m.group(1)}/{m.group(2)}"
    m = re.match(r"^(https?)://(?:[^@/]+@)?(.+?)(?:\.git)?/?$", t)   # credentials in the address are dropped
    return f"{m.group(1)}://{m.group(2)}" if m else ""


def _git_remote(root: Path) -> str:
    try:
        r = subprocess.run(["git", "config", "--get", "remote.origin.url"], cwd=root, capture_output=True, text=True,
                           timeout=10)
    except (OSError, subprocess.SubprocessError):
        return ""
    return remote_url(r.stdout) if r.returncode == 0 else ""


def resolve_repository(config_path, root=None, env=None) -> tuple[str, str]:
    """``(url, where it came from)``: ``"the build parameter $CRANELIB_REPOSITORY_URL"``, ``"_config.yml"``, ``"the
    git remote origin"``, or ``("", "")`` when none names one."""
    env = os.environ if env is None else env
    if str(env.get(ENV, "")).strip():
        return str(env[ENV]).strip(), f"the build parameter ${ENV}"
    cfg = yaml.safe_load(Path(config_path).read_text()) or {}
    url = str((cfg.get("repository") or {}).get("url") or "").strip()
    if url:
        return url, "_config.yml"
    url = _git_remote(Path(root) if root else Path(config_path).parent)
    return (url, "the git remote origin") if url else ("", "")


def authors(cff_path) -> list[dict]:
    """The authors of ``CITATION.cff`` (each a ``name`` or ``given-names``/``family-names`` mapping)."""
    cff = yaml.safe_load(Path(cff_path).read_text()) or {}
    out = cff.get("authors") or []
    if not out:
        raise ValueError(f"{cff_path} lists no authors; allowed: at least one (CITATION.cff's `authors`)")
    return out


def _bib_name(a: dict) -> str:
    if a.get("family-names"):
        return f"{a['family-names']}, {a.get('given-names', '')}".strip().rstrip(",")
    return "{" + str(a["name"]) + "}"   # an entity: braced, so that BibTeX does not split it


def _plain_name(a: dict) -> str:
    return " ".join(x for x in (a.get("given-names"), a.get("family-names")) if x) or str(a.get("name", ""))


def bibtex_entry(key: str, names: list[dict], title: str, year: int, version: str, url: str, commit: str) -> str:
    """A ``@misc`` entry that classic BibTeX styles (plain, unsrt, alpha) render: ``author``, ``title``,
    ``howpublished`` (the repository, or the book when none is set), ``year``, ``note`` (version and commit) and
    ``url`` (read by url-aware styles; the others ignore it)."""
    fields = [("author", " and ".join(_bib_name(a) for a in names)), ("title", title)]
    fields.append(("howpublished", f"\\url{{{url}}}" if url else "Executable Jupyter Book and Python library"))
    fields += [("year", str(year)), ("note", f"Version {version}, commit {commit}")]
    if url:
        fields.append(("url", url))
    width = max(len(k) for k, _ in fields)
    body = ",\n".join(f"  {k:<{width}} = {{{v}}}" for k, v in fields)
    return f"@misc{{{key},\n{body}\n}}"


def _short_commit(commit: str) -> str:
    m = re.match(r"^([0-9a-f]{40})(.*)$", commit)
    return (m.group(1)[:12] + m.group(2)) if m else commit


def write_citing(src_dir, root, commit: str, *, say=print, env=None) -> str:
    """Fill in the staged ``book/cite.md``, write ``book/downloads/CITATION.cff`` and the footer's link in the staged
    ``_config.yml``; returns the URL (``""`` when none is set, which ``say`` reports once)."""
    src, root = Path(src_dir), Path(root)
    url, where = resolve_repository(root / "_config.yml", root, env)
    if not url:
        say(f"book: no repository URL is set; the pages say so and show how to set it ({HOW_TO_SET})")
    cff = yaml.safe_load((root / "CITATION.cff").read_text())
    names = authors(root / "CITATION.cff")
    year = int(str(cff.get("date-released", "2026"))[:4]) if cff.get("date-released") else 2026
    title = ("Crane dynamics via {KL} expansion and neural networks: a reproduction of {T}rinh (2023). "
             "The \\texttt{cranelib} library and its executable book")
    bib = bibtex_entry("cranelib2026", names, title, year, str(cff["version"]), url, _short_commit(commit))
    repo_words = (f"The code lives at <{url}> (from {where})." if url else
                  f"This build names no repository URL: {HOW_TO_SET}.")
    page = src / "book" / "cite.md"
    if page.is_file():
        text = page.read_text()
        for k, v in (("{{repository}}", repo_words), ("{{commit}}", f"`{commit}`"), ("{{bibtex}}", bib),
                     ("{{authors}}", ", ".join(_plain_name(a) for a in names))):
            text = text.replace(k, v)
        page.write_text(text)
    out = dict(cff)
    if url:
        out["repository-code"] = url
    out["commit"] = commit
    (src / "book" / "downloads").mkdir(parents=True, exist_ok=True)
    head = "# CITATION.cff of this build: the repository's, with the build's repository-code and commit\n"
    (src / "book" / "downloads" / "CITATION.cff").write_text(head + yaml.safe_dump(out, sort_keys=False, allow_unicode=True))
    cfg_path = src / "_config.yml"
    if cfg_path.is_file():
        cfg = yaml.safe_load(cfg_path.read_text()) or {}
        cfg.setdefault("sphinx", {}).setdefault("config", {}).setdefault("html_context", {})["cranelib_repository"] = url
        cfg.setdefault("repository", {})["url"] = url
        cfg_path.write_text(yaml.safe_dump(cfg, sort_keys=False, allow_unicode=True))
    return url
