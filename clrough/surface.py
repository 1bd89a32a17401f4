"""Generation of the slider and track topographies on an OpenCL device.

A surface is named by ``(seed, draw, surface)`` with ``surface`` 0 for the slider and 1 for
the track, and comes as a :class:`Stream` of slabs of rows from the source that
:func:`SurfaceGenerator` picks for the model and the FFT backend (``clrough.fft``):

- :class:`BandSource` (band-limited backends: scipy, VkFFT): the spectrum kernel
  (``kernels/spectrum.cl``) fills only the band ``|kx|, |ky| <= ks`` of the half spectrum,
  with the paper's amplitudes (Eq. A) and Philox phases; its columns are transformed along y
  once (complex64, ``ny x ~nx/12``: on the host for scipy, on the device for VkFFT), and each
  slab's rows along x straight into the slab's device array: the whole surface is never held,
  on the host or on the device;
- :class:`WholeSource` (clFFT): the whole half spectrum is transformed once on the device,
  and the slabs are its rows;
- :class:`WhiteSource` (:class:`~clrough.model.WhiteNoise`): independent heights drawn slab
  by slab.

Each source states the memory its streams hold as a :class:`~clrough.memory.Footprint`, as
do the :class:`SlabBuffers` that a run's slabs are written into. The numpy twins at the end of
this module recompute the same values for tests.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np
import pyopencl as cl
import pyopencl.array as cl_array

from .errors import ParameterError
from .fft import make_backend
from .memory import COMPLEX64, FLOAT32, Footprint
from .model import WhiteNoise

if TYPE_CHECKING:
    from .device import Device
    from .fft import Backend
    from .fft.clfft import ClFFT
    from .fft.host import HostFFT
    from .fft.vkfft import VkFFT
    from .model import Grid, Model, SurfaceModel

SLIDER, TRACK = 0, 1
Shape = tuple[int, int]  # (ny, nx) points
Key = tuple[int, int, int]  # (seed, draw, surface)


def SurfaceGenerator(device: Device, model: SurfaceModel, fft: str | None = None) -> Source:
    """The source of ``model``'s topographies on ``device``.

    Parameters
    ----------
    device : clrough.device.Device
    model : clrough.model.SurfaceModel
    fft : str, optional
        FFT backend name (``scipy``, ``vkfft``, ``clfft``) of a :class:`~clrough.model.Model`;
        default per device type. White noise has no transform.
    """
    if isinstance(model, WhiteNoise):
        return WhiteSource(device, model)
    backend = make_backend(device, fft)
    return (BandSource if backend.band_limited else WholeSource)(device, model, backend)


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
        self._workspaces: dict[Shape, _Workspace] = {}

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

    def stream(self, shape: Shape, seed: int, draw: int, surface: int,
               reuse: bool = False) -> Stream:
        """The surface ``(seed, draw, surface)`` of ``shape`` as a :class:`Stream`.

        With ``reuse=True`` the stream takes this source's workspace for ``shape``, and an
        earlier stream of that shape made so can no longer be read (it raises).
        """
        shape = tuple(shape)
        workspace = None
        if reuse:
            workspace = self._workspaces.setdefault(shape, _Workspace())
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

    def _begin(self, shape: Shape, key: Key, workspace: _Workspace | None) -> Any:
        """What a stream holds between its slabs (computed once per surface): nothing here."""
        return None

    @abstractmethod
    def _slab(self, stream: Stream, y0: int, y1: int,
              out: cl_array.Array | None) -> cl_array.Array:
        """Rows ``y0 .. y1 - 1`` of ``stream``, into ``out`` if given (checked by the stream)."""


class Stream:
    """One surface, produced in slabs of rows ``[y0, y1)`` (device float32 arrays).

    ``held`` is what its source keeps between slabs: the transformed band's columns (host),
    the whole surface (device), or nothing (white noise).
    """

    def __init__(self, source: Source, shape: Shape, key: Key,
                 workspace: _Workspace | None = None) -> None:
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
        return self.source._slab(self, y0, y1, out)


class _Workspace:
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


class SlabBuffers:
    """Device arrays (float32) of one slab of slider and track rows, made once and reused by
    every slab and draw. Sources of whole surfaces need none: their one slab is the surface.
    """

    def __init__(self, device: Device, streamed: bool) -> None:
        self.device, self.streamed = device, streamed
        self._arrays: tuple[cl_array.Array, ...] | None = None

    def footprint(self, grid: Grid, rows: int) -> Footprint:
        """Both surfaces' rows of a slab of ``rows`` rows, ``rows (nx + Ls) 4`` bytes."""
        if not self.streamed:
            return Footprint()
        nx = grid.track_shape[1]
        return Footprint(device=rows * (nx + grid.Ls) * FLOAT32, largest=rows * nx * FLOAT32)

    def arrays(self, grid: Grid, rows: int) -> tuple[cl_array.Array | None, ...]:
        """The slider's and the track's arrays of ``rows`` rows (None, None if not streamed)."""
        if not self.streamed:
            return None, None
        if self._arrays is None:
            self._arrays = tuple(cl_array.empty(self.device.queue, (rows, shape[1]), np.float32)
                                 for shape in (grid.slider_shape, grid.track_shape))
        return self._arrays


class SpectralSource(Source):
    """Gaussian topographies of a PSD :class:`~clrough.model.Model`: the spectrum kernel and an
    FFT backend ``fft`` (``clrough.fft``)."""

    model: Model

    def __init__(self, device: Device, model: Model, fft: Backend) -> None:
        super().__init__(device, model)
        self.fft = fft
        self._fill_spectrum = cl.Kernel(device.program("spectrum"), "fill_spectrum")  # reused

    @property
    def fft_name(self) -> str:
        """The backend's name."""
        return self.fft.name

    def spectrum(self, shape: Shape, seed: int, draw: int, surface: int,
                 ncols: int | None = None, rows: tuple[int, int] | None = None,
                 out: cl_array.Array | None = None) -> cl_array.Array:
        """Half spectrum (device, complex64, ``(rows, ncols)``; default ``(ny, nx//2 + 1)``).

        ``rows = (pos_rows, rows)`` as :meth:`BandSource.band_rows` gives; ``out`` a device
        array of that shape to fill instead of a new one. An inverse FFT normalised by
        ``1/(nx ny)`` makes it the heights.
        """
        ny, nx = shape
        ncols = nx // 2 + 1 if ncols is None else ncols
        pos_rows, nrows = (ny // 2 + 1, ny) if rows is None else rows
        psd, dx, band = self.model.psd, self.model.grid.dx, self.model.band(shape)
        if out is None:
            out = cl_array.empty(self.device.queue, (nrows, ncols), np.complex64)
        f32, i32, i64 = np.float32, np.int32, np.int64
        self._fill_spectrum(
            self.device.queue, (ncols, nrows), None, out.data,
            i32(nx), i32(ny), i32(ncols), i32(pos_rows), i32(nrows),
            f32(np.sqrt(nx * ny * psd.S0) / dx), f32(psd.kl**2), f32(1 / band.scale**2),
            f32(psd.alpha / 4), i64(band.wx), i64(band.wy), i64(band.q_lo), i64(band.q_hi),
            *split_seed(seed), np.uint32(draw), np.uint32(surface))
        return out


class BandSource(SpectralSource):
    """The band-limited backends' form: only the band of the spectrum is filled (columns
    ``|kx| <= ks``, rows ``|ky| <= ks``), transformed along y once per surface, then each slab
    along x into the slab's device array. With the host FFT the kept columns are on the host
    and the slab's array is mapped (on a CPU device the device memory itself); with VkFFT both
    passes run on the device.
    """

    fft: HostFFT | VkFFT

    def columns(self, shape: Shape) -> int:
        """Spectrum columns that hold the band ``|kx| <= ks``."""
        return min(shape[1] // 2 + 1, self.model.band(shape).columns)

    def band_rows(self, shape: Shape) -> tuple[int, int]:
        """``(pos_rows, rows)`` of the spectrum rows that hold the band ``|ky| <= ks``.

        The rows ``ky = 0 .. pos_rows - 1``, then ``ky = pos_rows - rows .. -1`` (see
        ``kernels/spectrum.cl``); all ``ny`` rows when the band reaches past half of them.
        """
        ny = shape[0]
        top = self.model.band(shape).rows
        return (ny // 2 + 1, ny) if 2 * top + 1 >= ny else (top + 1, 2 * top + 1)

    def stream_footprint(self, shape: Shape) -> Footprint:
        """The kept columns (host, or device with a device FFT) and, with the host FFT, the
        band (device)."""
        columns = shape[0] * self.columns(shape) * COMPLEX64
        if self.fft.on_device:
            return Footprint(device=columns, largest=columns)
        band = self.band_rows(shape)[1] * self.columns(shape) * COMPLEX64
        return Footprint(host=columns, device=band, largest=band)

    def footprint(self, grid: Grid, rows: int) -> Footprint:
        """Both streams, and the row pass's working memory for slabs of ``rows`` rows."""
        widths = (grid.slider_shape[1], grid.track_shape[1])
        return super().footprint(grid, rows) + self.fft.scratch(widths, min(rows, grid.Ls))

    def _begin(self, shape: Shape, key: Key,
               workspace: _Workspace | None) -> np.ndarray | cl_array.Array:
        """The band's columns transformed along y (complex64, ``(ny, ncols)``; host, or
        device with a device FFT)."""
        workspace = _Workspace() if workspace is None else workspace  # its own, if not reused
        gather = self._device_columns if self.fft.on_device else self._band_columns
        return self.fft.along_y(gather(shape, key, workspace))

    def _device_columns(self, shape: Shape, key: Key, workspace: _Workspace) -> cl_array.Array:
        """The kept spectrum columns on the device, every row (the kernel writes the zeros
        outside the band's rows: a twelfth of the spectrum, no copies)."""
        columns = workspace.array("band", lambda s, t: cl_array.empty(self.device.queue, s, t),
                                  (shape[0], self.columns(shape)), np.complex64)
        return self.spectrum(shape, *key, ncols=columns.shape[1], out=columns)

    def _band_columns(self, shape: Shape, key: Key, workspace: _Workspace) -> np.ndarray:
        """The kept spectrum columns on the host, every row, zero outside the band's rows."""
        ny, queue = shape[0], self.device.queue
        ncols = self.columns(shape)
        pos_rows, nrows = self.band_rows(shape)
        band = workspace.array(
            "band", lambda s, t: cl_array.empty(queue, s, t), (nrows, ncols), np.complex64)
        columns = workspace.array("columns", np.empty, (ny, ncols), np.complex64)
        self.spectrum(shape, *key, ncols=ncols, rows=(pos_rows, nrows), out=band)
        negative = nrows - pos_rows
        cl.enqueue_copy(queue, columns[:pos_rows], band.data)
        if negative:
            cl.enqueue_copy(queue, columns[ny - negative:], band.data,
                            src_offset=pos_rows * ncols * COMPLEX64)
        columns[pos_rows:ny - negative] = 0
        return columns

    def _slab(self, stream: Stream, y0: int, y1: int,
              out: cl_array.Array | None) -> cl_array.Array:
        queue, nx = self.device.queue, stream.shape[1]
        out = cl_array.empty(queue, (y1 - y0, nx), np.float32) if out is None else out
        if self.fft.on_device:
            return self.fft.rows(stream.held, nx, y0, y1, out=out)
        heights, _ = cl.enqueue_map_buffer(queue, out.data, cl.map_flags.WRITE_INVALIDATE_REGION,
                                           0, out.shape, np.float32)
        try:  # on a CPU device the mapped buffer is the device memory itself: no copy
            self.fft.rows(stream.held, nx, y0, y1, out=heights)
        finally:
            heights.base.release(queue)
        return out


class WholeSource(SpectralSource):
    """clFFT's form: the whole half spectrum transformed at once on the device."""

    fft: ClFFT
    streamed = False

    def stream_footprint(self, shape: Shape) -> Footprint:
        """The half spectrum and the surface, both on the device."""
        ny, nx = shape
        spectrum, heights = ny * (nx // 2 + 1) * COMPLEX64, ny * nx * FLOAT32
        return Footprint(device=spectrum + heights, largest=max(spectrum, heights))

    def _begin(self, shape: Shape, key: Key, workspace: _Workspace | None) -> cl_array.Array:
        """The whole surface (device, float32)."""
        return self.fft.irfft2(self.spectrum(shape, *key), shape)

    def _slab(self, stream: Stream, y0: int, y1: int,
              out: cl_array.Array | None) -> cl_array.Array:
        whole, (ny, nx) = stream.held, stream.shape
        if out is None:
            return whole if (y0, y1) == (0, ny) else whole[y0:y1].copy()
        cl.enqueue_copy(self.device.queue, out.data, whole.data, byte_count=out.nbytes,
                        src_offset=y0 * nx * FLOAT32)
        return out


class WhiteSource(Source):
    """White noise (:class:`~clrough.model.WhiteNoise`): each slab's heights drawn directly."""

    def __init__(self, device: Device, model: WhiteNoise) -> None:
        super().__init__(device, model)
        self._fill_white = cl.Kernel(device.program("spectrum"), "fill_white")

    @property
    def fft_name(self) -> str:
        """None: the heights are drawn directly."""
        return "none (white noise)"

    def stream_footprint(self, shape: Shape) -> Footprint:
        """Nothing: there is no spectrum."""
        return Footprint()

    def _slab(self, stream: Stream, y0: int, y1: int,
              out: cl_array.Array | None) -> cl_array.Array:
        queue, nx = self.device.queue, stream.shape[1]
        out = cl_array.empty(queue, (y1 - y0, nx), np.float32) if out is None else out
        seed, draw, surface = stream.key
        self._fill_white(queue, (nx, y1 - y0), None, out.data, np.int32(nx), np.int32(y0),
                         np.int32(y1), *split_seed(seed), np.uint32(draw), np.uint32(surface))
        return out


# --- numpy twins -------------------------------------------------------------------------

_PHILOX_M = (np.uint64(0xD2511F53), np.uint64(0xCD9E8D57))
_PHILOX_W = (np.uint32(0x9E3779B9), np.uint32(0xBB67AE85))


def philox4x32(counter: list, key: list, rounds: int = 10) -> list[np.ndarray]:
    """Philox4x32 (Salmon et al. 2011) on arrays: ``counter`` (4, ...) and ``key`` (2, ...) uint32."""
    c = [np.asarray(x, dtype=np.uint32) for x in counter]
    k = [np.asarray(x, dtype=np.uint32) for x in key]
    lo32 = np.uint64(0xFFFFFFFF)
    for r in range(rounds):  # key increments wrap modulo 2**32, as in the kernel
        p0 = _PHILOX_M[0] * c[0].astype(np.uint64)
        p1 = _PHILOX_M[1] * c[2].astype(np.uint64)
        hi0, lo0 = (p0 >> np.uint64(32)).astype(np.uint32), (p0 & lo32).astype(np.uint32)
        hi1, lo1 = (p1 >> np.uint64(32)).astype(np.uint32), (p1 & lo32).astype(np.uint32)
        c = [hi1 ^ c[1] ^ k[0], lo1, hi0 ^ c[3] ^ k[1], lo0]
        if r < rounds - 1:
            with np.errstate(over="ignore"):
                k = [k[0] + _PHILOX_W[0], k[1] + _PHILOX_W[1]]
    return c


def _unit(word: np.ndarray) -> np.ndarray:
    return (word >> np.uint32(8)).astype(np.float64) * 2.0**-24


def spectrum_reference(model: Model, shape: Shape, seed: int, draw: int,
                       surface: int) -> np.ndarray:
    """Numpy twin of ``fill_spectrum`` in float64 (complex128, ``(ny, nx//2 + 1)``)."""
    ny, nx = shape
    psd, dx = model.psd, model.grid.dx
    ix = np.arange(nx // 2 + 1)[None, :]
    iy = np.arange(ny)[:, None]
    ky = np.where(2 * iy <= ny, iy, iy - ny)
    in_band = model.band(shape).contains(ix, ky)
    S = np.where(in_band, psd.level(np.hypot(ix / (nx * dx), ky / (ny * dx))), 0.0)
    own_column = (ix == 0) | (2 * ix == nx)
    self_conjugate = own_column & ((ky == 0) | (2 * ky == ny))
    sign = np.where(own_column & (ky < 0), -1, 1)
    ix_b, kyc = np.broadcast_arrays(ix, sign * ky)
    zeros = np.zeros(ix_b.shape, dtype=np.uint32)
    r = philox4x32([ix_b.astype(np.uint32), kyc.astype(np.int64).astype(np.uint32),
                    zeros + np.uint32(draw), zeros + np.uint32(surface)],
                   [zeros + k for k in split_seed(seed)])
    phase = sign * 2 * np.pi * _unit(r[0])
    A = np.sqrt(nx * ny * S) / dx
    return np.where(self_conjugate, 0.0, A * np.exp(1j * phase))


def heights_reference(model: Model, shape: Shape, seed: int, draw: int,
                      surface: int) -> np.ndarray:
    """Numpy twin of a :class:`SpectralSource`'s heights (float64, numpy's irfft2)."""
    return np.fft.irfft2(spectrum_reference(model, shape, seed, draw, surface), s=shape)


def white_reference(shape: Shape, seed: int, draw: int, surface: int) -> np.ndarray:
    """Numpy twin of ``fill_white`` (float64): Box-Muller on one Philox draw per point."""
    ny, nx = shape
    i, j = np.meshgrid(np.arange(nx, dtype=np.uint32), np.arange(ny, dtype=np.uint32))
    zeros = np.zeros_like(i)
    r = philox4x32([i, j, zeros + np.uint32(draw), zeros + np.uint32(surface | 0x80000000)],
                   [zeros + k for k in split_seed(seed)])
    u1 = 1.0 - _unit(r[0])
    return np.sqrt(-2 * np.log(u1)) * np.cos(2 * np.pi * _unit(r[1]))
