"""Figures: arrays in, a matplotlib Figure out; imports nothing of cranelib.

- :mod:`.paper`: the paper's figures and the verification plots (chapters 1–9);
- :mod:`.surrogates`: the regressors side by side (chapter 10);
- :mod:`.uq`: uncertainty quantification (chapter 11);
- :mod:`.sweep`: the sweep at scale (chapter 12);
- :mod:`.design`: the girder design under uncertainty (chapter 13);
- :mod:`.fe`: the OpenSees girder (chapter 14).
"""

try:  # figures import nothing of cranelib, not even its missing-extra helper: the same one-line message by hand
    import matplotlib  # noqa: F401
except ImportError:
    raise ImportError("cranelib.figures needs 'matplotlib', which is not installed; install the extra: "
                      "pip install 'cranelib[figures]' (or 'cranelib[all]')") from None

