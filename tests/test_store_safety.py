"""Issue 26, the store's part: a folder is a store only if clrough wrote it (nothing of the
user's is replaced or removed), claims are leases, nothing read can hang, and every byte a
reader uses is checked."""

import json
import os
import socket
import time
from pathlib import Path

import pytest
from conftest import rewrite_draw

from clrough import store as store_module
from clrough.store import claims as claims_module  # its socket: the private names moved
from clrough.store import draws as draws_module  # its _checksum
from clrough.campaign import load_campaign, sweep
from clrough.cli import main
from clrough.store import STORE_FORMAT, STORE_SCHEMA, Store

TINY = "draws = 2\nseed = 3\n[[grid]]\nalpha = 4.0\nb = 0.46\nL_tilde = 6\n"


def tree(root):
    """Every path under ``root`` with its bytes (None for a folder): what "untouched"
    compares."""
    return {
        str(p.relative_to(root)): None if p.is_dir() else p.read_bytes()
        for p in sorted(Path(root).rglob("*"))
    }


def run(argv, capsys):
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def refused(code, err, name):
    """Exit 2 and exactly one line on stderr, naming ``name``."""
    lines = err.strip().splitlines()
    return code == 2 and len(lines) == 1 and lines[0].startswith(f"clrough: error: invalid {name}")


@pytest.fixture(scope="module")
def tiny_store(tmp_path_factory):
    """The tiny campaign swept once (a store as clrough writes it)."""
    root = tmp_path_factory.mktemp("tiny")
    (root / "c.toml").write_text(TINY)
    report = sweep(load_campaign(root / "c.toml"), root / "store", workers=1, progress=False)
    assert report.failures == [] and report.computed == 2
    return root / "store"


def _user_folder(root, kind):
    """A folder of the user's that holds some of a store's names."""
    root.mkdir()
    (root / "notes.txt").write_text("the user's notes")
    (root / "summary.csv").write_text("quarter,revenue\nQ1,12\n")
    if kind == "any campaign.json":
        (root / "campaign.json").write_text('{"my": "marketing"}')
        (root / "failures.log").write_text("the user's log\n")
    elif kind == "empty draws":
        (root / "draws").mkdir()
    elif kind == "tasks of the wrong type":
        (root / "campaign.json").write_text('{"campaign": "c", "tasks": "all of them"}')
    elif kind == "tasks of the wrong shape":
        (root / "campaign.json").write_text(
            json.dumps(
                {
                    "format": STORE_FORMAT,
                    "schema": STORE_SCHEMA,
                    "campaign": "c",
                    "tasks": [{"alpha": "4", "b": 0.46}],
                }
            )
        )
    elif kind == "a newer schema":
        (root / "campaign.json").write_text(
            json.dumps(
                {"format": STORE_FORMAT, "schema": STORE_SCHEMA + 1, "campaign": "c", "tasks": []}
            )
        )
    return root


@pytest.mark.parametrize(
    "kind",
    [
        "any campaign.json",
        "empty draws",
        "tasks of the wrong type",
        "tasks of the wrong shape",
        "a newer schema",
    ],
)
@pytest.mark.parametrize("flags", [[], ["-q"], ["-v"]])
def test_a_folder_clrough_did_not_write_is_refused(tmp_path, capsys, kind, flags):
    (tmp_path / "c.toml").write_text(TINY)
    out = _user_folder(tmp_path / "it", kind)
    before = tree(tmp_path)
    code, _, err = run(["sweep", str(tmp_path / "c.toml"), "--out", str(out), *flags], capsys)
    assert refused(code, err, "--out"), err
    code, _, err = run(["collect", str(out), *flags], capsys)
    assert refused(code, err, "DIR"), err
    assert tree(tmp_path) == before


@pytest.mark.parametrize(
    "file, content", [("summary.csv", "quarter,revenue\n"), ("failures.log", "the user's log\n")]
)
def test_a_stores_files_of_another_shape_are_never_replaced(
    tmp_path, capsys, tiny_store, file, content
):
    """A store's summary.csv or failures.log that clrough did not write: refused, kept."""
    import shutil

    (tmp_path / "c.toml").write_text(TINY)
    out = tmp_path / "store"
    shutil.copytree(tiny_store, out)
    (out / file).write_text(content)
    before = tree(tmp_path)
    code, _, err = run(["sweep", str(tmp_path / "c.toml"), "--out", str(out), "-q"], capsys)
    assert refused(code, err, "--out") and file in err, err
    code, _, err = run(["collect", str(out)], capsys)
    assert refused(code, err, "DIR") and file in err, err
    assert tree(tmp_path) == before


def test_a_store_of_schema_1_is_resumed_and_marked(tmp_path, capsys, tiny_store):
    """campaign.json of exactly the old shape: a sweep resumes it (its draws recomputed: their
    meta was not checksummed) and marks it; readers ask for that sweep first."""
    (tmp_path / "c.toml").write_text(TINY)
    out = tmp_path / "old"
    out.mkdir()
    tasks = load_campaign(tmp_path / "c.toml").tasks()
    (out / "campaign.json").write_text(json.dumps({"campaign": "c", "tasks": tasks}))
    (out / "notes.txt").write_text("kept")
    code, _, err = run(["collect", str(out)], capsys)
    assert refused(code, err, "DIR") and "schema 1" in err, err
    code, out_text, err = run(["sweep", str(tmp_path / "c.toml"), "--out", str(out), "-q"], capsys)
    assert code == 0, err
    record = json.loads((out / "campaign.json").read_text())
    assert (record["format"], record["schema"], record["tasks"]) == (
        STORE_FORMAT,
        STORE_SCHEMA,
        tasks,
    )
    assert (out / "notes.txt").read_text() == "kept"
    assert (out / "summary.csv").read_text() == (tiny_store / "summary.csv").read_text()


# --- claims are leases ---------------------------------------------------------------------

TASK = {
    "alpha": 4.0,
    "b": 0.46,
    "L_tilde": 6.0,
    "draw": 0,
    "seed": 3,
    "kL_factor": 1.0,
    "fft": "scipy",
    "scan": "pruned",
}


def _foreign_claim(store, task, age_s):
    """A claim of a process on another host, last renewed ``age_s`` ago."""
    path = store.claim_path(task)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps({"host": "elsewhere.example", "pid": 1, "time": 0}))
    os.utime(path, (time.time() - age_s,) * 2)
    return path


@pytest.mark.parametrize("age_s, taken", [(store_module.CLAIM_LEASE_S + 60, True), (5, False)])
def test_a_claim_of_another_host_lapses_with_its_lease(tmp_path, age_s, taken):
    store = Store(tmp_path)
    path = _foreign_claim(store, TASK, age_s)
    assert store.claim(TASK) is taken
    holder = json.loads(path.read_text())["host"]
    assert holder == (socket.gethostname() if taken else "elsewhere.example")


def test_a_renewing_holders_claim_is_never_taken(tmp_path, monkeypatch):
    """Held past several leases by a holder that renews it: another host leaves it; once
    released, it is free."""
    monkeypatch.setattr(store_module, "CLAIM_LEASE_S", 0.5)
    monkeypatch.setattr(store_module, "CLAIM_RENEW_S", 0.05)
    store = Store(tmp_path)
    real_host = socket.gethostname
    with store.held(TASK) as mine:
        assert mine
        time.sleep(1.5)  # three leases
        monkeypatch.setattr(claims_module.socket, "gethostname", lambda: "elsewhere.example")
        assert not store.claim(TASK)
        monkeypatch.setattr(claims_module.socket, "gethostname", real_host)
    assert not store.claim_path(TASK).exists()
    monkeypatch.setattr(store_module, "CLAIM_RENEW_S", 60)  # a holder that stopped renewing
    assert store.claim(TASK)
    time.sleep(1)
    monkeypatch.setattr(claims_module.socket, "gethostname", lambda: "elsewhere.example")
    assert store.claim(TASK)


def _counts(line):
    """{what: n} of the sweep's end line, and its total."""
    total = int(line.split(": ", 1)[1].split(" draws")[0])
    parts = line.split(" cases: ", 1)[1].split(";")[0].split(", ")
    counts = {}
    for part in parts:
        n, what = part.split(" ", 1)
        counts[what.split(" (")[0]] = int(n)
    return counts, total


@pytest.mark.slow
def test_the_end_line_adds_up_after_a_restart(tmp_path, capsys):
    """A draw held by a live sweep elsewhere: left to it, then (its lease lapsed) computed;
    each end line's counts sum to the draws."""
    (tmp_path / "c.toml").write_text(TINY)
    out = tmp_path / "store"
    tasks = load_campaign(tmp_path / "c.toml").tasks()
    out.mkdir()
    Store(out).scope(str(tmp_path / "c.toml"), tasks)  # as the other sweep made it
    _foreign_claim(Store(out), tasks[1], 5)
    code, text, err = run(["sweep", str(tmp_path / "c.toml"), "--out", str(out), "-q"], capsys)
    counts, total = _counts(text.strip())
    assert code == 0 and sum(counts.values()) == total == 2, text
    assert counts["computed"] == 1 and counts["left to another sweep"] == 1
    _foreign_claim(Store(out), tasks[1], store_module.CLAIM_LEASE_S + 60)
    code, text, err = run(["sweep", str(tmp_path / "c.toml"), "--out", str(out), "-q"], capsys)
    counts, total = _counts(text.strip())
    assert code == 0 and sum(counts.values()) == total == 2, text
    assert (counts["already stored"], counts["computed"]) == (1, 1)
    assert not list((out / "draws").glob("*.claim"))


# --- nothing read can hang, nothing read is trusted unchecked -------------------------------


def bounded(function, seconds=10):
    """``function()``'s value, computed in a thread that must end within ``seconds``."""
    import threading

    result = {}
    thread = threading.Thread(target=lambda: result.update(value=function()), daemon=True)
    thread.start()
    thread.join(seconds)
    assert not thread.is_alive(), f"{function} hung"
    return result["value"]


@pytest.fixture
def copied(tmp_path, tiny_store):
    """A copy of the tiny store, with a file of the user's in it."""
    import shutil

    root = tmp_path / "store"
    shutil.copytree(tiny_store, root)
    (root / "notes.txt").write_text("the user's")
    return root


def _draw_file(root, index=0):
    return sorted((root / "draws").glob("*.npz"))[index]


@pytest.mark.parametrize("kind", ["fifo", "dev-zero"])
def test_a_draw_or_claim_that_is_no_regular_file_never_hangs(copied, capsys, kind):
    victim = _draw_file(copied)
    claim = victim.with_suffix(".claim")
    for path in (victim, claim):
        path.unlink(missing_ok=True)
        if kind == "fifo":
            os.mkfifo(path)
        else:
            path.symlink_to("/dev/zero")
    store = Store(copied)
    task = json.loads((copied / "campaign.json").read_text())["tasks"]
    task = next(t for t in task if store.path(t) == victim)
    assert bounded(lambda: store.status(task)).startswith("corrupt")
    assert bounded(lambda: store.claim(task))  # a claim that is no file is damaged: taken
    store.release(task)
    code, _, err = bounded(lambda: run(["collect", str(copied)], capsys))
    assert code == 0 and victim.name in err
    assert (copied / "summary.csv").read_text().count("\n") == 2  # header, the case's row


def test_a_header_promising_more_than_its_member_holds_is_corrupt(copied):
    """A d0.npy member of 192 bytes whose header promises 10^7 x 10^7 floats: corrupt (no
    MemoryError, nothing allocated)."""
    import io
    import zipfile

    import numpy as np

    victim = _draw_file(copied)
    header = io.BytesIO()
    np.lib.format.write_array_header_1_0(
        header, {"descr": "<f4", "fortran_order": False, "shape": (10**7, 10**7)}
    )
    with zipfile.ZipFile(victim, "a") as archive, pytest.warns(UserWarning, match="Duplicate"):
        archive.writestr("d0.npy", header.getvalue().ljust(192, b"\0"))  # a second d0.npy
    with pytest.raises(store_module.CorruptResult):
        Store(copied).read(victim)
    with zipfile.ZipFile(victim, "w") as archive:  # the only one
        archive.writestr("d0.npy", header.getvalue().ljust(192, b"\0"))
        archive.writestr("meta.npy", b"")
    with pytest.raises(store_module.CorruptResult, match="promises"):
        Store(copied).read(victim)


def _valid_checksum(meta, arrays):
    meta["checksum"] = draws_module._checksum(meta, arrays)


@pytest.mark.slow
@pytest.mark.parametrize(
    "change",
    [
        lambda meta, arrays: meta["summary"].update(N=1e9),  # an edited meta
        lambda meta, arrays: meta["summary"].update(delta_z=0.9),
        lambda meta, arrays: meta.pop("schema"),  # an older clrough's draw
        lambda meta, arrays: (
            arrays.update(d0=arrays["d0"].astype("f8")),
            _valid_checksum(meta, arrays),
        ),
        lambda meta, arrays: (arrays.update(d0=arrays["d0"][:-1]), _valid_checksum(meta, arrays)),
        lambda meta, arrays: (
            arrays["d0"].__setitem__(3, float("nan")),
            _valid_checksum(meta, arrays),
        ),
        lambda meta, arrays: (
            arrays.update(contacts=arrays["contacts"][:, :1]),
            _valid_checksum(meta, arrays),
        ),
    ],
    ids=["N", "delta_z", "schema 1", "d0 float64", "d0 short", "d0 NaN", "contacts shape"],
)
def test_a_draw_is_used_only_if_all_of_it_checks(copied, tiny_store, capsys, change):
    victim = _draw_file(copied, 1)
    rewrite_draw(victim, change)
    found, rejected = store_module.cases(copied)
    assert len(rejected) == 1 and victim.name in rejected[0]
    assert [c.draws for c in found] == [1]
    (copied / "c.toml").write_text(TINY)
    report = sweep(load_campaign(copied / "c.toml"), copied, workers=1, progress=False)
    assert len(report.recomputed) == 1 and report.computed == 1
    assert (copied / "summary.csv").read_text() == (tiny_store / "summary.csv").read_text()
    assert (copied / "notes.txt").read_text() == "the user's"


# --- the cluster: refused in bounded time, before anything is made ---------------------------


@pytest.fixture
def silent_listener():
    """A TCP listener on 127.0.0.1 that accepts connections and never says anything."""
    import threading

    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen()
    held = []

    def accept():
        while True:
            try:
                held.append(server.accept()[0])
            except OSError:  # closed
                return

    threading.Thread(target=accept, daemon=True).start()
    yield f"tcp://127.0.0.1:{server.getsockname()[1]}"
    server.close()
    for connection in held:
        connection.close()


def _sweep_refused(tmp_path, capsys, args, name="--scheduler"):
    """``clrough sweep`` with ``args``: refused in one line naming ``name``, nothing made."""
    (tmp_path / "c.toml").write_text(TINY)
    before = tree(tmp_path)
    started = time.monotonic()
    code, _, err = bounded(
        lambda: run(
            ["sweep", str(tmp_path / "c.toml"), "--out", str(tmp_path / "store"), *args], capsys
        ),
        60,
    )
    assert refused(code, err, name), err
    assert tree(tmp_path) == before
    return err, time.monotonic() - started


def test_a_silent_listener_as_scheduler_is_refused_in_time(
    tmp_path, capsys, monkeypatch, silent_listener
):
    from clrough import campaign

    monkeypatch.setattr(campaign, "SCHEDULER_TIMEOUT_S", 1)
    err, seconds = _sweep_refused(tmp_path, capsys, ["--scheduler", silent_listener])
    assert "did not answer as a Dask scheduler within 1 s" in err and seconds < 5


@pytest.mark.parametrize("scheme", ["ucx", "http", "tls"])
def test_a_scheduler_of_another_protocol_is_refused_saying_so(tmp_path, capsys, scheme):
    err, _ = _sweep_refused(tmp_path, capsys, ["--scheduler", f"{scheme}://127.0.0.1:8786"])
    assert f"only tcp:// is supported, not {scheme}://" in err


def test_a_scheduler_without_workers_is_refused(tmp_path, capsys, monkeypatch):
    import subprocess
    import sys
    from clrough import campaign

    monkeypatch.setattr(campaign, "WORKERS_TIMEOUT_S", 1)
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    scheduler = subprocess.Popen(
        [
            Path(sys.executable).parent / "dask",
            "scheduler",
            "--host",
            "127.0.0.1",
            "--port",
            str(port),
            "--no-dashboard",
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            try:
                socket.create_connection(("127.0.0.1", port), timeout=1).close()
                break
            except OSError:
                time.sleep(0.1)
        err, _ = _sweep_refused(tmp_path, capsys, ["--scheduler", f"tcp://127.0.0.1:{port}"])
        assert "at least one worker (none joined within 1 s)" in err
    finally:
        scheduler.terminate()
        scheduler.wait(timeout=30)


@pytest.mark.parametrize("variable", ["CLROUGH_KERNEL_SHAPE", "CLROUGH_DEVICE", "PYOPENCL_CTX"])
def test_the_environment_is_checked_before_anything(tmp_path, capsys, monkeypatch, variable):
    monkeypatch.setenv(variable, "garbage")
    _sweep_refused(tmp_path, capsys, ["--workers", "1"], f"${variable}")


@pytest.mark.slow
def test_quiet_means_quiet(copied, capsys):
    """-q: no store warning (a corrupt draw left out, recomputed), no Dask port warning
    (the port of Dask's HTTP server, 8787, taken)."""
    import subprocess
    import sys

    taken = socket.socket()
    try:
        taken.bind(("127.0.0.1", 8787))
        taken.listen()
    except OSError:  # taken already
        pass
    try:
        victim = _draw_file(copied)
        victim.write_bytes(victim.read_bytes()[:300])
        code, _, err = run(["collect", str(copied), "-q"], capsys)
        assert (code, err) == (0, "")
        code, _, err = run(["collect", str(copied)], capsys)
        assert code == 0 and victim.name in err
        (copied / "c.toml").write_text(TINY)
        result = subprocess.run(
            [
                sys.executable,
                "-m",
                "clrough.cli",
                "sweep",
                str(copied / "c.toml"),
                "--out",
                str(copied),
                "--workers",
                "1",
                "-q",
            ],
            capture_output=True,
            text=True,
            timeout=300,
        )
        assert (result.returncode, result.stderr) == (0, ""), result.stderr
    finally:
        taken.close()


@pytest.mark.parametrize("method", [8, 12, 14, 99])
def test_a_draw_of_another_compression_is_corrupt(copied, method):
    """The members' compression method (central directory) set to deflate, bzip2, lzma or
    none known: corrupt, never a traceback."""
    import struct

    victim = _draw_file(copied)
    data = bytearray(victim.read_bytes())
    at = data.find(b"PK\x01\x02")
    while at >= 0:
        struct.pack_into("<H", data, at + 10, method)
        at = data.find(b"PK\x01\x02", at + 4)
    victim.write_bytes(bytes(data))
    with pytest.raises(store_module.CorruptResult):
        Store(copied).read(victim)
