"""Bootstrap confidence intervals of the statistics over draws (each draw's statistic one
sample), with a fixed seed so that an analysis is deterministic."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike
from scipy import stats

CONFIDENCE = 0.95
N_RESAMPLES = 999
SEED = 0


def bootstrap_ci(
    per_draw: dict[str, ArrayLike],
    confidence: float = CONFIDENCE,
    n_resamples: int = N_RESAMPLES,
    seed: int = SEED,
) -> dict | None:
    """Percentile bootstrap intervals of the mean over draws of each per-draw statistic.

    Parameters
    ----------
    per_draw : dict of arrays (draws,)
        Each draw's statistic by name (``mean``, ``std``, ``skew`` of d0_tilde, Rq*).
    confidence : float
        Confidence level of the intervals.
    n_resamples : int
        Bootstrap resamples (``scipy.stats.bootstrap``, vectorised).
    seed : int
        Seed of the resampling (the same intervals for the same draws).

    Returns
    -------
    dict or None
        ``{"confidence", "n_resamples", "seed", "method": "percentile", name: {"low",
        "high"}}`` in the statistics' units; None for fewer than 2 draws.
    """
    names = list(per_draw)
    samples = np.asarray([per_draw[k] for k in names], dtype=np.float64)
    if samples.shape[1] < 2:
        return None
    result = stats.bootstrap(
        (samples,),
        np.mean,
        n_resamples=n_resamples,
        axis=-1,
        confidence_level=confidence,
        method="percentile",
        vectorized=True,
        rng=np.random.default_rng(seed),
    )
    low, high = result.confidence_interval
    return {
        "confidence": confidence,
        "n_resamples": n_resamples,
        "seed": seed,
        "method": "percentile",
        **{k: {"low": float(lo), "high": float(hi)} for k, lo, hi in zip(names, low, high)},
    }
