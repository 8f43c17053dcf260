"""Helpers for the book's chapters, imported by every chapter as ``from cranelib import book as bu``.

The package knows nothing of the physics: computations live in the library (:mod:`cranelib.paper.verification`,
:mod:`cranelib.paper.errata`, :mod:`cranelib.studies.reproduce`, ...), figures in :mod:`cranelib.figures.paper`. Here:

- :mod:`.params`: the chapter parameters (:data:`SPECS`) and the three-cell protocol (``start``,
  ``declare``, ``check``);
- :mod:`.glue`: glue and number formatting (numbers, text, figures into the prose; tables);
- :mod:`.artifacts`: files the chapters of one build pass each other (the Monte Carlo data, the trained
  surrogate, timings, results);
- :mod:`.scorecard`: the claims table of the scorecard chapter;
- :mod:`.wording`: sentences shared by several chapters, chosen from their numbers;
- :mod:`.chapters`: one module per chapter that needs its own sentences, selections or tables
  (``ch05_training``, ``ch10_surrogates``, ``ch11_uq``, ``ch12_scale``, ...).

Every chapter's "In short" box places its verdict with :func:`verdict_box`. The face exports what the chapters
use of this package only: the paper's numbers (:data:`cranelib.paper.numbers.PAPER`) and the pipeline
(:mod:`cranelib.studies.reproduce`) are imported from their own modules. What only the builder uses lives in
``book/builder/``.
"""

from .artifacts import (ChapterSurrogate, artifact_path, build_info, build_table, load_surrogate, monte_carlo, read_json,
                        results_for, save_surrogate, surrogate_for, surrogate_key, update_json, write_json,
                        cached_study)
from .glue import (VERDICT_KEY, Stopwatch, aligned_sum, crane_table, derivation_latex, figure_png, fmt_pct, fmt_sci, fmt_time, glue,
                   glue_all, glue_figure, glue_markdown, glue_paper, glue_text, markdown, plain, table, verdict_box)
from .params import (SPECS, ParameterError, Spec, chapter_crane, check, check_crane, check_split, check_values, crane_note,
                     crane_sigma, crane_spec, declare, parameter_errors, start, validate)
from .scorecard import CLAIM_NOTES, scorecard_notes, scorecard_table, scorecard_verdict

__all__ = [
    "SPECS", "Spec", "ParameterError", "start", "declare", "check", "check_crane", "validate",
    "glue", "glue_text", "glue_markdown", "glue_all", "glue_figure", "glue_paper", "figure_png", "markdown", "table", "plain",
    "fmt_sci", "fmt_pct", "fmt_time", "Stopwatch", "aligned_sum", "crane_table", "derivation_latex", "artifact_path", "read_json",
    "write_json", "update_json", "monte_carlo", "build_info", "build_table", "surrogate_key", "save_surrogate",
    "load_surrogate", "scorecard_table", "scorecard_notes", "CLAIM_NOTES", "verdict_box", "VERDICT_KEY",
    "parameter_errors", "check_split", "check_values", "chapter_crane", "crane_sigma", "crane_spec", "crane_note", "scorecard_verdict", "ChapterSurrogate", "surrogate_for", "results_for", "cached_study",
]
