"""Memory estimate of a run, checked before anything is allocated."""

from dataclasses import dataclass

import psutil

from .errors import ParameterError
from .scan import band_layout

GiB = 2.0**30
FLOAT32, COMPLEX64 = 4, 8


@dataclass(frozen=True)
class Plan:
    """Estimated peak memory (bytes) of one-shot generation and scan of one draw."""

    host_bytes: int
    device_bytes: int
    largest_buffer: int

    def as_dict(self):
        return {"host_bytes": self.host_bytes, "device_bytes": self.device_bytes,
                "largest_buffer_bytes": self.largest_buffer}


def make_plan(grid, draws, fft_name, device_units):
    """Peak memory of a run on ``grid``; ``device_units`` sets the scan's row bands."""
    ny, nx = grid.track_shape
    track = ny * nx * FLOAT32
    spectrum = ny * (nx // 2 + 1) * COMPLEX64
    slider = grid.Ls**2 * (FLOAT32 + COMPLEX64)
    _, bands, _ = band_layout(grid.positions, grid.Ls, device_units)
    partial = (bands + 1) * grid.positions * FLOAT32
    d0 = draws * grid.positions * FLOAT32
    device = spectrum + track + slider + partial
    if fft_name == "scipy":  # host copy of the spectrum, pocketfft's complex pass, heights
        host = 2 * spectrum + track + slider + d0
    else:
        host = d0
    return Plan(host_bytes=int(host), device_bytes=int(device), largest_buffer=int(spectrum))


def check_fits(plan, device):
    """Refuse a plan that does not fit the device or host memory (a CPU device shares it)."""
    info = device.info
    available = psutil.virtual_memory().available
    host_need = plan.host_bytes + (0 if device.is_gpu else plan.device_bytes)
    if host_need > available:
        raise ParameterError(
            "L_tilde", f"small enough for host memory: needs {host_need / GiB:.1f} GiB, "
            f"{available / GiB:.1f} GiB available", None)
    if device.is_gpu and plan.device_bytes > info["global_mem_bytes"]:
        raise ParameterError(
            "L_tilde", f"small enough for device memory: needs {plan.device_bytes / GiB:.1f} GiB,"
            f" the device has {info['global_mem_bytes'] / GiB:.1f} GiB", None)
    if plan.largest_buffer > info["max_alloc_bytes"]:
        raise ParameterError(
            "L_tilde", f"small enough for one device buffer: needs {plan.largest_buffer / GiB:.1f}"
            f" GiB, the device allows {info['max_alloc_bytes'] / GiB:.1f} GiB", None)
