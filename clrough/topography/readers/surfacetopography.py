"""Any other format: SurfaceTopography's readers (``pip install clrough[topography]``),
every format it reads (``.nc``, ``.x3p``, ``.sur``, ``.opd``, ``.di``, ``.ibw``, ...); its
arrays are indexed ``[x, y]`` and are transposed here."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ...errors import ParameterError
from ..core import Topography, as_heights
from .text import SUFFIXES as TEXT_SUFFIXES


def read(path: Path, name: str) -> Topography:
    """The topography of ``path`` as SurfaceTopography reads it (a ParameterError naming
    ``name`` if it is not installed or cannot read the file)."""
    try:
        from SurfaceTopography import read_topography as st_read
    except ImportError as exc:
        raise ParameterError(
            name,
            f"a .npy, .npz, {', '.join(TEXT_SUFFIXES)} or .xyz file; "
            "other formats need SurfaceTopography (pip install "
            "clrough[topography])",
            str(path),
        ) from exc
    try:
        topography = st_read(str(path))
    except Exception as exc:  # SurfaceTopography raises many types for an unreadable file
        first = next((line.strip() for line in str(exc).splitlines() if line.strip()), "")
        raise ParameterError(
            name,
            f"a file SurfaceTopography can read ({type(exc).__name__}: {first[:200]})",
            str(path),
        ) from exc
    return from_surface_topography(topography, name, str(path))


def from_surface_topography(topography: object, name: str, source: str) -> Topography:
    """A SurfaceTopography topography (``heights()`` indexed ``[x, y]``) as a
    :class:`Topography` ``z[y, x]``; ``source`` names it in the summary."""
    if getattr(topography, "dim", 2) != 2:
        raise ParameterError(name, "a 2-D topography (this is a line scan)", source)
    heights = np.ma.filled(np.ma.asarray(topography.heights(), dtype=float), np.nan).T
    dx, dy = (float(s) for s in topography.pixel_size)
    unit = topography.unit or "unit"
    return Topography(as_heights(heights, name, source), dx, dy, str(unit), source)
