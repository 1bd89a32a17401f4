"""Given topographies (measured or any): reading, cutting, masks, levelling, resampling and
their spectral moments, for :mod:`clrough.measured`.

A :class:`Topography` (``core.py``) holds heights ``z[y, x]`` (clrough's order: x, the
sliding direction, is the second, contiguous axis) with its grid steps and length unit;
heights are in the same unit as lengths. Its grid (``grid.py``): the region used, the checks,
levelling, resampling, the high-pass at a wavenumber; its spectrum (``spectrum.py``): the
periodogram and the moments; its slopes (``slopes.py``): the moments from the heights and
their finite differences (no window); ``match.py``: whether one is a window of another.

Formats (:func:`read_topography`, by file suffix; one reader per format under ``readers/``):

- ``.npy``: a 2-D array ``z[y, x]``; its step is given (``dx``, and ``unit``);
- ``.npz``: ``heights`` (or ``z``) ``[y, x]``, and optionally ``dx``, ``dy``, ``unit``;
- ``.txt``, ``.csv``, ``.dat``, ``.asc``: a matrix of heights, one row of the file per y
  (``#`` comments; header lines ``# dx = 0.5``, ``# dy = 0.5``, ``# unit = um`` state the
  grid, else ``dx``/``unit`` are given);
- ``.xyz``: three columns x, y, z, one point per line, on a complete regular grid (the step
  is read from the coordinates; a missing point is undefined);
- anything else: SurfaceTopography's readers (``pip install clrough[topography]``), every
  format it reads (``.nc``, ``.x3p``, ``.sur``, ``.opd``, ``.di``, ``.ibw``, ...); its arrays
  are indexed ``[x, y]`` and are transposed here.

Undefined points (NaN, masked values, missing ``.xyz`` points) are never taken as heights:
the region used must hold none (:func:`check_defined`), else a ParameterError says how many
and where; cut them out with a region.
"""

from .core import STEP_RTOL, UNITS, Region, Topography, TopographySource, check_fits, to_unit
from .grid import (
    LEVELS,
    RESAMPLERS,
    ROUNDING_RMS,
    check_defined,
    check_rough,
    cut,
    level,
    high_pass,
    parse_region,
    resample,
)
from .match import window_correlation, window_correlation_at
from .readers import TEXT_SUFFIXES, as_topography, read_topography
from .slopes import gradient_moments
from .spectrum import M2_FRACTION, WINDOWS, moments_record, periodogram, spectral_moments

__all__ = [
    "LEVELS",
    "M2_FRACTION",
    "RESAMPLERS",
    "ROUNDING_RMS",
    "STEP_RTOL",
    "TEXT_SUFFIXES",
    "UNITS",
    "WINDOWS",
    "Region",
    "Topography",
    "TopographySource",
    "as_topography",
    "check_defined",
    "check_fits",
    "check_rough",
    "cut",
    "gradient_moments",
    "high_pass",
    "level",
    "moments_record",
    "parse_region",
    "periodogram",
    "read_topography",
    "resample",
    "spectral_moments",
    "to_unit",
    "window_correlation",
    "window_correlation_at",
]
