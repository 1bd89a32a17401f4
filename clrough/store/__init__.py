"""A campaign's results store: one content-addressed, checksummed file per finished draw.

Layout of a store folder::

    draws/<key>.npz   d0 (float32, positions), contacts (int32, positions x 2) if any, the
                      tilted slider's arrays if any (clrough.case.TILT_FILES), and meta
                      (JSON: task, per-draw statistics, device, timings, checksum)
    campaign.json     the store's marker (``"format": "clrough store"``, ``"schema"``) and
                      the tasks of the campaign last swept into it: readers return exactly
                      their draws, and report the other files as foreign
    summary.csv       one row per (alpha, b, L_tilde), rebuilt by clrough.results.collect()
    failures.log      tasks that failed in the last sweep, with their cause (removed when a
                      sweep starts)
    draws/<key>.claim a draw being computed (host, pid; a lease): a second sweep on the
                      store leaves it to the first; a claim whose process is gone (same
                      host), or that its holder has not renewed for ``CLAIM_LEASE_S``
                      (any host: it renews it every ``CLAIM_RENEW_S``), is taken over

A folder is a store only if its ``campaign.json`` is one clrough wrote, validated whole
(:meth:`Store.tasks`): a folder holding any other ``campaign.json`` is refused, so its files
are never replaced or removed; neither are a ``summary.csv`` or ``failures.log`` of another
shape than clrough's (:meth:`Store.check_own_files`). A store of schema 1 (before the marker:
``campaign.json`` of exactly ``campaign`` and ``tasks``) is resumed by a sweep, which marks it.

``key`` hashes the task's parameters, seed, draw and ``RESULT_VERSION``: a change of code that
changes results bumps ``RESULT_VERSION``, so old files are never mistaken for new ones. Each
file is written under a temporary name, synced and renamed, so a crash leaves either the whole
file or none; a file that is truncated or whose checksum does not match is reported as
corrupt and recomputed, never used.

Modules: ``draws`` (a draw's key, file, checksum, its reading and writing), ``claims`` (the
leases), ``folder`` (the marker and scope, the files clrough owns, :class:`Store`),
``grouping`` (draws into cases, :func:`cases`). Every public name is here; the settings
``RESULT_VERSION``, ``CLAIM_LEASE_S`` and ``CLAIM_RENEW_S`` are read from here when used, so
that setting them here takes effect.
"""

from .claims import CLAIM_LEASE_S, CLAIM_MAX_BYTES, CLAIM_RENEW_S
from .draws import (
    ARRAYS,
    NOT_RESULT_AFFECTING,
    RESULT_VERSION,
    STORE_SCHEMA,
    UNREADABLE,
    CorruptResult,
    StoredDraw,
    read_draw,
    task_key,
    write_draw,
)
from .folder import (
    CAMPAIGN,
    FAILURES,
    STORE_FORMAT,
    STORE_HINT,
    SUMMARY,
    TASK_FIELDS,
    TILT_TASK_FIELDS,
    Store,
    is_task,
    store_schema,
)
from .grouping import case_key, cases

__all__ = [
    "ARRAYS",
    "CAMPAIGN",
    "CLAIM_LEASE_S",
    "CLAIM_MAX_BYTES",
    "CLAIM_RENEW_S",
    "FAILURES",
    "NOT_RESULT_AFFECTING",
    "RESULT_VERSION",
    "STORE_FORMAT",
    "STORE_HINT",
    "STORE_SCHEMA",
    "SUMMARY",
    "TASK_FIELDS",
    "TILT_TASK_FIELDS",
    "UNREADABLE",
    "CorruptResult",
    "Store",
    "StoredDraw",
    "case_key",
    "cases",
    "is_task",
    "read_draw",
    "store_schema",
    "task_key",
    "write_draw",
]
