"""The grid's points per shortest wavelength P: the default leaves every key and d0 as they
were, other values sample the same surfaces more or less finely, bad values are refused."""

import hashlib
import math
import subprocess
import sys

import numpy as np
import pytest

from clrough.analysis import grid_bias
from clrough.campaign import parse_campaign
from clrough.errors import ParameterError
from clrough.model import Model, smooth_ceil
from clrough.simulate import simulate
from clrough.store import is_task, task_key
from clrough.surface import SLIDER, make_source

CASE = (4.0, 0.46, 8.0)
# computed at bffdd26, before the option: task_key of the campaign's two tasks, and the
# SHA-256 of d0 (float32 bytes) of simulate(CASE, draws=2, seed=3) on PoCL's CPU device
KEYS_BEFORE = ["fbd6853c1bced128da121a3c", "bb66f89d3003adb58d898785"]
D0_BEFORE = "6dbd7844f46db36b3eda426db7c74ade12f3b0291cff7f707e0b30899407a17e"


def _campaign(**extra):
    return parse_campaign(
        {
            "draws": 2,
            "seed": 5,
            **extra,
            "grid": [{"alpha": CASE[0], "b": CASE[1], "L_tilde": CASE[2]}],
        }
    )


def test_default_keeps_keys_and_params():
    for campaign in (_campaign(), _campaign(points_per_wavelength=12)):
        tasks = campaign.tasks()
        assert [task_key(t) for t in tasks] == KEYS_BEFORE
        assert all("points_per_wavelength" not in t and is_task(t) for t in tasks)
    assert "points_per_wavelength" not in Model.from_dimensionless(*CASE).params(1, 0)
    tasks = _campaign(points_per_wavelength=16).tasks()
    assert all(t["points_per_wavelength"] == 16 and is_task(t) for t in tasks)
    assert not set(map(task_key, tasks)) & set(KEYS_BEFORE)
    assert (
        Model.from_dimensionless(*CASE, points_per_wavelength=16).params(1, 0)[
            "points_per_wavelength"
        ]
        == 16
    )


def test_default_d0_is_bit_identical(device):
    if device.info["platform"] != "Portable Computing Language" or "CPU" not in device.info["type"]:
        pytest.skip("the reference digest is of PoCL's CPU device")
    run = simulate(
        Model.from_dimensionless(*CASE, points_per_wavelength=12),
        draws=2,
        seed=3,
        device=device,
        fft="scipy",
    )
    assert hashlib.sha256(run.d0.tobytes()).hexdigest() == D0_BEFORE


@pytest.mark.parametrize("P", [4, 8, 16, 24, 64])
def test_grid_rule_with_P(P):
    model = Model.from_dimensionless(*CASE, points_per_wavelength=P)
    grid, record = model.grid, model.grid_record()
    assert grid.Ls == smooth_ceil(math.ceil(model.L * P * model.psd.ks))
    assert grid.dx <= 1 / (P * model.psd.ks) * (1 + 1e-12) and grid.L == pytest.approx(8.0)
    assert record["dx_max"] == pytest.approx(1 / (P * model.psd.ks), rel=1e-15)
    assert f"1/({P} ks)" in record["rule"]


@pytest.mark.parametrize("bad", [3, 2.0, 12.5, 65, math.inf, math.nan, True, "12"])
def test_out_of_range_refused(bad):
    with pytest.raises(ParameterError, match="points_per_wavelength"):
        Model.from_dimensionless(*CASE, points_per_wavelength=bad)
    with pytest.raises(ParameterError, match="campaign: points_per_wavelength"):
        _campaign(points_per_wavelength=bad)


@pytest.mark.parametrize("bad", ["3", "12.5", "inf", "nan"])
def test_cli_refuses_in_one_line(bad, tmp_path):
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "clrough",
            "simulate",
            "--alpha",
            "4",
            "--b",
            "0.46",
            "--L",
            "8",
            "--points-per-wavelength",
            bad,
            "--out",
            str(tmp_path / "run"),
        ],
        capture_output=True,
        text=True,
    )
    assert done.returncode == 2 and not (tmp_path / "run").exists()
    assert done.stderr.count("\n") == 1 and "--points-per-wavelength" in done.stderr


def test_same_surfaces_sampled_finer(device):
    """P = 12 and 24 give Ls = 96 and 192 here, so the fine grid holds every coarse point:
    the surfaces agree there (float32 rounding of two FFT sizes: 1e-5 of Rq), and each
    position's maximum over more points is never lower. The mean rises by the dx**2 law's
    order (within a factor 2: the law is the leading term, from one maximum's curvature)."""
    coarse, fine = (Model.from_dimensionless(*CASE, points_per_wavelength=P) for P in (12, 24))
    assert 2 * coarse.grid.Ls == fine.grid.Ls
    z = [
        make_source(device, m).heights(m.grid.slider_shape, 5, 0, SLIDER).get()
        for m in (coarse, fine)
    ]
    assert np.abs(z[1][::2, ::2] - z[0]).max() < 1e-5 * np.abs(z[0]).max()
    d0 = [simulate(m, draws=20, seed=5, device=device).d0 for m in (coarse, fine)]
    rise = d0[1][:, ::2] - d0[0]
    assert rise.min() > -1e-5
    law = -grid_bias(d0[0].mean(), coarse.grid.dx / coarse.lambda0)["mean_bias"] * (1 - 1 / 4)
    assert 0.5 * law < rise.mean() < 2 * law
