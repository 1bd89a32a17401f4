import json
import zlib

import numpy as np
import pytest

from clrough.device import Device


def rewrite_draw(path, change):
    """Rewrite the store draw at ``path`` with ``change(meta, arrays)`` applied to its meta
    (a dict) and arrays (by name), its checksum as it was (``change`` may recompute it)."""
    with np.load(path) as f:
        arrays = {name: f[name] for name in f.files}
    meta = json.loads(str(arrays.pop("meta")))
    change(meta, arrays)
    with open(path, "wb") as f:
        np.savez(f, meta=np.array(json.dumps(meta)), **arrays)


@pytest.fixture(scope="session")
def device():
    """The default device (on CI: the PoCL CPU device)."""
    return Device()


@pytest.fixture
def rng(request):
    """A generator seeded by the test's own id (its parameters included): each test draws
    the same data whether run alone (``-k``), in any order, or under xdist."""
    return np.random.default_rng(zlib.crc32(request.node.nodeid.encode()))
