"""Issue 26, the store's part: a folder is a store only if clrough wrote it (nothing of the
user's is replaced or removed), claims are leases, nothing read can hang, and every byte a
reader uses is checked."""

import json
import os
import socket
import time
from pathlib import Path

import pytest

from clrough import store as store_module
from clrough.campaign import load_campaign, sweep
from clrough.cli import main
from clrough.store import STORE_FORMAT, STORE_SCHEMA, Store

TINY = "draws = 2\nseed = 3\n[[grid]]\nalpha = 4.0\nb = 0.46\nL_tilde = 6\n"


def tree(root):
    """Every path under ``root`` with its bytes (None for a folder): what "untouched"
    compares."""
    return {str(p.relative_to(root)): None if p.is_dir() else p.read_bytes()
            for p in sorted(Path(root).rglob("*"))}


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
        (root / "campaign.json").write_text(json.dumps(
            {"format": STORE_FORMAT, "schema": STORE_SCHEMA, "campaign": "c",
             "tasks": [{"alpha": "4", "b": 0.46}]}))
    elif kind == "a newer schema":
        (root / "campaign.json").write_text(json.dumps(
            {"format": STORE_FORMAT, "schema": STORE_SCHEMA + 1, "campaign": "c", "tasks": []}))
    return root


@pytest.mark.parametrize("kind", ["any campaign.json", "empty draws", "tasks of the wrong type",
                                  "tasks of the wrong shape", "a newer schema"])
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


@pytest.mark.parametrize("file, content", [("summary.csv", "quarter,revenue\n"),
                                           ("failures.log", "the user's log\n")])
def test_a_stores_files_of_another_shape_are_never_replaced(tmp_path, capsys, tiny_store,
                                                              file, content):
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
    code, out_text, err = run(["sweep", str(tmp_path / "c.toml"), "--out", str(out), "-q"],
                              capsys)
    assert code == 0, err
    record = json.loads((out / "campaign.json").read_text())
    assert (record["format"], record["schema"], record["tasks"]) == (STORE_FORMAT,
                                                                     STORE_SCHEMA, tasks)
    assert (out / "notes.txt").read_text() == "kept"
    assert (out / "summary.csv").read_text() == (tiny_store / "summary.csv").read_text()


# --- claims are leases ---------------------------------------------------------------------

TASK = {"alpha": 4.0, "b": 0.46, "L_tilde": 6.0, "draw": 0, "seed": 3, "kL_factor": 1.0,
        "fft": "scipy", "scan": "pruned"}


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
        monkeypatch.setattr(store_module.socket, "gethostname", lambda: "elsewhere.example")
        assert not store.claim(TASK)
        monkeypatch.setattr(store_module.socket, "gethostname", real_host)
    assert not store.claim_path(TASK).exists()
    monkeypatch.setattr(store_module, "CLAIM_RENEW_S", 60)  # a holder that stopped renewing
    assert store.claim(TASK)
    time.sleep(1)
    monkeypatch.setattr(store_module.socket, "gethostname", lambda: "elsewhere.example")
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
