"""One writer per output: the lock of a run folder, a figures folder or a netCDF file."""

from __future__ import annotations

import contextlib
import fcntl
import os
from collections.abc import Iterable, Iterator
from pathlib import Path

from ..errors import ParameterError


_HELD: set[Path] = set()  # the outputs whose lock this process holds


@contextlib.contextmanager
def output_lock(path: str | Path, name: str = "out") -> Iterator[None]:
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
            raise ParameterError(
                name,
                "an output no other clrough process is writing or reading (one holds its lock now)",
                str(path),
            ) from None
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
