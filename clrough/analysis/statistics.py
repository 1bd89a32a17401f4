"""Moments of ``d0_tilde`` per draw and over draws, its pooled pdf, and the tilted slider's
supports and its record in ``summary.json``."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike
from scipy import stats

from ..memory import MOMENTS_BLOCK_VALUES
from .base import check_d0, check_varies, over_draws


def moments(d0: ArrayLike) -> dict:
    """Mean, standard deviation and skewness of ``d0_tilde``, per draw and over draws.

    Parameters
    ----------
    d0 : array (draws, positions)
        Dimensionless separation (units of Rq*).

    Returns
    -------
    dict
        ``{"per_draw": {"mean", "std", "skew"}: lists, "mean"|"std"|"skew": {"value",
        "spread"}}``: per-draw population statistics (``std`` with ``ddof=0``, skewness
        ``scipy.stats.skew(bias=True)`` = ``m3/m2**1.5``); ``value`` is their mean over draws,
        ``spread`` their standard deviation over draws (``ddof=1``; 0 for a single draw).
    """
    d0 = np.asarray(d0)
    check_d0(d0[:1] if d0.ndim == 2 else d0)
    d0 = d0[None, :] if d0.ndim == 1 else d0
    # blocks of draws in float64: the working memory stays ~MOMENTS_BLOCK_VALUES values
    # whatever the draws (each draw's statistics are its own row's: the same numbers)
    rows = max(1, MOMENTS_BLOCK_VALUES // d0.shape[1])
    parts = {"mean": [], "std": [], "skew": []}
    for i in range(0, max(len(d0), 1), rows):
        block = check_d0(d0[i : i + rows])  # float64, one block at a time
        parts["mean"].append(block.mean(axis=1))
        parts["std"].append(block.std(axis=1))
        check_varies(block, i)
        parts["skew"].append(stats.skew(block, axis=1))
    per = {k: np.concatenate(v) for k, v in parts.items()}
    out = {"per_draw": {k: v.tolist() for k, v in per.items()}}
    out.update({k: over_draws(v) for k, v in per.items()})
    return out


def pooled_pdf(
    d0: ArrayLike, bins: int | ArrayLike = 60
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Histogram density of all draws pooled, with Poisson counting errors.

    Parameters
    ----------
    d0 : array (draws, positions)
        Units of Rq*.
    bins : int or sequence, optional
        As ``numpy.histogram``.

    Returns
    -------
    centres, density, error : arrays
        Bin centres (Rq*), density ``count/(n width)`` and its error ``sqrt(count)/(n width)``
        (1/Rq*).
    """
    x = check_d0(d0).ravel()
    count, edges = np.histogram(x, bins=bins)
    norm = x.size * np.diff(edges)
    return 0.5 * (edges[1:] + edges[:-1]), count / norm, np.sqrt(count) / norm


RMS_SLOPE = np.pi / 2
"""rms slope of one topography along an axis, Rq*/lambda0: pi sqrt(2 M2) over
Rq*/lambda0 = 2 sqrt(2 M2) (``lambda0 = sqrt(M0/M2)/2``, ``Rq* = sqrt(2 M0)``)."""


def support_fractions(support_count: ArrayLike) -> dict[str, float]:
    """The fraction of positions that rest on 1, 2 and 3 points, keyed ``"1"``, ``"2"``,
    ``"3"``, of the support counts of a tilted slider."""
    counts = np.bincount(np.asarray(support_count).ravel(), minlength=4)[1:4]
    return {str(n): float(c / counts.sum()) for n, c in zip((1, 2, 3), counts)}


def tilt_summary(tilt: dict[str, np.ndarray], rq_star_over_lambda0: float) -> dict:
    """The ``tilt`` record of ``summary.json``: d_tilt_tilde's moments (:func:`moments`), the
    fractions of positions resting on 1, 2 and 3 points, the angles' standard deviation per
    axis (Rq*/lambda0) and over the topographies' rms slope per axis (``RMS_SLOPE``), the
    largest angle over it, the factor that makes the angles radians and the largest (rad)."""
    stats = moments(tilt["d_tilt"])
    angles = np.asarray(tilt["tilt_angles"], dtype=float)
    return {
        **{k: stats[k] for k in ("mean", "std", "skew")},
        "support_fractions": support_fractions(tilt["support_count"]),
        "angle_std": [float(a) for a in angles.reshape(-1, 2).std(axis=0)],
        "angle_std_over_rms_slope": [
            float(a) / RMS_SLOPE for a in angles.reshape(-1, 2).std(axis=0)
        ],
        "max_angle_over_rms_slope": float(np.abs(angles).max() / RMS_SLOPE),
        "rq_star_over_lambda0": float(rq_star_over_lambda0),
        "max_angle_rad": float(np.abs(angles).max() * rq_star_over_lambda0),
    }
