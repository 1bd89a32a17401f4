"""Atomic output: every file is written under a temporary name, synced, then renamed.

A folder of files (a run) is written whole or not at all (:func:`write_folder`): into a
sibling temporary folder, with ``manifest.json`` (the SHA-256 of every file) last, then
swapped in for the old folder. A crash at any point leaves the old folder, the new one, or
none; never a mix. Readers check the manifest (:func:`verify_folder`).

An output path is checked before any work (:func:`check_output_path`): a folder path, under a
folder where files can be made (a probe folder is made and removed there), on a file system
with room for what will be written. A write that fails all the same (a full disk, a mount
gone read-only) removes its temporary file or folder and raises one ParameterError naming the
path and the system's reason (:class:`WriteError`).
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import tempfile
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from .errors import ParameterError

MANIFEST = "manifest.json"


class WriteError(ParameterError):
    """A write that failed (disk full, read-only, gone): the path and the system's reason."""

    def __init__(self, path: str | Path, exc: OSError) -> None:
        reason = exc.strerror or str(exc)  # numpy's short writes have no errno
        super().__init__("output", f"writable with room for it (writing failed: {reason})",
                         str(path))


def size_text(n: float) -> str:
    """``n`` bytes in words: ``812 bytes``, ``3.2 MiB``, ``1.5 GiB``."""
    for unit, size in (("TiB", 2**40), ("GiB", 2**30), ("MiB", 2**20), ("KiB", 2**10)):
        if n >= size:
            return f"{n / size:.3g} {unit}"
    return f"{int(n)} bytes"


def check_output_path(path: str | Path, name: str = "--out", needed_bytes: int = 0,
                      inside: bool = False) -> Path:
    """``path`` as a Path if it can take an output folder, else a ParameterError naming
    ``name``: a non-empty path, not a file, under a folder where a probe folder can be made
    (``inside``: in ``path`` itself when it exists, as a store's files are; else beside it,
    as a run folder's temporary one is) with ``needed_bytes`` free. Nothing is left behind."""
    text = str(path)
    if not text.strip():
        raise ParameterError(name, "a folder path (not empty)", text)
    path = Path(text)
    if path.exists() and not path.is_dir():
        raise ParameterError(name, "a folder (this is a file)", text)
    where = path if inside and path.is_dir() else path.parent
    while not where.exists() and where != where.parent:
        where = where.parent
    if not where.is_dir():
        raise ParameterError(name, f"a path under folders ({where} is a file)", text)
    try:
        os.rmdir(tempfile.mkdtemp(prefix=".clrough-probe-", dir=where))
    except OSError as exc:
        raise ParameterError(name, f"in a folder where files can be written ({where}: "
                             f"{exc.strerror or exc})", text) from None
    if needed_bytes:
        free = shutil.disk_usage(where).free
        if free < needed_bytes:
            raise ParameterError(name, f"on a file system with room for the output: "
                                 f"{size_text(needed_bytes)} needed, {size_text(free)} free "
                                 f"under {where}", text)
    return path


def write_bytes(path: str | Path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (temporary name in the same folder, fsync, rename)."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    try:
        with open(tmp, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except OSError as exc:
        raise WriteError(path, exc) from exc
    finally:
        try:
            tmp.unlink(missing_ok=True)
        except OSError:
            pass


def save_json(path: str | Path, obj: Any) -> None:
    """Write ``obj`` as indented JSON to ``path`` atomically."""
    write_bytes(path, json_bytes(obj))


def write_folder(path: str | Path, files: Mapping[str, Any]) -> None:
    """Write ``files`` and their manifest as the folder ``path``, replacing it whole.

    ``files``: {name: numpy array (saved as ``.npy``) or a JSON-able object}. One writer per
    folder: leftovers of an earlier interrupted write (``.NAME.tmp-*``, ``.NAME.old-*``
    beside it) are removed first.
    """
    path = Path(path)
    try:
        _write_folder(path, files)
    except OSError as exc:
        raise WriteError(path, exc) from exc


def _write_folder(path: Path, files: Mapping[str, Any]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    for leftover in [*path.parent.glob(f".{path.name}.tmp-*"),
                     *path.parent.glob(f".{path.name}.old-*")]:
        shutil.rmtree(leftover)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    old = path.with_name(f".{path.name}.old-{os.getpid()}")
    tmp.mkdir()
    try:
        for name, content in files.items():
            with open(tmp / name, "wb") as f:
                if isinstance(content, np.ndarray):
                    np.save(f, np.ascontiguousarray(content))
                else:
                    f.write(json_bytes(content))
                f.flush()
                os.fsync(f.fileno())
        manifest = {"files": {name: _sha256(tmp / name) for name in files}}
        write_bytes(tmp / MANIFEST, json_bytes(manifest))
        if path.exists():
            os.rename(path, old)
        try:
            os.rename(tmp, path)
        except OSError:
            if old.exists():  # put the old folder back
                os.rename(old, path)
            raise
        _fsync_folder(path.parent)
        if old.exists():
            shutil.rmtree(old)
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)


def json_bytes(obj: Any) -> bytes:
    """``obj`` as indented JSON text with a final newline, UTF-8."""
    return (json.dumps(obj, indent=2) + "\n").encode()


def verify_folder(path: str | Path, names: Iterable[str]) -> None:
    """Check files ``names`` of folder ``path`` against its manifest (ParameterError if not)."""
    path = Path(path)
    try:
        manifest = json.loads((path / MANIFEST).read_text())["files"]
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise ParameterError("DIR", f"a folder with a {MANIFEST}, as clrough writes it",
                             str(path)) from exc
    for name in names:
        if name not in manifest:
            continue
        try:
            digest = _sha256(path / name)
        except OSError as exc:
            raise ParameterError(name, f"present, as {MANIFEST} lists it", str(path)) from exc
        if digest != manifest[name]:
            raise ParameterError(name, f"unchanged since written (its SHA-256 differs from "
                                 f"{MANIFEST})", str(path / name))


def _sha256(path: str | Path) -> str:
    with open(path, "rb") as f:  # through one small buffer (256 KiB), whatever the file
        return hashlib.file_digest(f, "sha256").hexdigest()


def _fsync_folder(path: str | Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)
