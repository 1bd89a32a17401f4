"""Whether one topography is a window of another: the largest normalised cross-correlation
of the smaller with the windows of its shape in the larger, each levelled by its own plane
(a slider that is a copy of part of its track, ``clrough.measured.check_not_copy``)."""

from __future__ import annotations

import numpy as np


def _basis(shape: tuple[int, int]) -> list[np.ndarray]:
    """An orthonormal basis of the planes on a grid of ``shape``: constant, x, y."""
    ny, nx = shape
    y, x = np.meshgrid(np.arange(ny) - (ny - 1) / 2, np.arange(nx) - (nx - 1) / 2, indexing="ij")
    return [b / np.linalg.norm(b) for b in (np.ones(shape), x, y) if np.any(b)]


def _residual(z: np.ndarray) -> np.ndarray:
    """``z`` less its least-squares plane."""
    return z - sum(np.sum(b * z) * b for b in _basis(z.shape))


def window_correlation_at(track: np.ndarray, slider: np.ndarray, y0: int, x0: int) -> float:
    """The correlation of ``slider`` with the window of ``track`` at ``(y0, x0)``, both less
    their least-squares planes: ``<s', w'>/(|s'| |w'|)``, 0 where either is planar (the
    plain reference of :func:`window_correlation`)."""
    ny, nx = slider.shape
    s, w = _residual(slider), _residual(track[y0 : y0 + ny, x0 : x0 + nx])
    norm = np.linalg.norm(s) * np.linalg.norm(w)
    return float(np.sum(s * w) / norm) if norm > 0 else 0.0


def window_correlation(track: np.ndarray, slider: np.ndarray) -> tuple[float, tuple[int, int]]:
    """The largest :func:`window_correlation_at` over every window of ``track`` of
    ``slider``'s shape, and its ``(y0, x0)``; ``(0.0, (0, 0))`` if the slider does not fit.

    By FFT (``scipy.fft``): with ``s'`` the slider less its plane and ``b`` an orthonormal
    basis of the planes, ``<s', w'> = <s', w>`` and ``|w'|**2 = |w|**2 - sum_b <b, w>**2``,
    each a correlation of the track (or its square) with a fixed array: circular on the
    track's own grid, which no window that fits wraps. The peak found is recomputed directly
    (:func:`window_correlation_at`), so the value is not the FFT's rounding."""
    from scipy import fft

    track = np.asarray(track, dtype=np.float64)
    slider = np.asarray(slider, dtype=np.float64)
    if any(s > t for s, t in zip(slider.shape, track.shape)):
        return 0.0, (0, 0)
    s = _residual(slider)
    if not np.linalg.norm(s) > 0:
        return 0.0, (0, 0)
    levelled = _residual(track)  # a window's plane absorbs the track's: only rounding changes
    shape = [fft.next_fast_len(n, real=True) for n in track.shape]
    valid = tuple(slice(0, t - n + 1) for t, n in zip(track.shape, slider.shape))

    def correlate(spectrum: np.ndarray, template: np.ndarray) -> np.ndarray:
        return fft.irfft2(spectrum * np.conj(fft.rfft2(template, shape)), shape)[valid]

    heights, squares = fft.rfft2(levelled, shape), fft.rfft2(levelled**2, shape)
    numerator = correlate(heights, s)
    power = correlate(squares, np.ones(slider.shape))
    power -= sum(correlate(heights, b) ** 2 for b in _basis(slider.shape))
    scale = np.linalg.norm(s) * np.sqrt(np.maximum(power, 0.0))
    floor = 1e-9 * np.linalg.norm(s) * np.sqrt(max(float(power.max()), 0.0))
    r = np.where(scale > floor, numerator / np.maximum(scale, floor), 0.0)
    y0, x0 = (int(v) for v in np.unravel_index(np.argmax(r), r.shape))
    return window_correlation_at(track, slider, y0, x0), (y0, x0)
