"""The HTML: Jupyter Book over the staged sources (Sphinx warnings fail the build) and the local MathJax copied
beside the pages (no CDN)."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

from .errors import BuildError
from .slim import prune_mathjax, slim_site
from .sources import ROOT

MATHJAX_DEFAULT = Path("/usr/share/javascript/mathjax")


def find_mathjax() -> Path:
    env = os.environ.get("CRANELIB_MATHJAX_DIR")
    d = Path(env) if env else MATHJAX_DEFAULT
    if not (d / "MathJax.js").is_file() or not (d / "config" / "TeX-AMS_CHTML.js").is_file():
        raise BuildError(
            f"no local MathJax 2 found at {d} (MathJax.js and config/TeX-AMS_CHTML.js). The book "
            f"serves MathJax from a local copy so that it works offline. Install it with "
            f"`apt-get install libjs-mathjax` (Debian/Ubuntu), or point CRANELIB_MATHJAX_DIR at an unpacked "
            f"MathJax 2.7 folder."
        )
    return d


def copy_mathjax(src: Path, html: Path) -> Path:
    dst = html / "_static" / "mathjax"
    if dst.exists():
        shutil.rmtree(dst)
    ignore = shutil.ignore_patterns("unpacked", "test")  # the unminified duplicate and MathJax's own tests
    shutil.copytree(src, dst, ignore=ignore, symlinks=False)
    prune_mathjax(dst)   # the outputs, fonts and configurations the pages never load (book/builder/slim.py)
    return dst



def render(src_dir: Path, out_root: Path, logs: Path) -> float:
    """Run Jupyter Book on the staged sources; warnings fail the build."""
    build = out_root / "_build"
    for d in (build / "html", build / ".doctrees", build / "jupyter_execute"):
        if d.exists():
            shutil.rmtree(d)
    jb = Path(sys.executable).with_name("jupyter-book")
    cmd = [str(jb) if jb.exists() else "jupyter-book", "build", str(src_dir), "--path-output", str(out_root),
           "--builder", "html", "--all", "-W", "--keep-going"]
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True, env=dict(os.environ, PYTHONPATH=str(ROOT)))
    log = re.sub(r"\x1b\[[0-9;]*m", "", proc.stdout + proc.stderr)  # no terminal colours in the logs
    (logs / "sphinx.log").write_text(log)
    warnings = [ln for ln in log.splitlines() if re.search(r"\b(WARNING|ERROR|CRITICAL)\b", ln)]
    (logs / "sphinx-warnings.log").write_text("\n".join(warnings) + ("\n" if warnings else ""))
    if proc.returncode != 0 or warnings:
        shown = "\n  ".join(warnings[:20]) or log.strip()[-2000:]
        raise BuildError(f"Jupyter Book/Sphinx reported {len(warnings)} warning(s) (exit {proc.returncode}); "
                         f"the book must build cleanly:\n  {shown}\n  full log: {logs / 'sphinx.log'}")
    saved = slim_site(build / "html")   # page weight: Font Awesome's icons the pages use, no source maps
    print(f"book: the site slimmed by {saved / 1e6:.1f} MB (book/builder/slim.py)", flush=True)
    return time.perf_counter() - t0
