"""Memory plan of a run: slab sizes and peak memory, checked before anything is allocated.

A draw is generated and scanned in slabs of rows (``clrough.surface.Stream``): the slider's
and the track's rows ``[y0, y1)`` are scanned together and the slabs' maxima combined. The
plan picks the tallest slab that keeps the estimated peak within the memory budget.

Estimated peak host memory (bytes), with ``S = ny * ncols * 8`` the band-limited spectrum of
a surface (``ncols ~ nx/12``) and ``r`` the slab rows:

- generation of a track: ``2 S_track + S_slider`` (the spectrum on the device and its host
  copy, transformed along y in place; the slider's columns);
- scanning a slab: ``S_track + S_slider + 2 r (nx + Ls) 4`` (the kept columns, the slab on
  the host while it is transformed along x and on the device) plus the scan's buffers;
- plus the results of all draws and the process as it stands (``baseline``).

On a CPU device the OpenCL buffers are host memory and count there too. Device backends
(VkFFT, clFFT) transform whole surfaces on the device: one slab.
"""

from dataclasses import dataclass

import psutil

from .errors import ParameterError

GiB = 2.0**30
FLOAT32, COMPLEX64 = 4, 8
MIN_SLAB_ROWS = 64
SAFE_FRACTION = 0.8  # of the memory available when the run starts


@dataclass(frozen=True)
class Plan:
    """Slabs and estimated peak memory (bytes) of a run."""

    slab_rows: int
    slabs: tuple
    host_bytes: int
    device_bytes: int
    baseline_bytes: int
    budget_bytes: int

    def as_dict(self):
        return {"slab_rows": self.slab_rows, "slabs": len(self.slabs),
                "host_bytes": self.host_bytes, "device_bytes": self.device_bytes,
                "baseline_bytes": self.baseline_bytes, "budget_bytes": self.budget_bytes}

    def describe(self, grid):
        return "\n".join([
            f"slider {grid.slider_shape[0]} x {grid.slider_shape[1]} points, track "
            f"{grid.track_shape[0]} x {grid.track_shape[1]}, {grid.positions} positions",
            f"slabs: {len(self.slabs)} of up to {self.slab_rows} rows",
            f"estimated peak host memory {self.host_bytes / GiB:.2f} GiB "
            f"(of which {self.baseline_bytes / GiB:.2f} GiB already in use by this process), "
            f"device memory {self.device_bytes / GiB:.2f} GiB; budget {self.budget_bytes / GiB:.2f}"
            " GiB"])


def _spectrum_bytes(shape, ncols):
    return shape[0] * ncols * COMPLEX64


def make_plan(grid, draws, columns, band_limited, device, scan_bytes, max_memory=None,
              extra_host_bytes=0):
    """Plan a run; refuse it (ParameterError) if no slab height fits.

    Parameters
    ----------
    grid : clrough.model.Grid
    draws : int
    columns : callable
        ``columns(shape)``: spectrum columns the FFT backend needs.
    band_limited : bool
        Whether the FFT backend streams slabs (else one slab of all rows).
    device : clrough.device.Device
    scan_bytes : callable
        ``scan_bytes(rows)``: device bytes of the scan's buffers for a slab of ``rows``.
    max_memory : float, optional
        Budget in bytes; default 80 % of the memory available now (host and, for a GPU,
        device memory each).
    extra_host_bytes : int
        Host memory kept for the whole run besides the results (e.g. saved surfaces).
    """
    shared = not device.is_gpu
    baseline = psutil.Process().memory_info().rss
    available = psutil.virtual_memory().available
    budget = int(max_memory if max_memory is not None else SAFE_FRACTION * available)
    if budget > available:
        raise ParameterError("--max-memory", f"at most the {available / GiB:.1f} GiB available",
                             f"{budget / GiB:.1f} GiB")
    s_track = _spectrum_bytes(grid.track_shape, columns(grid.track_shape))
    s_slider = _spectrum_bytes(grid.slider_shape, columns(grid.slider_shape))
    results = draws * grid.positions * (FLOAT32 + 2 * FLOAT32) + extra_host_bytes
    Ls, nx = grid.Ls, grid.track_shape[1]

    def peak(rows):
        slab = rows * (nx + Ls) * FLOAT32
        device_bytes = scan_bytes(rows) + slab + (0 if band_limited else s_track + nx * Ls * 4)
        host = 2 * s_track + s_slider if band_limited else 0
        host = max(host, (s_track + s_slider if band_limited else 0) + slab)
        host += results + baseline + (device_bytes if shared else 0)
        return int(host), int(device_bytes)

    candidates = [Ls] if not band_limited else sorted(
        {Ls, *range(MIN_SLAB_ROWS, Ls, MIN_SLAB_ROWS)}, reverse=True)
    largest = (lambda rows: max(rows * nx * FLOAT32, 0 if band_limited else s_track))
    for rows in candidates:
        host, dev = peak(rows)
        fits_device = shared or dev <= device.info["global_mem_bytes"]
        if host <= budget and fits_device and largest(rows) <= device.info["max_alloc_bytes"]:
            slabs = tuple((y0, min(y0 + rows, Ls)) for y0 in range(0, Ls, rows))
            return Plan(slab_rows=rows, slabs=slabs, host_bytes=host, device_bytes=dev,
                        baseline_bytes=baseline, budget_bytes=budget)
    rows = candidates[-1]
    host, dev = peak(rows)
    if host > budget:
        what, need, have = "host memory", host, budget
    elif not shared and dev > device.info["global_mem_bytes"]:
        what, need, have = "device memory", dev, device.info["global_mem_bytes"]
    else:
        what, need, have = "one device buffer", largest(rows), device.info["max_alloc_bytes"]
    raise ParameterError("L_tilde", f"small enough for {what}: needs {need / GiB:.1f} GiB, "
                         f"{have / GiB:.1f} GiB allowed", None)
