"""What the book is built from: the repository, the chapters of ``_toc.yml``, the parameters each chapter
declares (its cell tagged ``parameters``) and the digest of every source."""

from __future__ import annotations

import ast
import hashlib
import re
from pathlib import Path

import nbformat
import yaml

from .errors import BuildError

ROOT = Path(__file__).resolve().parents[2]
BOOK = ROOT / "book"
PROFILES = BOOK / "profiles"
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
    files = sorted([*ROOT.glob("cranelib/**/*.py"), *BOOK.glob("*.ipynb"), *BOOK.glob("*.md"), *BOOK.glob("*.bib"),
                    *PROFILES.glob("*.yaml"), *(BOOK / "_static").glob("*"), *(BOOK / "_templates").glob("*"), *(BOOK / "builder").glob("*.py"),
                    ROOT / "_config.yml", ROOT / "_toc.yml", BOOK / "build.py"])
    h = hashlib.sha1()
    for f in files:
        h.update(str(f.relative_to(ROOT)).encode() + b"\0" + f.read_bytes() + b"\0")
    return h.hexdigest()


def check_only(only, chapters: list[str]) -> None:
    """Refuse an ``--only`` name that is no chapter (before anything runs), naming the chapters."""
    names = {Path(c).name for c in chapters}
    unknown = [o for o in only or [] if o not in names and o not in chapters]
    if unknown:
        import difflib

        near = difflib.get_close_matches(unknown[0], sorted(names), n=1)
        hint = f" (did you mean {near[0]!r}?)" if near else ""
        raise BuildError(f"--only {unknown[0]!r} is no chapter{hint}; allowed: {', '.join(sorted(names))}")




def missing_chapters(toc_path: Path) -> list[str]:
    """The pages of ``_toc.yml`` that exist neither as a notebook nor as a markdown page."""
    root = toc_path.parent
    return [c for c in toc_pages(toc_path) if c not in GENERATED and not (root / f"{c}.ipynb").is_file()
            and not (root / f"{c}.md").is_file()]
