"""The paper's EVT: the maximum of ``N`` independent standard Gaussians (Eq. eq_pdf), with
the paper's ``N = (4/pi) L_tilde**2`` (Eq. EqN2)."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike
from scipy import stats
from scipy.special import log_ndtr, ndtri_exp

from ..errors import ParameterError
from .base import Distribution, as_generator, check_N, log_minus_log_ndtr


class MaxGaussian(Distribution):
    """Maximum of ``N`` iid standard Gaussians, shifted by ``offset`` (the paper's EVT).

    ``cdf(x) = Phi(x - offset)**N``, ``pdf(x) = N phi(y) Phi(y)**(N-1)`` with ``y = x - offset``.

    Parameters
    ----------
    N : float
        Number of independent points, ``N >= 1`` (need not be an integer); the paper uses
        ``N = (4/pi) L_tilde**2``.
    offset : float, optional
        Shift of the distribution, units of Rq* (the paper's empirical correction is 0.5).

    Notes
    -----
    Everything is evaluated in log space: ``logcdf = N log_ndtr(y)``,
    ``ppf(q) = ndtri_exp(log(q)/N)``, ``isf(p) = ndtri_exp(log1p(-p)/N)``, so values are
    accurate to near machine precision for ``N`` up to ``1e12`` and beyond. See
    :mod:`clrough.evt` for the accuracy of the moments.
    """

    def __init__(self, N: float, offset: float = 0.0) -> None:
        self.N = check_N(N)
        self.offset = float(offset)

    def _logcdf(self, y: np.ndarray) -> np.ndarray:
        return self.N * log_ndtr(y)

    def _logpdf(self, y: np.ndarray) -> np.ndarray:
        return np.log(self.N) + stats.norm.logpdf(y) + (self.N - 1.0) * log_ndtr(y)

    def _logsf(self, y: np.ndarray) -> np.ndarray:
        # sf = 1 - exp(-t), t = -N log Phi(y), from log t so the far tail does not underflow
        log_t = np.log(self.N) + log_minus_log_ndtr(y)
        t = np.exp(log_t)
        with np.errstate(divide="ignore"):
            return np.where(log_t < -20, log_t - t / 2, np.log(-np.expm1(-t)))

    def _ppf(self, q: np.ndarray) -> np.ndarray:
        with np.errstate(divide="ignore"):
            return ndtri_exp(np.log(q) / self.N)

    def _isf(self, p: np.ndarray) -> np.ndarray:
        # inverse of _logsf: log t = log(-log1p(-p)), then -log Phi(y) = t/N
        p = np.asarray(p, dtype=float)
        with np.errstate(divide="ignore"):
            log_t = np.where(p < 1e-10, np.log(p) + p / 2, np.log(-np.log1p(-p)))
        ell = log_t - np.log(self.N)
        e = np.exp(ell)
        return np.where(ell < -20, -ndtri_exp(ell - e / 2), ndtri_exp(-e))

    def rvs(
        self,
        size: int | tuple[int, ...] | None = None,
        random_state: int | np.random.Generator | None = None,
    ) -> np.ndarray | float:
        """Exact samples: ``ndtri_exp(-E/N)`` with ``E`` standard exponential (``U = e**-E``)."""
        e = as_generator(random_state).standard_exponential(size)
        return ndtri_exp(-e / self.N) + self.offset


def N_from_L(L_tilde: ArrayLike) -> np.ndarray | float:
    """The paper's number of independent points, ``N = (4/pi) L_tilde**2`` (Eq. EqN2).

    Parameters
    ----------
    L_tilde : float or array
        Slider side over ``lambda0``, ``> 0``.
    """
    L_tilde = np.asarray(L_tilde, dtype=float)
    if not np.all(L_tilde > 0):
        raise ParameterError("L_tilde", "> 0", L_tilde.tolist())
    return 4.0 / np.pi * L_tilde**2
