"""OpenCL device choice, one context and queue per device, and kernel programs built by name.

Kernels are the ``.cl`` files of the installed ``clrough.kernels`` package. They are built
without any fast-math option: the scan must round exactly as IEEE float32 does.
"""

from __future__ import annotations

import os
from functools import cached_property
from importlib.resources import files

import pyopencl as cl

from .errors import ParameterError

ENV_DEVICE = "CLROUGH_DEVICE"
NO_PLATFORM_HINT = (
    "no OpenCL platform found: `pip install pocl-binary-distribution` gives a CPU device, "
    "or install your GPU vendor's OpenCL driver")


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
    """The OpenCL device named by ``spec``, ``$CLROUGH_DEVICE``, or the default.

    Parameters
    ----------
    spec : str or int, optional
        An index into :func:`all_devices`, or a case-insensitive substring of
        ``"platform: device"``. The default is the first GPU, else the first CPU device.
    """
    devices = all_devices()
    spec = os.environ.get(ENV_DEVICE) if spec is None else spec
    if spec is None or str(spec).strip() == "":
        gpus = [d for d in devices if d.type & cl.device_type.GPU]
        return (gpus or devices)[0]
    spec = str(spec).strip()
    if spec.isdigit():
        if int(spec) < len(devices):
            return devices[int(spec)]
    else:
        hits = [d for d in devices if spec.lower() in f"{d.platform.name}: {d.name}".lower()]
        if hits:
            return hits[0]
    names = "; ".join(f"{i}: {d.platform.name.strip()}: {d.name.strip()}"
                      for i, d in enumerate(devices))
    raise ParameterError("--device", f"an index or a name substring of one of [{names}]", spec)


class Device:
    """One OpenCL device with its context, in-order queue and cache of built programs."""

    def __init__(self, spec: str | int | None = None) -> None:
        self.cl_device = find_device(spec)
        self.context = cl.Context([self.cl_device])
        self.queue = cl.CommandQueue(self.context)
        self._programs: dict[tuple, cl.Program] = {}

    @cached_property
    def info(self) -> dict:
        """:func:`describe` of the device."""
        return describe(self.cl_device)

    @property
    def is_gpu(self) -> bool:
        """Whether the device is a GPU."""
        return bool(self.cl_device.type & cl.device_type.GPU)

    def __repr__(self) -> str:
        return f"Device({self.info['platform']}: {self.info['name']})"

    def program(self, name: str, **defines: object) -> cl.Program:
        """The built program ``kernels/<name>.cl``, with ``-D KEY=VALUE`` for each define."""
        key = (name, tuple(sorted(defines.items())))
        if key not in self._programs:
            source = (files("clrough.kernels") / f"{name}.cl").read_text()
            options = ["-I", _pyopencl_include_dir()]
            options += [f"-D{k}={v}" for k, v in sorted(defines.items())]
            self._programs[key] = cl.Program(self.context, source).build(options=options)
        return self._programs[key]


def _pyopencl_include_dir() -> str:
    """Where pyopencl keeps its OpenCL headers (random123 among them)."""
    return str(files("pyopencl") / "cl")
