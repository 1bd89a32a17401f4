"""The plain numpy scan that every fast path is tested against."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from .base import check_shapes


def scan_reference(
    track: ArrayLike, slider: ArrayLike, contacts: bool = False
) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
    """d0 for every position (float32, ``track_nx - Ls + 1`` values).

    With ``contacts=True``, also the contact points, int32 ``(positions, 2)`` = (i, j):
    the first (j, i) in row-major order where the pair equals d0.
    """
    track = np.asarray(track, dtype=np.float32)
    slider = np.asarray(slider, dtype=np.float32)
    npos = check_shapes(track.shape, slider.shape)
    Ls = slider.shape[1]
    d0 = np.empty(npos, np.float32)
    at = np.empty((npos, 2), np.int32)
    for u in range(npos):
        diff = track[:, u : u + Ls] - slider
        d0[u] = diff.max() + np.float32(0)  # -0 -> +0
        j, i = divmod(int(np.flatnonzero(diff == d0[u])[0]), Ls)
        at[u] = i, j
    return (d0, at) if contacts else d0
