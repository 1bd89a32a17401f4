"""The grid of a topography: the region used, its checks, levelling and resampling."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from ..errors import ParameterError
from .core import STEP_RTOL, Region, Topography, check_fits

LEVELS = ("plane", "mean", "quadratic", "none")
RESAMPLERS = ("fourier", "linear")


def parse_region(text: str | None, name: str) -> Region | None:
    """``(x0, x1, y0, y1)`` from ``"X0:X1,Y0:Y1"`` (grid points, ends exclusive)."""
    if text is None:
        return None
    try:
        (x0, x1), (y0, y1) = (tuple(int(v) for v in part.split(":")) for part in text.split(","))
    except ValueError:
        raise ParameterError(
            name, "X0:X1,Y0:Y1 (grid points of the file, end exclusive)", text
        ) from None
    return x0, x1, y0, y1


def cut(topography: Topography, region: Region | None, name: str) -> Topography:
    """The points ``x0 <= i < x1``, ``y0 <= j < y1`` of ``topography`` (all if ``None``)."""
    if region is None:
        return topography
    x0, x1, y0, y1 = region
    ny, nx = topography.shape
    if not (0 <= x0 < x1 <= nx and 0 <= y0 < y1 <= ny and x1 - x0 >= 2 and y1 - y0 >= 2):
        raise ParameterError(
            f"{name}_region",
            f"X0:X1,Y0:Y1 inside the file's {nx} x {ny} points, at least 2 x 2",
            region,
        )
    return replace(topography, heights=topography.heights[y0:y1, x0:x1])


def check_defined(topography: Topography, name: str) -> None:
    """Refuse (ParameterError) a topography with undefined points (NaN, inf, masked)."""
    bad = ~np.isfinite(topography.heights)
    if bad.any():
        rows, cols = np.nonzero(bad)
        raise ParameterError(
            name,
            "defined at every point used (undefined points are never "
            "taken as heights: cut them out with a region)",
            f"{topography.source}: {int(bad.sum())} of {bad.size} points "
            f"undefined, in x {cols.min()}..{cols.max()}, "
            f"y {rows.min()}..{rows.max()}",
        )


ROUNDING_RMS = 1e-9
"""A levelled surface whose rms about its mean is at most this fraction of its largest height
is flat to rounding: its 'roughness' would be float noise (Rq* ~ 1e-14), refused."""


def check_rough(read: Topography, levelled: Topography, name: str) -> None:
    """Refuse (ParameterError naming ``name``) a surface whose levelled heights are flat to
    rounding about their mean (``ROUNDING_RMS``): a constant surface, or a planar one
    levelled, has no roughness to scan."""
    rms = float(np.std(levelled.heights))
    scale = float(np.abs(read.heights).max())
    if rms <= ROUNDING_RMS * scale or rms == 0:
        raise ParameterError(
            name,
            "a rough surface (after levelling its rms height is at "
            "rounding level: a constant or planar surface)",
            f"{read.source}: rms {rms:.3g} of heights up to {scale:.3g} {read.unit}",
        )


def level(topography: Topography, method: str = "plane") -> Topography:
    """Heights from their least-squares polynomial surface: ``plane`` (degree 1: tilt and
    mean), ``mean`` (degree 0), ``quadratic`` (degree 2: also form/curvature), ``none``."""
    degree = {"none": None, "mean": 0, "plane": 1, "quadratic": 2}
    if method not in degree:
        raise ParameterError("level_method", f"one of {', '.join(LEVELS)}", method)
    if degree[method] is None:
        return topography
    z = topography.heights
    ny, nx = z.shape
    y, x = np.meshgrid(np.linspace(-1, 1, ny), np.linspace(-1, 1, nx), indexing="ij")
    terms = [x**p * y**q for p in range(degree[method] + 1) for q in range(degree[method] + 1 - p)]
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
        raise ParameterError("resample_method", f"one of {', '.join(RESAMPLERS)}", method)
    if not (math.isfinite(step) and step > 0):
        raise ParameterError("step", "a finite step > 0", step)
    z = topography.heights
    extent = (z.shape[0] * topography.dy, z.shape[1] * topography.dx)
    try:  # the heights and scipy's complex spectra of them
        check_fits(tuple(max(n, round(e / step)) for n, e in zip(z.shape, extent)), copies=6)
    except ValueError as exc:
        raise ParameterError("step", str(exc), step) from None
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
        raise ParameterError(
            "step",
            f"a step that divides the extent {n * old:g} into a "
            "whole number of points (Fourier resampling), or {resample_method} "
            "linear",
            step,
        )
    return signal.resample(z, int(round(new)), axis=axis)


def _linear_axis(z: np.ndarray, axis: int, old: float, step: float) -> np.ndarray:
    n = z.shape[axis]
    count = int(math.floor((n - 1) * old / step * (1 + 1e-12))) + 1
    if count < 2:
        raise ParameterError("step", f"at most the extent {(n - 1) * old:g}", step)
    pos = np.arange(count) * (step / old)
    i0 = np.minimum(np.floor(pos).astype(int), n - 2)
    w = pos - i0
    a, b = np.take(z, i0, axis=axis), np.take(z, i0 + 1, axis=axis)
    shape = [1, 1]
    shape[axis] = count
    w = w.reshape(shape)
    return a * (1 - w) + b * w


def high_pass(topography: Topography, k_cut: float) -> Topography:
    """``topography`` without its modes of radial wavenumber ``|k| < k_cut`` (cycles per
    length): a sharp cut, as ``simulate``'s PSD is zero below ``kL``.

    The modes are those of the surface mirrored at its edges (a 2-D DCT-II, ``scipy.fft.dctn``,
    ``norm="ortho"``: mode ``(m, n)`` is ``cos(pi m (i + 1/2)/nx) cos(pi n (j + 1/2)/ny)``, of
    wavenumber ``(m/(2 nx dx), n/(2 ny dy))``), so a non-periodic surface is not wrapped onto
    itself (no jump at its ends, no leakage of it into the kept modes). Mode ``(0, 0)``, the
    mean, is always removed. Exact to rounding: a sum of such modes keeps exactly those with
    ``|k| >= k_cut`` (``tests/test_measured.py``)."""
    from scipy import fft

    if not (math.isfinite(k_cut) and k_cut > 0):
        raise ParameterError("high-pass wavenumber", "a finite number > 0", k_cut)
    z = topography.heights
    ny, nx = z.shape
    kx = np.arange(nx) / (2 * nx * topography.dx)
    ky = np.arange(ny) / (2 * ny * topography.dy)
    removed = np.hypot(*np.meshgrid(kx, ky)) < k_cut * (1 - STEP_RTOL)
    coefficients = fft.dctn(z, type=2, norm="ortho")
    coefficients[removed] = 0.0
    return replace(topography, heights=fft.idctn(coefficients, type=2, norm="ortho"))
