r"""The grid's bias of ``d0_tilde``: how far a maximum over grid points falls short of the
continuous maximum, from the ``dx**2`` law (derived in ``docs/conventions.md``, "The grid's
bias").

Near a high maximum of the composite ``f = z_track(x + u, y) - z_slider(x, y)`` at the level
``y`` (units of ``Rq* = sqrt(2) Rq``, the standard deviation of ``f``), the expected Hessian
of ``f/Rq*`` is ``-y`` times the covariance of its gradient, whose trace is
``lambda2 = (2 pi)**2 2 M2 / (2 M0) = pi**2 / lambda0**2`` (both surfaces' ``M2``; cycles
convention, ``lambda0 = sqrt(M0/M2)/2``). The grid point nearest the maximum is off by
``(dx, dy)`` uniform in a cell, ``E[dx**2] = dx**2/12`` per axis, so the shortfall is about
``y (lambda2 / 2) dx**2 / 12 = y pi**2 dU**2 / 24`` with ``dU = dx/lambda0``.
"""

from __future__ import annotations

import math


def grid_bias(mean: float, dU: float) -> dict[str, float]:
    """The estimated bias of a grid maximum, ``<d0_tilde>_grid - <d0_tilde>_continuum``.

    Parameters
    ----------
    mean : float
        The measured ``<d0_tilde>`` (units of Rq*), taken as the level ``y`` of the maxima.
    dU : float
        The grid step ``dx/lambda0`` (lambda0).

    Returns
    -------
    dict
        ``mean_bias`` (Rq*, negative: the grid's maximum falls short), ``relative``
        (``mean_bias / mean``), ``dU`` and ``law`` (the formula in words).
    """
    shortfall = mean * math.pi**2 * dU**2 / 24
    return {
        "mean_bias": -shortfall,
        "relative": -(math.pi**2) * dU**2 / 24,
        "dU": dU,
        "law": "-<d0~> pi^2 dU^2 / 24 (nearest grid point to a maximum of Hessian "
        "-y lambda2, lambda2 = pi^2/lambda0^2)",
    }
