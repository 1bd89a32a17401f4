"""The separation at single-point contact, ``d0[u] = max_ij track[j, i+u] - slider[j, i]``.

Heights in any unit, float32; positions u = 0 ... track_nx - Ls (one grid step each).
:class:`Scanner` runs the OpenCL kernel (``kernels/scan.cl``); :func:`scan_reference` is the
plain numpy twin that every fast path is tested against, bit for bit.
"""

import numpy as np
import pyopencl as cl
import pyopencl.array as cl_array
from pyopencl.reduction import ReductionKernel

from .errors import ParameterError

METHODS = ("brute",)
WORK_GROUP = 32
SPAN = WORK_GROUP * 16  # positions per work-group: WG work-items x float16
MAX_ABS_HEIGHT = 1e38  # keeps every difference finite (kernels/scan.cl)


def check_shapes(track_shape, slider_shape):
    """Validate a (track, slider) pair of shapes; return the number of positions."""
    (ny_t, nx_t), (ny_s, nx_s) = track_shape, slider_shape
    if ny_s != nx_s or ny_s < 1:
        raise ParameterError("slider", "a non-empty square array (Ls, Ls)", slider_shape)
    if ny_t != ny_s or nx_t < nx_s:
        raise ParameterError("track", f"of shape ({ny_s}, >= {nx_s})", track_shape)
    return nx_t - nx_s + 1


def scan_reference(track, slider):
    """Numpy twin: d0 for every position (float32, ``track_nx - Ls + 1`` values)."""
    track = np.asarray(track, dtype=np.float32)
    slider = np.asarray(slider, dtype=np.float32)
    npos = check_shapes(track.shape, slider.shape)
    Ls = slider.shape[0]
    return np.array([(track[:, u:u + Ls] - slider).max() for u in range(npos)],
                    dtype=np.float32)


def band_layout(npos, Ls, compute_units):
    """(position blocks, row bands, rows per band): about 8 work-groups per compute unit."""
    blocks = -(-npos // SPAN)
    bands = min(Ls, max(1, -(-8 * compute_units // blocks)))
    rows_per_band = -(-Ls // bands)
    return blocks, -(-Ls // rows_per_band), rows_per_band


class Scanner:
    """d0 of device-resident surfaces on one device, by the method named.

    Parameters
    ----------
    device : clrough.device.Device
    method : {"brute"}
    """

    def __init__(self, device, method="brute"):
        if method not in METHODS:
            raise ParameterError("--scan", f"one of {', '.join(METHODS)}", method)
        self.device = device
        self.method = method
        self.program = device.program("scan", WG=WORK_GROUP)
        self._count_out_of_range = ReductionKernel(
            device.context, np.int64, neutral="0", reduce_expr="a+b",
            map_expr=f"fabs(x[i]) <= {MAX_ABS_HEIGHT:.0e}f ? 0 : 1",
            arguments="__global const float *x")
        self._scan_brute = cl.Kernel(self.program, "scan_brute")
        self._reduce_bands = cl.Kernel(self.program, "reduce_bands")

    def __call__(self, track, slider):
        """d0 (host float32 array) of device arrays ``track`` (Ls, nx) and ``slider`` (Ls, Ls)."""
        npos = check_shapes(track.shape, slider.shape)
        for name, z in (("track", track), ("slider", slider)):
            if self._count_out_of_range(z).get():
                raise ParameterError(name, f"finite heights with |z| <= {MAX_ABS_HEIGHT:.0e}"
                                     " (it holds NaN, inf or larger values)")
        Ls, track_nx = slider.shape[0], track.shape[1]
        blocks, bands, rows_per_band = band_layout(npos, Ls, self.device.cl_device.max_compute_units)
        queue = self.device.queue
        partial = cl_array.empty(queue, (bands, npos), np.float32)
        self._scan_brute(
            queue, (blocks * WORK_GROUP, bands), (WORK_GROUP, 1),
            track.data, np.int32(track_nx), slider.data, np.int32(Ls),
            np.int32(npos), np.int32(rows_per_band), partial.data)
        d0 = cl_array.empty(queue, (npos,), np.float32)
        self._reduce_bands(queue, (npos,), None, partial.data, np.int32(bands),
                                  np.int32(npos), d0.data)
        return d0.get()

    def pairs(self, track_shape, slider_shape):
        """Subtract-and-max pairs evaluated by this method for one scan."""
        return check_shapes(track_shape, slider_shape) * slider_shape[0] ** 2


def scan(track, slider, method="brute", device=None):
    """d0 of host arrays ``track`` (Ls, nx) and ``slider`` (Ls, Ls) on an OpenCL device.

    ``device`` is a :class:`~clrough.device.Device` (default: ``Device()``).
    """
    from .device import Device
    device = Device() if device is None else device
    queue = device.queue
    put = [cl_array.to_device(queue, np.ascontiguousarray(a, dtype=np.float32))
           for a in (track, slider)]
    return Scanner(device, method)(*put)
