"""clFFT backend through ``gpyfft`` (Debian's python3-gpyfft): the transform stays on the device."""

import numpy as np
import pyopencl.array as cl_array
from gpyfft.fft import FFT


class ClFFT:
    """Hermitian-to-real inverse transform; clFFT scales the backward transform by 1/size."""

    name = "clfft"

    def __init__(self, device):
        self.device = device

    def irfft2(self, spectrum, shape):
        z = cl_array.empty(self.device.queue, shape, np.float32)
        # gpyfft's plan for real data is keyed on the real array; the spectrum is its input.
        plan = FFT(self.device.context, self.device.queue, spectrum, z, axes=(1, 0), real=True)
        (event,) = plan.enqueue(forward=False)
        event.wait()
        return z
