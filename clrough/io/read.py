"""Reading that never hangs and never trusts a header.

:func:`open_regular` opens only regular files: a FIFO, a device or a socket behind any name
is refused without blocking. :func:`load_npy` refuses an ``.npy`` whose header promises more
bytes than the file holds, before anything is allocated; :func:`read_npz` reads each member
so, and refuses a damaged archive.
"""

from __future__ import annotations

import json
import lzma
import os
import stat
import zipfile
import zlib
from pathlib import Path
from typing import IO, Any

import numpy as np
import psutil

from .atomic import size_text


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
            raise UnsafeFile(
                f"{path}: {size_text(info.st_size)}, more than the "
                f"{size_text(max_bytes)} it may hold"
            )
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
        read_header = {
            (1, 0): np.lib.format.read_array_header_1_0,
            (2, 0): np.lib.format.read_array_header_2_0,
        }.get(version)
        if read_header is None:
            raise ValueError(f"format version {version}")
        shape, fortran, dtype = read_header(f)
    except (ValueError, SyntaxError, EOFError) as exc:  # numpy parses the header as Python
        raise UnsafeFile(f"not an .npy array ({exc})") from exc
    if dtype.hasobject:
        raise UnsafeFile("an array of Python objects")
    count = int(np.prod(shape, dtype=object))
    if count * dtype.itemsize != size - f.tell():
        raise UnsafeFile(
            f"its header promises {shape} {dtype} ({count * dtype.itemsize} "
            f"bytes), the file holds {size - f.tell()}"
        )
    raw = f.read(count * dtype.itemsize)
    if len(raw) != count * dtype.itemsize:
        raise UnsafeFile(f"cut short: {len(raw)} of {count * dtype.itemsize} bytes")
    data = np.frombuffer(raw, dtype=dtype, count=count)
    order = "F" if fortran else "C"
    return data.reshape(shape, order=order).copy(order=order)


NPZ_ERRORS = (
    zipfile.BadZipFile,
    NotImplementedError,
    EOFError,
    RuntimeError,
    zlib.error,
    lzma.LZMAError,
)
"""What zipfile raises for a damaged archive: not a zip, a compression it cannot read, an
encrypted member, a stream cut short or corrupt."""


def read_npz(path: str | Path, max_bytes: int | None = None) -> dict[str, np.ndarray]:
    """{name: array} of the regular ``.npz`` file ``path``, each member through
    :func:`load_npy`; UnsafeFile for a damaged archive (:data:`NPZ_ERRORS`), a member that
    is not a plain ``.npy`` of its size, or members whose sizes add up past ``max_bytes``
    (default: half the memory available), so a compressed member cannot expand without
    bound."""
    limit = psutil.virtual_memory().available // 2 if max_bytes is None else max_bytes
    with open_regular(path) as f:
        try:
            with zipfile.ZipFile(f) as archive:
                members = archive.infolist()
                if sum(info.file_size for info in members) > limit:
                    raise UnsafeFile(f"{path}: its members would take more than {size_text(limit)}")
                return {info.filename[:-4]: _npz_member(archive, info, path) for info in members}
        except NPZ_ERRORS as exc:
            raise UnsafeFile(f"{path}: not a whole .npz archive ({exc})") from exc


def _npz_member(archive: zipfile.ZipFile, info: zipfile.ZipInfo, path: str | Path) -> np.ndarray:
    if not info.filename.endswith(".npy"):
        raise UnsafeFile(f"{path}: {info.filename} is not an .npy member")
    with archive.open(info) as member:
        return load_npy(member, info.file_size)


def read_npy(path: str | Path) -> np.ndarray:
    """The array of the regular ``.npy`` file ``path`` (:func:`load_npy`)."""
    with open_regular(path) as f:
        return load_npy(f, os.fstat(f.fileno()).st_size)
