"""The models of the topographies, the PSD's closed-form moments, and the simulation grid.

Conventions (see ``docs/conventions.md``): wavenumbers in cycles per unit length,
``k = 1/wavelength``; radial moments ``M_i = 2*pi * int k**(i+1) S(k) dk``;
``Rq = sqrt(M0)``, ``lambda0 = sqrt(M0/M2)/2``, ``delta_z = sqrt(1 - M1**2/(M0*M2))``.
The PSD is zero below ``kL`` (default ``1/L``) and above ``ks``. The grid (:meth:`Model.grid`):
``Ls`` is the smallest FFT-friendly count (prime factors <= ``FFT_SMOOTH_BOUND``) at or above
``L/dx_max`` with ``dx_max = 1/(12*ks)``, and ``dx = L/Ls``: the slider is exactly ``L`` wide,
so its fundamental ``1/L`` is ``kL`` itself.

Two models of both surfaces satisfy :class:`SurfaceModel`: :class:`Model` (Gaussian
topographies of a PSD, the paper's) and :class:`WhiteNoise` (independent heights, the
extreme-value limit).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import brentq

from .errors import ParameterError, real
from .spectral import bandwidth, central_wavelength

POINTS_PER_SHORTEST_WAVELENGTH = 12  # at least: dx <= 1/(12 ks)
TRACK_FACTOR = 5
FFT_SMOOTH_BOUND = 5  # largest prime factor of a grid count (bench/fftlen.py)
GRID_RULE = (f"Ls = smallest count >= L/dx_max with prime factors <= {FFT_SMOOTH_BOUND}, "
             "dx = L/Ls, dx_max = 1/(12 ks); modes kL <= |k| <= ks decided on lattice indices")
MAX_LS = 2**26  # slider points per side: 5 Ls track columns stay within int32 indices
# The dimensionless case's domain (the paper: 3 <= alpha <= 4, 0.05 <= b <= 1). Within it the
# PSD's closed forms stay finite in float64 for any slider (b**(2 - alpha) <= 1e216) and
# lambda0 = 1 is solved by a bracketed root; a case of a bigger grid than MAX_LS is refused.
ALPHA_MAX = 20.0  # Hurst exponent alpha/2 - 1 <= 9
B_MIN = 1e-12  # twelve decades of self-affine band


def check_alpha(alpha: object, name: str = "alpha") -> float:
    """The PSD slope as a float, or a ParameterError naming ``name``: finite, in (2, ALPHA_MAX]."""
    return real(alpha, name, f"a number in (2, {ALPHA_MAX:g}]", lambda a: 2 < a <= ALPHA_MAX)


def check_b(b: object, name: str = "b") -> float:
    """``kl/ks`` as a float, or a ParameterError naming ``name``: finite, in [B_MIN, 1]."""
    return real(b, name, f"a number in [{B_MIN:g}, 1]", lambda v: B_MIN <= v <= 1)


def check_L_tilde(L_tilde: object, name: str = "L_tilde") -> float:
    """``L/lambda0`` as a float, or a ParameterError naming ``name``: finite, > 0 (the grid
    then refuses a slider of more than MAX_LS points per side)."""
    return real(L_tilde, name, "a finite number > 0", lambda v: v > 0)


def check_kL_factor(kL_factor: object, name: str = "kL_factor") -> float:
    """``kL L`` as a float, or a ParameterError naming ``name``: finite, >= 0."""
    return real(kL_factor, name, "a finite number >= 0", lambda v: v >= 0)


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


def _power_integral(a: float, b: float, p: float) -> float:
    """``int_a^b k**(p-1) dk`` for any real p, stable near and at p = 0 (the log case)."""
    log_ratio = np.log(b / a)
    x = p * log_ratio
    phi = 1.0 if x == 0 else np.expm1(x) / x
    return a**p * log_ratio * phi


MIN_WHITE_LS = 16
"""Smallest white-noise slider side: its 4 Ls + 1 = 65 positions give the analysis's PSD
tail fit (from ks_tilde = 1/12 to half the Nyquist) at least 3 Welch frequencies."""


@dataclass(frozen=True)
class PSD:
    """Radial isotropic PSD: ``S0`` on [kL, kl), ``S0*(kl/k)**alpha`` on [kl, ks], 0 elsewhere.

    Parameters
    ----------
    S0 : float
        Plateau level, length**4 (height**2 * length**2).
    kL, kl, ks : float
        Lowest, roll-off and highest wavenumbers, cycles per length, ``0 <= kL < kl <= ks``.
    alpha : float
        Slope of the self-affine part, ``alpha > 2`` (Hurst exponent ``alpha/2 - 1``).
    """

    S0: float
    kL: float
    kl: float
    ks: float
    alpha: float

    def __post_init__(self) -> None:
        # plain comparisons: a campaign's loader builds hundreds of thousands of these
        if not (self.alpha > 2 and math.isfinite(self.alpha)):
            raise ParameterError("alpha", "a finite number > 2", self.alpha)
        if not (self.S0 > 0 and math.isfinite(self.S0)):
            raise ParameterError("S0", "a finite number > 0", self.S0)
        if not (self.ks > 0 and math.isfinite(self.ks)):
            raise ParameterError("ks", "a finite number > 0", self.ks)
        if not 0 < self.kl <= self.ks:
            raise ParameterError("kl", f"in (0, ks={self.ks}]", self.kl)
        if not 0 <= self.kL < self.kl:
            raise ParameterError(
                "kL", f"in [0, kl={self.kl:.6g}) so the PSD has a plateau (a larger slider)", self.kL)

    def __call__(self, k: ArrayLike) -> np.ndarray:
        """S(k) for radial wavenumbers k (cycles per length), length**4."""
        k = np.asarray(k, dtype=float)
        return np.where((k >= self.kL) & (k <= self.ks), self.level(k), 0.0)

    def level(self, k: ArrayLike) -> np.ndarray:
        """S(k) without the band limits: ``S0`` below ``kl``, ``S0 (kl/k)**alpha`` above."""
        k = np.asarray(k, dtype=float)
        with np.errstate(divide="ignore"):
            return np.where(k < self.kl, self.S0, self.S0 * (self.kl / k) ** self.alpha)

    def moment(self, i: int) -> float:
        """Radial moment ``M_i = 2*pi int k**(i+1) S(k) dk`` in closed form.

        The power-law integral is written as ``kl**p ln(ks/kl) expm1(x)/x`` with
        ``p = i + 2 - alpha``, ``x = p ln(ks/kl)``: it reduces exactly to the paper's
        logarithmic cases (alpha = 3 for M1, alpha = 4 for M2) and stays accurate near them.
        """
        n = i + 2
        plateau = (self.kl**n - self.kL**n) / n
        try:
            tail = self.kl**self.alpha * _power_integral(self.kl, self.ks, n - self.alpha)
        except OverflowError:  # kl**alpha or kl**(n - alpha) alone past float64; not kl**n
            tail = self.kl**n * _power_integral(1.0, self.ks / self.kl, n - self.alpha)
        return 2 * np.pi * self.S0 * (plateau + tail)

    @property
    def M0(self) -> float:
        """Zeroth moment, height**2."""
        return self.moment(0)

    @property
    def M1(self) -> float:
        """First moment, height**2 per length."""
        return self.moment(1)

    @property
    def M2(self) -> float:
        """Second moment, height**2 per length**2."""
        return self.moment(2)

    @property
    def Rq(self) -> float:
        """rms height, height units."""
        return np.sqrt(self.M0)

    @property
    def lambda0(self) -> float:
        """Central wavelength ``sqrt(M0/M2)/2`` (:func:`clrough.spectral.central_wavelength`),
        length units."""
        return central_wavelength(self.M0, self.M2)

    @property
    def delta_z(self) -> float:
        """Spectral bandwidth ``sqrt(1 - M1**2/(M0 M2))`` (:func:`clrough.spectral.bandwidth`),
        in [0, 1]."""
        return bandwidth(self.M0, self.M1, self.M2)

    @property
    def b(self) -> float:
        """``kl/ks``, in (0, 1]."""
        return self.kl / self.ks

    @property
    def H(self) -> float:
        """Hurst exponent ``alpha/2 - 1``."""
        return self.alpha / 2 - 1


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
        band = cls(wx=ny // g, wy=nx // g,
                   q_lo=math.ceil((psd.kL * scale) ** 2 * (1 - cls.MARGIN)),
                   q_hi=math.floor((psd.ks * scale) ** 2 * (1 + cls.MARGIN)), scale=scale)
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


class SurfaceModel(Protocol):
    """What a run needs of a model of both surfaces (slider and track, independent draws).

    ``Rq`` (height units) and ``lambda0`` (length units) make the outputs dimensionless:
    ``d0_tilde = d0/(sqrt(2) Rq)``, ``u_tilde = u/lambda0``.
    """

    @property
    def grid(self) -> Grid:
        """The slider's and the track's grid."""

    @property
    def size_name(self) -> str:
        """The parameter that sets the grid's size, as a refusal names it (``L_tilde``, ``Ls``)."""

    @property
    def N(self) -> float:
        """The number of independent heights of the EVT, ``g(Y) = N p(Y) P(Y)**(N - 1)``."""

    @property
    def Rq(self) -> float:
        """rms height, height units."""

    @property
    def lambda0(self) -> float:
        """Central wavelength, length units."""

    @property
    def delta_z(self) -> float | None:
        """Spectral bandwidth, in [0, 1]; None without a spectrum."""

    def params(self, draws: int, seed: int) -> dict:
        """The ``params`` that a run of ``draws`` draws of ``seed`` records in ``summary.json``."""

    def grid_record(self) -> dict:
        """The grid as recorded in ``summary.json``."""


@dataclass(frozen=True)
class Model:
    """A simulation case: the PSD of both surfaces and the slider side ``L`` (length)."""

    psd: PSD
    L: float
    track_factor: int = TRACK_FACTOR

    size_name = "L_tilde"

    @classmethod
    def from_physical(cls, S0: float, kl: float, ks: float, alpha: float, L: float,
                      kL: float | None = None, track_factor: int = TRACK_FACTOR) -> Model:
        """Build from S0 (length**4), kl, ks (cycles/length), alpha and L (length).

        ``kL`` defaults to ``1/L``.
        """
        real(L, "L", "a finite number > 0", lambda v: v > 0)
        psd = PSD(S0=S0, kL=1.0 / L if kL is None else kL, kl=kl, ks=ks, alpha=alpha)
        return cls(psd=psd, L=L, track_factor=track_factor)

    @classmethod
    def from_dimensionless(cls, alpha: float, b: float, L_tilde: float, kL_factor: float = 1.0,
                           track_factor: int = TRACK_FACTOR) -> Model:
        """Build in the units Rq = 1, lambda0 = 1 from alpha, b = kl/ks and L_tilde = L/lambda0.

        ``kL = kL_factor / L``. ``ks`` is solved so that lambda0 = 1, then S0 so that Rq = 1.
        """
        alpha, b = check_alpha(alpha), check_b(b)
        L_tilde, kL_factor = check_L_tilde(L_tilde), check_kL_factor(kL_factor)
        kL = kL_factor / L_tilde

        def lambda0_minus_one(ks: float) -> float:
            return PSD(1.0, kL, b * ks, ks, alpha).lambda0 - 1.0

        # kL < kl needs L_tilde above a threshold proportional to kL_factor (closed form,
        # scale-free): checked first, so that no PSD of an absurd scale is ever evaluated
        needed = _smallest_L_tilde(alpha, b, kL_factor)
        ks_min = max(kL / b * (1 + 1e-12), 1e-6)
        if kL > 0 and (L_tilde < needed * (1 - 1e-6) or lambda0_minus_one(ks_min) <= 0):
            if kL_factor != 1:
                raise ParameterError(
                    "kL_factor", f"< {L_tilde / _smallest_L_tilde(alpha, b, 1.0):.4g} for "
                    f"alpha={alpha:.12g}, b={b:.12g}, L_tilde={L_tilde:.12g} so that kL < kl",
                    kL_factor)
            raise ParameterError(
                "L_tilde", f"> {needed:.4g} for alpha={alpha:.12g}, b={b:.12g} so that kL < kl",
                L_tilde)
        # lambda0 scales as 1/ks without the cut at kL, which only lowers it: the root lies
        # below the uncut PSD's; the usual bracket's end (1e6) holds it but for very steep,
        # narrow PSDs (alpha = 20, b = 1e-12: ks ~ 7e11)
        hi = 1e6
        if not (ks_min < hi and lambda0_minus_one(hi) < 0):
            hi = 2 * PSD(1.0, 0.0, b, 1.0, alpha).lambda0  # lambda0 = 1/2 there, uncut
        ks = brentq(lambda0_minus_one, ks_min, hi, xtol=1e-15, rtol=1e-15)
        unit = PSD(1.0, kL, b * ks, ks, alpha)
        psd = PSD(1.0 / unit.M0, kL, b * ks, ks, alpha)
        return cls(psd=psd, L=float(L_tilde), track_factor=track_factor)

    @property
    def L_tilde(self) -> float:
        """Slider side in units of lambda0."""
        return self.L / self.psd.lambda0

    @property
    def N(self) -> float:
        """The paper's number of independent patches, ``(4/pi) L_tilde**2``."""
        return 4 / np.pi * self.L_tilde**2

    @property
    def Rq(self) -> float:
        """rms height of the PSD, height units."""
        return self.psd.Rq

    @property
    def lambda0(self) -> float:
        """Central wavelength of the PSD, length units."""
        return self.psd.lambda0

    @property
    def delta_z(self) -> float:
        """Spectral bandwidth of the PSD, in [0, 1]."""
        return float(self.psd.delta_z)

    @property
    def L_over_dx_max(self) -> float:
        """``L / dx_max`` with ``dx_max = 1/(12 ks)``: the paper's points per side (a float)."""
        return self.L * POINTS_PER_SHORTEST_WAVELENGTH * self.psd.ks

    @property
    def grid(self) -> Grid:
        """The grid: ``Ls`` the smallest smooth count ``>= L/dx_max`` and ``dx = L/Ls``.

        ``dx <= 1/(12 ks)`` (at least twelve points per shortest wavelength) and the slider is
        exactly ``L`` wide, so its fundamental modes ``|k| = 1/L`` lie on the lattice at
        ``kL`` (default ``1/L``); every FFT length (``Ls``, ``track_factor * Ls``) has prime
        factors ``<= FFT_SMOOTH_BOUND`` when ``track_factor`` has.
        """
        points = self.L_over_dx_max
        if not points <= MAX_LS:
            raise ParameterError("L_tilde", f"small enough for at most {MAX_LS} points per side "
                                 f"(L/dx = {points:.4g})", float(f"{self.L_tilde:.12g}"))
        # a hair of tolerance: L/dx_max = 500.0000000001 from rounding still needs 500 points
        Ls = smooth_ceil(math.ceil(points * (1 - 1e-12)))
        return Grid(Ls=Ls, dx=self.L / Ls, track_factor=self.track_factor)

    def params(self, draws: int, seed: int) -> dict:
        """The ``params`` of ``summary.json``: the case, seed and draws, and the PSD."""
        psd = self.psd
        return {"model": "psd", "alpha": psd.alpha, "b": psd.b, "L_tilde": self.L_tilde,
                "track_factor": self.track_factor, "seed": seed, "draws": draws, "kL": psd.kL,
                "S0": psd.S0, "kl": psd.kl, "ks": psd.ks, "L": self.L, "Rq": psd.Rq,
                "lambda0": psd.lambda0}

    def grid_record(self) -> dict:
        """The grid as recorded in ``summary.json``: sizes, steps and the rule that made them."""
        grid, lambda0 = self.grid, self.psd.lambda0
        return {"slider_shape": list(grid.slider_shape), "track_shape": list(grid.track_shape),
                "positions": grid.positions, "dx": grid.dx, "dU": grid.dx / lambda0,
                "L": grid.L, "dx_max": 1 / (POINTS_PER_SHORTEST_WAVELENGTH * self.psd.ks),
                "L_over_dx_max": self.L_over_dx_max, "ks_tilde": self.psd.ks * lambda0,
                "rule": GRID_RULE}

    def band(self, shape: tuple[int, int]) -> LatticeBand:
        """The :class:`LatticeBand` of this model's PSD on a surface of ``shape`` (its grid)."""
        return LatticeBand.of(self.psd, shape, self.grid.dx)


@dataclass(frozen=True)
class WhiteNoise:
    """Uncorrelated heights: each grid point an independent standard Gaussian (Rq = 1).

    The extreme-value limit of the problem: d0 then follows EVT exactly with N = Ls**2.
    ``Ls`` is the slider side in points; the grid step is 1, the unit of length, and so is
    ``lambda0`` (positions ``u_tilde`` count grid steps). ``delta_z`` is None: no spectrum.
    """

    Ls: int
    track_factor: int = TRACK_FACTOR

    Rq = 1.0
    lambda0 = 1.0
    delta_z = None
    size_name = "Ls"

    def __post_init__(self) -> None:
        if not (isinstance(self.Ls, (int, np.integer)) and not isinstance(self.Ls, bool)
                and MIN_WHITE_LS <= self.Ls <= MAX_LS):
            raise ParameterError("Ls", f"an integer in [{MIN_WHITE_LS}, {MAX_LS}]", self.Ls)

    @property
    def grid(self) -> Grid:
        """``Ls`` points per side, ``dx = 1``."""
        return Grid(Ls=int(self.Ls), dx=1.0, track_factor=self.track_factor)

    @property
    def N(self) -> float:
        """``Ls**2``: every height of the slider is independent."""
        return float(self.Ls) ** 2

    def params(self, draws: int, seed: int) -> dict:
        """The ``params`` of ``summary.json``: the slider side, seed and draws."""
        return {"model": "white", "Ls": int(self.Ls), "track_factor": self.track_factor,
                "seed": seed, "draws": draws}

    def grid_record(self) -> dict:
        """The grid as recorded in ``summary.json`` (lengths in grid steps)."""
        grid = self.grid
        return {"slider_shape": list(grid.slider_shape), "track_shape": list(grid.track_shape),
                "positions": grid.positions, "dx": 1.0, "dU": 1.0, "L": float(grid.Ls),
                "ks_tilde": 1 / 12, "rule": "white noise: Ls given, dx = 1"}


def _smallest_L_tilde(alpha: float, b: float, kL_factor: float) -> float:
    """The L_tilde at which kL reaches kl (the plateau vanishes), for the error message."""
    # With kl -> kL the PSD is a pure power law on [kL, kL/b], so lambda0 * kL is fixed.
    kl = 1.0 + 1e-9
    with np.errstate(over="ignore"):  # a huge kL_factor: inf, refused
        return kL_factor / PSD(1.0, 1.0, kl, kl / b, alpha).lambda0
