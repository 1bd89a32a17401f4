"""The models of the topographies, the PSD's closed-form moments, and the simulation grid.

Conventions (see ``docs/conventions.md``): wavenumbers in cycles per unit length,
``k = 1/wavelength``; radial moments ``M_i = 2*pi * int k**(i+1) S(k) dk``;
``Rq = sqrt(M0)``, ``lambda0 = sqrt(M0/M2)/2``, ``delta_z = sqrt(1 - M1**2/(M0*M2))``.
The PSD is zero below ``kL`` (default ``1/L``) and above ``ks``. The grid (:meth:`Model.grid`):
``Ls`` is the smallest FFT-friendly count (prime factors <= ``FFT_SMOOTH_BOUND``) at or above
``L/dx_max`` with ``dx_max = 1/(P*ks)`` (``P = points_per_wavelength``, default 12), and
``dx = L/Ls``: the slider is exactly ``L`` wide, so its fundamental ``1/L`` is ``kL`` itself.

Two models of both surfaces satisfy :class:`SurfaceModel` (``base.py``): :class:`Model`
(``psd_model.py``; Gaussian topographies of a PSD, the paper's) and :class:`WhiteNoise`
(``white.py``; independent heights, the extreme-value limit). Beside them, one module per job:

``psd.py``
    :class:`PSD`, the paper's radial PSD, and its moments in closed form.
``grid.py``
    The grid rule (``GRID_RULE``, :func:`smooth_ceil`), :class:`Grid` (the slider's and the
    track's sizes) and :class:`LatticeBand` (the band's modes on a surface's lattice).
``johnson.py``
    Non-Gaussian heights: :class:`Johnson`, the translation of the Gaussian field fitted to a
    skewness and kurtosis, and :func:`check_heights`, its domain.
``domain.py``
    The dimensionless case's domain: :func:`check_alpha`, :func:`check_b`,
    :func:`check_L_tilde`, :func:`check_kL_factor`, :func:`check_points_per_wavelength`,
    :func:`check_R_tilde`, :func:`check_slider_rq`.
``axes.py``
    A case's axes beyond (alpha, b, L_tilde) that a campaign may sweep (:data:`CASE_AXES`,
    :func:`register_axis`): R_tilde and the slider's statistics.
"""

from .axes import CASE_AXES, CaseAxis, extra_values, model_options, register_axis
from .base import SurfaceModel
from .domain import (
    ALPHA_MAX,
    B_MIN,
    POINTS_PER_WAVELENGTH_RANGE,
    check_alpha,
    check_b,
    check_kL_factor,
    check_L_tilde,
    check_points_per_wavelength,
    check_R_tilde,
    check_slider_rq,
)
from .johnson import Johnson, check_heights
from .grid import (
    FFT_SMOOTH_BOUND,
    GRID_RULE,
    MAX_LS,
    POINTS_PER_SHORTEST_WAVELENGTH,
    TRACK_FACTOR,
    Grid,
    LatticeBand,
    grid_rule,
    smooth_ceil,
)
from .psd import PSD
from .psd_model import Model
from .white import MIN_WHITE_LS, WhiteNoise

__all__ = [
    "ALPHA_MAX",
    "B_MIN",
    "CASE_AXES",
    "CaseAxis",
    "check_R_tilde",
    "check_slider_rq",
    "extra_values",
    "model_options",
    "register_axis",
    "FFT_SMOOTH_BOUND",
    "GRID_RULE",
    "MAX_LS",
    "MIN_WHITE_LS",
    "POINTS_PER_SHORTEST_WAVELENGTH",
    "POINTS_PER_WAVELENGTH_RANGE",
    "PSD",
    "TRACK_FACTOR",
    "Grid",
    "Johnson",
    "LatticeBand",
    "Model",
    "SurfaceModel",
    "WhiteNoise",
    "check_L_tilde",
    "check_alpha",
    "check_b",
    "check_heights",
    "check_kL_factor",
    "check_points_per_wavelength",
    "grid_rule",
    "smooth_ceil",
]
