"""Brute force: every one of the ``positions * ny * Ls`` pairs (``kernels/scan.cl``)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from pyopencl.reduction import ReductionKernel

from ..device import typed_kernel
from ..memory import FLOAT32
from .base import MAX_ABS_HEIGHT, Scan, refuse_out_of_range
from .slabs import SlabMax

if TYPE_CHECKING:
    from ..device import Device

WORK_GROUP = {"cpu": 32, "gpu": 64}  # work-items per work-group, per kernel shape
VW = 16  # positions per work-item (float16)


def band_layout(npos: int, ny: int, compute_units: int, span: int) -> tuple[int, int, int]:
    """(position blocks of ``span`` positions, row bands, rows per band): about 8
    work-groups per compute unit."""
    blocks = -(-npos // span)
    bands = min(ny, max(1, -(-8 * compute_units // blocks)))
    rows_per_band = -(-ny // bands)
    return blocks, -(-ny // rows_per_band), rows_per_band


class BruteScan(Scan):
    """Every pair, in bands of rows reduced per position; checks its inputs in one extra
    pass over each surface. Launch shape: the device's ``kernel_shape`` (``kernels/scan.cl``)."""

    method = "brute"
    slab_accumulator = SlabMax

    def __init__(self, device: Device):
        super().__init__(device)
        self.work_group = WORK_GROUP[device.kernel_shape]
        program = device.program(
            "scan", WG=self.work_group, SHAPE_GPU=int(device.kernel_shape == "gpu")
        )
        self._scan_bands = typed_kernel(program, "scan_brute")
        self._reduce_bands = typed_kernel(program, "reduce_bands")
        self._count_out_of_range = ReductionKernel(
            device.context,
            np.int64,
            neutral="0",
            reduce_expr="a+b",
            map_expr=f"fabs(x[i]) <= {MAX_ABS_HEIGHT:.0e}f ? 0 : 1",
            arguments="__global const float *x",
        )

    def _layout(self, npos: int, ny: int) -> tuple[int, int, int]:
        return band_layout(npos, ny, self.device.cl_device.max_compute_units, self.work_group * VW)

    def _scan(self, track, slider, npos, prior):
        refuse_out_of_range([self._count_out_of_range(z).get() for z in (slider, track)])
        (ny, Ls), nx = slider.shape, track.shape[1]
        blocks, bands, rows_per_band = self._layout(npos, ny)
        queue = self.device.queue
        partial = self.buffers.array("partial", (bands, npos), np.float32)
        partial_row = self.buffers.array("partial_row", (bands, npos), np.int32)
        self._scan_bands(
            queue,
            (blocks * self.work_group, bands),
            (self.work_group, 1),
            track.data,
            nx,
            slider.data,
            Ls,
            ny,
            npos,
            rows_per_band,
            partial.data,
            partial_row.data,
        )
        d0, contacts = self._results(npos)
        self._reduce_bands(
            queue,
            (npos,),
            None,
            partial.data,
            partial_row.data,
            bands,
            npos,
            track.data,
            nx,
            slider.data,
            Ls,
            d0.data,
            contacts.data,
        )
        return d0, contacts, npos * ny * Ls, {}

    def _device_bytes(self, ny, Ls, nx):
        npos = nx - Ls + 1
        _, bands, _ = self._layout(npos, ny)
        return self._result_bytes(npos) + bands * npos * 2 * FLOAT32
