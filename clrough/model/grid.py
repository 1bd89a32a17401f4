"""The simulation grid: its rule (``Ls`` the smallest FFT-friendly count at or above
``L/dx_max``, ``dx = L/Ls``), the slider's and the track's sizes (:class:`Grid`) and the modes
of a PSD's band on a surface's lattice (:class:`LatticeBand`)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ..errors import ParameterError
from .psd import PSD

POINTS_PER_SHORTEST_WAVELENGTH = 12  # the paper's default P: dx <= 1/(P ks)
TRACK_FACTOR = 5
FFT_SMOOTH_BOUND = 5  # largest prime factor of a grid count (bench/fftlen.py)


def grid_rule(points_per_wavelength: int = POINTS_PER_SHORTEST_WAVELENGTH) -> str:
    """The grid rule in words, with ``P`` points per shortest wavelength (``dx_max = 1/(P ks)``)."""
    return (
        f"Ls = smallest count >= L/dx_max with prime factors <= {FFT_SMOOTH_BOUND}, "
        f"dx = L/Ls, dx_max = 1/({points_per_wavelength} ks); modes kL <= |k| <= ks "
        "decided on lattice indices"
    )


GRID_RULE = grid_rule()
MAX_LS = 2**26  # slider points per side: 5 Ls track columns stay within int32 indices


def smooth_ceil(n: int, bound: int = FFT_SMOOTH_BOUND) -> int:
    """The smallest integer ``>= n`` whose prime factors are all ``<= bound`` (2 <= bound <= 13).

    Enumerates the products of the odd primes' powers below the next power of two, each
    completed by a power of two: ``O(log(n)**(primes - 1))`` steps, no search over integers.
    """
    n = max(1, int(n))
    primes = [p for p in (3, 5, 7, 11, 13) if p <= bound]
    best = 1 << (n - 1).bit_length()  # a power of two is always smooth

    def search(value: int, i: int) -> None:
        nonlocal best
        if i == len(primes):
            while value < n:
                value *= 2
            best = min(best, value)
            return
        while value < best:
            search(value, i + 1)
            value *= primes[i]

    search(1, 0)
    return best


@dataclass(frozen=True)
class Grid:
    """Sizes of the discretised slider and track (points), and the grid step ``dx`` (length).

    Arrays are stored ``[y, x]`` with x, the sliding direction, contiguous. The slider's side
    is ``L = Ls * dx``: both surfaces are periodic over the spectral lattice of their own
    shape, ``k = (mx / (nx dx), my / (ny dx))`` in cycles per length.
    """

    Ls: int
    dx: float
    track_factor: int = TRACK_FACTOR

    @property
    def L(self) -> float:
        """Slider side ``Ls * dx``, length units."""
        return self.Ls * self.dx

    @property
    def slider_shape(self) -> tuple[int, int]:
        """``(Ls, Ls)`` points."""
        return (self.Ls, self.Ls)

    @property
    def track_shape(self) -> tuple[int, int]:
        """``(Ls, track_factor * Ls)`` points."""
        return (self.Ls, self.track_factor * self.Ls)

    @property
    def positions(self) -> int:
        """Number of slider positions u = 0 ... (track_factor - 1) * Ls."""
        return (self.track_factor - 1) * self.Ls + 1


@dataclass(frozen=True)
class LatticeBand:
    """The modes of an ``ny x nx`` surface that lie in the PSD's band ``kL <= |k| <= ks``.

    Mode ``(mx, my)`` has ``k = (mx/(nx dx), my/(ny dx))``. With ``g = gcd(nx, ny)``,
    ``q = (mx wx)**2 + (my wy)**2`` (``wx = ny/g``, ``wy = nx/g``) is the integer
    ``|k|**2 (nx ny dx/g)**2``; a mode is in the band when ``q_lo <= q <= q_hi``. The bounds
    are rounded outward by a relative 1e-9, so a mode meant to sit on kL or ks (the slider's
    fundamental ``1/L`` above all) is never lost to floating-point rounding; lattice values
    of ``q`` are integers, far apart compared with that margin.
    """

    wx: int
    wy: int
    q_lo: int
    q_hi: int
    scale: float  # nx ny dx / g, length: q = (|k| scale)**2

    MARGIN = 1e-9

    @classmethod
    def of(cls, psd: PSD, shape: tuple[int, int], dx: float) -> LatticeBand:
        """The band of ``psd`` on a surface of ``shape = (ny, nx)`` with grid step ``dx``."""
        ny, nx = shape
        g = math.gcd(nx, ny)
        scale = nx * ny * dx / g
        band = cls(
            wx=ny // g,
            wy=nx // g,
            q_lo=math.ceil((psd.kL * scale) ** 2 * (1 - cls.MARGIN)),
            q_hi=math.floor((psd.ks * scale) ** 2 * (1 + cls.MARGIN)),
            scale=scale,
        )
        if (nx // 2 * band.wx) ** 2 + (ny // 2 * band.wy) ** 2 >= 2**63:
            raise ParameterError("shape", "small enough for 64-bit lattice indices", shape)
        return band

    @property
    def columns(self) -> int:
        """Half-spectrum columns that hold the band: ``mx <= sqrt(q_hi)/wx``, plus ``mx = 0``."""
        return math.isqrt(self.q_hi) // self.wx + 1

    @property
    def rows(self) -> int:
        """Largest ``|my|`` in the band: ``sqrt(q_hi)/wy``."""
        return math.isqrt(self.q_hi) // self.wy

    def contains(self, mx: ArrayLike, my: ArrayLike) -> np.ndarray:
        """Whether modes ``(mx, my)`` (integer arrays) are in the band."""
        q = (np.asarray(mx, np.int64) * self.wx) ** 2 + (np.asarray(my, np.int64) * self.wy) ** 2
        return (q >= self.q_lo) & (q <= self.q_hi)
