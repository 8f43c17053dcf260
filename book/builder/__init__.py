"""The book's builder: executes the chapters of ``_toc.yml`` with papermill and renders the HTML with Jupyter Book
(``python book/build.py --profile ...``). It imports the library (:mod:`cranelib`); the library never imports it."""
