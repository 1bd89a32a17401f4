"""One stored draw: its key, its file (``draws/<key>.npz``), written atomically with a checksum
over everything read back, and read back only whole.

``RESULT_VERSION`` is read from :mod:`clrough.store` when used, so that setting it there
takes effect.
"""

from __future__ import annotations

import hashlib
import io
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from .. import store as _package  # its settings, read when used
from ..case import TILT_FILES
from ..io import read_npz, write_bytes

STORE_SCHEMA = 2  # a draw's meta's and campaign.json's "schema" (1: unmarked, before it)
RESULT_VERSION = 2  # bump when a code change alters a task's d0 (2: smooth grid, dx = L/Ls)
NOT_RESULT_AFFECTING = ("scan",)  # both scan methods give the same d0, bit for bit

ARRAYS = {"d0": ((), np.float32), "contacts": ((2,), np.int32), **TILT_FILES}
"""A stored draw's arrays: trailing shape after (positions,), dtype."""

UNREADABLE = (OSError, ValueError, KeyError, RecursionError)
"""What reading a damaged draw raises: OSError (:class:`clrough.io.UnsafeFile`: a damaged
archive or member), ValueError (meta that is not JSON), a meta without a key (KeyError) or
nested past Python's limit (RecursionError)."""


def task_key(task: dict) -> str:
    """Content hash (hex, 24 characters) of a task's result-affecting fields."""
    fields = {k: v for k, v in task.items() if k not in NOT_RESULT_AFFECTING}
    blob = json.dumps({**fields, "result_version": _package.RESULT_VERSION}, sort_keys=True)
    return hashlib.sha256(blob.encode()).hexdigest()[:24]


@dataclass(frozen=True)
class StoredDraw:
    """One stored draw: d0 (float32, positions), contacts (int32, positions x 2) or None,
    meta, and the tilted slider's arrays (:data:`clrough.case.TILT_FILES`) or None."""

    d0: np.ndarray
    contacts: np.ndarray | None
    meta: dict
    tilt: dict[str, np.ndarray] | None = None


class CorruptResult(Exception):
    """A stored draw that cannot be read back whole."""


def write_draw(
    path: Path,
    task: dict,
    d0: ArrayLike,
    meta: dict,
    contacts: ArrayLike | None = None,
    tilt: dict[str, ArrayLike] | None = None,
) -> None:
    """Write one finished draw of ``task`` atomically at ``path`` (``tilt``: the tilted
    slider's arrays), its checksum over its meta and arrays."""
    given = {"d0": d0, "contacts": contacts, **(tilt or {})}
    arrays = {
        name: np.asarray(given[name], ARRAYS[name][1])
        for name in ARRAYS
        if given.get(name) is not None
    }
    meta = json.loads(
        json.dumps(
            {
                **meta,
                "task": task,
                "key": task_key(task),
                "result_version": _package.RESULT_VERSION,
                "schema": STORE_SCHEMA,
            }
        )
    )  # as read back
    meta["checksum"] = _checksum(meta, arrays)
    buffer = io.BytesIO()
    np.savez(buffer, meta=np.array(json.dumps(meta)), **arrays)
    write_bytes(path, buffer.getvalue())


def read_draw(path: str | Path, task: dict | None = None) -> StoredDraw:
    """The draw stored at ``path``; CorruptResult if it is not whole (:func:`_check_draw`),
    or, given the ``task`` it should hold, if it holds another. Never blocks on a FIFO,
    never trusts an array's header (:func:`clrough.io.read_npz`)."""
    try:
        arrays = read_npz(path)
        meta = json.loads(str(arrays.pop("meta")))
    except UNREADABLE as exc:
        raise CorruptResult(f"{path}: unreadable ({exc})") from exc
    _check_draw(Path(path), meta, arrays)
    if task is not None and (meta["task"] != task or meta["key"] != task_key(task)):
        raise CorruptResult(f"{path}: holds another task than its name says")
    return StoredDraw(
        arrays["d0"],
        arrays.get("contacts"),
        meta,
        {name: arrays[name] for name in TILT_FILES} if TILT_FILES.keys() <= arrays.keys() else None,
    )


def _checksum(meta: dict, arrays: dict[str, np.ndarray]) -> str:
    """SHA-256 of everything a draw's readers use: the canonical JSON of ``meta`` (but its
    checksum) and each array's name, dtype, shape and bytes, in name order."""
    h = hashlib.sha256(
        json.dumps({k: v for k, v in meta.items() if k != "checksum"}, sort_keys=True).encode()
    )
    for name in sorted(arrays):
        array = np.ascontiguousarray(arrays[name])
        h.update(f"\n{name} {array.dtype.str} {array.shape}\n".encode())
        h.update(array.tobytes())
    return h.hexdigest()


def _check_draw(path: Path, meta: object, arrays: dict[str, np.ndarray]) -> None:
    """CorruptResult unless ``meta`` and ``arrays`` are a whole draw of this store schema,
    stored under its key: the checksum over both matches, the arrays are d0 (finite), and
    contacts and the tilted slider's arrays or not, each of its dtype and shape."""
    if not isinstance(meta, dict) or meta.get("schema") != STORE_SCHEMA:
        raise CorruptResult(
            f"{path}: not of store schema {STORE_SCHEMA} (an older clrough's "
            "draw, its meta not checksummed, or no draw)"
        )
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
            raise CorruptResult(
                f"{path}: {name} is {array.dtype} of shape {array.shape}, not "
                f"{np.dtype(dtype)} of shape {(positions, *trailing)}"
            )
    if not np.isfinite(arrays["d0"]).all():
        raise CorruptResult(f"{path}: d0 is not finite")
