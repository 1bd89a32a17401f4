"""VkFFT backend through ``pyvkfft.opencl``: the transform stays on the device."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import pyopencl.array as cl_array
from pyvkfft.opencl import VkFFTApp

if TYPE_CHECKING:
    from ..device import Device


class VkFFT:
    """Out-of-place complex-to-real inverse transform, one cached plan per shape."""

    name = "vkfft"
    band_limited = False

    def __init__(self, device: Device) -> None:
        self.device = device
        self._apps = {}

    def irfft2(self, spectrum: cl_array.Array, shape: tuple[int, int]) -> cl_array.Array:
        """The real field (device, float32, ``shape``) of the half spectrum (device, complex64)."""
        if shape not in self._apps:
            # norm=1: the inverse is scaled by 1/size, as numpy's irfft2.
            self._apps[shape] = VkFFTApp(shape, np.float32, self.device.queue, ndim=2,
                                         inplace=False, r2c=True, norm=1)
        z = cl_array.empty(self.device.queue, shape, np.float32)
        self._apps[shape].ifft(spectrum, z)
        return z
