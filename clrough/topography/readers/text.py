"""``.txt``, ``.csv``, ``.dat``, ``.asc``: a matrix of heights, one row of the file per y
(``#`` comments; header lines ``# dx = 0.5``, ``# dy = 0.5``, ``# unit = um`` state the grid,
else ``dx``/``unit`` are given)."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

SUFFIXES = (".txt", ".csv", ".dat", ".asc")
HEADER = re.compile(r"#\s*(dx|dy|unit)\s*[=:]\s*(\S+)", re.IGNORECASE)
"""A header line stating the grid: ``# dx = 0.5``, ``# unit: um``."""


def read(path: Path) -> tuple[np.ndarray, dict]:
    """The heights of ``path`` and the grid its header lines state."""
    meta = {}
    with open(path, encoding="utf-8") as f:
        for line in f:
            match = HEADER.match(line.strip())
            if match:
                key, value = match.group(1).lower(), match.group(2)
                meta[key] = value if key == "unit" else float(value)
    delimiter = "," if path.suffix.lower() == ".csv" else None
    return np.loadtxt(path, comments="#", delimiter=delimiter, ndmin=2), meta
