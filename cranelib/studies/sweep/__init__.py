"""Large Monte Carlo sweeps (chapter 12): seeded blocks on Dask, a resumable Zarr store, the KL at scale.

- :mod:`.run`: :func:`sweep`, :func:`open_sweep` and the seeded blocks;
- :mod:`.store`: the Zarr store (chunks, moment nodes, settings);
- :mod:`.kl_study`: the KL of a sweep against the thousand-curve KL.
"""

from ..._common.validation import require

for _module in ("dask", "distributed", "zarr"):
    require(_module, "sweep", "cranelib.studies.sweep")

from .run import (QUANTITIES, SweepResult, SweepSetup, SweepSimulationError, block_inputs, block_seed, check_sweep,
                  completed_chunks, open_sweep, sweep)

__all__ = ["SweepSetup", "check_sweep", "sweep", "open_sweep", "completed_chunks", "block_seed", "block_inputs", "SweepResult",
           "SweepSimulationError", "QUANTITIES"]
