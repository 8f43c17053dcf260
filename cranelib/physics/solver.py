"""The compiled solver as the drivers see it: its kernels imported on first use, one per scheme, and the warm-up.

``import cranelib`` does not import numba (0.2 s) nor the kernels: :func:`run` imports them when a simulation
first needs one, and calls it through :func:`cranelib._common.jit.call` (a one-line notice on stderr when it has to be
compiled, a damaged numba cache repaired). Each kernel is compiled per scheme (the scheme is a constant of the
compiled code), so a first ``simulate`` compiles the implicit step only.
:func:`cranelib.physics.simulate.warmup` compiles them ahead (the install runs it).
"""

from __future__ import annotations

import time

from .._common import jit as _jit
from .schemes import SCHEMES

#: What each kernel is, for the notice: (the call it serves, compile time on a quiet core in s per scheme code).
#: Estimates (numba 0.61, AMD EPYC at 2.25 GHz, an empty cache): before the split both schemes took 4.9 s
#: (simulate) and 11 s (simulate_batch) at load 0.7; the split's shares were measured at load 3.5 (implicit
#: 13.4 s, then paper 6.6 s for simulate; 30.9 s and 18.1 s for simulate_batch). The notice scales them by the load.
KINDS = {"single": ("simulate", (3.5, 2.0)), "batch": ("simulate_batch, kernel='reference'", (5.0, 3.0)),
         "lanes": ("simulate_batch", (8.0, 4.5))}
_NAMES = {code: name for name, code in SCHEMES.items()}


def kernel(kind: str, scheme: int):
    """The jitted dispatcher of ``kind`` (:data:`KINDS`) for the scheme code ``scheme`` (imports numba)."""
    if kind == "lanes":
        from . import lanes  # numba: imported when a batch first runs

        return lanes.KERNELS[scheme]
    from . import newmark  # numba: imported when a simulation first runs

    return (newmark.SINGLE if kind == "single" else newmark.BATCH)[scheme]


def run(kind: str, scheme: int, *args):
    """Run the kernel ``kind`` of scheme ``scheme`` on ``args`` (its arguments without the scheme)."""
    call, seconds = KINDS[kind]
    what = f"the solver ({call}, {_NAMES[scheme]} scheme)"
    return _jit.call(kernel(kind, scheme), args, what, seconds[scheme])
