# Jupyter Book configuration of the cranelib companion. Build with `make book` (book/build.py): the
# chapters are executed by papermill beforehand, so Jupyter Book itself never executes anything.
title: "Crane dynamics via KL expansion and neural networks: a reproduction of Trinh (2023)"
author: cranelib
copyright: "2026"
logo: ""
only_build_toc_files: true
exclude_patterns: [_build, "**.ipynb_checkpoints", "book/profiles", "book/build.py", "book/builder", "book/README.md"]

execute:
  execute_notebooks: "off"   # book/build.py runs papermill; the staged notebooks already hold their outputs
  stderr_output: remove      # progress bars (tqdm) go to stderr: shown while building, not in the pages

parse:
  myst_enable_extensions: [colon_fence, dollarmath, amsmath]

bibtex_bibfiles:
  - book/references.bib

html:
  # the footer (licences, how to cite) is book/_templates/extra-footer.html: its link is resolved per page, so it
  # also works from the pages at the root of the site (genindex.html, search.html, py-modindex.html)
  use_edit_page_button: false
  use_repository_button: false
  use_issues_button: false
  use_multitoc_numbering: false
  home_page_in_navbar: true
  comments:
    hypothesis: false
    utterances: false

launch_buttons:          # nothing that needs the network
  notebook_interface: classic
  binderhub_url: ""
  jupyterhub_url: ""
  thebe: false
  colab_url: ""
  deepnote_url: ""

repository:
  url: ""
  path_to_book: ""
  branch: main

latex:
  latex_engine: pdflatex
  use_jupyterbook_latex: false

sphinx:
  config:
    # Jupyter Book's default extensions without sphinx_thebe: the book runs no kernel, and sphinx-thebe's inline
    # `const THEBE_JS_URL` (a CDN address) is emitted twice per page by Sphinx 7.4 (a body-only script added after
    # the builder starts is registered both as None and as ""), which the browser reports as a SyntaxError.
    # The API reference (book/api.md): autodoc reads the numpydoc docstrings through napoleon.
    extensions: [sphinx_togglebutton, sphinx_copybutton, myst_nb, jupyter_book, sphinx_comments, sphinx_external_toc,
                 sphinx.ext.intersphinx, sphinx_design, sphinx_book_theme, sphinx.ext.autodoc, sphinx.ext.autosummary,
                 sphinx.ext.napoleon, sphinxcontrib.bibtex]
    templates_path: [_templates]   # book/_templates, copied beside _static by book/build.py
    napoleon_google_docstring: false
    napoleon_numpy_docstring: true
    autodoc_member_order: bysource
    autodoc_typehints: none   # the docstrings give every type, with its unit
    # MathJax 2.7 served from html/_static/mathjax (book/build.py copies Debian's libjs-mathjax there), with
    # the CommonHTML output: its inline boxes sit on the text baseline, as the theme's CSS expects
    mathjax_path: mathjax/MathJax.js?config=TeX-AMS_CHTML
    myst_update_mathjax: false
    mathjax2_config:
      tex2jax:
        inlineMath: [["\\(", "\\)"]]
        displayMath: [["\\[", "\\]"]]
        processEscapes: true
      CommonHTML:
        linebreaks: {automatic: true}
        scale: 100
      showMathMenu: false
      messageStyle: none
    numfig: false            # captions name the paper's figure numbers instead
    nb_render_markdown_format: myst
    nb_merge_streams: true
    html_show_sourcelink: false
    html_copy_source: false  # no _sources/ copy of the notebooks (8 MB nobody links: the execution page offers them)
    html_context:
      default_mode: light    # pydata-sphinx-theme's mode; left empty it logs "Got invalid theme mode" on a first visit
    html_theme_options:
      search_bar_text: "Search this book..."
      use_download_button: false
      use_fullscreen_button: false
      repository_url: ""
      launch_buttons: {}
    intersphinx_mapping: {}
    suppress_warnings: ["myst.domains"]
