"""Page weight (issue 32: every page under 1.5 MB): after Sphinx, the site keeps of pydata-sphinx-theme's Font Awesome
(1.49 MB of JavaScript on every page) only the icons its pages name, drops the source maps nobody loads and writes
the figures as palette PNGs (:func:`quantize_png`). The book still builds and reads offline: nothing is fetched from
elsewhere.

:func:`used_icons` collects the ``fa-<name>`` classes of the HTML and of the theme's scripts; :func:`subset_fontawesome`
keeps those entries of the icon tables of ``fontawesome.js`` (``var p={name:[width,height,aliases,unicode,path],...}``)
and leaves the file as it is when its layout is not the one expected (a theme update), saying so.
"""

from __future__ import annotations

import re
from pathlib import Path

__all__ = ["used_icons", "subset_fontawesome", "slim_site", "STYLE_CLASSES", "quantize_png", "prune_mathjax", "drop_search_scripts", "lazy_images", "prune_icon_css"]

#: Font Awesome classes that are styles or sizes, not icons.
STYLE_CLASSES = {"fa-solid", "fa-regular", "fa-brands", "fa-lg", "fa-xs", "fa-sm", "fa-xl", "fa-2x", "fa-3x", "fa-fw",
                 "fa-spin", "fa-pulse", "fa-border", "fa-pull-left", "fa-pull-right", "fa-stack", "fa-inverse"}


def used_icons(texts) -> set[str]:
    """The icon names (``magnifying-glass``) of every ``fa-<name>`` class in ``texts`` (HTML, scripts)."""
    names = set()
    for t in texts:
        names |= {m for m in re.findall(r"\bfa-[a-z0-9-]+", t) if m not in STYLE_CLASSES}
    return {n[3:] for n in names}


def _object_end(text: str, start: int) -> int:
    """Index just past the ``}`` that closes the ``{`` at ``start`` (strings skipped); -1 if unbalanced."""
    depth, i, n = 0, start, len(text)
    while i < n:
        c = text[i]
        if c == '"':
            i = text.index('"', i + 1)
        elif c in "{[":
            depth += 1
        elif c in "}]":
            depth -= 1
            if depth == 0:
                return i + 1
        i += 1
    return -1


def _entries(body: str) -> list[str]:
    """The top-level ``key:[...]`` entries of an object literal's body."""
    out, depth, start, i = [], 0, 0, 0
    while i < len(body):
        c = body[i]
        if c == '"':
            i = body.index('"', i + 1)
        elif c == "[":
            depth += 1
        elif c == "]":
            depth -= 1
        elif c == "," and depth == 0:
            out.append(body[start:i])
            start = i + 1
        i += 1
    if body[start:].strip():
        out.append(body[start:])
    return out


def subset_fontawesome(text: str, keep: set[str]) -> tuple[str, int]:
    """``text`` of ``fontawesome.js`` with only the icons ``keep`` (names or aliases) in its icon tables, and how
    many were kept; ``(text, -1)`` unchanged when no table is found or one does not parse."""
    tables = [m.end() - 1 for m in re.finditer(r"var \w+\s*=\s*\{(?=\s*\"?[\w-]+\"?\s*:\s*\[\s*\d)", text)]
    if not tables:
        return text, -1
    out, last, kept = [], 0, 0
    for start in tables:
        end = _object_end(text, start)
        if end < 0:
            return text, -1
        chosen = []
        for e in _entries(text[start + 1:end - 1]):
            m = re.match(r'\s*"?([\w-]+)"?\s*:\s*\[\s*\d+\s*,\s*\d+\s*,\s*\[([^\]]*)\]', e)
            if not m:
                return text, -1
            aliases = set(re.findall(r'"([\w-]+)"', m.group(2)))
            if m.group(1) in keep or aliases & keep:
                chosen.append(e)
        kept += len(chosen)
        out += [text[last:start + 1], ",".join(chosen)]
        last = end - 1
    out.append(text[last:])
    return "".join(out), kept


def quantize_png(path: Path, colors: int = 256) -> int:
    """Rewrite the PNG ``path`` as a palette image of ``colors`` colours (alpha kept, no dithering), when that is
    smaller: a line or scatter plot of matplotlib loses nothing visible and shrinks about four times. Returns the
    bytes saved (0 when the file is kept)."""
    import io

    from PIL import Image

    path = Path(path)
    before = path.stat().st_size
    with Image.open(path) as im:
        q = im.convert("RGBA").quantize(colors=colors, method=Image.Quantize.FASTOCTREE, dither=Image.Dither.NONE)
    buf = io.BytesIO()
    q.save(buf, format="PNG", optimize=True)
    if buf.tell() >= before:
        return 0
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_bytes(buf.getvalue())
    tmp.replace(path)
    return before - buf.tell()


#: The scripts pydata-sphinx-theme puts on every page for its search-as-you-type, which the book leaves off (the
#: theme's ``search_as_you_type = False``): the search page loads its own.
SEARCH_SCRIPTS = re.compile(r'[ \t]*<script src="[^"]*(?:_static/searchtools\.js|_static/language_data\.js|'
                            r'searchindex\.js)[^"]*"></script>\n?')


def drop_search_scripts(text: str) -> str:
    """A page's HTML without :data:`SEARCH_SCRIPTS` (for every page but ``search.html``)."""
    return SEARCH_SCRIPTS.sub("", text)


IMG = re.compile(r'<img (?![^>]*\bloading=)([^>]*?)src="([^"]+\.png)"([^>]*?)\s*/?>')


def lazy_images(text: str, page: Path) -> str:
    """A page's ``<img>`` of PNG figures with ``loading="lazy"`` and their ``width``/``height`` (read from the file,
    so that the browser reserves their place): a figure below the first screen loads when the reader gets near it,
    not with the page."""
    from PIL import Image

    def sub(m):
        f = (page.parent / m.group(2)).resolve()
        if not f.is_file():
            return m.group(0)
        with Image.open(f) as im:
            w, h = im.size
        attrs = f'{m.group(1)}src="{m.group(2)}"{m.group(3)}'
        size = "" if re.search(r"\b(width|height)=", attrs) else f' width="{w}" height="{h}"'
        return f'<img {attrs.strip()}{size} loading="lazy" decoding="async" />'

    return IMG.sub(sub, text)


ICON_RULE = re.compile(r'((?:\.fa-[a-z0-9-]+:before,)*\.fa-[a-z0-9-]+:before)\{content:"[^"]*"\}')


def prune_icon_css(text: str, keep: set[str]) -> str:
    """A style sheet without the ``.fa-<name>:before{content:...}`` rules of icons not in ``keep`` (a rule naming
    several icons stays when one of them is kept): Font Awesome's 1,900 icon rules are 106 kB of the theme's CSS."""
    def sub(m):
        names = re.findall(r"\.fa-([a-z0-9-]+):before", m.group(1))
        return m.group(0) if set(names) & keep else ""

    return ICON_RULE.sub(sub, text)


def slim_site(html: Path, say=print) -> int:
    """Slim the built site in ``html`` in place; returns the bytes saved."""
    html = Path(html)
    before = sum(f.stat().st_size for f in html.rglob("*") if f.is_file())
    for m in html.joinpath("_static").rglob("*.map"):   # source maps: for the theme's developers, never loaded
        m.unlink()
    fa = html / "_static" / "scripts" / "fontawesome.js"
    if fa.is_file():
        texts = [p.read_text(errors="ignore") for p in html.rglob("*.html")]
        texts += [p.read_text(errors="ignore") for p in html.joinpath("_static").rglob("*.js") if p != fa]
        keep = used_icons(texts)
        text, kept = subset_fontawesome(fa.read_text(), keep)
        if kept < 0:
            say("book: warning: fontawesome.js has an unexpected layout; left whole (1.5 MB on every page)")
        else:
            fa.write_text(text)
        for css in html.joinpath("_static", "styles").glob("*.css"):
            css.write_text(prune_icon_css(css.read_text(), keep))
    for page in html.rglob("*.html"):   # 170 kB of search scripts a page without search-as-you-type never runs
        if page.name != "search.html":
            text = page.read_text()
            slim = lazy_images(drop_search_scripts(text), page)
            if slim != text:
                page.write_text(slim)
    for png in html.joinpath("_images").glob("*.png"):   # the figures: about 4 times smaller as palette images
        quantize_png(png)
    after = sum(f.stat().st_size for f in html.rglob("*") if f.is_file())
    return before - after


#: What the pages' MathJax (2.7, ``TeX-AMS_CHTML``: the CommonHTML output with its web fonts) never loads: the other
#: outputs and their fonts, the other combined configurations and the translations of its (disabled) menu.
MATHJAX_UNUSED = ("jax/output/SVG", "jax/output/HTML-CSS", "fonts/HTML-CSS/STIX-Web", "fonts/HTML-CSS/TeX/otf",
                  "fonts/HTML-CSS/TeX/svg", "fonts/HTML-CSS/TeX/eot", "fonts/HTML-CSS/TeX/png", "localization")


def prune_mathjax(folder: Path, config: str = "TeX-AMS_CHTML") -> None:
    """Remove from a copied MathJax 2 ``folder`` what the book's configuration ``config`` never loads
    (:data:`MATHJAX_UNUSED`, and every other combined configuration)."""
    import shutil

    folder = Path(folder)
    for rel in MATHJAX_UNUSED:
        p = folder / rel
        if p.is_dir():
            shutil.rmtree(p)
    cfg = folder / "config"
    if cfg.is_dir():
        for f in cfg.iterdir():
            if f.is_file() and not f.name.startswith(config + "."):
                f.unlink()
