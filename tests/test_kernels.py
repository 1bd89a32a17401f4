"""The kernels' declarations as the host's one source: argument types from the C signatures,
work counters from the host's names."""

import re
from importlib.resources import files

import numpy as np
import pyopencl as cl
import pyopencl.array as cl_array
import pytest

from clrough.device import Device, arg_dtypes, typed_kernel
from clrough.scan import Tiling
from clrough.scan import pruned, tilt
from clrough.scan.base import work_defines

I32, I64, F64 = np.dtype(np.int32), np.dtype(np.int64), np.dtype(np.float64)


@pytest.fixture(scope="module")
def device():
    return Device()


def build(device, name, counters):
    return device.program(
        name, **Tiling().defines(), **work_defines(counters), MAX_PIVOTS=1, MAX_SWEEPS=1
    )


def test_argument_types_are_the_c_signatures(device):
    """By value: the declared type (through macros: COLUMN_EXTREME, TABLE_PARAMS); a pointer:
    None."""
    bounds = build(device, "bounds", pruned.WORK_COUNTERS)
    assert arg_dtypes(cl.Kernel(bounds, "column_max")) == [None, I32, I32, I32, None, None, I32]
    tilted = build(device, "tilt", tilt.WORK_COUNTERS)
    assert arg_dtypes(cl.Kernel(tilted, "abs_max")) == [None, I64, I64, None]
    scalars = [d for d in arg_dtypes(cl.Kernel(tilted, "tilt_scan")) if d is not None]
    # nx, Ls, ny, the tables' six counts, npos; px, py, tol, scale; the corner triangle
    assert scalars == [I32] * 10 + [F64] * 4 + [I32] * 3


def test_a_typed_kernel_takes_python_numbers(device):
    """abs_max's long arguments given as Python ints (an int32 would be refused)."""
    kernel = typed_kernel(build(device, "tilt", tilt.WORK_COUNTERS), "abs_max")
    z = np.arange(-50, 30, dtype=np.float32)
    out = cl_array.zeros(device.queue, (2,), np.float32)
    kernel(device.queue, (2,), None, cl_array.to_device(device.queue, z).data, z.size, 48, out.data)
    assert out.get().tolist() == [50.0, 29.0]  # max |z| of z[:48], z[48:]


def test_work_defines():
    assert work_defines(("exact_pairs", "stuck")) == {
        "WORK_EXACT_PAIRS": 0,
        "WORK_STUCK": 1,
        "WORK_COUNTERS": 2,
    }


@pytest.mark.parametrize(
    "source, counters", [("bounds.cl", pruned.WORK_COUNTERS), ("tilt.cl", tilt.WORK_COUNTERS)]
)
def test_kernel_counters_are_the_hosts(source, counters):
    """The kernel uses every counter of the host's WORK_COUNTERS and no other (a name the
    host does not define would not build)."""
    text = (files("clrough.kernels") / source).read_text()
    used = set(re.findall(r"\bWORK_([A-Z_]+)\b", text)) - {"COUNTERS"}
    assert used == {name.upper() for name in counters}
