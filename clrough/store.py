"""A campaign's results store: one content-addressed, checksummed file per finished draw.

Layout of a store folder::

    draws/<key>.npz   d0 (float32, positions), contacts (int32, positions x 2) if any, the
                      tilted slider's arrays if any (clrough.case.TILT_FILES), and meta
                      (JSON: task, per-draw statistics, device, timings, checksum)
    campaign.json     the store's marker (``"format": "clrough store"``, ``"schema"``) and
                      the tasks of the campaign last swept into it: readers return exactly
                      their draws, and report the other files as foreign
    summary.csv       one row per (alpha, b, L_tilde), rebuilt by clrough.results.collect()
    failures.log      tasks that failed in the last sweep, with their cause (removed when a
                      sweep starts)
    draws/<key>.claim a draw being computed (host, pid; a lease): a second sweep on the
                      store leaves it to the first; a claim whose process is gone (same
                      host), or that its holder has not renewed for ``CLAIM_LEASE_S``
                      (any host: it renews it every ``CLAIM_RENEW_S``), is taken over

A folder is a store only if its ``campaign.json`` is one clrough wrote, validated whole
(:meth:`Store.tasks`): a folder holding any other ``campaign.json`` is refused, so its files
are never replaced or removed; neither are a ``summary.csv`` or ``failures.log`` of another
shape than clrough's (:meth:`Store.check_own_files`). A store of schema 1 (before the marker:
``campaign.json`` of exactly ``campaign`` and ``tasks``) is resumed by a sweep, which marks it.

``key`` hashes the task's parameters, seed, draw and ``RESULT_VERSION``: a change of code that
changes results bumps ``RESULT_VERSION``, so old files are never mistaken for new ones. Each
file is written under a temporary name, synced and renamed, so a crash leaves either the whole
file or none; a file that is truncated or whose checksum does not match is reported as
corrupt and recomputed, never used.
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import json
import logging
import math
import os
import socket
import threading
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from .analysis import moments, tilt_summary
from .case import MOMENTS, TILT_FILES, Case
from .errors import ParameterError
from .io import open_regular, read_json, read_npz, read_regular, write_bytes

log = logging.getLogger(__name__)

CAMPAIGN = "campaign.json"  # the store's marker, and the tasks whose draws it holds
FAILURES = "failures.log"  # the failures of the last sweep
SUMMARY = "summary.csv"  # one row per case, rebuilt from the draws
STORE_FORMAT = "clrough store"  # campaign.json's "format"
STORE_SCHEMA = 2  # campaign.json's "schema" (1: unmarked, before it)
CLAIM_LEASE_S = 300  # a claim its holder has not renewed for this long is stale, on any host
CLAIM_RENEW_S = 60  # how often a holder renews its claim (touches its time)
CLAIM_MAX_BYTES = 4096  # a claim file, as clrough writes it, is far smaller
RESULT_VERSION = 2  # bump when a code change alters the d0 a task produces (2: smooth grid, dx = L/Ls)


NOT_RESULT_AFFECTING = ("scan",)  # both scan methods give the same d0, bit for bit


def task_key(task: dict) -> str:
    """Content hash (hex, 24 characters) of a task's result-affecting fields."""
    fields = {k: v for k, v in task.items() if k not in NOT_RESULT_AFFECTING}
    blob = json.dumps({**fields, "result_version": RESULT_VERSION}, sort_keys=True)
    return hashlib.sha256(blob.encode()).hexdigest()[:24]


def _is_real(value: object) -> bool:
    return (isinstance(value, (int, float)) and not isinstance(value, bool)
            and math.isfinite(value))


def _is_count(value: object) -> bool:
    return isinstance(value, int) and not isinstance(value, bool) and value >= 0


def _is_text(value: object) -> bool:
    return isinstance(value, str)


def _is_point(value: object) -> bool:
    return isinstance(value, list) and len(value) == 2 and all(map(_is_real, value))


TASK_FIELDS = {"alpha": _is_real, "b": _is_real, "L_tilde": _is_real, "draw": _is_count,
               "seed": _is_count, "kL_factor": _is_real, "fft": _is_text, "scan": _is_text}
TILT_TASK_FIELDS = {"slider_dof": _is_text, "load_point": _is_point}  # both or neither


def is_task(task: object) -> bool:
    """Whether ``task`` is a task as :meth:`clrough.campaign.Campaign.tasks` makes them:
    exactly the fields of :data:`TASK_FIELDS` (and of :data:`TILT_TASK_FIELDS`, or none of
    them), each of its type."""
    if not isinstance(task, dict):
        return False
    fields = {**TASK_FIELDS, **(TILT_TASK_FIELDS if "slider_dof" in task else {})}
    return task.keys() == fields.keys() and all(ok(task[k]) for k, ok in fields.items())


def store_schema(record: object) -> int | None:
    """The store schema of a ``campaign.json`` value, or None if clrough did not write it:
    ``{"format": "clrough store", "schema": N, "campaign": name, "tasks": [task, ...]}``
    (schema 1: ``campaign`` and ``tasks`` alone), every task as :func:`is_task` says."""
    if not (isinstance(record, dict) and isinstance(record.get("campaign"), str)
            and isinstance(record.get("tasks"), list) and all(map(is_task, record["tasks"]))):
        return None
    if record.keys() == {"campaign", "tasks"}:
        return 1
    if (record.keys() == {"format", "schema", "campaign", "tasks"}
            and record["format"] == STORE_FORMAT and _is_count(record["schema"])):
        return record["schema"]
    return None


STORE_HINT = (f"a campaign store, a folder whose {CAMPAIGN} clrough wrote (store schema "
              f"{STORE_SCHEMA})")


ARRAYS = {"d0": ((), np.float32), "contacts": ((2,), np.int32), **TILT_FILES}
"""A stored draw's arrays: trailing shape after (positions,), dtype."""


def _checksum(meta: dict, arrays: dict[str, np.ndarray]) -> str:
    """SHA-256 of everything a draw's readers use: the canonical JSON of ``meta`` (but its
    checksum) and each array's name, dtype, shape and bytes, in name order."""
    h = hashlib.sha256(json.dumps({k: v for k, v in meta.items() if k != "checksum"},
                                  sort_keys=True).encode())
    for name in sorted(arrays):
        array = np.ascontiguousarray(arrays[name])
        h.update(f"\n{name} {array.dtype.str} {array.shape}\n".encode())
        h.update(array.tobytes())
    return h.hexdigest()


@dataclass(frozen=True)
class StoredDraw:
    """One stored draw: d0 (float32, positions), contacts (int32, positions x 2) or None,
    meta, and the tilted slider's arrays (:data:`clrough.case.TILT_FILES`) or None."""

    d0: np.ndarray
    contacts: np.ndarray | None
    meta: dict
    tilt: dict[str, np.ndarray] | None = None


UNREADABLE = (OSError, ValueError, KeyError, RecursionError)
"""What reading a damaged draw raises: OSError (:class:`clrough.io.UnsafeFile`: a damaged
archive or member), ValueError (meta that is not JSON), a meta without a key (KeyError) or
nested past Python's limit (RecursionError)."""


class CorruptResult(Exception):
    """A stored draw that cannot be read back whole."""


class Store:
    """The results of a campaign in folder ``root``."""

    def __init__(self, root: str | Path) -> None:
        self.root = Path(root)
        self.draws = self.root / "draws"

    def path(self, task: dict) -> Path:
        """The file of ``task``'s draw, ``draws/<key>.npz`` (whether or not it exists)."""
        return self.draws / f"{task_key(task)}.npz"

    def scope(self, name: str, tasks: list[dict]) -> None:
        """Record the campaign whose draws this store holds (``campaign.json``, with the
        store's marker): readers return exactly its tasks' draws and report every other
        file."""
        record = {"format": STORE_FORMAT, "schema": STORE_SCHEMA, "campaign": name,
                  "tasks": tasks}
        write_bytes(self.root / CAMPAIGN, json.dumps(record, indent=1).encode())

    def tasks(self, name: str = "DIR", schemas: tuple[int, ...] = (STORE_SCHEMA,)) -> list[dict]:
        """The tasks of the store's campaign, from its ``campaign.json`` validated whole
        (:func:`store_schema`: one of ``schemas``), else a ParameterError naming ``name``."""
        path, record, schema = self.root / CAMPAIGN, None, None
        try:
            record = read_json(path)
            schema = store_schema(record)
        except (OSError, ValueError, RecursionError):
            pass
        if schema not in schemas:
            raise ParameterError(name, f"{STORE_HINT} ({_schema_text(path, schema)})",
                                 str(self.root))
        return record["tasks"]

    def check_own_files(self, name: str = "DIR") -> None:
        """A ParameterError naming ``name`` unless the ``summary.csv`` and ``failures.log``
        that a sweep or collect replaces or removes are absent or of clrough's shape (a CSV
        of its columns; lines of ``{"task", "cause"}``): a user's file is never lost."""
        for file, ours in ((SUMMARY, _is_summary), (FAILURES, _is_failures_log)):
            path = self.root / file
            if not os.path.lexists(path):
                continue
            try:
                own = ours(read_regular(path))
            except (OSError, ValueError):
                own = False
            if not own:
                raise ParameterError(name, f"a store whose {file} clrough wrote (this one "
                                     "it did not: move it away first)", str(path))

    def write(self, task: dict, d0: ArrayLike, meta: dict, contacts: ArrayLike | None = None,
              tilt: dict[str, ArrayLike] | None = None) -> None:
        """Store one finished draw atomically (``tilt``: the tilted slider's arrays), its
        checksum over its meta and arrays."""
        self.draws.mkdir(parents=True, exist_ok=True)
        given = {"d0": d0, "contacts": contacts, **(tilt or {})}
        arrays = {name: np.asarray(given[name], ARRAYS[name][1]) for name in ARRAYS
                  if given.get(name) is not None}
        meta = json.loads(json.dumps({**meta, "task": task, "key": task_key(task),
                                      "result_version": RESULT_VERSION,
                                      "schema": STORE_SCHEMA}))  # as read back
        meta["checksum"] = _checksum(meta, arrays)
        buffer = io.BytesIO()
        np.savez(buffer, meta=np.array(json.dumps(meta)), **arrays)
        write_bytes(self.path(task), buffer.getvalue())

    def read(self, path: str | Path, task: dict | None = None) -> StoredDraw:
        """A stored draw; CorruptResult if it is not whole (:func:`_check_draw`), or, given
        the ``task`` it should hold, if it holds another. Never blocks on a FIFO, never
        trusts an array's header (:func:`clrough.io.read_npz`)."""
        try:
            arrays = read_npz(path)
            meta = json.loads(str(arrays.pop("meta")))
        except UNREADABLE as exc:
            raise CorruptResult(f"{path}: unreadable ({exc})") from exc
        _check_draw(Path(path), meta, arrays)
        if task is not None and (meta["task"] != task or meta["key"] != task_key(task)):
            raise CorruptResult(f"{path}: holds another task than its name says")
        return StoredDraw(arrays["d0"], arrays.get("contacts"), meta,
                          {name: arrays[name] for name in TILT_FILES} if TILT_FILES.keys()
                          <= arrays.keys() else None)

    def claim_path(self, task: dict) -> Path:
        """The claim file of ``task``'s draw, ``draws/<key>.claim``."""
        return self.path(task).with_suffix(".claim")

    def claim(self, task: dict) -> bool:
        """Claim ``task`` for this process: True, or False if a live holder has it.

        The claim file is made whole under a temporary name and linked into place, which
        fails if it exists: of two sweeps, one claims. A claim is stale when its holder has
        not renewed it for ``CLAIM_LEASE_S`` (by the store's clock: the times of the new
        file and the claim), or its process is gone (same host); then it is taken.
        """
        path = self.claim_path(task)
        self.draws.mkdir(parents=True, exist_ok=True)
        mine = path.with_name(f".{path.name}.{socket.gethostname()}-{os.getpid()}")
        mine.write_text(json.dumps({"host": socket.gethostname(), "pid": os.getpid()}))
        try:
            now = mine.stat().st_mtime
            for _ in range(2):
                try:
                    os.link(mine, path)
                    return True
                except FileExistsError:
                    if not _stale(path, now):
                        return False
                    path.unlink(missing_ok=True)
            return False
        finally:
            mine.unlink()

    @contextlib.contextmanager
    def held(self, task: dict) -> Iterator[bool]:
        """Claim ``task`` (:meth:`claim`) for the block: True, and the claim renewed every
        ``CLAIM_RENEW_S`` by a thread of this process, released when the block ends; or
        False, if a live holder has it."""
        if not self.claim(task):
            yield False
            return
        stop = threading.Event()
        renewer = threading.Thread(target=_renew, args=(self.claim_path(task), stop),
                                   name="clrough-claim", daemon=True)
        renewer.start()
        try:
            yield True
        finally:
            stop.set()
            renewer.join()
            self.release(task)

    def release(self, task: dict) -> None:
        """Remove this process's claim of ``task``."""
        path = self.claim_path(task)
        if _holder(path) == _me():
            path.unlink(missing_ok=True)

    def status(self, task: dict) -> str:
        """``"done"``, ``"missing"`` or ``"corrupt: <why>"`` for a task."""
        path = self.path(task)
        if not path.exists():
            return "missing"
        try:
            self.read(path, task)
        except CorruptResult as exc:
            return f"corrupt: {exc}"
        return "done"

    def contents(self) -> tuple[list[StoredDraw], list[str]]:
        """``(draws, rejected)``: every readable stored draw of this result version and of
        the store's campaign (``campaign.json``), in key order; and the reasons of the other
        files: not whole, of another result version, or of no task of the campaign (never
        used: they must not mix with these). A ParameterError if the folder is no store."""
        expected = {task_key(t): t for t in self.tasks()}
        if not self.draws.is_dir():
            raise ParameterError("DIR", f"{STORE_HINT}, with draws/", str(self.root))
        draws, corrupt = [], []
        for path in sorted(self.draws.glob("*.npz")):
            try:
                draw = self.read(path)
                version = draw.meta.get("result_version")
                if version != RESULT_VERSION:
                    corrupt.append(f"{path}: stale, result version {version} (this clrough "
                                   f"writes {RESULT_VERSION})")
                    continue
                if path.stem not in expected:
                    corrupt.append(f"{path}: foreign, not a task of this store's campaign")
                    continue
                if draw.meta.get("task") != expected[path.stem]:
                    raise CorruptResult(f"{path}: holds another task than its name says")
            except CorruptResult as exc:
                corrupt.append(str(exc))
                continue
            draws.append(draw)
        return draws, corrupt


def _schema_text(path: Path, schema: int | None) -> str:
    """What the ``campaign.json`` at ``path`` of store ``schema`` (None: no store's) is."""
    if not os.path.lexists(path):
        return f"this folder has no {CAMPAIGN}"
    if schema is None:
        return f"this {CAMPAIGN} is not one clrough wrote"
    if schema < STORE_SCHEMA:
        return f"this one is of store schema {schema}: `clrough sweep` upgrades it"
    return f"this one is of store schema {schema}, a newer clrough's"


def _is_summary(data: bytes) -> bool:
    """Whether ``data`` is a summary.csv as clrough writes it (its first columns)."""
    return data.startswith(b"alpha,b,L_tilde,N,delta_z,draws,")


def _is_failures_log(data: bytes) -> bool:
    """Whether ``data`` is a failures.log as clrough writes it: JSON lines of a task and
    its cause."""
    try:
        lines = [json.loads(line) for line in data.decode().splitlines()]
    except (ValueError, RecursionError):
        return False
    return all(isinstance(line, dict) and line.keys() == {"task", "cause"} for line in lines)


def _check_draw(path: Path, meta: object, arrays: dict[str, np.ndarray]) -> None:
    """CorruptResult unless ``meta`` and ``arrays`` are a whole draw of this store schema,
    stored under its key: the checksum over both matches, the arrays are d0 (finite), and
    contacts and the tilted slider's arrays or not, each of its dtype and shape."""
    if not isinstance(meta, dict) or meta.get("schema") != STORE_SCHEMA:
        raise CorruptResult(f"{path}: not of store schema {STORE_SCHEMA} (an older clrough's "
                            "draw, its meta not checksummed, or no draw)")
    if meta.get("checksum") != _checksum(meta, arrays) or path.stem != meta.get("key"):
        raise CorruptResult(f"{path}: checksum or key mismatch")
    extra = arrays.keys() - {"d0", "contacts"}
    if "d0" not in arrays or extra not in (set(), set(TILT_FILES)):
        raise CorruptResult(f"{path}: arrays {sorted(arrays)}, not d0 and its companions")
    try:
        positions = meta["summary"]["grid"]["positions"]
    except (KeyError, TypeError):
        raise CorruptResult(f"{path}: its meta has no summary.grid.positions") from None
    for name, array in arrays.items():
        trailing, dtype = ARRAYS[name]
        if array.dtype != dtype or array.shape != (positions, *trailing):
            raise CorruptResult(f"{path}: {name} is {array.dtype} of shape {array.shape}, not "
                                f"{np.dtype(dtype)} of shape {(positions, *trailing)}")
    if not np.isfinite(arrays["d0"]).all():
        raise CorruptResult(f"{path}: d0 is not finite")


def _me() -> tuple[str, int]:
    """``(host, pid)`` of this process, as its claims name it."""
    return socket.gethostname(), os.getpid()


def _read_claim(path: Path) -> tuple[tuple[str, int], float] | None:
    """``((host, pid), time renewed)`` of a claim file, or None if it is gone or is not a
    regular file of a claim (never blocking on a FIFO)."""
    try:
        with open_regular(path, CLAIM_MAX_BYTES) as f:
            renewed = os.fstat(f.fileno()).st_mtime
            claim = json.loads(f.read())
        return (str(claim["host"]), int(claim["pid"])), renewed
    except (OSError, ValueError, KeyError, TypeError, RecursionError):
        return None


def _holder(path: Path) -> tuple[str, int] | None:
    """``(host, pid)`` of a claim file, or None if it is gone or unreadable."""
    claim = _read_claim(path)
    return None if claim is None else claim[0]


def _renew(path: Path, stop: threading.Event) -> None:
    """Touch this process's claim at ``path`` every ``CLAIM_RENEW_S`` until ``stop``."""
    while not stop.wait(CLAIM_RENEW_S):
        if _holder(path) != _me():  # taken over (this process stalled past the lease)
            return
        try:
            os.utime(path)
        except OSError as exc:
            log.warning("%s: not renewed (%s)", path, exc.strerror or exc)


def _stale(path: Path, now: float) -> bool:
    """Whether the claim at ``path`` is stale at time ``now`` (the store's clock): gone,
    damaged (it was written whole before it was linked), not renewed for
    ``CLAIM_LEASE_S``, or left by a process of this host that is gone."""
    claim = _read_claim(path)
    if claim is None:
        return True
    (host, pid), renewed = claim
    if now - renewed > CLAIM_LEASE_S:
        return True
    return host == socket.gethostname() and not _alive(pid)


def _alive(pid: int) -> bool:
    """Whether process ``pid`` of this host runs (a zombie does not; nor does a pid no
    process can have)."""
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except (ProcessLookupError, OverflowError):
        return False
    except PermissionError:
        return True
    try:  # a killed process whose parent died too may linger as a zombie: it is gone
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except (OSError, IndexError):
        return True


def case_key(task: dict) -> tuple[float, float, float]:
    """``(alpha, b, L_tilde)`` of a task: the case it is a draw of."""
    return (task["alpha"], task["b"], task["L_tilde"])


def cases(root: str | Path) -> tuple[list[Case], list[str]]:
    """``(cases, rejected)``: the store's cases (:class:`clrough.case.Case`), and the reasons
    of the files left out (see :meth:`Store.contents`).

    A case stacks its finished draws in draw order (contacts None if a draw lacks them); its
    summary is the first draw's, with ``params.draws``, ``per_draw``, ``mean``, ``std``,
    ``skew`` and ``timings`` recomputed over all of them, and ``draw_indices`` and
    ``task_seeds`` added.
    """
    draws, rejected = Store(root).contents()
    groups = {}
    for draw in draws:
        groups.setdefault(case_key(draw.meta["task"]), []).append(draw)
    return [_case(sorted(groups[key], key=lambda d: d.meta["task"]["draw"]))
            for key in sorted(groups)], rejected


def _case(members: list[StoredDraw]) -> Case:
    """The Case of one (alpha, b, L_tilde)'s stored draws, in draw order."""
    d0 = np.stack([m.d0 for m in members])
    first = members[0].meta["summary"]
    summary = json.loads(json.dumps(first))
    stats = moments(d0)
    summary["params"]["draws"] = len(members)
    summary["per_draw"] = [dict(zip(stats["per_draw"], v))
                           for v in zip(*stats["per_draw"].values())]
    summary.update({k: stats[k] for k in MOMENTS})
    summary["timings"] = {k: sum(m.meta["summary"]["timings"][k] for m in members)
                          for k in summary["timings"]}
    summary["draw_indices"] = [m.meta["task"]["draw"] for m in members]
    summary["task_seeds"] = [m.meta["task_seed"] for m in members]
    contacts = [m.contacts for m in members]
    tilt = None
    if all(m.tilt is not None for m in members):
        tilt = {name: np.stack([m.tilt[name] for m in members]) for name in TILT_FILES}
        summary["tilt"] = tilt_summary(tilt, first["tilt"]["rq_star_over_lambda0"])
    return Case(d0=d0, summary=summary, tilt=tilt,
                contacts=None if any(c is None for c in contacts) else np.stack(contacts))
