"""Page weight (book/builder/slim.py): the Font Awesome subset keeps exactly the icons the pages name, and MathJax
keeps what the pages' configuration loads."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "book"))

from builder import slim  # noqa: E402

FA = ('!function(){var p={monero:[496,512,[],"f3d0","M352 384z"],github:[496,512,[],"f09b","M1 2z"]};bunker(p)}();'
      '!function(){var p={"magnifying-glass":[512,512,[128269,"search"],"f002","M416 208z"],'
      '"trash-can":[448,512,[61460,"trash-alt"],"f2ed",["M1z","M2z"]],0:[320,512,[],"30","M0 192z"],'
      'bars:[448,512,["navicon"],"f0c9","M0 96z"]};bunker(p)}();')


def test_used_icons_leave_out_styles_and_sizes():
    html = '<i class="fa-solid fa-magnifying-glass fa-lg"></i><span class="fa fa-bars"></span>'
    assert slim.used_icons([html, "x.classList.add('fa-xmark')"]) == {"magnifying-glass", "bars", "xmark"}


def test_subset_keeps_the_named_icons_and_their_aliases():
    out, kept = slim.subset_fontawesome(FA, {"search", "bars"})
    assert kept == 2 and '"magnifying-glass":[' in out and "bars:[" in out
    assert "monero" not in out and "trash-can" not in out and '0:[320' not in out
    assert out.count("bunker(p)") == 2 and out.startswith("!function(){var p={};bunker(p)}();")
    js = subprocess.run(["node", "-e", "global.bunker=()=>{};" + out], capture_output=True, text=True, timeout=30)
    assert js.returncode == 0, js.stderr          # still valid JavaScript


def test_subset_leaves_an_unknown_layout_whole():
    assert slim.subset_fontawesome("console.log(1)", {"bars"}) == ("console.log(1)", -1)
    broken = 'var p={bars:[448,512,["navicon"],"f0c9","M0 96z"]'   # never closed
    assert slim.subset_fontawesome(broken, {"bars"}) == (broken, -1)


def test_slim_site_and_prune_mathjax(tmp_path):
    html = tmp_path / "html"
    (html / "_static" / "scripts").mkdir(parents=True)
    (html / "_static" / "scripts" / "fontawesome.js").write_text(FA)
    (html / "_static" / "scripts" / "fontawesome.js.map").write_text("x" * 1000)
    (html / "index.html").write_text('<i class="fa-solid fa-bars"></i>')
    said = []
    assert slim.slim_site(html, say=said.append) > 1000 and not said
    text = (html / "_static" / "scripts" / "fontawesome.js").read_text()
    assert "bars:[" in text and "magnifying-glass" not in text and not list(html.rglob("*.map"))
    mj = tmp_path / "mathjax"
    for rel in ("MathJax.js", "config/TeX-AMS_CHTML.js", "config/TeX-AMS_SVG.js", "jax/output/CommonHTML/jax.js",
                "jax/output/SVG/jax.js", "fonts/HTML-CSS/TeX/woff/a.woff", "fonts/HTML-CSS/TeX/otf/a.otf",
                "localization/de/de.js", "extensions/MathMenu.js"):
        (mj / rel).parent.mkdir(parents=True, exist_ok=True)
        (mj / rel).write_text("x")
    slim.prune_mathjax(mj)
    left = sorted(str(p.relative_to(mj)) for p in mj.rglob("*") if p.is_file())
    assert left == ["MathJax.js", "config/TeX-AMS_CHTML.js", "extensions/MathMenu.js", "fonts/HTML-CSS/TeX/woff/a.woff",
                    "jax/output/CommonHTML/jax.js"]


def test_quantize_png_shrinks_a_plot_and_keeps_its_look(tmp_path):
    import numpy as np
    from matplotlib.figure import Figure
    from PIL import Image

    fig = Figure(figsize=(6, 4))
    ax = fig.subplots()
    x = np.linspace(0, 10, 2000)
    ax.plot(x, np.sin(3 * x) * np.exp(-x / 5), lw=1)
    ax.fill_between(x, -0.5, 0.5, alpha=0.2)
    path = tmp_path / "f.png"
    fig.savefig(path, dpi=110)
    before = np.asarray(Image.open(path).convert("RGB"), dtype=float)
    saved = slim.quantize_png(path)
    after = np.asarray(Image.open(path).convert("RGB"), dtype=float)
    assert saved > 0 and Image.open(path).mode == "P"
    assert before.shape == after.shape and np.abs(before - after).mean() < 2.0   # of 255: no visible change


def test_search_scripts_leave_every_page_but_the_search_page():
    page = ('<head>\n    <script src="../_static/searchtools.js"></script>\n    <script src="../_static/language_data.js">'
            '</script>\n    <script src="../searchindex.js"></script>\n  <script src="../_static/doctools.js?v=1">'
            '</script>\n</head>')
    out = slim.drop_search_scripts(page)
    assert "searchtools" not in out and "searchindex" not in out and "language_data" not in out
    assert '<script src="../_static/doctools.js?v=1"></script>' in out


def test_the_theme_runs_no_search_as_you_type():
    import configparser
    import importlib.util

    conf = Path(importlib.util.find_spec("pydata_sphinx_theme").origin).parent / "theme" / "pydata_sphinx_theme" / "theme.conf"
    cp = configparser.ConfigParser()
    cp.read(conf)
    assert cp["options"]["search_as_you_type"] == "False"   # else the dropped scripts would be needed
    assert "search_as_you_type" not in (ROOT / "_config.yml").read_text()


def test_figures_load_lazily_with_their_size(tmp_path):
    from PIL import Image

    (tmp_path / "_images").mkdir()
    Image.new("RGB", (300, 200), "white").save(tmp_path / "_images" / "a.png")
    page = tmp_path / "book" / "p.html"
    page.parent.mkdir()
    html = ('<img alt="x" src="../_images/a.png" style="width: 880px;" />'
            '<img src="../_images/missing.png" /><img src="../_images/a.png" loading="eager" />')
    out = slim.lazy_images(html, page)
    assert ('<img alt="x" src="../_images/a.png" style="width: 880px;" width="300" height="200" loading="lazy" '
            'decoding="async" />') in out
    assert '<img src="../_images/missing.png" />' in out and 'loading="eager"' in out and out.count('loading="lazy"') == 1


def test_icon_css_keeps_the_rules_of_the_icons_in_use():
    css = ('.fa-stack{x:1}.fa-0:before{content:"\\30 "}.fa-bars:before,.fa-navicon:before{content:"\\f0c9"}'
           '.fa-xmark:before{content:"\\f00d"}.fa-moon:before{content:"\\f186"}')
    out = slim.prune_icon_css(css, {"bars", "moon"})
    assert out == '.fa-stack{x:1}.fa-bars:before,.fa-navicon:before{content:"\\f0c9"}.fa-moon:before{content:"\\f186"}'
