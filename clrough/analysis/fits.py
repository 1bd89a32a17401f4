"""Fits to a PSD of ``d0_tilde``: the tail exponent ``alpha*`` and the crossover ``kl*`` of the
paper's Eq. k-4 (plateau + ``k**-4``) under the zeroth-moment constraint."""

from __future__ import annotations

from typing import Literal

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import minimize_scalar

from ..errors import ParameterError


def _fit_range(k: np.ndarray, k_min: float, k_max: float | None) -> np.ndarray:
    k_max = 0.5 * k[-1] if k_max is None else k_max
    sel = (k >= k_min) & (k <= k_max) & (k > 0)
    if sel.sum() < 3:
        raise ParameterError("k_min, k_max", "a range holding >= 3 frequencies", (k_min, k_max))
    return sel


def fit_tail_exponent(
    k: ArrayLike, S: ArrayLike, k_min: float, k_max: float | None = None
) -> float:
    """Exponent ``alpha*`` of the PSD tail ``S ~ k**-alpha*`` by least squares in log-log.

    Parameters
    ----------
    k, S : arrays
        Wavenumbers (cycles per lambda0) and PSD (any sidedness).
    k_min : float
        Lower end of the fit, e.g. ``ks_tilde`` (the topographies' highest wavenumber).
    k_max : float, optional
        Upper end; default half the highest frequency (Nyquist). Aliasing of a ``k**-4``
        tail adds ``(k/(2 k_N - k))**4`` relative to the true level: 1.2% at ``k_N/2`` but 20%
        at ``0.8 k_N``, flattening the top of the range.

    Returns
    -------
    float
        ``-slope`` of ``log S`` against ``log k`` (unweighted least squares).
    """
    k, S = np.asarray(k, float), np.asarray(S, float)
    sel = _fit_range(k, k_min, k_max)
    slope = np.polyfit(np.log(k[sel]), np.log(S[sel]), 1)[0]
    return float(-slope)


def model_psd(k: ArrayLike, kl_star: float, S0_star: float) -> np.ndarray | float:
    """The paper's Eq. k-4: ``S0*`` below ``kl*``, ``S0* (kl*/k)**4`` above."""
    k = np.abs(np.asarray(k, dtype=float))
    return S0_star * np.where(k < kl_star, 1.0, (kl_star / np.maximum(k, kl_star)) ** 4)


def plateau_level(
    kl_star: float,
    sigma2: float,
    mean: float | None = None,
    variant: Literal["variance", "paper"] = "variance",
) -> float:
    """One-sided plateau ``2 S0*`` of the model tied to the signal's zeroth moment.

    ``"variance"``: two-sided zeroth moment ``(8/3) S0* kl* = sigma2`` -> one-sided level
    ``3 sigma2 / (4 kl*)``. ``"paper"``: the paper's literal ``(3/4) sqrt(sigma2 + mean**2)/kl*``,
    read as the one-sided level (the sidedness for which 3/4 is a zeroth-moment factor),
    although it ties the moment to an rms, not a mean square.
    """
    if variant == "variance":
        return 0.75 * sigma2 / kl_star
    if variant == "paper":
        if mean is None:
            raise ParameterError("mean", "given for variant 'paper'")
        return 0.75 * np.sqrt(sigma2 + mean**2) / kl_star
    raise ParameterError("variant", "'variance' or 'paper'", variant)


def fit_kl_star(
    k: ArrayLike,
    S: ArrayLike,
    sigma2: float,
    mean: float | None = None,
    variant: Literal["variance", "paper"] = "variance",
    k_max: float | None = None,
) -> tuple[float, float]:
    """Fit the crossover ``kl*`` of Eq. k-4 to a one-sided PSD under the zeroth-moment constraint.

    Minimises ``sum (log S - log model)**2`` over ``0 < k <= k_max`` (one parameter, bounded
    to the fitted range); the level follows from ``plateau_level``.

    Parameters
    ----------
    k, S : arrays
        Wavenumbers (cycles per lambda0) and one-sided PSD (as ``psd``).
    sigma2 : float
        Variance of ``d0_tilde - <d0_tilde>`` (Rq***2).
    mean : float, optional
        ``<d0_tilde>``, needed by ``variant="paper"``.
    variant : {"variance", "paper"}, optional
    k_max : float, optional
        Upper end of the fit; default half the Nyquist frequency (see ``fit_tail_exponent``).

    Returns
    -------
    kl_star, S0_star : float
        Crossover (cycles per lambda0) and one-sided plateau level.
    """
    k, S = np.asarray(k, float), np.asarray(S, float)
    sel = _fit_range(k, 0.0, k_max)
    kk, logS = k[sel], np.log(S[sel])

    def cost(log_kl: float) -> float:
        kl = np.exp(log_kl)
        return np.sum(
            (logS - np.log(model_psd(kk, kl, plateau_level(kl, sigma2, mean, variant)))) ** 2
        )

    res = minimize_scalar(
        cost, bounds=(np.log(kk[0]), np.log(kk[-1])), method="bounded", options={"xatol": 1e-10}
    )
    kl = float(np.exp(res.x))
    return kl, float(plateau_level(kl, sigma2, mean, variant))
