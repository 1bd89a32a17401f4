"""Generation of the slider and track topographies on an OpenCL device.

A surface is named by ``(seed, draw, surface)`` with ``surface`` 0 for the slider and 1 for
the track, and comes as a :class:`Stream` of slabs of rows from the source that
:func:`make_source` picks for the model and the FFT backend (``clrough.fft``). One source
per module over the shared base (``base.py``: :class:`Source`, :class:`Stream`, the reused
:class:`Workspace`):

- :class:`BandSource` (``band.py``; band-limited backends: scipy, VkFFT): the spectrum kernel
  (``kernels/spectrum.cl``, :class:`SpectralSource` in ``spectral.py``) fills only the band
  ``|kx|, |ky| <= ks`` of the half spectrum, with the paper's amplitudes (Eq. A) and Philox
  phases; its columns are transformed along y once (complex64, ``ny x ~nx/12``: on the host
  for scipy, on the device for VkFFT), and each slab's rows along x straight into the slab's
  device array: the whole surface is never held, on the host or on the device;
- :class:`WholeSource` (``whole.py``; clFFT): the whole half spectrum is transformed once on
  the device, and the slabs are its rows;
- :class:`WhiteSource` (``white.py``; :class:`~clrough.model.WhiteNoise`): independent
  heights drawn slab by slab.

Each source states the memory its streams hold as a :class:`~clrough.memory.Footprint`, as
do the :class:`SlabBuffers` (``slabs.py``) that a run's slabs are written into. The numpy
twins (``reference.py``: :func:`spectrum_reference`, :func:`heights_reference`,
:func:`white_reference`, :func:`philox4x32`) recompute the same values for tests.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from ..fft import make_backend
from ..model import WhiteNoise
from .band import BandSource
from .base import SLIDER, TRACK, Key, Shape, Source, Stream, Workspace, split_seed
from .reference import heights_reference, philox4x32, spectrum_reference, white_reference
from .slabs import SlabBuffers
from .spectral import SpectralSource
from .whole import WholeSource
from .white import WhiteSource

if TYPE_CHECKING:
    from ..device import Device
    from ..model import SurfaceModel

__all__ = [
    "SLIDER",
    "TRACK",
    "BandSource",
    "Key",
    "Shape",
    "SlabBuffers",
    "Source",
    "SpectralSource",
    "Stream",
    "WhiteSource",
    "WholeSource",
    "Workspace",
    "heights_reference",
    "make_source",
    "philox4x32",
    "spectrum_reference",
    "split_seed",
    "white_reference",
]


def make_source(device: Device, model: SurfaceModel, fft: str | None = None) -> Source:
    """The source of ``model``'s topographies on ``device``.

    Parameters
    ----------
    device : clrough.device.Device
    model : clrough.model.SurfaceModel
    fft : str, optional
        FFT backend name (``scipy``, ``vkfft``, ``clfft``) of a :class:`~clrough.model.Model`;
        default per device type. White noise has no transform.
    """
    if isinstance(model, WhiteNoise):
        return WhiteSource(device, model)
    backend = make_backend(device, fft)
    return (BandSource if backend.band_limited else WholeSource)(device, model, backend)
