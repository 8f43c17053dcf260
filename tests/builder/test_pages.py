"""The pages after the chapters, in the quick book (fixtures ``quick_book`` and ``browser`` of tests/conftest.py):
the surrogate explorer (its curves against ``Surrogate.predict`` and ``simulate`` in headless Chromium), "Get the code", the
glossary, the API reference and "Cite", each at 1400 and 390 px.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "book"))
from builder import sources  # noqa: E402  (book/builder/)

pytestmark = pytest.mark.slow  # needs the built book

#: The pages these tests check (the explorer is also a chapter of tests/builder/test_book.py).
PAGES = ["book/explorer", "book/get_code", "book/glossary", "book/api", "book/cite"]
#: Pages near the front: "What we learned", right after the introduction.
FRONT_PAGES = ["book/learned"]
WAIT_MATHJAX = """
const done = arguments[arguments.length - 1];
if (!window.MathJax || !MathJax.Hub) { done("none"); return; }
MathJax.Hub.Queue(function () { done("done"); });
"""


def _page(build_dir, stem):
    return build_dir / "html" / f"{stem}.html"


def _open(browser, build_dir, stem, width):
    browser.set_window_size(width, 1600)
    browser.get(_page(build_dir, stem).as_uri())
    return browser.execute_async_script(WAIT_MATHJAX)


def test_the_new_pages_are_in_the_toc_after_the_chapters():
    pages = sources.toc_pages(ROOT / "_toc.yml")
    chapters = [p for p in pages if re.match(r"book/\d\d_", p)]
    assert all(pages.index(p) > pages.index(chapters[-1]) for p in PAGES)
    assert pages.index("book/api") < pages.index("book/execution") < pages.index("book/cite")


@pytest.mark.parametrize("width", [1400, 390])
@pytest.mark.parametrize("stem", PAGES + FRONT_PAGES, ids=lambda s: Path(s).name)
def test_page_renders_and_fits_the_screen(quick_book, browser, stem, width):
    state = _open(browser, quick_book, stem, width)
    assert browser.title and "404" not in browser.title
    n_math = browser.execute_script("return document.querySelectorAll('article span.math, article div.math').length;")
    if n_math:
        assert state == "done"
        errors = browser.execute_script("return document.querySelectorAll('.MathJax_Error, merror').length;")
        assert errors == 0, f"{errors} MathJax errors"
        text = browser.find_element("css selector", "article").text
        assert "$$" not in text and "\\(" not in text, "unrendered TeX left on the page"
    sideways = browser.execute_script("return [document.documentElement.scrollWidth, document.documentElement.clientWidth];")
    assert sideways[0] <= sideways[1] + 1, f"the page scrolls sideways at {width} px: {sideways}"
    # no console error at all (issue 22: sphinx-thebe's THEBE_JS_URL declared twice, pydata-sphinx-theme's
    # "invalid theme mode" on a fresh browser profile; both gone with _config.yml's extensions and default_mode)
    logs = [e for e in browser.get_log("browser") if e.get("level") == "SEVERE"]
    assert not logs, f"console errors: {logs[:3]}"


# --------------------------------------------------------------------------- the explorer
SET = """
const api = CraneExplorer.instances[0], x = arguments[0];
api.fields.forEach((f, j) => { f.number.value = x[j]; });
api.fields[0].number.dispatchEvent(new Event('input'));
return {curves: api.curves ? api.curves.map(c => Array.from(c)) : null,
        solver: api.solver ? Array.from(api.solver.w) : null, u: api.u, outside: api.outside,
        status: api.root.querySelector('.ce-status').textContent};
"""


@pytest.fixture(scope="module")
def surrogate(quick_book):
    import cranelib as cl

    return cl.Surrogate.load(quick_book / "artifacts" / "surrogate.npz")


def test_explorer_uses_chapter_5s_surrogate_and_the_solver(quick_book):
    text = _page(quick_book, "book/explorer").read_text()
    assert "loaded from the file chapter 5 saved" in text
    assert "crane-explorer.js" in text and 'type="application/json"' in text and "cranelib-solver-browser" in text


def test_explorer_curves_equal_predict_and_simulate_for_20_random_inputs(quick_book, browser, surrogate):
    import cranelib as cl

    _open(browser, quick_book, "book/explorer", 1400)
    assert browser.execute_script("return CraneExplorer.instances.length;") == 1
    base = cl.CraneParams()
    lo, hi = surrogate.domain
    pad = (hi - lo) / 4
    X = np.random.default_rng(2023).uniform(np.maximum(lo - pad, lo / 2), hi + pad, size=(20, surrogate.n_in))
    worst = 0.0
    for x in X:
        got = browser.execute_script(SET, [repr(float(v)) for v in x])
        ref = surrogate.predict(x, warn=False)
        assert got["curves"] is not None, got["status"]
        rel = np.max(np.abs(np.array(got["curves"][0]) - ref)) / np.max(np.abs(ref))
        sim = cl.simulate(base.with_inputs(x)).displacement
        rel_sim = np.max(np.abs(np.array(got["solver"]) - sim)) / np.max(np.abs(sim))
        worst = max(worst, rel, rel_sim)
        assert rel <= 1e-9 and rel_sim <= 1e-9, f"page differs from predict / simulate by {rel:.2e} / {rel_sim:.2e} at {x}"
        flags = surrogate.outside_domain(x)
        assert got["outside"][0] == [surrogate.input_names[j] for j in np.flatnonzero(flags)]
        if flags.any():
            assert "extrapolates in" in got["status"]
        d = (ref.max() - sim.max()) / sim.max()
        assert got["u"]["diff"][0] == pytest.approx(d, rel=1e-9, abs=1e-12)
        assert ("low: unsafe side" in got["status"]) == (got["u"]["diff"][0] < -0.01 or got["u"]["diff"][1] < -0.01)
    assert any(surrogate.outside_domain(X).any(axis=1)) and not all(surrogate.outside_domain(X).any(axis=1))
    print(f"worst relative difference {worst:.2e}")


def test_explorer_refuses_a_bad_value_without_drawing(quick_book, browser):
    _open(browser, quick_book, "book/explorer", 1400)
    got = browser.execute_script(SET, ["-1", "163.2", "", "97.9", "2"])
    assert got["curves"] is None and "EI, m_c must be positive numbers" in got["status"]
    d = browser.execute_script("return Array.from(document.querySelectorAll('.crane-explorer path')).map(p => p.getAttribute('d'));")
    assert set(d) == {""}


@pytest.mark.parametrize("theme", ["light", "dark"])
def test_explorer_works_at_390_px(quick_book, browser, surrogate, theme):
    _open(browser, quick_book, "book/explorer", 390)
    browser.execute_script(f"document.documentElement.dataset.theme = '{theme}';")
    res = browser.execute_script("""
        const r = document.querySelector('.crane-explorer'), box = r.getBoundingClientRect();
        const parts = Array.from(r.querySelectorAll('.ce-field, .ce-plot, input'));
        return {width: box.width, right: box.right, view: document.documentElement.clientWidth,
                over: parts.filter(e => e.getBoundingClientRect().right > box.right + 1).length,
                plot: r.querySelector('.ce-plot').getBoundingClientRect().width,
                labels: Array.from(r.querySelectorAll('.ce-field label')).map(l => l.textContent),
                ylabel: Array.from(r.querySelectorAll('.ce-plot text')).map(t => t.textContent).pop()};""")
    assert res["right"] <= res["view"] + 1 and res["over"] == 0, res
    assert res["plot"] >= 0.9 * res["width"], res
    assert res["ylabel"] == "midspan deflection u (mm)"
    assert res["labels"] == [f"{n} ({u})".replace("_", "") for n, u in zip(
        surrogate.input_names, ["N·m²", "kg/m", "kg", "kg", "m"])]
    # the status stays on the screen while the reader is at the last input (the view is sticky on a phone)
    pos = browser.execute_script("""
        document.querySelectorAll('.crane-explorer .ce-field')[4].scrollIntoView({block: 'end'});
        const s = document.querySelector('.crane-explorer .ce-status').getBoundingClientRect();
        const h = document.querySelector('.bd-header, header') ? document.querySelector('.bd-header, header').getBoundingClientRect().bottom : 0;
        return [s.top, s.bottom, window.innerHeight, h];""")
    assert pos[0] >= 0 and pos[1] <= pos[2], pos
    # the plot's text contrasts with the explorer's background, in both themes
    colours = browser.execute_script("""
        const r = document.querySelector('.crane-explorer');
        return [getComputedStyle(r.querySelector('.ce-plot text')).fill, getComputedStyle(r).backgroundColor];""")
    lum = [sum(int(v) for v in re.findall(r"\d+", c)[:3]) / 765 for c in colours]
    assert abs(lum[0] - lum[1]) > 0.5, colours


# --------------------------------------------------------------------------- the reader's path
def _text(path) -> str:
    """The article of a page as plain text (tags removed, entities decoded)."""
    import html

    page = path.read_text()
    article = page[page.index("<article"):page.index("</article>")]
    return html.unescape(re.sub(r"<[^>]+>", "", article))


def test_get_code_page(quick_book):
    text = _text(_page(quick_book, "book/get_code"))
    readme = (ROOT / "README.md").read_text()
    for cmd in ("make book", "make test"):
        assert cmd in readme and cmd in text
    assert "environment/requirements.txt" in text and "environment/system-deps.sh" in text
    url = (yaml.safe_load((ROOT / "_config.yml").read_text()).get("repository") or {}).get("url") or ""
    assert (f"git clone {url} cranelib" if url else "repository.url") in text
    for stem in sources.toc_chapters(ROOT / "_toc.yml"):
        name = Path(stem).name
        assert re.search(rf"\n{name}\s+[\d.]+ (s|min)\s", text), f"no run time for {name}"
        assert f"--only {name}" in text


def test_glossary_names_both_meanings_of_beta_and_phi(quick_book, browser):
    _open(browser, quick_book, "book/glossary", 1400)
    text = browser.find_element("css selector", "article").text
    for what in ("Newmark", "reliability index", "mode shape", "KL eigenfunction", "N·m²", "kg/m", "m²·s"):
        assert what in text, what
    rows = browser.execute_script("return document.querySelectorAll('article table tbody tr').length;")
    assert rows >= 60


def test_api_reference_documents_the_public_library(quick_book):
    import cranelib as cl

    pages = [p for p in sources.toc_pages(ROOT / "_toc.yml") if p.startswith("book/api")]
    assert len(pages) >= 9        # the index and one page per package
    text = "".join(_page(quick_book, p).read_text() for p in pages)
    for name in set(cl.__all__) - {"__version__", "INPUT_NAMES", "INPUT_UNITS"}:
        assert re.search(rf'id="cranelib\.\w+\.{name}"', text), f"cl.{name} is not documented"
    for target in ("cranelib.surrogate.Surrogate.export_json", "cranelib.surrogate.browser.evaluate",
                   "cranelib.studies.reliability.reliability", "cranelib.studies.uq.sobol_indices"):
        assert f'id="{target}"' in text, target
    index = (quick_book / "html" / "genindex.html").read_text()
    assert "CraneParams" in index and "export_json" in index


def test_cite_page_has_bibtex_for_the_paper_and_the_companion(quick_book):
    text = _page(quick_book, "book/cite").read_text()
    assert "@article{trinh2023" in _text(_page(quick_book, "book/cite"))
    assert "@misc{cranelib2026" in _text(_page(quick_book, "book/cite"))
    assert "howpublished" in _text(_page(quick_book, "book/cite"))
    assert "CITATION.cff" in text


# --------------------------------------------------------------------------- "What we learned"
def test_learned_page_follows_the_introduction_and_is_generated():
    pages = sources.toc_pages(ROOT / "_toc.yml")
    assert pages.index("book/learned") == 1 and "book/learned" in sources.GENERATED
    assert "book/learned" not in sources.toc_chapters(ROOT / "_toc.yml")


def test_learned_page_states_each_chapters_own_findings(quick_book):
    from builder import learned

    src = quick_book / "src" / "book"
    values = {c: learned.glued_values(src / f"{c}.ipynb") for c in learned.CHAPTERS}
    assert all(values.values()), "every chapter 9-13 glued its values"
    md = (src / "learned.md").read_text()
    assert md == learned.learned_page(values, "quick")
    assert "was not executed" not in md and "finds:" not in md, "every finding read its numbers"


def test_learned_page_fits_two_screens_and_links_every_chapter(quick_book, browser):
    _open(browser, quick_book, "book/learned", 1400)
    items = browser.execute_script("return Array.from(document.querySelectorAll('article li')).map(li => "
                                   "[li.textContent, Array.from(li.querySelectorAll('a')).map(a => a.href)]);")
    from builder import learned

    assert len(items) == len(learned.FINDINGS)
    from urllib.parse import unquote, urlparse

    for (text, hrefs), (label, chapter, _) in zip(items, learned.FINDINGS):
        # Sphinx's smart quotes render the label's ' as ’
        assert text.replace("\u2019", "'").startswith(label) and any(f"{chapter}.html" in h for h in hrefs), (text, hrefs)
        for h in hrefs:
            assert Path(unquote(urlparse(h).path)).is_file(), h
    height = browser.execute_script("return document.querySelector('article').getBoundingClientRect().height;")
    # issue 32: the page covers chapters 1-8 too (15 findings, 1630 px in the quick build of 2026-12-25): two screens
    assert height <= 2000, f"the findings take {height:.0f} px at 1400 px wide: more than two screens"


@pytest.mark.parametrize("stem", ["book/13_design", "book/14_fe"])
@pytest.mark.parametrize("theme", ["light", "dark"])
def test_output_tables_read_in_both_themes(quick_book, browser, stem, theme):
    """Every row of a chapter's output tables contrasts with its text, in the light and the dark theme (myst-nb's
    fixed light stripe once put light text on a light row in the dark theme)."""
    _open(browser, quick_book, stem, 1400)
    browser.execute_script(f"document.documentElement.dataset.theme = '{theme}';")
    rows = browser.execute_script("""
        const out = [];
        const bg = el => { for (; el; el = el.parentElement) { const c = getComputedStyle(el).backgroundColor;
                           if (c && !c.endsWith(', 0)') && c !== 'transparent') return c; } return 'rgb(255, 255, 255)'; };
        document.querySelectorAll('article div.cell_output tbody tr').forEach(tr => {
            const td = tr.querySelector('td'); if (td) out.push([getComputedStyle(td).color, bg(tr)]); });
        return out;""")
    assert rows, f"{stem}: no output table"
    lum = lambda c: sum(int(v) for v in re.findall(r"\d+", c)[:3]) / 765
    worst = min(abs(lum(fg) - lum(bg)) for fg, bg in rows)
    assert worst > 0.4, (theme, [r for r in rows if abs(lum(r[0]) - lum(r[1])) <= 0.4][:3])
