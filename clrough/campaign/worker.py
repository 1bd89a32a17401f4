"""What a Dask worker runs: one task (a draw of a case) simulated on its device, into the store.

Each worker process keeps its :class:`clrough.device.Device` (context and compiled programs)
and its last case's :class:`clrough.simulate.Simulation` (its buffers) across tasks.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING

from ..errors import ParameterError
from ..scan_names import CENTRE
from .spec import task_seed

if TYPE_CHECKING:
    from ..device import Device
    from ..simulate import Simulation
    from ..store import Store

ENV_WORKER_DEVICES = "CLROUGH_WORKER_DEVICES"  # an embedded cluster's device specs, by name
# one Device (context + compiled programs) per worker process
_WORKER_DEVICES: dict[str | None, Device] = {}
# the last case's Simulation: its buffers serve the case's next draws
_WORKER_SIMULATION: dict[tuple, Simulation] = {}


def run_task(task: dict, root: str | Path, device_spec: str | None = None) -> str:
    """Simulate one draw of a case on this worker's device and store it, unless another
    sweep holds its claim; returns ``"computed"``, ``"done"`` or ``"claimed"``, or
    ``"failed: <why>"`` for a refusal (bad input: a ParameterError, no OpenCL platform),
    which would fail again: returned, not raised, so Dask neither retries nor logs it."""
    from ..store import Store

    store = Store(root)
    try:
        with store.held(task) as mine:
            return _compute(task, store, device_spec) if mine else "claimed"
    except OSError as exc:  # the store is not writable from this worker
        return f"failed: {store.draws}: {exc.strerror or exc}"


def _compute(task: dict, store: Store, device_spec: str | None) -> str:
    """:func:`run_task` of a task this process holds the claim of."""
    from ..device import NoPlatformError

    if store.status(task) == "done":  # finished by another sweep since this one looked
        return "done"
    try:
        seed = task_seed(task)
        run = _simulation_for(task, _device_for_this_worker(device_spec)).run(seed)
        store.write(
            task,
            run.d0[0],
            {"summary": run.summary, "task_seed": seed},
            contacts=run.contacts[0],
            tilt=None if run.tilt is None else {k: v[0] for k, v in run.tilt.items()},
        )
        return "computed"
    except (ParameterError, NoPlatformError) as exc:
        return f"failed: {exc}"


def _device_for_this_worker(spec: str | None) -> Device:
    from distributed import get_worker

    from ..device import Device

    if spec is None:
        assigned = os.environ.get(ENV_WORKER_DEVICES, "").split(",")
        name = get_worker().name
        if isinstance(name, int) and assigned[0]:
            spec = assigned[name % len(assigned)]
    if spec not in _WORKER_DEVICES:
        _WORKER_DEVICES[spec] = Device(spec)
    return _WORKER_DEVICES[spec]


def _simulation_for(task: dict, device: Device) -> Simulation:
    """A one-draw Simulation of the task's case, the worker's last one if it is the same case
    (fresh pages are slow to touch: reused buffers make a case's later draws faster)."""
    from ..model import POINTS_PER_SHORTEST_WAVELENGTH, Model, extra_values, model_options
    from ..simulate import Simulation
    from ..surface.form import SliderForm

    dof = task.get("slider_dof", "fixed"), tuple(task.get("load_point", CENTRE))
    points = task.get("points_per_wavelength", POINTS_PER_SHORTEST_WAVELENGTH)
    extras, form = extra_values(task), task.get("slider_form", "flat")
    key = (
        task["alpha"],
        task["b"],
        task["L_tilde"],
        task["kL_factor"],
        points,
        task["fft"],
        task["scan"],
        *dof,
        form,
        *extras.items(),
        device,
    )
    if key not in _WORKER_SIMULATION:
        _WORKER_SIMULATION.clear()  # free the last case's buffers before planning this one
        model = Model.from_dimensionless(
            task["alpha"],
            task["b"],
            task["L_tilde"],
            kL_factor=task["kL_factor"],
            points_per_wavelength=points,
            **model_options(extras),
        )
        _WORKER_SIMULATION[key] = Simulation(
            model,
            draws=1,
            device=device,
            fft=task["fft"],
            scan=task["scan"],
            slider_dof=dof[0],
            load_point=dof[1],
            slider_form=SliderForm(form, extras.get("R_tilde")),
        )
    return _WORKER_SIMULATION[key]
