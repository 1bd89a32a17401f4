"""Atomic output: a file is written under a temporary name, synced, then renamed.

An output path is checked before any work (:func:`check_output_path` for a folder,
:func:`check_output_file` for a file): under a folder where files can be made (a probe
folder is made and removed there), names that leave room for the temporary ones, on a file
system with room for what will be written. A write that fails all the same (a full disk, a
mount gone read-only) removes its temporary file and raises one ParameterError naming the
path and the system's reason (:class:`WriteError`).
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from pathlib import Path
from typing import Any

from ..errors import ParameterError


class WriteError(ParameterError):
    """A write that failed (disk full, read-only, gone): the path and the system's reason."""

    def __init__(self, path: str | Path, exc: OSError) -> None:
        reason = exc.strerror or str(exc)  # numpy's short writes have no errno
        super().__init__(
            "output", f"writable with room for it (writing failed: {reason})", str(path)
        )


def size_text(n: float) -> str:
    """``n`` bytes in words: ``812 bytes``, ``3.2 MiB``, ``1.5 GiB``."""
    for unit, size in (("TiB", 2**40), ("GiB", 2**30), ("MiB", 2**20), ("KiB", 2**10)):
        if n >= size:
            return f"{n / size:.3g} {unit}"
    return f"{int(n)} bytes"


def check_output_path(
    path: str | Path, name: str = "out", needed_bytes: int = 0, inside: bool = False
) -> Path:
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
    _check_writable(path, name, needed_bytes, path if inside and path.is_dir() else path.parent)
    return path


def check_output_file(
    path: str | Path, name: str = "out", suffix: str = "", needed_bytes: int = 0
) -> Path:
    """``path`` as a Path if a file can be written there whole (:func:`write_bytes`'s
    temporary name, then the rename), else a ParameterError naming ``name``: a name ending
    in ``suffix``, not a folder nor a special file, under a folder where files can be made,
    with ``needed_bytes`` free. An existing regular file is replaced. Nothing is left
    behind."""
    text = str(path)
    path = Path(text)
    if not text.strip() or not path.name.endswith(suffix) or path.name == suffix:
        raise ParameterError(
            name, f"a file name ending in {suffix}" if suffix else "a file name", text
        )
    if path.is_dir() or (os.path.lexists(path) and not path.is_file()):
        raise ParameterError(name, "a file (this is a folder or a special file)", text)
    _check_writable(path, name, needed_bytes, path.parent)
    return path


def _check_writable(path: Path, name: str, needed_bytes: int, where: Path) -> None:
    """ParameterError naming ``name`` unless the nearest existing folder of ``where`` takes
    a probe folder (made and removed), every name of ``path`` leaves room for clrough's
    temporary names, and ``needed_bytes`` are free there."""
    text = str(path)
    while not where.exists() and where != where.parent:
        where = where.parent
    if not where.is_dir():
        raise ParameterError(name, f"a path under folders ({where} is a file)", text)
    longest = os.pathconf(where, "PC_NAME_MAX") - len(".tmp-XXXXXXXX.lock.")
    if any(len(os.fsencode(part)) > longest for part in path.parts):
        raise ParameterError(
            name,
            f"a path whose every name is at most {longest} bytes "
            "(clrough adds to it for its temporary names)",
            text,
        )
    try:
        os.rmdir(tempfile.mkdtemp(prefix=".clrough-probe-", dir=where))
    except OSError as exc:
        raise ParameterError(
            name, f"in a folder where files can be written ({where}: {exc.strerror or exc})", text
        ) from None
    if needed_bytes:
        free = shutil.disk_usage(where).free
        if free < needed_bytes:
            raise ParameterError(
                name,
                f"on a file system with room for the output: "
                f"{size_text(needed_bytes)} needed, {size_text(free)} free "
                f"under {where}",
                text,
            )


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


def json_bytes(obj: Any) -> bytes:
    """``obj`` as indented JSON text with a final newline, UTF-8."""
    return (json.dumps(obj, indent=2) + "\n").encode()


def fsync_folder(path: str | Path) -> None:
    """fsync the folder ``path`` itself: its renames are then on disk."""
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)
