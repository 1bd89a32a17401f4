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

Every case must have a plateau in its PSD (kL < kl): cases whose L_tilde is too small for
that are skipped, like those past ``max_Ls``. Tasks come in a deterministic order: grids in
file order, then alpha, b, L_tilde as listed, then draws. Task draw ``k`` of a case uses the
seed ``task_seed(task)`` with draw index 0, so ``clrough simulate --seed <task_seed>
--draws 1`` reproduces it alone.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import tomllib
from dataclasses import dataclass
from importlib.resources import files
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .errors import ParameterError
from .fft import BACKENDS
from .scan import METHODS, SLIDER_DOFS
from .scan.tilt import CENTRE, check_load_point

if TYPE_CHECKING:
    from .device import Device
    from .simulate import Simulation

TOP_KEYS = {"draws", "seed", "fft", "scan", "kL_factor", "slider_dof", "load_point",
            "constraints", "grid"}
CONSTRAINT_KEYS = {"max_Ls"}
AXES = ("alpha", "b", "L_tilde")
RANGE_KEYS = {"start", "stop", "num", "spacing"}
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
    if str(source) in BUILTIN:
        text, name = (files("clrough.campaigns") / f"{source}.toml").read_text(), str(source)
    else:
        try:
            text, name = Path(source).read_text(), str(source)
        except OSError as exc:
            raise ParameterError("CAMPAIGN", f"a TOML file or one of {BUILTIN}", str(source)) \
                from exc
    try:
        spec = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(name, f"valid TOML ({exc})") from exc
    return parse_campaign(spec, name)


def parse_campaign(spec: dict, name: str = "campaign") -> Campaign:
    """Validate a campaign dict (from TOML) and expand its grids; errors name the key."""
    _no_unknown(spec, TOP_KEYS, name)
    constraints = spec.get("constraints", {})
    _no_unknown(constraints, CONSTRAINT_KEYS, f"{name}: constraints")
    draws = _integer(spec.get("draws", 15), f"{name}: draws", 1)
    seed = _integer(spec.get("seed", 0), f"{name}: seed", 0)
    max_Ls = _integer(constraints.get("max_Ls", 17000), f"{name}: constraints.max_Ls", 2)
    kL_factor = spec.get("kL_factor", 1.0)
    if not isinstance(kL_factor, (int, float)) or kL_factor < 0:
        raise ParameterError(f"{name}: kL_factor", "a number >= 0", kL_factor)
    fft, scan = spec.get("fft", "scipy"), spec.get("scan", "pruned")
    if fft not in BACKENDS:
        raise ParameterError(f"{name}: fft", f"one of {BACKENDS}", fft)
    if scan not in METHODS:
        raise ParameterError(f"{name}: scan", f"one of {METHODS}", scan)
    slider_dof = spec.get("slider_dof", "fixed")
    if slider_dof not in SLIDER_DOFS:
        raise ParameterError(f"{name}: slider_dof", f"one of {SLIDER_DOFS}", slider_dof)
    load_point = check_load_point(spec.get("load_point", CENTRE), f"{name}: load_point")
    grids = spec.get("grid")
    if not isinstance(grids, list) or not grids:
        raise ParameterError(f"{name}: grid", "one or more [[grid]] tables with alpha, b, L_tilde")
    cases, skipped = [], []
    for g, grid in enumerate(grids):
        where = f"{name}: grid[{g}]"
        _no_unknown(grid, set(AXES), where)
        axes = [_axis(grid, axis, where) for axis in AXES]
        grid_cases = [(a, b, L) for a in axes[0] for b in axes[1] for L in axes[2]]
        for case in grid_cases:
            if case in cases or case in [s[:3] for s in skipped]:
                continue
            reason = _violation(case, kL_factor, max_Ls)
            if reason:
                skipped.append((*case, reason))
            else:
                cases.append(case)
        if not any(case in cases for case in grid_cases):
            raise ParameterError(where, "a grid with at least one case meeting the constraints"
                                 f" (kL < kl, L/dx_max < max_Ls={max_Ls}); none does")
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


def _axis(grid: dict, axis: str, where: str) -> list[float]:
    """The values of one axis: a number, a list of numbers, or {start, stop, num, spacing}."""
    key = f"{where}.{axis}"
    if axis not in grid:
        raise ParameterError(key, "given (a number, a list, or {start, stop, num})")
    value = grid[axis]
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return [float(value)]
    if isinstance(value, list):
        if not value or not all(isinstance(v, (int, float)) for v in value):
            raise ParameterError(key, "a non-empty list of numbers", value)
        return [float(v) for v in value]
    if isinstance(value, dict):
        _no_unknown(value, RANGE_KEYS, key)
        start, stop = value.get("start"), value.get("stop")
        num = _integer(value.get("num", 0), f"{key}.num", 1)
        spacing = value.get("spacing", "linear")
        if not all(isinstance(v, (int, float)) for v in (start, stop)) or start > stop:
            raise ParameterError(key, "a range with numbers start <= stop (it is empty)", value)
        if spacing not in ("linear", "log") or (spacing == "log" and start <= 0):
            raise ParameterError(f"{key}.spacing", "linear, or log with start > 0", spacing)
        points = (np.geomspace if spacing == "log" else np.linspace)(start, stop, num)
        return [float(np.round(v, 10)) for v in points]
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
    sweep holds its claim; returns ``"computed"``, ``"done"`` or ``"claimed"``."""
    from .store import Store
    store = Store(root)
    if not store.claim(task):
        return "claimed"
    try:
        if store.status(task) == "done":  # finished by another sweep since this one looked
            return "done"
        seed = task_seed(task)
        run = _simulation_for(task, _device_for_this_worker(device_spec)).run(seed)
        store.write(task, run.d0[0], {"summary": run.summary, "task_seed": seed},
                    contacts=run.contacts[0],
                    tilt=None if run.tilt is None else {k: v[0] for k, v in run.tilt.items()})
        return "computed"
    finally:
        store.release(task)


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
    """What a :func:`sweep` did: draws in all, already stored, recomputed (their causes),
    failed (``(task, cause)``), computed, left to another sweep; wall time, s."""

    total: int
    skipped_done: int
    recomputed: list[str]
    failures: list[tuple[dict, str]]
    seconds: float
    computed: int = 0
    claimed: int = 0  # left to another sweep that was computing them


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

    The embedded cluster's Dask logs are shown at this module's logging level if that is
    INFO or DEBUG (``clrough -v``), else only its errors.
    """
    import time

    from distributed import Client, LocalCluster, as_completed
    from tqdm import tqdm

    from .results import collect
    from .store import Store, task_key
    store = Store(out)
    store.root.mkdir(parents=True, exist_ok=True)
    tasks = campaign.tasks()
    store.scope(campaign.name, tasks)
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
    if todo:
        if scheduler:
            cluster, client = None, Client(scheduler)
            log.info("scheduler %s", scheduler)
        else:
            specs = worker_devices() if device is None else [device]
            n = workers or len(specs)
            level = log.getEffectiveLevel()
            cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                   dashboard_address=None,
                                   silence_logs=level if level <= logging.INFO else logging.ERROR,
                                   env={ENV_WORKER_DEVICES: ",".join(specs)})
            client = Client(cluster)
            log.info("embedded cluster: %d workers, devices %s", n, ",".join(specs))
        try:
            futures = {client.submit(run_task, task, str(store.root.resolve()), device,
                                     key=f"clrough-draw-{task_key(task)}", retries=1): task
                       for task in todo}
            bar = tqdm(total=len(tasks), initial=len(tasks) - len(todo), unit="draw",
                       desc="sweep", disable=None if progress else True)
            for future in as_completed(futures):
                if future.status == "error":
                    failures.append((futures[future], repr(future.exception())))
                    _log_failure(store.root, *failures[-1])
                else:
                    outcomes.append(future.result())
                bar.update()
            bar.close()
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
    collect(store.root)
    return SweepReport(total=len(tasks), skipped_done=len(tasks) - len(todo),
                       recomputed=recomputed, failures=failures,
                       seconds=time.perf_counter() - start,
                       computed=outcomes.count("computed"), claimed=outcomes.count("claimed"))


def _log_failure(root: str | Path, task: dict, cause: str) -> None:
    with open(Path(root) / "failures.log", "a") as f:
        f.write(json.dumps({"task": task, "cause": cause}) + "\n")
