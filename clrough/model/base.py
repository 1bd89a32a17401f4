"""What a run needs of a model of both surfaces: the :class:`SurfaceModel` protocol, which
:class:`~clrough.model.Model` and :class:`~clrough.model.WhiteNoise` satisfy."""

from __future__ import annotations

from typing import Protocol

from .grid import Grid
from .johnson import Johnson


class SurfaceModel(Protocol):
    """What a run needs of a model of both surfaces (slider and track, independent draws).

    ``Rq`` (height units) and ``lambda0`` (length units) make the outputs dimensionless:
    ``d0_tilde = d0/(sqrt(2) Rq)``, ``u_tilde = u/lambda0``.
    """

    @property
    def grid(self) -> Grid:
        """The slider's and the track's grid."""

    @property
    def size_name(self) -> str:
        """The parameter that sets the grid's size, as a refusal names it (``L_tilde``, ``Ls``)."""

    @property
    def N(self) -> float:
        """The number of independent heights of the EVT, ``g(Y) = N p(Y) P(Y)**(N - 1)``."""

    @property
    def Rq(self) -> float:
        """rms height, height units."""

    @property
    def rq_star(self) -> float:
        """The unit of d0, height units (``sqrt(2) Rq`` for two surfaces of one model)."""

    @property
    def lambda0(self) -> float:
        """Central wavelength, length units."""

    @property
    def marginal(self) -> Johnson | None:
        """The heights' translation from the Gaussian's (None: Gaussian heights)."""

    @property
    def delta_z(self) -> float | None:
        """Spectral bandwidth, in [0, 1]; None without a spectrum."""

    def params(self, draws: int, seed: int) -> dict:
        """The ``params`` that a run of ``draws`` draws of ``seed`` records in ``summary.json``."""

    def grid_record(self) -> dict:
        """The grid as recorded in ``summary.json``."""
