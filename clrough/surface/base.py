"""What every source of topographies shares: the names of the surfaces, the seed's Philox
key, the :class:`Source` base and its :class:`Stream` of slabs of rows, and the
:class:`Workspace` that streams of one shape reuse across draws."""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np
import pyopencl.array as cl_array

from ..errors import ParameterError
from .translate import Translation

if TYPE_CHECKING:
    from ..device import Device
    from ..memory import Footprint
    from ..model import Grid, SurfaceModel

SLIDER, TRACK = 0, 1  # the ``surface`` of a key
Shape = tuple[int, int]  # (ny, nx) points
Key = tuple[int, int, int]  # (seed, draw, surface)


def split_seed(seed: int) -> tuple[np.uint32, np.uint32]:
    """The Philox key (two 32-bit words) of a seed in [0, 2**64)."""
    if not (isinstance(seed, (int, np.integer)) and 0 <= seed < 2**64):
        raise ParameterError("seed", "an integer in [0, 2**64)", seed)
    return np.uint32(seed & 0xFFFFFFFF), np.uint32(seed >> 32)


class Source(ABC):
    """Topographies of a model on a device, as streams (:class:`Stream`) of slabs of rows.

    Streams made with ``reuse=True`` (:meth:`stream`) share one workspace per shape across
    draws: fresh pages are slow to touch, and a draw at L~ = 1389 needs gigabytes.

    Parameters
    ----------
    device : clrough.device.Device
    model : clrough.model.SurfaceModel
    """

    streamed = True  # slabs are made row by row (else cut from the whole surface)

    def __init__(self, device: Device, model: SurfaceModel) -> None:
        self.device, self.model = device, model
        self._workspaces: dict[Shape, Workspace] = {}
        marginal = model.marginal
        self.translation = None if marginal is None else Translation(device, marginal)

    def surface_rq(self, surface: int) -> float:
        """The rms of ``surface``'s Gaussian heights (height units): its own PSD's, where the
        model gives the slider one (``surface_psd``), else the model's ``Rq``."""
        psd_of = getattr(self.model, "surface_psd", None)
        return self.model.Rq if psd_of is None else psd_of(surface).Rq

    @property
    @abstractmethod
    def fft_name(self) -> str:
        """The FFT backend's name, as ``summary.json`` records it."""

    @abstractmethod
    def stream_footprint(self, shape: Shape) -> Footprint:
        """Memory (bytes) a stream of ``shape`` holds; the slabs' rows are the caller's."""

    def footprint(self, grid: Grid, rows: int) -> Footprint:
        """Memory of the slider's and the track's streams (the same for any slab of ``rows``)."""
        return self.stream_footprint(grid.slider_shape) + self.stream_footprint(grid.track_shape)

    def stream(
        self, shape: Shape, seed: int, draw: int, surface: int, reuse: bool = False
    ) -> Stream:
        """The surface ``(seed, draw, surface)`` of ``shape`` as a :class:`Stream`.

        With ``reuse=True`` the stream takes this source's workspace for ``shape``, and an
        earlier stream of that shape made so can no longer be read (it raises).
        """
        shape = tuple(shape)
        workspace = None
        if reuse:
            workspace = self._workspaces.setdefault(shape, Workspace())
            workspace.owner = object()
        return Stream(self, shape, (seed, draw, surface), workspace)

    def heights(self, shape: Shape, seed: int, draw: int, surface: int) -> cl_array.Array:
        """Heights (device, float32, ``shape = (ny, nx)``, x contiguous), height units."""
        return self.stream(shape, seed, draw, surface).rows(0, shape[0])

    def slider(self, seed: int, draw: int) -> cl_array.Array:
        """The slider's heights of ``(seed, draw)``."""
        return self.heights(self.model.grid.slider_shape, seed, draw, SLIDER)

    def track(self, seed: int, draw: int) -> cl_array.Array:
        """The track's heights of ``(seed, draw)``."""
        return self.heights(self.model.grid.track_shape, seed, draw, TRACK)

    def _begin(self, shape: Shape, key: Key, workspace: Workspace | None) -> Any:
        """What a stream holds between its slabs (computed once per surface): nothing here."""
        return None

    @abstractmethod
    def _slab(self, stream: Stream, y0: int, y1: int, out: cl_array.Array | None) -> cl_array.Array:
        """Rows ``y0 .. y1 - 1`` of ``stream``, into ``out`` if given (checked by the stream)."""


class Stream:
    """One surface, produced in slabs of rows ``[y0, y1)`` (device float32 arrays), the
    model's non-Gaussian heights translated from the Gaussian's slab by slab
    (:class:`~clrough.surface.translate.Translation`).

    ``held`` is what its source keeps between slabs: the transformed band's columns (host),
    the whole surface (device), or nothing (white noise).
    """

    def __init__(
        self, source: Source, shape: Shape, key: Key, workspace: Workspace | None = None
    ) -> None:
        self.source, self.shape, self.key = source, shape, key
        self._workspace = workspace
        self._owner = None if workspace is None else workspace.owner
        self.held: Any = source._begin(shape, key, workspace)

    def rows(self, y0: int, y1: int, out: cl_array.Array | None = None) -> cl_array.Array:
        """Heights of rows ``y0 .. y1 - 1`` (device, float32, ``(y1 - y0, nx)``), height units.

        ``out``: a device array of that shape to write into (else a new one).
        """
        ny, nx = self.shape
        if not 0 <= y0 < y1 <= ny:
            raise ParameterError("rows", f"a range within [0, {ny}]", (y0, y1))
        if self._workspace is not None and self._workspace.owner is not self._owner:
            raise RuntimeError("this stream's buffers were taken by a newer stream")
        if out is not None and out.shape != (y1 - y0, nx):
            raise ParameterError("out", f"a device array of shape {(y1 - y0, nx)}", out.shape)
        rows = self.source._slab(self, y0, y1, out)
        translation = self.source.translation
        if translation is None:  # Gaussian heights: as they are, no kernel run at all
            return rows
        if rows is self.held:  # the whole surface held (clFFT) stays Gaussian: a copy
            rows = rows.copy()
        surface = self.key[2]
        return translation.apply(
            rows, -1.0 if surface == SLIDER else 1.0, self.source.surface_rq(surface)
        )


class Workspace:
    """Buffers of one surface shape, kept across draws: the band of the spectrum on the
    device (with a device FFT: the kept columns themselves), the kept columns on the host
    (host FFT), and which stream owns them now."""

    def __init__(self) -> None:
        self.band: cl_array.Array | None = None
        self.columns: np.ndarray | None = None
        self.owner: object | None = None

    def array(self, name: str, make: Callable, shape: Shape, dtype: type) -> Any:
        """The buffer ``name``, made by ``make(shape, dtype)`` unless it has that shape already."""
        current = getattr(self, name)
        if current is None or current.shape != shape:
            setattr(self, name, None)  # free the old one before making the new one
            setattr(self, name, make(shape, dtype))
        return getattr(self, name)
