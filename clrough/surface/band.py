"""The band-limited backends' source (scipy, VkFFT): only the band of the spectrum, its
columns transformed along y once, each slab's rows along x into the slab's device array."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import pyopencl as cl
import pyopencl.array as cl_array

from ..memory import COMPLEX64, Footprint
from .base import Key, Shape, Stream, Workspace
from .spectral import SpectralSource

if TYPE_CHECKING:
    from ..fft.host import HostFFT
    from ..fft.vkfft import VkFFT
    from ..model import Grid


class BandSource(SpectralSource):
    """The band-limited backends' form: only the band of the spectrum is filled (columns
    ``|kx| <= ks``, rows ``|ky| <= ks``), transformed along y once per surface, then each slab
    along x into the slab's device array. With the host FFT the kept columns are on the host
    and the slab's array is mapped (on a CPU device the device memory itself); with VkFFT both
    passes run on the device.
    """

    fft: HostFFT | VkFFT

    def columns(self, shape: Shape) -> int:
        """Spectrum columns that hold the band ``|kx| <= ks``."""
        return min(shape[1] // 2 + 1, self.model.band(shape).columns)

    def band_rows(self, shape: Shape) -> tuple[int, int]:
        """``(pos_rows, rows)`` of the spectrum rows that hold the band ``|ky| <= ks``.

        The rows ``ky = 0 .. pos_rows - 1``, then ``ky = pos_rows - rows .. -1`` (see
        ``kernels/spectrum.cl``); all ``ny`` rows when the band reaches past half of them.
        """
        ny = shape[0]
        top = self.model.band(shape).rows
        return (ny // 2 + 1, ny) if 2 * top + 1 >= ny else (top + 1, 2 * top + 1)

    def stream_footprint(self, shape: Shape) -> Footprint:
        """The kept columns (host, or device with a device FFT) and, with the host FFT, the
        band (device)."""
        columns = shape[0] * self.columns(shape) * COMPLEX64
        if self.fft.on_device:
            return Footprint(device=columns, largest=columns)
        band = self.band_rows(shape)[1] * self.columns(shape) * COMPLEX64
        return Footprint(host=columns, device=band, largest=band)

    def footprint(self, grid: Grid, rows: int) -> Footprint:
        """Both streams, and the row pass's working memory for slabs of ``rows`` rows."""
        widths = (grid.slider_shape[1], grid.track_shape[1])
        return super().footprint(grid, rows) + self.fft.scratch(widths, min(rows, grid.Ls))

    def _begin(
        self, shape: Shape, key: Key, workspace: Workspace | None
    ) -> np.ndarray | cl_array.Array:
        """The band's columns transformed along y (complex64, ``(ny, ncols)``; host, or
        device with a device FFT)."""
        workspace = Workspace() if workspace is None else workspace  # its own, if not reused
        gather = self._device_columns if self.fft.on_device else self._band_columns
        return self.fft.along_y(gather(shape, key, workspace))

    def _device_columns(self, shape: Shape, key: Key, workspace: Workspace) -> cl_array.Array:
        """The kept spectrum columns on the device, every row (the kernel writes the zeros
        outside the band's rows: a twelfth of the spectrum, no copies)."""
        columns = workspace.array(
            "band",
            lambda s, t: cl_array.empty(self.device.queue, s, t),
            (shape[0], self.columns(shape)),
            np.complex64,
        )
        return self.spectrum(shape, *key, ncols=columns.shape[1], out=columns)

    def _band_columns(self, shape: Shape, key: Key, workspace: Workspace) -> np.ndarray:
        """The kept spectrum columns on the host, every row, zero outside the band's rows."""
        ny, queue = shape[0], self.device.queue
        ncols = self.columns(shape)
        pos_rows, nrows = self.band_rows(shape)
        band = workspace.array(
            "band", lambda s, t: cl_array.empty(queue, s, t), (nrows, ncols), np.complex64
        )
        columns = workspace.array("columns", np.empty, (ny, ncols), np.complex64)
        self.spectrum(shape, *key, ncols=ncols, rows=(pos_rows, nrows), out=band)
        negative = nrows - pos_rows
        cl.enqueue_copy(queue, columns[:pos_rows], band.data)
        if negative:
            cl.enqueue_copy(
                queue, columns[ny - negative :], band.data, src_offset=pos_rows * ncols * COMPLEX64
            )
        columns[pos_rows : ny - negative] = 0
        return columns

    def _slab(self, stream: Stream, y0: int, y1: int, out: cl_array.Array | None) -> cl_array.Array:
        queue, nx = self.device.queue, stream.shape[1]
        out = cl_array.empty(queue, (y1 - y0, nx), np.float32) if out is None else out
        if self.fft.on_device:
            return self.fft.rows(stream.held, nx, y0, y1, out=out)
        heights, _ = cl.enqueue_map_buffer(
            queue, out.data, cl.map_flags.WRITE_INVALIDATE_REGION, 0, out.shape, np.float32
        )
        try:  # on a CPU device the mapped buffer is the device memory itself: no copy
            self.fft.rows(stream.held, nx, y0, y1, out=heights)
        finally:
            heights.base.release(queue)
        return out
