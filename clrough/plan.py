"""Memory plan of a run: slab sizes and peak memory, checked before anything is allocated.

A draw is generated and scanned in slabs of rows (``clrough.surface.Stream``): the slider's
and the track's rows ``[y0, y1)`` are scanned together and the slabs' maxima combined. The
plan picks slabs (a multiple of 64 rows, or all of them) of about ``SLAB_BYTES``, or shorter
if the estimated peak would pass the memory budget. Taller slabs gain nothing: the per-slab
work is small, while fresh pages are slow to touch (L~ = 1389 on the 2-core VM, one draw:
2 slabs of 14208 rows 26.7 s, 4 of 5504 rows 10.2 s, 54 of 320 rows 9.9 s).

Estimated peak memory (bytes), every buffer made once and reused across slabs and draws: the
sum of the :class:`~clrough.memory.Footprint` that each component of the run states for a slab
of ``r`` rows, ``footprint(grid, r)``,

- the surfaces' source (``clrough.surface``): with the host FFT the kept columns of both
  surfaces on the host, ``ny x ~nx/12`` complex64 each, the row pass's working memory, and the
  band of the spectrum on the device, a sixth of the columns; with VkFFT the kept columns and
  one chunk of the row pass on the device; with clFFT the whole spectrum and surface on the
  device;
- the slab's rows of both surfaces on the device, ``r (nx + Ls) 4``, when streaming
  (``clrough.surface.SlabBuffers``);
- the scan's buffers for a slab of ``r`` rows;
- the results of all draws on the host, the kept surfaces and the summary's statistics
  (:class:`Outputs`; writing the run folder adds nothing: arrays are saved as they are, files
  hashed through a small buffer);

plus the process as it stands (``baseline``: its resident memory when the plan is made, with
the Python modules, the OpenCL context and the programs already built). On a CPU device the
OpenCL buffers are host memory and count there too. A GPU's buffers have a budget of their
own: ``--max-memory`` (else ``SAFE_FRACTION`` of its ``global_mem_size``), at most its global
memory; the largest single buffer must fit its ``max_mem_alloc_size``. A draw larger than the
device streams in slabs there (with the host FFT or VkFFT) instead of being refused.

What the estimate leaves out, measured on the 2-core VM (``bench/plan.py``): the first launch
of a kernel for new work sizes has PoCL compile it (~20 MiB, once per machine; a cold cache
at the programs' build costs ~0.1 GiB more, already in the baseline since they are built
before the plan), and a few MiB of allocator slack. The plan matches the measured peak
within 10 % on the cases of ``tests/`` and at L~ = 100 (``tests/test_plan.py``).

A refusal names what to change: ``--max-memory`` when the process alone exceeds it, ``draws``
(with the most that fit) when one draw would fit, else the model's size (``L_tilde`` or
``Ls``). The search for a slab height is a bisection: ``O(log Ls)`` closed-form footprints.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Protocol

import psutil

from .errors import ParameterError, real
from .memory import FLOAT32, MOMENTS_BLOCK_VALUES, Footprint

if TYPE_CHECKING:
    from .device import Device
    from .model import Grid
    from .surface import Source

GiB = 2.0**30
MIN_SLAB_ROWS = 64
SLAB_BYTES = 512 << 20  # both surfaces' rows of one slab, float32
SAFE_FRACTION = 0.8  # of the memory available when the run starts
# Measured (bench/plan.py, white noise, 10^4 - 10^5 draws): the summary's per-draw record
# per draw (its dict of three floats, ~0.3 KiB, then the pieces of its indented JSON text
# while the encoder joins them, ~0.8 KiB) ...
SUMMARY_BYTES_PER_DRAW = 1024
SUMMARY_JSON_BYTES_PER_DRAW = 160  # ... of which this much is written to summary.json
# ... and the float64 working arrays of the statistics per value (scipy.stats.skew's)
MOMENTS_BYTES_PER_VALUE = 40
# the tilted slider's summary: its slopes in float64, their deviations and absolute values
TILT_SUMMARY_BYTES_PER_POSITION = 40
FILE_OVERHEAD_BYTES = 1 << 16  # .npy headers, summary.json's fixed part, manifest.json


class Component(Protocol):
    """A part of a run that holds memory while a slab is made and scanned."""

    def footprint(self, grid: Grid, rows: int) -> Footprint:
        """Its bytes for slabs of ``rows`` rows of ``grid``."""


@dataclass(frozen=True)
class Outputs:
    """What a run keeps on the host: d0 (float32) and the contact (2 int32) of every draw and
    position; with ``tilt`` also the tilted slider's height, two angles (float32), three
    supports (int32 pairs) and their count (int8); with ``keep_surfaces`` both surfaces'
    heights (float32) of every draw. Then the summary: its per-draw records and the
    statistics' working arrays."""

    draws: int
    keep_surfaces: bool = False
    tilt: bool = False

    def _per_position(self) -> int:
        return 3 * FLOAT32 + (3 * FLOAT32 + 6 * FLOAT32 + 1 if self.tilt else 0)

    @staticmethod
    def _points(grid: Grid) -> int:
        return sum(ny * nx for ny, nx in (grid.slider_shape, grid.track_shape))

    def file_bytes(self, grid: Grid) -> int:
        """Bytes of the run folder's files (a bound: headers and the summary's fixed part
        rounded up)."""
        surfaces = self.draws * FLOAT32 * self._points(grid) if self.keep_surfaces else 0
        return (
            self.draws * grid.positions * self._per_position()
            + surfaces
            + self.draws * SUMMARY_JSON_BYTES_PER_DRAW
            + FILE_OVERHEAD_BYTES
        )

    def footprint(self, grid: Grid, rows: int) -> Footprint:
        """Host bytes of all draws' outputs and what their summary and writing hold at
        their peak (the same for any ``rows``)."""
        values = self.draws * grid.positions
        traces = values * self._per_position()
        surfaces = self.draws * FLOAT32 * self._points(grid) if self.keep_surfaces else 0
        statistics = min(values, MOMENTS_BLOCK_VALUES) * MOMENTS_BYTES_PER_VALUE + (
            values * TILT_SUMMARY_BYTES_PER_POSITION if self.tilt else 0
        )
        return Footprint(host=traces + surfaces + self.draws * SUMMARY_BYTES_PER_DRAW + statistics)


@dataclass(frozen=True)
class Plan:
    """Slabs (``(y0, y1)`` row ranges) and estimated peak memory (bytes) of a run."""

    slab_rows: int
    slabs: tuple[tuple[int, int], ...]
    host_bytes: int
    device_bytes: int
    baseline_bytes: int
    budget_bytes: int

    def as_dict(self) -> dict:
        """The plan as ``summary.json`` records it."""
        return {
            "slab_rows": self.slab_rows,
            "slabs": len(self.slabs),
            "host_bytes": self.host_bytes,
            "device_bytes": self.device_bytes,
            "baseline_bytes": self.baseline_bytes,
            "budget_bytes": self.budget_bytes,
        }

    def describe(self, grid: Grid) -> str:
        """The plan in words (``clrough simulate --dry-run``)."""
        return "\n".join(
            [
                f"slider {grid.slider_shape[0]} x {grid.slider_shape[1]} points, track "
                f"{grid.track_shape[0]} x {grid.track_shape[1]}, {grid.positions} positions",
                f"slabs: {len(self.slabs)} of up to {self.slab_rows} rows",
                f"estimated peak host memory {self.host_bytes / GiB:.2f} GiB "
                f"(of which {self.baseline_bytes / GiB:.2f} GiB already in use by this process), "
                f"device memory {self.device_bytes / GiB:.2f} GiB; budget "
                f"{self.budget_bytes / GiB:.2f}"
                " GiB",
            ]
        )


def make_plan(
    grid: Grid,
    source: Source,
    components: Sequence[Component],
    device: Device,
    max_memory: float | None = None,
    whole: bool = False,
    size: tuple[str, object] = ("L_tilde", None),
) -> Plan:
    """Plan a run; refuse it (ParameterError) if no slab height fits.

    Parameters
    ----------
    grid : clrough.model.Grid
    source : clrough.surface.Source
        The surfaces' source: its footprint, and whether it streams (``streamed``: slabs of
        any height, else one slab of all rows).
    components : sequence of Component
        The run's other parts that hold memory (the slab buffers, the scanner, the outputs).
    device : clrough.device.Device
    max_memory : float, optional
        Budget in bytes, of host memory and, for a GPU, of device memory each; default 80 %
        of the host memory available now, and 80 % of the GPU's global memory.
    whole : bool
        One slab of all rows, or a refusal (the tilting slider needs the whole slider at
        once).
    size : (str, value)
        The model's size parameter and its value, as a refusal names them.
    """
    shared = not device.is_gpu
    baseline = psutil.Process().memory_info().rss
    budget, device_budget = _budgets(max_memory, device, baseline)

    def peak(rows: int, parts: Sequence[Component] = components) -> Footprint:
        """Peak bytes of slabs of ``rows`` rows: host (with the baseline), device, largest."""
        total = sum((c.footprint(grid, rows) for c in (source, *parts)), Footprint())
        host = total.host + baseline + (total.device if shared else 0)
        return Footprint(host=int(host), device=int(total.device), largest=total.largest)

    def within(need: Footprint) -> bool:
        return (
            need.host <= budget
            and (shared or need.device <= device_budget)
            and need.largest <= device.info["max_alloc_bytes"]
        )

    Ls, sliced = grid.Ls, source.streamed and not whole
    rows = _slab_rows(grid, sliced, lambda r: within(peak(r)))
    if rows is None:
        rows = min(Ls, MIN_SLAB_ROWS) if sliced else Ls
        _refuse_draws(lambda parts: peak(rows, parts), within, components, budget)
        _refuse(peak(rows), (budget, device_budget), shared, device, size, max_memory is not None)
    need = peak(rows)
    slabs = tuple((y0, min(y0 + rows, Ls)) for y0 in range(0, Ls, rows))
    return Plan(
        slab_rows=rows,
        slabs=slabs,
        host_bytes=need.host,
        device_bytes=need.device,
        baseline_bytes=baseline,
        budget_bytes=budget,
    )


def _budgets(max_memory: float | None, device: Device, baseline: int) -> tuple[int, int]:
    """The host's and the device's budgets in bytes (:func:`host_budget`,
    :func:`_device_budget`); refused if an explicit ``max_memory`` is no more than the
    ``baseline`` the process already holds."""
    budget = host_budget(max_memory)
    device_budget = _device_budget(max_memory, device)
    if max_memory is not None and budget <= baseline:
        raise ParameterError(
            "max_memory",
            f"more than the {baseline} bytes ({baseline / GiB:.3g} GiB) this process already holds",
            budget,
        )
    return budget, device_budget


def _slab_rows(grid: Grid, sliced: bool, fits: Callable[[int], bool]) -> int | None:
    """The slab height: all rows when they fit in a slab of about ``SLAB_BYTES`` (or must be
    one slab: not ``sliced``), else the tallest multiple of MIN_SLAB_ROWS up to that size
    that ``fits``; None if none does."""
    Ls, nx = grid.Ls, grid.track_shape[1]
    target = max(
        MIN_SLAB_ROWS, SLAB_BYTES // ((nx + Ls) * FLOAT32) // MIN_SLAB_ROWS * MIN_SLAB_ROWS
    )
    if sliced and not (target >= Ls and fits(Ls)):
        return _tallest(lambda r: r <= target and fits(r), Ls)
    return Ls if fits(Ls) else None


def host_budget(max_memory: float | None) -> int:
    """The budget in bytes: ``max_memory``, at most the memory available now (its default is
    ``SAFE_FRACTION`` of that)."""
    available = psutil.virtual_memory().available
    if max_memory is not None:
        max_memory = real(max_memory, "max_memory", "a finite number of bytes > 0", lambda v: v > 0)
    budget = int(max_memory if max_memory is not None else SAFE_FRACTION * available)
    if budget > available:
        raise ParameterError(
            "max_memory",
            f"at most the {available / GiB:.1f} GiB available",
            f"{budget / GiB:.1f} GiB",
        )
    return budget


def _device_budget(max_memory: float | None, device: Device) -> int:
    """A GPU's budget in bytes: ``max_memory``, else ``SAFE_FRACTION`` of its global memory;
    at most its global memory."""
    total = device.info["global_mem_bytes"]
    return int(min(total, SAFE_FRACTION * total if max_memory is None else max_memory))


def _tallest(fits: Callable[[int], bool], Ls: int) -> int | None:
    """The largest multiple of MIN_SLAB_ROWS below Ls that fits (peaks grow with rows), or None."""
    lo, hi = 0, (Ls - 1) // MIN_SLAB_ROWS  # in units of MIN_SLAB_ROWS; 0 is "none"
    while lo < hi:
        mid = (lo + hi + 1) // 2
        lo, hi = (mid, hi) if fits(mid * MIN_SLAB_ROWS) else (lo, mid - 1)
    return lo * MIN_SLAB_ROWS or None


def _refuse_draws(
    peak: Callable[[Sequence[Component]], Footprint],
    within: Callable[[Footprint], bool],
    components: Sequence[Component],
    budget: int,
) -> None:
    """If fewer draws would fit (``within`` the limits), the ParameterError that names
    ``draws`` with the most that fit (a bisection over draws: their footprint grows with
    them)."""
    outputs = [c for c in components if isinstance(c, Outputs)]
    if not outputs or outputs[0].draws <= 1:
        return
    out = outputs[0]

    def fits(draws: int) -> bool:
        return within(peak([replace(c, draws=draws) if c is out else c for c in components]))

    if not fits(1):
        return
    lo, hi = 1, out.draws  # fits(lo), not fits(hi)
    while hi - lo > 1:
        mid = (lo + hi) // 2
        lo, hi = (mid, hi) if fits(mid) else (lo, mid)
    raise ParameterError(
        "draws",
        f"at most {lo} for host memory: {out.draws} draws need "
        f"{peak(components).host / GiB:.3g} GiB, {budget / GiB:.3g} GiB "
        "allowed",
        out.draws,
    )


def _refuse(
    need: Footprint,
    budgets: tuple[int, int],
    shared: bool,
    device: Device,
    size: tuple[str, object],
    explicit_budget: bool,
) -> None:
    """Raise the ParameterError that names the first limit ``need`` passes (``budgets``:
    host, device)."""
    budget, device_budget = budgets
    explicit = " by {max_memory}" if explicit_budget else ""
    if need.host > budget:
        what, amount, have = "host memory", need.host, budget
        by = explicit or f" ({SAFE_FRACTION:.0%} of the available)"
    elif not shared and need.device > device_budget:
        what, amount, have = "device memory", need.device, device_budget
        by = explicit or f" ({SAFE_FRACTION:.0%} of the device's)"
    else:
        what, amount, have = "one device buffer", need.largest, device.info["max_alloc_bytes"]
        by = ""
    name, value = size
    if isinstance(value, float):
        value = float(f"{value:.12g}")  # 2778, not 2778.0000000000005
    raise ParameterError(
        name,
        f"small enough for {what}: needs {amount / GiB:.3g} GiB, {have / GiB:.3g} GiB allowed{by}",
        value,
    )
