"""Uncorrelated heights (:class:`WhiteNoise`), the extreme-value limit of the problem."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError
from .grid import MAX_LS, TRACK_FACTOR, Grid
from .johnson import Johnson, heights_params

MIN_WHITE_LS = 16
"""Smallest white-noise slider side: its 4 Ls + 1 = 65 positions give the analysis's PSD
tail fit (from ks_tilde = 1/12 to half the Nyquist) at least 3 Welch frequencies."""


@dataclass(frozen=True)
class WhiteNoise:
    """Uncorrelated heights: each grid point an independent standard Gaussian (Rq = 1).

    The extreme-value limit of the problem: d0 then follows EVT exactly with N = Ls**2.
    ``Ls`` is the slider side in points; the grid step is 1, the unit of length, and so is
    ``lambda0`` (positions ``u_tilde`` count grid steps). ``delta_z`` is None: no spectrum.
    ``marginal``: Johnson's translation of each height (None: Gaussian; build it with
    :func:`~clrough.model.johnson.check_heights`), which leaves the heights independent.
    """

    Ls: int
    track_factor: int = TRACK_FACTOR
    marginal: Johnson | None = None

    Rq = 1.0
    rq_star = float(np.sqrt(2.0))
    lambda0 = 1.0
    delta_z = None
    size_name = "Ls"

    def __post_init__(self) -> None:
        if not (
            isinstance(self.Ls, (int, np.integer))
            and not isinstance(self.Ls, bool)
            and MIN_WHITE_LS <= self.Ls <= MAX_LS
        ):
            raise ParameterError("Ls", f"an integer in [{MIN_WHITE_LS}, {MAX_LS}]", self.Ls)

    @property
    def grid(self) -> Grid:
        """``Ls`` points per side, ``dx = 1``."""
        return Grid(Ls=int(self.Ls), dx=1.0, track_factor=self.track_factor)

    @property
    def N(self) -> float:
        """``Ls**2``: every height of the slider is independent."""
        return float(self.Ls) ** 2

    def params(self, draws: int, seed: int) -> dict:
        """The ``params`` of ``summary.json``: the slider side, seed and draws (and the
        heights' ``skewness`` and ``kurtosis`` when they are not Gaussian)."""
        return {
            "model": "white",
            "Ls": int(self.Ls),
            "track_factor": self.track_factor,
            "seed": seed,
            "draws": draws,
            **heights_params(self.marginal),
        }

    def grid_record(self) -> dict:
        """The grid as recorded in ``summary.json`` (lengths in grid steps)."""
        grid = self.grid
        return {
            "slider_shape": list(grid.slider_shape),
            "track_shape": list(grid.track_shape),
            "positions": grid.positions,
            "dx": 1.0,
            "dU": 1.0,
            "L": float(grid.Ls),
            "ks_tilde": 1 / 12,
            "rule": "white noise: Ls given, dx = 1",
        }
