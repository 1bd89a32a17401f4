"""Branch and bound over slider tiles (``kernels/bounds.cl``): exact, and only the tiles
whose upper bound reaches the best exact pair so far are evaluated pair by pair.

Levels: fine tiles of points, coarse tiles of fine tiles, super tiles of coarse tiles (and
their strips: the super tile's rows x one coarse column). Per slab, column passes build the
:class:`Tables` of extremes that the bounds read; ``bb_scan`` then walks each run of
positions. Why every bound is safe in float32: see ``kernels/bounds.cl``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
import pyopencl.array as cl_array

from ..device import typed_kernel
from ..errors import ParameterError
from ..memory import FLOAT32
from .base import MAX_ABS_HEIGHT, Scan, refuse_out_of_range, work_defines
from .slabs import SlabMax

if TYPE_CHECKING:
    from ..device import Device

GROUP = 16  # positions per float16 in bb_scan
ANCHOR_BYTES = 8  # int2 (j, i)
WORK_COUNTERS = (
    "exact_pairs",
    "coarse_visits",
    "fine_visits",
    "super_visits",
    "coarse_bounds",
)  # per work-item of bb_scan (its WORK_<NAME>: work_defines)


def _cdiv(a: int, b: int) -> int:
    return -(-a // b)


class TileCounts(NamedTuple):
    """Tiles ``(along x, along y)`` per level on a slab of the slider."""

    fine: tuple[int, int]
    coarse: tuple[int, int]
    super: tuple[int, int]


@dataclass(frozen=True)
class Tiling:
    """Tile sizes of the pruned scan (each ``(x, y)``) and its work split.

    Parameters
    ----------
    fine : (int, int)
        Fine tile, slider points (columns, rows).
    coarse : (int, int)
        Coarse tile, fine tiles.
    super_tile : (int, int)
        Super tile, coarse tiles.
    run : int
        Consecutive positions per work-item (a multiple of 16); each position's search is
        seeded with the contacts of the 16 before it in the run.
    strips : bool
        Bound each super tile's strips before their coarse tiles.
    column_chunk : int
        Consecutive columns per work-item of the column passes that build the tables.
    """

    fine: tuple[int, int] = (8, 8)
    coarse: tuple[int, int] = (4, 4)
    super_tile: tuple[int, int] = (8, 8)
    run: int = 256
    strips: bool = True
    column_chunk: int = 1024

    def __post_init__(self):
        for name in ("fine", "coarse", "super_tile"):
            size = getattr(self, name)
            if not (len(size) == 2 and all(int(n) == n >= 1 for n in size)):
                raise ParameterError(name, "two integers >= 1 (x, y)", size)
            object.__setattr__(self, name, tuple(int(n) for n in size))
        if not (int(self.run) == self.run >= GROUP and self.run % GROUP == 0):
            raise ParameterError("run", f"a positive multiple of {GROUP}", self.run)
        if not int(self.column_chunk) == self.column_chunk >= 1:
            raise ParameterError("column_chunk", "an integer >= 1", self.column_chunk)

    @classmethod
    def for_shape(cls, kernel_shape: str, **fields) -> Tiling:
        """The default tiling of a kernel shape, with ``fields`` overriding it: ``cpu`` runs
        of 256 positions (a core each) and 1024-column chunks (long contiguous reads); ``gpu``
        runs of 16 (16 times the work-items) and one column per work-item (neighbouring
        work-items read neighbouring addresses)."""
        return cls(**{**SHAPE_DEFAULTS[kernel_shape], **fields})

    @property
    def coarse_points(self) -> tuple[int, int]:
        """Coarse tile, slider points (its width is the sliding-maximum window)."""
        return self.coarse[0] * self.fine[0], self.coarse[1] * self.fine[1]

    @property
    def super_points(self) -> tuple[int, int]:
        """Super tile, slider points."""
        x, y = self.coarse_points
        return self.super_tile[0] * x, self.super_tile[1] * y

    def counts(self, ny: int, Ls: int) -> TileCounts:
        """Tiles per level on an ``(ny, Ls)`` slab of the slider; edge tiles are smaller
        when a size does not divide."""
        fine = _cdiv(Ls, self.fine[0]), _cdiv(ny, self.fine[1])
        coarse = _cdiv(fine[0], self.coarse[0]), _cdiv(fine[1], self.coarse[1])
        supers = _cdiv(coarse[0], self.super_tile[0]), _cdiv(coarse[1], self.super_tile[1])
        return TileCounts(fine, coarse, supers)

    def defines(self) -> dict[str, int]:
        """Build options of ``kernels/bounds.cl`` (the tiles': ``kernels/tables.h``)."""
        (px, py), (cx, cy), (sx, sy) = self.fine, self.coarse, self.super_tile
        return {
            "FINE_X": px,
            "FINE_Y": py,
            "COARSE_X": cx,
            "COARSE_Y": cy,
            "SUPER_X": sx,
            "SUPER_Y": sy,
            "RUN": self.run,
            "STRIPS": int(self.strips),
            "CHUNK": self.column_chunk,
            "MAX_ABS_HEIGHT": f"{MAX_ABS_HEIGHT:.0e}f",
        }

    def as_dict(self) -> dict[str, list[int]]:
        """Tile sizes in slider points (x, y), as recorded in benchmark results."""
        return {
            "fine": list(self.fine),
            "coarse": list(self.coarse_points),
            "super": list(self.super_points),
        }


@dataclass(frozen=True)
class Tables:
    """Shapes of the per-slab tables the bounds read (float32, rows x columns), for an
    ``(ny, Ls)`` slab of the slider and ``nx`` track columns; the one source of both their
    allocation and their memory estimate.

    ``slider_min_*``/``track_max_*``: column extremes per fine, coarse or super row block;
    ``tile_min_*``: minima of coarse tiles, strips and super tiles; ``window_*``: sliding
    maxima of the track's column maxima over a coarse tile's width (coarse, strip) or a
    super tile's (super); ``anchors``: one slider point (j, i) per super tile.
    """

    shapes: dict[str, tuple[int, int]]
    anchors: int

    @classmethod
    def of(cls, tiling: Tiling, ny: int, Ls: int, nx: int) -> Tables:
        (_, nfy), (ncx, ncy), (nsx, nsy) = tiling.counts(ny, Ls)
        shapes = {
            "slider_min_fine": (nfy, Ls),
            "slider_min_coarse": (ncy, Ls),
            "track_max_fine": (nfy, nx),
            "track_max_coarse": (ncy, nx),
            "track_max_super": (nsy, nx),
            "window_coarse": (ncy, nx),
            "window_super": (nsy, nx),
            "window_strip": (nsy, nx),
            "tile_min_coarse": (ncy, ncx),
            "tile_min_strip": (nsy, ncx),
            "tile_min_super": (nsy, nsx),
        }
        return cls(shapes, nsx * nsy)

    @property
    def nbytes(self) -> int:
        return sum(r * c for r, c in self.shapes.values()) * FLOAT32 + self.anchors * ANCHOR_BYTES


SHAPE_DEFAULTS = {"cpu": {}, "gpu": {"run": GROUP, "column_chunk": 1}}  # Tiling.for_shape
# Work-group shape of the table passes: fixed, so PoCL builds each kernel once, not once per
# slab shape (~0.5 s each); they ignore work-items past their range
PASS_LOCAL = {"cpu": (16, 1), "gpu": (64, 1)}


class PrunedScan(Scan):
    """The branch-and-bound scan; the tile sizes are a :class:`Tiling` (or its fields as
    keywords, over the default of the device's kernel shape, :meth:`Tiling.for_shape`).
    Checks its inputs in the first column pass over each surface."""

    method = "pruned"
    slab_accumulator = SlabMax

    def __init__(self, device: Device, tiling: Tiling | None = None, **tiling_fields):
        super().__init__(device)
        if tiling is not None and tiling_fields:
            raise ParameterError("tiling", "a Tiling or its fields, not both", tiling_fields)
        shape = device.kernel_shape
        self.tiling = Tiling.for_shape(shape, **tiling_fields) if tiling is None else tiling
        program = device.program("bounds", **self.tiling.defines(), **work_defines(WORK_COUNTERS))
        self._column = {name: typed_kernel(program, name) for name in ("column_max", "column_min")}
        self._segment_min = typed_kernel(program, "segment_min")
        self._sliding_max = typed_kernel(program, "sliding_max")
        self._super_anchors = typed_kernel(program, "super_anchors")
        self._bb_scan = typed_kernel(program, "bb_scan")
        # cpu: one work-item per work-group, so runs spread over the cores (PoCL would put
        # a small global size in one work-group); gpu: the driver's choice
        self._run_local = (1,) if shape == "cpu" else None
        self._pass_local = PASS_LOCAL[shape]

    def _device_bytes(self, ny, Ls, nx):
        npos = nx - Ls + 1
        prior = npos * FLOAT32
        work = _cdiv(npos, self.tiling.run) * len(WORK_COUNTERS) * 8
        return self._result_bytes(npos) + prior + Tables.of(self.tiling, ny, Ls, nx).nbytes + work

    def _launch(self, kernel, size, *args):
        size = tuple(_cdiv(n, m) * m for n, m in zip(size, self._pass_local))
        kernel(self.device.queue, size, self._pass_local, *args)

    def _column_pass(self, which, z, rows, out, bad, surface):
        """``out[c, x]``: extreme (column_max/min) of ``z`` over row block ``c`` of ``rows``."""
        nr, n = z.shape
        size = (_cdiv(n, self.tiling.column_chunk), _cdiv(nr, rows))
        self._launch(self._column[which], size, z.data, n, nr, rows, out.data, bad.data, surface)

    def _per_segment(self, kernel, z, width, out):
        nr, n = z.shape
        self._launch(kernel, (_cdiv(n, width), nr), z.data, n, nr, width, out.data)

    def _table_arrays(self, ny, Ls, nx):
        """The device arrays of the slab's :class:`Tables` (by name) and of its anchors, on
        this scanner's buffers: after a scan of that shape they hold its tables."""
        tables = Tables.of(self.tiling, ny, Ls, nx)
        arrays = {
            name: self.buffers.array(name, shape, np.float32)
            for name, shape in tables.shapes.items()
        }
        return arrays, self.buffers.array("anchors", (tables.anchors, 2), np.int32)

    @staticmethod
    def _table_args(t: dict[str, cl_array.Array], counts: TileCounts) -> tuple:
        """The arguments ``TABLE_PARAMS`` of the searches (``kernels/tables.h``), in order:
        per level the tables ``t`` of :meth:`_table_arrays` and the tile ``counts``."""
        (nfx, nfy), (ncx, ncy), (nsx, nsy) = counts
        return (
            t["window_super"].data,
            t["tile_min_super"].data,
            nsx,
            nsy,
            t["window_strip"].data,
            t["tile_min_strip"].data,
            t["window_coarse"].data,
            t["tile_min_coarse"].data,
            ncx,
            ncy,
            t["track_max_coarse"].data,
            t["slider_min_coarse"].data,
            t["track_max_fine"].data,
            t["slider_min_fine"].data,
            nfx,
            nfy,
        )

    def _tables(self, track, slider, bad):
        """The slab's :class:`Tables` on the device (and anchors). Counts the out-of-range
        heights of (slider, track) into device int32 ``bad``: the first pass over each
        surface counts them; passes over tables derived from it add nothing."""
        (ny, Ls), nx = slider.shape, track.shape[1]
        t, anchors = self._table_arrays(ny, Ls, nx)
        tiling = self.tiling
        _, (ncx, ncy), (nsx, nsy) = tiling.counts(ny, Ls)
        (_, fine_y), (_, coarse_y), (super_x, super_y) = (
            tiling.fine,
            tiling.coarse,
            tiling.super_tile,
        )
        width, super_width = tiling.coarse_points[0], tiling.super_points[0]
        self._column_pass("column_min", slider, fine_y, t["slider_min_fine"], bad, 0)
        self._column_pass(
            "column_min", t["slider_min_fine"], coarse_y, t["slider_min_coarse"], bad, 0
        )
        self._per_segment(self._segment_min, t["slider_min_coarse"], width, t["tile_min_coarse"])
        self._column_pass("column_min", t["tile_min_coarse"], super_y, t["tile_min_strip"], bad, 0)
        self._per_segment(self._segment_min, t["tile_min_strip"], super_x, t["tile_min_super"])
        self._launch(
            self._super_anchors,
            (nsx, nsy),
            slider.data,
            Ls,
            ny,
            t["tile_min_coarse"].data,
            ncx,
            ncy,
            t["tile_min_super"].data,
            nsx,
            nsy,
            anchors.data,
        )
        self._column_pass("column_max", track, fine_y, t["track_max_fine"], bad, 1)
        self._column_pass(
            "column_max", t["track_max_fine"], coarse_y, t["track_max_coarse"], bad, 1
        )
        self._column_pass(
            "column_max", t["track_max_coarse"], super_y, t["track_max_super"], bad, 1
        )
        self._per_segment(self._sliding_max, t["track_max_coarse"], width, t["window_coarse"])
        self._per_segment(self._sliding_max, t["track_max_super"], super_width, t["window_super"])
        self._per_segment(self._sliding_max, t["track_max_super"], width, t["window_strip"])
        return t, anchors

    def _scan(self, track, slider, npos, prior):
        (ny, Ls), nx = slider.shape, track.shape[1]
        counts = self.tiling.counts(ny, Ls)
        prior_device = self.buffers.array("prior", (npos,), np.float32)
        prior_device.set(np.ascontiguousarray(prior, np.float32))
        bad = cl_array.zeros(self.device.queue, (2,), np.int32)
        t, anchors = self._tables(track, slider, bad)
        refuse_out_of_range(bad.get())
        d0, contacts = self._results(npos)
        items = _cdiv(npos, self.tiling.run)
        work = self.buffers.array("work", (items, len(WORK_COUNTERS)), np.uint64)
        self._bb_scan(
            self.device.queue,
            (items,),
            self._run_local,
            track.data,
            nx,
            slider.data,
            Ls,
            ny,
            *self._table_args(t, counts),
            anchors.data,
            prior_device.data,
            npos,
            d0.data,
            contacts.data,
            work.data,
        )
        totals = dict(zip(WORK_COUNTERS, (int(x) for x in work.get().sum(axis=0))))
        fine_per_coarse = self.tiling.coarse[0] * self.tiling.coarse[1]
        nsx, nsy = counts.super
        tiles = {
            "super_bounds": npos * nsx * nsy,
            "super_visits": totals["super_visits"],
            "coarse_bounds": totals["coarse_bounds"],
            "coarse_visits": totals["coarse_visits"],
            "fine_bounds": totals["coarse_visits"] * fine_per_coarse,
            "fine_visits": totals["fine_visits"],
        }
        return d0, contacts, totals["exact_pairs"], tiles
