"""A campaign's results store: one content-addressed, checksummed file per finished draw.

Layout of a store folder::

    draws/<key>.npz   d0 (float32, positions), contacts (int32, positions x 2) if any, the
                      tilted slider's arrays if any (clrough.case.TILT_FILES), and meta
                      (JSON: task, per-draw statistics, device, timings, checksum)
    campaign.json     the tasks of the campaign last swept into the store: readers return
                      exactly their draws, and report the other files as foreign
    summary.csv       one row per (alpha, b, L_tilde), rebuilt by clrough.results.collect()
    failures.log      tasks that failed in the last sweep, with their cause (removed when a
                      sweep starts)
    draws/<key>.claim a draw being computed (host, pid, time): a second sweep on the store
                      leaves it to the first; a claim whose process is gone is taken over

``key`` hashes the task's parameters, seed, draw and ``RESULT_VERSION``: a change of code that
changes results bumps ``RESULT_VERSION``, so old files are never mistaken for new ones. Each
file is written under a temporary name, synced and renamed, so a crash leaves either the whole
file or none; a file that is truncated or whose checksum does not match is reported as
corrupt and recomputed, never used.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import socket
import time
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from .analysis import moments, tilt_summary
from .case import MOMENTS, TILT_FILES, Case
from .errors import ParameterError
from .io import write_bytes

CAMPAIGN = "campaign.json"  # the tasks whose draws the store holds
FAILURES = "failures.log"  # the failures of the last sweep
CLAIM_STALE_S = 24 * 3600  # a claim made on another host is taken over after this long
RESULT_VERSION = 2  # bump when a code change alters the d0 a task produces (2: smooth grid, dx = L/Ls)


NOT_RESULT_AFFECTING = ("scan",)  # both scan methods give the same d0, bit for bit


def task_key(task: dict) -> str:
    """Content hash (hex, 24 characters) of a task's result-affecting fields."""
    fields = {k: v for k, v in task.items() if k not in NOT_RESULT_AFFECTING}
    blob = json.dumps({**fields, "result_version": RESULT_VERSION}, sort_keys=True)
    return hashlib.sha256(blob.encode()).hexdigest()[:24]


def _checksum(*arrays: np.ndarray) -> str:
    h = hashlib.sha256()
    for a in arrays:
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()


@dataclass(frozen=True)
class StoredDraw:
    """One stored draw: d0 (float32, positions), contacts (int32, positions x 2) or None,
    meta, and the tilted slider's arrays (:data:`clrough.case.TILT_FILES`) or None."""

    d0: np.ndarray
    contacts: np.ndarray | None
    meta: dict
    tilt: dict[str, np.ndarray] | None = None

    def arrays(self) -> list[np.ndarray]:
        """Its arrays in the order of their checksum."""
        return [self.d0, *([] if self.contacts is None else [self.contacts]),
                *(self.tilt[name] for name in TILT_FILES if self.tilt)]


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
        """Record the campaign whose draws this store holds (``campaign.json``): readers
        return exactly its tasks' draws and report every other file."""
        write_bytes(self.root / CAMPAIGN, json.dumps({"campaign": name, "tasks": tasks},
                                                     indent=1).encode())

    def tasks(self) -> list[dict] | None:
        """The recorded campaign's tasks, or None for a store without ``campaign.json``."""
        try:
            return json.loads((self.root / CAMPAIGN).read_text())["tasks"]
        except FileNotFoundError:
            return None
        except (OSError, ValueError, KeyError, TypeError) as exc:
            raise ParameterError(CAMPAIGN, "as `clrough sweep` writes it", str(self.root)) \
                from exc

    def write(self, task: dict, d0: ArrayLike, meta: dict, contacts: ArrayLike | None = None,
              tilt: dict[str, ArrayLike] | None = None) -> None:
        """Store one finished draw atomically (``tilt``: the tilted slider's arrays)."""
        self.draws.mkdir(parents=True, exist_ok=True)
        draw = StoredDraw(np.asarray(d0, np.float32),
                          None if contacts is None else np.asarray(contacts, np.int32), meta,
                          None if tilt is None else {name: np.asarray(tilt[name], dtype)
                                                     for name, (_, dtype) in TILT_FILES.items()})
        arrays = {"d0": draw.d0, **({} if draw.contacts is None else {"contacts": draw.contacts}),
                  **(draw.tilt or {})}
        meta = {**meta, "task": task, "key": task_key(task), "result_version": RESULT_VERSION,
                "checksum": _checksum(*draw.arrays())}
        buffer = io.BytesIO()
        np.savez(buffer, meta=np.array(json.dumps(meta)), **arrays)
        write_bytes(self.path(task), buffer.getvalue())

    def read(self, path: str | Path, task: dict | None = None) -> StoredDraw:
        """A stored draw; CorruptResult if it is not whole (or, given the ``task`` it should
        hold, if it holds another)."""
        try:
            with np.load(path, allow_pickle=False) as f:
                tilt = ({name: f[name] for name in TILT_FILES}
                        if all(name in f.files for name in TILT_FILES) else None)
                draw = StoredDraw(f["d0"], f["contacts"] if "contacts" in f.files else None,
                                  json.loads(str(f["meta"])), tilt)
        except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile) as exc:
            raise CorruptResult(f"{path}: unreadable ({exc})") from exc
        meta = draw.meta
        if meta.get("checksum") != _checksum(*draw.arrays()) or Path(path).stem != meta.get("key"):
            raise CorruptResult(f"{path}: checksum or key mismatch")
        if task is not None and (meta.get("task") != task or meta["key"] != task_key(task)):
            raise CorruptResult(f"{path}: holds another task than its name says")
        return draw

    def claim(self, task: dict) -> bool:
        """Claim ``task`` for this process: True, or False if a live process holds it.

        The claim file is made whole under a temporary name and linked into place, which
        fails if it exists: of two sweeps, one claims. A claim is stale when its process is
        gone (same host) or older than ``CLAIM_STALE_S`` (another host); then it is taken.
        """
        path = self.path(task).with_suffix(".claim")
        self.draws.mkdir(parents=True, exist_ok=True)
        mine = path.with_name(f".{path.name}.{socket.gethostname()}-{os.getpid()}")
        mine.write_text(json.dumps({"host": socket.gethostname(), "pid": os.getpid(),
                                    "time": time.time()}))
        try:
            for _ in range(2):
                try:
                    os.link(mine, path)
                    return True
                except FileExistsError:
                    if not _stale(path):
                        return False
                    path.unlink(missing_ok=True)
            return False
        finally:
            mine.unlink()

    def release(self, task: dict) -> None:
        """Remove this process's claim of ``task``."""
        path = self.path(task).with_suffix(".claim")
        if _holder(path) == (socket.gethostname(), os.getpid()):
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
        """``(draws, rejected)``: every readable stored draw of this result version, and of
        the store's campaign when it has one (``campaign.json``), in key order; and the reasons of the other files: not whole, of another result
        version, or of no task of the campaign (never used: they must not mix with these)."""
        if not self.draws.is_dir():
            raise ParameterError("DIR", "a campaign store (a folder with draws/)", str(self.root))
        tasks = self.tasks()
        expected = None if tasks is None else {task_key(t): t for t in tasks}
        draws, corrupt = [], []
        for path in sorted(self.draws.glob("*.npz")):
            try:
                draw = self.read(path)
                version = draw.meta.get("result_version")
                if version != RESULT_VERSION:
                    corrupt.append(f"{path}: stale, result version {version} (this clrough "
                                   f"writes {RESULT_VERSION})")
                    continue
                if expected is not None and path.stem not in expected:
                    corrupt.append(f"{path}: foreign, not a task of this store's campaign")
                    continue
                if expected is not None and draw.meta.get("task") != expected[path.stem]:
                    raise CorruptResult(f"{path}: holds another task than its name says")
            except CorruptResult as exc:
                corrupt.append(str(exc))
                continue
            draws.append(draw)
        return draws, corrupt


def _holder(path: Path) -> tuple[str, int] | None:
    """``(host, pid)`` of a claim file, or None if it is gone or unreadable."""
    try:
        claim = json.loads(path.read_text())
        return claim["host"], claim["pid"]
    except (OSError, ValueError, KeyError, TypeError):
        return None


def _stale(path: Path) -> bool:
    """Whether the claim at ``path`` is left by a process that is gone."""
    try:
        claim = json.loads(path.read_text())
        host, pid, made = claim["host"], int(claim["pid"]), float(claim["time"])
    except FileNotFoundError:
        return True
    except (OSError, ValueError, KeyError, TypeError):
        return True  # written whole before linking: unreadable means damaged
    if host != socket.gethostname():
        return time.time() - made > CLAIM_STALE_S
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    except PermissionError:
        return False
    try:  # a killed process whose parent died too may linger as a zombie: it is gone
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] == "Z"
    except (OSError, IndexError):
        return False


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
