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

Reading never hangs and never trusts a header: :func:`open_regular` opens only regular files
(a FIFO, a device or a socket behind any name is refused without blocking), and
:func:`load_npy` refuses an ``.npy`` whose header promises more bytes than the file holds.
Writers of one output hold its lock (:func:`output_lock`): of two at once, one is refused.
"""

from __future__ import annotations

import contextlib
import fcntl
import hashlib
import json
import os
import shutil
import stat
import tempfile
from collections.abc import Iterable, Iterator, Mapping
from pathlib import Path
from typing import IO, Any

import numpy as np

from .errors import ParameterError

MANIFEST = "manifest.json"


class WriteError(ParameterError):
    """A write that failed (disk full, read-only, gone): the path and the system's reason."""

    def __init__(self, path: str | Path, exc: OSError) -> None:
        reason = exc.strerror or str(exc)  # numpy's short writes have no errno
        super().__init__("output", f"writable with room for it (writing failed: {reason})",
                         str(path))


class UnsafeFile(OSError):
    """A path that is not a regular file, or a file that is not what its header says."""


def open_regular(path: str | Path, max_bytes: int | None = None) -> IO[bytes]:
    """``path`` opened for binary reading if it is a regular file (of at most ``max_bytes``
    bytes), else UnsafeFile: a FIFO or a device is opened without blocking and refused, so a
    reader never hangs on one."""
    fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | os.O_CLOEXEC)
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            raise UnsafeFile(f"{path}: not a regular file")
        if max_bytes is not None and info.st_size > max_bytes:
            raise UnsafeFile(f"{path}: {size_text(info.st_size)}, more than the "
                             f"{size_text(max_bytes)} it may hold")
        os.set_blocking(fd, True)
        return os.fdopen(fd, "rb")
    except BaseException:
        os.close(fd)
        raise


def read_regular(path: str | Path, max_bytes: int = 2**26) -> bytes:
    """The bytes of the regular file ``path`` (at most ``max_bytes``; UnsafeFile if not)."""
    with open_regular(path, max_bytes) as f:
        return f.read()


def read_json(path: str | Path, max_bytes: int = 2**26) -> Any:
    """The JSON value of the regular file ``path`` (OSError, ValueError if it is none)."""
    return json.loads(read_regular(path, max_bytes))


def load_npy(f: IO[bytes], size: int) -> np.ndarray:
    """The array of the ``.npy`` stream ``f`` of ``size`` bytes: UnsafeFile unless its header
    is a plain (not object) array whose data fill exactly the rest of the stream, so a
    192-byte file that promises 10^14 elements is refused before anything is allocated."""
    try:
        version = np.lib.format.read_magic(f)
        read_header = {(1, 0): np.lib.format.read_array_header_1_0,
                       (2, 0): np.lib.format.read_array_header_2_0}.get(version)
        if read_header is None:
            raise ValueError(f"format version {version}")
        shape, fortran, dtype = read_header(f)
    except ValueError as exc:
        raise UnsafeFile(f"not an .npy array ({exc})") from exc
    if dtype.hasobject:
        raise UnsafeFile("an array of Python objects")
    count = int(np.prod(shape, dtype=object))
    if count * dtype.itemsize != size - f.tell():
        raise UnsafeFile(f"its header promises {shape} {dtype} ({count * dtype.itemsize} "
                         f"bytes), the file holds {size - f.tell()}")
    data = np.frombuffer(f.read(count * dtype.itemsize), dtype=dtype, count=count)
    order = "F" if fortran else "C"
    return data.reshape(shape, order=order).copy(order=order)


def read_npy(path: str | Path) -> np.ndarray:
    """The array of the regular ``.npy`` file ``path`` (:func:`load_npy`)."""
    with open_regular(path) as f:
        return load_npy(f, os.fstat(f.fileno()).st_size)


@contextlib.contextmanager
def output_lock(path: str | Path, name: str = "--out") -> Iterator[None]:
    """Hold the lock of output ``path`` (the file ``.NAME.lock`` beside it): a second writer
    of the same output, in this or another process, is refused with a ParameterError naming
    ``name`` instead of waiting or mixing its files with the first's. The lock dies with its
    process; the file is removed on release."""
    path = Path(path).absolute()
    lock = path.with_name(f".{path.name}.lock")
    lock.parent.mkdir(parents=True, exist_ok=True)
    while True:
        fd = os.open(lock, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            raise ParameterError(name, "an output no other clrough process is writing or "
                                 "reading (one holds its lock now)", str(path)) from None
        try:  # the lock file may have been released and removed before we locked it
            same = os.stat(lock).st_ino == os.fstat(fd).st_ino
        except FileNotFoundError:
            same = False
        if same:
            break
        os.close(fd)
    try:
        yield
    finally:
        lock.unlink(missing_ok=True)
        os.close(fd)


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
