"""Studies built on the surrogate and the solver; each imports its heavy dependencies itself.

- :mod:`.reproduce`: the paper's pipeline and its claims;
- :mod:`.comparison`: the regressors side by side (chapter 10);
- :mod:`.uq`: uncertainty quantification with the solver or a surrogate (chapter 11);
- :mod:`.tails`: surrogate variants (physics-scaled target, inputs, designs, ensembles) measured against the
  direct solver in the tails (issue 19);
- :mod:`.sweep`: the Dask Monte Carlo sweep, its Zarr store and KL study (chapter 12);
- :mod:`.design`, :mod:`.design_problem`, :mod:`.design_surrogate`: the girder designed under uncertainty (chapter 13).
"""
