"""One body's outward height distribution (its marginal), in units of d0's unit: the input of
the non-Gaussian EVT (:mod:`clrough.evt.composite`) and of the Euler-characteristic
prediction of translated fields (:mod:`clrough.evt.translated`).

Two kinds, sharing ``cdf``, ``sf`` (accurate in the upper tail) and ``quantile(z)`` (the
increasing translation ``Q(Phi(z))`` of a standard normal ``z``):

:class:`Translated`
    A ``scipy.stats`` distribution ``Y``, standardised and scaled: ``X = scale * sign *
    (Y - mean)/std``. :func:`johnson` builds it from a Johnson fit's record (``family``,
    ``gamma``, ``delta``, ``sign``, as ``simulate`` writes it in ``summary.json``):
    ``scipy.stats.johnsonsu``/``johnsonsb``/``lognorm`` are Johnson's SU/SB/SL.
    :func:`gaussian` is the identity translation.
:class:`EmpiricalHeights`
    A measured surface's heights: the empirical distribution (its quantiles at
    ``BULK_QUANTILES`` probabilities, linear between them) up to the threshold ``u``, the
    sample's ``1 - TAIL_FRACTION`` quantile; above ``u`` a generalised Pareto law
    (``scipy.stats.genpareto``) fitted by maximum likelihood to the exceedances, where the
    sample is too thin for its own quantiles. A sample whose top is tied (a plateau: fewer
    than ``MIN_EXCEEDANCES`` heights above ``u``) has no tail to fit: its own quantiles are
    used up to its maximum, a bounded law with an atom there.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike
from scipy import stats
from scipy.special import ndtr

from ..errors import ParameterError

TAIL_FRACTION = 0.05
"""The generalised Pareto tail of measured heights covers the sample's top 5 %."""
MIN_EXCEEDANCES = 50
"""Fewest exceedances of the threshold the tail fit accepts (so the sample needs at least
``MIN_EXCEEDANCES / TAIL_FRACTION = 1000`` heights)."""
BULK_QUANTILES = 1001
"""Quantiles of the empirical bulk kept (probabilities evenly spaced on [0, 1 - TAIL_FRACTION];
the record in ``summary.json``)."""


class Marginal:
    """Base of the outward height distributions: ``cdf``, ``sf``, ``quantile`` and
    ``quantile_range``; ``tail_shape``, the upper tail's generalised Pareto shape xi (the
    k-th moment is finite for k xi < 1; 0: every moment is)."""

    tail_shape = 0.0

    def cdf(self, x: ArrayLike) -> np.ndarray:
        """``P(X <= x)``."""
        raise NotImplementedError

    def sf(self, x: ArrayLike) -> np.ndarray:
        """``P(X > x)``, accurate in the upper tail."""
        raise NotImplementedError

    def quantile(self, z: ArrayLike) -> np.ndarray:
        """``Q(Phi(z))``: the height at the standard normal ``z``'s probability (increasing)."""
        raise NotImplementedError

    def quantile_range(self, p: float) -> tuple[float, float]:
        """The ``p`` and ``1 - p`` quantiles (``p`` small)."""
        z = -stats.norm.isf(p)
        lo, hi = self.quantile(np.array([z, -z]))
        return float(lo), float(hi)


class Translated(Marginal):
    """``X = scale * sign * (Y - mean)/std`` of a ``scipy.stats`` frozen distribution ``Y``.

    Parameters
    ----------
    dist : scipy.stats frozen continuous distribution
    mean, std : float, optional
        ``Y``'s mean and standard deviation; default ``dist``'s own.
    sign : {1, -1}
        ``-1`` mirrors the heights (negative skewness from a positively skewed ``Y``).
    scale : float
        The rms of ``X`` (units of d0's unit).
    """

    def __init__(
        self,
        dist,
        mean: float | None = None,
        std: float | None = None,
        sign: float = 1.0,
        scale: float = 1.0,
    ) -> None:
        if sign not in (1.0, -1.0) or not (np.isfinite(scale) and scale > 0):
            raise ParameterError("sign, scale", "sign +1 or -1, scale > 0", (sign, scale))
        self.dist = dist
        self.mean = float(dist.mean() if mean is None else mean)
        self.std = float(dist.std() if std is None else std)
        self.a = float(sign) * float(scale) / self.std  # X = a (Y - mean)

    def _y(self, x: ArrayLike) -> np.ndarray:
        return self.mean + np.asarray(x, dtype=float) / self.a

    def cdf(self, x: ArrayLike) -> np.ndarray:
        y = self._y(x)
        return self.dist.cdf(y) if self.a > 0 else self.dist.sf(y)

    def sf(self, x: ArrayLike) -> np.ndarray:
        y = self._y(x)
        return self.dist.sf(y) if self.a > 0 else self.dist.cdf(y)

    def pdf(self, x: ArrayLike) -> np.ndarray:
        """Density at ``x``."""
        return self.dist.pdf(self._y(x)) / abs(self.a)

    def quantile(self, z: ArrayLike) -> np.ndarray:
        z = np.asarray(z, dtype=float)
        if self.a < 0:  # X increasing in z means Y decreasing in z
            z = -z
        p_lo, p_hi = ndtr(np.minimum(z, 0.0)), ndtr(-np.maximum(z, 0.0))
        y = np.where(z <= 0, self.dist.ppf(p_lo), self.dist.isf(p_hi))
        return self.a * (y - self.mean)


def gaussian(scale: float = 1.0) -> Translated:
    """Gaussian heights of rms ``scale``: the identity translation."""
    return Translated(stats.norm(), 0.0, 1.0, 1.0, scale)


JOHNSON_FAMILIES = {"SU": stats.johnsonsu, "SB": stats.johnsonsb}


def johnson(record: dict, scale: float = 1.0) -> Translated:
    """The heights of a Johnson translation of rms ``scale`` from its record.

    Parameters
    ----------
    record : dict
        ``family`` (``"SU"``, ``"SB"`` or ``"SL"``), ``gamma``, ``delta`` (Johnson's
        ``Y = f^-1((Z - gamma)/delta)``) and ``sign``; ``Y``'s mean and standard deviation
        are scipy's (the record's ``y_mean`` is that of ``Y`` less the kernel's shift).
    scale : float
        The heights' rms (units of d0's unit).
    """
    family, gamma, delta = record["family"], float(record["gamma"]), float(record["delta"])
    if family == "SL":  # Y = exp((Z - gamma)/delta): lognormal of sigma 1/delta
        dist = stats.lognorm(1.0 / delta, scale=np.exp(-gamma / delta))
    elif family in JOHNSON_FAMILIES:
        dist = JOHNSON_FAMILIES[family](gamma, delta)
    else:
        raise ParameterError("family", "SU, SB or SL", family)
    return Translated(dist, sign=float(record["sign"]), scale=scale)


class EmpiricalHeights(Marginal):
    """Measured heights: the empirical bulk, a generalised Pareto upper tail.

    Build it with :meth:`fit` (a sample) or :meth:`from_record` (``summary.json``'s record).

    Parameters
    ----------
    quantiles : array
        The bulk's quantiles at probabilities ``linspace(0, 1 - tail_fraction, len)``; the
        last is the threshold ``u``.
    tail_fraction : float
        ``P(X > u)``.
    shape, scale : float or None
        The generalised Pareto law of ``X - u`` given ``X > u`` (``scipy.stats.genpareto``'s
        ``c`` and ``scale``); None with ``tail_fraction = 0`` (the quantiles reach the
        maximum).
    n : int
        Sample size (recorded).
    moments : dict, optional
        The sample's ``std``, ``skewness`` and ``kurtosis`` (recorded).
    """

    def __init__(
        self,
        quantiles: ArrayLike,
        tail_fraction: float,
        shape: float | None,
        scale: float | None,
        n: int,
        moments: dict | None = None,
    ) -> None:
        self.q = np.asarray(quantiles, dtype=float)
        self.tail_fraction, self.n = float(tail_fraction), int(n)
        self.moments = moments
        self.p = np.linspace(0.0, 1.0 - self.tail_fraction, self.q.size)
        self.threshold = float(self.q[-1])
        self.shape, self.scale = shape, scale
        self.gpd = (
            None if shape is None else stats.genpareto(shape, loc=self.threshold, scale=scale)
        )
        self.tail_shape = 0.0 if shape is None else max(float(shape), 0.0)

    @classmethod
    def fit(cls, heights: ArrayLike, tail_fraction: float = TAIL_FRACTION) -> EmpiricalHeights:
        """The model of a sample of heights (any shape; units of d0's unit).

        The threshold is the sample's ``1 - tail_fraction`` quantile; the exceedances are
        fitted by maximum likelihood (``genpareto.fit`` with its location at the threshold);
        a tied top (fewer than ``MIN_EXCEEDANCES`` exceedances) keeps the sample's quantiles
        to its maximum instead. A ParameterError (``heights``) for fewer than
        ``MIN_EXCEEDANCES / tail_fraction`` heights, or a height not finite.
        """
        x = np.sort(np.asarray(heights, dtype=float).ravel())
        if not np.all(np.isfinite(x)):
            raise ParameterError("heights", "finite values", "non-finite values")
        if x.size * tail_fraction < MIN_EXCEEDANCES:
            raise ParameterError(
                "heights",
                f"at least {MIN_EXCEEDANCES / tail_fraction:.0f} values (for the tail fit)",
                f"{x.size} values",
            )
        moments = {
            "std": float(x.std()),
            "skewness": float(stats.skew(x)),
            "kurtosis": float(stats.kurtosis(x, fisher=False)),
        }
        q = np.quantile(x, np.linspace(0.0, 1.0 - tail_fraction, BULK_QUANTILES))
        excess = x[x > q[-1]] - q[-1]
        if excess.size < MIN_EXCEEDANCES:  # a plateau: the top is the sample's own
            return cls(
                np.quantile(x, np.linspace(0.0, 1.0, BULK_QUANTILES)),
                0.0,
                None,
                None,
                x.size,
                moments,
            )
        shape, _, scale = stats.genpareto.fit(excess, floc=0.0)
        return cls(q, tail_fraction, float(shape), float(scale), x.size, moments)

    @classmethod
    def from_record(cls, record: dict) -> EmpiricalHeights:
        """From :meth:`record`'s dict."""
        return cls(
            record["quantiles"],
            record["tail_fraction"],
            record["gpd_shape"],
            record["gpd_scale"],
            record["n"],
            record.get("moments"),
        )

    def record(self) -> dict:
        """JSON-serialisable record (``summary.json``)."""
        return {
            "quantiles": self.q.tolist(),
            "tail_fraction": self.tail_fraction,
            "threshold": self.threshold,
            "gpd_shape": self.shape,
            "gpd_scale": self.scale,
            "n": self.n,
            "moments": self.moments,
            "model": "empirical quantiles (linear between) up to the threshold, the "
            "sample's 1 - tail_fraction quantile; a generalised Pareto law "
            "(maximum likelihood) above it (none: a tied top, tail_fraction "
            "0, the quantiles to the maximum)",
        }

    def cdf(self, x: ArrayLike) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        bulk = np.interp(x, self.q, self.p, left=0.0, right=1.0)
        return np.where(x <= self.threshold, bulk, 1.0 - self.sf(x))

    def sf(self, x: ArrayLike) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        bulk = 1.0 - np.interp(x, self.q, self.p, left=0.0, right=1.0)
        if self.gpd is None:
            return bulk
        return np.where(x <= self.threshold, bulk, self.tail_fraction * self.gpd.sf(x))

    def quantile(self, z: ArrayLike) -> np.ndarray:
        z = np.asarray(z, dtype=float)
        bulk = np.interp(ndtr(z), self.p, self.q)
        if self.gpd is None:
            return bulk
        p_hi = ndtr(-z)  # P(X > x)
        tail = self.gpd.isf(np.minimum(p_hi / self.tail_fraction, 1.0))
        return np.where(p_hi < self.tail_fraction, tail, bulk)
