"""Generation of the slider and track topographies on an OpenCL device.

A surface is named by ``(seed, draw, surface)`` with ``surface`` 0 for the slider and 1 for
the track. The spectrum kernel (``kernels/spectrum.cl``) fills the half spectrum with the
paper's amplitudes (Eq. A) and Philox phases; an FFT backend (``clrough.fft``) transforms it.
The numpy twins at the end of this module recompute the same values for tests.
"""

from dataclasses import dataclass

import numpy as np
import pyopencl as cl
import pyopencl.array as cl_array

from .errors import ParameterError
from .fft import make_backend
from .model import TRACK_FACTOR, Grid

SLIDER, TRACK = 0, 1
FLOAT32, COMPLEX64 = 4, 8  # bytes


@dataclass(frozen=True)
class WhiteNoise:
    """Uncorrelated heights: each grid point an independent standard Gaussian (Rq = 1).

    The extreme-value limit of the problem: d0 then follows EVT exactly with N = Ls**2.
    ``Ls`` is the slider side in points; the grid step is 1 (arbitrary length unit).
    """

    Ls: int
    track_factor: int = TRACK_FACTOR

    def __post_init__(self):
        if not (isinstance(self.Ls, (int, np.integer)) and self.Ls >= 1):
            raise ParameterError("Ls", "an integer >= 1", self.Ls)

    @property
    def grid(self):
        return Grid(Ls=int(self.Ls), dx=1.0, track_factor=self.track_factor)

    @property
    def N(self):
        return float(self.Ls) ** 2

    def grid_record(self):
        """The grid as recorded in ``summary.json`` (lengths in grid steps)."""
        grid = self.grid
        return {"slider_shape": list(grid.slider_shape), "track_shape": list(grid.track_shape),
                "positions": grid.positions, "dx": 1.0, "dU": 1.0, "L": float(grid.Ls),
                "ks_tilde": 1 / 12, "rule": "white noise: Ls given, dx = 1"}


def split_seed(seed):
    """The Philox key (two 32-bit words) of a seed in [0, 2**64)."""
    if not (isinstance(seed, (int, np.integer)) and 0 <= seed < 2**64):
        raise ParameterError("seed", "an integer in [0, 2**64)", seed)
    return np.uint32(seed & 0xFFFFFFFF), np.uint32(seed >> 32)


class SurfaceGenerator:
    """Topographies of a :class:`~clrough.model.Model` (or :class:`WhiteNoise`) on a device.

    Streams made with ``reuse=True`` (:meth:`stream`) share one set of buffers per shape
    across draws: fresh pages are slow to touch, and a draw at L~ = 1389 needs gigabytes.

    Parameters
    ----------
    device : clrough.device.Device
    model : clrough.model.Model or WhiteNoise
    fft : str, optional
        FFT backend name (``scipy``, ``vkfft``, ``clfft``); default per device type.
    """

    def __init__(self, device, model, fft=None):
        self.device = device
        self.model = model
        self.white = isinstance(model, WhiteNoise)
        self.fft = None if self.white else make_backend(device, fft)
        program = device.program("spectrum")
        self._fill_spectrum = cl.Kernel(program, "fill_spectrum")  # one Kernel each: reused
        self._fill_white = cl.Kernel(program, "fill_white")
        self._workspaces = {}  # shape -> _Workspace of the streams made with reuse=True

    @property
    def fft_name(self):
        return "none (white noise)" if self.white else self.fft.name

    def columns(self, shape):
        """Spectrum columns the FFT backend needs: the band |kx| <= ks if it is band-limited."""
        ny, nx = shape
        full = nx // 2 + 1
        if self.white:
            return 0  # no spectrum: heights are drawn directly
        if not self.fft.band_limited:
            return full
        return min(full, self.model.band(shape).columns)

    def band_rows(self, shape):
        """``(pos_rows, rows)`` of the spectrum rows that hold the band ``|ky| <= ks``.

        The rows ``ky = 0 .. pos_rows - 1``, then ``ky = pos_rows - rows .. -1`` (see
        ``kernels/spectrum.cl``); all ``ny`` rows when the band reaches past half of them.
        """
        ny = shape[0]
        top = self.model.band(shape).rows
        return (ny // 2 + 1, ny) if 2 * top + 1 >= ny else (top + 1, 2 * top + 1)

    @property
    def streamed(self):
        """Whether surfaces come in slabs of rows (host FFT, white noise), else whole."""
        return self.white or self.fft.band_limited

    @property
    def scratch_bytes(self):
        """Host bytes of the transforms' working memory while a slab is made."""
        return self.fft.scratch_bytes if self.streamed and not self.white else 0

    def stream_bytes(self, shape):
        """``(host, device, largest device buffer)`` bytes a stream of ``shape`` holds.

        Streamed: the kept columns (host) and the band of the spectrum (device); the slab's
        rows belong to the caller. Whole: the spectrum and the surface on the device.
        """
        ny, nx = shape
        if self.white:
            return 0, 0, 0
        if self.fft.band_limited:
            ncols = self.columns(shape)
            band = self.band_rows(shape)[1] * ncols * COMPLEX64
            return ny * ncols * COMPLEX64, band, band
        spectrum, heights = ny * (nx // 2 + 1) * COMPLEX64, ny * nx * FLOAT32
        return 0, spectrum + heights, max(spectrum, heights)

    def spectrum(self, shape, seed, draw, surface, ncols=None, rows=None, out=None):
        """Half spectrum (device, complex64, ``(rows, ncols)``; default ``(ny, nx//2 + 1)``).

        ``rows = (pos_rows, rows)`` as :meth:`band_rows` gives; ``out`` a device array of
        that shape to fill instead of a new one.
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

    def heights(self, shape, seed, draw, surface):
        """Heights (device, float32, ``shape = (ny, nx)``, x contiguous), height units."""
        return self.stream(shape, seed, draw, surface).rows(0, shape[0])

    def stream(self, shape, seed, draw, surface, reuse=False):
        """The surface as a :class:`Stream` of row slabs (see there).

        With ``reuse=True`` the stream takes this generator's buffers for ``shape``, and an
        earlier stream of that shape made so can no longer be read (it raises).
        """
        shape = tuple(shape)
        workspace = None
        if reuse:
            workspace = self._workspaces.setdefault(shape, _Workspace())
            workspace.owner = object()
        return Stream(self, shape, seed, draw, surface, workspace)

    def slider(self, seed, draw):
        return self.heights(self.model.grid.slider_shape, seed, draw, SLIDER)

    def track(self, seed, draw):
        return self.heights(self.model.grid.track_shape, seed, draw, TRACK)

    def white_rows(self, nx, y0, y1, seed, draw, surface, out=None):
        """Rows y0 .. y1 - 1 of a white-noise surface (device, float32), into ``out`` if given."""
        if out is None:
            out = cl_array.empty(self.device.queue, (y1 - y0, nx), np.float32)
        self._fill_white(self.device.queue, (nx, y1 - y0), None, out.data,
                         np.int32(nx), np.int32(y0), np.int32(y1), *split_seed(seed),
                         np.uint32(draw), np.uint32(surface))
        return out


class _Workspace:
    """Buffers of one surface shape, kept across draws: the band of the spectrum on the
    device, the kept columns on the host, and which stream owns them now."""

    def __init__(self):
        self.band = self.columns = self.owner = None

    def array(self, name, make, shape, dtype):
        """The buffer ``name``, made by ``make(shape, dtype)`` unless it has that shape already."""
        current = getattr(self, name)
        if current is None or current.shape != shape:
            setattr(self, name, None)  # free the old one before making the new one
            setattr(self, name, make(shape, dtype))
        return getattr(self, name)


class Stream:
    """One surface, produced in slabs of rows ``[y0, y1)`` (device float32 arrays).

    With the host FFT backend only the band-limited spectrum (columns ``|kx| <= ks``, rows
    ``|ky| <= ks``) is filled on the device; its columns are transformed along y on the host
    (complex64, ``ny x ~nx/12``), and each slab is then transformed along x straight into the
    slab's device array (mapped): the whole surface is never held. Device backends
    transform the whole surface once. White noise is drawn slab by slab.
    """

    def __init__(self, generator, shape, seed, draw, surface, workspace=None):
        self.generator, self.shape = generator, shape
        self.key = (seed, draw, surface)
        self._workspace = workspace
        self._owner = None if workspace is None else workspace.owner
        self._columns = self._whole = None
        if generator.white:
            return
        fft = generator.fft
        if fft.band_limited:
            self._columns = fft.along_y(self._band_columns())
        else:
            self._whole = fft.irfft2(generator.spectrum(shape, *self.key), shape)

    def _band_columns(self):
        """The kept spectrum columns on the host, every row, zero outside the band's rows."""
        gen, (ny, nx), queue = self.generator, self.shape, self.generator.device.queue
        ncols = gen.columns(self.shape)
        pos_rows, nrows = gen.band_rows(self.shape)
        if self._workspace is None:
            band = gen.spectrum(self.shape, *self.key, ncols=ncols, rows=(pos_rows, nrows))
            columns = np.empty((ny, ncols), np.complex64)
        else:
            band = self._workspace.array(
                "band", lambda s, t: cl_array.empty(queue, s, t), (nrows, ncols), np.complex64)
            columns = self._workspace.array("columns", np.empty, (ny, ncols), np.complex64)
            gen.spectrum(self.shape, *self.key, ncols=ncols, rows=(pos_rows, nrows), out=band)
        negative = nrows - pos_rows
        cl.enqueue_copy(queue, columns[:pos_rows], band.data)
        if negative:
            cl.enqueue_copy(queue, columns[ny - negative:], band.data,
                            src_offset=pos_rows * ncols * COMPLEX64)
        columns[pos_rows:ny - negative] = 0
        return columns

    def rows(self, y0, y1, out=None):
        """Heights of rows ``y0 .. y1 - 1`` (device, float32, ``(y1 - y0, nx)``).

        ``out``: a device array of that shape to write into (else a new one).
        """
        gen, (ny, nx), queue = self.generator, self.shape, self.generator.device.queue
        if not 0 <= y0 < y1 <= ny:
            raise ParameterError("rows", f"a range within [0, {ny}]", (y0, y1))
        if self._workspace is not None and self._workspace.owner is not self._owner:
            raise RuntimeError("this stream's buffers were taken by a newer stream")
        if out is not None and out.shape != (y1 - y0, nx):
            raise ParameterError("out", f"a device array of shape {(y1 - y0, nx)}", out.shape)
        if gen.white:
            return gen.white_rows(nx, y0, y1, *self.key, out=out)
        if self._whole is not None:
            if out is None:
                return self._whole if (y0, y1) == (0, ny) else self._whole[y0:y1].copy()
            cl.enqueue_copy(queue, out.data, self._whole.data, byte_count=out.nbytes,
                            src_offset=y0 * nx * FLOAT32)
            return out
        out = cl_array.empty(queue, (y1 - y0, nx), np.float32) if out is None else out
        heights, _ = cl.enqueue_map_buffer(queue, out.data, cl.map_flags.WRITE_INVALIDATE_REGION,
                                           0, out.shape, np.float32)
        try:  # on a CPU device the mapped buffer is the device memory itself: no copy
            gen.fft.rows(self._columns, nx, y0, y1, out=heights)
        finally:
            heights.base.release(queue)
        return out


# --- numpy twins -------------------------------------------------------------------------

_PHILOX_M = (np.uint64(0xD2511F53), np.uint64(0xCD9E8D57))
_PHILOX_W = (np.uint32(0x9E3779B9), np.uint32(0xBB67AE85))


def philox4x32(counter, key, rounds=10):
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


def _unit(word):
    return (word >> np.uint32(8)).astype(np.float64) * 2.0**-24


def spectrum_reference(model, shape, seed, draw, surface):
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


def heights_reference(model, shape, seed, draw, surface):
    """Numpy twin of :meth:`SurfaceGenerator.heights` (float64)."""
    ny, nx = shape
    if isinstance(model, WhiteNoise):
        i, j = np.meshgrid(np.arange(nx, dtype=np.uint32), np.arange(ny, dtype=np.uint32))
        zeros = np.zeros_like(i)
        r = philox4x32([i, j, zeros + np.uint32(draw), zeros + np.uint32(surface | 0x80000000)],
                       [zeros + k for k in split_seed(seed)])
        u1 = 1.0 - _unit(r[0])
        return np.sqrt(-2 * np.log(u1)) * np.cos(2 * np.pi * _unit(r[1]))
    return np.fft.irfft2(spectrum_reference(model, shape, seed, draw, surface), s=shape)
