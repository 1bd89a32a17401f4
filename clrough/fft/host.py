"""Host backend: ``scipy.fft`` (pocketfft) in single precision, with threads (always there).

It takes band-limited spectra (fewer columns than ``nx//2 + 1``: the others are zero) and
transforms in two passes, along y over the stored columns, then along x row by row, so the
heights can be produced in slabs of rows without holding the whole surface. The row pass
shares chunks of rows among threads and writes them into the caller's array (a mapped device
buffer: on a CPU device the device memory itself). Each thread copies its chunk's columns
into a zero-padded buffer of its own, made once: padding a fresh array inside every call
(``irfft(x, n=nx)``) costs more than the transform itself.
"""

from __future__ import annotations

import os
import threading
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from typing import TYPE_CHECKING

import numpy as np
import scipy.fft

from ..errors import ParameterError
from ..memory import Footprint

if TYPE_CHECKING:
    from ..device import Device

# Rows per transform along x: a few MiB, so each thread's work stays in cache-sized pieces.
CHUNK_BYTES = 8 << 20
PADDED_SHAPES = 2  # row widths each thread keeps a padded buffer for: the slider's, the track's


class HostFFT:
    """Inverse transforms on the host, with ``workers`` threads (default: every core)."""

    name = "scipy"
    band_limited = True
    on_device = False  # the kept columns are a host array

    def __init__(self, device: Device, workers: int | None = None) -> None:
        self.device = device
        self.workers = workers or os.cpu_count()
        self._pool = ThreadPoolExecutor(self.workers)
        self._local = threading.local()  # each thread's zero-padded input, per nx

    def scratch(self, widths: Sequence[int], rows: int) -> Footprint:
        """Host bytes the row pass holds for slabs of ``rows`` rows of rows ``widths`` points
        wide (the slider's and the track's), once every thread has taken chunks of each:
        per thread a zero-padded input per width (complex64, kept) and a transform's output
        (float32, which its allocator keeps), of ``min(rows, CHUNK_BYTES / (4 nx))`` rows;
        and one more output while the last is copied out (measured, ``bench/plan.py``)."""
        padded = out = 0
        for nx in list(widths)[-PADDED_SHAPES:]:
            chunk = min(rows, max(1, CHUNK_BYTES // (nx * 4)))
            padded += chunk * (nx // 2 + 1) * 8
            out = max(out, chunk * nx * 4)
        return Footprint(host=self.workers * (padded + out) + out)

    def along_y(self, spectrum: np.ndarray) -> np.ndarray:
        """First pass: inverse FFT along y (axis 0) of the stored columns, complex64, 1/ny."""
        return scipy.fft.ifft(spectrum, axis=0, workers=self.workers, overwrite_x=True)

    def rows(self, columns: np.ndarray, nx: int, y0: int, y1: int, out: np.ndarray) -> np.ndarray:
        """Second pass: rows y0 .. y1 - 1 of the heights, 1/nx, written into ``out`` (a
        float32 ``(y1 - y0, nx)`` array, e.g. a mapped device buffer); returns it."""
        if out.shape != (y1 - y0, nx) or out.dtype != np.float32:
            raise ParameterError("out", f"a float32 array of shape {(y1 - y0, nx)}", out.shape)
        chunk = max(1, CHUNK_BYTES // (nx * 4))
        ncols = columns.shape[1]

        def transform(c0: int) -> None:
            c1 = min(c0 + chunk, y1)
            padded = self._padded(chunk, nx)[: c1 - c0]
            padded[:, :ncols] = columns[c0:c1]  # the other columns stay zero
            out[c0 - y0 : c1 - y0] = scipy.fft.irfft(padded, n=nx, axis=1, workers=1)

        for _ in self._pool.map(transform, range(y0, y1, chunk)):
            pass  # re-raises a worker's exception here
        return out

    def _padded(self, rows: int, nx: int) -> np.ndarray:
        """This thread's zero-filled ``(rows, nx//2 + 1)`` complex64 input buffer."""
        buffers = self._local.__dict__.setdefault("padded", {})
        if nx not in buffers:
            if len(buffers) == PADDED_SHAPES:
                del buffers[next(iter(buffers))]  # the oldest
            buffers[nx] = np.zeros((rows, nx // 2 + 1), np.complex64)
        return buffers[nx]
