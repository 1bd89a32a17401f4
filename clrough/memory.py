"""Byte sizes and the memory footprint that each component of a run states for the plan."""

from __future__ import annotations

from dataclasses import dataclass

FLOAT32, COMPLEX64 = 4, 8  # bytes per value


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
        return Footprint(self.host + other.host, self.device + other.device,
                         max(self.largest, other.largest))
