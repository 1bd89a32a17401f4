"""The PSD of ``d0_tilde(u_tilde)`` (Welch's estimate) and its spectral moments; the
convention and the estimator: :mod:`clrough.analysis`."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy import signal

from ..errors import ParameterError
from ..spectral import bandwidth, central_wavelength
from .base import check_d0


@dataclass(frozen=True)
class PSDEstimate:
    """One-sided PSD of ``d0_tilde`` (see :mod:`clrough.analysis`).

    Attributes
    ----------
    k : array
        Wavenumbers, cycles per lambda0, ``0, dk, ..., k_Nyquist``.
    S : array
        One-sided density (Rq***2 lambda0), averaged over draws.
    S_per_draw : array (draws, len(k))
        The same per draw.
    dk : float
        Grid step ``1/(nperseg dU)``.
    mean_square : float
        The quantity Parseval equates with ``sum(S) dk``.
    nperseg : int
        Segment length, samples.
    """

    k: np.ndarray
    S: np.ndarray
    S_per_draw: np.ndarray
    dk: float
    mean_square: float
    nperseg: int


WINDOWS = ("hann", "boxcar", "blackman")
"""Welch's segment windows ``psd`` takes (scipy.signal names; ``hann``, periodic, the
default)."""


def psd(d0: ArrayLike, dU: float, nperseg: int | None = None, window: str = "hann") -> PSDEstimate:
    """Welch estimate of the one-sided PSD of ``d0_tilde(u_tilde)``, averaged over draws.

    Parameters
    ----------
    d0 : array (draws, positions)
        Units of Rq*.
    dU : float
        Step of ``u_tilde`` (units of lambda0).
    nperseg : int, optional
        Segment length (samples); default ``positions // 4`` (7 half-overlapping segments).
    window : str
        The segments' window, one of :data:`WINDOWS`.

    Returns
    -------
    PSDEstimate
    """
    d0 = check_d0(d0)
    if not (np.isscalar(dU) and dU > 0):
        raise ParameterError("dU", "> 0", dU)
    n = d0.shape[1]
    nperseg = max(8, n // 4) if nperseg is None else int(nperseg)
    if not 8 <= nperseg <= n:
        raise ParameterError("nperseg", f"in [8, {n}]", nperseg)
    if window not in WINDOWS:
        raise ParameterError("window", f"one of {', '.join(WINDOWS)}", window)
    k, S = signal.welch(
        d0,
        fs=1.0 / dU,
        window=window,
        nperseg=nperseg,
        noverlap=nperseg // 2,
        detrend="constant",
        scaling="density",
        axis=-1,
    )
    return PSDEstimate(
        k=k,
        S=S.mean(axis=0),
        S_per_draw=S,
        dk=float(k[1] - k[0]),
        mean_square=_windowed_mean_square(d0, nperseg, window),
        nperseg=nperseg,
    )


def _windowed_mean_square(d0: np.ndarray, nperseg: int, window: str) -> float:
    """Average over draws and Welch segments of ``sum(w**2 (x - xbar)**2) / sum(w**2)``."""
    w = signal.get_window(window, nperseg)
    step = nperseg - nperseg // 2
    starts = range(0, d0.shape[1] - nperseg + 1, step)
    seg = np.stack([d0[:, s : s + nperseg] for s in starts], axis=1)
    seg = seg - seg.mean(axis=-1, keepdims=True)
    return float(np.mean(np.sum(w**2 * seg**2, axis=-1)) / np.sum(w**2))


def spectral_moments(k: ArrayLike, S: ArrayLike) -> dict[str, float]:
    """Moments, central wavelength and bandwidth of a one-sided PSD on a uniform grid.

    ``m_i = int_{-oo}^{oo} |k|**i S2 dk = int_0^oo k**i S dk`` by the Riemann sum
    ``sum(k**i S) dk`` over the grid (so ``m0`` equals ``PSDEstimate.mean_square`` exactly).

    Parameters
    ----------
    k, S : arrays
        Uniform wavenumbers from 0 (cycles per lambda0) and one-sided PSD.

    Returns
    -------
    dict
        ``m0, m1, m2``; ``lambda0_star = sqrt(m0/m2)/2`` (lambda0);
        ``delta_star = sqrt(1 - m1**2/(m0 m2))``.
    """
    k, S = np.asarray(k, float), np.asarray(S, float)
    dk = k[1] - k[0]
    if not np.allclose(np.diff(k), dk):
        raise ParameterError("k", "a uniform grid")
    m0, m1, m2 = (float(np.sum(k**i * S) * dk) for i in range(3))
    return {
        "m0": m0,
        "m1": m1,
        "m2": m2,
        "lambda0_star": central_wavelength(m0, m2),
        "delta_star": bandwidth(m0, m1, m2),
    }
