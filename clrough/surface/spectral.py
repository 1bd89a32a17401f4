"""Gaussian topographies of a PSD model: the spectrum kernel (``kernels/spectrum.cl``), the
paper's amplitudes (Eq. A) and Philox phases, and an FFT backend (``clrough.fft``)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import pyopencl as cl
import pyopencl.array as cl_array

from .base import Shape, Source, split_seed

if TYPE_CHECKING:
    from ..device import Device
    from ..fft import Backend
    from ..model import Model


class SpectralSource(Source):
    """Gaussian topographies of a PSD :class:`~clrough.model.Model`: the spectrum kernel and an
    FFT backend ``fft`` (``clrough.fft``)."""

    model: Model

    def __init__(self, device: Device, model: Model, fft: Backend) -> None:
        super().__init__(device, model)
        self.fft = fft
        self._fill_spectrum = cl.Kernel(device.program("spectrum"), "fill_spectrum")  # reused

    @property
    def fft_name(self) -> str:
        """The backend's name."""
        return self.fft.name

    def spectrum(
        self,
        shape: Shape,
        seed: int,
        draw: int,
        surface: int,
        ncols: int | None = None,
        rows: tuple[int, int] | None = None,
        out: cl_array.Array | None = None,
    ) -> cl_array.Array:
        """Half spectrum (device, complex64, ``(rows, ncols)``; default ``(ny, nx//2 + 1)``).

        ``rows = (pos_rows, rows)`` as :meth:`BandSource.band_rows` gives; ``out`` a device
        array of that shape to fill instead of a new one. An inverse FFT normalised by
        ``1/(nx ny)`` makes it the heights.
        """
        ny, nx = shape
        ncols = nx // 2 + 1 if ncols is None else ncols
        pos_rows, nrows = (ny // 2 + 1, ny) if rows is None else rows
        psd, dx, band = self.model.surface_psd(surface), self.model.grid.dx, self.model.band(shape)
        if out is None:
            out = cl_array.empty(self.device.queue, (nrows, ncols), np.complex64)
        f32, i32, i64 = np.float32, np.int32, np.int64
        self._fill_spectrum(
            self.device.queue,
            (ncols, nrows),
            None,
            out.data,
            i32(nx),
            i32(ny),
            i32(ncols),
            i32(pos_rows),
            i32(nrows),
            f32(np.sqrt(nx * ny * psd.S0) / dx),
            f32(psd.kl**2),
            f32(1 / band.scale**2),
            f32(psd.alpha / 4),
            i64(band.wx),
            i64(band.wy),
            i64(band.q_lo),
            i64(band.q_hi),
            *split_seed(seed),
            np.uint32(draw),
            np.uint32(surface),
        )
        return out
