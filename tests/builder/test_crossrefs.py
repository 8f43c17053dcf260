"""The book's text links what it names (issue 32): every "chapter N" of a chapter's prose or of a Markdown page is a
link to that chapter, the front page names every chapter and page of _toc.yml, and each reference of
book/references.bib that the book relies on is cited where it is used."""

from __future__ import annotations

import json
import re
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[2]
BOOK = ROOT / "book"
#: "chapter 7" not inside a link's text, a link, code or math (a range "chapters 5–9" is not one chapter).
PLAIN = re.compile(r"(?<![\[\w/])[Cc]hapter (\d{1,2})\b(?![\]\w–-])(?!\]\()")


def _markdown(path: Path) -> str:
    if path.suffix == ".ipynb":
        cells = json.loads(path.read_text())["cells"]
        return "\n".join("".join(c["source"]) for c in cells if c["cell_type"] == "markdown")
    return path.read_text()


def _plain_mentions(text: str, own: str) -> list[str]:
    found = []
    for line in text.splitlines():
        if line.lstrip().startswith(("#", "```", ":name:", ":::")):
            continue
        parts = re.split(r"(`[^`]*`|\$[^$]*\$|\[[^\]]*\]\([^)]*\))", line)
        for i, p in enumerate(parts):
            if i % 2 == 0:
                found += [m.group(0) for m in PLAIN.finditer(p) if not own.startswith(f"{int(m.group(1)):02d}_")]
    return found


def test_every_chapter_mention_is_a_link():
    pages = sorted(BOOK.glob("[01][0-9]_*.ipynb")) + [BOOK / "glossary.md", BOOK / "cite.md", BOOK / "api.md"]
    bad = {p.name: _plain_mentions(_markdown(p), p.stem) for p in pages}
    assert not {k: v for k, v in bad.items() if v}, bad


def test_front_page_lists_every_chapter_and_page_and_the_headline():
    toc = yaml.safe_load((ROOT / "_toc.yml").read_text())
    text = _markdown(BOOK / "00_intro.ipynb")
    for entry in toc["chapters"]:
        name = Path(entry["file"]).name
        target = f"{name}.ipynb" if (BOOK / f"{name}.ipynb").is_file() else f"{name}.md"
        assert f"]({target})" in text, f"the front page does not link {target}"
    assert "## Start here" in text and "```{include} headline.md" in text


def test_the_kept_libraries_and_the_papers_kriging_reference_are_cited():
    bib = (BOOK / "references.bib").read_text()
    keys = set(re.findall(r"@\w+\{([^,]+),", bib))
    wanted = {"pedregosa2011", "dask2015", "zarr", "mckay1979", "sobol1967", "kriging_rbdo"}
    assert wanted <= keys, wanted - keys
    cited = " ".join(_markdown(p) for p in sorted(BOOK.glob("[01][0-9]_*.ipynb")) + [BOOK / "glossary.md"])
    for key in wanted:
        assert re.search(r"\{cite:[pt]?\}`[^`]*\b" + re.escape(key) + r"\b", cited), f"{key} is never cited"
