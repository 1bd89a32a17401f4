"""Given topographies (measured or any): reading, cutting, masks, levelling, resampling and
their spectral moments, for :mod:`clrough.measured`.

A :class:`Topography` holds heights ``z[y, x]`` (clrough's order: x, the sliding direction,
is the second, contiguous axis) with its grid steps and length unit; heights are in the same
unit as lengths.

Formats (:func:`read_topography`, by file suffix):

- ``.npy``: a 2-D array ``z[y, x]``; its step is given (``dx``, and ``unit``);
- ``.npz``: ``heights`` (or ``z``) ``[y, x]``, and optionally ``dx``, ``dy``, ``unit``;
- ``.txt``, ``.csv``, ``.dat``, ``.asc``: a matrix of heights, one row of the file per y
  (``#`` comments; header lines ``# dx = 0.5``, ``# dy = 0.5``, ``# unit = um`` state the
  grid, else ``dx``/``unit`` are given);
- ``.xyz``: three columns x, y, z, one point per line, on a complete regular grid (the step
  is read from the coordinates; a missing point is undefined);
- anything else: SurfaceTopography's readers (``pip install clrough[topography]``), every
  format it reads (``.nc``, ``.x3p``, ``.sur``, ``.opd``, ``.di``, ``.ibw``, ...); its arrays
  are indexed ``[x, y]`` and are transposed here.

Undefined points (NaN, masked values, missing ``.xyz`` points) are never taken as heights:
the region used must hold none (:func:`check_defined`), else a ParameterError says how many
and where; cut them out with a region.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from .errors import ParameterError
from .io import read_npy, read_npz, size_text
from .spectral import bandwidth, central_wavelength

Region = tuple[int, int, int, int]
"""``(x0, x1, y0, y1)``: grid points of a file, ends exclusive."""
Source = object
"""A topography input: a path, an array ``z[y, x]``, a :class:`Topography` or a
SurfaceTopography topography."""
UNITS = {"m": 1.0, "mm": 1e-3, "um": 1e-6, "µm": 1e-6, "μm": 1e-6, "micron": 1e-6,
         "nm": 1e-9, "A": 1e-10, "Å": 1e-10, "pm": 1e-12}
"""Length units clrough converts between (metres per unit)."""
LEVELS = ("plane", "mean", "quadratic", "none")
RESAMPLERS = ("fourier", "linear")
WINDOWS = ("hann", "none")
TEXT_SUFFIXES = (".txt", ".csv", ".dat", ".asc")
STEP_RTOL = 1e-9  # steps this close are the same step
M2_FRACTION = 0.99  # k_s: the radial wavenumber holding this fraction of M2


@dataclass(frozen=True)
class Topography:
    """Heights ``z[y, x]`` on a regular grid.

    Parameters
    ----------
    heights : numpy.ndarray
        float64 ``(ny, nx)``, in ``unit``; NaN where undefined.
    dx, dy : float
        Grid steps along x (axis 1) and y (axis 0), ``unit``.
    unit : str
        Length unit of steps and heights (a key of :data:`UNITS`, or any name when both
        surfaces share it).
    source : str
        Where it came from (a path, or ``"array"``), for the summary.
    """

    heights: np.ndarray
    dx: float
    dy: float
    unit: str = "unit"
    source: str = "array"

    @property
    def shape(self) -> tuple[int, int]:
        """``(ny, nx)``."""
        return self.heights.shape

    def record(self) -> dict:
        """Shape, steps, unit and source, for ``summary.json``."""
        return {"source": self.source, "shape": list(self.shape), "dx": self.dx,
                "dy": self.dy, "unit": self.unit}


def as_topography(obj: object, name: str, dx: float | None = None, dy: float | None = None,
                  unit: str | None = None) -> Topography:
    """A :class:`Topography` of ``obj``: one already, a path (:func:`read_topography`), a
    SurfaceTopography topography (``heights()`` indexed ``[x, y]``, transposed here) or an
    array ``z[y, x]`` with its step ``dx`` (``dy`` default ``dx``) in ``unit``.

    ``name`` names the parameter in errors (``track``, ``slider``).
    """
    if isinstance(obj, Topography):
        return obj
    if isinstance(obj, (str, Path)):
        return read_topography(obj, name, dx, dy, unit)
    if hasattr(obj, "heights") and hasattr(obj, "physical_sizes"):
        return _from_surface_topography(obj, name, str(getattr(obj, "info", {}).get(
            "source", "SurfaceTopography object")))
    masked = np.ma.asarray(obj)
    _heights(masked.data, name)  # real numbers: complex heights are refused, not cut
    heights = _heights(np.ma.filled(masked.astype(float), np.nan), name)
    return Topography(heights, *_steps(name, dx, dy), unit or "unit", "array")


def read_topography(path: str | Path, name: str, dx: float | None = None,
                    dy: float | None = None, unit: str | None = None) -> Topography:
    """Read a topography file (formats: module docstring); ``dx``, ``dy``, ``unit`` serve
    files that do not state their grid. A file that does not parse: ParameterError naming
    ``name``."""
    path = Path(path)
    if not path.is_file():
        raise ParameterError(name, "an existing topography file", str(path))
    suffix = path.suffix.lower()
    try:
        if suffix == ".npy":
            heights, meta = read_npy(path), {}
        elif suffix == ".npz":
            heights, meta = _read_npz(path)
        elif suffix in TEXT_SUFFIXES:
            heights, meta = _read_text(path)
        elif suffix == ".xyz":
            heights, meta = _read_xyz(path)
        else:
            return _read_surface_topography(path, name)
    except ParameterError:
        raise
    except (OSError, ValueError, KeyError, EOFError) as exc:
        raise ParameterError(name, f"a readable {suffix or 'topography'} file ({exc})",
                             str(path)) from exc
    heights = _heights(heights, name, str(path))
    meta = {"dx": dx, "dy": dy, "unit": unit, **{k: v for k, v in meta.items() if v is not None}}
    steps = _steps(name, meta["dx"], meta["dy"], str(path))
    return Topography(heights, *steps, meta["unit"] or "unit", str(path))


def _heights(heights: ArrayLike, name: str, source: str = "array") -> np.ndarray:
    heights = np.asarray(heights)
    real_numbers = (np.issubdtype(heights.dtype, np.integer)
                    or np.issubdtype(heights.dtype, np.floating))
    if heights.ndim != 2 or min(heights.shape) < 2 or not real_numbers:
        raise ParameterError(name, "a 2-D array of real heights z[y, x], at least 2 x 2",
                             f"{source}: shape {heights.shape}, {heights.dtype}")
    return heights.astype(np.float64)


def _steps(name: str, dx: float | None, dy: float | None,
           source: str = "array") -> tuple[float, float]:
    if dx is None:
        raise ParameterError(f"{name} grid step (--dx)", "given for a file or array that "
                             "does not state it", source)
    dy = dx if dy is None else dy
    for label, step in (("dx", dx), ("dy", dy)):
        if not (isinstance(step, (int, float, np.number)) and math.isfinite(step) and step > 0):
            raise ParameterError(f"{name} {label}", "a finite step > 0", step)
    return float(dx), float(dy)


def _read_npz(path: Path) -> tuple[np.ndarray, dict]:
    f = read_npz(path)
    key = "heights" if "heights" in f else "z"
    meta = {k: (str(f[k]) if k == "unit" else float(f[k])) if k in f else None
            for k in ("dx", "dy", "unit")}
    return f[key], meta


_HEADER = re.compile(r"#\s*(dx|dy|unit)\s*[=:]\s*(\S+)", re.IGNORECASE)


def _read_text(path: Path) -> tuple[np.ndarray, dict]:
    meta = {}
    with open(path, encoding="utf-8") as f:
        for line in f:
            match = _HEADER.match(line.strip())
            if match:
                key, value = match.group(1).lower(), match.group(2)
                meta[key] = value if key == "unit" else float(value)
    delimiter = "," if path.suffix.lower() == ".csv" else None
    return np.loadtxt(path, comments="#", delimiter=delimiter, ndmin=2), meta


def _read_xyz(path: Path) -> tuple[np.ndarray, dict]:
    data = np.loadtxt(path, comments="#", ndmin=2)
    if data.shape[1] != 3:
        raise ValueError(f"three columns x y z, not {data.shape[1]}")
    axes = [np.unique(data[:, c]) for c in (0, 1)]
    steps = []
    for values in axes:
        if len(values) < 2:
            raise ValueError("at least two distinct x and y")
        step = np.diff(values)
        if not np.allclose(step, step[0], rtol=1e-6, atol=0):
            raise ValueError("coordinates on a regular grid")
        steps.append(float((values[-1] - values[0]) / (len(values) - 1)))
    check_fits((len(axes[1]), len(axes[0])))
    ix = np.rint((data[:, 0] - axes[0][0]) / steps[0]).astype(int)
    iy = np.rint((data[:, 1] - axes[1][0]) / steps[1]).astype(int)
    flat = iy * len(axes[0]) + ix
    if np.unique(flat).size != flat.size:
        raise ValueError("each (x, y) point once (a point is repeated)")
    heights = np.full((len(axes[1]), len(axes[0])), np.nan)
    heights[iy, ix] = data[:, 2]
    return heights, {"dx": steps[0], "dy": steps[1], "unit": _xyz_unit(path)}


def _xyz_unit(path: Path) -> str | None:
    with open(path, encoding="utf-8") as f:
        for line in f:
            match = _HEADER.match(line.strip())
            if match and match.group(1).lower() == "unit":
                return match.group(2)
    return None


def check_fits(shape: tuple[int, ...], copies: int = 2) -> None:
    """ValueError unless ``copies`` float64 grids of ``shape`` fit in the memory budget
    (``clrough.plan.host_budget``): refused before they are allocated."""
    from .plan import host_budget
    need, budget = 8 * copies * math.prod(shape), host_budget(None)
    if need > budget:
        raise ValueError(f"a grid that fits in memory: {' x '.join(map(str, shape))} points "
                         f"need {size_text(need)}, {size_text(budget)} available")


def _read_surface_topography(path: Path, name: str) -> Topography:
    try:
        from SurfaceTopography import read_topography as st_read
    except ImportError as exc:
        raise ParameterError(name, f"a .npy, .npz, {', '.join(TEXT_SUFFIXES)} or .xyz file; "
                             "other formats need SurfaceTopography (pip install "
                             "clrough[topography])", str(path)) from exc
    try:
        topography = st_read(str(path))
    except Exception as exc:  # SurfaceTopography raises many types for an unreadable file
        first = next((line.strip() for line in str(exc).splitlines() if line.strip()), "")
        raise ParameterError(name, f"a file SurfaceTopography can read ({type(exc).__name__}: "
                             f"{first[:200]})", str(path)) from exc
    return _from_surface_topography(topography, name, str(path))


def _from_surface_topography(topography, name: str, source: str) -> Topography:
    if getattr(topography, "dim", 2) != 2:
        raise ParameterError(name, "a 2-D topography (this is a line scan)", source)
    heights = np.ma.filled(np.ma.asarray(topography.heights(), dtype=float), np.nan).T
    dx, dy = (float(s) for s in topography.pixel_size)
    unit = topography.unit or "unit"
    return Topography(_heights(heights, name, source), dx, dy, str(unit), source)


def to_unit(topography: Topography, unit: str, name: str) -> Topography:
    """``topography`` in length unit ``unit`` (steps and heights scaled)."""
    if topography.unit == unit:
        return topography
    if topography.unit not in UNITS or unit not in UNITS:
        raise ParameterError(f"{name} unit", f"the other surface's ({unit}), or both among "
                             f"{', '.join(UNITS)}", topography.unit)
    f = UNITS[topography.unit] / UNITS[unit]
    return replace(topography, heights=topography.heights * f, dx=topography.dx * f,
                   dy=topography.dy * f, unit=unit)


def parse_region(text: str | None, name: str) -> tuple[int, int, int, int] | None:
    """``(x0, x1, y0, y1)`` from ``"X0:X1,Y0:Y1"`` (grid points, ends exclusive)."""
    if text is None:
        return None
    try:
        (x0, x1), (y0, y1) = (tuple(int(v) for v in part.split(":")) for part in text.split(","))
    except ValueError:
        raise ParameterError(name, "X0:X1,Y0:Y1 (grid points of the file, end exclusive)",
                             text) from None
    return x0, x1, y0, y1


def cut(topography: Topography, region: tuple[int, int, int, int] | None,
        name: str) -> Topography:
    """The points ``x0 <= i < x1``, ``y0 <= j < y1`` of ``topography`` (all if ``None``)."""
    if region is None:
        return topography
    x0, x1, y0, y1 = region
    ny, nx = topography.shape
    if not (0 <= x0 < x1 <= nx and 0 <= y0 < y1 <= ny and x1 - x0 >= 2 and y1 - y0 >= 2):
        raise ParameterError(f"--{name}-region", f"X0:X1,Y0:Y1 inside the file's {nx} x {ny} "
                             "points, at least 2 x 2", region)
    return replace(topography, heights=topography.heights[y0:y1, x0:x1])


def check_defined(topography: Topography, name: str) -> None:
    """Refuse (ParameterError) a topography with undefined points (NaN, inf, masked)."""
    bad = ~np.isfinite(topography.heights)
    if bad.any():
        rows, cols = np.nonzero(bad)
        raise ParameterError(name, "defined at every point used (undefined points are never "
                             "taken as heights: cut them out with a region)",
                             f"{topography.source}: {int(bad.sum())} of {bad.size} points "
                             f"undefined, in x {cols.min()}..{cols.max()}, "
                             f"y {rows.min()}..{rows.max()}")


ROUNDING_RMS = 1e-9
"""A levelled surface whose rms about its mean is at most this fraction of its largest height is flat to
rounding: its 'roughness' would be float noise (Rq* ~ 1e-14), refused."""


def check_rough(read: Topography, levelled: Topography, name: str) -> None:
    """Refuse (ParameterError naming ``name``) a surface whose levelled heights are flat to
    rounding about their mean (``ROUNDING_RMS``): a constant surface, or a planar one
    levelled, has no roughness to scan."""
    rms = float(np.std(levelled.heights))
    scale = float(np.abs(read.heights).max())
    if rms <= ROUNDING_RMS * scale or rms == 0:
        raise ParameterError(name, "a rough surface (after levelling its rms height is at "
                             "rounding level: a constant or planar surface)",
                             f"{read.source}: rms {rms:.3g} of heights up to {scale:.3g} "
                             f"{read.unit}")


def level(topography: Topography, method: str = "plane") -> Topography:
    """Heights from their least-squares polynomial surface: ``plane`` (degree 1: tilt and
    mean), ``mean`` (degree 0), ``quadratic`` (degree 2: also form/curvature), ``none``."""
    degree = {"none": None, "mean": 0, "plane": 1, "quadratic": 2}
    if method not in degree:
        raise ParameterError("--level", f"one of {', '.join(LEVELS)}", method)
    if degree[method] is None:
        return topography
    z = topography.heights
    ny, nx = z.shape
    y, x = np.meshgrid(np.linspace(-1, 1, ny), np.linspace(-1, 1, nx), indexing="ij")
    terms = [x ** p * y ** q for p in range(degree[method] + 1)
             for q in range(degree[method] + 1 - p)]
    basis = np.stack([t.ravel() for t in terms], axis=1)
    coef, *_ = np.linalg.lstsq(basis, z.ravel(), rcond=None)
    return replace(topography, heights=z - (basis @ coef).reshape(z.shape))


def resample(topography: Topography, step: float, method: str = "fourier") -> Topography:
    """``topography`` on a grid of step ``step`` along x and y.

    ``fourier``: band-limited (periodic) interpolation, the spectrum truncated at or padded
    to the new Nyquist wavenumber ``1/(2 step)``: every mode below both Nyquists is kept
    exactly, modes above the new one are dropped (no aliasing); the extent ``n dx`` must be
    a whole number of new steps. A non-periodic surface rings near its edges (Gibbs). ``linear``:
    bilinear interpolation at ``0, step, 2 step, ...`` within the extent: local, no ringing,
    but it damps wavenumbers near the Nyquist (by ``sinc**2``) and aliases those above the
    new one when coarsening.
    """
    if method not in RESAMPLERS:
        raise ParameterError("--resample", f"one of {', '.join(RESAMPLERS)}", method)
    if not (math.isfinite(step) and step > 0):
        raise ParameterError("--step", "a finite step > 0", step)
    z = topography.heights
    extent = (z.shape[0] * topography.dy, z.shape[1] * topography.dx)
    try:  # the heights and scipy's complex spectra of them
        check_fits(tuple(max(n, round(e / step)) for n, e in zip(z.shape, extent)), copies=6)
    except ValueError as exc:
        raise ParameterError("--step", str(exc), step) from None
    for axis, old in ((1, topography.dx), (0, topography.dy)):
        if math.isclose(old, step, rel_tol=STEP_RTOL):
            continue
        z = (_fourier_axis if method == "fourier" else _linear_axis)(z, axis, old, step)
    return replace(topography, heights=z, dx=float(step), dy=float(step))


def _fourier_axis(z: np.ndarray, axis: int, old: float, step: float) -> np.ndarray:
    from scipy import signal
    n = z.shape[axis]
    new = n * old / step
    if abs(new - round(new)) > 1e-6 * new or round(new) < 2:
        raise ParameterError("--step", f"a step that divides the extent {n * old:g} into a "
                             "whole number of points (Fourier resampling), or --resample "
                             "linear", step)
    return signal.resample(z, int(round(new)), axis=axis)


def _linear_axis(z: np.ndarray, axis: int, old: float, step: float) -> np.ndarray:
    n = z.shape[axis]
    count = int(math.floor((n - 1) * old / step * (1 + 1e-12))) + 1
    if count < 2:
        raise ParameterError("--step", f"at most the extent {(n - 1) * old:g}", step)
    pos = np.arange(count) * (step / old)
    i0 = np.minimum(np.floor(pos).astype(int), n - 2)
    w = pos - i0
    a, b = np.take(z, i0, axis=axis), np.take(z, i0 + 1, axis=axis)
    shape = [1, 1]
    shape[axis] = count
    w = w.reshape(shape)
    return a * (1 - w) + b * w


def periodogram(topography: Topography,
                window: str = "hann") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The 2-D periodogram of the heights: ``(kx, ky, S)`` with ``kx, ky`` cycles per unit
    length (``numpy.fft.fftfreq``) and ``S[ky, kx]`` in unit**4, normalised so that
    ``sum(S) dkx dky`` is the mean square of the heights (exactly, with ``window="none"``;
    with ``hann`` the separable Hann window's mean square is divided out)."""
    if window not in WINDOWS:
        raise ParameterError("--window", f"one of {', '.join(WINDOWS)}", window)
    from scipy import signal
    z = topography.heights
    ny, nx = z.shape
    if window == "hann":
        w = np.outer(signal.get_window("hann", ny), signal.get_window("hann", nx))
        z = z * w / np.sqrt(np.mean(w ** 2))
    dx, dy = topography.dx, topography.dy
    S = np.abs(np.fft.fft2(z)) ** 2 * dx * dy / (nx * ny)
    return np.fft.fftfreq(nx, dx), np.fft.fftfreq(ny, dy), S


def spectral_moments(topography: Topography, window: str = "hann",
                     name: str = "heights") -> dict:
    """The spectral moments of a (levelled, defined) topography from its 2-D periodogram
    (ParameterError naming ``name`` if they are zero).

    Estimator: :func:`periodogram` (Hann window by default, against the leakage of a
    non-periodic measured surface), then ``M_i = sum |k|**i S(k) dkx dky`` over the whole
    FFT grid (the 2-D form of the radial ``2 pi int k**(i+1) S dk``, no isotropy assumed, no
    radial average). ``Rq`` is the rms of the heights themselves; ``lambda0 = sqrt(M0/M2)/2``
    and ``delta_z = sqrt(1 - M1**2/(M0 M2))`` take M0 from the same periodogram.
    ``k_s``: the radial wavenumber below which ``M2_FRACTION`` of M2 lies (cycles per unit
    length); ``k_nyquist``: ``1/(2 max(dx, dy))``.
    """
    kx, ky, S = periodogram(topography, window)
    k = np.hypot(*np.meshgrid(kx, ky))
    dk2 = (kx[1] - kx[0]) * (ky[1] - ky[0])
    M = [float(np.sum(k ** i * S) * dk2) for i in range(3)]
    order = np.argsort(k, axis=None)
    cumulative = np.cumsum((k ** 2 * S).ravel()[order])
    ks = float(k.ravel()[order][np.searchsorted(cumulative, M2_FRACTION * cumulative[-1])])
    return {**moments_record(*M, name=name), "Rq": float(np.sqrt(np.mean(topography.heights ** 2))),
            "k_s": ks, "k_nyquist": 0.5 / max(topography.dx, topography.dy)}


def moments_record(M0: float, M1: float, M2: float, name: str = "heights") -> dict:
    """``M0, M1, M2`` with ``Rq = sqrt(M0)``, ``lambda0`` and ``delta_z`` (ParameterError
    naming ``name`` if M0 or M2 is not > 0)."""
    if not (M0 > 0 and M2 > 0):
        raise ParameterError(name, "rough under the periodogram's window (its spectral "
                             "moments M0, M2 are zero: too few points across?)", (M0, M2))
    return {"M0": M0, "M1": M1, "M2": M2, "Rq": math.sqrt(M0),
            "lambda0": central_wavelength(M0, M2), "delta_z": bandwidth(M0, M1, M2)}
