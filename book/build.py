#!/usr/bin/env python
"""Build the book: ``python book/build.py --profile paper`` (see :mod:`builder.stages`, ``book/builder/``)."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))  # the repository: cranelib
sys.path.insert(0, str(Path(__file__).resolve().parent))  # book/: the builder package

from builder.stages import leave, main  # noqa: E402

if __name__ == "__main__":
    leave(main())
