"""Atomic output: every file is written under a temporary name, synced, then renamed."""

import io
import json
import os
from pathlib import Path

import numpy as np


def write_bytes(path, data):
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


def save_npy(path, array):
    buffer = io.BytesIO()
    np.save(buffer, np.ascontiguousarray(array))
    write_bytes(path, buffer.getvalue())


def save_json(path, obj):
    write_bytes(path, (json.dumps(obj, indent=2) + "\n").encode())
