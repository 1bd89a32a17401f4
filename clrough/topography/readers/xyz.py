"""``.xyz``: three columns x, y, z, one point per line, on a complete regular grid (the step
is read from the coordinates; a missing point is undefined, NaN)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..core import check_fits
from .text import HEADER

SUFFIXES = (".xyz",)


def read(path: Path) -> tuple[np.ndarray, dict]:
    """The heights of ``path`` on its grid, its steps, and the unit a ``# unit = ...``
    header line states."""
    data = np.loadtxt(path, comments="#", ndmin=2)
    if data.shape[1] != 3:
        raise ValueError(f"three columns x y z, not {data.shape[1]}")
    axes = [np.unique(data[:, c]) for c in (0, 1)]
    steps = []
    for values in axes:
        if len(values) < 2:
            raise ValueError("at least two distinct x and y")
        step = np.diff(values)
        if not np.allclose(step, step[0], rtol=1e-6, atol=0):
            raise ValueError("coordinates on a regular grid")
        steps.append(float((values[-1] - values[0]) / (len(values) - 1)))
    check_fits((len(axes[1]), len(axes[0])))
    ix = np.rint((data[:, 0] - axes[0][0]) / steps[0]).astype(int)
    iy = np.rint((data[:, 1] - axes[1][0]) / steps[1]).astype(int)
    flat = iy * len(axes[0]) + ix
    if np.unique(flat).size != flat.size:
        raise ValueError("each (x, y) point once (a point is repeated)")
    heights = np.full((len(axes[1]), len(axes[0])), np.nan)
    heights[iy, ix] = data[:, 2]
    return heights, {"dx": steps[0], "dy": steps[1], "unit": _xyz_unit(path)}


def _xyz_unit(path: Path) -> str | None:
    with open(path, encoding="utf-8") as f:
        for line in f:
            match = HEADER.match(line.strip())
            if match and match.group(1).lower() == "unit":
                return match.group(2)
    return None
