"""The spectrum of a topography: its 2-D periodogram and spectral moments."""

from __future__ import annotations

import math

import numpy as np

from ..errors import ParameterError
from ..spectral import bandwidth, central_wavelength
from .core import Topography

WINDOWS = ("hann", "none")
M2_FRACTION = 0.99  # k_s: the radial wavenumber holding this fraction of M2


def periodogram(
    topography: Topography, window: str = "hann"
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The 2-D periodogram of the heights: ``(kx, ky, S)`` with ``kx, ky`` cycles per unit
    length (``numpy.fft.fftfreq``) and ``S[ky, kx]`` in unit**4, normalised so that
    ``sum(S) dkx dky`` is the mean square of the heights (exactly, with ``window="none"``;
    with ``hann`` the separable Hann window's mean square is divided out)."""
    if window not in WINDOWS:
        raise ParameterError("window", f"one of {', '.join(WINDOWS)}", window)
    from scipy import signal

    z = topography.heights
    ny, nx = z.shape
    if window == "hann":
        w = np.outer(signal.get_window("hann", ny), signal.get_window("hann", nx))
        z = z * w / np.sqrt(np.mean(w**2))
    dx, dy = topography.dx, topography.dy
    S = np.abs(np.fft.fft2(z)) ** 2 * dx * dy / (nx * ny)
    return np.fft.fftfreq(nx, dx), np.fft.fftfreq(ny, dy), S


def spectral_moments(topography: Topography, window: str = "hann", name: str = "heights") -> dict:
    """The spectral moments of a (levelled, defined) topography from its 2-D periodogram
    (ParameterError naming ``name`` if they are zero).

    Estimator: :func:`periodogram` (Hann window by default, against the leakage of a
    non-periodic measured surface), then ``M_i = sum |k|**i S(k) dkx dky`` over the whole
    FFT grid (the 2-D form of the radial ``2 pi int k**(i+1) S dk``, no isotropy assumed, no
    radial average). ``Rq`` is the rms of the heights themselves; ``lambda0 = sqrt(M0/M2)/2``
    and ``delta_z = sqrt(1 - M1**2/(M0 M2))`` take M0 from the same periodogram.
    ``k_s``: the radial wavenumber below which ``M2_FRACTION`` of M2 lies (cycles per unit
    length); ``k_nyquist``: ``1/(2 max(dx, dy))``; ``gradient_covariance``: ``(2 pi)**2
    sum k_i k_j S dkx dky`` (i, j = x, y; unit**2/length**2, the covariance of the gradient
    this periodogram implies).
    """
    kx, ky, S = periodogram(topography, window)
    KX, KY = np.meshgrid(kx, ky)
    k = np.hypot(KX, KY)
    dk2 = (kx[1] - kx[0]) * (ky[1] - ky[0])
    M = [float(np.sum(k**i * S) * dk2) for i in range(3)]
    G = [[float((2 * np.pi) ** 2 * np.sum(a * b * S) * dk2) for b in (KX, KY)] for a in (KX, KY)]
    order = np.argsort(k, axis=None)
    cumulative = np.cumsum((k**2 * S).ravel()[order])
    ks = float(k.ravel()[order][np.searchsorted(cumulative, M2_FRACTION * cumulative[-1])])
    return {
        **moments_record(*M, name=name),
        "Rq": float(np.sqrt(np.mean(topography.heights**2))),
        "k_s": ks,
        "k_nyquist": 0.5 / max(topography.dx, topography.dy),
        "gradient_covariance": G,
    }


def moments_record(M0: float, M1: float, M2: float, name: str = "heights") -> dict:
    """``M0, M1, M2`` with ``Rq = sqrt(M0)``, ``lambda0`` and ``delta_z`` (ParameterError
    naming ``name`` if M0 or M2 is not > 0)."""
    if not (M0 > 0 and M2 > 0):
        raise ParameterError(
            name,
            "rough under the periodogram's window (its spectral "
            "moments M0, M2 are zero: too few points across?)",
            (M0, M2),
        )
    return {
        "M0": M0,
        "M1": M1,
        "M2": M2,
        "Rq": math.sqrt(M0),
        "lambda0": central_wavelength(M0, M2),
        "delta_z": bandwidth(M0, M1, M2),
    }
