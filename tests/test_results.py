import json

import numpy as np
import pytest
import scipy.stats

from clrough.cli import main
from clrough.evt import MaxGaussian
from clrough.model import Model
from clrough.simulate import simulate
from clrough.model import WhiteNoise


def test_white_noise_follows_evt_exactly(device):
    """Uncorrelated heights: d0_tilde at one position is the max of N = Ls^2 iid standard
    Gaussians (the difference of two unit Gaussians, over sqrt 2), with no offset.
    One position per draw keeps the samples independent; KS at the 1e-3 level."""
    Ls, draws = 16, 400
    run = simulate(WhiteNoise(Ls), draws=draws, seed=1, device=device)
    sample = run.d0[:, 0].astype(np.float64)
    evt = MaxGaussian(Ls**2)
    assert scipy.stats.kstest(sample, evt.cdf).pvalue > 1e-3
    # and the mean is within 4 standard errors (the +1/2 offset would be ~30 of them away)
    assert abs(sample.mean() - evt.mean()) < 4 * evt.std() / np.sqrt(draws)


def test_offset_evt_is_rejected_for_white_noise(device):
    """The same test has the power to see the paper's +1/2 offset."""
    run = simulate(WhiteNoise(16), draws=400, seed=1, device=device)
    assert scipy.stats.kstest(run.d0[:, 0], MaxGaussian(256, 0.5).cdf).pvalue < 1e-6


@pytest.mark.slow
def test_analyze_simulated_case(tmp_path, device, capsys):
    """alpha = 4, b = 0.46, L_tilde = 60, 3 draws: the PSD tail beyond ks falls as k^-4."""
    out = tmp_path / "run"
    simulate(Model.from_dimensionless(4.0, 0.46, 60), draws=3, seed=2, device=device).write(out)
    assert main(["analyze", str(out)]) == 0
    table = capsys.readouterr().out
    result = json.loads((out / "analysis.json").read_text())
    assert result["spectral"]["alpha_star"]["value"] == pytest.approx(4.0, abs=0.5)
    for name in ("EVT", "EVT+1/2", "Gumbel", "Preumont", "Euler characteristic"):
        assert set(result["relative_difference"][name]) == {"mean", "std", "skew"}
        assert name in table
    measured = result["moments"]["mean"]["value"]
    assert result["relative_difference"]["EVT"]["mean"] == pytest.approx(
        (result["theory"]["EVT"]["mean"] - measured) / measured
    )
    assert {"kl_star_f1", "delta_star", "lambda0_star_f2"} <= set(result["laws"])


def test_analyze_bad_folders(tmp_path, capsys):
    assert main(["analyze", str(tmp_path / "missing")]) == 2
    assert "invalid DIR" in capsys.readouterr().err
    out = tmp_path / "run"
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
                "1",
                "--quiet",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    data = (out / "d0.npy").read_bytes()
    (out / "d0.npy").write_bytes(data[: len(data) // 2])
    assert main(["analyze", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "invalid d0.npy" in err
    assert not (out / "analysis.json").exists()


@pytest.mark.parametrize(
    "args, name",
    [
        (["--N", "0.5"], "N"),
        (["--N", "10", "--delta", "1.5"], "delta"),
        (["--N", "10", "--delta", "-0.1"], "delta"),
    ],
)
def test_evt_cli_bad_input(capsys, args, name):
    assert main(["evt", *args]) == 2
    assert f"invalid {name}" in capsys.readouterr().err


def test_evt_cli_table(capsys):
    assert main(["evt", "--N", "2423", "--delta", "0.41", "--L", "44"]) == 0
    out = capsys.readouterr().out
    evt_row = next(line for line in out.splitlines() if line.startswith("EVT "))
    assert float(evt_row.split()[1]) == pytest.approx(MaxGaussian(2423).mean(), abs=1e-4)
    for name in ("EVT+1/2", "Gumbel", "Preumont", "Euler characteristic"):
        assert name in out


@pytest.mark.slow
def test_figures_cli_on_a_single_run(tmp_path, capsys):
    out = tmp_path / "run"
    assert (
        main(
            [
                "simulate",
                "--alpha",
                "4",
                "--b",
                "0.46",
                "--L",
                "8",
                "--draws",
                "2",
                "--quiet",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    figs = tmp_path / "figs"
    assert main(["figures", str(out), "--out", str(figs), "--format", "png"]) == 0
    err = capsys.readouterr().err
    assert "fig6: not drawn" in err and "two slider sizes" in err
    assert (figs / "report.html").stat().st_size > 0
    assert (figs / "fig7.png").stat().st_size > 0 and (figs / "fig7.json").exists()


@pytest.mark.slow
def test_figures_from_stored_data_need_no_opencl(tmp_path, capsys, monkeypatch):
    """Without any OpenCL platform, `figures` still draws every figure of stored data; only
    Fig. 3 (topographies generated on a device) says why it is not drawn."""
    import pyopencl as cl

    out = tmp_path / "run"
    assert (
        main(
            [
                "simulate",
                "--alpha",
                "4",
                "--b",
                "0.46",
                "--L",
                "8",
                "--draws",
                "2",
                "--quiet",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    monkeypatch.setattr(cl, "get_platforms", lambda: [])
    figs = tmp_path / "figs"
    assert main(["figures", str(out), "--out", str(figs), "--format", "png"]) == 0
    err = capsys.readouterr().err
    assert "fig3: not drawn" in err and "OpenCL" in err
    assert (figs / "fig7.png").stat().st_size > 0 and (figs / "report.html").exists()
