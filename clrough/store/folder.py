"""The store folder: its marker and scope (``campaign.json``), the files a sweep replaces
(``summary.csv``, ``failures.log``: only clrough's own), and :class:`Store`, its draws.

``RESULT_VERSION`` is read from :mod:`clrough.store` when used, so that setting it there
takes effect.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
from pathlib import Path

from numpy.typing import ArrayLike

from .. import store as _package  # its settings, read when used
from ..errors import ParameterError
from ..io import STORE_MARKER, read_json, read_regular, write_bytes
from ..model import CASE_AXES
from ..target import Target
from .claims import claim, held, release
from .draws import STORE_SCHEMA, CorruptResult, StoredDraw, read_draw, task_key, write_draw

CAMPAIGN = STORE_MARKER  # the store's marker, and the tasks whose draws it holds
FAILURES = "failures.log"  # the failures of the last sweep
SUMMARY = "summary.csv"  # one row per case, rebuilt from the draws
STORE_FORMAT = "clrough store"  # campaign.json's "format"


def _is_real(value: object) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def _is_count(value: object) -> bool:
    return isinstance(value, int) and not isinstance(value, bool) and value >= 0


def _is_text(value: object) -> bool:
    return isinstance(value, str)


def _is_point(value: object) -> bool:
    return isinstance(value, list) and len(value) == 2 and all(map(_is_real, value))


TASK_FIELDS = {
    "alpha": _is_real,
    "b": _is_real,
    "L_tilde": _is_real,
    "draw": _is_count,
    "seed": _is_count,
    "kL_factor": _is_real,
    "fft": _is_text,
    "scan": _is_text,
}
TILT_TASK_FIELDS = {"slider_dof": _is_text, "load_point": _is_point}  # both or neither
GRID_TASK_FIELDS = {"points_per_wavelength": _is_count}  # only when not the paper's 12
CASE_TASK_FIELDS = {
    "slider_form": _is_text,  # each only where the campaign gives it
    **dict.fromkeys(CASE_AXES, _is_real),
}


def is_task(task: object) -> bool:
    """Whether ``task`` is a task as :meth:`clrough.campaign.Campaign.tasks` makes them:
    exactly the fields of :data:`TASK_FIELDS` (and of :data:`TILT_TASK_FIELDS`, or none of
    them; and :data:`GRID_TASK_FIELDS`, or not; any of :data:`CASE_TASK_FIELDS`), each of
    its type."""
    if not isinstance(task, dict):
        return False
    fields = {
        **TASK_FIELDS,
        **(TILT_TASK_FIELDS if "slider_dof" in task else {}),
        **(GRID_TASK_FIELDS if "points_per_wavelength" in task else {}),
        **{k: ok for k, ok in CASE_TASK_FIELDS.items() if k in task},
    }
    return task.keys() == fields.keys() and all(ok(task[k]) for k, ok in fields.items())


def store_schema(record: object) -> int | None:
    """The store schema of a ``campaign.json`` value, or None if clrough did not write it:
    ``{"format": "clrough store", "schema": N, "campaign": name, "tasks": [task, ...]}``
    (schema 1: ``campaign`` and ``tasks`` alone; a campaign with a target standard error
    also has ``"target"``, :meth:`clrough.target.Target.as_dict`), every task as
    :func:`is_task` says."""
    if not (
        isinstance(record, dict)
        and isinstance(record.get("campaign"), str)
        and isinstance(record.get("tasks"), list)
        and all(map(is_task, record["tasks"]))
    ):
        return None
    if record.keys() == {"campaign", "tasks"}:
        return 1
    if (
        record.keys() - {"target"} == {"format", "schema", "campaign", "tasks"}
        and record["format"] == STORE_FORMAT
        and _is_count(record["schema"])
        and _is_target(record.get("target"))
    ):
        return record["schema"]
    return None


def _is_target(record: object) -> bool:
    """Whether ``record`` is absent (None) or a target as :class:`Target` records it."""
    try:
        return record is None or bool(Target.from_dict(record))
    except ParameterError:
        return False


STORE_HINT = (
    f"a campaign store, a folder whose {CAMPAIGN} clrough wrote (store schema {STORE_SCHEMA})"
)


class Store:
    """The results of a campaign in folder ``root``."""

    def __init__(self, root: str | Path) -> None:
        self.root = Path(root)
        self.draws = self.root / "draws"

    def path(self, task: dict) -> Path:
        """The file of ``task``'s draw, ``draws/<key>.npz`` (whether or not it exists)."""
        return self.draws / f"{task_key(task)}.npz"

    def scope(self, name: str, tasks: list[dict], target: Target | None = None) -> None:
        """Record the campaign whose draws this store holds (``campaign.json``, with the
        store's marker, and its ``target`` if it has one): readers return exactly its
        tasks' draws and report every other file."""
        record = {
            "format": STORE_FORMAT,
            "schema": STORE_SCHEMA,
            "campaign": name,
            "tasks": tasks,
            **({"target": target.as_dict()} if target else {}),
        }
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
            raise ParameterError(
                name, f"{STORE_HINT} ({_schema_text(path, schema)})", str(self.root)
            )
        return record["tasks"]

    def target(self) -> Target | None:
        """The target standard error of the store's campaign (None: it has none), from its
        ``campaign.json`` validated whole (:meth:`tasks`)."""
        self.tasks()
        record = read_json(self.root / CAMPAIGN).get("target")
        return None if record is None else Target.from_dict(record)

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
                raise ParameterError(
                    name,
                    f"a store whose {file} clrough wrote (this one it did not: move it away first)",
                    str(path),
                )

    def write(
        self,
        task: dict,
        d0: ArrayLike,
        meta: dict,
        contacts: ArrayLike | None = None,
        tilt: dict[str, ArrayLike] | None = None,
    ) -> None:
        """Store one finished draw atomically (``tilt``: the tilted slider's arrays), its
        checksum over its meta and arrays (:func:`clrough.store.draws.write_draw`)."""
        self.draws.mkdir(parents=True, exist_ok=True)
        write_draw(self.path(task), task, d0, meta, contacts, tilt)

    def read(self, path: str | Path, task: dict | None = None) -> StoredDraw:
        """A stored draw; CorruptResult if it is not whole, or, given the ``task`` it should
        hold, if it holds another (:func:`clrough.store.draws.read_draw`)."""
        return read_draw(path, task)

    def claim_path(self, task: dict) -> Path:
        """The claim file of ``task``'s draw, ``draws/<key>.claim``."""
        return self.path(task).with_suffix(".claim")

    def claim(self, task: dict) -> bool:
        """Claim ``task`` for this process: True, or False if a live holder has it
        (:func:`clrough.store.claims.claim`: of two sweeps, one claims; a stale claim is
        taken)."""
        return claim(self.claim_path(task))

    def held(self, task: dict) -> contextlib.AbstractContextManager[bool]:
        """Claim ``task`` for a ``with`` block (:func:`clrough.store.claims.held`): True, and
        the claim renewed every ``CLAIM_RENEW_S`` until the block ends, then released; or
        False, if a live holder has it."""
        return held(self.claim_path(task))

    def release(self, task: dict) -> None:
        """Remove this process's claim of ``task``."""
        release(self.claim_path(task))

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
                if version != _package.RESULT_VERSION:
                    corrupt.append(
                        f"{path}: stale, result version {version} (this clrough "
                        f"writes {_package.RESULT_VERSION})"
                    )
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


SUMMARY_HEADS = (
    b"alpha,b,L_tilde,N,delta_z,draws,",  # before the extra axes' columns
    ",".join(["alpha", "b", "L_tilde", "slider_form", *CASE_AXES, "N,delta_z,draws,"]).encode(),
)
"""The first columns of each summary.csv clrough has written."""


def _is_summary(data: bytes) -> bool:
    """Whether ``data`` is a summary.csv as clrough writes it (its first columns)."""
    return data.startswith(SUMMARY_HEADS)


def _is_failures_log(data: bytes) -> bool:
    """Whether ``data`` is a failures.log as clrough writes it: JSON lines of a task and
    its cause."""
    try:
        lines = [json.loads(line) for line in data.decode().splitlines()]
    except (ValueError, RecursionError):
        return False
    return all(isinstance(line, dict) and line.keys() == {"task", "cause"} for line in lines)
