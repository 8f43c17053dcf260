"""The whole book, built once with the quick profile into a temporary folder (a user's _build is untouched).

Set ``CRANELIB_BOOK_DIR`` to reuse an existing quick build (a folder holding ``_build/``) instead. The build
(``quick_book``) and the headless browser (``browser``) are fixtures of ``tests/conftest.py``, shared with
``tests/builder/test_pages.py``.
"""

from __future__ import annotations

import json
import re
import sys
from html.parser import HTMLParser
from pathlib import Path

import nbformat
import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "book"))
from builder import sources  # noqa: E402  (book/builder/)

pytestmark = pytest.mark.slow  # builds the quick book and opens every page in Chromium

CHAPTERS = sources.toc_chapters(ROOT / "_toc.yml")
#: Figures each page must show (glued PNGs); pages not listed must show none.
FIGURES = {"01_model": 1, "02_simulation": 1, "03_kl_convergence": 1, "04_eigenfunctions": 2, "05_training": 2,
           "06_prediction": 3, "07_verification": 7, "09_beyond": 2, "10_surrogates": 4, "11_uq": 8, "12_scale": 2,
           "13_design": 2, "14_fe": 1}


class _Imgs(HTMLParser):
    def __init__(self):
        super().__init__()
        self.imgs, self.scripts, self.links = [], [], []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "img":
            self.imgs.append(a.get("src", ""))
        elif tag == "script" and a.get("src"):
            self.scripts.append(a["src"])
        elif tag == "link" and a.get("href"):
            self.links.append(a["href"])


def _page(build_dir, stem):
    return build_dir / "html" / f"{stem}.html"


def _parse(path):
    p = _Imgs()
    p.feed(path.read_text())
    return p


def test_every_chapter_executed_without_errors(quick_book):
    for stem in CHAPTERS:
        nb = nbformat.read(quick_book / "src" / f"{stem}.ipynb", as_version=4)
        assert nb.metadata["papermill"]["exception"] in (None, False), stem
        for cell in nb.cells:
            for out in cell.get("outputs", []):
                assert out.get("output_type") != "error", f"{stem}: {out.get('ename')}: {out.get('evalue')}"
        injected = [c for c in nb.cells if "injected-parameters" in c.metadata.get("tags", [])]
        assert len(injected) <= 1 and all("remove-cell" in c.metadata["tags"] for c in injected), stem


def test_every_page_exists_with_its_figures(quick_book):
    for stem in CHAPTERS:
        page = _page(quick_book, stem)
        assert page.is_file(), f"no HTML page for {stem}"
        p = _parse(page)
        figs = [s for s in p.imgs if "_images/" in s]
        name = Path(stem).name
        assert len(figs) == FIGURES.get(name, 0), f"{name}: {len(figs)} figures, expected {FIGURES.get(name, 0)}"
        for src in figs:
            f = (page.parent / src).resolve()
            assert f.is_file() and f.stat().st_size > 1000, f"{name}: missing image {src}"
    assert (quick_book / "html" / "index.html").is_file()


def test_no_glue_left_unresolved_and_no_raw_roles(quick_book):
    for stem in CHAPTERS:
        text = _page(quick_book, stem).read_text()
        assert "{glue:" not in text and "glue:text" not in text, stem
        assert "np.float64(" not in text, stem


def test_sphinx_log_has_no_warnings(quick_book):
    log = (quick_book / "logs" / "sphinx.log").read_text()
    assert "build succeeded" in log
    assert not re.search(r"\b(WARNING|ERROR)\b", log), [ln for ln in log.splitlines() if "WARNING" in ln][:10]
    assert (quick_book / "logs" / "sphinx-warnings.log").read_text().strip() == ""


def test_mathjax_is_local_and_nothing_is_remote(quick_book):
    html = quick_book / "html"
    assert (html / "_static" / "mathjax" / "MathJax.js").is_file()
    assert (html / "_static" / "mathjax" / "config" / "TeX-AMS_CHTML.js").is_file()
    page = _parse(_page(quick_book, "book/01_model"))
    assert any("_static/mathjax/MathJax.js?config=TeX-AMS_CHTML" in s for s in page.scripts)
    for stem in CHAPTERS:
        p = _parse(_page(quick_book, stem))
        remote = [u for u in p.scripts + p.links if re.match(r"(https?:)?//", u) and "stylesheet" not in u]
        assert not remote, f"{stem} loads remote resources: {remote}"
        assert "fonts.googleapis" not in _page(quick_book, stem).read_text()


def test_artifacts_pass_between_chapters(quick_book):
    art = quick_book / "artifacts"
    info = json.loads((art / "build.json").read_text())
    assert info["profile"] == "quick" and set(info["chapters"]) == {Path(c).name for c in CHAPTERS}
    assert (art / "surrogate.npz").is_file() and (art / "results.json").is_file()
    assert list(art.glob("mc-*.npz"))
    page6 = _page(quick_book, "book/06_prediction").read_text()
    assert "loaded from the file chapter 5 saved" in page6
    page8 = _page(quick_book, "book/08_scorecard").read_text()
    assert "read from the results file of this build" in page8


# --------------------------------------------------------------------------- in a real browser
WAIT_MATHJAX = """
const done = arguments[arguments.length - 1];
if (!window.MathJax || !MathJax.Hub) { done("none"); return; }
MathJax.Hub.Queue(function () { done("done"); });
"""


def _load_all_images(browser):
    """The figures load lazily (``loading="lazy"``, book/builder/slim.py): load every one now, and wait for them."""
    browser.execute_async_script(
        "const done = arguments[arguments.length - 1], imgs = Array.from(document.querySelectorAll('article img'));"
        "imgs.forEach(i => { i.loading = 'eager'; });"
        "Promise.all(imgs.map(i => i.complete && i.naturalWidth ? 0 : new Promise(r => { i.onload = i.onerror = r; "
        "setTimeout(r, 10000); }))).then(() => done(true));")


@pytest.mark.parametrize("stem", CHAPTERS, ids=lambda s: Path(s).name)
def test_page_renders_in_chromium(quick_book, browser, stem):
    page = _page(quick_book, stem)
    browser.get(page.as_uri())
    assert browser.title and "404" not in browser.title
    state = browser.execute_async_script(WAIT_MATHJAX)
    article = browser.find_element("css selector", "article")
    _load_all_images(browser)
    imgs = browser.execute_script(
        "return Array.from(document.querySelectorAll('article img')).map(i => [i.src, i.complete, i.naturalWidth]);")
    for src, complete, width in imgs:
        assert complete and width > 0, f"image did not load: {src}"
    n_math = browser.execute_script("return document.querySelectorAll('article span.math, article div.math').length;")
    if n_math:
        assert state == "done", "MathJax was not loaded on a page with formulas"
        rendered = browser.execute_script(
            "return document.querySelectorAll('article .MathJax, article .MathJax_Display, article .MathJax_CHTML').length;")
        errors = browser.execute_script("return document.querySelectorAll('.MathJax_Error, merror').length;")
        assert rendered > 0 and errors == 0, f"{rendered} rendered formulas, {errors} MathJax errors"
        text = article.text
        for raw in ("$$", "\\(", "\\)", "\\[", "\\begin{"):
            assert raw not in text, f"unrendered TeX {raw!r} left on the page"


# --------------------------------------------------------------------------- layout as a reader sees it
INLINE_MATH_JS = r"""
// every inline formula sits in the line of its text, measured against an 'x' placed beside it
const res = {checked: 0, tall: 0, html_css: document.querySelectorAll('article .MathJax').length, bad: []};
document.querySelectorAll('article span.math > .MathJax_CHTML').forEach(m => {
  const r = m.getBoundingClientRect(); if (!r.height) return;
  const host = m.parentNode, cs = getComputedStyle(host.parentNode);
  const fs = parseFloat(cs.fontSize), lh = parseFloat(cs.lineHeight) || 1.2 * fs;  // 'normal' in tables
  let best = null;
  for (const ref of [host, host.nextSibling]) {  // beside it on either side: one is on its line
    // out of the flow (absolute, at its static place), so that the probe cannot rewrap the line it measures
    const x = document.createElement('span'); x.textContent = 'x'; x.style.position = 'absolute';
    host.parentNode.insertBefore(x, ref);
    const q = x.getBoundingClientRect(); x.remove();
    const qc = (q.top + q.bottom) / 2, c = (r.top + r.bottom) / 2 - qc;
    if (!best || Math.abs(c) < Math.abs(best.c)) best = {c, qc};
  }
  const name = m.textContent.slice(0, 40);
  if (r.height > 2 * lh) return;  // broken over two lines
  res.checked++;
  if (r.height > lh) {  // taller than the line (fractions, stacked scripts): it must straddle the text
    res.tall++;
    if (!(r.top < best.qc && best.qc < r.bottom)) res.bad.push([name, 'does not straddle its line', best.c]);
  } else if (Math.abs(best.c) > 3 + 0.25 * fs) {
    // centre within 3 px of the text's, plus the quarter em by which a sub- or superscript (or a descender)
    // moves the box off centre
    res.bad.push([name, 'off the text line by (px)', Math.round(best.c * 10) / 10]);
  }
});
return res;
"""

DISPLAY_MATH_JS = r"""
const col = document.querySelector('article').getBoundingClientRect();
const bad = [];
document.querySelectorAll('article .MJXc-display, article .MathJax_Display').forEach(m => {
  const r = m.getBoundingClientRect(), ox = getComputedStyle(m).overflowX;
  const scrolls = ox === 'auto' || ox === 'scroll';
  if ((m.scrollWidth > m.clientWidth + 1 && !scrolls) || r.right > col.right + 1)
    bad.push([m.textContent.slice(0, 40), m.scrollWidth, m.clientWidth, ox]);
});
return {n: document.querySelectorAll('article .MJXc-display').length, bad,
        page: [document.documentElement.scrollWidth, document.documentElement.clientWidth]};
"""


def _load(browser, page):
    browser.get(page.as_uri())
    return browser.execute_async_script(WAIT_MATHJAX)


@pytest.mark.parametrize("stem", CHAPTERS, ids=lambda s: Path(s).name)
def test_inline_math_sits_on_its_text_line(quick_book, browser, stem):
    browser.set_window_size(1400, 1600)
    _load(browser, _page(quick_book, stem))
    res = browser.execute_script(INLINE_MATH_JS)
    assert res["html_css"] == 0, "formulas rendered by MathJax's HTML-CSS output (the theme expects CommonHTML)"
    assert not res["bad"], f"{len(res['bad'])} of {res['checked']} inline formulas off their line: {res['bad'][:5]}"


@pytest.mark.parametrize("width", [1400, 390])
@pytest.mark.parametrize("stem", CHAPTERS, ids=lambda s: Path(s).name)
def test_display_math_fits_its_column_or_scrolls(quick_book, browser, stem, width):
    browser.set_window_size(width, 1600)
    _load(browser, _page(quick_book, stem))
    res = browser.execute_script(DISPLAY_MATH_JS)
    assert not res["bad"], f"display formulas clipped at {width} px: {res['bad'][:5]}"
    assert res["page"][0] <= res["page"][1] + 1, f"the page scrolls sideways at {width} px: {res['page']}"


SCORECARD_JS = r"""
const out = [];
document.querySelectorAll('article .tag_scorecard-claims table, article .tag_scorecard-timings table').forEach(t => {
  const row = t.querySelector('tbody tr');
  out.push([t.closest('.cell').className.match(/tag_scorecard-\w+/)[0], t.scrollWidth, t.clientWidth,
            getComputedStyle(row).display, Math.round(row.getBoundingClientRect().height)]);
});
return {tables: out, page: [document.documentElement.scrollWidth, document.documentElement.clientWidth]};
"""


@pytest.mark.parametrize("width", [1400, 390])
def test_the_scorecard_reads_on_a_phone(quick_book, browser, width):
    """Chapter 8's claims and its times (their own table): a table at 1400 px; at 390 px each row a card that
    wraps its text, with no sideways scroll of the page or of a table."""
    browser.set_window_size(width, 1600)
    _load(browser, _page(quick_book, "book/08_scorecard"))
    res = browser.execute_script(SCORECARD_JS)
    assert sorted(t[0] for t in res["tables"]) == ["tag_scorecard-claims", "tag_scorecard-timings"]
    for name, scroll_w, client_w, display, _ in res["tables"]:
        assert display == ("table-row" if width >= 720 else "block"), (name, display)
        if width < 720:
            assert scroll_w <= client_w + 1, f"{name} scrolls sideways at {width} px: {scroll_w} > {client_w}"
    assert res["page"][0] <= res["page"][1] + 1, f"the page scrolls sideways at {width} px: {res['page']}"


@pytest.mark.parametrize("stem", CHAPTERS, ids=lambda s: Path(s).name)
def test_images_are_sharp_on_2x_screens(quick_book, browser, stem):
    browser.set_window_size(1400, 1600)
    _load(browser, _page(quick_book, stem))
    _load_all_images(browser)
    imgs = browser.execute_script(
        "return Array.from(document.querySelectorAll('article img')).map(i => [i.src.slice(-40), i.naturalWidth, "
        "i.getBoundingClientRect().width]);")
    for src, natural, shown in imgs:
        assert src.endswith(".svg") or natural >= 1.95 * shown, f"{src}: {natural} px shown at {shown:.0f} px (< 2x)"


# --------------------------------------------------------------------------- reproducibility furniture
def test_execution_page_records_the_build(quick_book):
    page = _page(quick_book, "book/execution").read_text()
    for what in ("cranelib commit", "source digest", "CPU", "cores", "Python", "numba", "torch"):
        assert what in page, what
    for stem in CHAPTERS:
        assert f"{Path(stem).name}.ipynb" in page
    assert page.count(">ok<") == len(CHAPTERS), "every chapter ran and is reported ok"
    assert "not executed" not in page


def test_download_links_resolve(quick_book, browser):
    browser.set_window_size(1400, 1600)
    browser.get(_page(quick_book, "book/execution").as_uri())
    links = browser.execute_script(
        "return Array.from(document.querySelectorAll('article a.download, article a[href*=\"_downloads\"]'))"
        ".map(a => a.href);")
    names = " ".join(links)
    assert len(links) >= len(CHAPTERS) + 3, links  # executed notebooks, the sample, the surrogate, the results
    for must in ("surrogate.npz", "results.json", ".ipynb", "mc-"):
        assert must in names, must
    from urllib.parse import unquote, urlparse

    for href in links:
        path = Path(unquote(urlparse(href).path))
        assert path.is_file() and path.stat().st_size > 0, f"download link does not resolve: {href}"


def test_downloads_say_what_they_hold_and_stay_under_the_budget(quick_book):
    from builder import downloads as dl

    page = _page(quick_book, "book/execution").read_text()
    for scheme in ("implicit", "paper"):
        for kind in ("displacement-f32.npz", "qoi.csv"):
            assert re.search(rf"mc-{scheme}-n\d+-seed\d+-{kind}", page), (scheme, kind)
    assert not re.search(r"mc-[0-9a-f]{12}\.npz", page), "the four-curve float64 batch files are not offered"
    assert "float32, shape (" in page and "Eq. (7)" in page and "seed 2023" in page
    files = [f for f in (quick_book / "html" / "_downloads").rglob("*") if f.is_file()]
    total = sum(f.stat().st_size for f in files)
    mc = sum(f.stat().st_size for f in files if f.name.startswith("mc-"))
    print(f"quick build downloads: {total} bytes in all, {mc} of Monte Carlo files, {total - mc} of notebooks and "
          "small files")
    assert total < dl.BUDGET_BYTES
    assert total - mc <= dl.OTHER_ALLOWANCE_BYTES, "the allowance the paper-profile budget test counts on"


def test_bibliography_and_citations(quick_book, browser):
    refs = _page(quick_book, "book/references").read_text()
    for author in ("Trinh", "Newmark", "Fr&#253;ba|Frýba", "Marquardt", "Hagan", "Nguyen", "Ghanem"):
        assert any(a in refs for a in author.split("|")), author
    assert "10.31814/stce.huce2023-17(2)-17" in refs
    browser.get(_page(quick_book, "book/00_intro").as_uri())
    cites = browser.execute_script("return Array.from(document.querySelectorAll('article a[href*=\"references.html\"]'))"
                                   ".map(a => a.textContent);")
    assert cites, "the intro cites the paper"
    footer = browser.execute_script("const f = document.querySelector('.extra_footer'); return f ? f.innerText : '';")
    assert "MIT" in footer and "CC BY 4.0" in footer


#: The central library call each chapter shows as code a reader can see (the rest sits behind toggles).
CENTRAL_CALLS = {"02_simulation": "monte_carlo", "03_kl_convergence": "KLExpansion.fit",
                 "04_eigenfunctions": "KLExpansion.fit", "05_training": "run_pipeline"}


@pytest.mark.parametrize("name, call", sorted(CENTRAL_CALLS.items()))
def test_central_library_calls_are_visible_and_the_rest_toggles(quick_book, browser, name, call):
    browser.set_window_size(1400, 1600)
    browser.get(_page(quick_book, f"book/{name}").as_uri())
    shown = browser.execute_script(
        "return Array.from(document.querySelectorAll('article .cell_input')).filter(e => e.offsetParent !== null)"
        ".map(e => e.innerText);")
    assert any(call in s for s in shown), f"{name}: no visible code cell with {call}"
    toggles = browser.execute_script("return document.querySelectorAll('article details.hide').length;")
    assert toggles >= 1, f"{name}: figure/table code is not behind a toggle"


# --------------------------------------------------------------------------- issue 22: the reader's first pages
ROOT_PAGES = ["genindex", "search", "book/00_intro", "book/01_model", "book/references"]


@pytest.mark.parametrize("stem", ROOT_PAGES + CHAPTERS, ids=lambda s: Path(s).name)
def test_no_console_error_and_no_thebe(quick_book, browser, stem):
    browser.get_log("browser")  # drop what earlier pages left
    browser.get(_page(quick_book, stem).as_uri())
    browser.execute_async_script(WAIT_MATHJAX)
    logs = [e["message"][:200] for e in browser.get_log("browser") if e.get("level") == "SEVERE"]
    assert not logs, f"console errors on {stem}: {logs[:3]}"
    html = _page(quick_book, stem).read_text()
    assert "THEBE_JS_URL" not in html and "unpkg.com" not in html, "a kernel launcher (thebe, from a CDN) is loaded"


@pytest.mark.parametrize("stem", ["genindex", "search", "book/00_intro", "book/references"])
def test_footer_cite_link_resolves_from_every_depth(quick_book, browser, stem):
    browser.get(_page(quick_book, stem).as_uri())
    hrefs = browser.execute_script(
        "return Array.from(document.querySelectorAll('.extra_footer a')).map(a => a.href);")
    assert hrefs, f"{stem}: no footer link"
    from urllib.parse import unquote, urlparse

    names = []
    for href in hrefs:
        if not href.startswith("file:"):  # the repository's own address, where the build names one
            continue
        path = Path(unquote(urlparse(href).path))
        assert path.is_file(), f"{stem}: footer link {href} does not resolve"
        names.append(path.name)
    assert "cite.html" in names, f"{stem}: the footer does not link How to cite: {hrefs}"
    assert set(names) <= {"cite.html", "get_code.html"}, f"{stem}: unexpected footer links {names}"


def test_every_internal_link_and_anchor_resolves(quick_book):
    html = quick_book / "html"
    pages = [p for p in html.rglob("*.html") if "_static" not in p.parts]
    ids = {p.resolve(): set(re.findall(r'id="([^"]+)"', p.read_text(errors="ignore"))) for p in pages}
    bad = []
    for p in pages:
        for href in re.findall(r'href="([^"]+)"', p.read_text(errors="ignore")):
            if re.match(r"(https?:|mailto:|javascript:|data:)", href):
                continue
            target, _, frag = href.partition("#")
            t = (p.parent / target.split("?")[0]).resolve() if target else p.resolve()
            if not t.exists():
                bad.append((p.name, href))
            elif frag and t.suffix == ".html" and frag not in ids.get(t, set()):
                bad.append((p.name, href))
    assert not bad, bad[:10]


def test_genindex_has_the_api_entries_and_fits_a_phone(quick_book, browser):
    page = _page(quick_book, "genindex")
    n = len(re.findall(r'<a href="book/api_\w+\.html#', page.read_text()))
    assert n >= 50, f"the index links {n} API entries"
    browser.set_window_size(390, 1600)
    browser.get(page.as_uri())
    sw = browser.execute_script("return [document.documentElement.scrollWidth, document.documentElement.clientWidth];")
    assert sw[0] <= sw[1] + 1, f"genindex scrolls sideways at 390 px: {sw}"


def _text(browser, page):
    browser.get(page.as_uri())
    browser.execute_async_script(WAIT_MATHJAX)
    return browser.find_element("css selector", "article").text


def test_front_page_and_chapter_1_show_the_same_count_of_misprints(quick_book, browser):
    browser.set_window_size(1400, 1600)
    front = _text(browser, _page(quick_book, "book/00_intro"))
    ch1 = _text(browser, _page(quick_book, "book/01_model"))
    m0 = re.search(r"in Eq\. 5, (\d+) of the (\d+) printed blocks differ", front)
    m1 = re.search(r"(\d+) of the (\d+) printed terms of Eq\. 5 differ", ch1)  # the verdict
    m2 = re.search(r"(\d+) of the (\d+) printed terms differ", ch1)  # the errata section
    assert m0 and m1 and m2, (bool(m0), bool(m1), bool(m2))
    assert m0.groups() == m1.groups() == m2.groups()
    n_rows = browser.execute_script(  # and the table: one "differs" per misprinted row
        "return Array.from(document.querySelectorAll('article table tbody tr')).filter(r => r.cells.length >= 2 && "
        "r.cells[1].textContent.trim().startsWith('differs')).length;")
    assert n_rows == int(m1.group(1))


def test_misprints_box_renders_its_math(quick_book, browser):
    browser.set_window_size(1400, 1600)
    browser.get(_page(quick_book, "book/00_intro").as_uri())
    browser.execute_async_script(WAIT_MATHJAX)
    box = browser.execute_script(
        "const b = Array.from(document.querySelectorAll('article .admonition')).find(a => "
        "a.textContent.includes('misprints at a glance')); return b ? [b.innerText, "
        "b.querySelectorAll('.MathJax_CHTML').length, b.querySelectorAll('strong, b').length] : null;")
    assert box, "no misprints box"
    text, n_math, n_bold = box
    assert "$" not in text and "\\mathbf" not in text and "M_{" not in text, text[:300]
    assert n_math >= 10, f"{n_math} rendered formulas in the box"
    assert n_bold == 0, "generated phrases are set in bold"


@pytest.mark.parametrize("width", [1400, 390])
def test_chapter_1_displays_are_not_cut(quick_book, browser, width):
    browser.set_window_size(width, 1600)
    browser.get(_page(quick_book, "book/01_model").as_uri())
    browser.execute_async_script(WAIT_MATHJAX)
    res = browser.execute_script(
        "return Array.from(document.querySelectorAll('article .MJXc-display')).map(m => "
        "[m.textContent.slice(0, 30), m.scrollWidth, m.clientWidth]);")
    assert len(res) >= 6
    cut = [r for r in res if r[1] > r[2] + 1]  # a display that scrolls hides part of itself
    assert not cut, f"display formulas wider than the column at {width} px: {cut}"


@pytest.mark.parametrize("width", [1400, 390])
def test_errata_column_a_reader_needs_is_on_screen(quick_book, browser, width):
    browser.set_window_size(width, 1600)
    browser.get(_page(quick_book, "book/01_model").as_uri())
    browser.execute_async_script(WAIT_MATHJAX)
    res = browser.execute_script(
        "const t = Array.from(document.querySelectorAll('article table')).find(t => "
        "t.textContent.includes('printed vs derivation'));"
        "if (!t) return null; const ths = Array.from(t.querySelectorAll('thead th'));"
        "const th = ths.find(h => h.textContent.includes('printed vs derivation'));"
        "return [ths.map(h => h.textContent.trim()), th.getBoundingClientRect().right, t.getBoundingClientRect().right,"
        "t.textContent.includes('derived vs derivation')];")
    assert res, "no errata table"
    headers, right, table_right, roundoff = res
    assert headers[:2] == ["term", "printed vs derivation"], headers
    assert right <= table_right + 1 and right <= width, f"the verdict column ends at {right} px"
    assert not roundoff, "the round-off column is back in the table"
