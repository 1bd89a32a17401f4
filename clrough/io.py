"""Atomic output: every file is written under a temporary name, synced, then renamed.

A folder of files (a run) is written whole or not at all (:func:`write_folder`): into a
sibling temporary folder, with ``manifest.json`` (the SHA-256 of every file) last, then
swapped in for the old folder. A crash at any point leaves the old folder, the new one, or
none; never a mix. Readers check the manifest (:func:`verify_folder`).
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from .errors import ParameterError

MANIFEST = "manifest.json"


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
    finally:
        tmp.unlink(missing_ok=True)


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
        os.rename(tmp, path)
        _fsync_folder(path.parent)
        if old.exists():
            shutil.rmtree(old)
    finally:
        if tmp.exists():
            shutil.rmtree(tmp)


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
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 24), b""):
            digest.update(block)
    return digest.hexdigest()


def _fsync_folder(path: str | Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)
