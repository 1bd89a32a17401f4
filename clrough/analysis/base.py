"""What the parts of the analysis share: the check of the traces ``d0`` and the summary of
per-draw values over draws."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ..errors import ParameterError


def check_d0(d0: ArrayLike) -> np.ndarray:
    """``d0`` as a float64 array ``(draws, positions)`` (one trace: one draw), or a
    ParameterError naming ``d0``: two axes, at least 8 positions."""
    d0 = np.asarray(d0, dtype=float)
    if d0.ndim == 1:
        d0 = d0[None, :]
    if d0.ndim != 2 or d0.shape[1] < 8:
        raise ParameterError(
            "d0", "an array (draws, positions) with >= 8 positions", getattr(d0, "shape", None)
        )
    return d0


def check_varies(block: np.ndarray, first: int) -> None:
    """ParameterError naming ``d0`` if a trace of ``block`` (draws ``first``, ...) is
    constant: it has no distribution, skewness or spectrum to compare with a theory."""
    flat = np.flatnonzero(block.min(axis=1) == block.max(axis=1))
    if flat.size:
        raise ParameterError(
            "d0",
            "a separation that varies along the track (draw "
            f"{first + flat[0]} is constant, d0 = {block[flat[0], 0]:g}: "
            "surfaces that never change the contact height)",
        )


def over_draws(values: ArrayLike) -> dict[str, float]:
    """``{"value": mean, "spread": standard deviation (ddof=1; 0 for one value)}`` of
    per-draw values."""
    values = np.asarray(values, dtype=float)
    spread = values.std(ddof=1) if values.size > 1 else 0.0
    return {"value": float(values.mean()), "spread": float(spread)}
