"""A run folder is replaced only when clrough can prove it wrote it; one writer at a time;
readers never hang on special files and check every file they use."""

import hashlib
import json
import os
import subprocess
import sys
import threading

import numpy as np
import pytest

from clrough.case import Case
from clrough.cli import main
from clrough.errors import ParameterError
from clrough.io import MANIFEST, output_lock

CASE = ["simulate", "--alpha", "4", "--b", "0.46", "--L", "6", "--draws", "2", "--quiet"]


def simulate(out, *args):
    return main([*CASE, "--out", str(out), *args])


def snapshot(folder):
    return {
        str(p.relative_to(folder)): p.read_bytes() if p.is_file() else None
        for p in sorted(folder.rglob("*"))
    }


def one_error_line(capsys, *words):
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("clrough: error: invalid "), err
    for word in words:
        assert word in err, err
    return err


def rewrite_manifest(folder, files):
    """A manifest of clrough's format listing ``files`` with their real digests."""
    digests = {name: hashlib.sha256((folder / name).read_bytes()).hexdigest() for name in files}
    (folder / MANIFEST).write_text(
        json.dumps({"format": "clrough run folder", "schema": 1, "files": digests})
    )


@pytest.fixture
def user_folder(tmp_path):
    """A folder of someone's work that happens to hold a manifest.json."""
    d = tmp_path / "d"
    (d / "src").mkdir(parents=True)
    (d / "thesis.tex").write_text("\\chapter{Results}\n")
    (d / "src" / "main.c").write_text("int main(void) { return 0; }\n")
    (d / MANIFEST).write_text(json.dumps({"name": "app"}))
    return d


@pytest.mark.parametrize("overwrite", [[], ["--overwrite"]])
def test_a_folder_of_the_users_is_never_replaced(user_folder, capsys, overwrite):
    before = snapshot(user_folder)
    assert simulate(user_folder, "--seed", "1", *overwrite) == 2
    err = one_error_line(capsys, "--out", "clrough wrote")
    assert "another run" not in err
    assert snapshot(user_folder) == before
    assert sorted(p.name for p in user_folder.parent.iterdir()) == ["d"]


@pytest.mark.parametrize("extra", ["notes.txt", "sub/notes.txt"])
def test_a_run_folder_with_the_users_files_in_it_is_kept(tmp_path, capsys, extra):
    out = tmp_path / "run"
    assert simulate(out, "--seed", "1") == 0
    (out / extra).parent.mkdir(exist_ok=True)
    (out / extra).write_text("my notes")
    before = snapshot(out)
    capsys.readouterr()
    assert simulate(out, "--seed", "2", "--overwrite") == 2
    one_error_line(capsys, "--out", "not in its manifest.json")
    assert snapshot(out) == before


def test_a_changed_run_file_is_not_replaced(tmp_path, capsys):
    out = tmp_path / "run"
    assert simulate(out, "--seed", "1") == 0
    data = np.load(out / "d0.npy")
    np.save(out / "d0.npy", data + 1)  # somebody's edit: theirs now
    before = snapshot(out)
    capsys.readouterr()
    assert simulate(out, "--seed", "2", "--overwrite") == 2
    one_error_line(capsys, "--out", "changed since clrough wrote it")
    assert snapshot(out) == before


def test_overwrite_removes_only_what_the_manifest_lists(tmp_path):
    """The old run's analysis (listed when written) goes with it; the new run is whole."""
    out = tmp_path / "run"
    assert simulate(out, "--seed", "1", "--save-surfaces") == 0
    assert main(["analyze", str(out)]) == 0
    assert "analysis.json" in json.loads((out / MANIFEST).read_text())["files"]
    assert simulate(out, "--seed", "2", "--overwrite") == 0
    assert sorted(p.name for p in out.iterdir()) == [
        "contacts.npy",
        "d0.npy",
        "manifest.json",
        "summary.json",
    ]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]
    assert Case.read(out).params["seed"] == 2


def test_a_second_writer_is_refused_while_the_first_holds_the_lock(tmp_path, capsys):
    out = tmp_path / "run"
    assert simulate(out, "--seed", "1") == 0
    before = snapshot(out)
    capsys.readouterr()
    with output_lock(out):  # another writer (or reader) at work: here, in a thread
        result = []
        thread = threading.Thread(
            target=lambda: result.append(
                subprocess.run(
                    [
                        sys.executable,
                        "-m",
                        "clrough",
                        *CASE,
                        "--seed",
                        "1",
                        "--overwrite",
                        "--out",
                        str(out),
                    ],
                    capture_output=True,
                    text=True,
                    timeout=120,
                )
            )
        )
        thread.start()
        thread.join()
    proc = result[0]
    assert proc.returncode == 2
    assert len(proc.stderr.strip().splitlines()) == 1 and "lock" in proc.stderr
    assert snapshot(out) == before


def test_analyze_is_refused_while_a_writer_holds_the_run(tmp_path, capsys):
    """The old run's analysis can never land in the new run: analyze reads and writes
    under the folder's lock, which a replacing simulate holds from its check to its rename."""
    out = tmp_path / "run"
    assert simulate(out, "--seed", "1") == 0
    before = snapshot(out)
    capsys.readouterr()
    proc = subprocess.Popen(
        [sys.executable, "-c", HOLD_LOCK, str(out)], stdout=subprocess.PIPE, text=True
    )
    try:
        assert proc.stdout.readline().strip() == "locked"
        assert main(["analyze", str(out)]) == 2
        one_error_line(capsys, "DIR", "lock")
    finally:
        proc.kill()
        proc.wait()
    assert snapshot(out) == before
    assert main(["analyze", str(out)]) == 0  # the lock died with its holder


HOLD_LOCK = """
import sys, time
from clrough.io import output_lock
with output_lock(sys.argv[1]):
    print("locked", flush=True)
    time.sleep(60)
"""

CONCURRENT = """
import sys
from clrough.cli import main
sys.exit(main(sys.argv[1:]))
"""


def test_two_writers_at_once_keep_one_whole_run(tmp_path):
    """Two `simulate --save-surfaces --out same` at once: never both lost. Each either
    wrote the whole run (exit 0) or was refused in one line (exit 2); the run is whole."""
    out = tmp_path / "run"
    args = [*CASE, "--seed", "4", "--save-surfaces", "--out", str(out)]
    procs = [
        subprocess.Popen(
            [sys.executable, "-c", CONCURRENT, *args], stderr=subprocess.PIPE, text=True
        )
        for _ in range(2)
    ]
    results = [(p.wait(timeout=300), p.stderr.read()) for p in procs]
    assert any(code == 0 for code, _ in results), results
    for code, err in results:
        assert code == 0 or (code == 2 and len(err.strip().splitlines()) == 1), results
    case = Case.read(out)
    assert case.params["seed"] == 4
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]


def test_the_current_folder_and_long_names_are_refused_before_any_work(
    tmp_path, capsys, monkeypatch
):
    monkeypatch.chdir(tmp_path)
    for out in ["./", ".", "..", str(tmp_path)]:
        assert simulate(out) == 2
        one_error_line(capsys, "--out", "current folder")
    assert simulate(tmp_path / "a" / ("x" * 250)) == 2
    one_error_line(capsys, "--out", "at most")
    assert list(tmp_path.iterdir()) == []


@pytest.fixture
def run(tmp_path):
    out = tmp_path / "run"
    assert simulate(out, "--seed", "1") == 0
    return out


def analyze_in_child(out, timeout=60):
    return subprocess.run(
        [sys.executable, "-m", "clrough", "analyze", str(out)],
        capture_output=True,
        text=True,
        timeout=timeout,
    )


@pytest.mark.parametrize("special", ["fifo", "dev-zero"])
def test_a_special_file_as_d0_does_not_hang(run, special):
    (run / "d0.npy").unlink()
    if special == "fifo":
        os.mkfifo(run / "d0.npy")
    else:
        os.symlink("/dev/zero", run / "d0.npy")
    proc = analyze_in_child(run)
    assert proc.returncode == 2
    assert len(proc.stderr.strip().splitlines()) == 1 and "d0.npy" in proc.stderr


def test_a_fifo_as_the_manifest_does_not_hang(run):
    (run / MANIFEST).unlink()
    os.mkfifo(run / MANIFEST)
    proc = analyze_in_child(run)
    assert proc.returncode == 2 and "not a regular file" in proc.stderr


@pytest.mark.parametrize("listed", [{}, {"summary.json"}, {"summary.json", "contacts.npy"}])
def test_every_file_a_reader_uses_must_be_listed(run, capsys, listed):
    """A manifest that leaves d0.npy out cannot make a changed d0.npy pass."""
    np.save(run / "d0.npy", np.load(run / "d0.npy") * 2)
    rewrite_manifest(run, listed)
    assert main(["analyze", str(run)]) == 2
    one_error_line(capsys, "listed in manifest.json")


@pytest.mark.parametrize(
    "manifest",
    [
        '{"name": "app"}',
        '[]',
        '{"files": []}',
        '{"files": {"d0.npy": 3}}',
        '{"files": {"../d0.npy": "' + "0" * 64 + '"}}',
        '{"format": "other", "schema": 1, "files": {}}',
        "{",
    ],
)
def test_a_manifest_of_the_wrong_shape_is_invalid(run, capsys, manifest):
    (run / MANIFEST).write_text(manifest)
    assert main(["analyze", str(run)]) == 2
    one_error_line(capsys, "DIR", "manifest.json")


@pytest.mark.parametrize(
    "edit",
    [
        lambda s: s.pop("device"),
        lambda s: s.pop("fft_backend"),
        lambda s: s.pop("version"),
        lambda s: s.update(device="cpu"),
        lambda s: s.update(version=3),
        lambda s: s.update(fft_backend=["scipy"]),
        lambda s: s.update(scan_method=None),
    ],
)
def test_a_summary_without_its_provenance_is_refused(run, capsys, edit):
    summary = json.loads((run / "summary.json").read_text())
    edit(summary)
    (run / "summary.json").write_text(json.dumps(summary))
    rewrite_manifest(run, ["summary.json", "d0.npy", "contacts.npy"])
    assert main(["analyze", str(run)]) == 2
    one_error_line(capsys, "DIR")


def test_an_npy_header_promising_more_than_the_file_holds_is_refused(run, capsys):
    """A 192-byte d0.npy whose header promises 10^7 x 10^7 floats: no MemoryError."""
    with open(run / "d0.npy", "wb") as f:
        np.lib.format.write_array_header_1_0(
            f, {"descr": "<f4", "fortran_order": False, "shape": (10**7, 10**7)}
        )
        f.write(b"\0" * 64)
    rewrite_manifest(run, ["summary.json", "d0.npy", "contacts.npy"])
    assert main(["analyze", str(run)]) == 2
    one_error_line(capsys, "d0.npy")


def test_a_long_value_is_cut_in_the_message():
    message = str(ParameterError("alpha", "> 2", "x" * 900_000))
    assert len(message) < 200 and "900002 characters" in message


# --- random corruption of every file a reader uses ------------------------------------------

from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

READ_FILES = ["d0.npy", "contacts.npy", "summary.json", MANIFEST]
JSON_VALUES = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(2**70), 2**70),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=5),
    st.lists(st.integers(0, 3), max_size=3),
    st.just({}),
)


def json_paths(value, prefix=()):
    """Every key path of a JSON value, the value itself first."""
    yield prefix
    items = (
        value.items()
        if isinstance(value, dict)
        else (enumerate(value) if isinstance(value, list) else ())
    )
    for key, item in items:
        yield from json_paths(item, (*prefix, key))


@st.composite
def corruptions(draw):
    name = draw(st.sampled_from(READ_FILES))
    kind = draw(
        st.sampled_from(
            ["truncate", "flip", "garbage", "delete", "fifo", "dev-zero", "folder", "json-value"]
        )
    )
    return name, kind, draw(st.integers(0, 10**6)), draw(JSON_VALUES), draw(st.booleans())


def corrupt(folder, name, kind, where, value):
    path = folder / name
    data = path.read_bytes()
    if kind == "truncate":
        path.write_bytes(data[: where % len(data)])
    elif kind == "flip":
        flipped = bytearray(data)
        flipped[where % len(data)] ^= 1 << (where % 8)
        path.write_bytes(bytes(flipped))
    elif kind == "garbage":
        path.write_bytes(np.random.default_rng(where).bytes(where % 400))
    elif kind == "json-value" and name.endswith(".json"):
        content = json.loads(data)
        paths = list(json_paths(content))
        target = paths[where % len(paths)]
        if not target:
            content = value
        else:
            parent = content
            for key in target[:-1]:
                parent = parent[key]
            parent[target[-1]] = value
        path.write_text(json.dumps(content))
    else:
        path.unlink()
        if kind == "fifo":
            os.mkfifo(path)
        elif kind == "dev-zero":
            os.symlink("/dev/zero", path)
        elif kind == "folder":
            path.mkdir()


@pytest.fixture(scope="module")
def pristine(tmp_path_factory):
    out = tmp_path_factory.mktemp("pristine") / "run"
    assert simulate(out, "--seed", "5") == 0
    return out


@pytest.mark.slow
@settings(
    deadline=15_000,
    max_examples=150,
    database=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
@given(corruptions())
def test_a_corrupted_run_folder_is_read_right_or_refused_in_one_line(
    pristine, capsys, tmp_path_factory, change
):
    """Any one file a reader uses, damaged in any way (and the manifest made to agree with
    it, or not): analyze and simulate --overwrite exit 0, or exit 2 with one line; never a
    traceback or a hang; the user's file beside the run is never touched. Unless the
    manifest was made to agree, a damaged file is always refused."""
    import shutil

    name, kind, where, value, rehash = change
    root = tmp_path_factory.mktemp("corrupt")
    run = root / "run"
    shutil.copytree(pristine, run)
    (root / "notes.txt").write_text("mine")
    corrupt(run, name, kind, where, value)
    if rehash and name != MANIFEST and (run / name).is_file():
        rewrite_manifest(run, [n for n in READ_FILES[:3] if (run / n).is_file()])
    changed = (
        not (run / name).is_file()
        or not (pristine / name).is_file()
        or (run / name).read_bytes() != (pristine / name).read_bytes()
    )
    capsys.readouterr()
    for argv in (["analyze", str(run)], [*CASE, "--seed", "5", "--overwrite", "--out", str(run)]):
        code = main(argv)
        err = capsys.readouterr().err.strip()
        assert code in (0, 2), (argv, err)
        if code == 2:
            assert len(err.splitlines()) == 1 and err.startswith("clrough: error: invalid")
        elif argv[0] == "analyze" and changed and not rehash:
            pytest.fail(f"a damaged {name} ({kind}) was analysed")
    assert (root / "notes.txt").read_text() == "mine"


@pytest.mark.parametrize("out", ["run", "", "run/figures"])
def test_figures_are_never_written_over_or_into_their_input(tmp_path, capsys, out):
    """The run folder itself, a folder holding it, or a folder inside it: all refused."""
    run = tmp_path / "w" / "run"
    assert simulate(run) == 0
    before = snapshot(tmp_path)
    capsys.readouterr()
    assert main(["figures", str(run), "--out", str(tmp_path / "w" / out), "--quiet"]) == 2
    one_error_line(capsys, "--out", "apart from the input DIR")
    assert snapshot(tmp_path) == before


def test_a_scan_is_never_written_over_its_own_surfaces(tmp_path, capsys):
    run = tmp_path / "run"
    assert simulate(run, "--save-surfaces") == 0
    before = snapshot(tmp_path)
    capsys.readouterr()
    surfaces = ["--track", str(run / "track_0000.npy"), "--slider", str(run / "slider_0000.npy")]
    args = ["scan", *surfaces, "--dx", "1", "--quiet", "--overwrite", "--out"]
    assert main([*args, str(run)]) == 2
    one_error_line(capsys, "--out", "apart from the input --track")
    assert snapshot(tmp_path) == before
    assert main([*args, str(tmp_path / "scan")]) == 0  # elsewhere: scanned


@pytest.mark.parametrize("command", ["simulate", "figures"])
def test_an_empty_folder_is_replaced_without_leftovers(tmp_path, command):
    out = tmp_path / "empty"
    if command == "figures":
        assert simulate(tmp_path / "run") == 0
    out.mkdir()
    if command == "simulate":
        assert simulate(out) == 0
        assert Case.read(out).draws == 2
    else:
        assert main(["figures", str(tmp_path / "run"), "--out", str(out), "--quiet"]) == 0
        assert (out / "report.html").is_file()
    assert not [p.name for p in tmp_path.iterdir() if p.name.startswith(".")]


def test_a_folder_gets_the_mode_of_a_mkdir_and_a_replaced_one_keeps_its_own(tmp_path):
    old = os.umask(0o027)
    try:
        assert simulate(tmp_path / "run", "--seed", "1") == 0
        assert (tmp_path / "run").stat().st_mode & 0o7777 == 0o750
        (tmp_path / "run").chmod(0o705)
        assert simulate(tmp_path / "run", "--seed", "2", "--overwrite") == 0
        assert (tmp_path / "run").stat().st_mode & 0o7777 == 0o705
        (tmp_path / "empty").mkdir()
        (tmp_path / "empty").chmod(0o711)
        assert simulate(tmp_path / "empty") == 0
        assert (tmp_path / "empty").stat().st_mode & 0o7777 == 0o711
    finally:
        os.umask(old)


def test_a_failed_swap_puts_the_old_folder_back(tmp_path, monkeypatch):
    from clrough.io import WriteError, write_folder

    out = tmp_path / "run"
    assert simulate(out, "--seed", "1") == 0
    before = snapshot(out)
    rename = os.rename

    def failing(src, dst):
        if ".tmp-" in os.fspath(src):
            raise OSError(28, "No space left on device")
        return rename(src, dst)

    monkeypatch.setattr(os, "rename", failing)
    with pytest.raises(WriteError, match="No space left"):
        write_folder(out, {"summary.json": {"params": {}}})
    assert snapshot(out) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]


@pytest.mark.parametrize("overwrite", [[], ["--overwrite"]])
def test_a_symlink_as_out_is_refused(tmp_path, capsys, overwrite):
    (tmp_path / "f2").mkdir()
    (tmp_path / "lnk").symlink_to("f2")
    assert simulate(tmp_path / "lnk", *overwrite) == 2
    one_error_line(capsys, "--out", "symbolic link")
    assert os.readlink(tmp_path / "lnk") == "f2" and list((tmp_path / "f2").iterdir()) == []
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f2", "lnk"]


def test_a_leftover_link_beside_out_is_not_followed(tmp_path):
    """A link named as an interrupted write's old folder may point at a run: never emptied."""
    target = tmp_path / "target"
    assert simulate(target, "--seed", "1") == 0
    before = snapshot(target)
    (tmp_path / ".run.old-abcd1234").symlink_to("target")
    assert simulate(tmp_path / "run", "--seed", "2") == 0
    assert snapshot(target) == before
