"""``.npy``: a 2-D array ``z[y, x]``; its step is given (``dx``, and ``unit``)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ...io import read_npy

SUFFIXES = (".npy",)


def read(path: Path) -> tuple[np.ndarray, dict]:
    """The heights of ``path`` and no grid (the caller gives it)."""
    return read_npy(path), {}
