"""The ``k``-th largest of ``N`` independent standard Gaussians, in the Poisson limit."""

from __future__ import annotations

import numpy as np
from scipy import stats
from scipy.special import (
    gammainc,
    gammaincc,
    gammainccinv,
    gammaincinv,
    gammaln,
    log_ndtr,
    ndtri_exp,
)

from ..errors import ParameterError
from .base import Distribution, check_N, log_minus_log_ndtr


class OrderStatistic(Distribution):
    """The ``k``-th largest of ``N`` iid standard Gaussians (``k = 1``: :class:`MaxGaussian`).

    Poisson limit: the number of the ``N`` values above ``y`` is Poisson with mean
    ``t(y) = -N log Phi(y)`` (``N (1 - Phi(y))`` in the tail), so ``cdf(y) = Q(k, t)`` and
    ``sf(y) = P(k, t)``, the regularised incomplete gamma functions, and
    ``pdf(y) = t**(k-1) exp(-t) / (k-1)! * N phi(y) / Phi(y)``. For ``k = 1`` this is
    ``Phi(y)**N`` exactly. Units of Rq*, as the package (:mod:`clrough.evt`).

    Parameters
    ----------
    N : float
        Number of independent points, ``N >= 1``.
    k : int
        Rank from the top, ``1 <= k``.
    """

    def __init__(self, N: float, k: int, offset: float = 0.0) -> None:
        self.N = check_N(N)
        if not (isinstance(k, (int, np.integer)) and 1 <= k <= self.N):
            raise ParameterError("k", f"an integer in [1, N = {self.N:g}]", k)
        self.k = int(k)
        self.offset = float(offset)

    def _log_t(self, y: np.ndarray) -> np.ndarray:
        return np.log(self.N) + log_minus_log_ndtr(y)

    def _logcdf(self, y: np.ndarray) -> np.ndarray:
        with np.errstate(divide="ignore"):
            return np.log(gammaincc(self.k, np.exp(self._log_t(y))))

    def _logsf(self, y: np.ndarray) -> np.ndarray:
        with np.errstate(divide="ignore"):
            return np.log(gammainc(self.k, np.exp(self._log_t(y))))

    def _logpdf(self, y: np.ndarray) -> np.ndarray:
        log_t = self._log_t(y)
        return (
            (self.k - 1) * log_t
            - np.exp(log_t)
            - gammaln(self.k)
            + np.log(self.N)
            + stats.norm.logpdf(y)
            - log_ndtr(y)
        )

    def _ppf(self, q: np.ndarray) -> np.ndarray:
        with np.errstate(divide="ignore"):
            return ndtri_exp(-gammainccinv(self.k, q) / self.N)

    def _isf(self, p: np.ndarray) -> np.ndarray:
        with np.errstate(divide="ignore"):
            return ndtri_exp(-gammaincinv(self.k, p) / self.N)
