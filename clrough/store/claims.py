"""Claims: a lease on a draw being computed, so that of two sweeps on a store one computes it.

A claim file (``draws/<key>.claim``) names its holder (host, pid). It is made whole under a
temporary name and linked into place, which fails if it exists; its holder renews it (touches
its time) every ``CLAIM_RENEW_S``; a claim not renewed for ``CLAIM_LEASE_S`` (any host), or
whose process is gone (same host), is stale and taken over. Both are read from
:mod:`clrough.store` when used, so that setting them there takes effect.
"""

from __future__ import annotations

import contextlib
import json
import logging
import os
import socket
import threading
from collections.abc import Iterator
from pathlib import Path

from .. import store as _package  # its settings, read when used
from ..io import open_regular

log = logging.getLogger(__package__)

CLAIM_LEASE_S = 300  # a claim its holder has not renewed for this long is stale, on any host
CLAIM_RENEW_S = 60  # how often a holder renews its claim (touches its time)
CLAIM_MAX_BYTES = 4096  # a claim file, as clrough writes it, is far smaller


def claim(path: Path) -> bool:
    """Take the claim at ``path`` for this process: True, or False if a live holder has it.

    Of two processes, one claims. A claim is stale when its holder has not renewed it for
    ``CLAIM_LEASE_S`` (by the store's clock: the times of the new file and the claim), or
    its process is gone (same host); then it is taken.
    """
    path.parent.mkdir(parents=True, exist_ok=True)
    mine = path.with_name(f".{path.name}.{socket.gethostname()}-{os.getpid()}")
    mine.write_text(json.dumps({"host": socket.gethostname(), "pid": os.getpid()}))
    try:
        now = mine.stat().st_mtime
        for _ in range(2):
            try:
                os.link(mine, path)
                return True
            except FileExistsError:
                if not _stale(path, now):
                    return False
                path.unlink(missing_ok=True)
        return False
    finally:
        mine.unlink()


@contextlib.contextmanager
def held(path: Path) -> Iterator[bool]:
    """Take the claim at ``path`` (:func:`claim`) for the block: True, and the claim renewed
    every ``CLAIM_RENEW_S`` by a thread of this process, released when the block ends; or
    False, if a live holder has it."""
    if not claim(path):
        yield False
        return
    stop = threading.Event()
    renewer = threading.Thread(target=_renew, args=(path, stop), name="clrough-claim", daemon=True)
    renewer.start()
    try:
        yield True
    finally:
        stop.set()
        renewer.join()
        release(path)


def release(path: Path) -> None:
    """Remove this process's claim at ``path`` (another's is left)."""
    if _holder(path) == _me():
        path.unlink(missing_ok=True)


def _me() -> tuple[str, int]:
    """``(host, pid)`` of this process, as its claims name it."""
    return socket.gethostname(), os.getpid()


def _read_claim(path: Path) -> tuple[tuple[str, int], float] | None:
    """``((host, pid), time renewed)`` of a claim file, or None if it is gone or is not a
    regular file of a claim (never blocking on a FIFO)."""
    try:
        with open_regular(path, CLAIM_MAX_BYTES) as f:
            renewed = os.fstat(f.fileno()).st_mtime
            claim = json.loads(f.read())
        return (str(claim["host"]), int(claim["pid"])), renewed
    except (OSError, ValueError, KeyError, TypeError, RecursionError):
        return None


def _holder(path: Path) -> tuple[str, int] | None:
    """``(host, pid)`` of a claim file, or None if it is gone or unreadable."""
    claim = _read_claim(path)
    return None if claim is None else claim[0]


def _renew(path: Path, stop: threading.Event) -> None:
    """Touch this process's claim at ``path`` every ``CLAIM_RENEW_S`` until ``stop``."""
    while not stop.wait(_package.CLAIM_RENEW_S):
        if _holder(path) != _me():  # taken over (this process stalled past the lease)
            return
        try:
            os.utime(path)
        except OSError as exc:
            log.warning("%s: not renewed (%s)", path, exc.strerror or exc)


def _stale(path: Path, now: float) -> bool:
    """Whether the claim at ``path`` is stale at time ``now`` (the store's clock): gone,
    damaged (it was written whole before it was linked), not renewed for
    ``CLAIM_LEASE_S``, or left by a process of this host that is gone."""
    claim = _read_claim(path)
    if claim is None:
        return True
    (host, pid), renewed = claim
    if now - renewed > _package.CLAIM_LEASE_S:
        return True
    return host == socket.gethostname() and not _alive(pid)


def _alive(pid: int) -> bool:
    """Whether process ``pid`` of this host runs (a zombie does not; nor does a pid no
    process can have)."""
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except (ProcessLookupError, OverflowError):
        return False
    except PermissionError:
        return True
    try:  # a killed process whose parent died too may linger as a zombie: it is gone
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except (OSError, IndexError):
        return True
