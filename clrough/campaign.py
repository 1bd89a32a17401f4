"""Campaigns: a grid of (alpha, b, L_tilde) cases, one task per draw, run on Dask distributed.

A campaign file (TOML)::

    draws = 3              # draws per case, >= 1
    seed = 0               # campaign seed
    # fft = "vkfft"        # optional: FFT backend (default "scipy", on every worker: the
    #                      #   same bits wherever a draw runs); scan = "brute" (default "pruned")
    # kL_factor = 1.0      # optional: kL = kL_factor / L

    [constraints]          # optional; cases that break one are skipped
    max_Ls = 17000         # L/dx_max, dx_max = 1/(12 ks), must stay below this (the paper's limit)

    [[grid]]               # one or more grids; each is the product of its three axes
    alpha = [3.2, 4.0]                                      # a list of values ...
    b = 0.46                                                # ... one value ...
    L_tilde = {start = 10, stop = 20, num = 2, spacing = "log"}   # ... or a range
    # (``L`` is accepted for ``L_tilde``, as the command line's ``--L``)

Every value must lie in the model's domain (``clrough.model.check_alpha`` and the others:
finite numbers, not booleans), or the file is refused naming its key. Every case must also
have a plateau in its PSD (kL < kl): cases whose L_tilde is too small for that are skipped,
like those past ``max_Ls``. A campaign holds at most ``MAX_CASES`` cases (counted from the
axes' lengths before any is expanded) and ``MAX_TASKS`` draws in all; its file at most
``MAX_FILE_BYTES``. Tasks come in a deterministic order: grids in
file order, then alpha, b, L_tilde as listed, then draws. Task draw ``k`` of a case uses the
seed ``task_seed(task)`` with draw index 0, so ``clrough simulate --seed <task_seed>
--draws 1`` reproduces it alone.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import logging
import math
import os
import tomllib
from dataclasses import dataclass
from importlib.resources import files
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .errors import ParameterError
from .fft import BACKENDS
from .model import check_alpha, check_b, check_kL_factor, check_L_tilde
from .scan import METHODS, SLIDER_DOFS
from .scan.tilt import CENTRE, check_load_point

if TYPE_CHECKING:
    from distributed import Client

    from .device import Device
    from .simulate import Simulation
    from .store import Store

TOP_KEYS = {"draws", "seed", "fft", "scan", "kL_factor", "slider_dof", "load_point",
            "constraints", "grid"}
CONSTRAINT_KEYS = {"max_Ls"}
AXES = ("alpha", "b", "L_tilde")
AXIS_ALIASES = {"L": "L_tilde"}  # the command line's spelling
RANGE_KEYS = {"start", "stop", "num", "spacing"}
MAX_CASES = 10_000  # cases of a campaign (the paper's: 190)
MAX_TASKS = 100_000  # draws of a campaign in all, one Dask task each (the paper's: 2850)
MAX_FILE_BYTES = 1 << 20  # a campaign file
BUILTIN = ("paper", "paper-small", "paper-small-tilt")

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Campaign:
    """An expanded campaign: its cases, draws per case and settings."""

    name: str
    cases: tuple[tuple[float, float, float], ...]  # (alpha, b, L_tilde)
    skipped: tuple[tuple[float, float, float, str], ...]  # (alpha, b, L_tilde, reason)
    draws: int
    seed: int
    fft: str = "scipy"
    scan: str = "pruned"
    kL_factor: float = 1.0
    slider_dof: str = "fixed"
    load_point: tuple[float, float] = CENTRE

    def tasks(self) -> list[dict]:
        """One dict per (case, draw), in the campaign's deterministic order (a tilted
        campaign's tasks also name the slider's freedom and load point)."""
        tilt = ({"slider_dof": "tilt", "load_point": list(self.load_point)}
                if self.slider_dof == "tilt" else {})
        return [{"alpha": a, "b": b, "L_tilde": L, "draw": d, "seed": self.seed,
                 "kL_factor": self.kL_factor, "fft": self.fft, "scan": self.scan, **tilt}
                for a, b, L in self.cases for d in range(self.draws)]


def task_seed(task: dict) -> int:
    """The 64-bit seed of one task's surfaces, from the campaign seed, case and draw."""
    blob = json.dumps([task["seed"], task["alpha"], task["b"], task["L_tilde"], task["draw"]])
    return int.from_bytes(hashlib.sha256(blob.encode()).digest()[:8], "little")


def load_campaign(source: str | Path) -> Campaign:
    """A :class:`Campaign` from a TOML file path or a built-in name (``paper``, ``paper-small``)."""
    allowed = f"a TOML file (UTF-8, at most {MAX_FILE_BYTES >> 10} KiB) or one of {BUILTIN}"
    if str(source) in BUILTIN:
        text, name = (files("clrough.campaigns") / f"{source}.toml").read_text(), str(source)
    else:
        name = str(source)
        try:
            if not Path(source).is_file():  # not a folder, nor /dev/zero
                raise ParameterError("CAMPAIGN", allowed, name)
            with open(source, "rb") as f:
                data = f.read(MAX_FILE_BYTES + 1)
            if len(data) > MAX_FILE_BYTES:
                raise ParameterError("CAMPAIGN", allowed, name)
            text = data.decode("utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise ParameterError("CAMPAIGN", allowed, name) from exc
    try:
        spec = tomllib.loads(text)
    except (tomllib.TOMLDecodeError, RecursionError) as exc:
        raise ParameterError(name, f"valid TOML ({exc})") from None
    return parse_campaign(spec, name)


def parse_campaign(spec: dict, name: str = "campaign") -> Campaign:
    """Validate a campaign dict (from TOML) and expand its grids; errors name the key."""
    _no_unknown(spec, TOP_KEYS, name)
    constraints = spec.get("constraints", {})
    _no_unknown(constraints, CONSTRAINT_KEYS, f"{name}: constraints")
    draws = _integer(spec.get("draws", 15), f"{name}: draws", 1)
    seed = _integer(spec.get("seed", 0), f"{name}: seed", 0)
    max_Ls = _integer(constraints.get("max_Ls", 17000), f"{name}: constraints.max_Ls", 2)
    kL_factor = check_kL_factor(spec.get("kL_factor", 1.0), f"{name}: kL_factor")
    if draws > MAX_TASKS:
        raise ParameterError(f"{name}: draws", f"an integer in [1, {MAX_TASKS}]", draws)
    fft, scan = spec.get("fft", "scipy"), spec.get("scan", "pruned")
    if fft not in BACKENDS:
        raise ParameterError(f"{name}: fft", f"one of {BACKENDS}", fft)
    if scan not in METHODS:
        raise ParameterError(f"{name}: scan", f"one of {METHODS}", scan)
    slider_dof = spec.get("slider_dof", "fixed")
    if slider_dof not in SLIDER_DOFS:
        raise ParameterError(f"{name}: slider_dof", f"one of {SLIDER_DOFS}", slider_dof)
    if "load_point" in spec and slider_dof != "tilt":
        raise ParameterError(f"{name}: load_point", 'given only with slider_dof = "tilt"',
                             spec["load_point"])
    load_point = check_load_point(spec.get("load_point", CENTRE), f"{name}: load_point")
    grids = spec.get("grid")
    if not isinstance(grids, list) or not grids:
        raise ParameterError(f"{name}: grid", "one or more [[grid]] tables with alpha, b, L_tilde")
    wheres = [f"{name}: grid[{g}]" for g in range(len(grids))]
    tables = [_grid_table(grid, where) for grid, where in zip(grids, wheres)]
    counted = 0  # closed form: no axis is expanded before the campaign's size is known
    for table, where in zip(tables, wheres):
        counted += math.prod(_axis_length(table[axis], f"{where}.{axis}") for axis in AXES)
        if counted > MAX_CASES:
            raise ParameterError(f"{name}: grid", f"grids of at most {MAX_CASES} cases in all "
                                 f"(up to {where.rsplit(': ', 1)[-1]}: {counted})")
    cases, skipped, accepted, seen = [], [], set(), set()  # sets: no quadratic search
    for table, where in zip(tables, wheres):
        axes = [_axis(table, axis, where) for axis in AXES]
        kept = 0
        for case in itertools.product(*axes):
            if case not in seen:  # duplicates run once
                seen.add(case)
                reason = _violation(case, kL_factor, max_Ls)
                if reason:
                    skipped.append((*case, reason))
                else:
                    cases.append(case)
                    accepted.add(case)
            kept += case in accepted
        if not kept:
            listed = set(itertools.product(*axes))
            why = next((r for *case, r in reversed(skipped) if tuple(case) in listed), "")
            raise ParameterError(where, "a grid with at least one case meeting the constraints"
                                 f" (kL < kl, L/dx_max < max_Ls={max_Ls}); none does"
                                 + (f" (one: {why})" if why else ""))
    if len(cases) * draws > MAX_TASKS:
        raise ParameterError(f"{name}: draws", f"at most {MAX_TASKS // len(cases)} for "
                             f"{len(cases)} cases (at most {MAX_TASKS} draws in all)", draws)
    return Campaign(name=name, cases=tuple(cases), skipped=tuple(skipped), draws=draws,
                    seed=seed, fft=fft, scan=scan, kL_factor=float(kL_factor),
                    slider_dof=slider_dof, load_point=load_point)


def _no_unknown(table: object, allowed: set[str], where: str) -> None:
    if not isinstance(table, dict):
        raise ParameterError(where, "a table")
    unknown = sorted(set(table) - allowed)
    if unknown:
        raise ParameterError(f"{where}.{unknown[0]}",
                             f"one of the known keys {sorted(allowed)} (unknown key)")


def _integer(value: object, where: str, minimum: int) -> int:
    if not isinstance(value, int) or isinstance(value, bool) or value < minimum:
        raise ParameterError(where, f"an integer >= {minimum}", value)
    return value


CHECKS = {"alpha": check_alpha, "b": check_b, "L_tilde": check_L_tilde}  # the model's domain


def _grid_table(grid: object, where: str) -> dict:
    """A ``[[grid]]`` table with its axes under their names (``L`` read as ``L_tilde``)."""
    _no_unknown(grid, set(AXES) | set(AXIS_ALIASES), where)
    table = dict(grid)
    for alias, axis in AXIS_ALIASES.items():
        if alias in table:
            if axis in table:
                raise ParameterError(f"{where}.{alias}", f"given without {axis} (the same "
                                     "axis)")
            table[axis] = table.pop(alias)
    for axis in AXES:
        if axis not in table:
            raise ParameterError(f"{where}.{axis}", "given (a number, a list, or "
                                 "{start, stop, num})")
    return table


def _axis_length(value: object, key: str) -> int:
    """How many values an axis lists, from its form alone (``num`` of a range)."""
    if isinstance(value, list):
        return len(value)
    if isinstance(value, dict):
        _no_unknown(value, RANGE_KEYS, key)
        return _integer(value.get("num", 0), f"{key}.num", 1)
    return 1


def _axis(grid: dict, axis: str, where: str) -> list[float]:
    """The values of one axis, each in the model's domain: a number, a list of numbers, or
    {start, stop, num, spacing} (its size checked by :func:`_axis_length` first)."""
    key = f"{where}.{axis}"
    value, check = grid[axis], CHECKS[axis]
    if isinstance(value, list):
        if not value:
            raise ParameterError(key, "a non-empty list of numbers", value)
        return [check(v, f"{key}[{i}]") for i, v in enumerate(value)]
    if isinstance(value, dict):
        num = _axis_length(value, key)
        start = check(value.get("start"), f"{key}.start")
        stop = check(value.get("stop"), f"{key}.stop")
        spacing = value.get("spacing", "linear")
        if start > stop:
            raise ParameterError(key, "a range with start <= stop (it is empty)", value)
        if spacing not in ("linear", "log"):
            raise ParameterError(f"{key}.spacing", "linear or log", spacing)
        points = (np.geomspace if spacing == "log" else np.linspace)(start, stop, num)
        # rounded to 10 decimals for tidy keys, but for a tiny value that would round to 0
        tidy = [float(np.round(v, 10)) for v in points]
        return [check(t if t > 0 else float(v), key) for t, v in zip(tidy, points)]
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return [check(value, key)]
    raise ParameterError(key, "a number, a list of numbers, or {start, stop, num}", value)


def _violation(case: tuple[float, float, float], kL_factor: float, max_Ls: int) -> str | None:
    """Why a case breaks the constraints, or None."""
    from .model import Model
    alpha, b, L = case
    try:
        points = Model.from_dimensionless(alpha, b, L, kL_factor=kL_factor).L_over_dx_max
    except ParameterError as exc:
        return str(exc)
    return None if points < max_Ls else f"L/dx_max={points:.0f} >= max_Ls={max_Ls}"


# --- running on Dask ------------------------------------------------------------------------

ENV_WORKER_DEVICES = "CLROUGH_WORKER_DEVICES"
# one Device (context + compiled programs) per worker process
_WORKER_DEVICES: dict[str | None, Device] = {}
# the last case's Simulation: its buffers serve the case's next draws
_WORKER_SIMULATION: dict[tuple, Simulation] = {}


def worker_devices() -> list[str]:
    """Device specs for an embedded cluster: one worker per GPU, one for the CPU device."""
    import pyopencl as cl

    from .device import all_devices
    devices = all_devices()
    gpus = [str(i) for i, d in enumerate(devices) if d.type & cl.device_type.GPU]
    cpus = [str(i) for i, d in enumerate(devices) if d.type & cl.device_type.CPU]
    return gpus + cpus[:1]


def _device_for_this_worker(spec: str | None) -> Device:
    from distributed import get_worker

    from .device import Device
    if spec is None:
        assigned = os.environ.get(ENV_WORKER_DEVICES, "").split(",")
        name = get_worker().name
        if isinstance(name, int) and assigned[0]:
            spec = assigned[name % len(assigned)]
    if spec not in _WORKER_DEVICES:
        _WORKER_DEVICES[spec] = Device(spec)
    return _WORKER_DEVICES[spec]


def run_task(task: dict, root: str | Path, device_spec: str | None = None) -> str:
    """Simulate one draw of a case on this worker's device and store it, unless another
    sweep holds its claim; returns ``"computed"``, ``"done"`` or ``"claimed"``, or
    ``"failed: <why>"`` for a refusal (bad input: a ParameterError, no OpenCL platform),
    which would fail again: returned, not raised, so Dask neither retries nor logs it."""
    from .store import Store
    store = Store(root)
    try:
        with store.held(task) as mine:
            return _compute(task, store, device_spec) if mine else "claimed"
    except OSError as exc:  # the store is not writable from this worker
        return f"failed: {store.draws}: {exc.strerror or exc}"


def _compute(task: dict, store: Store, device_spec: str | None) -> str:
    """:func:`run_task` of a task this process holds the claim of."""
    from .device import NoPlatformError
    if store.status(task) == "done":  # finished by another sweep since this one looked
        return "done"
    try:
        seed = task_seed(task)
        run = _simulation_for(task, _device_for_this_worker(device_spec)).run(seed)
        store.write(task, run.d0[0], {"summary": run.summary, "task_seed": seed},
                    contacts=run.contacts[0],
                    tilt=None if run.tilt is None else {k: v[0] for k, v in run.tilt.items()})
        return "computed"
    except (ParameterError, NoPlatformError) as exc:
        return f"failed: {exc}"


def probe(device: str | None, fft: str, where: str = "fft") -> None:
    """Refuse (ParameterError, NoPlatformError) what would fail every task of a sweep here:
    a ``device`` spec that names no device (or no OpenCL platform at all), environment
    variables that name no device or kernel shape (:func:`clrough.device.check_environment`),
    an FFT backend that is not installed. Cheap: no context is made, no program built."""
    from .device import check_environment, find_device
    from .fft import check_backend
    check_environment()
    if device is not None:
        find_device(device)
    check_backend(fft, where)


def embedded_devices(device: str | None) -> list[str]:
    """The device specs of an embedded cluster's workers: ``device`` for all; else the one
    ``$CLROUGH_DEVICE`` or ``$PYOPENCL_CTX`` names (as an index, as ``--device``); else
    :func:`worker_devices`."""
    from .device import ENV_DEVICE, ENV_PYOPENCL, all_devices, find_device
    if device is not None:
        return [device]
    if any(os.environ.get(name, "").strip() for name in (ENV_DEVICE, ENV_PYOPENCL)):
        return [str(all_devices().index(find_device()))]
    return worker_devices()


def _simulation_for(task: dict, device: Device) -> Simulation:
    """A one-draw Simulation of the task's case, the worker's last one if it is the same case
    (fresh pages are slow to touch: reused buffers make a case's later draws faster)."""
    from .model import Model
    from .simulate import Simulation
    dof = task.get("slider_dof", "fixed"), tuple(task.get("load_point", CENTRE))
    key = (task["alpha"], task["b"], task["L_tilde"], task["kL_factor"], task["fft"],
           task["scan"], *dof, device)
    if key not in _WORKER_SIMULATION:
        _WORKER_SIMULATION.clear()  # free the last case's buffers before planning this one
        model = Model.from_dimensionless(task["alpha"], task["b"], task["L_tilde"],
                                         kL_factor=task["kL_factor"])
        _WORKER_SIMULATION[key] = Simulation(model, draws=1, device=device, fft=task["fft"],
                                             scan=task["scan"], slider_dof=dof[0],
                                             load_point=dof[1])
    return _WORKER_SIMULATION[key]


@dataclass
class SweepReport:
    """What a :func:`sweep` did: draws in all, already stored (before it, or by another
    sweep while it ran), recomputed (their causes), failed (``(task, cause)``), computed,
    left to another sweep; wall time, s. ``skipped_done + computed + claimed +
    len(failures) == total``."""

    total: int
    skipped_done: int
    recomputed: list[str]
    failures: list[tuple[dict, str]]
    seconds: float
    computed: int = 0
    claimed: int = 0  # left to another sweep that was computing them


SCHEDULER_TIMEOUT_S = 10  # for a --scheduler to answer (connection and handshake)
WORKERS_TIMEOUT_S = 30  # for a --scheduler to have at least one worker


def check_store_folder(out: str | Path) -> Path:
    """``out`` as a Path if a store can be made or resumed there, else a ParameterError
    naming ``--out``: a folder path where files can be written (a probe folder is made and
    removed; :func:`clrough.io.check_output_path`), new, empty, or a store clrough wrote
    (:meth:`clrough.store.Store.tasks`: of this store schema, or of schema 1, which the
    sweep upgrades) whose ``summary.csv`` and ``failures.log`` are its own
    (:meth:`clrough.store.Store.check_own_files`): nothing of the user's is replaced."""
    from .io import check_output_path
    from .store import STORE_SCHEMA, Store
    root = check_output_path(out, "--out", inside=True)
    if root.is_dir() and any(root.iterdir()):
        store = Store(root)
        try:
            store.tasks("--out", schemas=(1, STORE_SCHEMA))
        except ParameterError as exc:
            raise ParameterError("--out", f"a new or empty folder, or {exc.allowed}",
                                 str(out)) from None
        store.check_own_files("--out")
    return root


def check_workers(workers: object, scheduler: str | None) -> int | None:
    """The embedded cluster's worker count (None: the default), or a ParameterError naming
    ``--workers``: an integer in [1, 4 x cores], and only without ``--scheduler``."""
    if workers is None:
        return None
    if scheduler:
        raise ParameterError("--workers", "given only without --scheduler (a running "
                             "cluster has its own workers)", workers)
    most = 4 * (os.cpu_count() or 1)
    if not (isinstance(workers, int) and not isinstance(workers, bool)
            and 1 <= workers <= most):
        raise ParameterError("--workers", f"an integer in [1, {most}]", workers)
    return workers


def connect(scheduler: str) -> Client:
    """A Dask Client of the scheduler at ``scheduler``, or a ParameterError naming
    ``--scheduler``: an address ``tcp://host:port`` (or ``host:port``; the only protocol
    supported) where a Dask scheduler answers within ``SCHEDULER_TIMEOUT_S``
    (:func:`_identity`: a listener that accepts and stays silent is refused in time) and
    has at least one worker within ``WORKERS_TIMEOUT_S``."""
    import asyncio
    import socket
    import time

    from distributed import Client
    from distributed.comm.addressing import parse_address, parse_host_port
    allowed = "the address of a running Dask scheduler, tcp://host:port"
    try:
        scheme, location = parse_address(scheduler)
        host, port = parse_host_port(location)
    except (ValueError, TypeError):
        raise ParameterError("--scheduler", allowed, scheduler) from None
    if scheme != "tcp":
        raise ParameterError("--scheduler", f"{allowed} (only tcp:// is supported, not "
                             f"{scheme}://)", scheduler)
    deadline = time.monotonic() + SCHEDULER_TIMEOUT_S
    try:
        socket.create_connection((host, port), timeout=SCHEDULER_TIMEOUT_S).close()
    except OSError as exc:
        raise ParameterError("--scheduler", f"{allowed} (nothing accepted a connection there "
                             f"within {SCHEDULER_TIMEOUT_S} s: {exc.strerror or exc})",
                             scheduler) from None
    try:
        identity = asyncio.run(asyncio.wait_for(_identity(scheduler),
                                                max(deadline - time.monotonic(), 0.1)))
    except (OSError, TimeoutError, ValueError):
        identity = None
    if not (isinstance(identity, dict) and identity.get("type") == "Scheduler"):
        raise ParameterError("--scheduler", f"{allowed} (what listens there did not answer "
                             f"as a Dask scheduler within {SCHEDULER_TIMEOUT_S} s)",
                             scheduler)
    client = Client(scheduler, timeout=SCHEDULER_TIMEOUT_S)
    try:
        client.wait_for_workers(1, timeout=WORKERS_TIMEOUT_S)
    except TimeoutError:
        client.close()
        raise ParameterError("--scheduler", f"{allowed} with at least one worker (none "
                             f"joined within {WORKERS_TIMEOUT_S} s)", scheduler) from None
    return client


async def _identity(address: str) -> object:
    """The reply of the Dask server at ``address`` to ``identity``."""
    from distributed.comm import connect as comm_connect
    comm = await comm_connect(address, timeout=SCHEDULER_TIMEOUT_S)
    try:
        await comm.write({"op": "identity", "reply": True})
        return await comm.read()
    finally:
        await comm.close()


def sweep(campaign: Campaign, out: str | Path, scheduler: str | None = None,
          workers: int | None = None, device: str | None = None,
          progress: bool = True) -> SweepReport:
    """Run every unfinished task of ``campaign`` into the store at ``out``; rebuild summary.csv.

    Parameters
    ----------
    campaign : Campaign
    out : path
        The store folder (on a cluster: a path every worker can write).
    scheduler : str, optional
        Address of a running Dask scheduler (``tcp://host:port``); default an embedded
        ``LocalCluster`` with :func:`worker_devices` workers (or ``workers`` of them).
    device : str, optional
        Device spec for every worker (default: each worker's own, see ``worker_devices``).
    progress : bool
        A progress bar on stderr (only if stderr is a terminal).

    Before anything is written: the store folder (:func:`check_store_folder`), the workers
    (:func:`check_workers`), the scheduler (:func:`connect`) and what every task needs
    (:func:`probe`: here for the embedded cluster, on every worker of a running one) are
    checked; a refusal is one ParameterError. A task refused on its worker (a case that does
    not fit its memory) is a failure, not retried. ``failures.log`` lists the failures of the
    last sweep only.

    The embedded cluster's Dask logs are shown at this module's logging level if that is
    INFO or DEBUG (``clrough -v``), else only its errors.
    """
    import time

    from distributed import Client, LocalCluster, as_completed
    from tqdm import tqdm

    from .io import WriteError
    from .results import collect
    from .store import FAILURES, Store, task_key
    root = check_store_folder(out)
    workers = check_workers(workers, scheduler)
    client = connect(scheduler) if scheduler else None
    cluster = None
    try:
        if client is None:
            probe(device, campaign.fft, f"{campaign.name}: fft")
        else:
            for result in client.run(_probe_here, device, campaign.fft,
                                     f"{campaign.name}: fft").values():
                if result is not None:
                    raise ParameterError(*result)
        store = Store(root)  # nothing is written before this point
        try:
            store.draws.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise WriteError(store.draws, exc) from exc
        tasks = campaign.tasks()
        store.scope(campaign.name, tasks)
        (store.root / FAILURES).unlink(missing_ok=True)  # the last sweep's
        todo, recomputed = [], []
        for task in tasks:
            status = store.status(task)
            if status.startswith("corrupt"):
                recomputed.append(status)
                log.warning("%s; recomputing", status)
            if status != "done":
                todo.append(task)
        start = time.perf_counter()
        failures, outcomes = [], []
        log.info("%s: %d of %d draws to compute", campaign.name, len(todo), len(tasks))
        if todo and client is None:
            specs = embedded_devices(device)
            n = workers or len(specs)
            level = log.getEffectiveLevel()
            cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                   dashboard_address=None,  # its HTTP server on any port:
                                   scheduler_kwargs={"dashboard_address": "127.0.0.1:0"},
                                   silence_logs=level if level <= logging.INFO else logging.ERROR,
                                   env={ENV_WORKER_DEVICES: ",".join(specs)})
            client = Client(cluster)
            log.info("embedded cluster: %d workers, devices %s", n, ",".join(specs))
        elif todo:
            log.info("scheduler %s", scheduler)
        if todo:
            futures = {client.submit(run_task, task, str(store.root.resolve()), device,
                                     key=f"clrough-draw-{task_key(task)}", retries=1): task
                       for task in todo}
            bar = tqdm(total=len(tasks), initial=len(tasks) - len(todo), unit="draw",
                       desc="sweep", disable=None if progress else True)
            for future in as_completed(futures):
                outcome = ("failed: " + repr(future.exception()) if future.status == "error"
                           else future.result())
                if outcome.startswith("failed: "):
                    failures.append((futures[future], outcome.removeprefix("failed: ")))
                    _log_failure(store.root, *failures[-1])
                else:
                    outcomes.append(outcome)
                bar.update()
            bar.close()
    finally:
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()
    collect(store.root)
    return SweepReport(total=len(tasks),
                       skipped_done=len(tasks) - len(todo) + outcomes.count("done"),
                       recomputed=recomputed, failures=failures,
                       seconds=time.perf_counter() - start,
                       computed=outcomes.count("computed"), claimed=outcomes.count("claimed"))


def _probe_here(device: str | None, fft: str, where: str) -> tuple | None:
    """:func:`probe` on a worker: None, or the refusal's (name, allowed, value)."""
    from .device import NoPlatformError
    try:
        probe(device, fft, where)
    except ParameterError as exc:
        return exc.name, exc.allowed, exc.value
    except NoPlatformError as exc:
        return "--device", f"on a worker with an OpenCL platform ({exc})", None
    return None


def _log_failure(root: str | Path, task: dict, cause: str) -> None:
    from .store import FAILURES
    try:
        with open(Path(root) / FAILURES, "a") as f:
            f.write(json.dumps({"task": task, "cause": cause}) + "\n")
    except OSError as exc:
        log.warning("%s: not written (%s)", Path(root) / FAILURES, exc.strerror or exc)
