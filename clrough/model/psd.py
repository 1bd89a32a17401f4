"""The paper's radial PSD and its closed-form moments.

Wavenumbers in cycles per unit length, ``k = 1/wavelength``; radial moments
``M_i = 2*pi * int k**(i+1) S(k) dk``; ``Rq = sqrt(M0)``, ``lambda0 = sqrt(M0/M2)/2``,
``delta_z = sqrt(1 - M1**2/(M0*M2))`` (``clrough.spectral``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ..errors import ParameterError
from ..spectral import bandwidth, central_wavelength


def _power_integral(a: float, b: float, p: float) -> float:
    """``int_a^b k**(p-1) dk`` for any real p, stable near and at p = 0 (the log case)."""
    log_ratio = np.log(b / a)
    x = p * log_ratio
    phi = 1.0 if x == 0 else np.expm1(x) / x
    return a**p * log_ratio * phi


@dataclass(frozen=True)
class PSD:
    """Radial isotropic PSD: ``S0`` on [kL, kl), ``S0*(kl/k)**alpha`` on [kl, ks], 0 elsewhere.

    Parameters
    ----------
    S0 : float
        Plateau level, length**4 (height**2 * length**2).
    kL, kl, ks : float
        Lowest, roll-off and highest wavenumbers, cycles per length, ``0 <= kL < kl <= ks``.
    alpha : float
        Slope of the self-affine part, ``alpha > 2`` (Hurst exponent ``alpha/2 - 1``).
    """

    S0: float
    kL: float
    kl: float
    ks: float
    alpha: float

    def __post_init__(self) -> None:
        # plain comparisons: a campaign's loader builds hundreds of thousands of these
        if not (self.alpha > 2 and math.isfinite(self.alpha)):
            raise ParameterError("alpha", "a finite number > 2", self.alpha)
        if not (self.S0 > 0 and math.isfinite(self.S0)):
            raise ParameterError("S0", "a finite number > 0", self.S0)
        if not (self.ks > 0 and math.isfinite(self.ks)):
            raise ParameterError("ks", "a finite number > 0", self.ks)
        if not 0 < self.kl <= self.ks:
            raise ParameterError("kl", f"in (0, ks={self.ks}]", self.kl)
        if not 0 <= self.kL < self.kl:
            raise ParameterError(
                "kL",
                f"in [0, kl={self.kl:.6g}) so the PSD has a plateau (a larger slider)",
                self.kL,
            )

    def __call__(self, k: ArrayLike) -> np.ndarray:
        """S(k) for radial wavenumbers k (cycles per length), length**4."""
        k = np.asarray(k, dtype=float)
        return np.where((k >= self.kL) & (k <= self.ks), self.level(k), 0.0)

    def level(self, k: ArrayLike) -> np.ndarray:
        """S(k) without the band limits: ``S0`` below ``kl``, ``S0 (kl/k)**alpha`` above."""
        k = np.asarray(k, dtype=float)
        with np.errstate(divide="ignore"):
            return np.where(k < self.kl, self.S0, self.S0 * (self.kl / k) ** self.alpha)

    def moment(self, i: int) -> float:
        """Radial moment ``M_i = 2*pi int k**(i+1) S(k) dk`` in closed form.

        The power-law integral is written as ``kl**p ln(ks/kl) expm1(x)/x`` with
        ``p = i + 2 - alpha``, ``x = p ln(ks/kl)``: it reduces exactly to the paper's
        logarithmic cases (alpha = 3 for M1, alpha = 4 for M2) and stays accurate near them.
        """
        n = i + 2
        plateau = (self.kl**n - self.kL**n) / n
        try:
            tail = self.kl**self.alpha * _power_integral(self.kl, self.ks, n - self.alpha)
        except OverflowError:  # kl**alpha or kl**(n - alpha) alone past float64; not kl**n
            tail = self.kl**n * _power_integral(1.0, self.ks / self.kl, n - self.alpha)
        return 2 * np.pi * self.S0 * (plateau + tail)

    @property
    def M0(self) -> float:
        """Zeroth moment, height**2."""
        return self.moment(0)

    @property
    def M1(self) -> float:
        """First moment, height**2 per length."""
        return self.moment(1)

    @property
    def M2(self) -> float:
        """Second moment, height**2 per length**2."""
        return self.moment(2)

    @property
    def Rq(self) -> float:
        """rms height, height units."""
        return np.sqrt(self.M0)

    @property
    def lambda0(self) -> float:
        """Central wavelength ``sqrt(M0/M2)/2`` (:func:`clrough.spectral.central_wavelength`),
        length units."""
        return central_wavelength(self.M0, self.M2)

    @property
    def delta_z(self) -> float:
        """Spectral bandwidth ``sqrt(1 - M1**2/(M0 M2))`` (:func:`clrough.spectral.bandwidth`),
        in [0, 1]."""
        return bandwidth(self.M0, self.M1, self.M2)

    @property
    def b(self) -> float:
        """``kl/ks``, in (0, 1]."""
        return self.kl / self.ks

    @property
    def H(self) -> float:
        """Hurst exponent ``alpha/2 - 1``."""
        return self.alpha / 2 - 1
