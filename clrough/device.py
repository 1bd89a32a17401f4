"""OpenCL device choice, one context and queue per device, and kernel programs built by name.

Kernels are the ``.cl`` files of the installed ``clrough.kernels`` package. They are built
without any fast-math option: the scan must round exactly as IEEE float32 does. A kernel's
arguments are declared once, in its C signature: :func:`typed_kernel` takes the host's types
from the compiler's record of it.

The device is, in this order of precedence: the one named explicitly (``--device``), by
``$CLROUGH_DEVICE``, by ``$PYOPENCL_CTX`` (pyopencl's ``PLATFORM[:DEVICE]``), else the first
GPU, else the first device (see :func:`find_device`).

Kernels come in two launch shapes (:data:`KERNEL_SHAPES`): ``cpu`` (a few long work-items,
each a SIMD vector of consecutive positions) and ``gpu`` (many short work-items, neighbours
reading neighbouring addresses). A device takes the shape of its type, unless
``$CLROUGH_KERNEL_SHAPE`` or the ``kernel_shape`` argument says otherwise: the CPU device
runs the GPU shapes too, so the exactness tests cover them without a GPU.
"""

from __future__ import annotations

import logging
import os
from functools import cached_property
from importlib.resources import files

import numpy as np
import pyopencl as cl
from pyopencl.tools import parse_c_arg

from .errors import ParameterError

log = logging.getLogger(__name__)

ENV_DEVICE = "CLROUGH_DEVICE"
ENV_PYOPENCL = "PYOPENCL_CTX"
ENV_KERNEL_SHAPE = "CLROUGH_KERNEL_SHAPE"
KERNEL_SHAPES = ("cpu", "gpu")
NO_PLATFORM_HINT = (
    "no OpenCL platform found: `pip install pocl-binary-distribution` gives a CPU device, "
    "or install your GPU vendor's OpenCL driver"
)


class NoPlatformError(RuntimeError):
    """No OpenCL platform is installed."""


def all_devices() -> list[cl.Device]:
    """Every OpenCL device, in platform then device order (the order of ``clrough devices``)."""
    try:
        platforms = cl.get_platforms()
    except cl.LogicError as exc:  # ocl-icd reports "no platforms" as PLATFORM_NOT_FOUND_KHR
        raise NoPlatformError(NO_PLATFORM_HINT) from exc
    devices = [d for p in platforms for d in p.get_devices()]
    if not devices:
        raise NoPlatformError(NO_PLATFORM_HINT)
    log.debug(
        "OpenCL platforms: %s",
        "; ".join(f"{p.name.strip()}: {len(p.get_devices())} device(s)" for p in platforms),
    )
    return devices


def describe(device: cl.Device) -> dict:
    """A JSON-able description of an OpenCL device."""
    return {
        "name": device.name.strip(),
        "platform": device.platform.name.strip(),
        "type": cl.device_type.to_string(device.type),
        "version": device.version.strip(),
        "driver": device.driver_version.strip(),
        "compute_units": device.max_compute_units,
        "global_mem_bytes": device.global_mem_size,
        "max_alloc_bytes": device.max_mem_alloc_size,
        "local_mem_bytes": device.local_mem_size,
    }


def find_device(spec: str | int | None = None) -> cl.Device:
    """The OpenCL device named by ``spec``, ``$CLROUGH_DEVICE`` or ``$PYOPENCL_CTX``, or the
    default, in this order of precedence (an empty value counts as not given).

    Parameters
    ----------
    spec : str or int, optional
        An index into :func:`all_devices`, or a case-insensitive substring of
        ``"platform: device"``; so is ``$CLROUGH_DEVICE``. ``$PYOPENCL_CTX`` is read as
        pyopencl reads it: ``PLATFORM[:DEVICE]``, each an index or a name substring, ``"0:1"``
        the second device of the first platform, ``"0"`` the first device of the first
        platform. The default is the first GPU, else the first device.

    Raises
    ------
    ParameterError
        If the spec that applies names no device; the error names where it came from
        (``device``, ``$CLROUGH_DEVICE``, ``$PYOPENCL_CTX``) and lists the devices.
    NoPlatformError
        If no OpenCL platform is installed.
    """
    devices = all_devices()
    for source, value in (
        ("device", spec),
        (f"${ENV_DEVICE}", os.environ.get(ENV_DEVICE)),
        (f"${ENV_PYOPENCL}", os.environ.get(ENV_PYOPENCL)),
    ):
        value = "" if value is None else str(value).strip()
        if value:
            device = (
                _from_pyopencl_ctx(value)
                if source == f"${ENV_PYOPENCL}"
                else _from_spec(devices, value, source)
            )
            log.info(
                "device %s: %s (from %s=%r)",
                device.platform.name.strip(),
                device.name.strip(),
                source,
                value,
            )
            return device
    gpus = [d for d in devices if d.type & cl.device_type.GPU]
    device = (gpus or devices)[0]
    log.info(
        "device %s: %s (the default: no --device, $%s or $%s)",
        device.platform.name.strip(),
        device.name.strip(),
        ENV_DEVICE,
        ENV_PYOPENCL,
    )
    return device


def _from_spec(devices: list[cl.Device], spec: str, source: str) -> cl.Device:
    """The device of an index into ``devices`` or a substring of ``"platform: device"``."""
    if spec.isdigit():
        if int(spec) < len(devices):
            return devices[int(spec)]
    else:
        hits = [d for d in devices if spec.lower() in f"{d.platform.name}: {d.name}".lower()]
        if hits:
            return hits[0]
    names = "; ".join(
        f"{i}: {d.platform.name.strip()}: {d.name.strip()}" for i, d in enumerate(devices)
    )
    allowed = f"an index or a name substring of one of [{names}]"
    if source != "device":
        allowed = f"as for {{device}}: {allowed}"
    raise ParameterError(source, allowed, spec)


def _from_pyopencl_ctx(value: str) -> cl.Device:
    """The device of a ``$PYOPENCL_CTX`` value, ``PLATFORM[:DEVICE]`` (indices or name
    substrings; a missing or empty part is 0)."""
    platforms = cl.get_platforms()
    parts = value.split(":")
    platform = _pick(platforms, parts[0]) if len(parts) <= 2 else None
    device = (
        None
        if platform is None
        else _pick(platform.get_devices(), parts[1] if len(parts) == 2 else "")
    )
    if device is not None:
        return device
    names = "; ".join(
        f"{p}:{d}: {pf.name.strip()}: {dev.name.strip()}"
        for p, pf in enumerate(platforms)
        for d, dev in enumerate(pf.get_devices())
    )
    raise ParameterError(
        f"${ENV_PYOPENCL}",
        f"PLATFORM[:DEVICE] (indices or name substrings) naming one of [{names}]",
        value,
    )


def _pick(items: list, part: str) -> object | None:
    """``items[part]`` if ``part`` is an index, else the first whose name contains it."""
    part = part.strip()
    if part.isdigit():
        return items[int(part)] if int(part) < len(items) else None
    return next((x for x in items if part.lower() in x.name.lower()), None)


class Device:
    """One OpenCL device with its context, in-order queue and cache of built programs.

    ``kernel_shape`` (one of :data:`KERNEL_SHAPES`; default ``$CLROUGH_KERNEL_SHAPE``, else
    the device's type) is the launch shape its scans use.
    """

    def __init__(self, spec: str | int | None = None, kernel_shape: str | None = None) -> None:
        self.cl_device = find_device(spec)
        self.kernel_shape = _kernel_shape(kernel_shape, self.is_gpu)
        self.context = cl.Context([self.cl_device])
        self.queue = cl.CommandQueue(self.context)
        self._programs: dict[tuple, cl.Program] = {}

    @cached_property
    def info(self) -> dict:
        """:func:`describe` of the device, and the kernel shape its scans use."""
        return {**describe(self.cl_device), "kernel_shape": self.kernel_shape}

    @property
    def is_gpu(self) -> bool:
        """Whether the device is a GPU."""
        return bool(self.cl_device.type & cl.device_type.GPU)

    def __repr__(self) -> str:
        return f"Device({self.info['platform']}: {self.info['name']})"

    def program(self, name: str, **defines: object) -> cl.Program:
        """The built program ``kernels/<name>.cl``, with ``-D KEY=VALUE`` for each define.

        A line ``#include "FILE"`` naming a file of ``kernels/`` is replaced by its text
        here, so the compiler (and its cache) always sees the whole source.
        """
        key = (name, tuple(sorted(defines.items())))
        if key not in self._programs:
            source = _kernel_source(f"{name}.cl")
            # -w: no compiler warnings on stderr (PoCL's notes on vector ABIs on CPUs without
            # AVX-512 would print at every first build); errors still fail the build.
            # -cl-kernel-arg-info: the argument types for typed_kernel
            options = ["-w", "-cl-kernel-arg-info", "-I", _pyopencl_include_dir()]
            defined = [f"-D{k}={v}" for k, v in sorted(defines.items())]
            log.debug("building kernels/%s.cl %s", name, " ".join(defined))
            options += defined
            self._programs[key] = cl.Program(self.context, source).build(options=options)
        return self._programs[key]


def typed_kernel(program: cl.Program, name: str) -> cl.Kernel:
    """Kernel ``name`` of ``program`` (built by :meth:`Device.program`), its arguments typed
    as its C signature declares them: a call passes Python numbers for the arguments taken by
    value, converted to their declared types (``int`` to int32, ``long`` to int64, ``double``
    to float64, ...), and buffers for the pointers."""
    kernel = cl.Kernel(program, name)
    kernel.set_scalar_arg_dtypes(arg_dtypes(kernel))
    return kernel


def arg_dtypes(kernel: cl.Kernel) -> list[np.dtype | None]:
    """Per argument of ``kernel``, its numpy dtype if it is taken by value, else None (a
    pointer: a buffer, or local memory), from the compiler's record of its declaration."""
    info, private = cl.kernel_arg_info, cl.kernel_arg_address_qualifier.PRIVATE
    return [
        parse_c_arg(
            f"{kernel.get_arg_info(k, info.TYPE_NAME)} {kernel.get_arg_info(k, info.NAME)}"
        ).dtype
        if kernel.get_arg_info(k, info.ADDRESS_QUALIFIER) == private
        else None
        for k in range(kernel.num_args)
    ]


def _kernel_shape(explicit: str | None, is_gpu: bool) -> str:
    """The kernel shape named by ``explicit`` or ``$CLROUGH_KERNEL_SHAPE``, else the type's."""
    for source, value in (
        ("kernel_shape", explicit),
        (f"${ENV_KERNEL_SHAPE}", os.environ.get(ENV_KERNEL_SHAPE)),
    ):
        value = "" if value is None else str(value).strip()
        if value:
            if value not in KERNEL_SHAPES:
                raise ParameterError(source, f"one of {', '.join(KERNEL_SHAPES)}", value)
            return value
    return "gpu" if is_gpu else "cpu"


def check_environment() -> cl.Device:
    """The device a command without ``--device`` gets here (:func:`find_device`), after
    checking every variable that would make its runs fail: ``$CLROUGH_DEVICE`` or
    ``$PYOPENCL_CTX`` naming no device, ``$CLROUGH_KERNEL_SHAPE`` naming no kernel shape
    (ParameterError naming the variable). Cheap: no context is made."""
    device = find_device()
    _kernel_shape(None, bool(device.type & cl.device_type.GPU))
    return device


def _kernel_source(filename: str) -> str:
    """The text of ``kernels/<filename>`` with its local includes expanded."""
    lines = (files("clrough.kernels") / filename).read_text().splitlines(keepends=True)
    return "".join(
        _kernel_source(line.split('"')[1]) if line.startswith('#include "') else line
        for line in lines
    )


def _pyopencl_include_dir() -> str:
    """Where pyopencl keeps its OpenCL headers (random123 among them)."""
    return str(files("pyopencl") / "cl")
