"""The expected-Euler-characteristic prediction of ``d0_tilde``: the maximum of the continuous
2-D difference field over the square slider (Adler & Taylor, *Random Fields and Geometry*,
2007, Thm 12.4.2 and Ch. 14; Worsley 1995, *Adv. Appl. Prob.* 27, 943). The derivation, the
choice between its two variants and the Monte Carlo check: ``docs/euler_characteristic.md``."""

from __future__ import annotations

from collections.abc import Callable
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import brentq
from scipy.special import erfcx, ndtr

from ..errors import ParameterError
from .base import Distribution

LAMBDA2_TILDE = np.pi**2 / 2.0
"""Gradient variance per component of the normalised difference field, per ``lambda0**2``."""


def _bisect(
    f: Callable[[np.ndarray], np.ndarray],
    target: ArrayLike,
    lo: float,
    hi: float,
    increasing: bool,
    n_iter: int = 80,
) -> np.ndarray:
    """Vectorised bisection for ``f(y) = target`` on [lo, hi], ``f`` monotone."""
    target = np.asarray(target, dtype=float)
    a, b = np.full(target.shape, lo), np.full(target.shape, hi)
    for _ in range(n_iter):
        m = 0.5 * (a + b)
        below = (f(m) < target) == increasing
        a, b = np.where(below, m, a), np.where(below, b, m)
    return 0.5 * (a + b)


class EulerCharacteristic(Distribution):
    """Expected-Euler-characteristic prediction of ``d0_tilde`` for a square slider.

    ``E chi(y) = Psi(y) + A exp(-y**2/2) + B y exp(-y**2/2)``, ``A = 2 L sqrt(lambda2)/(2 pi)``,
    ``B = L**2 lambda2/(2 pi)**(3/2)`` (derivation: ``docs/euler_characteristic.md``). Two
    ways of turning it into a distribution, identical in the upper tail where the heuristic
    holds:

    ``"poisson"`` (default)
        ``P(d0_tilde <= y) = exp(-E chi(y))`` (excursion components as a Poisson process)
        above ``y_+``, the point below which ``E chi`` stops decreasing; the remaining mass
        ``exp(-E chi(y_+))`` is an atom at ``y_+`` (7e-4 at ``L_tilde = 5``, below 1e-100 for
        ``L_tilde >= 20``; the variant is meant for ``L_tilde >= 5``). Matches Monte Carlo
        maxima of continuous Gaussian fields to within sampling error (tests/test_evt.py).
    ``"ec"``
        ``P(d0_tilde > y) = E chi(y)`` above the largest root ``y1`` of ``E chi = 1``, cdf 0
        below: a continuous cdf with a density jump at ``y1``. Its bulk is too narrow and too
        skewed (at ``L_tilde = 16``: std 0.27, skewness 1.6, against 0.38 and 0.7 by Monte
        Carlo).

    Parameters
    ----------
    L : float
        Side of the slider, ``> 0``. With the default ``lambda2`` it is ``L_tilde = L/lambda0``.
    lambda2 : float, optional
        Gradient variance per component of the unit-variance difference field, in
        1/(unit of L)**2; default ``pi**2/2`` is its value when lengths are in ``lambda0``.
    variant : {"ec", "poisson"}, optional
        See above.
    offset : float, optional
        Shift, units of Rq* (0: the heuristic has no empirical correction).
    """

    def __init__(
        self,
        L: float,
        lambda2: float = LAMBDA2_TILDE,
        variant: Literal["ec", "poisson"] = "poisson",
        offset: float = 0.0,
    ) -> None:
        if not (np.isscalar(L) and np.isfinite(L) and L > 0):  # L_tilde in lambda0 units
            raise ParameterError("L", "a finite number > 0", L)
        if not (np.isscalar(lambda2) and np.isfinite(lambda2) and lambda2 > 0):
            raise ParameterError("lambda2", "a finite number > 0", lambda2)
        if variant not in ("ec", "poisson"):
            raise ParameterError("variant", "'ec' or 'poisson'", variant)
        self.L, self.lambda2 = float(L), float(lambda2)
        self._set(
            2.0 * self.L * np.sqrt(self.lambda2) / (2.0 * np.pi),
            self.L**2 * self.lambda2 / (2.0 * np.pi) ** 1.5,
            variant,
            offset,
        )

    def _set(self, A: float, B: float, variant: str, offset: float) -> None:
        """The coefficients of ``E chi`` and what the variant derives from them."""
        self.A, self.B, self.offset, self.variant = float(A), float(B), float(offset), variant
        self.y_plus = 1.0 - self.A / (2.0 * self.B)
        self.y1 = self._threshold() if variant == "ec" else self.y_plus
        if variant == "poisson":
            self._atom = (self.y_plus, float(np.exp(-self.expected_ec(self.y_plus))))

    @classmethod
    def rectangle(
        cls,
        Lx: float,
        Ly: float,
        gradient_covariance: ArrayLike,
        variant: Literal["ec", "poisson"] = "poisson",
        offset: float = 0.0,
    ) -> EulerCharacteristic:
        """The prediction over an ``Lx`` x ``Ly`` rectangle (sides along x and y) of a
        stationary, possibly anisotropic field: ``gradient_covariance`` ``Lambda`` the 2 x 2
        covariance of the gradient of the unit-variance field (1/length**2, the lengths of
        ``Lx``, ``Ly``). The kinematic formula's terms (Adler & Taylor 2007, Thm 12.4.2, the
        rectangle's Lipschitz-Killing curvatures in the metric ``Lambda``): ``A = (Lx
        sqrt(Lambda_xx) + Ly sqrt(Lambda_yy))/(2 pi)`` (half the perimeter, each side
        measured by the gradient along it) and ``B = Lx Ly sqrt(det Lambda)/(2 pi)**1.5``
        (the area). The isotropic form takes ``det`` as ``(trace/2)**2``, which overstates
        ``B`` by ``(1 + g**2)/(2 g)``, ``g**2 = Lambda_xx/Lambda_yy`` of a lay along an
        axis. A square of isotropic ``Lambda = lambda2 I`` is ``cls(L, lambda2)``."""
        if variant not in ("ec", "poisson"):
            raise ParameterError("variant", "'ec' or 'poisson'", variant)
        L1, L2 = lipschitz_killing(Lx, Ly, gradient_covariance)
        self = cls.__new__(cls)
        self.L, self.lambda2 = float(np.sqrt(Lx * Ly)), L2 / (Lx * Ly)
        self._set(L1 / (2.0 * np.pi), L2 / (2.0 * np.pi) ** 1.5, variant, offset)
        return self

    @classmethod
    def from_moments(
        cls, M0: float, M2: float, L: float, variant: Literal["ec", "poisson"] = "poisson"
    ) -> EulerCharacteristic:
        """Prediction from the topographies' radial moments and the slider side.

        Parameters
        ----------
        M0 : float
            ``2 pi int k S dk`` (height**2).
        M2 : float
            ``2 pi int k**3 S dk`` (height**2 / length**2), ``k`` in cycles per length.
        L : float
            Slider side (length).
        variant : {"ec", "poisson"}, optional
        """
        if not (M0 > 0 and M2 > 0):
            raise ParameterError("M0, M2", "> 0", (M0, M2))
        return cls(L, lambda2=(2.0 * np.pi) ** 2 * M2 / (2.0 * M0), variant=variant)

    def expected_ec(self, y: ArrayLike) -> np.ndarray | float:
        """``E chi(A_y)`` of the excursion set above ``y`` (unshifted), dimensionless."""
        y = np.asarray(y, dtype=float)
        return ndtr(-y) + (self.A + self.B * y) * np.exp(-0.5 * y**2)

    def _log_ec(self, y: np.ndarray) -> np.ndarray:
        # E chi = exp(-y**2/2) (erfcx(y/sqrt 2)/2 + A + B y): no underflow in the far tail
        return -0.5 * y**2 + np.log(0.5 * erfcx(y / np.sqrt(2.0)) + self.A + self.B * y)

    def _threshold(self) -> float:
        if self.expected_ec(self.y_plus) <= 1.0:  # only to rounding, for L_tilde < ~0.2
            return self.y_plus
        hi = self.y_plus + 1.0
        while self.expected_ec(hi) >= 1.0:
            hi += 1.0
        return brentq(lambda y: self.expected_ec(y) - 1.0, self.y_plus, hi, xtol=1e-15, rtol=1e-15)

    def _lower_bound(self) -> float:
        return self.y1

    def _logsf(self, y: np.ndarray) -> np.ndarray:
        y = np.asarray(y, dtype=float)
        log_ec = self._log_ec(np.maximum(y, self.y1))
        if self.variant == "poisson":  # log(1 - exp(-x)) = log x + log((1 - e**-x)/x)
            x = np.maximum(np.exp(log_ec), 1e-300)
            log_ec = log_ec + np.log(-np.expm1(-x) / x)
        return np.where(y < self.y1, 0.0, np.minimum(log_ec, 0.0))

    def _logcdf(self, y: np.ndarray) -> np.ndarray:
        y = np.asarray(y, dtype=float)
        with np.errstate(divide="ignore"):
            if self.variant == "poisson":
                log_f = -self.expected_ec(np.maximum(y, self.y1))
            else:
                log_f = np.log(-np.expm1(self._logsf(y)))
            return np.where(y < self.y1, -np.inf, log_f)

    def _logpdf(self, y: np.ndarray) -> np.ndarray:
        y = np.asarray(y, dtype=float)
        yc = np.maximum(y, self.y1)
        bracket = 1.0 / np.sqrt(2.0 * np.pi) + self.A * yc + self.B * (yc**2 - 1.0)
        with np.errstate(divide="ignore"):
            log_p = -0.5 * yc**2 + np.log(np.maximum(bracket, 0.0))
            if self.variant == "poisson":
                log_p = log_p - self.expected_ec(yc)
            return np.where(y < self.y1, -np.inf, log_p)

    def _hi(self) -> float:
        return max(self.y1 + 1.0, np.sqrt(2.0 * np.log(self.B + self.A + 1.0) + 160.0)) + 2.0

    def _ppf(self, q: np.ndarray) -> np.ndarray:
        return _bisect(lambda y: np.exp(self._logcdf(y)), q, self.y1, self._hi(), True)

    def _isf(self, p: np.ndarray) -> np.ndarray:
        with np.errstate(divide="ignore"):
            return _bisect(self._logsf, np.log(p), self.y1, self._hi(), False)


def lipschitz_killing(Lx: float, Ly: float, gradient_covariance: ArrayLike) -> tuple[float, float]:
    """``(L1, L2)`` of an ``Lx`` x ``Ly`` rectangle (sides along x and y) in the metric of a
    unit-variance field's gradient covariance ``Lambda`` (1/length**2, the lengths of
    ``Lx``, ``Ly``): ``L1 = Lx sqrt(Lambda_xx) + Ly sqrt(Lambda_yy)`` (half the perimeter,
    each side measured by the gradient along it), ``L2 = Lx Ly sqrt(det Lambda)`` (the area);
    a square of side L and ``Lambda = lambda2 I``: ``2 L sqrt(lambda2)``, ``L**2 lambda2``."""
    lam = np.asarray(gradient_covariance, dtype=float)
    for name, value in (("Lx", Lx), ("Ly", Ly)):
        if not (np.isscalar(value) and np.isfinite(value) and value > 0):
            raise ParameterError(name, "a finite number > 0", value)
    square = lam.shape == (2, 2) and bool(np.all(np.isfinite(lam)))
    det = float(np.linalg.det(lam)) if square else float("nan")
    if not (square and lam[0, 1] == lam[1, 0] and lam[0, 0] > 0 and det > 0):
        raise ParameterError(
            "gradient_covariance", "a symmetric positive-definite 2 x 2 matrix", lam.tolist()
        )
    return Lx * np.sqrt(lam[0, 0]) + Ly * np.sqrt(lam[1, 1]), Lx * Ly * np.sqrt(det)
