"""Where a sweep runs: the devices of an embedded cluster's workers, what every task needs
(checked before anything starts), a running scheduler's connection, the embedded cluster.

``SCHEDULER_TIMEOUT_S`` and ``WORKERS_TIMEOUT_S`` are read from :mod:`clrough.campaign` when
used, so that setting them there takes effect.
"""

from __future__ import annotations

import logging
import os
from typing import TYPE_CHECKING

from .. import campaign as _package  # its settings, read when used
from ..errors import ParameterError
from .worker import ENV_WORKER_DEVICES

if TYPE_CHECKING:
    from distributed import Client, LocalCluster

SCHEDULER_TIMEOUT_S = 10  # for a --scheduler to answer (connection and handshake)
WORKERS_TIMEOUT_S = 30  # for a --scheduler to have at least one worker
SCHEDULER_HINT = "the address of a running Dask scheduler, tcp://host:port"

log = logging.getLogger(__package__)


def worker_devices() -> list[str]:
    """Device specs for an embedded cluster: one worker per GPU, one for the CPU device."""
    import pyopencl as cl

    from ..device import all_devices

    devices = all_devices()
    gpus = [str(i) for i, d in enumerate(devices) if d.type & cl.device_type.GPU]
    cpus = [str(i) for i, d in enumerate(devices) if d.type & cl.device_type.CPU]
    return gpus + cpus[:1]


def embedded_devices(device: str | None) -> list[str]:
    """The device specs of an embedded cluster's workers: ``device`` for all; else the one
    ``$CLROUGH_DEVICE`` or ``$PYOPENCL_CTX`` names (as an index, as ``--device``); else
    :func:`worker_devices`."""
    from ..device import ENV_DEVICE, ENV_PYOPENCL, all_devices, find_device

    if device is not None:
        return [device]
    if any(os.environ.get(name, "").strip() for name in (ENV_DEVICE, ENV_PYOPENCL)):
        return [str(all_devices().index(find_device()))]
    return worker_devices()


def probe(device: str | None, fft: str, where: str = "fft") -> None:
    """Refuse (ParameterError, NoPlatformError) what would fail every task of a sweep here:
    a ``device`` spec that names no device (or no OpenCL platform at all), environment
    variables that name no device or kernel shape (:func:`clrough.device.check_environment`),
    an FFT backend that is not installed. Cheap: no context is made, no program built."""
    from ..device import check_environment, find_device
    from ..fft import check_backend

    check_environment()
    if device is not None:
        find_device(device)
    check_backend(fft, where)


def probe_everywhere(client: Client | None, device: str | None, fft: str, where: str) -> None:
    """:func:`probe` here (``client`` None: for the embedded cluster), else on every worker
    of the running cluster of ``client``; a worker's refusal is one ParameterError."""
    if client is None:
        probe(device, fft, where)
        return
    for result in client.run(_probe_here, device, fft, where).values():
        if result is not None:
            raise ParameterError(*result)


def _probe_here(device: str | None, fft: str, where: str) -> tuple | None:
    """:func:`probe` on a worker: None, or the refusal's (name, allowed, value)."""
    from ..device import NoPlatformError

    try:
        probe(device, fft, where)
    except ParameterError as exc:
        return exc.name, exc.allowed, exc.value
    except NoPlatformError as exc:
        return "device", f"on a worker with an OpenCL platform ({exc})", None
    return None


def check_workers(workers: object, scheduler: str | None) -> int | None:
    """The embedded cluster's worker count (None: the default), or a ParameterError naming
    ``workers``: an integer in [1, 4 x cores], and only without ``scheduler``."""
    if workers is None:
        return None
    if scheduler:
        raise ParameterError(
            "workers",
            "given only without {scheduler} (a running cluster has its own workers)",
            workers,
        )
    most = 4 * (os.cpu_count() or 1)
    if not (isinstance(workers, int) and not isinstance(workers, bool) and 1 <= workers <= most):
        raise ParameterError("workers", f"an integer in [1, {most}]", workers)
    return workers


def connect(scheduler: str) -> Client:
    """A Dask Client of the scheduler at ``scheduler``, or a ParameterError naming
    ``--scheduler``: an address ``tcp://host:port`` (or ``host:port``; the only protocol
    supported) where a Dask scheduler answers within ``SCHEDULER_TIMEOUT_S``
    (:func:`_identity`: a listener that accepts and stays silent is refused in time) and
    has at least one worker within ``WORKERS_TIMEOUT_S``."""
    from distributed import Client

    _check_scheduler_answers(scheduler)
    timeout, workers_s = _package.SCHEDULER_TIMEOUT_S, _package.WORKERS_TIMEOUT_S
    client = Client(scheduler, timeout=timeout)
    try:
        client.wait_for_workers(1, timeout=workers_s)
    except TimeoutError:
        client.close()
        raise ParameterError(
            "scheduler",
            f"{SCHEDULER_HINT} with at least one worker (none joined within {workers_s} s)",
            scheduler,
        ) from None
    return client


def _check_scheduler_answers(scheduler: str) -> None:
    """A ParameterError naming ``--scheduler`` unless ``scheduler`` is a ``tcp://`` address
    where something accepts a connection and answers as a Dask scheduler, all within
    ``SCHEDULER_TIMEOUT_S``."""
    import asyncio
    import socket
    import time

    from distributed.comm.addressing import parse_address, parse_host_port

    timeout = _package.SCHEDULER_TIMEOUT_S
    try:
        scheme, location = parse_address(scheduler)
        host, port = parse_host_port(location)
    except (ValueError, TypeError):
        raise ParameterError("scheduler", SCHEDULER_HINT, scheduler) from None
    if scheme != "tcp":
        raise ParameterError(
            "scheduler", f"{SCHEDULER_HINT} (only tcp:// is supported, not {scheme}://)", scheduler
        )
    deadline = time.monotonic() + timeout
    try:
        socket.create_connection((host, port), timeout=timeout).close()
    except OSError as exc:
        raise ParameterError(
            "scheduler",
            f"{SCHEDULER_HINT} (nothing accepted a connection "
            f"there within {timeout} s: {exc.strerror or exc})",
            scheduler,
        ) from None
    try:
        identity = asyncio.run(
            asyncio.wait_for(_identity(scheduler), max(deadline - time.monotonic(), 0.1))
        )
    except (OSError, TimeoutError, ValueError):
        identity = None
    if not (isinstance(identity, dict) and identity.get("type") == "Scheduler"):
        raise ParameterError(
            "scheduler",
            f"{SCHEDULER_HINT} (what listens there did not "
            f"answer as a Dask scheduler within {timeout} s)",
            scheduler,
        )


async def _identity(address: str) -> object:
    """The reply of the Dask server at ``address`` to ``identity``."""
    from distributed.comm import connect as comm_connect

    comm = await comm_connect(address, timeout=_package.SCHEDULER_TIMEOUT_S)
    try:
        await comm.write({"op": "identity", "reply": True})
        return await comm.read()
    finally:
        await comm.close()


def embedded_cluster(workers: int | None, device: str | None) -> LocalCluster:
    """A ``LocalCluster`` of ``workers`` processes (default one per device of
    :func:`embedded_devices`), one thread each, their devices assigned by worker name; its
    Dask logs at this package's logging level if that is INFO or DEBUG, else only errors."""
    from distributed import LocalCluster

    specs = embedded_devices(device)
    n = workers or len(specs)
    level = log.getEffectiveLevel()
    cluster = LocalCluster(
        n_workers=n,
        threads_per_worker=1,
        processes=True,
        dashboard_address=None,  # its HTTP server on any port:
        scheduler_kwargs={"dashboard_address": "127.0.0.1:0"},
        silence_logs=level if level <= logging.INFO else logging.ERROR,
        env={ENV_WORKER_DEVICES: ",".join(specs)},
    )
    log.info("embedded cluster: %d workers, devices %s", n, ",".join(specs))
    return cluster
