"""Topography files, one reader per format (by file suffix), and any input as a
:class:`~clrough.topography.Topography`.

Each reader module (``npy``, ``npz``, ``text``, ``xyz``) has ``SUFFIXES`` and
``read(path) -> (heights z[y, x], grid it states)``; a file of any other suffix goes to
``surfacetopography``, whose ``read(path, name)`` gives the topography itself.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ...errors import ParameterError
from ..core import Topography, as_heights, grid_steps
from . import npy, npz, surfacetopography, text, xyz

READERS = {suffix: module for module in (npy, npz, text, xyz) for suffix in module.SUFFIXES}
"""The reader module of each suffix clrough reads itself (else SurfaceTopography's)."""
TEXT_SUFFIXES = text.SUFFIXES


def as_topography(
    obj: object,
    name: str,
    dx: float | None = None,
    dy: float | None = None,
    unit: str | None = None,
) -> Topography:
    """A :class:`Topography` of ``obj``: one already, a path (:func:`read_topography`), a
    SurfaceTopography topography (``heights()`` indexed ``[x, y]``, transposed here) or an
    array ``z[y, x]`` with its step ``dx`` (``dy`` default ``dx``) in ``unit``.

    ``name`` names the parameter in errors (``track``, ``slider``).
    """
    if isinstance(obj, Topography):
        return obj
    if isinstance(obj, (str, Path)):
        return read_topography(obj, name, dx, dy, unit)
    if hasattr(obj, "heights") and hasattr(obj, "physical_sizes"):
        source = str(getattr(obj, "info", {}).get("source", "SurfaceTopography object"))
        return surfacetopography.from_surface_topography(obj, name, source)
    masked = np.ma.asarray(obj)
    as_heights(masked.data, name)  # real numbers: complex heights are refused, not cut
    heights = as_heights(np.ma.filled(masked.astype(float), np.nan), name)
    return Topography(heights, *grid_steps(name, dx, dy), unit or "unit", "array")


def read_topography(
    path: str | Path,
    name: str,
    dx: float | None = None,
    dy: float | None = None,
    unit: str | None = None,
) -> Topography:
    """Read a topography file (formats: :mod:`clrough.topography`); ``dx``, ``dy``, ``unit``
    serve files that do not state their grid. A file that does not parse: ParameterError
    naming ``name``."""
    path = Path(path)
    if not path.is_file():
        raise ParameterError(name, "an existing topography file", str(path))
    suffix = path.suffix.lower()
    try:
        if suffix not in READERS:
            return surfacetopography.read(path, name)
        heights, meta = READERS[suffix].read(path)
    except ParameterError:
        raise
    except (OSError, ValueError, KeyError, EOFError) as exc:
        raise ParameterError(
            name, f"a readable {suffix or 'topography'} file ({exc})", str(path)
        ) from exc
    heights = as_heights(heights, name, str(path))
    meta = {"dx": dx, "dy": dy, "unit": unit, **{k: v for k, v in meta.items() if v is not None}}
    steps = grid_steps(name, meta["dx"], meta["dy"], str(path))
    return Topography(heights, *steps, meta["unit"] or "unit", str(path))
