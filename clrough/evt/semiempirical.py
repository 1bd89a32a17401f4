"""Preumont's semi-empirical mean and standard deviation of the maximum (Eqs. preumont1-4)."""

from __future__ import annotations

import numpy as np

from ..errors import ParameterError
from .base import check_N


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
    N = check_N(N)
    kappa_u, kappa_alpha = preumont_kappas(delta)
    if min(kappa_u, kappa_alpha) * N <= 1:
        raise ParameterError(
            "N",
            f"> 1/min(kappa_u, kappa_alpha) = "
            f"{1 / max(min(kappa_u, kappa_alpha), 1e-300):.4g} "
            f"at delta={delta}",
            N,
        )
    s_alpha = np.sqrt(2.0 * np.log(kappa_alpha * N))
    mean = np.sqrt(2.0 * np.log(kappa_u * N)) + np.euler_gamma / s_alpha
    return float(mean), float(np.pi / np.sqrt(6.0) / s_alpha)
