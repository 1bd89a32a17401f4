"""clFFT's source: the whole half spectrum transformed at once on the device; the slabs are
its rows."""

from __future__ import annotations

from typing import TYPE_CHECKING

import pyopencl as cl
import pyopencl.array as cl_array

from ..memory import COMPLEX64, FLOAT32, Footprint
from .base import Key, Shape, Stream, Workspace
from .spectral import SpectralSource

if TYPE_CHECKING:
    from ..fft.clfft import ClFFT


class WholeSource(SpectralSource):
    """clFFT's form: the whole half spectrum transformed at once on the device."""

    fft: ClFFT
    streamed = False

    def stream_footprint(self, shape: Shape) -> Footprint:
        """The half spectrum and the surface, both on the device."""
        ny, nx = shape
        spectrum, heights = ny * (nx // 2 + 1) * COMPLEX64, ny * nx * FLOAT32
        return Footprint(device=spectrum + heights, largest=max(spectrum, heights))

    def _begin(self, shape: Shape, key: Key, workspace: Workspace | None) -> cl_array.Array:
        """The whole surface (device, float32)."""
        return self.fft.irfft2(self.spectrum(shape, *key), shape)

    def _slab(self, stream: Stream, y0: int, y1: int, out: cl_array.Array | None) -> cl_array.Array:
        whole, (ny, nx) = stream.held, stream.shape
        if out is None:
            return whole if (y0, y1) == (0, ny) else whole[y0:y1].copy()
        cl.enqueue_copy(
            self.device.queue,
            out.data,
            whole.data,
            byte_count=out.nbytes,
            src_offset=y0 * nx * FLOAT32,
        )
        return out
