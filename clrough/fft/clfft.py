"""clFFT backend through ``gpyfft`` (Debian's python3-gpyfft): the transform stays on the device."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import pyopencl.array as cl_array
from gpyfft.fft import FFT

from ..errors import ParameterError

if TYPE_CHECKING:
    from ..device import Device

RADICES = (2, 3, 5, 7, 11, 13)


def clfft_supports(n: int) -> bool:
    """Whether clFFT can transform a length ``n``: its prime factors must all be radices."""
    for p in RADICES:
        while n % p == 0:
            n //= p
    return n == 1


class ClFFT:
    """Hermitian-to-real inverse transform, one cached plan per shape.

    clFFT scales the backward transform by 1/size, as numpy's irfft2.
    """

    name = "clfft"
    band_limited = False

    def __init__(self, device: Device) -> None:
        self.device = device
        self._plans = {}

    def irfft2(self, spectrum: cl_array.Array, shape: tuple[int, int]) -> cl_array.Array:
        """The real field (device, float32, ``shape``) of the half spectrum (device, complex64)."""
        if not all(clfft_supports(n) for n in shape):
            raise ParameterError(
                "fft",
                "scipy or vkfft for this grid: clFFT takes only sizes "
                f"whose prime factors are in {RADICES}",
                f"clfft on {shape}",
            )
        z = cl_array.empty(self.device.queue, shape, np.float32)
        if shape not in self._plans:
            self._plans[shape] = FFT(
                self.device.context, self.device.queue, spectrum, z, axes=(1, 0), real=True
            )
        (event,) = self._plans[shape].enqueue_arrays(spectrum, z, forward=False)
        event.wait()
        return z
