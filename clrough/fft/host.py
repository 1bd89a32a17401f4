"""Host backend: ``scipy.fft.irfft2`` in single precision with worker threads (always there)."""

import os

import numpy as np
import pyopencl.array as cl_array
import scipy.fft


class HostFFT:
    """Copies the spectrum to the host, transforms with scipy, copies the heights back."""

    name = "scipy"

    def __init__(self, device, workers=None):
        self.device = device
        self.workers = workers or os.cpu_count()

    def irfft2(self, spectrum, shape):
        z = self.irfft2_host(spectrum.get(self.device.queue), shape)
        return cl_array.to_device(self.device.queue, z)

    def irfft2_host(self, spectrum, shape):
        """The same transform on a host array, returning a host float32 array."""
        z = scipy.fft.irfft2(spectrum, s=shape, workers=self.workers)
        return np.ascontiguousarray(z, dtype=np.float32)
