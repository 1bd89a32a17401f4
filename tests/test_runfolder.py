"""Run folders are whole or absent: swapped in at once, checked on read, never mixed."""

import json
import subprocess
import sys

import numpy as np
import pytest

from clrough.cli import main
from clrough.case import Case

CASE = ["simulate", "--alpha", "4", "--b", "0.46", "--L", "6", "--draws", "2", "--quiet"]

KILLED_AT_SWAP = """
import os, sys
from clrough.cli import main
calls = []
real_rename = os.rename
def rename(src, dst):  # the second rename (new folder into place) never happens: kill -9
    calls.append(src)
    if len(calls) == 2:
        os._exit(9)
    real_rename(src, dst)
os.rename = rename
main(sys.argv[1:])
"""


def simulate(out, *args):
    return main([*CASE, "--out", str(out), *args])


def test_a_kill_between_the_renames_leaves_no_mixed_run(tmp_path, capsys):
    """Killed between moving the old run aside and moving the new one in: the folder is
    absent (not old files beside new ones), `analyze` says so, and the next run is whole."""
    out = tmp_path / "run"
    assert simulate(out, "--seed", "1", "--save-surfaces") == 0
    proc = subprocess.run(
        [sys.executable, "-c", KILLED_AT_SWAP, *CASE, "--seed", "1", "--out", str(out)],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 9
    assert not out.exists()
    assert main(["analyze", str(out)]) == 2
    assert "invalid DIR" in capsys.readouterr().err
    assert simulate(out, "--seed", "1") == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]  # leftovers cleaned
    assert sorted(p.name for p in out.iterdir()) == [
        "contacts.npy",
        "d0.npy",
        "manifest.json",
        "summary.json",
    ]


def test_a_run_of_other_parameters_is_kept_unless_overwrite(tmp_path, capsys):
    out = tmp_path / "run"
    assert simulate(out, "--seed", "1", "--save-surfaces") == 0
    assert main(["analyze", str(out)]) == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    capsys.readouterr()
    assert simulate(out, "--seed", "7") == 2  # refused before any work
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "invalid --out" in err and "--overwrite" in err
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert simulate(out, "--seed", "7", "--overwrite") == 0
    # the old analysis and surfaces went with the old run
    assert sorted(p.name for p in out.iterdir()) == [
        "contacts.npy",
        "d0.npy",
        "manifest.json",
        "summary.json",
    ]
    case = Case.read(out)
    assert case.params["seed"] == 7 and case.d0.shape == (2, case.grid["positions"])


def test_the_same_run_again_replaces_it(tmp_path):
    out = tmp_path / "run"
    assert simulate(out, "--seed", "3") == 0
    first = (out / "d0.npy").read_bytes()
    assert simulate(out, "--seed", "3") == 0
    assert (out / "d0.npy").read_bytes() == first


def test_flipped_bytes_are_refused(tmp_path, capsys):
    out = tmp_path / "run"
    assert simulate(out) == 0
    data = bytearray((out / "d0.npy").read_bytes())
    data[200:260] = bytes(b ^ 0xFF for b in data[200:260])  # inside the float data
    (out / "d0.npy").write_bytes(bytes(data))
    assert np.load(out / "d0.npy").shape[0] == 2  # still a valid .npy file
    assert main(["analyze", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "invalid d0.npy" in err and "SHA-256" in err
    assert not (out / "analysis.json").exists()


@pytest.mark.parametrize("make", ["file", "other files", "empty string"])
def test_out_that_would_lose_data_is_refused_before_any_work(tmp_path, capsys, make):
    if make == "file":
        out = tmp_path / "taken"
        out.write_text("mine")
    elif make == "other files":
        out = tmp_path / "notes"
        out.mkdir()
        (out / "thesis.tex").write_text("mine")
    else:
        out = ""
    assert main([*CASE, "--out", str(out), "--overwrite"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "invalid --out" in err
    if make == "file":
        assert out.read_text() == "mine"
    elif make == "other files":
        assert [p.name for p in out.iterdir()] == ["thesis.tex"]


def test_summary_json_lists_every_file_in_the_manifest(tmp_path):
    out = tmp_path / "run"
    assert simulate(out, "--save-surfaces") == 0
    manifest = json.loads((out / "manifest.json").read_text())["files"]
    assert set(manifest) == {p.name for p in out.iterdir()} - {"manifest.json"}
