"""The solver's constants, without numba: the Newmark-β schemes, the kernels' status codes and the lanes' sizes.

The jitted kernels (:mod:`cranelib.physics.newmark`, :mod:`cranelib.physics.lanes`, which import numba) read
them from here, and so does everything that only describes a call (its checks, its messages, its files), so that
``import cranelib`` does not import numba (:mod:`cranelib.physics.solver` imports the kernels on first use).
"""

from __future__ import annotations

import numpy as np

#: The average-acceleration rule: β = 1/4, γ = 1/2.
BETA = 0.25
GAMMA = 0.5
#: Scheme names and the codes the kernels take (see :mod:`cranelib.physics.newmark`).
SCHEMES = {"implicit": 0, "paper": 1}
#: What a kernel's status code means (0: ok).
STATUS_MESSAGES = {
    1: "the state became non-finite (NaN or inf)",
    2: "Newton's iteration did not converge",
    3: "the swing angle left the physical range |theta| < pi/2",
    4: "the girder deflection grew beyond 1000 times the static deflection",
}
#: A configuration stops (status 4) when ``|w|`` exceeds this many static deflections ``(m_c + m_p) g L³ / (48 EI)``.
DEFLECTION_LIMIT = 1000.0

#: Configurations per SIMD block of :mod:`cranelib.physics.lanes`. The block size reaches the kernel as a run-time
#: value, so that LLVM's loop vectorizer (numba leaves the SLP vectorizer off) vectorizes the lane loops instead of
#: unrolling them; 32 lanes amortize the loop overhead (measured: 4, 8, 16, 32, 64, 128 lanes; 32 to 128 equal,
#: fewer slower).
LANES = 32
#: Largest number of modes the lanes' stack-allocated block supports (about 600 N bytes of stack per block).
MAX_MODES = 256
#: Bits of the lanes' ``keep``: which outputs are written.
KEEP_BITS = {"displacement": 1, "velocity": 2, "acceleration": 4, "theta": 8, "peak": 16}
#: Bit of ``keep`` (not an output name): the peak ``|w|`` and ``|theta|`` per configuration, what the model's
#: validity check needs, without either curve.
RANGE_BIT = 32


def newmark_constants(dt, beta=BETA, gamma=GAMMA):
    """The eight Newmark constants ``a0..a7`` (see :mod:`cranelib.physics.newmark`), for the time step ``dt`` (s)."""
    return np.array(
        [
            1.0 / (beta * dt * dt),
            gamma / (beta * dt),
            1.0 / (beta * dt),
            1.0 / (2.0 * beta) - 1.0,
            gamma / beta - 1.0,
            0.5 * dt * (gamma / beta - 2.0),
            dt * (1.0 - gamma),
            gamma * dt,
        ]
    )
