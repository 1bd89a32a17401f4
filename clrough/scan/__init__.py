"""The separation at single-point contact, ``d0[u] = max_ij track[j, i+u] - slider[j, i]``.

Heights in any unit, float32; positions u = 0 ... track_nx - Ls (one grid step each). The
slider is ``(ny, Ls)``: the whole square slider, or a slab of its rows scanned against the
same rows of the track (:class:`SlabMax` combines slabs exactly).
The contact point of position u is the slider point (i, j) of the maximum; among ties, the
smallest j, then the smallest i (the first in the slider's row-major order). d0 = -0 is
returned as +0.

One strategy per module over the shared base (``base.py``); all are exact and give the same
d0 and contacts, bit for bit:

- ``brute`` (:class:`BruteScan`, ``kernels/scan.cl``): every one of the
  ``positions * Ls**2`` pairs;
- ``pruned`` (:class:`PrunedScan`, ``kernels/bounds.cl``, the default): upper bounds of
  slider tiles against the best exact pair so far; only tiles whose bound reaches it (ties
  kept) are evaluated exactly.

A slider free to tilt (``slider_dof = "tilt"``, :class:`TiltScan`, ``tilt.py``) rests on one
to three points instead: its load point's height, by a linear program per position bounded by
the pruned scan's tables.

:func:`scan_reference` is the plain numpy twin that every fast path is tested against.
"""

from __future__ import annotations

import numpy as np
import pyopencl.array as cl_array
from numpy.typing import ArrayLike

from ..device import Device
from ..errors import ParameterError
from ..scan_names import CENTRE, METHODS, SLIDER_DOFS
from .base import MAX_ABS_HEIGHT, Scan, ScanResult, Work, check_shapes
from .brute import BruteScan
from .pruned import PrunedScan, Tables, Tiling
from .reference import scan_reference
from .slabs import SlabMax, WholeSlab
from .tilt import TiltResult, TiltScan, tilt_reference

STRATEGIES: dict[str, type[Scan]] = {"pruned": PrunedScan, "brute": BruteScan}

__all__ = [
    "MAX_ABS_HEIGHT",
    "METHODS",
    "SLIDER_DOFS",
    "STRATEGIES",
    "BruteScan",
    "PrunedScan",
    "Scan",
    "ScanResult",
    "SlabMax",
    "Tables",
    "TiltResult",
    "TiltScan",
    "Tiling",
    "WholeSlab",
    "Work",
    "check_shapes",
    "make_scanner",
    "scan",
    "scan_reference",
    "tilt_reference",
]


def make_scanner(
    device: Device, method: str = "pruned", slider_dof: str = "fixed", **options
) -> Scan:
    """The scan strategy on ``device``: ``method`` (one of :data:`METHODS`) for the fixed
    slider, :class:`TiltScan` for ``slider_dof = "tilt"`` (its fixed d0 by the pruned scan);
    ``options`` go to the class (``pruned``: a :class:`Tiling` or its fields; ``tilt``:
    ``load_point``, which the fixed slider refuses)."""
    if method not in STRATEGIES:
        raise ParameterError("scan", f"one of {', '.join(METHODS)}", method)
    if slider_dof not in SLIDER_DOFS:
        raise ParameterError("slider_dof", f"one of {', '.join(SLIDER_DOFS)}", slider_dof)
    load_point = options.pop("load_point", CENTRE)
    if slider_dof != "tilt" and not np.array_equal(load_point, CENTRE):  # never ignored
        raise ParameterError("load_point", "given only with slider_dof 'tilt'", load_point)
    if slider_dof == "tilt":
        options["load_point"] = load_point
        if method != "pruned":
            raise ParameterError(
                "scan", "pruned with {slider_dof} tilt (its tables bound the tilted search)", method
            )
        return TiltScan(device, **options)
    return STRATEGIES[method](device, **options)


def scan(
    track: ArrayLike,
    slider: ArrayLike,
    method: str = "pruned",
    device: Device | None = None,
    contacts: bool = False,
) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
    """d0 of host arrays ``track`` (ny, nx) and ``slider`` (ny, Ls) on an OpenCL device.

    ``device`` is a :class:`~clrough.device.Device` (default: ``Device()``). With
    ``contacts=True`` returns ``(d0, contacts)``, contacts int32 ``(positions, 2)`` = (i, j).
    """
    device = Device() if device is None else device
    put = [
        cl_array.to_device(device.queue, np.ascontiguousarray(a, dtype=np.float32))
        for a in (track, slider)
    ]
    result = make_scanner(device, method)(*put)
    return (result.d0, result.contacts) if contacts else result.d0
