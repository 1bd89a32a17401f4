"""The device arrays that a run's slabs of slider and track rows are written into."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import pyopencl.array as cl_array

from ..memory import FLOAT32, Footprint

if TYPE_CHECKING:
    from ..device import Device
    from ..model import Grid


class SlabBuffers:
    """Device arrays (float32) of one slab of slider and track rows, made once and reused by
    every slab and draw. Sources of whole surfaces need none: their one slab is the surface.
    """

    def __init__(self, device: Device, streamed: bool) -> None:
        self.device, self.streamed = device, streamed
        self._arrays: tuple[cl_array.Array, ...] | None = None

    def footprint(self, grid: Grid, rows: int) -> Footprint:
        """Both surfaces' rows of a slab of ``rows`` rows, ``rows (nx + Ls) 4`` bytes."""
        if not self.streamed:
            return Footprint()
        nx = grid.track_shape[1]
        return Footprint(device=rows * (nx + grid.Ls) * FLOAT32, largest=rows * nx * FLOAT32)

    def arrays(self, grid: Grid, rows: int) -> tuple[cl_array.Array | None, ...]:
        """The slider's and the track's arrays of ``rows`` rows (None, None if not streamed)."""
        if not self.streamed:
            return None, None
        if self._arrays is None:
            self._arrays = tuple(
                cl_array.empty(self.device.queue, (rows, shape[1]), np.float32)
                for shape in (grid.slider_shape, grid.track_shape)
            )
        return self._arrays
