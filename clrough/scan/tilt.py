"""A slider free to tilt: the rest height of its load point at every position.

The slider is rigid, loaded at a point and free to translate along z and to tilt by small
angles: its heights move by the plane ``h + a (i - px) + b (j - py)`` (slider index units
``i, j``; the load point ``(px, py)``), and points do not move sideways. At rest it touches
the track at one, two or three points, with the load point inside their triangle
(isostatic equilibrium). With ``D(i, j) = track[j, i + u] - slider[j, i]``,

    d_tilt(u) = min over planes P >= D of P(px, py),

the upper concave envelope of D at the load point; ``d_tilt <= d0`` (the level plane through
the highest point is one of the planes). ``kernels/tilt.cl`` solves this linear program
exactly (to ``TOL_REL`` of the heights) per position, with the pruned scan's tile bounds as
the proof that no point is above the plane; see there. :func:`tilt_reference` is its plain
twin (scipy's HiGHS on the dense program).

Degenerate cases have a deterministic answer: the plane is the final triangle's, whose
vertices of zero weight (the load point on an edge, or at a vertex) touch the plane but
carry no load and are not counted as supports; a flat D keeps the starting triangle (the
slider's corners around the load point).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import pyopencl.array as cl_array
from numpy.typing import ArrayLike

from ..device import typed_kernel
from ..errors import ParameterError
from ..memory import FLOAT32
from ..scan_names import CENTRE, check_load_point
from .base import ScanResult, Work, check_shapes, work_defines  # noqa: F401 (Work: the

# fields of TiltResult, resolved by typing.get_type_hints)
from .pruned import PrunedScan, Tiling, _cdiv
from .slabs import WholeSlab

if TYPE_CHECKING:
    from ..device import Device

TOL_REL = 1e-10  # a point is above the plane if by more than TOL_REL * (max|track| + max|slider|)
MAX_PIVOTS = 64  # per local solve on candidate supports
MAX_SWEEPS = 256  # sweeps over the tiles per group of positions
TILT_RUN = 256  # positions per work-item (warm starts run along them)
WORK_COUNTERS = (
    "exact_pairs",
    "super_bounds",
    "coarse_bounds",
    "column_bounds",
    "fine_bounds",
    "fine_visits",
    "pivots",
    "stuck",
)  # per work-item of tilt_scan (work_defines)
ABS_MAX_ITEMS = 64  # work-items of the height scale's pass, their partial maxima


@dataclass(frozen=True)
class TiltResult(ScanResult):
    """A fixed scan's result (``d0``, ``contacts``, ``work``) and the tilted slider's.

    Attributes
    ----------
    d_tilt : numpy.ndarray
        float64 ``(positions,)``: height of the load point at rest, height units.
    slopes : numpy.ndarray
        float64 ``(positions, 2)``: the plane's slopes ``(a, b)`` along x and y, height units
        per grid step (the tilt angles in radians are these over the grid step).
    supports : numpy.ndarray
        int32 ``(positions, 3, 2)``: slider indices (i, j) of the supporting points in
        row-major order, ``-1`` past ``support_count``.
    support_count : numpy.ndarray
        int8 ``(positions,)``: 1, 2 or 3.
    tilt_work : dict
        Exact pairs, bounds, pivots of the tilted search.
    """

    d_tilt: np.ndarray
    slopes: np.ndarray
    supports: np.ndarray
    support_count: np.ndarray
    tilt_work: dict[str, int]
    HEIGHTS = ("d0", "d_tilt")
    SLOPES = ("slopes",)


def load_point_indices(load_point: tuple[float, float], ny: int, Ls: int) -> tuple[float, float]:
    """The load point in slider index units from fractions ``(x, y)`` of the slider's extent
    (``(0.5, 0.5)`` the centre), rounded to half a grid step."""
    x, y = check_load_point(load_point)
    return round(2 * x * (Ls - 1)) / 2, round(2 * y * (ny - 1)) / 2


def start_triangle(px: float, py: float, ny: int, Ls: int) -> tuple[int, int, int]:
    """Three slider corners (flat indices ``j * Ls + i``) whose triangle holds the load point."""
    a, b, c, d = (0, 0), (Ls - 1, 0), (Ls - 1, ny - 1), (0, ny - 1)
    # the diagonal a-c splits the rectangle; the load point is on b's side or on d's
    side = (c[0] - a[0]) * (py - a[1]) - (c[1] - a[1]) * (px - a[0])
    corners = (a, b, c) if side <= 0 else (a, c, d)
    return tuple(j * Ls + i for i, j in corners)


class TiltScan(PrunedScan):
    """The tilted slider's rest positions, with the fixed slider's d0 from the same tables.

    Parameters
    ----------
    device : clrough.device.Device
    load_point : (float, float)
        Fractions of the slider's extent along (x, y); default the centre.
    tiling : Tiling, optional
        Tiles of the bounds (the pruned scan's default).
    """

    method = "pruned"  # its d0; the tilted search is its own (summary: params.slider_dof)
    slab_accumulator = WholeSlab  # the whole slider at once

    def __init__(
        self, device: Device, load_point: tuple[float, float] = CENTRE, tiling: Tiling | None = None
    ):
        super().__init__(device, tiling)
        self.load_point = check_load_point(load_point)
        if not device.cl_device.double_fp_config:
            raise ParameterError(
                "slider_dof", "a device with float64 (cl_khr_fp64) for tilt", device.info["name"]
            )
        program = device.program(
            "tilt",
            **{**self.tiling.defines(), "RUN": TILT_RUN},
            **work_defines(WORK_COUNTERS),
            MAX_PIVOTS=MAX_PIVOTS,
            MAX_SWEEPS=MAX_SWEEPS,
        )
        self._tilt = typed_kernel(program, "tilt_scan")
        self._abs_max = typed_kernel(program, "abs_max")

    def __call__(self, track: cl_array.Array, slider: cl_array.Array) -> TiltResult:
        """Fixed and tilted results of device arrays ``track`` (ny, nx), ``slider`` (ny, Ls)."""
        npos = check_shapes(track.shape, slider.shape)
        (ny, Ls), nx = slider.shape, track.shape[1]
        if min(ny, Ls) < 2:
            raise ParameterError("slider", "at least 2 x 2 points to tilt", slider.shape)
        fixed = super().__call__(track, slider)  # checks the heights, leaves its tables
        _, contacts = self._results(npos)  # and the fixed contacts on the device
        t, _ = self._table_arrays(ny, Ls, nx)
        px, py = load_point_indices(self.load_point, ny, Ls)
        scale = self._height_scale(track, slider)
        plane = self.buffers.array("plane", (npos, 3), np.float64)
        support = self.buffers.array("support", (npos, 3), np.int32)
        weight = self.buffers.array("weight", (npos, 3), np.float64)
        items = _cdiv(npos, TILT_RUN)
        work = self.buffers.array("tilt_work", (items, len(WORK_COUNTERS)), np.uint64)
        self._tilt(
            self.device.queue,
            (items,),
            self._run_local,
            track.data,
            nx,
            slider.data,
            Ls,
            ny,
            *self._table_args(t, self.tiling.counts(ny, Ls)),
            npos,
            px,
            py,
            TOL_REL * scale,
            scale,
            *start_triangle(px, py, ny, Ls),
            contacts.data,
            plane.data,
            support.data,
            weight.data,
            work.data,
        )
        tilt_work = dict(zip(WORK_COUNTERS, (int(x) for x in work.get().sum(axis=0))))
        if tilt_work["stuck"]:
            raise RuntimeError(
                f"tilt: {tilt_work['stuck']} positions reached {MAX_SWEEPS} "
                "sweeps of the tiles without converging"
            )
        supports, count = _supports(support.get(), weight.get(), Ls)
        h_a_b = plane.get()
        return TiltResult(
            fixed.d0,
            fixed.contacts,
            fixed.work,
            d_tilt=h_a_b[:, 0],
            slopes=h_a_b[:, 1:],
            supports=supports,
            support_count=count,
            tilt_work=tilt_work,
        )

    def _height_scale(self, track: cl_array.Array, slider: cl_array.Array) -> float:
        """max|track| + max|slider|, height units: the tolerance's scale."""
        maxima = []
        for name, z in (("abs_max_track", track), ("abs_max_slider", slider)):
            out = self.buffers.array(name, (ABS_MAX_ITEMS,), np.float32)
            chunk = 16 * _cdiv(z.size, 16 * ABS_MAX_ITEMS)
            self._abs_max(
                self.device.queue, (ABS_MAX_ITEMS,), None, z.data, z.size, chunk, out.data
            )
            maxima.append(out)
        return sum(float(m.get().max()) for m in maxima)

    def _device_bytes(self, ny, Ls, nx):
        npos = nx - Ls + 1
        return (
            super()._device_bytes(ny, Ls, nx)
            + npos * 3 * (8 + FLOAT32 + 8)
            + _cdiv(npos, TILT_RUN) * len(WORK_COUNTERS) * 8
            + 2 * ABS_MAX_ITEMS * FLOAT32
        )


def _supports(flat: np.ndarray, weight: np.ndarray, Ls: int) -> tuple[np.ndarray, np.ndarray]:
    """Supports (i, j) in row-major order (-1 past the count) and their count, from the final
    triangles: the vertices of positive weight."""
    loaded = weight > 0
    key = np.where(loaded, flat, np.iinfo(np.int32).max)
    order = np.argsort(key, axis=1, kind="stable")
    flat, loaded = (np.take_along_axis(x, order, axis=1) for x in (flat, loaded))
    supports = np.stack([flat % Ls, flat // Ls], axis=-1).astype(np.int32)
    supports[~loaded] = -1
    return supports, loaded.sum(axis=1).astype(np.int8)


def tilt_reference(
    track: ArrayLike, slider: ArrayLike, load_point: tuple[float, float] = CENTRE
) -> dict[str, np.ndarray]:
    """Plain twin of :class:`TiltScan`: the dense linear program of every position, solved
    by scipy's HiGHS. Returns ``d_tilt`` (float64), ``slopes`` (float64 ``(positions, 2)``)
    and ``supports``: per position, the sorted flat indices ``j * Ls + i`` of the points
    whose dual weight exceeds 1e-9 (a tuple)."""
    from scipy.optimize import linprog

    track = np.asarray(track, dtype=np.float32)
    slider = np.asarray(slider, dtype=np.float32)
    npos = check_shapes(track.shape, slider.shape)
    ny, Ls = slider.shape
    px, py = load_point_indices(load_point, ny, Ls)
    j, i = np.divmod(np.arange(ny * Ls), Ls)
    # h + a (i - px) + b (j - py) >= D  <=>  -[1, i - px, j - py] . (h, a, b) <= -D
    A = -np.stack([np.ones(ny * Ls), i - px, j - py], axis=1)
    out = {"d_tilt": np.empty(npos), "slopes": np.empty((npos, 2)), "supports": []}
    for u in range(npos):
        D = (track[:, u : u + Ls] - slider).astype(np.float64).ravel()
        res = linprog([1.0, 0.0, 0.0], A_ub=A, b_ub=-D, bounds=[(None, None)] * 3, method="highs")
        if res.status != 0:
            raise RuntimeError(f"tilt_reference: HiGHS failed at u = {u}: {res.message}")
        out["d_tilt"][u], out["slopes"][u] = res.x[0], res.x[1:]
        out["supports"].append(tuple(np.flatnonzero(-res.ineqlin.marginals > 1e-9)))
    return out
