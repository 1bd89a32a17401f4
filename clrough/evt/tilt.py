"""The tilted slider (``clrough.scan.tilt``) in the extreme-value limit.

Normalised by the Gumbel constants (``gumbel_normalisation``), the top of N iid Gaussians is
a Poisson process of intensity ``exp(-x) dx`` (its k-th point is ``-log(E_1 + ... + E_k)``,
``E_i`` standard exponential), at independent uniform places on the square slider. A slider
loaded at its centre rests at ``Y``, the upper concave envelope of those points at the
centre: ``Y = M_1 - G`` with ``M_1`` the highest. The law of ``Y`` does not depend on N;
:func:`poisson_tilt_sample` draws it. Its moments (40000 draws of the top 40 points, seed 0;
standard errors 0.003, 0.003, ~0.03) are ``TILT_GAP``, ``TILT_STD`` and ``TILT_SKEW``
(``docs/tilt.md``).
"""

from __future__ import annotations

import numpy as np

from .base import as_generator
from .maxgauss import MaxGaussian
from .order import OrderStatistic

TILT_GAP = 0.912  # E[M_1 - Y], in units of the limit's scale a_N (gumbel_normalisation)
TILT_STD = 0.872  # std of Y, same units
TILT_SKEW = 0.98  # skewness of Y


def poisson_tilt_sample(
    n: int, top: int = 40, random_state: int | np.random.Generator | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """``n`` draws of ``(M_1, Y)`` of the Poisson limit (module docstring; heights
    ``(x - b_N)/a_N``): the highest of ``top`` points and the centre-loaded slider's rest
    height, each solved as the dense linear program (scipy's HiGHS)."""
    from scipy.optimize import linprog

    rng = as_generator(random_state)
    highest, rest = np.empty(n), np.empty(n)
    for m in range(n):
        x = -np.log(np.cumsum(rng.standard_exponential(top)))
        place = rng.random((top, 2)) - 0.5  # the load point at the origin
        res = linprog(
            [1.0, 0.0, 0.0],
            A_ub=-np.column_stack([np.ones(top), place]),
            b_ub=-x,
            bounds=[(None, None)] * 3,
            method="highs",
        )
        highest[m], rest[m] = x[0], res.x[0]
    return highest, rest


def tilt_prediction(N: float, offset: float = 0.0) -> dict[str, float]:
    """Mean, std and skewness of the centre-loaded tilted slider's rest height (Rq*): the
    maximum's law (:class:`MaxGaussian`, ``offset`` as there) lowered by ``TILT_GAP`` times
    the scale ``E[M_1] - E[M_2]`` of the top two of N (:class:`OrderStatistic`; it tends to
    the limit's a_N), with the std and skewness of the limit's Y on that scale."""
    scale = OrderStatistic(N, 1).mean() - OrderStatistic(N, 2).mean()
    return {
        "mean": float(MaxGaussian(N, offset).mean() - TILT_GAP * scale),
        "std": float(TILT_STD * scale),
        "skew": TILT_SKEW,
    }
