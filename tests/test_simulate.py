import json

import numpy as np
import pyopencl as cl
import pytest

from clrough.cli import main
from clrough.errors import ParameterError
from clrough.model import Model
from clrough.scan import scan_reference
from clrough.simulate import simulate

SMALL = ["--alpha", "4", "--b", "0.46", "--L", "8", "--draws", "2", "--quiet"]


def test_summary_contract(device):
    model = Model.from_dimensionless(4.0, 0.46, 8)
    run = simulate(model, draws=3, seed=5, device=device)
    s = run.summary
    assert run.d0.dtype == np.float32 and run.d0.shape == (3, model.grid.positions)
    assert s["params"]["draws"] == 3 and s["params"]["seed"] == 5
    assert s["params"]["kL"] == pytest.approx(1 / 8)
    assert s["grid"]["positions"] == 4 * model.grid.Ls + 1
    assert s["grid"]["dU"] == pytest.approx(model.grid.dx)  # lambda0 = 1
    assert s["N"] == pytest.approx(4 / np.pi * 64)
    assert [p["mean"] for p in s["per_draw"]] == pytest.approx(run.d0.mean(axis=1), rel=1e-6)
    assert s["std"]["value"] == pytest.approx(run.d0.std(axis=1).mean(), rel=1e-5)
    assert s["std"]["spread"] == pytest.approx(run.d0.std(axis=1).std(ddof=1), rel=1e-4)
    assert s["device"]["name"] == device.info["name"]
    assert s["fft_backend"] == "scipy" and s["scan_method"] == "pruned"
    assert set(s["timings"]) == {"generate_s", "scan_s", "total_s"}
    assert not np.array_equal(run.d0[0], run.d0[1])
    again = simulate(model, draws=3, seed=5, device=device)
    assert np.array_equal(again.d0, run.d0)
    assert not np.array_equal(simulate(model, draws=1, seed=6, device=device).d0[0], run.d0[0])


def test_cli_run_and_saved_surfaces_recompute_d0(tmp_path):
    out = tmp_path / "run"
    assert main(["simulate", *SMALL, "--seed", "3", "--out", str(out), "--save-surfaces"]) == 0
    d0 = np.load(out / "d0.npy")
    summary = json.loads((out / "summary.json").read_text())
    rq_star = np.float32(np.sqrt(2.0) * summary["params"]["Rq"])
    for draw in range(2):
        track = np.load(out / f"track_{draw:04d}.npy")
        slider = np.load(out / f"slider_{draw:04d}.npy")
        assert track.shape == tuple(summary["grid"]["track_shape"])
        assert np.array_equal(scan_reference(track, slider) / rq_star, d0[draw])
    assert not list(out.glob(".*tmp*"))


@pytest.mark.parametrize(
    "args, name",
    [
        (["--alpha", "2", "--b", "0.46", "--L", "20"], "alpha"),
        (["--alpha", "3", "--b", "0", "--L", "20"], "b"),
        (["--alpha", "3", "--b", "1.2", "--L", "20"], "b"),
        (["--alpha", "3", "--b", "0.46", "--L", "2"], "L_tilde"),
        (["--alpha", "3", "--b", "0.46", "--L", "20", "--draws", "0"], "draws"),
        (["--alpha", "3", "--b", "0.46", "--L", "20", "--device", "no-such-device"], "--device"),
        (["--alpha", "3", "--b", "0.46", "--L", "20", "--fft", "fftw"], "--fft"),
        (["--alpha", "3", "--b", "0.46", "--L", "50000"], "L_tilde"),  # ~1 TB: refused up front
        (["--model", "white"], "--Ls"),
    ],
)
def test_bad_input_exits_2_with_one_line_and_no_output(tmp_path, capsys, args, name):
    out = tmp_path / "run"
    assert main(["simulate", *args, "--quiet", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and f"invalid {name}" in err
    assert not (out / "summary.json").exists()


def test_no_platform_says_how_to_get_one(monkeypatch, capsys):
    monkeypatch.setattr(cl, "get_platforms", lambda: [])
    assert main(["devices"]) == 2
    assert "pocl-binary-distribution" in capsys.readouterr().err


def test_devices_lists_memory_and_compute_units(capsys):
    assert main(["devices"]) == 0
    line = capsys.readouterr().out.splitlines()[0]
    assert line.startswith("0: ") and "compute units" in line and "GiB" in line


def test_device_from_environment(monkeypatch, device):
    monkeypatch.setenv("CLROUGH_DEVICE", device.info["name"][:10])
    from clrough.device import Device

    assert Device().info["name"] == device.info["name"]
    monkeypatch.setenv("CLROUGH_DEVICE", "99")
    with pytest.raises(ParameterError, match=r"invalid \$CLROUGH_DEVICE=.*as for device: "):
        Device()


@pytest.mark.slow
def test_physics_matches_preumont(device):
    """alpha = 3.2, b = 0.46, L_tilde = 44, 15 draws (the paper's Fig. 6 case).

    Preumont's expressions (docs/conventions.md, "Theory") with delta = delta_z: mean within 3 %,
    std within 10 %.
    Sampling: the spread over 15 draws is ~1 % of the mean and ~10 % of the std, so the
    standard errors of the 15-draw averages are ~0.3 % and ~3 %.
    """
    from clrough.evt import preumont

    model = Model.from_dimensionless(3.2, 0.46, 44)
    run = simulate(model, draws=15, seed=0, device=device)
    mean, std = preumont(model.N, model.psd.delta_z)
    s = run.summary
    assert s["mean"]["value"] == pytest.approx(mean, rel=0.03)
    assert s["std"]["value"] == pytest.approx(std, rel=0.10)
    assert s["skew"]["value"] > 0


def test_a_simulation_runs_again_with_the_same_buffers(device):
    """Run twice (as a campaign worker does for a case's draws): each run's output and pair
    count are its own, equal to a fresh Simulation's."""
    from clrough.simulate import Simulation

    model = Model.from_dimensionless(4.0, 0.46, 12)
    sim = Simulation(model, draws=2, device=device)
    first, again = sim.run(seed=5), sim.run(seed=5)
    other = sim.run(seed=6)
    fresh = Simulation(model, draws=2, device=device).run(seed=6)
    assert np.array_equal(first.d0, again.d0) and np.array_equal(first.contacts, again.contacts)
    assert first.summary["scan_pairs"] == again.summary["scan_pairs"]
    assert np.array_equal(other.d0, fresh.d0)
    assert other.summary["scan_pairs"] == fresh.summary["scan_pairs"]
