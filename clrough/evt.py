r"""Extreme-value predictions for the separation at single-point contact, d0.

All heights are in units of the equivalent rms roughness ``Rq* = sqrt(2)*Rq`` (the paper's
``d0_tilde = d0/(sqrt(2) Rq)``) and all in-plane lengths in units of the topographies'
central wavelength ``lambda0`` (``L_tilde = L/lambda0``).

Theories
--------
``MaxGaussian(N, offset)``
    The paper's EVT (Eq. eq_pdf): the maximum of ``N`` independent standard Gaussians,
    ``G(y) = Phi(y)**N``, ``g(y) = N phi(y) Phi(y)**(N-1)``, with ``N = (4/pi) L_tilde**2``
    (Eq. EqN2). ``offset = 0.5`` is the paper's empirical ``+Rq*/2``.
``gumbel_limit(N)``
    The ``N -> oo`` Gumbel limit of the above.
``OrderStatistic(N, k)``
    The ``k``-th largest of the same ``N`` Gaussians (Poisson limit).
``tilt_prediction(N, offset)``
    New: the rest height of a slider free to tilt (``clrough.scan.tilt``), loaded at its
    centre: the maximum lowered by a universal multiple of the top spacing, from the
    Poisson limit of the highest points (see ``TILT_GAP`` below).
``preumont(N, delta)``
    Preumont's semi-empirical mean and standard deviation (Eqs. preumont1-4).
``EulerCharacteristic(L)``
    New, parameter-free: the expected-Euler-characteristic heuristic (Adler & Taylor,
    *Random Fields and Geometry*, 2007, Thm 12.4.2 and Ch. 14; Worsley 1995, *Adv. Appl. Prob.*
    27, 943) for the maximum of the continuous 2-D difference field over the slider.

The Euler-characteristic prediction
-----------------------------------
At a fixed slider position the separation is ``d0 = max over [0, L]**2 of Z`` with
``Z(x) = z_track(x + u) - z_slider(x)``, the difference of two independent isotropic Gaussian
topographies with the same radial PSD ``S(k)`` (cycles per length). ``Z`` is stationary and
isotropic with variance ``2 M0``; we use its normalised version ``Z / sqrt(2 M0)``, whose
maximum is ``d0_tilde``.

Gradient variance. With ``z(x) = int dW(k) exp(2 pi i k.x)`` and ``E|dW|**2 = S(k) d2k``,
``Var(dz/dx) = int (2 pi k_x)**2 S(k) d2k = (2 pi)**2 int_0^oo k**3 S dk int_0^{2 pi}
cos(t)**2 dt = (2 pi)**2 * pi int k**3 S dk = (2 pi)**2 M2 / 2`` since ``M2 = 2 pi int k**3 S dk``.
The difference field doubles both variances, so the normalised field has, per component,
``lambda2 = Var(dZ/dx) / Var(Z) = (2 pi)**2 M2 / (2 M0)`` (cross-covariance zero by
isotropy). With ``lambda0 = sqrt(M0/M2)/2``, ``M2/M0 = 1/(4 lambda0**2)`` and
``lambda2 = pi**2 / (2 lambda0**2)``: in units of ``lambda0``, ``lambda2 = pi**2/2``, and the
prediction depends on ``L_tilde`` only (the PSD enters through ``lambda0`` alone).

Gaussian kinematic formula (2-D, unit variance, ``Lambda = lambda2 * I``): for the excursion set
``A_y = {x in [0, L]**2 : Z(x) >= y}``,
``E chi(A_y) = sum_j L_j rho_j(y)`` with the Lipschitz-Killing curvatures of the square
``L_0 = 1``, ``L_1 = half the perimeter = 2 L``, ``L_2 = area = L**2``, and the EC densities
``rho_0 = Psi(y) = 1 - Phi(y)``, ``rho_1 = sqrt(lambda2) exp(-y**2/2) / (2 pi)``,
``rho_2 = lambda2 y exp(-y**2/2) / (2 pi)**(3/2)`` (``rho_j = lambda2**(j/2) H_{j-1}(y)
exp(-y**2/2) / (2 pi)**((j+1)/2)``, Hermite ``H_0 = 1``, ``H_1 = y``). Checks: in 1-D
(``[0, T]``, ``L_1 = T``) the ``rho_1`` term is Rice's mean number of up-crossings; the
``rho_2`` term is the mean number of local maxima above ``y`` for high ``y``. Hence

``E chi(y) = Psi(y) + A exp(-y**2/2) + B y exp(-y**2/2)``,
``A = 2 L sqrt(lambda2)/(2 pi)``, ``B = L**2 lambda2/(2 pi)**(3/2)``;
in units of ``lambda0``: ``A = L_tilde/sqrt(2)``, ``B = sqrt(pi) L_tilde**2 / (4 sqrt(2))``.

Distribution. ``P(max Z > y) ~ E chi(A_y)`` with an error exponentially smaller than
``E chi`` itself as ``y -> oo`` (Taylor, Takemura & Adler 2005, *Ann. Prob.* 33, 1362).
``E chi`` is decreasing above its largest critical point ``y_+`` (for the square, exactly
``y_+ = 1 - A/(2B) = 1 - 2/(sqrt(pi) L_tilde)``: ``L_1**2 = 4 L_2`` makes the discriminant a
perfect square). Two cdfs share that tail (``EulerCharacteristic(variant=...)``):
``F(y) = exp(-E chi(y))`` for ``y >= y_+`` (default, "poisson": the upper excursion
components counted as a Poisson process, the clumping heuristic) and ``F(y) = 1 - E chi(y)``
above the largest root ``y1`` of ``E chi = 1``, 0 below ("ec"). Monte Carlo maxima of
continuous Gaussian fields agree with the first to sampling error and refute the second's
bulk (see ``docs/euler_characteristic.md``). Mean, standard deviation and skewness follow by
quadrature. For large ``L_tilde`` the maximum grows like ``sqrt(2 ln B)`` (``B`` is, up to
``y``, the number of local maxima on the slider): the area per independent summit is
``(4 sqrt(2)/sqrt(pi)) lambda0**2 ~ 3.19 lambda0**2``, not the ``pi lambda0**2 / 4`` of
Eq. EqN2, and the extra ``y`` factor raises the maximum further: this is the
continuous-field origin of the paper's empirical ``+1/2``.

Accuracy
--------
Distribution functions are evaluated in log space (``log_ndtr``, ``ndtri_exp``) and are
accurate to a few ulp-relative for ``1 <= N <= 1e12`` and beyond. Moments come from adaptive
quadrature (``scipy.integrate.quad``, ``epsrel = 1e-12``) between the ``1e-30`` and
``1 - 1e-30`` quantiles, with breakpoints at the ``1e-6``, ``0.5`` and ``1 - 1e-6``
quantiles; the neglected tail mass is below ``1e-28`` and the results are accurate to about
``1e-10`` relative (skewness ``1e-9`` absolute).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike
from scipy import stats
from scipy.integrate import quad
from scipy.optimize import brentq
from scipy.special import (erfcx, gammainc, gammaincc, gammainccinv, gammaincinv, gammaln,
                           log_ndtr, ndtr, ndtri_exp, zeta)

from .errors import ParameterError, real

GUMBEL_SKEWNESS = 12.0 * np.sqrt(6.0) * zeta(3.0) / np.pi**3
"""Skewness of the Gumbel distribution, ``12 sqrt(6) zeta(3) / pi**3 ~ 1.1395``."""

LAMBDA2_TILDE = np.pi**2 / 2.0
"""Gradient variance per component of the normalised difference field, per ``lambda0**2``."""

L_TILDE_MAX = 1e150  # N = (4/pi) L_tilde**2 stays a float64
_TAIL = 1e-30
_BREAKS = (1e-6, 0.5, 1.0 - 1e-6)


def _check_N(N: float) -> float:
    if not (np.isscalar(N) and np.isfinite(N) and N >= 1):
        raise ParameterError("N", "a finite number >= 1", N)
    return float(N)


def _log_minus_log_ndtr(y: ArrayLike) -> np.ndarray:
    """``log(-log Phi(y))``, accurate also where ``1 - Phi(y)`` underflows ``log_ndtr``."""
    y = np.asarray(y, dtype=float)
    log_q = log_ndtr(-np.abs(y))  # log of the smaller tail, Phi(-|y|)
    q = np.maximum(np.exp(log_q), 1e-300)
    upper = log_q + np.log(-np.log1p(-q) / q)  # y > 0: -log Phi = -log1p(-Q)
    with np.errstate(divide="ignore"):
        return np.where(y > 0, upper, np.log(-log_ndtr(y)))


def _rng(random_state: int | np.random.Generator | None) -> np.random.Generator:
    return np.random.default_rng(random_state)


class _Distribution:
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

    def rvs(self, size: int | tuple[int, ...] | None = None,
            random_state: int | np.random.Generator | None = None) -> np.ndarray | float:
        """Exact inverse-cdf samples; ``random_state`` is a seed or a ``numpy`` Generator."""
        u = _rng(random_state).random(size)
        return self.isf(u)

    def _central_moments(self) -> tuple[float, float, float]:
        """(mean, variance, third central moment) of the unshifted variable, cached."""
        if not hasattr(self, "_cm"):
            lo, hi = float(self._ppf(_TAIL)), float(self._isf(_TAIL))
            lo = max(lo, self._lower_bound())
            pts = [float(self._ppf(q)) for q in _BREAKS]
            width = pts[2] - pts[0]

            def integral(f: Callable[[np.ndarray], np.ndarray], order: int) -> float:
                pdf = lambda y: np.exp(self._logpdf(y)) * f(y)  # noqa: E731
                return quad(pdf, lo, hi, points=pts, limit=400,
                            epsabs=1e-13 * width**order, epsrel=1e-12)[0]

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


class MaxGaussian(_Distribution):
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
    accurate to near machine precision for ``N`` up to ``1e12`` and beyond. See the module
    docstring for the accuracy of the moments.
    """

    def __init__(self, N: float, offset: float = 0.0) -> None:
        self.N = _check_N(N)
        self.offset = float(offset)

    def _logcdf(self, y: np.ndarray) -> np.ndarray:
        return self.N * log_ndtr(y)

    def _logpdf(self, y: np.ndarray) -> np.ndarray:
        return np.log(self.N) + stats.norm.logpdf(y) + (self.N - 1.0) * log_ndtr(y)

    def _logsf(self, y: np.ndarray) -> np.ndarray:
        # sf = 1 - exp(-t), t = -N log Phi(y), from log t so the far tail does not underflow
        log_t = np.log(self.N) + _log_minus_log_ndtr(y)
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

    def rvs(self, size: int | tuple[int, ...] | None = None,
            random_state: int | np.random.Generator | None = None) -> np.ndarray | float:
        """Exact samples: ``ndtri_exp(-E/N)`` with ``E`` standard exponential (``U = e**-E``)."""
        e = _rng(random_state).standard_exponential(size)
        return ndtri_exp(-e / self.N) + self.offset


class OrderStatistic(_Distribution):
    """The ``k``-th largest of ``N`` iid standard Gaussians (``k = 1``: :class:`MaxGaussian`).

    Poisson limit: the number of the ``N`` values above ``y`` is Poisson with mean
    ``t(y) = -N log Phi(y)`` (``N (1 - Phi(y))`` in the tail), so ``cdf(y) = Q(k, t)`` and
    ``sf(y) = P(k, t)``, the regularised incomplete gamma functions, and
    ``pdf(y) = t**(k-1) exp(-t) / (k-1)! * N phi(y) / Phi(y)``. For ``k = 1`` this is
    ``Phi(y)**N`` exactly. Units of Rq*, as the module.

    Parameters
    ----------
    N : float
        Number of independent points, ``N >= 1``.
    k : int
        Rank from the top, ``1 <= k``.
    """

    def __init__(self, N: float, k: int, offset: float = 0.0) -> None:
        self.N = _check_N(N)
        if not (isinstance(k, (int, np.integer)) and 1 <= k <= self.N):
            raise ParameterError("k", f"an integer in [1, N = {self.N:g}]", k)
        self.k = int(k)
        self.offset = float(offset)

    def _log_t(self, y: np.ndarray) -> np.ndarray:
        return np.log(self.N) + _log_minus_log_ndtr(y)

    def _logcdf(self, y: np.ndarray) -> np.ndarray:
        with np.errstate(divide="ignore"):
            return np.log(gammaincc(self.k, np.exp(self._log_t(y))))

    def _logsf(self, y: np.ndarray) -> np.ndarray:
        with np.errstate(divide="ignore"):
            return np.log(gammainc(self.k, np.exp(self._log_t(y))))

    def _logpdf(self, y: np.ndarray) -> np.ndarray:
        log_t = self._log_t(y)
        return ((self.k - 1) * log_t - np.exp(log_t) - gammaln(self.k) + np.log(self.N)
                + stats.norm.logpdf(y) - log_ndtr(y))

    def _ppf(self, q: np.ndarray) -> np.ndarray:
        with np.errstate(divide="ignore"):
            return ndtri_exp(-gammainccinv(self.k, q) / self.N)

    def _isf(self, p: np.ndarray) -> np.ndarray:
        with np.errstate(divide="ignore"):
            return ndtri_exp(-gammaincinv(self.k, p) / self.N)


# The tilted slider (clrough.scan.tilt) in the extreme-value limit. Normalised by the Gumbel
# constants, the top of N iid Gaussians is a Poisson process of intensity exp(-x) dx (its
# k-th point is -log(E_1 + ... + E_k), E_i standard exponential), at independent uniform
# places on the square slider. A slider loaded at its centre rests at Y, the upper concave
# envelope of those points at the centre: Y = M_1 - G with M_1 the highest. The law of Y
# does not depend on N; poisson_tilt_sample draws it. Its moments (40000 draws of the top 40
# points, seed 0; standard errors 0.003, 0.003, ~0.03):
TILT_GAP = 0.912  # E[M_1 - Y], in units of the limit's scale a_N (gumbel_normalisation)
TILT_STD = 0.872  # std of Y, same units
TILT_SKEW = 0.98  # skewness of Y


def poisson_tilt_sample(n: int, top: int = 40,
                        random_state: int | np.random.Generator | None = None
                        ) -> tuple[np.ndarray, np.ndarray]:
    """``n`` draws of ``(M_1, Y)`` of the Poisson limit above (heights ``(x - b_N)/a_N``): the highest of ``top`` points and the centre-loaded slider's rest height,
    each solved as the dense linear program (scipy's HiGHS)."""
    from scipy.optimize import linprog
    rng = _rng(random_state)
    highest, rest = np.empty(n), np.empty(n)
    for m in range(n):
        x = -np.log(np.cumsum(rng.standard_exponential(top)))
        place = rng.random((top, 2)) - 0.5  # the load point at the origin
        res = linprog([1.0, 0.0, 0.0], A_ub=-np.column_stack([np.ones(top), place]), b_ub=-x,
                      bounds=[(None, None)] * 3, method="highs")
        highest[m], rest[m] = x[0], res.x[0]
    return highest, rest


def tilt_prediction(N: float, offset: float = 0.0) -> dict[str, float]:
    """Mean, std and skewness of the centre-loaded tilted slider's rest height (Rq*): the
    maximum's law (:class:`MaxGaussian`, ``offset`` as there) lowered by ``TILT_GAP`` times
    the scale ``E[M_1] - E[M_2]`` of the top two of N (:class:`OrderStatistic`; it tends to
    the limit's a_N), with the std and skewness of the limit's Y on that scale."""
    scale = OrderStatistic(N, 1).mean() - OrderStatistic(N, 2).mean()
    return {"mean": float(MaxGaussian(N, offset).mean() - TILT_GAP * scale),
            "std": float(TILT_STD * scale), "skew": TILT_SKEW}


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
    N = _check_N(N)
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


def preumont_kappas(delta: float) -> tuple[float, float]:
    """Preumont's ``(kappa_u, kappa_alpha)`` for a spectral bandwidth ``delta`` in (0, 1].

    ``kappa_u = 1.5 (1 - exp(-1.8 delta))``, ``kappa_alpha = 7 delta`` for ``delta < 0.5``;
    ``0.94`` and ``4.05`` for ``delta >= 0.5`` (paper's Eqs. preumont3-4). The pieces do not
    join: at 0.5 the lower branch gives ``kappa_u = 0.889``, ``kappa_alpha = 3.5``.
    """
    if not (np.isscalar(delta) and 0 <= delta <= 1):
        raise ParameterError("delta", "a number in [0, 1]", delta)
    if delta < 0.5:
        return 1.5 * (1.0 - np.exp(-1.8 * delta)), 7.0 * delta
    return 0.94, 4.05


def preumont(N: float, delta: float) -> tuple[float, float]:
    """Preumont's semi-empirical mean and standard deviation of the maximum (Eqs. preumont1-2).

    ``mean = sqrt(2 ln(kappa_u N)) + gamma / sqrt(2 ln(kappa_alpha N))``,
    ``std = (pi/sqrt(6)) / sqrt(2 ln(kappa_alpha N))``, ``gamma`` Euler's constant; see
    ``preumont_kappas`` (whose two pieces do not join continuously at ``delta = 0.5``).

    Parameters
    ----------
    N : float
        Number of independent points, ``N >= 1``.
    delta : float
        Spectral bandwidth in [0, 1] (the paper uses ``delta_z``); ``kappa N`` must exceed 1.

    Returns
    -------
    mean, std : float
        Units of Rq* (no empirical offset).
    """
    N = _check_N(N)
    kappa_u, kappa_alpha = preumont_kappas(delta)
    if min(kappa_u, kappa_alpha) * N <= 1:
        raise ParameterError("N", f"> 1/min(kappa_u, kappa_alpha) = "
                                  f"{1 / max(min(kappa_u, kappa_alpha), 1e-300):.4g} "
                                  f"at delta={delta}", N)
    s_alpha = np.sqrt(2.0 * np.log(kappa_alpha * N))
    mean = np.sqrt(2.0 * np.log(kappa_u * N)) + np.euler_gamma / s_alpha
    return float(mean), float(np.pi / np.sqrt(6.0) / s_alpha)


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


def _bisect(f: Callable[[np.ndarray], np.ndarray], target: ArrayLike, lo: float, hi: float,
            increasing: bool, n_iter: int = 80) -> np.ndarray:
    """Vectorised bisection for ``f(y) = target`` on [lo, hi], ``f`` monotone."""
    target = np.asarray(target, dtype=float)
    a, b = np.full(target.shape, lo), np.full(target.shape, hi)
    for _ in range(n_iter):
        m = 0.5 * (a + b)
        below = (f(m) < target) == increasing
        a, b = np.where(below, m, a), np.where(below, b, m)
    return 0.5 * (a + b)


class EulerCharacteristic(_Distribution):
    """Expected-Euler-characteristic prediction of ``d0_tilde`` for a square slider.

    ``E chi(y) = Psi(y) + A exp(-y**2/2) + B y exp(-y**2/2)``, ``A = 2 L sqrt(lambda2)/(2 pi)``,
    ``B = L**2 lambda2/(2 pi)**(3/2)`` (derivation in the module docstring and in
    ``docs/euler_characteristic.md``). Two ways of turning it into a distribution, identical
    in the upper tail where the heuristic holds:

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

    def __init__(self, L: float, lambda2: float = LAMBDA2_TILDE,
                 variant: Literal["ec", "poisson"] = "poisson", offset: float = 0.0) -> None:
        if not (np.isscalar(L) and np.isfinite(L) and L > 0):  # L_tilde in lambda0 units
            raise ParameterError("L", "a finite number > 0", L)
        if not (np.isscalar(lambda2) and np.isfinite(lambda2) and lambda2 > 0):
            raise ParameterError("lambda2", "a finite number > 0", lambda2)
        if variant not in ("ec", "poisson"):
            raise ParameterError("variant", "'ec' or 'poisson'", variant)
        self.L, self.lambda2, self.offset = float(L), float(lambda2), float(offset)
        self.variant = variant
        self.A = 2.0 * self.L * np.sqrt(self.lambda2) / (2.0 * np.pi)
        self.B = self.L**2 * self.lambda2 / (2.0 * np.pi) ** 1.5
        self.y_plus = 1.0 - self.A / (2.0 * self.B)
        self.y1 = self._threshold() if variant == "ec" else self.y_plus
        if variant == "poisson":
            self._atom = (self.y_plus, float(np.exp(-self.expected_ec(self.y_plus))))

    @classmethod
    def from_moments(cls, M0: float, M2: float, L: float,
                     variant: Literal["ec", "poisson"] = "poisson") -> EulerCharacteristic:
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
        return brentq(lambda y: self.expected_ec(y) - 1.0, self.y_plus, hi,
                      xtol=1e-15, rtol=1e-15)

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


def predictions(N: float | None = None, delta: float | None = None,
                L_tilde: float | None = None) -> dict[str, dict[str, float]]:
    """Mean, standard deviation and skewness of ``d0_tilde`` from every theory.

    Parameters
    ----------
    N : float, optional
        Number of independent points; default ``N_from_L(L_tilde)``.
    delta : float, optional
        Spectral bandwidth (``delta_z``); adds ``"Preumont"``.
    L_tilde : float, optional
        Slider side over ``lambda0``; adds ``"Euler characteristic"`` and ``"EC (1 - E chi)"``.

    Returns
    -------
    dict
        ``{name: {"mean", "std", "skew"}}`` for ``"EVT"``, ``"EVT+1/2"``, ``"Gumbel"``,
        ``"Preumont"`` (skewness: Gumbel's), ``"Euler characteristic"`` (Poisson variant) and
        ``"EC (1 - E chi)"`` (the clipped variant); units of Rq*.
    """
    if L_tilde is not None:  # N = (4/pi) L_tilde**2 > 1 (the Gumbel limit) and finite
        real(L_tilde, "L_tilde", f"a number in ({np.sqrt(np.pi / 4):.4g}, {L_TILDE_MAX:g}] "
             "(N = (4/pi) L_tilde**2 > 1)", lambda L: np.sqrt(np.pi / 4) < L <= L_TILDE_MAX)
    if N is None:
        if L_tilde is None:
            raise ParameterError("N", "given, or L_tilde given")
        N = float(N_from_L(L_tilde))
    out = {"EVT": MaxGaussian(N).summary(), "EVT+1/2": MaxGaussian(N, 0.5).summary()}
    g = gumbel_limit(N)
    out["Gumbel"] = {"mean": float(g.mean()), "std": float(g.std()), "skew": GUMBEL_SKEWNESS}
    if delta is not None:
        mean, std = preumont(N, delta)
        out["Preumont"] = {"mean": mean, "std": std, "skew": GUMBEL_SKEWNESS}
    if L_tilde is not None:
        out["Euler characteristic"] = EulerCharacteristic(L_tilde).summary()
        out["EC (1 - E chi)"] = EulerCharacteristic(L_tilde, variant="ec").summary()
    return out


def format_table(predictions: dict[str, dict[str, float]],
                 simulation: dict[str, float] | None = None) -> str:
    """Plain-text table of predictions, optionally with relative differences to a simulation.

    Parameters
    ----------
    predictions : dict
        As returned by ``predictions``.
    simulation : dict, optional
        ``{"mean", "std", "skew"}`` measured values; adds a row and, per theory, the relative
        differences ``(theory - simulation)/|simulation|`` in percent.

    Returns
    -------
    str
    """
    keys = ("mean", "std", "skew")
    head = f"{'theory':<22}" + "".join(f"{k:>10}" for k in keys)
    if simulation is not None:
        head += "".join(f"{'d' + k + ' %':>10}" for k in keys)
    lines = [head, "-" * len(head)]
    if simulation is not None:
        lines.append(f"{'simulation':<22}" + "".join(f"{simulation[k]:>10.4f}" for k in keys))
    for name, row in predictions.items():
        line = f"{name:<22}" + "".join(f"{row[k]:>10.4f}" for k in keys)
        if simulation is not None:
            line += "".join(
                f"{100 * (row[k] - simulation[k]) / abs(simulation[k]):>+10.2f}" for k in keys)
        lines.append(line)
    return "\n".join(lines)
