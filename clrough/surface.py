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

    def spectrum(self, shape, seed, draw, surface, ncols=None):
        """Half spectrum (device, complex64, ``(ny, ncols)``; default ``nx//2 + 1``)."""
        ny, nx = shape
        ncols = nx // 2 + 1 if ncols is None else ncols
        psd, dx, band = self.model.psd, self.model.grid.dx, self.model.band(shape)
        out = cl_array.empty(self.device.queue, (ny, ncols), np.complex64)
        f32, i64 = np.float32, np.int64
        self._fill_spectrum(
            self.device.queue, (ncols, ny), None, out.data,
            np.int32(nx), np.int32(ny), np.int32(ncols), f32(dx), f32(psd.S0), f32(psd.kl),
            f32(psd.alpha), i64(band.wx), i64(band.wy), i64(band.q_lo), i64(band.q_hi),
            *split_seed(seed), np.uint32(draw), np.uint32(surface))
        return out

    def heights(self, shape, seed, draw, surface):
        """Heights (device, float32, ``shape = (ny, nx)``, x contiguous), height units."""
        return self.stream(shape, seed, draw, surface).rows(0, shape[0])

    def stream(self, shape, seed, draw, surface):
        """The surface as a :class:`Stream` of row slabs (see there)."""
        return Stream(self, tuple(shape), seed, draw, surface)

    def slider(self, seed, draw):
        return self.heights(self.model.grid.slider_shape, seed, draw, SLIDER)

    def track(self, seed, draw):
        return self.heights(self.model.grid.track_shape, seed, draw, TRACK)

    def white_rows(self, nx, y0, y1, seed, draw, surface):
        """Rows y0 .. y1 - 1 of a white-noise surface (device, float32)."""
        out = cl_array.empty(self.device.queue, (y1 - y0, nx), np.float32)
        self._fill_white(self.device.queue, (nx, y1 - y0), None, out.data,
                         np.int32(nx), np.int32(y0), np.int32(y1), *split_seed(seed),
                         np.uint32(draw), np.uint32(surface))
        return out


class Stream:
    """One surface, produced in slabs of rows ``[y0, y1)`` (device float32 arrays).

    With the host FFT backend only the band-limited spectrum columns are transformed along y
    (complex64, ``ny x ~nx/12``, held on the host), and each slab is then transformed along
    x: the whole surface is never held. Device backends transform the whole surface once.
    White noise is drawn slab by slab.
    """

    def __init__(self, generator, shape, seed, draw, surface):
        self.generator, self.shape = generator, shape
        self.key = (seed, draw, surface)
        self._columns = self._whole = None
        if generator.white:
            return
        fft = generator.fft
        spectrum = generator.spectrum(shape, *self.key, ncols=generator.columns(shape))
        if fft.band_limited:
            host = spectrum.get(generator.device.queue)
            del spectrum  # free the device copy before the (in-place) transform along y
            self._columns = fft.along_y(host)
        else:
            self._whole = fft.irfft2(spectrum, shape)

    def rows(self, y0, y1):
        """Heights of rows ``y0 .. y1 - 1`` (device, float32, ``(y1 - y0, nx)``)."""
        gen, (ny, nx) = self.generator, self.shape
        if not 0 <= y0 < y1 <= ny:
            raise ParameterError("rows", f"a range within [0, {ny}]", (y0, y1))
        if gen.white:
            return gen.white_rows(nx, y0, y1, *self.key)
        if self._whole is not None:
            return self._whole if (y0, y1) == (0, ny) else self._whole[y0:y1].copy()
        return cl_array.to_device(gen.device.queue, gen.fft.rows(self._columns, nx, y0, y1))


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
