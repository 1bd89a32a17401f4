"""The two scales of a spectrum that every part of clrough takes from its moments.

For moments ``M_i`` of a PSD (``M_i = 2 pi int k**(i+1) S dk`` of an isotropic topography,
or their 1-D or 2-D-sum counterparts), with ``k`` in cycles per length: the central
wavelength ``lambda0 = sqrt(M0/M2)/2`` and the spectral bandwidth
``delta = sqrt(1 - M1**2/(M0 M2))`` (clamped at 0 against rounding), in [0, 1].
"""

from __future__ import annotations

import math


def central_wavelength(M0: float, M2: float) -> float:
    """``lambda0 = sqrt(M0/M2)/2`` (length units of the moments)."""
    return 0.5 * math.sqrt(M0 / M2)


def bandwidth(M0: float, M1: float, M2: float) -> float:
    """``delta = sqrt(1 - M1**2/(M0 M2))``, 0 where rounding makes the square negative."""
    return math.sqrt(max(0.0, 1.0 - M1**2 / (M0 * M2)))
