"""``.npz``: ``heights`` (or ``z``) ``[y, x]``, and optionally ``dx``, ``dy``, ``unit``."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ...io import read_npz

SUFFIXES = (".npz",)


def read(path: Path) -> tuple[np.ndarray, dict]:
    """The heights of ``path`` and the grid it states (``dx``, ``dy``, ``unit``, None where
    not)."""
    f = read_npz(path)
    key = "heights" if "heights" in f else "z"
    meta = {
        k: (str(f[k]) if k == "unit" else float(f[k])) if k in f else None
        for k in ("dx", "dy", "unit")
    }
    return f[key], meta
