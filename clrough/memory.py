"""Byte sizes, the memory footprint that each component of a run states for the plan, and
the pool of device buffers that components reuse.

Importing it loads no OpenCL (:mod:`clrough.analysis` takes ``MOMENTS_BLOCK_VALUES`` from
here, and the figures of stored data import that without pyopencl): :class:`Buffers` imports
pyopencl when it makes a buffer."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    import pyopencl as cl
    import pyopencl.array as cl_array

    from .device import Device

FLOAT32, COMPLEX64 = 4, 8  # bytes per value
MOMENTS_BLOCK_VALUES = 1 << 18
"""d0 values per block of draws in :func:`clrough.analysis.moments` (2 MiB of float64): its
working memory, which the plan counts."""


@dataclass(frozen=True)
class Footprint:
    """Memory (bytes) a component holds while a slab is made and scanned.

    ``host`` and ``device`` add up over components; ``largest`` is the largest single device
    buffer (checked against the device's ``max_mem_alloc_size``).
    """

    host: int = 0
    device: int = 0
    largest: int = 0

    def __add__(self, other: Footprint) -> Footprint:
        return Footprint(
            self.host + other.host, self.device + other.device, max(self.largest, other.largest)
        )


class Buffers:
    """Device buffers by name, reused across calls while large enough: later slabs and draws
    reuse memory instead of touching fresh pages (the largest slab's stays allocated)."""

    def __init__(self, device: Device):
        self.device = device
        self._buffers: dict[str, cl.Buffer] = {}

    def array(self, name: str, shape: tuple[int, ...], dtype) -> cl_array.Array:
        import pyopencl as cl
        import pyopencl.array as cl_array

        nbytes = max(1, int(np.prod(shape)) * np.dtype(dtype).itemsize)
        buffer = self._buffers.get(name)
        if buffer is None or buffer.size < nbytes:
            self._buffers[name] = None  # free the old one first
            buffer = self._buffers[name] = cl.Buffer(
                self.device.context, cl.mem_flags.READ_WRITE, nbytes
            )
        return cl_array.Array(self.device.queue, shape, dtype, data=buffer)

    @property
    def nbytes(self) -> int:
        """Bytes held now."""
        return sum(buffer.size for buffer in self._buffers.values())
