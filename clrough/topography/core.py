"""The :class:`Topography` value type, its units, and the checks every reader shares."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import ArrayLike

from ..errors import ParameterError
from ..io import size_text

Region = tuple[int, int, int, int]
"""``(x0, x1, y0, y1)``: grid points of a file, ends exclusive."""
TopographySource = object
"""A topography input: a path, an array ``z[y, x]``, a :class:`Topography` or a
SurfaceTopography topography."""
UNITS = {
    "m": 1.0,
    "mm": 1e-3,
    "um": 1e-6,
    "µm": 1e-6,
    "μm": 1e-6,
    "micron": 1e-6,
    "nm": 1e-9,
    "A": 1e-10,
    "Å": 1e-10,
    "pm": 1e-12,
}
"""Length units clrough converts between (metres per unit)."""
STEP_RTOL = 1e-9  # steps this close are the same step


@dataclass(frozen=True)
class Topography:
    """Heights ``z[y, x]`` on a regular grid.

    Parameters
    ----------
    heights : numpy.ndarray
        float64 ``(ny, nx)``, in ``unit``; NaN where undefined.
    dx, dy : float
        Grid steps along x (axis 1) and y (axis 0), ``unit``.
    unit : str
        Length unit of steps and heights (a key of :data:`UNITS`, or any name when both
        surfaces share it).
    source : str
        Where it came from (a path, or ``"array"``), for the summary.
    """

    heights: np.ndarray
    dx: float
    dy: float
    unit: str = "unit"
    source: str = "array"

    @property
    def shape(self) -> tuple[int, int]:
        """``(ny, nx)``."""
        return self.heights.shape

    def record(self) -> dict:
        """Shape, steps, unit and source, for ``summary.json``."""
        return {
            "source": self.source,
            "shape": list(self.shape),
            "dx": self.dx,
            "dy": self.dy,
            "unit": self.unit,
        }


def as_heights(heights: ArrayLike, name: str, source: str = "array") -> np.ndarray:
    """``heights`` as float64, or a ParameterError naming ``name``: a 2-D array of real
    numbers, at least 2 x 2."""
    heights = np.asarray(heights)
    real_numbers = np.issubdtype(heights.dtype, np.integer) or np.issubdtype(
        heights.dtype, np.floating
    )
    if heights.ndim != 2 or min(heights.shape) < 2 or not real_numbers:
        raise ParameterError(
            name,
            "a 2-D array of real heights z[y, x], at least 2 x 2",
            f"{source}: shape {heights.shape}, {heights.dtype}",
        )
    return heights.astype(np.float64)


def grid_steps(
    name: str, dx: float | None, dy: float | None, source: str = "array"
) -> tuple[float, float]:
    """``(dx, dy)`` (``dy`` default ``dx``), or a ParameterError naming ``name``: given,
    finite, > 0."""
    if dx is None:
        raise ParameterError(
            f"{name} grid step ({{dx}})", "given for a file or array that does not state it", source
        )
    dy = dx if dy is None else dy
    for label, step in (("dx", dx), ("dy", dy)):
        if not (isinstance(step, (int, float, np.number)) and math.isfinite(step) and step > 0):
            raise ParameterError(f"{name} {label}", "a finite step > 0", step)
    return float(dx), float(dy)


def check_fits(shape: tuple[int, ...], copies: int = 2) -> None:
    """ValueError unless ``copies`` float64 grids of ``shape`` fit in the memory budget
    (``clrough.plan.host_budget``): refused before they are allocated."""
    from ..plan import host_budget

    need, budget = 8 * copies * math.prod(shape), host_budget(None)
    if need > budget:
        raise ValueError(
            f"a grid that fits in memory: {' x '.join(map(str, shape))} points "
            f"need {size_text(need)}, {size_text(budget)} available"
        )


def to_unit(topography: Topography, unit: str, name: str) -> Topography:
    """``topography`` in length unit ``unit`` (steps and heights scaled)."""
    if topography.unit == unit:
        return topography
    if topography.unit not in UNITS or unit not in UNITS:
        raise ParameterError(
            f"{name} unit",
            f"the other surface's ({unit}), or both among {', '.join(UNITS)}",
            topography.unit,
        )
    f = UNITS[topography.unit] / UNITS[unit]
    return replace(
        topography,
        heights=topography.heights * f,
        dx=topography.dx * f,
        dy=topography.dy * f,
        unit=unit,
    )
