"""A sweep: a campaign's unfinished tasks run on Dask into its results store, in steps (the
store folder checked and opened, the tasks left to do, the cluster, the tasks run, the
report)."""

from __future__ import annotations

import json
import logging
import time
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from ..errors import ParameterError
from .cluster import check_workers, connect, embedded_cluster, probe_everywhere
from .rounds import rounds
from .worker import run_task

if TYPE_CHECKING:
    from distributed import Client

    from ..store import Store
    from .spec import Campaign

log = logging.getLogger(__package__)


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


def check_store_folder(out: str | Path) -> Path:
    """``out`` as a Path if a store can be made or resumed there, else a ParameterError
    naming ``--out``: a folder path where files can be written (a probe folder is made and
    removed; :func:`clrough.io.check_output_path`), new, empty, or a store clrough wrote
    (:meth:`clrough.store.Store.tasks`: of this store schema, or of schema 1, which the
    sweep upgrades) whose ``summary.csv`` and ``failures.log`` are its own
    (:meth:`clrough.store.Store.check_own_files`): nothing of the user's is replaced."""
    from ..io import check_output_path
    from ..store import STORE_SCHEMA, Store

    root = check_output_path(out, "out", inside=True)
    if root.is_dir() and any(root.iterdir()):
        store = Store(root)
        try:
            store.tasks("out", schemas=(1, STORE_SCHEMA))
        except ParameterError as exc:
            raise ParameterError(
                "out", f"a new or empty folder, or {exc.allowed}", str(out)
            ) from None
        store.check_own_files("out")
    return root


def sweep(
    campaign: Campaign,
    out: str | Path,
    scheduler: str | None = None,
    workers: int | None = None,
    device: str | None = None,
    progress: bool = True,
) -> SweepReport:
    """Run every unfinished task of ``campaign`` into the store at ``out``; rebuild summary.csv.

    Parameters
    ----------
    campaign : Campaign
    out : path
        The store folder (on a cluster: a path every worker can write).
    scheduler : str, optional
        Address of a running Dask scheduler (``tcp://host:port``); default an embedded
        ``LocalCluster`` with :func:`~clrough.campaign.worker_devices` workers (or
        ``workers`` of them).
    device : str, optional
        Device spec for every worker (default: each worker's own, see ``worker_devices``).
    progress : bool
        A progress bar on stderr (only if stderr is a terminal).

    Before anything is written: the store folder (:func:`check_store_folder`), the workers
    (:func:`~clrough.campaign.check_workers`), the scheduler (:func:`~clrough.campaign.connect`)
    and what every task needs (:func:`~clrough.campaign.probe_everywhere`) are checked; a
    refusal is one ParameterError. A task refused on its worker (a case that does not fit its
    memory) is a failure, not retried. ``failures.log`` lists the last sweep's failures only.

    A campaign with a target standard error runs in rounds (:func:`clrough.campaign.rounds.
    rounds`): each case's draws up to its next checkpoint, until it stops; a rerun with a
    tighter target reuses the stored draws and adds the rounds it needs.

    The embedded cluster's Dask logs are shown at this package's logging level if that is
    INFO or DEBUG (``clrough -v``), else only its errors.
    """
    from ..results import collect

    root = check_store_folder(out)
    workers = check_workers(workers, scheduler)
    pool = _Pool(connect(scheduler) if scheduler else None, workers, device)
    failures, outcomes, recomputed, tasks, seen = [], [], [], [], set()
    try:
        probe_everywhere(pool.client, device, campaign.fft, f"{campaign.name}: fft")
        store = _open_store(root)  # nothing is written before this point
        start = time.perf_counter()
        for tasks in rounds(campaign, store):
            store.scope(campaign.name, tasks, campaign.target)
            todo, causes = _unfinished(store, [t for t in tasks if _new(t, seen)])
            recomputed += causes
            log.info("%s: %d of %d draws to compute", campaign.name, len(todo), len(tasks))
            if todo:
                failed, done = _run(pool.start(), store, todo, len(tasks), device, progress)
                failures, outcomes = failures + failed, outcomes + done
    finally:
        pool.close()
    collect(store.root)
    computed, claimed = outcomes.count("computed"), outcomes.count("claimed")
    return SweepReport(
        total=len(tasks),
        skipped_done=len(tasks) - computed - claimed - len(failures),
        recomputed=recomputed,
        failures=failures,
        seconds=time.perf_counter() - start,
        computed=computed,
        claimed=claimed,
    )


def _new(task: dict, seen: set[str]) -> bool:
    """Whether ``task`` is not in ``seen`` (its keys), which it is added to."""
    from ..store import task_key

    key = task_key(task)
    fresh = key not in seen
    seen.add(key)
    return fresh


class _Pool:
    """A sweep's Dask client: a running scheduler's (``client``), or that of an embedded
    cluster of ``workers`` workers on ``device``, started when first needed."""

    def __init__(self, client: Client | None, workers: int | None, device: str | None) -> None:
        self.client, self.workers, self.device, self.cluster = client, workers, device, None

    def start(self) -> Client:
        """The client, the embedded cluster started if there is none yet."""
        from distributed import Client

        if self.client is None:
            self.cluster = embedded_cluster(self.workers, self.device)
            self.client = Client(self.cluster)
        return self.client

    def close(self) -> None:
        """Close the client and the embedded cluster, if any."""
        if self.client is not None:
            self.client.close()
        if self.cluster is not None:
            self.cluster.close()


def _open_store(root: Path) -> Store:
    """The store at ``root`` with its ``draws/`` folder, the last sweep's ``failures.log``
    removed (its ``campaign.json`` is written by each round)."""
    from ..io import WriteError
    from ..store import FAILURES, Store

    store = Store(root)
    try:
        store.draws.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise WriteError(store.draws, exc) from exc
    (store.root / FAILURES).unlink(missing_ok=True)  # the last sweep's
    return store


def _unfinished(store: Store, tasks: list[dict]) -> tuple[list[dict], list[str]]:
    """``(todo, recomputed)``: the tasks whose draw is not stored whole, and why each
    corrupt one is recomputed (a warning each)."""
    todo, recomputed = [], []
    for task in tasks:
        status = store.status(task)
        if status.startswith("corrupt"):
            recomputed.append(status)
            log.warning("%s; recomputing", status)
        if status != "done":
            todo.append(task)
    return todo, recomputed


def _run(
    client: Client, store: Store, todo: list[dict], total: int, device: str | None, progress: bool
) -> tuple[list[tuple[dict, str]], list[str]]:
    """Run the ``todo`` tasks (:func:`~clrough.campaign.run_task`, one Dask task each, named
    by its key, retried once on an error) as they complete; ``(failures, outcomes)``:
    the failed tasks with their cause (each logged to ``failures.log`` at once), and the
    others' outcomes."""
    from distributed import as_completed
    from tqdm import tqdm

    from ..store import task_key

    futures = {
        client.submit(
            run_task,
            task,
            str(store.root.resolve()),
            device,
            key=f"clrough-draw-{task_key(task)}",
            retries=1,
        ): task
        for task in todo
    }
    bar = tqdm(
        total=total,
        initial=total - len(todo),
        unit="draw",
        desc="sweep",
        disable=None if progress else True,
    )
    failures, outcomes = [], []
    for future in as_completed(futures):
        outcome = (
            "failed: " + repr(future.exception()) if future.status == "error" else future.result()
        )
        if outcome.startswith("failed: "):
            failures.append((futures[future], outcome.removeprefix("failed: ")))
            _log_failure(store.root, *failures[-1])
        else:
            outcomes.append(outcome)
        bar.update()
    bar.close()
    return failures, outcomes


def _log_failure(root: str | Path, task: dict, cause: str) -> None:
    from ..store import FAILURES

    try:
        with open(Path(root) / FAILURES, "a") as f:
            f.write(json.dumps({"task": task, "cause": cause}) + "\n")
    except OSError as exc:
        log.warning("%s: not written (%s)", Path(root) / FAILURES, exc.strerror or exc)
