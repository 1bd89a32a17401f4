"""Inputs a hostile but ordinary user gives `clrough scan`, `analyze` and the rest: each is
refused in one line (exit 2) before any work, nothing written, never a traceback or a hang."""

import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from clrough.analysis import moments
from clrough.cli import main
from clrough.errors import ParameterError


@pytest.fixture
def files(tmp_path):
    """A Gaussian track (40 x 200) and slider (40 x 40) as .npy, step 0.1."""
    rng = np.random.default_rng(11)
    np.save(tmp_path / "t.npy", rng.standard_normal((40, 200)))
    np.save(tmp_path / "s.npy", rng.standard_normal((40, 40)))
    return tmp_path


def scan(files, *args, track="t.npy", slider="s.npy"):
    return main(
        [
            "scan",
            "--track",
            str(files / track),
            "--slider",
            str(files / slider),
            "--dx",
            "0.1",
            "--out",
            str(files / "out"),
            *args,
        ]
    )


def refused(capsys, files, name):
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith(f"clrough: error: invalid {name}"), err
    assert not (files / "out").exists()
    return err


def test_a_good_scan_is_accepted(files):
    assert scan(files, "-q") == 0


@pytest.mark.parametrize("value", ["0", "-1", "nan", "inf", "1e-300", "1e300"])
def test_rq_star_must_be_a_height_near_the_measured_one(files, capsys, value):
    assert scan(files, "--rq-star", value) == 2
    refused(capsys, files, "--rq-star")


@pytest.mark.parametrize(
    "args, name",
    [
        (["--load-point", "0.2,0.3"], "--load-point"),
        (["--step", "0.2"], "--step"),
        (["--resample", "fourier", "--step", "1e-5"], "--step"),
    ],
)
def test_options_that_would_be_ignored_or_cannot_fit_are_refused(files, capsys, args, name):
    assert scan(files, *args) == 2
    err = refused(capsys, files, name)
    if "1e-5" in args:
        assert "fits in memory" in err


CONSTANT = lambda z: np.full_like(z, 3.0)  # noqa: E731
PLANAR = lambda z: 2.0 + 0.5 * np.arange(z.shape[1]) + 0.25 * np.arange(z.shape[0])[:, None]  # noqa: E731


@pytest.mark.parametrize(
    "heights, level",
    [(CONSTANT, "plane"), (CONSTANT, "none"), (PLANAR, "plane"), (PLANAR, "quadratic")],
)
def test_a_surface_flat_to_rounding_is_refused(files, capsys, heights, level):
    """Levelled, its rms would be float noise (1e-14): no Rq* to scale d0 by."""
    np.save(files / "flat.npy", heights(np.load(files / "t.npy")))
    assert scan(files, "--level", level, track="flat.npy") == 2
    assert "rounding level" in refused(capsys, files, "track")


def test_a_planar_surface_without_levelling_is_rough_enough(files):
    """A plane left unlevelled (--level none) is a legitimate, if odd, input: it varies."""
    z = np.load(files / "t.npy")
    np.save(files / "tilted.npy", z + 0.01 * np.arange(z.shape[1]))
    assert scan(files, "--level", "none", "-q", track="tilted.npy") == 0


def test_a_constant_separation_is_refused_at_the_scan(files, capsys):
    """0/1 heights whose d0 never changes: no distribution to analyse, said at once."""
    rng = np.random.default_rng(2)
    track = np.zeros((40, 200))
    track[7] = 1.0  # a ridge along the whole track
    np.save(files / "ridge.npy", track)
    np.save(files / "binary.npy", (rng.random((40, 40)) < 0.5).astype(float))
    assert scan(files, "--level", "none", track="ridge.npy", slider="binary.npy") == 2
    refused(capsys, files, "d0")


def test_moments_refuse_a_constant_trace():
    d0 = np.random.default_rng(0).standard_normal((3, 64))
    d0[1] = 2.5
    with pytest.raises(ParameterError, match="draw 1 is constant"):
        moments(d0)


def test_complex_heights_are_refused_not_cut(files, capsys):
    z = np.load(files / "t.npy")
    np.save(files / "complex.npy", z + 1j * z)
    assert scan(files, track="complex.npy") == 2
    refused(capsys, files, "track")


def write_xyz(path, x, y, z):
    np.savetxt(path, np.stack([x, y, z], 1), fmt="%.10g")


def test_an_xyz_with_a_repeated_point_is_refused(files, capsys):
    y, x = np.meshgrid(np.arange(40) * 0.1, np.arange(200) * 0.1, indexing="ij")
    z = np.load(files / "t.npy")
    x, y, z = x.ravel(), y.ravel(), z.ravel()
    write_xyz(files / "t.xyz", np.r_[x, x[5]], np.r_[y, y[5]], np.r_[z, 9.0])
    assert scan(files, track="t.xyz") == 2
    assert "repeated" in refused(capsys, files, "track")


def test_an_xyz_spanning_a_huge_grid_is_refused_before_allocating(files, capsys):
    """10^5 points on a diagonal span a 10^5 x 10^5 grid (80 GB of float64)."""
    i = np.arange(100_000, dtype=float)
    write_xyz(files / "t.xyz", i, i, np.sin(i))
    assert scan(files, track="t.xyz") == 2
    assert "fits in memory" in refused(capsys, files, "track")


@pytest.mark.parametrize("special", ["fifo", "header"])
def test_a_special_or_lying_topography_file_is_refused(files, capsys, special):
    if special == "fifo":
        os.mkfifo(files / "bad.npy")
    else:
        with open(files / "bad.npy", "wb") as f:
            np.lib.format.write_array_header_1_0(
                f, {"descr": "<f8", "fortran_order": False, "shape": (10**7, 10**7)}
            )
            f.write(b"\0" * 64)
    assert scan(files, track="bad.npy") == 2
    refused(capsys, files, "track")


SLOW_RUN = [
    "simulate",
    "--alpha",
    "3.2",
    "--b",
    "0.46",
    "--L",
    "150",
    "--draws",
    "500",
    "--seed",
    "0",
]


@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_an_interrupted_run_says_one_line_and_writes_nothing(tmp_path, sig, code):
    out = tmp_path / "run"
    proc = subprocess.Popen(
        [sys.executable, "-m", "clrough", *SLOW_RUN, "-q", "--out", str(out)],
        stderr=subprocess.PIPE,
        text=True,
    )
    time.sleep(6)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == code, err
    assert len(err.strip().splitlines()) == 1 and "nothing half-written" in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == []


@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("run") / "run"
    assert (
        main(
            [
                "simulate",
                "--alpha",
                "4",
                "--b",
                "0.46",
                "--L",
                "6",
                "--draws",
                "2",
                "--seed",
                "1",
                "-q",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    return out


def one_line(capsys, name):
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and f"invalid {name}" in err, err
    return err


@pytest.mark.parametrize(
    "target",
    [
        "a-file",
        "a-file/x.nc",
        "/proc/x.nc",
        "/sys/x.nc",
        "folder",
        "x.csv",
        ".nc",
        "y" * 250 + ".nc",
    ],
)
def test_export_refuses_an_unwritable_target_in_one_line(small_run, tmp_path, capsys, target):
    pytest.importorskip("xarray")
    (tmp_path / "a-file").write_text("mine")
    (tmp_path / "folder").mkdir()
    before = sorted(p.name for p in tmp_path.iterdir())
    out = target if target.startswith("/") else str(tmp_path / target)
    assert main(["export", str(small_run), "--out", out]) == 2
    one_line(capsys, "--out")
    assert sorted(p.name for p in tmp_path.iterdir()) == before
    assert (tmp_path / "a-file").read_text() == "mine"


def test_figures_refuse_a_bad_target_or_device_before_drawing(small_run, tmp_path, capsys):
    (tmp_path / "a-file").write_text("mine")
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "notes.txt").write_text("mine")
    for args, name in [
        (["--out", str(tmp_path / "a-file")], "--out"),
        (["--out", str(tmp_path / "mine")], "--out"),
        (["--out", str(tmp_path / "new"), "--device", "garbage"], "--device"),
    ]:
        assert main(["figures", str(small_run), *args]) == 2
        one_line(capsys, name)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a-file", "mine"]
    assert [p.name for p in (tmp_path / "mine").iterdir()] == ["notes.txt"]


@pytest.mark.slow
def test_figures_are_written_as_a_whole_set_or_not_at_all(small_run, tmp_path, capsys, monkeypatch):
    """A disk that fills after two figures leaves no half set: the old set stays whole."""
    from clrough.figures import batch

    out = tmp_path / "figs"
    assert main(["figures", str(small_run), "--out", str(out), "-q"]) == 0
    before = snapshot(out)
    real = batch.save_figure
    calls = []

    def full_after_two(*args, **kwargs):
        calls.append(1)
        if len(calls) > 2:
            raise OSError(28, "No space left on device")
        return real(*args, **kwargs)

    monkeypatch.setattr(batch, "save_figure", full_after_two)
    assert main(["figures", str(small_run), "--out", str(out), "-q"]) == 2
    assert "No space left on device" in one_line(capsys, "output")
    assert snapshot(out) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["figs"]


def snapshot(folder):
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


@pytest.mark.parametrize(
    "args, name",
    [
        (["--slider-region", "0:2,0:40"], "slider"),  # the Hann window leaves nothing
        (["--track-region", "0:900,0:40"], "--track-region"),
    ],
)
def test_scan_refusals_name_the_users_parameter(files, capsys, args, name):
    assert scan(files, *args) == 2
    refused(capsys, files, name)


@pytest.mark.parametrize("Ls", ["2", "15"])
def test_white_noise_too_small_to_analyse_is_refused_at_simulate(tmp_path, capsys, Ls):
    """Below 16 points the trace's PSD tail fit has < 3 frequencies: refused up front,
    naming Ls, not later by analyze naming k_min, k_max."""
    out = tmp_path / "w"
    assert (
        main(["simulate", "--model", "white", "--Ls", Ls, "--draws", "2", "--out", str(out)]) == 2
    )
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "invalid Ls" in err and not out.exists()
