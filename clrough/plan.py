"""Memory plan of a run: slab sizes and peak memory, checked before anything is allocated.

A draw is generated and scanned in slabs of rows (``clrough.surface.Stream``): the slider's
and the track's rows ``[y0, y1)`` are scanned together and the slabs' maxima combined. The
plan picks slabs (a multiple of 64 rows, or all of them) of about ``SLAB_BYTES``, or shorter
if the estimated peak would pass the memory budget. Taller slabs gain nothing: the per-slab
work is small, while fresh pages are slow to touch (L~ = 1389 on the 2-core VM, one draw:
2 slabs of 14208 rows 26.7 s, 4 of 5504 rows 10.2 s, 54 of 320 rows 9.9 s).

Estimated peak memory (bytes), every buffer made once and reused across slabs and draws:

- each surface's stream buffers, as :meth:`clrough.surface.SurfaceGenerator.stream_bytes`
  states them (host backend: the kept columns on the host, ``ny x ~nx/12`` complex64, and
  the band of the spectrum on the device, a sixth of that; device backends: the whole
  spectrum and surface on the device);
- the slab's rows of both surfaces on the device, ``r (nx + Ls) 4``, when streaming;
- the scan's buffers for a slab of ``r`` rows;
- on the host: the results of all draws, and the process as it stands (``baseline``).

On a CPU device the OpenCL buffers are host memory and count there too.
"""

from dataclasses import dataclass

import psutil

from .errors import ParameterError
from .surface import FLOAT32

GiB = 2.0**30
MIN_SLAB_ROWS = 64
SLAB_BYTES = 512 << 20  # both surfaces' rows of one slab, float32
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


def make_plan(grid, draws, surfaces, streamed, device, scan_bytes, max_memory=None,
              extra_host_bytes=0):
    """Plan a run; refuse it (ParameterError) if no slab height fits.

    Parameters
    ----------
    grid : clrough.model.Grid
    draws : int
    surfaces : sequence of (int, int, int)
        For the slider and the track: host bytes, device bytes and largest device buffer of
        its stream (``SurfaceGenerator.stream_bytes``).
    streamed : bool
        Whether the surfaces come in slabs of rows (else one slab of all rows).
    device : clrough.device.Device
    scan_bytes : callable
        ``scan_bytes(rows)``: device bytes of the scan's buffers for a slab of ``rows``.
    max_memory : float, optional
        Budget in bytes; default 80 % of the memory available now (host and, for a GPU,
        device memory each).
    extra_host_bytes : int
        Host memory kept for the whole run besides the results (e.g. saved surfaces, the
        transforms' working memory).
    """
    shared = not device.is_gpu
    baseline = psutil.Process().memory_info().rss
    available = psutil.virtual_memory().available
    budget = int(max_memory if max_memory is not None else SAFE_FRACTION * available)
    if budget > available:
        raise ParameterError("--max-memory", f"at most the {available / GiB:.1f} GiB available",
                             f"{budget / GiB:.1f} GiB")
    results = draws * grid.positions * (FLOAT32 + 2 * FLOAT32) + extra_host_bytes
    Ls, nx = grid.Ls, grid.track_shape[1]
    surface_host = sum(s[0] for s in surfaces)
    surface_device = sum(s[1] for s in surfaces)
    surface_largest = max(s[2] for s in surfaces)

    def peak(rows):
        slab = rows * (nx + Ls) * FLOAT32 if streamed else 0
        device_bytes = scan_bytes(rows) + slab + surface_device
        host = surface_host + results + baseline
        return int(host + (device_bytes if shared else 0)), int(device_bytes)

    def fits(rows):
        host, dev = peak(rows)
        largest = max(surface_largest, rows * nx * FLOAT32 if streamed else 0)
        return (host <= budget and (shared or dev <= device.info["global_mem_bytes"])
                and largest <= device.info["max_alloc_bytes"])

    target = max(MIN_SLAB_ROWS, SLAB_BYTES // ((nx + Ls) * FLOAT32) // MIN_SLAB_ROWS
                 * MIN_SLAB_ROWS)
    if not streamed or (target >= Ls and fits(Ls)):
        rows = Ls
    else:
        rows = _tallest(lambda r: r <= target and fits(r), Ls)
    if rows is None:
        _refuse(peak(min(Ls, MIN_SLAB_ROWS)), budget, shared, device,
                max(surface_largest, min(Ls, MIN_SLAB_ROWS) * nx * FLOAT32))
    host, dev = peak(rows)
    slabs = tuple((y0, min(y0 + rows, Ls)) for y0 in range(0, Ls, rows))
    return Plan(slab_rows=rows, slabs=slabs, host_bytes=host, device_bytes=dev,
                baseline_bytes=baseline, budget_bytes=budget)


def _tallest(fits, Ls):
    """The largest multiple of MIN_SLAB_ROWS below Ls that fits (peaks grow with rows), or None."""
    lo, hi = 0, (Ls - 1) // MIN_SLAB_ROWS  # in units of MIN_SLAB_ROWS; 0 is "none"
    while lo < hi:
        mid = (lo + hi + 1) // 2
        lo, hi = (mid, hi) if fits(mid * MIN_SLAB_ROWS) else (lo, mid - 1)
    return lo * MIN_SLAB_ROWS or None


def _refuse(peak, budget, shared, device, largest):
    host, dev = peak
    if host > budget:
        what, need, have = "host memory", host, budget
    elif not shared and dev > device.info["global_mem_bytes"]:
        what, need, have = "device memory", dev, device.info["global_mem_bytes"]
    else:
        what, need, have = "one device buffer", largest, device.info["max_alloc_bytes"]
    raise ParameterError("L_tilde", f"small enough for {what}: needs {need / GiB:.1f} GiB, "
                         f"{have / GiB:.1f} GiB allowed", None)
