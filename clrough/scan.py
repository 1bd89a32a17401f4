"""The separation at single-point contact, ``d0[u] = max_ij track[j, i+u] - slider[j, i]``.

Heights in any unit, float32; positions u = 0 ... track_nx - Ls (one grid step each). The
slider is ``(ny, Ls)``: the whole square slider, or a slab of its rows scanned against the
same rows of the track (:class:`SlabMax` combines slabs exactly).
The contact point of position u is the slider point (i, j) of the maximum; among ties, the
smallest j, then the smallest i (the first in the slider's row-major order). d0 = -0 is
returned as +0.

Two exact methods give the same d0 and contacts, bit for bit:

- ``brute`` (``kernels/scan.cl``): every one of the ``positions * Ls**2`` pairs;
- ``pruned`` (``kernels/bounds.cl``, the default): upper bounds of the pairs of slider tiles
  (super tiles, their strips, coarse tiles, then fine tiles inside the survivors) against a
  lower bound made of exact pairs; only tiles whose bound reaches it (ties kept) are
  evaluated exactly.

:func:`scan_reference` is the plain numpy twin that every fast path is tested against.
"""

from dataclasses import dataclass

import numpy as np
import pyopencl as cl
import pyopencl.array as cl_array
from pyopencl.reduction import ReductionKernel

from .errors import ParameterError
from .memory import Footprint

METHODS = ("pruned", "brute")
WORK_GROUP = 32
SPAN = WORK_GROUP * 16  # positions per work-group: WG work-items x float16
MAX_ABS_HEIGHT = 1e38  # keeps every difference finite (kernels/scan.cl)


def check_shapes(track_shape, slider_shape):
    """Validate a (track, slider) pair of shapes; return the number of positions."""
    if len(slider_shape) != 2 or min(slider_shape) < 1:
        raise ParameterError("slider", "a non-empty 2-D array (rows, Ls)", slider_shape)
    (ny_t, nx_t), (ny_s, nx_s) = track_shape, slider_shape
    if ny_t != ny_s or nx_t < nx_s:
        raise ParameterError("track", f"of shape ({ny_s}, >= {nx_s})", track_shape)
    return nx_t - nx_s + 1


def refuse_out_of_range(counts):
    """Raise ParameterError naming the input (slider, track) with a nonzero count of heights
    that are NaN, infinite or beyond MAX_ABS_HEIGHT."""
    for name, count in zip(("slider", "track"), counts):
        if count:
            raise ParameterError(name, f"finite heights with |z| <= {MAX_ABS_HEIGHT:.0e}"
                                 " (it holds NaN, inf or larger values)")


def scan_reference(track, slider, contacts=False):
    """Numpy twin: d0 for every position (float32, ``track_nx - Ls + 1`` values).

    With ``contacts=True``, also the contact points, int32 ``(positions, 2)`` = (i, j):
    the first (j, i) in row-major order where the pair equals d0.
    """
    track = np.asarray(track, dtype=np.float32)
    slider = np.asarray(slider, dtype=np.float32)
    npos = check_shapes(track.shape, slider.shape)
    Ls = slider.shape[1]
    d0 = np.empty(npos, np.float32)
    at = np.empty((npos, 2), np.int32)
    for u in range(npos):
        diff = track[:, u:u + Ls] - slider
        d0[u] = diff.max() + np.float32(0)  # -0 -> +0
        j, i = divmod(int(np.flatnonzero(diff == d0[u])[0]), Ls)
        at[u] = i, j
    return (d0, at) if contacts else d0


def band_layout(npos, Ls, compute_units):
    """(position blocks, row bands, rows per band): about 8 work-groups per compute unit."""
    blocks = -(-npos // SPAN)
    bands = min(Ls, max(1, -(-8 * compute_units // blocks)))
    rows_per_band = -(-Ls // bands)
    return blocks, -(-Ls // rows_per_band), rows_per_band


FINE = (8, 8)       # (p, q): columns and rows of a fine tile, slider points
COARSE = (4, 4)     # (KP, KQ): fine tiles per coarse tile along x and y
SUPER = (8, 8)      # (KS, KT): coarse tiles per super tile along x and y
RUN = 256           # consecutive positions per work-item of the pruned scan (a multiple of 16)
COLUMN_CHUNK = 1024  # columns per work-item of the column passes


@dataclass(frozen=True)
class Tiles:
    """Tiling of an (ny, Ls) slider: fine tiles of p x q points, coarse tiles of KP x KQ fine
    tiles, super tiles of KS x KT coarse tiles. Edge tiles are smaller when Ls or ny is not a
    multiple; counts are along (x, y)."""

    Ls: int
    ny: int
    p: int = FINE[0]
    q: int = FINE[1]
    KP: int = COARSE[0]
    KQ: int = COARSE[1]
    KS: int = SUPER[0]
    KT: int = SUPER[1]

    @property
    def fine(self):
        return -(-self.Ls // self.p), -(-self.ny // self.q)

    @property
    def coarse(self):
        nfx, nfy = self.fine
        return -(-nfx // self.KP), -(-nfy // self.KQ)

    @property
    def super(self):
        ncx, ncy = self.coarse
        return -(-ncx // self.KS), -(-ncy // self.KT)

    @property
    def P(self):
        """Width of a coarse tile, slider points (its sliding-maximum window)."""
        return self.KP * self.p

    @property
    def PS(self):
        """Width of a super tile, slider points (its sliding-maximum window)."""
        return self.KS * self.P


class Scanner:
    """d0 and contact points of device-resident surfaces on one device, by the method named.

    Parameters
    ----------
    device : clrough.device.Device
    method : {"pruned", "brute"}
        Both are exact and give identical results; ``pruned`` skips the tiles that cannot
        hold the maximum.
    fine, coarse, super : (int, int), optional
        Pruned scan only: fine tile (p, q) in slider points, coarse tile in fine tiles, super
        tile in coarse tiles.
    strips : bool, optional
        Pruned scan only: bound each super tile's strips (its rows x one coarse column of
        tiles) before their coarse tiles.
    run : int, optional
        Pruned scan only: consecutive positions per work-item (multiple of 16); each
        position's search is seeded with the contacts of the 16 before it in the run.

    Attributes
    ----------
    pairs_evaluated : int
        Exact subtract-and-max pairs evaluated by all calls (for the pruned scan, the pairs
        of the tiles it visits and those that seed its search).
    brute_pairs_total : int
        The pairs brute force would have evaluated for the same calls.
    last_stats : dict
        Work of the last call: exact pairs, tile bounds and survivors per level, method used.
    """

    def __init__(self, device, method="pruned", fine=FINE, coarse=COARSE, run=RUN,
                 super=SUPER, strips=True):
        if method not in METHODS:
            raise ParameterError("--scan", f"one of {', '.join(METHODS)}", method)
        self.device = device
        self.method = method
        self.fine, self.coarse, self.run = tuple(fine), tuple(coarse), int(run)
        self.super = tuple(super)
        # CPU: one work-item per work-group, so runs spread over the cores (PoCL would put a
        # small global size in one work-group); GPU: the driver's choice.
        self._local = None if device.is_gpu else (1,)
        if self.run < 16 or self.run % 16:
            raise ParameterError("run", "a positive multiple of 16", run)
        self.program = device.program("scan", WG=WORK_GROUP)
        self._count_out_of_range = ReductionKernel(
            device.context, np.int64, neutral="0", reduce_expr="a+b",
            map_expr=f"fabs(x[i]) <= {MAX_ABS_HEIGHT:.0e}f ? 0 : 1",
            arguments="__global const float *x")
        self._scan_brute = cl.Kernel(self.program, "scan_brute")
        self._reduce_bands = cl.Kernel(self.program, "reduce_bands")
        if method == "pruned":
            bounds = device.program("bounds", STRIPS=int(strips),
                                    MAX_ABS_HEIGHT=f"{MAX_ABS_HEIGHT:.0e}f",
                                    CHUNK=COLUMN_CHUNK)
            self._k = {name: cl.Kernel(bounds, name) for name in (
                "column_max", "column_min", "segment_min", "super_anchors", "sliding_max",
                "bb_scan")}
        self.pairs_evaluated = 0
        self.brute_pairs_total = 0
        self.last_stats = {}
        self._buffers = {}

    def __call__(self, track, slider, contacts=False):
        """d0 (host float32, one per position) of device arrays ``track`` (ny, nx) and
        ``slider`` (ny, Ls); with ``contacts=True`` also the contact points, host int32
        ``(positions, 2)`` = slider indices (i, j)."""
        slabs = SlabMax(self, check_shapes(track.shape, slider.shape))
        slabs.add(track, slider, 0)
        return (slabs.d0, slabs.contacts) if contacts else slabs.d0

    def scan_slab(self, track, slider, prior):
        """Host (d0, contacts) of one slab, seeded by ``prior`` (host float32 per position):
        valid where ``d0 > prior``, the rows' own maximum and contact (slab row indices)."""
        npos = check_shapes(track.shape, slider.shape)
        if self.method == "pruned":
            d0, at, stats = self._pruned(track, slider, npos, prior)
        else:  # the pruned scan checks its inputs in its own first passes over them
            refuse_out_of_range([self._count_out_of_range(z).get() for z in (slider, track)])
            d0, at, stats = self._brute(track, slider, npos)
        self.last_stats = stats
        self.pairs_evaluated += stats["exact_pairs"]
        self.brute_pairs_total += self.pairs(track.shape, slider.shape)
        return d0.get(), at.get()

    def footprint(self, grid, rows):
        """Memory of the scan's buffers for a slab of ``rows`` rows of ``grid``."""
        return Footprint(device=self.device_bytes(rows, grid.Ls, grid.track_shape[1]))

    def device_bytes(self, ny, Ls, nx):
        """Device memory (bytes) of the buffers one slab of ``ny`` rows needs."""
        npos = nx - Ls + 1
        per_position = npos * 4 * 4  # d0, contacts (2), prior
        if self.method == "brute":
            _, bands, _ = band_layout(npos, ny, self.device.cl_device.max_compute_units)
            return per_position + bands * npos * 8
        tiles = self._tiles(ny, Ls)
        (_, nfy), (ncx, ncy), (nsx, nsy) = tiles.fine, tiles.coarse, tiles.super
        return (per_position + (nfy * nx + 2 * ncy * nx + 3 * nsy * nx + (nfy + ncy) * Ls) * 4
                + (ncx * ncy + ncx * nsy) * 4 + nsx * nsy * 12
                + -(-npos // self.run) * 40)

    def _array(self, name, shape, dtype):
        """Device array for the scan's buffer ``name``, on the buffer of the last call when it
        is large enough: later slabs and draws reuse memory instead of touching fresh pages
        (``device_bytes`` of the largest slab stays allocated while the Scanner lives)."""
        nbytes = max(1, int(np.prod(shape)) * np.dtype(dtype).itemsize)
        buffer = self._buffers.get(name)
        if buffer is None or buffer.size < nbytes:
            self._buffers[name] = None  # free the old one first
            buffer = self._buffers[name] = cl.Buffer(self.device.context,
                                                     cl.mem_flags.READ_WRITE, nbytes)
        return cl_array.Array(self.device.queue, shape, dtype, data=buffer)

    def _tiles(self, ny, Ls):
        return Tiles(Ls, ny, *self.fine, *self.coarse, *self.super)

    def pairs(self, track_shape, slider_shape):
        """Subtract-and-max pairs of a brute-force scan: positions * ny * Ls."""
        return check_shapes(track_shape, slider_shape) * slider_shape[0] * slider_shape[1]

    # --- brute force ----------------------------------------------------------------------

    def _brute(self, track, slider, npos):
        """Every pair (kernels/scan.cl): device d0, contacts and the work done."""
        (ny, Ls), track_nx = slider.shape, track.shape[1]
        blocks, bands, rows_per_band = band_layout(npos, ny, self.device.cl_device.max_compute_units)
        queue = self.device.queue
        partial = self._array("partial", (bands, npos), np.float32)
        partial_row = self._array("partial_row", (bands, npos), np.int32)
        self._scan_brute(
            queue, (blocks * WORK_GROUP, bands), (WORK_GROUP, 1),
            track.data, np.int32(track_nx), slider.data, np.int32(Ls), np.int32(ny),
            np.int32(npos), np.int32(rows_per_band), partial.data, partial_row.data)
        d0 = self._array("d0", (npos,), np.float32)
        at = self._array("contacts", (npos, 2), np.int32)
        self._reduce_bands(queue, (npos,), None, partial.data, partial_row.data,
                           np.int32(bands), np.int32(npos), track.data, np.int32(track_nx),
                           slider.data, np.int32(Ls), d0.data, at.data)
        return d0, at, {"method": "brute", "exact_pairs": npos * ny * Ls}

    # --- pruned ---------------------------------------------------------------------------

    def _tables(self, track, slider, tiles, bad):
        """Per-draw tables (device): column minima of the slider and column maxima of the
        track per fine and coarse row block, the coarse tiles' minima and their minima per
        super row block (strips) and per super tile, the super tiles' anchors, and the
        sliding maxima ``wc`` (coarse row blocks x track columns, window P), ``ws`` and
        ``wst`` (super row blocks, windows PS and P). Counts the out-of-range heights of
        (slider, track) into device int32 ``bad``."""
        queue, k = self.device.queue, self._k
        (ny, Ls), nx = slider.shape, track.shape[1]
        (_, nfy), (ncx, ncy), (nsx, nsy) = tiles.fine, tiles.coarse, tiles.super
        i32 = np.int32
        shapes = {"scol": (nfy, Ls), "scol_c": (ncy, Ls), "tcol": (nfy, nx),
                  "tcol_c": (ncy, nx), "tcol_s": (nsy, nx), "wc": (ncy, nx), "ws": (nsy, nx),
                  "wst": (nsy, nx), "smin_c": (ncy, ncx), "smin_st": (nsy, ncx),
                  "smin_s": (nsy, nsx)}
        t = {name: self._array(name, shape, np.float32) for name, shape in shapes.items()}
        t["anchor_s"] = self._array("anchor_s", (nsy * nsx, 2), np.int32)

        def launch(name, size, *args):
            # CPU: a fixed work-group shape, so PoCL builds each kernel once, not once per
            # slab shape (~0.5 s each); the kernels ignore the work-items past their range
            local = None if self.device.is_gpu else (16, 1)
            if local:
                size = (-(-size[0] // 16) * 16, size[1])
            k[name](queue, size, local, *args)

        def column(name, z, rows, out, which):  # z's extreme per block of rows
            nr, n = z.shape
            launch(name, (-(-n // COLUMN_CHUNK), -(-nr // rows)), z.data, i32(n), i32(nr),
                   i32(rows), t[out].data, bad.data, i32(which))

        def segments(z, w, out):  # z's minimum per segment of w columns
            nr, n = z.shape
            launch("segment_min", (-(-n // w), nr), z.data, i32(n), i32(nr), i32(w),
                   t[out].data)

        def sliding(z, w, out):
            nr, n = z.shape
            launch("sliding_max", (-(-n // w), nr), z.data, i32(n), i32(nr), i32(w),
                   t[out].data)

        # the first pass over each surface counts its out-of-range heights: bad[0] slider,
        # bad[1] track; the passes over tables derived from it count into the same slot
        # (they add nothing)
        column("column_min", slider, tiles.q, "scol", 0)
        column("column_min", t["scol"], tiles.KQ, "scol_c", 0)
        segments(t["scol_c"], tiles.P, "smin_c")
        column("column_min", t["smin_c"], tiles.KT, "smin_st", 0)
        segments(t["smin_st"], tiles.KS, "smin_s")
        launch("super_anchors", (nsx, nsy), slider.data, i32(Ls), i32(ny), t["smin_c"].data,
               i32(ncx), i32(ncy), t["smin_s"].data, i32(nsx), i32(nsy), i32(tiles.KS),
               i32(tiles.KT), i32(tiles.P), i32(tiles.KQ * tiles.q), t["anchor_s"].data)
        column("column_max", track, tiles.q, "tcol", 1)
        column("column_max", t["tcol"], tiles.KQ, "tcol_c", 1)
        column("column_max", t["tcol_c"], tiles.KT, "tcol_s", 1)
        sliding(t["tcol_c"], tiles.P, "wc")
        sliding(t["tcol_s"], tiles.PS, "ws")
        sliding(t["tcol_s"], tiles.P, "wst")
        return t

    def _pruned(self, track, slider, npos, prior):
        """Branch and bound over tiles (kernels/bounds.cl): device d0, contacts and work."""
        queue = self.device.queue
        (ny, Ls), nx = slider.shape, track.shape[1]
        tiles = self._tiles(ny, Ls)
        prior_host = np.ascontiguousarray(prior, np.float32)
        prior = self._array("prior", prior_host.shape, np.float32)
        prior.set(prior_host)
        (nfx, nfy), (ncx, ncy), (nsx, nsy) = tiles.fine, tiles.coarse, tiles.super
        bad = cl_array.zeros(queue, (2,), np.int32)
        t = self._tables(track, slider, tiles, bad)
        refuse_out_of_range(bad.get())
        d0 = self._array("d0", (npos,), np.float32)
        at = self._array("contacts", (npos, 2), np.int32)
        run = self.run
        items = -(-npos // run)
        work = self._array("work", (items, 5), np.uint64)
        i32 = np.int32
        self._k["bb_scan"](
            queue, (items,), self._local, track.data, i32(nx), slider.data, i32(Ls), i32(ny),
            prior.data, t["ws"].data, t["smin_s"].data, t["anchor_s"].data, i32(nsx), i32(nsy),
            i32(tiles.KS), i32(tiles.KT), t["wst"].data, t["smin_st"].data, t["wc"].data, t["smin_c"].data, i32(ncx), i32(ncy),
            t["tcol_c"].data, t["scol_c"].data, t["tcol"].data,
            t["scol"].data, i32(tiles.p), i32(tiles.q), i32(nfx), i32(nfy), i32(tiles.KP),
            i32(tiles.KQ), i32(npos), i32(run), d0.data, at.data, work.data)
        pairs, coarse_visits, fine_visits, super_visits, coarse_bounds = (
            int(x) for x in work.get().sum(axis=0))
        stats = {"method": "pruned", "exact_pairs": pairs,
                 "super_bounds": npos * nsx * nsy, "super_visits": super_visits,
                 "coarse_bounds": coarse_bounds, "coarse_visits": coarse_visits,
                 "fine_bounds": coarse_visits * tiles.KP * tiles.KQ, "fine_visits": fine_visits,
                 "tiles": {"fine": [tiles.p, tiles.q],
                           "coarse": [tiles.P, tiles.KQ * tiles.q],
                           "super": [tiles.PS, tiles.KT * tiles.KQ * tiles.q]}}
        return d0, at, stats

class SlabMax:
    """d0 and contacts over slabs of rows, combined exactly.

    Slabs are added in increasing row order; a slab's pair replaces the running result only
    if strictly greater, so ties keep the smaller j, as in one scan of the whole slider.
    """

    def __init__(self, scanner, npos):
        self.scanner = scanner
        self.d0 = np.full(npos, -np.finfo(np.float32).max, np.float32)
        self.contacts = np.zeros((npos, 2), np.int32)

    def add(self, track, slider, y0):
        """Scan rows ``y0 .. y0 + ny - 1``: device ``track`` (ny, nx), ``slider`` (ny, Ls)."""
        d0, at = self.scanner.scan_slab(track, slider, self.d0)
        better = d0 > self.d0
        at[:, 1] += y0
        self.d0[better] = d0[better]
        self.contacts[better] = at[better]


def scan(track, slider, method="pruned", device=None, contacts=False):
    """d0 of host arrays ``track`` (ny, nx) and ``slider`` (ny, Ls) on an OpenCL device.

    ``device`` is a :class:`~clrough.device.Device` (default: ``Device()``). With
    ``contacts=True`` returns ``(d0, contacts)``, contacts int32 ``(positions, 2)`` = (i, j).
    """
    from .device import Device
    device = Device() if device is None else device
    queue = device.queue
    put = [cl_array.to_device(queue, np.ascontiguousarray(a, dtype=np.float32))
           for a in (track, slider)]
    return Scanner(device, method)(*put, contacts=contacts)
