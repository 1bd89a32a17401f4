"""Runs and store cases exported to netCDF open as labelled xarray datasets."""

import numpy as np
import pytest

from clrough.cli import main
from clrough.case import Case

xr = pytest.importorskip("xarray")


def test_a_run_as_netcdf(tmp_path):
    run = tmp_path / "run"
    assert (
        main(
            [
                "simulate",
                "--alpha",
                "3.2",
                "--b",
                "0.46",
                "--L",
                "8",
                "--draws",
                "3",
                "--seed",
                "4",
                "--quiet",
                "--out",
                str(run),
            ]
        )
        == 0
    )
    assert main(["export", str(run), "--out", str(tmp_path / "run.nc")]) == 0
    case = Case.read(run)
    with xr.open_dataset(tmp_path / "run.nc") as ds:
        assert ds["d0"].dims == ("draw", "u") and ds["d0"].attrs["units"] == "1"
        assert np.array_equal(ds["d0"].values, case.d0)  # float32 kept bit for bit
        assert np.array_equal(ds["contact_i"].values, case.contacts[..., 0])
        assert np.array_equal(ds["u"].values, case.u) and case.u[1] == case.dU
        assert ds.attrs["params_alpha"] == 3.2 and ds.attrs["params_seed"] == 4
        assert ds.attrs["fft_backend"] == case.summary["fft_backend"]
        mean = float(ds["d0"].mean())
    assert mean == pytest.approx(case.value("mean"), rel=1e-6)
    assert not list(tmp_path.glob(".run.nc.tmp-*"))


@pytest.mark.slow
def test_a_store_case_as_netcdf(tmp_path, capsys):
    from clrough.campaign import parse_campaign, sweep

    campaign = parse_campaign(
        {"draws": 3, "seed": 4, "grid": [{"alpha": [3.5, 4.0], "b": 0.46, "L_tilde": [6, 10]}]}
    )
    root = tmp_path / "store"
    sweep(campaign, root, workers=1, progress=False)
    out = tmp_path / "case.nc"
    assert main(["export", str(root), "--out", str(out)]) == 2  # four cases: which one?
    assert "--case" in capsys.readouterr().err
    assert main(["export", str(root), "--out", str(out), "--case", "4,0.46,10"]) == 0
    with xr.open_dataset(out) as ds:
        assert ds.sizes["draw"] == 3 and list(ds["draw"].values) == [0, 1, 2]
        assert ds.attrs["params_alpha"] == 4.0 and ds.attrs["params_L_tilde"] == 10.0


def test_export_refuses_a_bad_target(tmp_path, capsys):
    assert main(["export", str(tmp_path), "--out", str(tmp_path / "x.csv")]) == 2
    assert "invalid --out" in capsys.readouterr().err


@pytest.fixture
def run(tmp_path):
    out = tmp_path / "run"
    case = ["simulate", "--alpha", "4", "--b", "0.46", "--L", "6", "--draws", "2", "--quiet"]
    assert main([*case, "--out", str(out)]) == 0
    return out


def error_line(capsys, *words):
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("clrough: error: invalid --out="), err
    for word in words:
        assert word in err, err


def test_an_existing_file_is_replaced_only_with_overwrite(run, tmp_path, capsys):
    user = tmp_path / "user.nc"
    user.write_text("data\n")  # not clrough's: kept unless --overwrite says otherwise
    assert main(["export", str(run), "--out", str(user)]) == 2
    error_line(capsys, "exists", "--overwrite")
    assert user.read_text() == "data\n"
    assert main(["export", str(run), "--out", str(user), "--overwrite"]) == 0
    with xr.open_dataset(user) as ds:
        assert np.array_equal(ds["d0"].values, Case.read(run).d0)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run", "user.nc"]


def test_a_symlink_as_the_file_is_refused(run, tmp_path, capsys):
    target = tmp_path / "target.nc"
    target.write_text("data\n")
    (tmp_path / "link.nc").symlink_to(target)
    assert main(["export", str(run), "--out", str(tmp_path / "link.nc"), "--overwrite"]) == 2
    error_line(capsys, "symbolic link")
    assert (tmp_path / "link.nc").is_symlink() and target.read_text() == "data\n"


@pytest.mark.parametrize("where", ["run", "other", "store"])
def test_a_file_inside_a_run_folder_or_store_is_refused(run, tmp_path, capsys, where):
    """A file of the user's inside a run folder would make it one clrough may not replace."""
    if where == "other":
        assert main(["export", str(run), "--out", str(tmp_path / "copy.nc")]) == 0
        case = ["simulate", "--alpha", "4", "--b", "0.46", "--L", "6", "--draws", "2"]
        assert main([*case, "--quiet", "--out", str(tmp_path / "other")]) == 0
    if where == "store":
        (tmp_path / "store" / "draws").mkdir(parents=True)  # a store's two marks
        (tmp_path / "store" / "campaign.json").write_text("{}")
    folder = tmp_path / where
    before = sorted(p.name for p in folder.iterdir())
    capsys.readouterr()
    assert main(["export", str(run), "--out", str(folder / "inside.nc")]) == 2
    error_line(capsys, "run" if where == "run" else "outside")
    assert sorted(p.name for p in folder.iterdir()) == before
    case = ["simulate", "--alpha", "4", "--b", "0.46", "--L", "6", "--draws", "2", "--quiet"]
    assert main([*case, "--seed", "3", "--overwrite", "--out", str(run)]) == 0  # still ours
