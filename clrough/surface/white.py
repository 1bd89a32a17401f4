"""White noise (:class:`~clrough.model.WhiteNoise`): independent heights drawn slab by slab
(``fill_white`` of ``kernels/spectrum.cl``)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import pyopencl as cl
import pyopencl.array as cl_array

from ..memory import Footprint
from .base import Shape, Source, Stream, split_seed

if TYPE_CHECKING:
    from ..device import Device
    from ..model import WhiteNoise


class WhiteSource(Source):
    """White noise (:class:`~clrough.model.WhiteNoise`): each slab's heights drawn directly."""

    def __init__(self, device: Device, model: WhiteNoise) -> None:
        super().__init__(device, model)
        self._fill_white = cl.Kernel(device.program("spectrum"), "fill_white")

    @property
    def fft_name(self) -> str:
        """None: the heights are drawn directly."""
        return "none (white noise)"

    def stream_footprint(self, shape: Shape) -> Footprint:
        """Nothing: there is no spectrum."""
        return Footprint()

    def _slab(self, stream: Stream, y0: int, y1: int, out: cl_array.Array | None) -> cl_array.Array:
        queue, nx = self.device.queue, stream.shape[1]
        out = cl_array.empty(queue, (y1 - y0, nx), np.float32) if out is None else out
        seed, draw, surface = stream.key
        self._fill_white(
            queue,
            (nx, y1 - y0),
            None,
            out.data,
            np.int32(nx),
            np.int32(y0),
            np.int32(y1),
            *split_seed(seed),
            np.uint32(draw),
            np.uint32(surface),
        )
        return out
