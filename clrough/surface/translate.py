"""Non-Gaussian heights: Johnson's translation (:class:`~clrough.model.johnson.Johnson`) of
each slab's Gaussian rows on the device (``translate`` of ``kernels/translate.cl``), in place.

The track's heights are ``T(g)``; the slider's, seen from the track, ``-T(-g)``: ``-g`` are
the slider's outward heights (today's slider field is the slider seen from the track), so
each body has the target skewness seen from outside it. The translation is pointwise, so
slabs, streaming and seeds give the same bits as the whole surface; a Gaussian model
(``marginal`` None) makes no translation at all.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..device import typed_kernel
from ..model.johnson import FORMS

if TYPE_CHECKING:
    import pyopencl.array as cl_array

    from ..device import Device
    from ..model.johnson import Johnson


class Translation:
    """The translation ``T`` of Gaussian heights on ``device``."""

    def __init__(self, device: Device, marginal: Johnson) -> None:
        self.device, self.marginal = device, marginal
        self._kernel = typed_kernel(device.program("translate"), "translate")
        self._coefficients: dict[tuple[float, float], tuple[np.float32, ...]] = {}

    def apply(self, rows: cl_array.Array, outward: float, Rq: float) -> cl_array.Array:
        """Translate the Gaussian ``rows`` (device float32, contiguous) of rms ``Rq`` (height
        units, > 0) in place: ``T(g)`` with ``outward = 1`` (the track), ``-T(-g)`` with
        ``outward = -1`` (the slider); returns ``rows``."""
        key = (outward, Rq)
        if key not in self._coefficients:
            self._coefficients[key] = tuple(
                np.float32(v) for v in self.marginal.coefficients(Rq, outward)
            )
        n = rows.size
        self._kernel(
            self.device.queue,
            ((n + 15) // 16,),
            None,
            rows.data,
            n,
            FORMS.index(self.marginal.form),
            *self._coefficients[key],
        )
        return rows
