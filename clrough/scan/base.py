"""What every scan strategy shares: the shape contract, the work record, the buffer pool.

A strategy (:class:`Scan` subclass) implements two hooks, ``_scan`` (device d0, contacts
and work of one slab) and ``_device_bytes`` (its buffers for a slab), and names the
accumulator of its slabs (``slabs.py``); the public methods ``__call__``,
:meth:`Scan.scan_slab`, :meth:`Scan.slabs` and :meth:`Scan.footprint` are built on them.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping
import dataclasses
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, ClassVar

import numpy as np
import pyopencl.array as cl_array

from ..errors import ParameterError
from ..memory import FLOAT32, Buffers, Footprint

if TYPE_CHECKING:
    from ..device import Device
    from ..model import Grid

MAX_ABS_HEIGHT = 1e38  # keeps every difference finite (kernels/scan.cl, kernels/bounds.cl)
LOWEST = -np.finfo(np.float32).max  # below every real pair: the prior of a first slab


def check_shapes(track_shape: tuple[int, ...], slider_shape: tuple[int, ...]) -> int:
    """Validate a (track, slider) pair of shapes; return the number of positions."""
    if len(slider_shape) != 2 or min(slider_shape) < 1:
        raise ParameterError("slider", "a non-empty 2-D array (rows, Ls)", slider_shape)
    (ny_t, nx_t), (ny_s, nx_s) = track_shape, slider_shape
    if ny_t != ny_s or nx_t < nx_s:
        raise ParameterError("track", f"of shape ({ny_s}, >= {nx_s})", track_shape)
    return nx_t - nx_s + 1


def refuse_out_of_range(counts) -> None:
    """Raise ParameterError naming the input (slider, track) with a nonzero count of heights
    that are NaN, infinite or beyond MAX_ABS_HEIGHT."""
    for name, count in zip(("slider", "track"), counts):
        if count:
            raise ParameterError(
                name,
                f"finite heights with |z| <= {MAX_ABS_HEIGHT:.0e}"
                " (it holds NaN, inf or larger values)",
            )


@dataclass(frozen=True)
class Work:
    """Work of scans: exact subtract-and-max pairs evaluated, the pairs brute force would
    evaluate for the same slabs, and (pruned scan) tile bounds and visits per level."""

    exact_pairs: int = 0
    brute_pairs: int = 0
    tiles: Mapping[str, int] = field(default_factory=dict)

    def __add__(self, other: Work) -> Work:
        tiles = {
            k: self.tiles.get(k, 0) + other.tiles.get(k, 0) for k in {**self.tiles, **other.tiles}
        }
        return Work(
            self.exact_pairs + other.exact_pairs, self.brute_pairs + other.brute_pairs, tiles
        )

    @property
    def fraction(self) -> float:
        """Exact pairs over brute-force pairs (1 for brute force)."""
        return self.exact_pairs / self.brute_pairs


def work_defines(counters: tuple[str, ...]) -> dict[str, int]:
    """Build options of a kernel's work counters (one uint64 each per work-item, in the order
    of ``counters``): ``WORK_<NAME>`` the index of each, ``WORK_COUNTERS`` their number."""
    return {
        **{f"WORK_{name.upper()}": k for k, name in enumerate(counters)},
        "WORK_COUNTERS": len(counters),
    }


@dataclass(frozen=True)
class ScanResult:
    """d0 (host float32, one per position), contact points (host int32 ``(positions, 2)`` =
    slider indices (i, j)) and the work done."""

    d0: np.ndarray
    contacts: np.ndarray
    work: Work
    HEIGHTS: ClassVar[tuple[str, ...]] = ("d0",)  # the fields in height units
    SLOPES: ClassVar[tuple[str, ...]] = ()  # in height units per grid step (a tilt's)

    def in_units(self, height: float, slope: float) -> ScanResult:
        """The result with its :attr:`HEIGHTS` divided by ``height`` and its :attr:`SLOPES`
        by ``slope``, each in its own precision (d0 by float32 division, as the units of Rq*
        have always been taken)."""
        units = {**dict.fromkeys(self.HEIGHTS, height), **dict.fromkeys(self.SLOPES, slope)}
        return dataclasses.replace(
            self,
            **{
                name: getattr(self, name) / getattr(self, name).dtype.type(unit)
                for name, unit in units.items()
            },
        )


class Scan(ABC):
    """Exact d0 and contact points of device-resident surfaces on one device.

    Subclasses implement ``_scan`` and ``_device_bytes``; see the module docstring.
    """

    method: ClassVar[str]
    slab_accumulator: ClassVar[type]  # SlabMax, or WholeSlab: the whole slider at once

    def __init__(self, device: Device):
        self.device = device
        self.buffers = Buffers(device)

    def __call__(self, track: cl_array.Array, slider: cl_array.Array) -> ScanResult:
        """d0, contacts and work of device arrays ``track`` (ny, nx) and ``slider`` (ny, Ls)."""
        npos = check_shapes(track.shape, slider.shape)
        return self.scan_slab(track, slider, np.full(npos, LOWEST, np.float32))

    def scan_slab(
        self, track: cl_array.Array, slider: cl_array.Array, prior: np.ndarray
    ) -> ScanResult:
        """d0, contacts (slab row indices) and work of one slab of rows, seeded by ``prior``
        (host float32 per position): valid where ``d0 > prior``."""
        npos = check_shapes(track.shape, slider.shape)
        d0, contacts, exact_pairs, tiles = self._scan(track, slider, npos, prior)
        work = Work(exact_pairs, npos * slider.shape[0] * slider.shape[1], tiles)
        return ScanResult(d0.get(), contacts.get(), work)

    def slabs(self, npos: int):
        """The accumulator of a draw's slabs of rows, over ``npos`` positions (an instance of
        :attr:`slab_accumulator`: :class:`~clrough.scan.SlabMax` or
        :class:`~clrough.scan.WholeSlab`)."""
        return self.slab_accumulator(self, npos)

    def footprint(self, grid: Grid, rows: int) -> Footprint:
        """Memory of the scan's buffers for a slab of ``rows`` rows of ``grid``."""
        return Footprint(device=self._device_bytes(rows, grid.Ls, grid.track_shape[1]))

    def _results(self, npos: int) -> tuple[cl_array.Array, cl_array.Array]:
        """The device d0 (float32) and contacts (int32 (npos, 2)) of a call."""
        return (
            self.buffers.array("d0", (npos,), np.float32),
            self.buffers.array("contacts", (npos, 2), np.int32),
        )

    @staticmethod
    def _result_bytes(npos: int) -> int:
        return npos * 3 * FLOAT32  # d0, contacts (i, j)

    @abstractmethod
    def _scan(self, track, slider, npos, prior):
        """``(d0, contacts, exact_pairs, tiles)``: device results valid where d0 > prior."""

    @abstractmethod
    def _device_bytes(self, ny: int, Ls: int, nx: int) -> int:
        """Device bytes of the buffers a slab of ``ny`` rows needs."""
