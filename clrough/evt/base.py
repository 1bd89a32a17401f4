"""The base of the distributions of ``d0_tilde`` and the helpers they share; the accuracy
of their functions and moments: :mod:`clrough.evt`."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike
from scipy.integrate import quad
from scipy.special import log_ndtr

from ..errors import ParameterError

TAIL = 1e-30
"""The moments' quadrature runs between the ``TAIL`` and ``1 - TAIL`` quantiles."""
BREAKS = (1e-6, 0.5, 1.0 - 1e-6)
"""Quantiles where the moments' quadrature breaks its interval."""


def check_N(N: float) -> float:
    """``N`` as a float, or a ParameterError naming ``N``: finite, ``>= 1``."""
    if not (np.isscalar(N) and np.isfinite(N) and N >= 1):
        raise ParameterError("N", "a finite number >= 1", N)
    return float(N)


def log_minus_log_ndtr(y: ArrayLike) -> np.ndarray:
    """``log(-log Phi(y))``, accurate also where ``1 - Phi(y)`` underflows ``log_ndtr``."""
    y = np.asarray(y, dtype=float)
    log_q = log_ndtr(-np.abs(y))  # log of the smaller tail, Phi(-|y|)
    q = np.maximum(np.exp(log_q), 1e-300)
    upper = log_q + np.log(-np.log1p(-q) / q)  # y > 0: -log Phi = -log1p(-Q)
    with np.errstate(divide="ignore"):
        return np.where(y > 0, upper, np.log(-log_ndtr(y)))


def as_generator(random_state: int | np.random.Generator | None) -> np.random.Generator:
    """A ``numpy`` Generator of a seed (or the Generator itself)."""
    return np.random.default_rng(random_state)


class Distribution:
    """Base of the distributions of ``d0_tilde``, their parameters fixed at construction.

    Like ``scipy.stats``' ``rv_continuous``, public methods over overridable hooks: subclasses
    define ``_logpdf``, ``_logcdf``, ``_logsf``, ``_ppf``, ``_isf`` (and may override
    ``_lower_bound``) on the unshifted variable ``y = x - offset``; this base shifts by
    ``offset`` and computes the moments by quadrature. ``pdf`` is the density of the
    continuous part (``_atom`` holds a possible point mass at the lower end, included in the
    moments). Elementwise methods take any array-like; a scalar gives a 0-d array or a scalar.
    """

    offset: float = 0.0
    _atom: tuple[float, float] = (0.0, 0.0)  # (location, probability) of a lower-end point mass

    def pdf(self, x: ArrayLike) -> np.ndarray | float:
        """Probability density at ``x`` (units of Rq*)."""
        return np.exp(self.logpdf(x))

    def logpdf(self, x: ArrayLike) -> np.ndarray | float:
        """Natural log of the density at ``x``."""
        return self._logpdf(np.asarray(x, dtype=float) - self.offset)

    def cdf(self, x: ArrayLike) -> np.ndarray | float:
        """``P(X <= x)``."""
        return np.exp(self.logcdf(x))

    def logcdf(self, x: ArrayLike) -> np.ndarray | float:
        """``log P(X <= x)``."""
        return self._logcdf(np.asarray(x, dtype=float) - self.offset)

    def sf(self, x: ArrayLike) -> np.ndarray | float:
        """``P(X > x)``, accurate in the upper tail."""
        return np.exp(self.logsf(x))

    def logsf(self, x: ArrayLike) -> np.ndarray | float:
        """``log P(X > x)``."""
        return self._logsf(np.asarray(x, dtype=float) - self.offset)

    def ppf(self, q: ArrayLike) -> np.ndarray | float:
        """Quantile: ``x`` with ``cdf(x) = q``, ``q`` in [0, 1]."""
        return self._ppf(np.asarray(q, dtype=float)) + self.offset

    def isf(self, p: ArrayLike) -> np.ndarray | float:
        """Inverse survival function: ``x`` with ``sf(x) = p``, accurate for small ``p``."""
        return self._isf(np.asarray(p, dtype=float)) + self.offset

    def rvs(
        self,
        size: int | tuple[int, ...] | None = None,
        random_state: int | np.random.Generator | None = None,
    ) -> np.ndarray | float:
        """Exact inverse-cdf samples; ``random_state`` is a seed or a ``numpy`` Generator."""
        u = as_generator(random_state).random(size)
        return self.isf(u)

    def _central_moments(self) -> tuple[float, float, float]:
        """(mean, variance, third central moment) of the unshifted variable, cached."""
        if not hasattr(self, "_cm"):
            lo, hi = float(self._ppf(TAIL)), float(self._isf(TAIL))
            lo = max(lo, self._lower_bound())
            pts = [float(self._ppf(q)) for q in BREAKS]
            width = pts[2] - pts[0]

            def integral(f: Callable[[np.ndarray], np.ndarray], order: int) -> float:
                pdf = lambda y: np.exp(self._logpdf(y)) * f(y)  # noqa: E731
                return quad(
                    pdf, lo, hi, points=pts, limit=400, epsabs=1e-13 * width**order, epsrel=1e-12
                )[0]

            y_a, p_a = self._atom
            mean = integral(lambda y: y, 1) + p_a * y_a
            var = integral(lambda y: (y - mean) ** 2, 2) + p_a * (y_a - mean) ** 2
            mu3 = integral(lambda y: (y - mean) ** 3, 3) + p_a * (y_a - mean) ** 3
            self._cm = (mean, var, mu3)
        return self._cm

    def _lower_bound(self) -> float:
        return -np.inf

    def mean(self) -> float:
        """Mean (units of Rq*), offset included."""
        return self._central_moments()[0] + self.offset

    def var(self) -> float:
        """Variance (units of Rq***2)."""
        return self._central_moments()[1]

    def std(self) -> float:
        """Standard deviation (units of Rq*)."""
        return np.sqrt(self.var())

    def skew(self) -> float:
        """Skewness ``mu3 / sigma**3`` (dimensionless)."""
        _, var, mu3 = self._central_moments()
        return mu3 / var**1.5

    def stats(self, moments: str = "mvs") -> tuple[float, ...]:
        """Tuple of the requested moments, as ``scipy.stats``: letters of ``"mvs"``."""
        table = {"m": self.mean, "v": self.var, "s": self.skew}
        return tuple(table[c]() for c in moments)

    def summary(self) -> dict[str, float]:
        """``{"mean", "std", "skew"}`` as plain floats."""
        return {"mean": float(self.mean()), "std": float(self.std()), "skew": float(self.skew())}
