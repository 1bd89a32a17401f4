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
import lzma
import os
import shutil
import stat
import tempfile
import zipfile
import zlib
from collections.abc import Iterable, Iterator, Mapping
from pathlib import Path
from typing import IO, Any

import numpy as np
import psutil

from .errors import ParameterError

MANIFEST = "manifest.json"
MANIFEST_FORMAT = "clrough run folder"
MANIFEST_SCHEMA = 1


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
    except (ValueError, SyntaxError, EOFError) as exc:  # numpy parses the header as Python
        raise UnsafeFile(f"not an .npy array ({exc})") from exc
    if dtype.hasobject:
        raise UnsafeFile("an array of Python objects")
    count = int(np.prod(shape, dtype=object))
    if count * dtype.itemsize != size - f.tell():
        raise UnsafeFile(f"its header promises {shape} {dtype} ({count * dtype.itemsize} "
                         f"bytes), the file holds {size - f.tell()}")
    raw = f.read(count * dtype.itemsize)
    if len(raw) != count * dtype.itemsize:
        raise UnsafeFile(f"cut short: {len(raw)} of {count * dtype.itemsize} bytes")
    data = np.frombuffer(raw, dtype=dtype, count=count)
    order = "F" if fortran else "C"
    return data.reshape(shape, order=order).copy(order=order)


NPZ_ERRORS = (zipfile.BadZipFile, NotImplementedError, EOFError, RuntimeError, zlib.error,
              lzma.LZMAError)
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
                    raise UnsafeFile(f"{path}: its members would take more than "
                                     f"{size_text(limit)}")
                return {info.filename[:-4]: _npz_member(archive, info, path)
                        for info in members}
        except NPZ_ERRORS as exc:
            raise UnsafeFile(f"{path}: not a whole .npz archive ({exc})") from exc


def _npz_member(archive: zipfile.ZipFile, info: zipfile.ZipInfo, path: str | Path
                ) -> np.ndarray:
    if not info.filename.endswith(".npy"):
        raise UnsafeFile(f"{path}: {info.filename} is not an .npy member")
    with archive.open(info) as member:
        return load_npy(member, info.file_size)


def read_npy(path: str | Path) -> np.ndarray:
    """The array of the regular ``.npy`` file ``path`` (:func:`load_npy`)."""
    with open_regular(path) as f:
        return load_npy(f, os.fstat(f.fileno()).st_size)


_HELD: set[Path] = set()  # the outputs whose lock this process holds


@contextlib.contextmanager
def output_lock(path: str | Path, name: str = "--out") -> Iterator[None]:
    """Hold the lock of output ``path`` (the file ``.NAME.lock`` beside it): a second writer
    of the same output, in this or another process, is refused with a ParameterError naming
    ``name`` instead of waiting or mixing its files with the first's. The lock dies with its
    process; the file is removed on release. Re-entrant within one process."""
    path = Path(os.path.abspath(path))
    if path in _HELD:
        yield
        return
    lock = path.with_name(f".{path.name}.lock")
    made = [p for p in (lock.parent, *lock.parent.parents) if not p.exists()]
    lock.parent.mkdir(parents=True, exist_ok=True)
    while True:
        fd = os.open(lock, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            _remove_empty(made)
            raise ParameterError(name, "an output no other clrough process is writing or "
                                 "reading (one holds its lock now)", str(path)) from None
        try:  # the lock file may have been released and removed before we locked it
            same = os.stat(lock).st_ino == os.fstat(fd).st_ino
        except FileNotFoundError:
            same = False
        if same:
            break
        os.close(fd)
    _HELD.add(path)
    try:
        yield
    finally:
        _HELD.discard(path)
        lock.unlink(missing_ok=True)
        os.close(fd)
        _remove_empty(made)


def _remove_empty(folders: Iterable[Path]) -> None:
    """Remove those of ``folders`` (innermost first) that are empty: made for an output
    that was not written."""
    for folder in folders:
        with contextlib.suppress(OSError):
            os.rmdir(folder)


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
    _check_writable(path, name, needed_bytes, path if inside and path.is_dir() else path.parent)
    return path


def check_output_file(path: str | Path, name: str = "--out", suffix: str = "",
                      needed_bytes: int = 0) -> Path:
    """``path`` as a Path if a file can be written there whole (:func:`write_bytes`'s
    temporary name, then the rename), else a ParameterError naming ``name``: a name ending
    in ``suffix``, not a folder nor a special file, under a folder where files can be made,
    with ``needed_bytes`` free. An existing regular file is replaced. Nothing is left
    behind."""
    text = str(path)
    path = Path(text)
    if not text.strip() or not path.name.endswith(suffix) or path.name == suffix:
        raise ParameterError(name, f"a file name ending in {suffix}" if suffix
                             else "a file name", text)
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
        raise ParameterError(name, f"a path whose every name is at most {longest} bytes "
                             "(clrough adds to it for its temporary names)", text)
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


def check_replaceable(path: str | Path, name: str = "--out", needed_bytes: int = 0) -> Path:
    """``path`` as a Path if a folder written whole (:func:`write_folder`,
    :func:`new_folder`) may take its place, else a ParameterError naming ``name``: a path
    :func:`check_output_path` accepts, not the current folder or one above it, and new,
    empty, or a folder clrough wrote, unchanged (:func:`owned_files`)."""
    path = check_output_path(path, name, needed_bytes)
    here = Path.cwd()
    if path.resolve() in (here, *here.parents):
        raise ParameterError(name, "a folder path other than the current folder or one "
                             "above it", str(path))
    if path.exists() and any(path.iterdir()):
        owned_files(path, name)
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

    ``files``: {name: numpy array (saved as ``.npy``) or a JSON-able object}. The caller holds
    the output's lock (:func:`output_lock`) and has checked that an existing ``path`` is a
    folder clrough wrote (:func:`owned_files`): of the old folder only the files its manifest
    lists are removed. Leftovers of an interrupted write (``.NAME.tmp-*``, ``.NAME.old-*``
    beside it) are removed when they too are folders clrough wrote, else left alone.
    """
    path = Path(path)
    try:
        _write_folder(path, files)
    except OSError as exc:
        raise WriteError(path, exc) from exc


def _write_folder(path: Path, files: Mapping[str, Any]) -> None:
    with new_folder(path) as tmp:
        for name, content in files.items():
            _write_file(tmp / name, content)


@contextlib.contextmanager
def new_folder(path: str | Path) -> Iterator[Path]:
    """A temporary folder beside ``path`` to fill with regular files; when the block ends
    without error, their manifest is written and the folder replaces ``path`` whole (as
    :func:`write_folder`, whose caller's duties are the same); on error it is removed."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    for leftover in [*path.parent.glob(f".{path.name}.tmp-*"),
                     *path.parent.glob(f".{path.name}.old-*")]:
        _remove_owned(leftover)
    tmp = Path(tempfile.mkdtemp(prefix=f".{path.name}.tmp-", dir=path.parent))
    old = tmp.with_name(tmp.name.replace(".tmp-", ".old-"))
    try:
        yield tmp
        names = sorted(entry.name for entry in os.scandir(tmp))
        write_bytes(tmp / MANIFEST, json_bytes(_manifest(tmp, names)))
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
            _remove_owned(old)
    finally:
        if tmp.exists():  # ours, made above: only the regular files in it
            _remove_files(tmp, [e.name for e in os.scandir(tmp)
                                if e.is_file(follow_symlinks=False)])


def add_to_folder(path: str | Path, name: str, content: Any) -> None:
    """Add (or replace) file ``name`` of the run folder ``path`` and list it in the manifest:
    the file under a temporary name, then the manifest, then the rename. The caller holds the
    folder's lock and has read it through :func:`verify_folder`."""
    path = Path(path)
    tmp = path / f".{name}.tmp-{os.getpid()}"
    try:
        files = manifest_files(path)
        _write_file(tmp, content)
        files[name] = _sha256(tmp)
        write_bytes(path / MANIFEST, json_bytes(_manifest_record(files)))
        os.replace(tmp, path / name)
        _fsync_folder(path)
    except OSError as exc:
        raise WriteError(path / name, exc) from exc
    finally:
        tmp.unlink(missing_ok=True)


def _write_file(path: Path, content: Any) -> None:
    with open(path, "xb") as f:
        if isinstance(content, np.ndarray):
            np.save(f, np.ascontiguousarray(content))
        else:
            f.write(json_bytes(content))
        f.flush()
        os.fsync(f.fileno())


def _manifest(folder: Path, names: Iterable[str]) -> dict:
    return _manifest_record({name: _sha256(folder / name) for name in names})


def _manifest_record(files: Mapping[str, str]) -> dict:
    return {"format": MANIFEST_FORMAT, "schema": MANIFEST_SCHEMA, "files": dict(files)}


def manifest_files(path: str | Path) -> dict[str, str]:
    """{file name: SHA-256} of the run folder ``path``'s manifest, or a ParameterError naming
    ``DIR`` unless it is one clrough writes: a regular file, a JSON table with ``files`` a
    table of plain file names to hex SHA-256 digests, and ``format``/``schema`` clrough's
    own (manifests before schema 1 had only ``files``: read as such)."""
    path = Path(path)
    allowed = f"a folder written by clrough, with its {MANIFEST}"
    try:
        manifest = read_json(path / MANIFEST)
    except FileNotFoundError:
        raise ParameterError("DIR", f"{allowed} (there is none)", str(path)) from None
    except (OSError, ValueError) as exc:
        raise ParameterError("DIR", f"{allowed} ({MANIFEST}: {exc})", str(path)) from None
    if not _is_manifest(manifest):
        raise ParameterError("DIR", f"{allowed} ({MANIFEST} is not of clrough's format)",
                             str(path))
    return dict(manifest["files"])


def _is_manifest(manifest: object) -> bool:
    if not isinstance(manifest, dict) or not isinstance(manifest.get("files"), dict):
        return False
    if set(manifest) != {"files"} and (manifest.get("format") != MANIFEST_FORMAT
                                       or manifest.get("schema") != MANIFEST_SCHEMA
                                       or set(manifest) != {"format", "schema", "files"}):
        return False
    return all(_is_plain_name(name) and name != MANIFEST and isinstance(digest, str)
               and len(digest) == 64 and all(c in "0123456789abcdef" for c in digest)
               for name, digest in manifest["files"].items())


def _is_plain_name(name: object) -> bool:
    return (isinstance(name, str) and name not in ("", ".", "..") and "/" not in name
            and "\x00" not in name)


def owned_files(path: str | Path, name: str = "--out") -> dict[str, str]:
    """The manifest of folder ``path`` if clrough can prove it wrote the folder: every entry
    in it is a regular file its manifest lists, with the SHA-256 listed. Else a
    ParameterError naming ``name``, so that nothing of anyone else's is ever replaced."""
    path = Path(path)
    try:
        files = manifest_files(path)
    except ParameterError as exc:
        raise ParameterError(name, f"a new or empty folder, or a folder clrough wrote "
                             f"({exc.allowed.split('(', 1)[-1].rstrip(')')})", str(path)) \
            from None
    for entry in os.scandir(path):
        if entry.name == MANIFEST:
            continue
        why = None
        if entry.name not in files:
            why = f"{entry.name} is not in its {MANIFEST}"
        elif not entry.is_file(follow_symlinks=False):
            why = f"{entry.name} is not a regular file"
        elif _sha256(entry.path) != files[entry.name]:
            why = f"{entry.name} was changed since clrough wrote it"
        if why:
            raise ParameterError(name, "a new or empty folder, or a folder clrough "
                                 f"wrote, unchanged ({why})", str(path))
    return files


def _remove_owned(path: Path) -> None:
    """Remove folder ``path`` if clrough wrote it (:func:`owned_files`): its listed files and
    manifest, then the folder if nothing else is in it. Anything else is left alone."""
    try:
        listed = owned_files(path)
    except ParameterError:
        return
    _remove_files(path, [*listed, MANIFEST])


def _remove_files(folder: Path, names: Iterable[str]) -> None:
    """Remove files ``names`` of ``folder``, then the folder if that empties it."""
    for name in names:
        (folder / name).unlink(missing_ok=True)
    with contextlib.suppress(OSError):  # not empty: something not ours is in it; keep it
        os.rmdir(folder)


def json_bytes(obj: Any) -> bytes:
    """``obj`` as indented JSON text with a final newline, UTF-8."""
    return (json.dumps(obj, indent=2) + "\n").encode()


def verify_folder(path: str | Path, required: Iterable[str],
                  optional: Iterable[str] = ()) -> None:
    """Check the files a reader uses against the manifest of run folder ``path``: each of
    ``required``, and each of ``optional`` that is present, must be a regular file that the
    manifest lists with its SHA-256 (ParameterError naming the file if not)."""
    path = Path(path)
    files = manifest_files(path)
    for name, needed in [*((n, True) for n in required), *((n, False) for n in optional)]:
        if not needed and not os.path.lexists(path / name):
            continue
        if name not in files:
            raise ParameterError(name, f"listed in {MANIFEST}, as clrough writes it",
                                 str(path))
        try:
            digest = _sha256(path / name)
        except OSError as exc:
            raise ParameterError(name, f"a regular file, present, as {MANIFEST} lists it "
                                 f"({exc.strerror or exc})", str(path)) from None
        if digest != files[name]:
            raise ParameterError(name, f"unchanged since written (its SHA-256 differs from "
                                 f"{MANIFEST})", str(path / name))


def _sha256(path: str | Path) -> str:
    with open_regular(path) as f:  # through one small buffer (256 KiB), whatever the file
        return hashlib.file_digest(f, "sha256").hexdigest()


def _fsync_folder(path: str | Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)
