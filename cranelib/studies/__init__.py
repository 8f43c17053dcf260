"""Studies built on the surrogate and the solver; each package imports its heavy dependencies itself and names what
others may use in its ``__init__``.

- :mod:`.reproduce`: the paper's pipeline and its claims;
- :mod:`.comparison`: the regressors side by side, their paired statistics and records on disk (chapter 10);
- :mod:`.uq`: uncertainty quantification with the solver or a surrogate (chapter 11);
- :mod:`.tails`: surrogate variants (physics-scaled target, inputs, designs, ensembles) measured against the
  direct solver in the tails, and the band check (chapter 11);
- :mod:`.reliability`: ``P(u_max > limit)`` by direct Monte Carlo, importance sampling or active learning, and the
  active-learning engine (chapter 11);
- :mod:`.sweep`: the Dask Monte Carlo sweep, its Zarr store and KL study (chapter 12);
- :mod:`.design`: the girder designed under uncertainty on the reliability engine (chapter 13).
"""
