"""The book's builder: executes the chapters of ``_toc.yml`` with papermill and renders the HTML with Jupyter Book
(``python book/build.py --profile ...``). It imports the library (:mod:`cranelib`); the library never imports it.

Modules, one concept each: :mod:`.sources` (what the book is built from), :mod:`.profiles` (the values each chapter
gets), :mod:`.schedule` (the order, reuse and Ctrl-C), :mod:`.chapter` (one chapter's run and stop), :mod:`.key`
and :mod:`.cache` (the executed-notebook cache), :mod:`.render` (the HTML), :mod:`.pages`, :mod:`.downloads` and
:mod:`.learned` (the pages it writes), :mod:`.stages` (:func:`build` in named stages, the command line).
"""

from .errors import BuildError
from .stages import build, main

__all__ = ["BuildError", "build", "main"]
