"""Helpers shared by the file-format tests."""

import numpy as np


def rewrite_npz(src, dst, drop=(), **changes):
    """Copy the ``.npz`` at ``src`` to ``dst`` without the keys ``drop`` and with ``changes`` applied."""
    with np.load(src, allow_pickle=False) as f:
        d = {k: f[k] for k in f.files if k not in drop}
    d.update(changes)
    np.savez(dst, **d)
    return dst
