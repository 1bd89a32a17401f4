"""Host backend: ``scipy.fft`` in single precision with worker threads (always there).

It takes band-limited spectra (fewer columns than ``nx//2 + 1``: the others are zero) and
transforms in two passes, along y over the stored columns, then along x row by row, so the
heights can be produced in slabs of rows without holding the whole surface.
"""

import os

import numpy as np
import pyopencl.array as cl_array
import scipy.fft


class HostFFT:
    """Copies the spectrum to the host, transforms with scipy, copies the heights back."""

    name = "scipy"
    band_limited = True

    def __init__(self, device, workers=None):
        self.device = device
        self.workers = workers or os.cpu_count()

    def irfft2(self, spectrum, shape):
        columns = self.along_y(spectrum.get(self.device.queue))
        return cl_array.to_device(self.device.queue, self.rows(columns, shape[1], 0, shape[0]))

    def along_y(self, spectrum):
        """First pass: inverse FFT along y (axis 0) of the stored columns, complex64, 1/ny."""
        return scipy.fft.ifft(spectrum, axis=0, workers=self.workers, overwrite_x=True)

    def rows(self, columns, nx, y0, y1):
        """Second pass: rows y0 .. y1 - 1 of the heights (float32, x contiguous), 1/nx."""
        z = scipy.fft.irfft(columns[y0:y1], n=nx, axis=1, workers=self.workers)
        return np.ascontiguousarray(z, dtype=np.float32)
