"""d0 over slabs of rows, combined exactly."""

from __future__ import annotations

import numpy as np
import pyopencl.array as cl_array

from .base import LOWEST, Scan, ScanResult, Work


class SlabMax:
    """d0 and contacts over slabs of rows of one (track, slider) pair, combined exactly.

    Slabs are added in increasing row order; a slab's pair replaces the running result only
    if strictly greater, so ties keep the smaller j, as in one scan of the whole slider.
    """

    def __init__(self, scanner: Scan, npos: int):
        self.scanner = scanner
        self.d0 = np.full(npos, LOWEST, np.float32)
        self.contacts = np.zeros((npos, 2), np.int32)
        self.work = Work()

    def add(self, track: cl_array.Array, slider: cl_array.Array, y0: int) -> None:
        """Scan rows ``y0 .. y0 + ny - 1``: device ``track`` (ny, nx), ``slider`` (ny, Ls)."""
        slab = self.scanner.scan_slab(track, slider, self.d0)
        better = slab.d0 > self.d0
        slab.contacts[:, 1] += y0
        self.d0[better] = slab.d0[better]
        self.contacts[better] = slab.contacts[better]
        self.work += slab.work

    @property
    def result(self) -> ScanResult:
        """The slabs so far as one scan's result."""
        return ScanResult(self.d0, self.contacts, self.work)


class WholeSlab:
    """The accumulator of a strategy that scans the whole slider at once (the tilted
    slider): one slab, rows 0 .. ny - 1."""

    def __init__(self, scanner: Scan, npos: int):
        self.scanner, self.npos = scanner, npos
        self.result = None

    def add(self, track: cl_array.Array, slider: cl_array.Array, y0: int) -> None:
        if y0 != 0 or self.result is not None:
            raise RuntimeError(f"{self.scanner.method}: the whole slider in one slab only")
        self.result = self.scanner(track, slider)
