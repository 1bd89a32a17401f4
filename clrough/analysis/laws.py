"""The paper's empirical laws of the spectra of ``d0_tilde``: ``kl*`` (Eq. f1), ``delta*``
(Eq. deltatilde) and ``lambda0*`` (Eq. lambdatilde)."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike


def f1(b: ArrayLike, L_tilde: ArrayLike) -> np.ndarray | float:
    """Paper's Eq. f1: ``kl* ~ (5.18e-5 / b**1.54 + 0.0584) L_tilde**0.0892`` (cycles/lambda0)."""
    return (5.18e-5 / np.asarray(b, float) ** 1.54 + 0.0584) * np.asarray(L_tilde, float) ** 0.0892


def delta_star_law(delta_z: ArrayLike) -> np.ndarray | float:
    """Paper's Eq. deltatilde: ``delta* ~ 0.38 delta_z**2 + 0.58``."""
    return 0.38 * np.asarray(delta_z, float) ** 2 + 0.58


def f2(delta_z: ArrayLike, L_tilde: ArrayLike) -> np.ndarray | float:
    """Paper's Eq. lambdatilde: ``lambda0* ~ -0.178 delta_z + 1.50 / L_tilde**0.0685`` (lambda0)."""
    return -0.178 * np.asarray(delta_z, float) + 1.50 / np.asarray(L_tilde, float) ** 0.0685


def empirical_laws(
    b: float | None, L_tilde: float | None, delta_z: float | None
) -> dict[str, float]:
    """The laws that the given parameters allow: ``kl_star_f1`` (:func:`f1`, with ``b`` and
    ``L_tilde``), ``delta_star`` (:func:`delta_star_law`, with ``delta_z``) and
    ``lambda0_star_f2`` (:func:`f2`, with ``delta_z`` and ``L_tilde``)."""
    out = {}
    if b is not None and L_tilde is not None:
        out["kl_star_f1"] = float(f1(b, L_tilde))
    if delta_z is not None:
        out["delta_star"] = float(delta_star_law(delta_z))
        if L_tilde is not None:
            out["lambda0_star_f2"] = float(f2(delta_z, L_tilde))
    return out
