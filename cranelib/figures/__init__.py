"""Figures: arrays in, a matplotlib Figure out; imports nothing of cranelib.

- :mod:`.paper`: the paper's figures and the verification plots (chapters 1–9);
- :mod:`.surrogates`: the regressors side by side (chapter 10);
- :mod:`.uq`: uncertainty quantification (chapter 11);
- :mod:`.sweep`: the sweep at scale (chapter 12).
"""

from .._validation import require

require("matplotlib", "figures", "cranelib.figures")

