"""Non-Gaussian heights: Johnson's translation system (:class:`Johnson`), fitted to a target
skewness and kurtosis, and its domain (:func:`check_heights`).

A height field of skewness ``S`` and kurtosis ``K`` (``K = 3`` for a Gaussian) is a pointwise
translation ``h = T(g)`` of the Gaussian field ``g`` of rms ``Rq``: with ``z = g/Rq`` (standard
normal), Johnson's system takes ``y = f^-1((z - gamma)/delta)`` with

- ``SU`` (unbounded, above the lognormal line): ``f^-1(u) = sinh(u)``;
- ``SB`` (bounded, below it): ``f^-1(u) = 1/(1 + exp(-u))``;
- ``SL`` (lognormal, on it): ``f^-1(u) = exp(u)`` (``gamma = 0``: it only scales ``y``),

and ``h = Rq sign (y(sign z) - mean_y)/std_y``: mean 0 and rms ``Rq`` exactly, from the
moments of ``y`` (closed forms for SU and SL, a quadrature for SB). ``sign`` is that of ``S``:
the fit is made for ``|S|`` (positive skewness) and mirrored, so that ``T`` is increasing.
``(S, K) = (0, 3)`` is the identity, for which no transform is made at all
(:func:`check_heights` gives None).

The fit: nested bracketed roots (``scipy.optimize.brentq``) on the moments, not the
Newton-type iterations of Hill, Hill & Holder (1976, AS 99), whose SB branch is known to fail
to converge near the boundaries; a bracket converges wherever the target is admissible. For
SU, at fixed ``omega = exp(1/delta**2)`` the skewness rises monotonically with ``-gamma/delta``
from 0 to the lognormal's, which sets the inner root; the kurtosis along that curve rises with
``omega`` from the lognormal's, which sets the outer root (Johnson 1949's construction). For SB
the same with ``delta`` outside and ``gamma`` inside.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property, lru_cache

import numpy as np
from scipy.optimize import brentq
from scipy.special import expit, logit, ndtr

from ..errors import ParameterError, real

SKEWNESS_MAX = 3.0
"""Largest ``|skewness|`` admitted (the verified domain)."""
KURTOSIS_MAX = 12.0
"""Largest kurtosis admitted (the verified domain)."""
SHIFT_MAX = 60.0
"""Largest ``|gamma|/delta`` searched by an SU or SB fit (the kernel's float32 ``exp`` stays
far from overflow at 88); the fits start 1e-10 (relative) from the lognormal line, where a
target closer to it is fitted by SL (checked: kurtosis to LOGNORMAL_TOLERANCE)."""
LOGNORMAL_TOLERANCE = 1e-6
"""The largest relative kurtosis error an SL fit (on the lognormal line) may make."""
DELTA_MIN = 0.05
"""Smallest SB ``delta`` searched (the quadrature's nodes resolve it)."""
FAMILIES = ("SU", "SB", "SL")
"""Johnson's families, in the order of their index in ``kernels/translate.cl``."""
FORMS = ("sinh", "tanh", "expm1", "logistic")
"""The kernel's ``F`` by index (``kernels/translate.cl``): ``y`` less :data:`SHIFTS`."""
SHIFTS = {"sinh": 0.0, "tanh": 0.5, "expm1": 1.0, "logistic": 0.0}
"""What ``F`` leaves out of ``y``: exact near the normal (SB near it as ``tanh(u/2)/2``, SL as
``expm1``), and SB far from it as the logistic itself (its small values keep their digits)."""

Z_RANGE = 10.0  # SB's quadrature over z in [-10, 10] (phi(10) ~ 8e-23)


@dataclass(frozen=True)
class Johnson:
    """Johnson's translation of a standard normal ``z`` to heights of mean 0, rms 1, skewness
    ``skewness`` and kurtosis ``kurtosis``: ``x = sign (y(sign z) - mean_y)/std_y``, ``y(z) =
    f^-1((z - gamma)/delta)``, increasing in ``z``.

    Build it with :meth:`fit` (or :func:`check_heights`, which checks the domain first).
    ``family`` is one of :data:`FAMILIES`; ``gamma``, ``delta`` are Johnson's parameters of
    the positively skewed ``y`` (``sign`` mirrors it to ``skewness < 0``).
    """

    skewness: float
    kurtosis: float
    family: str
    gamma: float
    delta: float
    sign: float

    @classmethod
    def fit(cls, skewness: float, kurtosis: float) -> Johnson:
        """The Johnson translation of these moments (not the Gaussian's; a
        ParameterError naming both outside the family's domain, see :func:`check_heights`)."""
        s, k = abs(float(skewness)), float(kurtosis)
        k_line = math.inf if s == 0 else _lognormal_kurtosis(_lognormal_omega(s))
        if s == 0 and k == 3:
            raise ParameterError(
                "skewness, kurtosis",
                "not (0, 3) for a Johnson fit: that is the Gaussian, without a transform",
                (skewness, kurtosis),
            )
        family = "SU" if k > k_line or (s == 0 and k > 3) else "SB"
        fitted = (_fit_su if family == "SU" else _fit_sb)(s, k)
        if fitted is None:  # at the lognormal line, to within ~exp(-SHIFT_MAX)
            if not abs(k - k_line) <= LOGNORMAL_TOLERANCE * k_line:
                raise ArithmeticError(f"no Johnson fit of skewness {s}, kurtosis {k}")
            family, fitted = "SL", (0.0, 1 / math.sqrt(math.log(_lognormal_omega(s))))
        gamma, delta = fitted
        return cls(float(skewness), k, family, gamma, delta, -1.0 if skewness < 0 else 1.0)

    @cached_property
    def y_moments(self) -> tuple[float, float, float, float]:
        """Mean, standard deviation, skewness and kurtosis of ``y = f^-1((z - gamma)/delta)``
        less its shift (:data:`SHIFTS` of :attr:`form`)."""
        return _moments(self.form, self.gamma, self.delta)

    @property
    def form(self) -> str:
        """The kernel's ``F`` (:data:`FORMS`): SB as ``tanh`` within ``|gamma|/delta <= 1``,
        as ``logistic`` beyond."""
        if self.family == "SB":
            return "tanh" if abs(self.gamma) <= self.delta else "logistic"
        return {"SU": "sinh", "SL": "expm1"}[self.family]

    def coefficients(self, Rq: float, outward: float = 1.0) -> tuple[float, float, float, float]:
        """``(A, B, C, D)`` of ``kernels/translate.cl``, ``h = A F(B g + C) + D`` with ``F``
        ``sinh``, ``tanh``, ``expm1`` (SU, SB, SL): the heights ``h`` of a Gaussian field ``g``
        of rms ``Rq`` (height units), ``T(g)`` with ``outward = 1`` (the track) and ``-T(-g)``
        with ``outward = -1`` (the slider seen from the track: ``-g`` are its outward heights).
        """
        mean, std = self.y_moments[:2]
        scale = outward * self.sign * Rq / std
        # y of sign z, mirrored: T increasing (a Gaussian peak stays a peak) for either sign
        a, b, c = scale, outward * self.sign / (Rq * self.delta), -self.gamma / self.delta
        if self.form == "tanh":  # 1/(1 + exp(-u)) - 1/2 = tanh(u/2)/2
            a, b, c = a / 2, b / 2, c / 2
        return a, b, c, -scale * mean

    def transform(self, z: np.ndarray) -> np.ndarray:
        """``T``: the heights (mean 0, rms 1, float64) of standard normal values ``z``."""
        a, b, c, d = self.coefficients(1.0)
        return a * _KERNEL_F[self.form](b * np.asarray(z, float) + c) + d

    def slope(self, z: np.ndarray) -> np.ndarray:
        """``T'(z)``: the derivative of :meth:`transform` (float64)."""
        a, b, c, _ = self.coefficients(1.0)
        return a * b * _KERNEL_DF[self.form](b * np.asarray(z, float) + c)

    @cached_property
    def spectral_factors(self) -> dict[str, float]:
        """What the translation does to the spectrum of a Gaussian field of unit variance
        (Hermite expansion ``T(z) = sum_n c_n He_n(z)``, the field's autocorrelation ``rho``
        becoming ``sum_n n! c_n**2 rho**n``): ``linear``, ``c_1**2 = E[T(Z) Z]**2``, the
        fraction of the variance left in the Gaussian's own spectrum (the rest goes to its
        self-convolutions, out to ``n ks``); ``slope``, ``E[T'(Z)**2]``, the translated
        field's ``M2`` over the Gaussian's (the height and the gradient of a Gaussian field
        are independent at a point), so ``lambda0`` becomes ``lambda0 / sqrt(slope)``."""
        z, weight = _nodes(200)
        return {
            "linear": float(weight @ (self.transform(z) * z)) ** 2,
            "slope": float(weight @ self.slope(z) ** 2),
        }

    def cdf(self, x: np.ndarray) -> np.ndarray:
        """``P(h <= x)`` of the heights ``h`` (mean 0, rms 1) of this translation."""
        y = self._y(x)
        with np.errstate(divide="ignore", invalid="ignore"):
            p = ndtr(self.gamma + self.delta * _forward(self.family, y))
        return p if self.sign > 0 else 1 - p

    def pdf(self, x: np.ndarray) -> np.ndarray:
        """Density of the heights ``h`` (mean 0, rms 1) at ``x`` (0 outside SB's support)."""
        std, y = self.y_moments[1], self._y(x)
        with np.errstate(divide="ignore", invalid="ignore"):
            u = _forward(self.family, y)
            dens = (
                self.delta
                * _forward_slope(self.family, y)
                * std
                * np.exp(-0.5 * (self.gamma + self.delta * u) ** 2)
                / math.sqrt(2 * math.pi)
            )
        return np.where(np.isfinite(dens), dens, 0.0)

    def _y(self, x: np.ndarray) -> np.ndarray:
        """``y = f^-1((z - gamma)/delta)`` of the heights ``x`` (mean 0, rms 1)."""
        mean, std = self.y_moments[:2]
        return SHIFTS[self.form] + mean + self.sign * np.asarray(x, float) * std

    def record(self) -> dict:
        """The fit as ``summary.json`` records it (``heights``)."""
        mean, std = self.y_moments[:2]
        return {
            "family": self.family,
            "gamma": self.gamma,
            "delta": self.delta,
            "sign": self.sign,
            "y_mean": mean,
            "y_std": std,
            "skewness": self.skewness,
            "kurtosis": self.kurtosis,
            "linear_fraction": self.spectral_factors["linear"],
            "slope_factor": self.spectral_factors["slope"],
        }


def check_heights(skewness: object = 0.0, kurtosis: object = 3.0) -> Johnson | None:
    """The translation of heights of ``skewness`` and ``kurtosis`` (None: Gaussian, ``(0, 3)``,
    no transform), or a ParameterError naming both: finite, ``|skewness| <= 3``, ``kurtosis <=
    12`` and ``kurtosis > sb_kurtosis_min(skewness)`` (``1 + skewness**2`` plus 0.055 to 0.23:
    every distribution has ``kurtosis >= 1 + skewness**2``, reached by SB only as ``delta ->
    0``, a two-point distribution; the fit stops at ``delta = DELTA_MIN``)."""
    allowed = (
        f"finite, |skewness| <= {SKEWNESS_MAX:g}, kurtosis <= {KURTOSIS_MAX:g} and "
        "kurtosis > 1 + skewness**2 + a margin of 0.055 (skewness 0) to 0.23 "
        "(skewness 3) (Johnson's family as fitted; Gaussian: 0, 3)"
    )
    name = "skewness, kurtosis"
    try:
        s, k = real(skewness, "skewness", allowed), real(kurtosis, "kurtosis", allowed)
    except ParameterError:
        raise ParameterError(name, allowed, (skewness, kurtosis)) from None
    if not (abs(s) <= SKEWNESS_MAX and k <= KURTOSIS_MAX):
        raise ParameterError(name, allowed, (skewness, kurtosis))
    if (s, k) == (0.0, 3.0):
        return None
    if not k > sb_kurtosis_min(s):
        raise ParameterError(
            name, f"{allowed}; here kurtosis > {sb_kurtosis_min(s):.6g}", (skewness, kurtosis)
        )
    return Johnson.fit(s, k)


def check_skewness(skewness: object, name: str = "skewness") -> float:
    """The heights' skewness as a float (a campaign axis), or a ParameterError naming ``name``:
    finite, ``|skewness| <= 3`` (with the kurtosis: :func:`check_heights`)."""
    return real(
        skewness,
        name,
        f"a number in [-{SKEWNESS_MAX:g}, {SKEWNESS_MAX:g}]",
        lambda v: abs(v) <= SKEWNESS_MAX,
    )


def check_kurtosis(kurtosis: object, name: str = "kurtosis") -> float:
    """The heights' kurtosis as a float (a campaign axis), or a ParameterError naming ``name``:
    finite, in ``(1, 12]`` (with the skewness: :func:`check_heights`)."""
    return real(
        kurtosis, name, f"a number in (1, {KURTOSIS_MAX:g}]", lambda v: 1 < v <= KURTOSIS_MAX
    )


def heights_params(marginal: Johnson | None) -> dict:
    """The heights' entries of a model's ``params`` (``summary.json``): ``skewness`` and
    ``kurtosis``, none for Gaussian heights (so their params are those of every run before)."""
    if marginal is None:
        return {}
    return {"skewness": marginal.skewness, "kurtosis": marginal.kurtosis}


_KERNEL_F = {"sinh": np.sinh, "tanh": np.tanh, "expm1": np.expm1, "logistic": expit}
_KERNEL_DF: dict[str, Callable[[np.ndarray], np.ndarray]] = {
    "sinh": np.cosh,
    "tanh": lambda u: 1 - np.tanh(u) ** 2,
    "expm1": np.exp,
    "logistic": lambda u: expit(u) * expit(-u),
}


def _forward(family: str, y: np.ndarray) -> np.ndarray:
    return {"SU": np.arcsinh, "SB": logit, "SL": np.log}[family](y)


def _forward_slope(family: str, y: np.ndarray) -> np.ndarray:
    if family == "SU":
        return 1 / np.sqrt(1 + y * y)
    return 1 / (y * (1 - y)) if family == "SB" else 1 / y


def _lognormal_omega(s: float) -> float:
    """``omega`` of the lognormal of skewness ``s > 0``: ``(omega + 2)**2 (omega - 1) = s**2``."""
    hi = 2.0
    while (hi + 2) ** 2 * (hi - 1) < s * s:
        hi *= 2
    return brentq(lambda w: (w + 2) ** 2 * (w - 1) - s * s, 1.0, hi, xtol=1e-15, rtol=1e-15)


def _lognormal_kurtosis(omega: float) -> float:
    return omega**4 + 2 * omega**3 + 3 * omega**2 - 3


def _su_moments(omega: float, big_omega: float) -> tuple[float, float, float, float]:
    """Johnson (1949)'s closed forms for ``y = sinh((z - gamma)/delta)``, ``omega =
    exp(1/delta**2)``, ``big_omega = gamma/delta``; ``omega - 1`` factored out exactly."""
    w, o, wm1 = omega, big_omega, math.expm1(math.log(omega))
    mean = -math.sqrt(w) * math.sinh(o)
    var = wm1 * (w * math.cosh(2 * o) + 1) / 2
    mu3 = -math.sqrt(w) * wm1**2 * (w * (w + 2) * math.sinh(3 * o) + 3 * math.sinh(o)) / 4
    mu4 = (
        wm1**2
        * (
            w**2 * (w**4 + 2 * w**3 + 3 * w**2 - 3) * math.cosh(4 * o)
            + 4 * w**2 * (w + 2) * math.cosh(2 * o)
            + 3 * (2 * w + 1)
        )
        / 8
    )
    return mean, math.sqrt(var), mu3 / var**1.5, mu4 / var**2


def _sb_moments(
    gamma: float, delta: float, form: str = "logistic"
) -> tuple[float, float, float, float]:
    """Moments of ``y = 1/(1 + exp(-(z - gamma)/delta))`` (``form`` ``tanh``: less 1/2) by
    the trapezoid rule over the normal (two passes: central moments without cancellation),
    nodes at most ``min(0.02, delta/20)`` apart (a power of 2 times 1000 of them): 20 per
    width of the logistic step (the rule is spectrally accurate for smooth integrands:
    tested against ``scipy.integrate.quad``)."""
    z, weight = _nodes(10 * 2 ** max(0, math.ceil(math.log2(0.4 / delta))))
    u = (z - gamma) / delta
    y = 0.5 * np.tanh(0.5 * u) if form == "tanh" else expit(u)
    mean = float(weight @ y)
    d = y - mean
    var, mu3, mu4 = (float(weight @ d**p) for p in (2, 3, 4))
    return mean, math.sqrt(var), mu3 / var**1.5, mu4 / var**2


@lru_cache(maxsize=64)
def _nodes(blocks: int) -> tuple[np.ndarray, np.ndarray]:
    """Trapezoid nodes over [-Z_RANGE, Z_RANGE], ``100 blocks + 1`` of them, and their
    normalised normal weights."""
    z = np.linspace(-Z_RANGE, Z_RANGE, 100 * blocks + 1)
    weight = np.exp(-0.5 * z * z)
    return z, weight / weight.sum()


def _moments(form: str, gamma: float, delta: float) -> tuple[float, float, float, float]:
    """Moments of ``y`` less its shift, ``y`` of the kernel's ``form``."""
    if form == "sinh":
        return _su_moments(math.exp(1 / delta**2), gamma / delta)
    if form in ("tanh", "logistic"):
        return _sb_moments(gamma, delta, form)
    w = math.exp(1 / delta**2)
    return (
        math.expm1(0.5 / delta**2),
        math.sqrt(w * (w - 1)),
        (w + 2) * math.sqrt(w - 1),
        _lognormal_kurtosis(w),
    )


def _grow(f, start: float) -> float:
    """The first of ``start, 2 start, 4 start...`` (up to 1e3) at which ``f`` is positive."""
    x = start
    while f(x) <= 0:
        x *= 2
        if x > 1e3:
            raise ArithmeticError("no bracket for a Johnson fit")
    return x


def _root(f, lo: float, hi: float) -> float:
    return brentq(f, lo, hi, xtol=1e-12, rtol=1e-12)


def _fit_su(s: float, k: float) -> tuple[float, float] | None:
    """SU's ``(gamma, delta)`` of skewness ``s >= 0`` (``gamma <= 0``) and kurtosis ``k``;
    None where it needs ``|gamma|/delta > SHIFT_MAX`` (lognormal to within ~exp(-SHIFT_MAX))."""

    def big_omega(w: float) -> float:  # -gamma/delta at which the skewness is s
        return 0.0 if s == 0 else _root(lambda o: _su_moments(w, -o)[2] - s, 0.0, SHIFT_MAX)

    def excess(log_wm1: float) -> float:
        w = 1 + math.exp(log_wm1)
        return _su_moments(w, -big_omega(w))[3] - k

    # from just above the lognormal line (where -gamma/delta -> inf) upwards
    lo = -20.0 if s == 0 else math.log(_lognormal_omega(s) - 1) + 1e-10
    if s and excess(lo) > 0:
        return None
    w = 1 + math.exp(_root(excess, lo, lo + _grow(lambda step: excess(lo + step), 0.25)))
    delta = 1 / math.sqrt(math.log(w))
    return -big_omega(w) * delta, delta


def _sb_gamma(s: float, delta: float) -> float:
    """SB's ``gamma >= 0`` at which the skewness is ``s >= 0`` for this ``delta``."""
    if s == 0:
        return 0.0
    return _root(lambda g: _sb_moments(g, delta)[2] - s, 0.0, SHIFT_MAX * delta)


def sb_kurtosis_min(skewness: float) -> float:
    """The smallest kurtosis of the fitted domain at this skewness: SB's at ``delta =
    DELTA_MIN`` (the family's bound ``1 + skewness**2`` is reached only as ``delta -> 0``)."""
    s = abs(float(skewness))
    return _sb_moments(_sb_gamma(s, DELTA_MIN), DELTA_MIN)[3]


def _fit_sb(s: float, k: float) -> tuple[float, float] | None:
    """SB's ``(gamma, delta)`` of skewness ``s >= 0`` (``gamma >= 0``) and kurtosis ``k``;
    None where it needs ``gamma/delta > SHIFT_MAX`` (lognormal to within ~exp(-SHIFT_MAX))."""

    def gamma_of(delta: float) -> float:
        return _sb_gamma(s, delta)

    def excess(log_delta: float) -> float:
        delta = math.exp(log_delta)
        return _sb_moments(gamma_of(delta), delta)[3] - k

    # from DELTA_MIN to just below the lognormal line (where gamma/delta -> inf)
    lo = math.log(DELTA_MIN)
    top = math.log(50.0) if s == 0 else -0.5 * math.log(math.log(_lognormal_omega(s))) - 1e-10
    if s and excess(top) < 0:
        return None
    delta = math.exp(_root(excess, lo, top))
    return gamma_of(delta), delta
