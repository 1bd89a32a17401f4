"""Command line: a thin shell over the Python API. Bad input exits with code 2 and one line.

Messages go to stderr through :mod:`logging` (one logger per module): warnings and errors by
default, ``-v`` adds info, ``-vv`` debug, ``-q`` leaves errors only (and no progress bars).
:mod:`.parser` builds the options, :mod:`.commands` runs them.
"""

from __future__ import annotations

import logging
import os
import signal
import sys
import threading
from collections.abc import Iterator
from contextlib import contextmanager

from ..errors import ParameterError
from .parser import parse_memory, parser

__all__ = ["main", "parse_memory", "parser"]


class _StderrHandler(logging.StreamHandler):
    """Writes to ``sys.stderr`` as it is when each record comes (a caller may replace it)."""

    def emit(self, record: logging.LogRecord) -> None:
        self.stream = sys.stderr
        super().emit(record)


@contextmanager
def _log_to_stderr(verbosity: int) -> Iterator[None]:
    """While the block runs, the ``clrough`` loggers' records go to stderr (only there) from
    WARNING, or INFO (``verbosity`` 1), DEBUG (2 or more), ERROR (-1)."""
    level = logging.ERROR if verbosity < 0 else max(logging.DEBUG, logging.WARNING - 10 * verbosity)
    logger = logging.getLogger("clrough")
    handler = _StderrHandler()
    handler.setFormatter(logging.Formatter("%(name)s: %(levelname)s: %(message)s"))
    saved = logger.level, logger.propagate
    logger.setLevel(level)
    logger.propagate = False
    logger.addHandler(handler)
    try:
        yield
    finally:
        logger.removeHandler(handler)
        logger.setLevel(saved[0])
        logger.propagate = saved[1]


class _Terminated(Exception):
    """SIGTERM arrived: unwind (outputs stay whole, the cluster closes) as for Ctrl-C."""


def _terminate(signum: int, frame: object) -> None:
    raise _Terminated


@contextmanager
def _terminate_on_sigterm() -> Iterator[None]:
    """While the block runs in the main thread, SIGTERM raises :class:`_Terminated`."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    saved = signal.signal(signal.SIGTERM, _terminate)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, saved)


STOPPED = "nothing half-written was left (`clrough sweep` resumes a store where it stopped)"


def main(argv: list[str] | None = None) -> int:
    """Run ``clrough`` with ``argv`` (default: ``sys.argv[1:]``); returns the exit code:
    0, 2 for bad input (one line on stderr), 130 after Ctrl-C, 143 after SIGTERM, 141 when
    the reader of stdout has gone (a pipe into ``head``)."""
    from ..device import NoPlatformError

    args = parser().parse_args(argv)
    args.quiet = getattr(args, "quiet", False)
    with _log_to_stderr(-1 if args.quiet else getattr(args, "verbose", 0)):
        try:
            with _terminate_on_sigterm():
                return args.run(args) or 0
        except ParameterError as exc:  # named as the command line spells it
            print(f"clrough: error: {exc.message(args.flags)}", file=sys.stderr)
            return 2
        except NoPlatformError as exc:
            print(f"clrough: error: {exc}", file=sys.stderr)
            return 2
        except KeyboardInterrupt:
            print(f"clrough: interrupted; {STOPPED}", file=sys.stderr)
            return 130
        except _Terminated:
            print(f"clrough: terminated; {STOPPED}", file=sys.stderr)
            return 143
        except BrokenPipeError:  # the reader of stdout left (`| head`): no traceback
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
            return 141
