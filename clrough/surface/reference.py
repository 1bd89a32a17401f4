"""Numpy twins of the device's surfaces, for tests: Philox, the spectrum, the heights and
white noise, in float64."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .base import Shape, split_seed

if TYPE_CHECKING:
    from ..model import Model

_PHILOX_M = (np.uint64(0xD2511F53), np.uint64(0xCD9E8D57))
_PHILOX_W = (np.uint32(0x9E3779B9), np.uint32(0xBB67AE85))


def philox4x32(counter: list, key: list, rounds: int = 10) -> list[np.ndarray]:
    """Philox4x32 (Salmon et al. 2011) on arrays: ``counter`` (4, ...) and ``key`` (2, ...),
    uint32."""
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


def spectrum_reference(
    model: Model, shape: Shape, seed: int, draw: int, surface: int
) -> np.ndarray:
    """Numpy twin of ``fill_spectrum`` in float64 (complex128, ``(ny, nx//2 + 1)``)."""
    ny, nx = shape
    psd, dx = model.surface_psd(surface), model.grid.dx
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
    r = philox4x32(
        [
            ix_b.astype(np.uint32),
            kyc.astype(np.int64).astype(np.uint32),
            zeros + np.uint32(draw),
            zeros + np.uint32(surface),
        ],
        [zeros + k for k in split_seed(seed)],
    )
    phase = sign * 2 * np.pi * _unit(r[0])
    A = np.sqrt(nx * ny * S) / dx
    return np.where(self_conjugate, 0.0, A * np.exp(1j * phase))


def heights_reference(model: Model, shape: Shape, seed: int, draw: int, surface: int) -> np.ndarray:
    """Numpy twin of a :class:`SpectralSource`'s heights (float64, numpy's irfft2)."""
    return np.fft.irfft2(spectrum_reference(model, shape, seed, draw, surface), s=shape)


def white_reference(shape: Shape, seed: int, draw: int, surface: int) -> np.ndarray:
    """Numpy twin of ``fill_white`` (float64): Box-Muller on one Philox draw per point."""
    ny, nx = shape
    i, j = np.meshgrid(np.arange(nx, dtype=np.uint32), np.arange(ny, dtype=np.uint32))
    zeros = np.zeros_like(i)
    r = philox4x32(
        [i, j, zeros + np.uint32(draw), zeros + np.uint32(surface | 0x80000000)],
        [zeros + k for k in split_seed(seed)],
    )
    u1 = 1.0 - _unit(r[0])
    return np.sqrt(-2 * np.log(u1)) * np.cos(2 * np.pi * _unit(r[1]))
