"""The curved slider's predictions of ``d0_tilde``: the paper's EVT and the
expected-Euler-characteristic heuristic with a position-dependent level.

A slider point at ``x`` (lambda0, from the apex) holds the contact above ``y`` only if the
difference field exceeds ``y + s(x)``, ``s`` the form's sag (:class:`SliderForm`, Rq*). Both
predictions are exact for a flat form (they are then :class:`MaxGaussian` with the paper's
``N`` and :class:`EulerCharacteristic`) and for ``R_tilde -> 0`` (a Gaussian: the apex alone).
The derivation and its check against simulation: ``docs/curved.md``, section Theory.

``CurvedMaxGaussian``
    Independent Gaussians at the paper's density ``4/pi`` per ``lambda0**2``, each with its
    own level: ``log P(d0 <= y) = (4/pi) int log Phi(y + s) d^2x``, i.e. an effective
    ``N(y)`` that tends to ``8 R_tilde / y`` for a large sphere; never fewer than the apex.
``CurvedEulerCharacteristic``
    ``E chi`` of the excursion set of ``Z - s`` above ``y`` on the square, by the
    Kac-Rice (Morse) count of its critical points: interior, edges and corners, each with
    the gradient and curvature of the sag. For a sphere larger than its footprint,
    ``E chi(y) = Psi(y) + lambda2 R_tilde phi(y)`` exactly.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import brentq
from scipy.special import erfcx, log_ndtr, ndtr

from ..errors import ParameterError
from .base import TAIL, Distribution
from .euler import LAMBDA2_TILDE, _bisect
from .form import SliderForm

VARIANTS = ("power", "poisson")
"""The ways from ``E chi`` to a distribution (:class:`CurvedEulerCharacteristic`)."""
POINT_DENSITY = 4.0 / np.pi
"""The paper's independent points per lambda0**2 (``N = (4/pi) L_tilde**2``)."""
Y_MIN = -40.0
"""Lowest level the quantile searches start from (Rq*); ``Phi(Y_MIN) = 0`` in float64."""
PANELS, PANEL_NODES = 32, 16
"""Gauss-Legendre panels and nodes per panel of the moments' quadrature."""
SCAN_STEP = 0.05
"""Step (Rq*) of the downward scan for the lower end ``y_+`` of a variant's valid range."""


def _phi(u: np.ndarray) -> np.ndarray:
    return np.exp(-0.5 * u**2) / np.sqrt(2.0 * np.pi)


def _psi(u: np.ndarray) -> np.ndarray:
    return ndtr(-u)


def _hazard(y: np.ndarray) -> np.ndarray:
    """``phi(y)/Psi(y)`` without underflow."""
    return np.sqrt(2.0 / np.pi) / erfcx(y / np.sqrt(2.0))


def _log_phi_ratio(y: np.ndarray) -> np.ndarray:
    """``r = -log Phi(y) / Psi(y)`` (-> 1 as ``y -> oo``)."""
    q = _psi(y)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(y > 0, -np.log1p(-q) / q, -log_ndtr(y) / q)


def _ratio_slope(y: np.ndarray) -> np.ndarray:
    """``r - 1/Phi(y)``, by its series ``-sum_n n q**n/(n+1)`` where ``q = Psi(y)`` is small."""
    q = _psi(y)
    series = -sum(n / (n + 1.0) * q**n for n in range(1, 8))
    with np.errstate(divide="ignore", invalid="ignore"):
        direct = _log_phi_ratio(y) - 1.0 / ndtr(y)
    return np.where(q < 1e-3, series, direct)


class _Curved(Distribution):
    """Shared machinery: a log-cdf and its derivative, valid above ``y_plus`` (the highest
    level below which the density would turn negative: an atom there holds the rest)."""

    offset: float = 0.0

    def _log_F(self, y: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def _dlog_F(self, y: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def _valid(self, y: np.ndarray) -> np.ndarray:
        """A continuous function of ``y``, positive where the variant's cdf is valid."""
        return self._dlog_F(y)

    def _setup(self) -> None:
        self._y_hi = self._upper_end()
        self.y_plus = self._valid_from()
        if self.y_plus > Y_MIN:
            self._atom = (self.y_plus, float(np.exp(self._log_F(np.array([self.y_plus]))[0])))

    def _upper_end(self) -> float:
        hi = 4.0
        while self._log_F(np.array([hi]))[0] < -1e-45:
            hi += 2.0
        return hi

    def _valid_from(self) -> float:
        y = np.arange(self._y_hi, Y_MIN / 4.0, -SCAN_STEP)
        bad = np.flatnonzero(~(self._valid(y) > 0.0))
        if bad.size == 0:
            return Y_MIN
        i = bad[0]
        if i == 0:
            raise RuntimeError(f"the density is not positive at y = {y[0]:g}: no tail")
        g = lambda v: float(self._valid(np.array([v]))[0])  # noqa: E731
        return brentq(g, y[i], y[i - 1], xtol=1e-13)

    def _central_moments(self) -> tuple[float, float, float]:
        """(mean, variance, third central moment), cached: Gauss-Legendre panels between
        ``max(y_plus, ppf(TAIL))`` and ``isf(TAIL)``, the atom added."""
        if not hasattr(self, "_cm"):
            lo = max(self.y_plus, float(self._ppf(np.array(TAIL))))
            edges = np.linspace(lo, float(self._isf(np.array(TAIL))), PANELS + 1)
            t, w = np.polynomial.legendre.leggauss(PANEL_NODES)
            half = 0.5 * np.diff(edges)[:, None]
            y = ((edges[:-1, None] + edges[1:, None]) * 0.5 + half * t).ravel()
            weight = (half * w).ravel() * np.exp(self._logpdf(y))
            y_a, p_a = self._atom
            points, masses = np.append(y, y_a), np.append(weight, p_a)
            mean = np.sum(masses * points)
            self._cm = tuple(
                float(np.sum(masses * (points - mean) ** n)) if n else float(mean)
                for n in (0, 2, 3)
            )
        return self._cm

    def _lower_bound(self) -> float:
        return self.y_plus

    def _logcdf(self, y: np.ndarray) -> np.ndarray:
        y = np.asarray(y, dtype=float)
        flat = np.atleast_1d(y).ravel()
        with np.errstate(divide="ignore"):
            out = np.where(flat < self.y_plus, -np.inf, self._log_F(np.maximum(flat, self.y_plus)))
        return out.reshape(y.shape)

    def _logsf(self, y: np.ndarray) -> np.ndarray:
        with np.errstate(divide="ignore"):
            return np.log(-np.expm1(self._logcdf(y)))

    def _logpdf(self, y: np.ndarray) -> np.ndarray:
        y = np.asarray(y, dtype=float)
        flat = np.atleast_1d(y).ravel()
        yc = np.maximum(flat, self.y_plus)
        with np.errstate(divide="ignore"):
            out = self._log_F(yc) + np.log(np.maximum(self._dlog_F(yc), 0.0))
            out = np.where(flat < self.y_plus, -np.inf, out)
        return out.reshape(y.shape)

    def _ppf(self, q: np.ndarray) -> np.ndarray:
        q = np.asarray(q, dtype=float)
        with np.errstate(divide="ignore"):
            log_q = np.log(q)
            x = _bisect(
                lambda v: self._log_F(v.ravel()).reshape(v.shape),
                log_q,
                max(self.y_plus, Y_MIN),
                self._y_hi,
                True,
            )
        return x

    def _isf(self, p: np.ndarray) -> np.ndarray:
        p = np.asarray(p, dtype=float)
        with np.errstate(divide="ignore"):
            return _bisect(
                lambda v: self._logsf(v.ravel()).reshape(v.shape),
                np.log(p),
                max(self.y_plus, Y_MIN),
                self._y_hi,
                False,
            )


class CurvedMaxGaussian(_Curved):
    """The paper's EVT for a curved slider: independent standard Gaussians at density
    ``4/pi`` per lambda0**2 over the square, each to exceed its own level ``y + s(x)``.

    ``log P(d0_tilde <= y) = min(log Phi(y), (4/pi) int log Phi(y + s) d^2x)``: an effective
    number ``N(y) = (4/pi) int log Phi(y + s) d^2x / log Phi(y)`` of points at the apex's level
    (``(4/pi) L_tilde**2`` for the flat form, ``-> 8 R_tilde / y`` for a sphere larger than
    its footprint), never below 1 (the apex is always there; the floor makes
    ``R_tilde -> 0`` the Gaussian of the apex).

    Parameters
    ----------
    form : SliderForm
        The slider's form and square.
    offset : float, optional
        Shift, units of Rq* (the paper's empirical correction is 0.5).
    """

    def __init__(self, form: SliderForm, offset: float = 0.0) -> None:
        self.form, self.offset = form, float(offset)
        self._setup()

    def effective_N(self, y: ArrayLike) -> np.ndarray:
        """``N(y)`` (dimensionless) at levels ``y`` (unshifted), floor included."""
        y = np.atleast_1d(np.asarray(y, dtype=float))
        return np.maximum(1.0, self._integral(y) / log_ndtr(y))

    def _integral(self, y: np.ndarray) -> np.ndarray:
        return POINT_DENSITY * self.form.area_integral(
            lambda v, x1, x2: log_ndtr(v + self.form.sag(x1, x2)), y
        )

    def _log_F(self, y: np.ndarray) -> np.ndarray:
        return np.minimum(log_ndtr(y), self._integral(y))

    def _dlog_F(self, y: np.ndarray) -> np.ndarray:
        hazard = lambda u: np.exp(-0.5 * u**2 - 0.5 * np.log(2 * np.pi) - log_ndtr(u))  # noqa
        dense = POINT_DENSITY * self.form.area_integral(
            lambda v, x1, x2: hazard(v + self.form.sag(x1, x2)), y
        )
        return np.where(self._integral(y) < log_ndtr(y), dense, hazard(y))


class CurvedEulerCharacteristic(_Curved):
    """Expected-Euler-characteristic prediction of ``d0_tilde`` for a curved slider.

    ``E chi(y)`` of ``{x in square: Z(x) - s(x) > y}`` by the Kac-Rice count of critical
    points (interior: maxima - saddles + minima; edges: extrema along the edge whose field
    rises outward; corners where it rises outward along both edges), ``Z`` of unit variance
    and gradient variance ``lambda2`` per component:

    interior ``exp(-|grad s|**2/(2 lambda2))/(2 pi lambda2)
    [lambda2**2 u phi(u) + (k1 + k2) lambda2 phi(u) + k1 k2 Psi(u)]`` per area, ``u = y + s``;
    edge ``phi(s_t/sqrt(lambda2))/sqrt(lambda2) Psi(s_n/sqrt(lambda2))
    [lambda2 phi(u) + k_t Psi(u)]`` per length (``s_t, s_n`` the sag's tangential and outward
    slopes, ``k_t`` its tangential curvature); corner ``Psi(s_n1/sqrt(lambda2))
    Psi(s_n2/sqrt(lambda2)) Psi(u)``. Flat, these are the Gaussian kinematic formula's terms
    (:class:`EulerCharacteristic`).

    Variants:

    ``"power"`` (default)
        ``P(d0_tilde <= y) = Phi(y)**N(y)`` with ``N(y) = max(1, E chi(y)/Psi(y))``: the
        Poisson tail ``exp(-E chi)`` where ``E chi`` is small, and exact (the apex's
        Gaussian) as ``R_tilde -> 0``.
    ``"poisson"``
        ``exp(-E chi(y))``, as :class:`EulerCharacteristic`; its atom ``exp(-E chi(y_+))``
        grows as the slider sharpens (8 % at ``R_tilde = 1``): not for the stylus regime.

    Both hold above ``y_plus``, the highest level below which their density would turn
    negative; the remaining mass is an atom there.

    Parameters
    ----------
    form : SliderForm
    lambda2 : float, optional
        Gradient variance per component, 1/lambda0**2 (default ``pi**2/2``).
    variant : {"power", "poisson"}
    offset : float, optional
    """

    def __init__(
        self,
        form: SliderForm,
        lambda2: float = LAMBDA2_TILDE,
        variant: Literal["power", "poisson"] = "power",
        offset: float = 0.0,
    ) -> None:
        if variant not in VARIANTS:
            raise ParameterError("variant", "one of " + ", ".join(VARIANTS), variant)
        self.form, self.lambda2, self.variant = form, float(lambda2), variant
        self.offset = float(offset)
        self._setup()

    def expected_ec(self, y: ArrayLike) -> np.ndarray:
        """``E chi`` of the excursion set above ``y`` (unshifted), dimensionless."""
        return self._terms(np.atleast_1d(np.asarray(y, dtype=float)))[0]

    def _terms(self, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``E chi(y)`` and its derivative ``d E chi / dy``."""
        f, lam = self.form, self.lambda2
        k1, k2, h, root = f.k1, f.k2, f.h, np.sqrt(lam)

        def bulk(u: np.ndarray) -> np.ndarray:  # the interior bracket and its u-derivative
            phi, psi = _phi(u), _psi(u)
            return np.stack(
                [
                    lam**2 * u * phi + (k1 + k2) * lam * phi + k1 * k2 * psi,
                    (lam**2 * (1 - u**2) - (k1 + k2) * lam * u - k1 * k2) * phi,
                ]
            )

        def rim(u: np.ndarray, k_t: float) -> np.ndarray:
            phi = _phi(u)
            return np.stack([lam * phi + k_t * _psi(u), -(lam * u + k_t) * phi])

        interior = f.area_integral(
            lambda v, x1, x2: (
                np.exp(-((k1 * x1) ** 2 + (k2 * x2) ** 2) / (2 * lam)) * bulk(v + f.sag(x1, x2))
            ),
            y,
            lam,
        ) / (2 * np.pi * lam)
        total = interior
        for k_t, k_n in ((k1, k2), (k2, k1)):  # edges along x (x2 = +-h), then along y
            total = total + 2.0 * _psi(np.array(k_n * h / root)) / root * f.edge_integral(
                lambda v, t: _phi(k_t * t / root) * rim(v + 0.5 * (k_t * t**2 + k_n * h**2), k_t),
                k_t,
                y,
                lam,
            )
        u_c = y + f.sag(np.array(h), np.array(h))
        corner = 4.0 * _psi(np.array(k1 * h / root)) * _psi(np.array(k2 * h / root))
        total = total + corner * np.stack([_psi(u_c), -_phi(u_c)])
        return total[0], total[1]

    def _valid(self, y: np.ndarray) -> np.ndarray:
        return self._dlog_F(y, *self._terms(y))

    def _log_F(self, y: np.ndarray) -> np.ndarray:
        ec = self._terms(y)[0]
        if self.variant == "poisson":
            return -ec
        return np.minimum(log_ndtr(y), -ec * _log_phi_ratio(y))

    def _dlog_F(
        self, y: np.ndarray, ec: np.ndarray | None = None, dec: np.ndarray | None = None
    ) -> np.ndarray:
        if ec is None:
            ec, dec = self._terms(y)
        if self.variant == "poisson":
            return -dec
        r = _log_phi_ratio(y)
        power = -dec * r - ec * _hazard(y) * _ratio_slope(y)
        floor = np.exp(-0.5 * y**2 - 0.5 * np.log(2 * np.pi) - log_ndtr(y))
        return np.where(-ec * r < log_ndtr(y), power, floor)


def large_sphere_ec(y: ArrayLike, R_tilde: float, lambda2: float = LAMBDA2_TILDE) -> np.ndarray:
    """``E chi(y) = Psi(y) + lambda2 R_tilde phi(y)``: the closed form for a sphere whose
    square is larger than its footprint (the sag at the edges out of reach), exact."""
    y = np.asarray(y, dtype=float)
    return _psi(y) + lambda2 * R_tilde * _phi(y)
