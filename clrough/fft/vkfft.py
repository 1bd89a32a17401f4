"""VkFFT backend through ``pyvkfft.opencl``: both passes of the band-limited transform on
the device, so the heights never leave it (the host FFT's two passes, ``host.py``)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
import pyopencl as cl
import pyopencl.array as cl_array
from pyvkfft.opencl import VkFFTApp

from ..errors import ParameterError
from ..memory import COMPLEX64, FLOAT32, Buffers, Footprint

if TYPE_CHECKING:
    from ..device import Device


CHUNK_ROWS = 64  # rows per transform along x, in chunks aligned on the surface's rows


class VkFFT:
    """Inverse transforms on the device: along y over the kept columns in place, then the
    rows along x (complex-to-real) in chunks of ``CHUNK_ROWS`` rows; one cached plan per
    shape. Normalised by ``1/(nx ny)`` (VkFFT's ``norm=1``), as numpy's irfft2.

    Why fixed, aligned chunks: VkFFT's result for a row depends, in its last bits, on the
    batch around it (it pairs rows), so transforming each slab as one batch would make the
    heights depend on the memory plan's slab height. Rows ``k CHUNK_ROWS ..`` are always
    transformed together, so a surface has the same bits in any slabs.
    """

    name = "vkfft"
    band_limited = True
    on_device = True  # the kept columns are a device array

    def __init__(self, device: Device) -> None:
        self.device = device
        self._apps: dict[object, VkFFTApp] = {}  # by (ny, ncols) along y, by nx along x
        self._pad = cl.Kernel(device.program("spectrum"), "pad_columns")
        self.buffers = Buffers(device)  # the row pass's chunk, padded input and output

    def scratch(self, widths: Sequence[int], rows: int) -> Footprint:
        """Device bytes the row pass holds (for any slab height ``rows``): one chunk's
        zero-padded complex64 input and float32 output, of the widest of ``widths``. VkFFT's
        own temporary buffers, if a plan needs one, are not counted."""
        padded = CHUNK_ROWS * (max(widths) // 2 + 1) * COMPLEX64
        return Footprint(device=padded + CHUNK_ROWS * max(widths) * FLOAT32, largest=padded)

    def along_y(self, columns: cl_array.Array) -> cl_array.Array:
        """First pass, in place: inverse FFT along y (axis 0) of the kept columns (device,
        complex64, ``(ny, ncols)``), 1/ny."""
        if columns.shape not in self._apps:
            self._apps[columns.shape] = VkFFTApp(
                columns.shape, np.complex64, self.device.queue, ndim=1, axes=(0,), norm=1
            )
        self._apps[columns.shape].ifft(columns)
        return columns

    def rows(
        self, columns: cl_array.Array, nx: int, y0: int, y1: int, out: cl_array.Array
    ) -> cl_array.Array:
        """Second pass: rows y0 .. y1 - 1 of the heights, 1/nx, written into ``out`` (device,
        float32, ``(y1 - y0, nx)``); returns it."""
        if out.shape != (y1 - y0, nx) or out.dtype != np.float32:
            raise ParameterError("out", f"a float32 array of shape {(y1 - y0, nx)}", out.shape)
        for c0 in range(y0 // CHUNK_ROWS * CHUNK_ROWS, y1, CHUNK_ROWS):
            chunk = self._chunk(columns, nx, c0)
            r0, r1 = max(y0, c0), min(y1, c0 + CHUNK_ROWS)
            cl.enqueue_copy(
                self.device.queue,
                out.data,
                chunk.data,
                byte_count=(r1 - r0) * nx * FLOAT32,
                src_offset=(r0 - c0) * nx * FLOAT32,
                dst_offset=(r0 - y0) * nx * FLOAT32,
            )
        return out

    def _chunk(self, columns: cl_array.Array, nx: int, c0: int) -> cl_array.Array:
        """Rows c0 .. c0 + CHUNK_ROWS - 1 of the heights (device float32 scratch; the rows
        past the surface's end transform zeros)."""
        (ny, ncols), width = columns.shape, nx // 2 + 1
        padded = self.buffers.array("padded", (CHUNK_ROWS, width), np.complex64)
        heights = self.buffers.array("heights", (CHUNK_ROWS, nx), np.float32)
        self._pad(
            self.device.queue,
            (width, CHUNK_ROWS),
            None,
            columns.data,
            np.int32(ncols),
            np.int32(ny),
            np.int32(c0),
            padded.data,
            np.int32(width),
            np.int32(CHUNK_ROWS),
        )
        if nx not in self._apps:
            self._apps[nx] = VkFFTApp(
                (CHUNK_ROWS, nx),
                np.float32,
                self.device.queue,
                ndim=1,
                r2c=True,
                inplace=False,
                norm=1,
            )
        self._apps[nx].ifft(padded, heights)
        return heights
