"""The Gumbel limit of the Gaussian maximum: its normalising constants and distribution."""

from __future__ import annotations

import numpy as np
from scipy import stats
from scipy.special import zeta

from ..errors import ParameterError
from .base import check_N

GUMBEL_SKEWNESS = 12.0 * np.sqrt(6.0) * zeta(3.0) / np.pi**3
"""Skewness of the Gumbel distribution, ``12 sqrt(6) zeta(3) / pi**3 ~ 1.1395``."""


def gumbel_normalisation(N: float) -> tuple[float, float]:
    """Normalising constants of the Gaussian maximum, ``(a_N, b_N)``.

    ``b_N = sqrt(2 ln N) - (ln ln N + ln 4 pi) / (2 sqrt(2 ln N))``, ``a_N = 1/sqrt(2 ln N)``
    (Leadbetter, Lindgren & Rootzen 1983, Thm 1.5.3): ``(max - b_N)/a_N -> Gumbel``.

    Parameters
    ----------
    N : float
        Number of independent points, ``N > 1``.

    Returns
    -------
    a_N, b_N : float
        Scale and location, units of Rq*.
    """
    N = check_N(N)
    if N == 1:
        raise ParameterError("N", "> 1 for the Gumbel limit", N)
    s = np.sqrt(2.0 * np.log(N))
    return 1.0 / s, s - (np.log(np.log(N)) + np.log(4.0 * np.pi)) / (2.0 * s)


def gumbel_limit(N: float, offset: float = 0.0) -> stats.distributions.rv_frozen:
    """The Gumbel limit of ``MaxGaussian(N)``: ``scipy.stats.gumbel_r(b_N + offset, a_N)``.

    Parameters
    ----------
    N : float
        Number of independent points, ``N > 1``.
    offset : float, optional
        Shift, units of Rq*.

    Returns
    -------
    scipy.stats frozen ``gumbel_r``; its skewness is ``GUMBEL_SKEWNESS`` for every N.
    """
    a_N, b_N = gumbel_normalisation(N)
    return stats.gumbel_r(loc=b_N + offset, scale=a_N)
