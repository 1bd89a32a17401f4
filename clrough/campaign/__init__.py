"""Campaigns: a grid of (alpha, b, L_tilde) cases (and extra axes), one task per draw, run on
Dask distributed.

A campaign file (TOML)::

    draws = 3              # draws per case, >= 1
    seed = 0               # campaign seed
    # fft = "vkfft"        # optional: FFT backend (default "scipy", on every worker: the
    #                      #   same bits wherever a draw runs); scan = "brute" (default "pruned")
    # kL_factor = 1.0      # optional: kL = kL_factor / L
    # points_per_wavelength = 12  # optional: dx_max = 1/(P ks), an integer in [4, 64]; tasks
    #                      #   (and store keys) name it only when it is not 12

    [constraints]          # optional; cases that break one are skipped
    max_Ls = 17000         # L/dx_max, dx_max = 1/(P ks), must stay below this (the paper's limit)

    [[grid]]               # one or more grids; each is the product of its three axes
    alpha = [3.2, 4.0]                                      # a list of values ...
    b = 0.46                                                # ... one value ...
    L_tilde = {start = 10, stop = 20, num = 2, spacing = "log"}   # ... or a range
    # (``L`` is accepted for ``L_tilde``, as the command line's ``--L``)

Beyond (alpha, b, L_tilde), a grid may sweep the axes of ``clrough.model.CASE_AXES``
(``docs/curved.md``), each a one-line registration (``clrough.model.register_axis``):
``R_tilde`` (a curved slider's radius, with the top-level ``slider_form = "sphere"``,
``"cylinder-x"`` or ``"cylinder-y"``: then every grid gives it), ``slider_alpha``,
``slider_b``, ``slider_rq`` (a slider unlike its track; 0: smooth). A case is then
``(alpha, b, L_tilde, *one value per extra axis the campaign uses)``, None where its grid
does not give it; a task, its seed (``task_seed``) and its store key name an extra axis, or
the form, only where given: a campaign without them has the tasks, seeds and keys it always
had. A store groups its draws by the whole case; ``--case`` names the extras as
``ALPHA,B,L_TILDE,R_tilde=10``.

Every value must lie in the model's domain (``clrough.model.check_alpha`` and the others:
finite numbers, not booleans), or the file is refused naming its key. Every case must also
have a plateau in its PSD (kL < kl): cases whose L_tilde is too small for that are skipped,
like those past ``max_Ls``. A campaign holds at most ``MAX_CASES`` cases (counted from the
axes' lengths before any is expanded) and ``MAX_TASKS`` draws in all; its file at most
``MAX_FILE_BYTES``. Tasks come in a deterministic order: grids in
file order, then alpha, b, L_tilde as listed, then draws. Task draw ``k`` of a case uses the
seed ``task_seed(task)`` with draw index 0, so ``clrough simulate --seed <task_seed>
--draws 1`` reproduces it alone.

Modules: ``spec`` (campaign files, built-ins, validation, task expansion: no OpenCL),
``worker`` (what a Dask worker runs: one task into the store), ``cluster`` (devices and
backends probed, a scheduler's connection, the embedded cluster), ``runner`` (:func:`sweep`:
the tasks run into the store). Every public name is here.
"""

from .cluster import (
    SCHEDULER_TIMEOUT_S,
    WORKERS_TIMEOUT_S,
    check_workers,
    connect,
    embedded_cluster,
    embedded_devices,
    probe,
    probe_everywhere,
    worker_devices,
)
from .spec import (
    AXES,
    BUILTIN,
    CHECKS,
    MAX_CASES,
    MAX_FILE_BYTES,
    MAX_TASKS,
    TOP_KEYS,
    Campaign,
    load_campaign,
    parse_campaign,
    task_seed,
)
from .runner import SweepReport, check_store_folder, sweep
from .worker import ENV_WORKER_DEVICES, run_task

__all__ = [
    "AXES",
    "BUILTIN",
    "CHECKS",
    "ENV_WORKER_DEVICES",
    "MAX_CASES",
    "MAX_FILE_BYTES",
    "MAX_TASKS",
    "SCHEDULER_TIMEOUT_S",
    "TOP_KEYS",
    "WORKERS_TIMEOUT_S",
    "Campaign",
    "SweepReport",
    "check_store_folder",
    "check_workers",
    "connect",
    "embedded_cluster",
    "embedded_devices",
    "load_campaign",
    "parse_campaign",
    "probe",
    "probe_everywhere",
    "run_task",
    "sweep",
    "task_seed",
    "worker_devices",
]
