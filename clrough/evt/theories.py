"""Every theory's mean, standard deviation and skewness of ``d0_tilde`` for one case."""

from __future__ import annotations

import numpy as np

from ..errors import ParameterError, real
from .euler import EulerCharacteristic
from .gumbel import GUMBEL_SKEWNESS, gumbel_limit
from .maxgauss import MaxGaussian, N_from_L
from .semiempirical import preumont

L_TILDE_MAX = 1e150  # N = (4/pi) L_tilde**2 stays a float64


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
