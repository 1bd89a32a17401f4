"""The moments of a topography from its heights and slopes, by finite differences: no window,
no periodicity assumed (the estimator of the scales of ``clrough scan``, docs/measured.md).

``m0 = mean(z**2)`` (``Rq**2``, the heights levelled about their mean plane), and the
covariance of the gradient from forward differences between neighbouring grid points,

    Gxx = mean(((z[y, x+1] - z[y, x]) / dx)**2),   Gyy = mean(((z[y+1, x] - z[y, x]) / dy)**2),
    Gxy = (mean(d1**2) - mean(d2**2)) / (4 dx dy),

``d1 = z[y+1, x+1] - z[y, x]`` and ``d2 = z[y+1, x] - z[y, x+1]`` the differences along the
two diagonals (``d1 ~ gx dx + gy dy``, ``d2 ~ gy dy - gx dx``). ``Rdq = sqrt(Gxx + Gyy)`` is
the rms gradient (ISO 25178's Sdq), ``M2 = Rdq**2 / (2 pi)**2`` (k in cycles per length: the
gradient of a mode ``exp(2 pi i k.x)`` is ``2 pi i k``), so ``lambda0 = sqrt(M0/M2)/2 =
pi Rq/Rdq``.

A forward difference measures the mode ``k`` with the factor ``sinc(k dx)`` (numpy's
``sin(pi k dx)/(pi k dx)``): ``Gxx`` is ``(2 pi)**2 sum kx**2 sinc(kx dx)**2 S``, below
the spectral moment by at most ``(pi k_max dx)**2/3`` (on ``simulate``'s grids, ``ks dx``
about 0.08: M2 0.7 % below, lambda0 0.36 % above).
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ParameterError
from .core import Topography


def gradient_moments(topography: Topography, name: str = "heights") -> dict:
    """``Rq``, ``Rdq``, ``M0``, ``M2`` (cycles per length), ``lambda0 = pi Rq/Rdq`` and the
    gradient covariance ``[[Gxx, Gxy], [Gxy, Gyy]]`` (unit**2/length**2) of a levelled
    topography (module docstring); ParameterError naming ``name`` if its slopes are zero."""
    m0 = float(np.mean(topography.heights**2))  # as the array is laid out (the d0 unit)
    z = np.ascontiguousarray(topography.heights, dtype=np.float64)
    dx, dy = topography.dx, topography.dy
    gxx = float(np.mean(np.diff(z, axis=1) ** 2)) / dx**2
    gyy = float(np.mean(np.diff(z, axis=0) ** 2)) / dy**2
    d1, d2 = z[1:, 1:] - z[:-1, :-1], z[1:, :-1] - z[:-1, 1:]
    gxy = (float(np.mean(d1**2)) - float(np.mean(d2**2))) / (4.0 * dx * dy)
    if not (m0 > 0 and gxx + gyy > 0):
        raise ParameterError(
            name, "rough (its rms height and rms gradient are > 0)", (m0, gxx + gyy)
        )
    return {
        "Rq": math.sqrt(m0),
        "Rdq": math.sqrt(gxx + gyy),
        "M0": m0,
        "M2": (gxx + gyy) / (2 * math.pi) ** 2,
        "lambda0": math.pi * math.sqrt(m0 / (gxx + gyy)),
        "gradient_covariance": [[gxx, gxy], [gxy, gyy]],
    }
