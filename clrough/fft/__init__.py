"""Inverse real 2-D FFT backends behind one small interface.

A backend is built for a :class:`clrough.device.Device` and has ``name`` (``"scipy"``,
``"vkfft"`` or ``"clfft"``) and ``band_limited``, which says which of two forms it takes:

- band-limited (scipy on the host, VkFFT on the device; ``on_device`` says which):
  ``along_y(columns)``, the inverse FFT along y of the kept spectrum columns (complex64,
  ``(ny, ncols)``, the missing columns are zero; a host array or a device array), then
  ``rows(columns, nx, y0, y1, out)``, the heights of rows ``y0 .. y1 - 1`` into ``out``,
  with ``scratch(widths, rows)`` the memory that pass holds: surfaces are streamed in slabs
  of rows;
- whole (clFFT): ``irfft2(spectrum, shape)``, from the half spectrum (device array,
  complex64, ``(ny, nx//2 + 1)``) to the real field (device array, float32, ``(ny, nx)``).

Both are normalised by ``1/(nx*ny)`` like ``numpy.fft.irfft2``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from ..errors import ParameterError

if TYPE_CHECKING:
    from ..device import Device
    from .clfft import ClFFT
    from .host import HostFFT
    from .vkfft import VkFFT

    Backend = HostFFT | VkFFT | ClFFT

BACKENDS = ("scipy", "vkfft", "clfft")


def available_backends() -> list[str]:
    """Names of the backends whose library can be imported here."""
    names = ["scipy"]
    for name, module in (("vkfft", "pyvkfft.opencl"), ("clfft", "gpyfft")):
        try:
            __import__(module)
        except ImportError:
            continue
        names.append(name)
    return names


def default_backend_name(device: Device) -> str:
    """The measured default for the device type (docs/devices.md: "FFT backends").

    The host transform wins on CPU devices (scipy's pocketfft with threads beats the OpenCL
    FFTs running through PoCL, and the heights go to host memory for free); on a GPU the
    device-resident VkFFT avoids the PCIe round trip when pyvkfft is installed.
    """
    if device.is_gpu and "vkfft" in available_backends():
        return "vkfft"
    return "scipy"


def check_backend(name: object, where: str = "fft") -> str:
    """``name`` if it is a backend installed here, else a ParameterError naming ``where``."""
    if not isinstance(name, str) or name not in BACKENDS:
        raise ParameterError(where, f"one of {', '.join(BACKENDS)}", name)
    if name not in available_backends():
        extra = {
            "vkfft": "pip install 'clrough[vkfft]' (needs the OpenCL headers)",
            "clfft": "Debian's python3-gpyfft",
        }[name]
        raise ParameterError(where, f"an installed backend ({extra} for {name})", name)
    return name


def make_backend(device: Device, name: str | None = None) -> Backend:
    """The backend ``name`` (default: :func:`default_backend_name`) for ``device``."""
    name = check_backend(default_backend_name(device) if name is None else name)
    if name == "scipy":
        from .host import HostFFT as backend
    elif name == "vkfft":
        from .vkfft import VkFFT as backend
    else:
        from .clfft import ClFFT as backend
    return backend(device)
