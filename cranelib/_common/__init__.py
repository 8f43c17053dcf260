"""The ground floor every folder may use: one-line input checks and the memory guard (:mod:`.validation`), the one
atomic writer (:mod:`.io`), the package's version (:mod:`.version`) and numba on first use (:mod:`.jit`). It imports
nothing else of cranelib."""
