"""Curved sliders and sliders unlike their track (issue 22): the form's sign and placement,
flat = today bit for bit, pruned = brute for every form, the stylus limit against
scipy.ndimage.grey_dilation, the footprint check, and the refusals."""

import json

import numpy as np
import pytest
from scipy.ndimage import grey_dilation

from clrough.cli import main
from clrough.errors import ParameterError
from clrough.model import Model
from clrough.scan import scan_reference
from clrough.simulate import simulate
from clrough.scan_names import FORMS
from clrough.surface.form import SliderForm

CASE = (4.0, 0.46, 8)  # Ls = 96: a draw in well under a second on one CPU core
CURVED = [f for f in FORMS if f != "flat"]


def test_flat_form_is_todays_slider_bit_for_bit(device):
    model = Model.from_dimensionless(*CASE)
    today = simulate(model, draws=2, seed=11, device=device)
    flat = simulate(model, draws=2, seed=11, device=device, slider_form=SliderForm("flat"))
    assert np.array_equal(today.d0, flat.d0) and np.array_equal(today.contacts, flat.contacts)
    assert flat.summary["params"] == today.summary["params"]
    assert "footprint" not in flat.summary and "slider_form" not in flat.summary["params"]
    like = Model.from_dimensionless(*CASE, slider_alpha=4.0, slider_b=0.46, slider_rq=1.0)
    same = simulate(like, draws=2, seed=11, device=device)  # the track's statistics, given
    assert np.array_equal(today.d0, same.d0) and same.summary["params"] == today.summary["params"]


@pytest.mark.parametrize("kind", CURVED)
def test_form_is_the_numpy_twin_added_to_the_roughness(device, kind):
    """The kept slider is the flat slider plus SliderForm.sag_rows, bit for bit, and d0 is
    the reference scan of the kept surfaces."""
    model = Model.from_dimensionless(*CASE)
    form = SliderForm(kind, 3.0)
    flat = simulate(model, draws=1, seed=2, device=device, keep_surfaces=True)
    run = simulate(model, draws=1, seed=2, device=device, keep_surfaces=True, slider_form=form)
    (rough, track), (curved, track2) = flat.surfaces[0], run.surfaces[0]
    Ls, dx = model.grid.Ls, model.grid.dx
    cx, cy = form.coefficients(model.rq_star, dx)
    assert np.array_equal(track, track2)
    assert np.array_equal(curved, rough + form.sag_rows((Ls, Ls), 0, Ls, cx, cy))
    rq_star = np.float32(model.rq_star)
    assert np.array_equal(run.d0[0], scan_reference(track, curved) / rq_star)
    assert run.summary["params"]["slider_form"] == kind
    assert run.summary["params"]["slider_radius"] == 3.0


def test_a_sphere_recedes_from_the_track_so_the_contact_is_near_its_apex(device):
    """Sag added (not subtracted): d0 never exceeds the flat slider's, by at most the
    apex's sag, and every contact lies within the radius where the sag fits in the height
    range (the flat slider's contacts spread over the whole square)."""
    model = Model.from_dimensionless(*CASE)
    R_tilde = 1.0
    flat = simulate(model, draws=2, seed=4, device=device)
    run = simulate(model, draws=2, seed=4, device=device, slider_form=SliderForm("sphere", R_tilde))
    assert np.all(run.d0 <= flat.d0)
    Ls, dx = model.grid.Ls, model.grid.dx
    r = np.hypot(*(run.contacts - (Ls - 1) / 2).transpose(2, 0, 1)) * dx  # lambda0
    reach = np.sqrt(2 * R_tilde * run.summary["footprint"]["height_range"])
    assert r.max() <= reach < Ls * dx / 2
    r_flat = np.hypot(*(flat.contacts - (Ls - 1) / 2).transpose(2, 0, 1)) * dx
    assert r_flat.max() > reach


@pytest.mark.parametrize("kind", CURVED + ["table", "smooth"])
def test_pruned_equals_brute_for_every_form(device, kind):
    model = Model.from_dimensionless(*CASE, slider_rq=0.0 if kind == "smooth" else None)
    rng = np.random.default_rng(7)
    Ls = model.grid.Ls
    form = {
        "table": SliderForm.from_array(rng.uniform(0, 2, (Ls, Ls))),
        "smooth": SliderForm("sphere", 5.0),
    }.get(kind) or SliderForm(kind, 2.0)
    runs = [
        simulate(model, draws=2, seed=9, device=device, scan=scan, slider_form=form)
        for scan in ("pruned", "brute")
    ]
    assert np.array_equal(runs[0].d0, runs[1].d0)
    assert np.array_equal(runs[0].contacts, runs[1].contacts)
    assert runs[0].summary["scan_pairs_fraction"] < 0.5  # pruning still prunes


def test_callable_form_is_the_function_on_the_grid(device):
    model = Model.from_dimensionless(*CASE)
    sphere = SliderForm("sphere", 2.0)
    table = SliderForm.from_callable(lambda x, y: (x**2 + y**2) / (2 * 2.0))
    Ls, dx = model.grid.Ls, model.grid.dx
    assert np.allclose(table.sag((Ls, Ls), dx), sphere.sag((Ls, Ls), dx), rtol=1e-12, atol=0)
    runs = [simulate(model, draws=1, seed=1, device=device, slider_form=f) for f in (sphere, table)]
    # the same sag rounded differently (float64 table, float32 parabola): a few ulp of d0
    assert np.allclose(runs[0].d0, runs[1].d0, rtol=0, atol=1e-5)
    assert runs[1].summary["params"]["slider_form"] == "table"
    assert len(runs[1].summary["params"]["slider_form_sha256"]) == 64


@pytest.mark.parametrize("kind", ["sphere", "cylinder-x", "cylinder-y"])
def test_smooth_slider_is_the_grey_dilation_of_the_track(device, kind):
    """Stylus limit: d0(u) = max_ij track[j, i + u] - sag[j, i] is a grey dilation of the
    track by -sag; scipy mirrors the structuring element, so it gets -sag[::-1, ::-1], and
    its centre is index (Ls - 1)//2 along each axis."""
    model = Model.from_dimensionless(*CASE, slider_rq=0)
    form = SliderForm(kind, 2.0)
    run = simulate(model, draws=1, seed=5, device=device, keep_surfaces=True, slider_form=form)
    slider, track = run.surfaces[0]
    Ls, dx = model.grid.Ls, model.grid.dx
    sag = (form.sag((Ls, Ls), dx) * model.rq_star).astype(np.float32)  # float64 formula
    assert np.allclose(slider, sag, rtol=2e-7, atol=0)  # smooth: the form alone
    dilated = grey_dilation(track, structure=-sag[::-1, ::-1], mode="constant", cval=-np.inf)
    c = (Ls - 1) // 2
    expected = dilated[c, c : c + model.grid.positions] / np.float32(model.rq_star)
    # float32 rounding: the kernel's sag and this one differ by an ulp of the sag at most
    ulp = np.finfo(np.float32).eps * (np.abs(track).max() + sag.max()) / model.rq_star
    assert np.allclose(run.d0[0], expected, rtol=0, atol=4 * ulp)
    assert run.summary["slider"] == {"Rq_star": 1.0, "lambda0": 1.0, "smooth": True}


def test_footprint_too_small_is_flagged_and_a_larger_slider_gives_the_same_mean(device, caplog):
    small = Model.from_dimensionless(*CASE)
    form_wide = SliderForm("sphere", 40.0)  # edge sag (4 lambda0)**2/80 = 0.2 Rq*
    with caplog.at_level("WARNING"):
        run = simulate(small, draws=1, seed=3, device=device, slider_form=form_wide)
    fp = run.summary["footprint"]
    assert not fp["ok"] and fp["margin"] < 0 and "L_tilde" in caplog.text
    with pytest.raises(ParameterError, match="L_tilde"):
        simulate(small, draws=1, seed=3, device=device, slider_form=form_wide, footprint="refuse")
    # R_tilde = 1.5 fits in L_tilde = 8; at 16 (kL_factor 2: the same PSD, kL = 1/8) the
    # mean must agree within sampling error: each draw's mean one sample, 5 sigma
    form = SliderForm("sphere", 1.5)
    means = []
    for L_tilde, kL_factor in ((8, 1.0), (16, 2.0)):
        model = Model.from_dimensionless(4.0, 0.46, L_tilde, kL_factor=kL_factor)
        r = simulate(model, draws=6, seed=L_tilde, device=device, slider_form=form)
        assert r.summary["footprint"]["ok"]
        per_draw = r.d0.mean(axis=1)
        means.append((per_draw.mean(), per_draw.std(ddof=1) / np.sqrt(len(per_draw))))
    (m1, s1), (m2, s2) = means
    assert abs(m1 - m2) < 5 * np.hypot(s1, s2)


def test_unlike_slider_records_the_composite_spectrum(device):
    model = Model.from_dimensionless(*CASE, slider_rq=1 / 3)
    assert model.rq_star == pytest.approx(np.sqrt(1 + 1 / 9))
    assert model.lambda0 == pytest.approx(1.0)  # the same PSD shape: lambda0 unchanged
    assert model.N == pytest.approx(4 / np.pi * 64)
    other = Model.from_dimensionless(*CASE, slider_alpha=3.0, slider_b=0.2)
    m0 = other.psd.M0 + other.slider_psd.M0
    m2 = other.psd.M2 + other.slider_psd.M2
    assert other.slider_psd.M0 == pytest.approx(other.psd.M0)  # slider_rq defaults to 1
    assert other.lambda0 == pytest.approx(np.sqrt(m0 / m2) / 2)
    run = simulate(model, draws=1, seed=0, device=device, keep_surfaces=True)
    slider, track = run.surfaces[0]
    assert run.summary["params"]["slider_rq"] == pytest.approx(1 / 3)
    assert run.summary["slider"]["Rq_star"] == pytest.approx(model.rq_star)
    # heights drawn from the PSD: rms within 15 % of the target (a few hundred patches)
    assert slider.std() / track.std() == pytest.approx(1 / 3, rel=0.15)
    rq_star = np.float32(model.rq_star)
    assert np.array_equal(run.d0[0], scan_reference(track, slider) / rq_star)


BASE = ["simulate", "--alpha", "4", "--b", "0.46", "--L", "8", "--draws", "1", "--quiet"]


@pytest.mark.parametrize(
    "extra, name",
    [
        (["--slider-form", "sphere", "--slider-radius", "-1"], "--slider-radius"),
        (["--slider-form", "sphere", "--slider-radius", "0"], "--slider-radius"),
        (["--slider-form", "sphere", "--slider-radius", "inf"], "--slider-radius"),
        (["--slider-form", "sphere", "--slider-radius", "nan"], "--slider-radius"),
        (["--slider-form", "sphere"], "--slider-radius"),
        (["--slider-radius", "3"], "--slider-radius"),
        (["--slider-form", "cone", "--slider-radius", "3"], "--slider-form"),
        (
            ["--slider-form", "sphere", "--slider-radius", "3", "--slider-dof", "tilt"],
            "--slider-dof",
        ),
        (["--slider-form-file", "FORM"], "--slider-form-file"),
        (["--slider-form-file", "MISSING"], "--slider-form-file"),
        (["--slider-form-file", "NEGATIVE"], "--slider-form-file"),
        (["--slider-form-file", "COMPLEX"], "--slider-form-file"),
        (["--slider-alpha", "2"], "--slider-alpha"),
        (["--slider-b", "0"], "--slider-b"),
        (["--slider-b", "1e-9"], "--slider-b"),
        (["--slider-rq", "-1"], "--slider-rq"),
        (["--slider-rq", "nan"], "--slider-rq"),
        (["--model", "white", "--Ls", "64", "--slider-rq", "0"], "--slider-rq"),
    ],
)
def test_bad_input_exits_2_with_one_line_and_nothing_written(tmp_path, capsys, extra, name):
    np.save(tmp_path / "form.npy", np.zeros((10, 10)))  # not the slider's (96, 96)
    np.save(tmp_path / "negative.npy", np.full((96, 96), -5.0))  # a sag below the apex
    np.save(tmp_path / "complex.npy", np.full((96, 96), 5j))
    files = {"FORM": "form", "MISSING": "missing", "NEGATIVE": "negative", "COMPLEX": "complex"}
    extra = [str(tmp_path / f"{files[a]}.npy") if a in files else a for a in extra]
    args = BASE if "white" not in extra else ["simulate", "--draws", "1", "--quiet"]
    out = tmp_path / "run"
    assert main([*args, *extra, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and f"invalid {name}" in err, err
    assert not out.exists() or not any(out.iterdir())


def test_cli_curved_run_and_refused_footprint(tmp_path, capsys):
    out = tmp_path / "run"
    assert (
        main(
            [
                *BASE,
                "--slider-form",
                "sphere",
                "--slider-radius",
                "2",
                "--slider-rq",
                "0",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    summary = json.loads((out / "summary.json").read_text())
    assert summary["params"]["slider_form"] == "sphere"
    assert summary["params"]["slider_rq"] == 0 and summary["footprint"]["ok"]
    refused = tmp_path / "refused"
    assert (
        main(
            [
                *BASE,
                "--slider-form",
                "sphere",
                "--slider-radius",
                "40",
                "--footprint",
                "refuse",
                "--out",
                str(refused),
            ]
        )
        == 2
    )
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "invalid L_tilde" in err, err
    assert not refused.exists() or not any(refused.iterdir())


def test_scan_of_given_surfaces_takes_the_radius_in_their_unit(device, tmp_path):
    """``clrough scan`` of a simulated pair with a sphere of radius R (length unit) is the
    simulation with R_tilde = R Rq*/lambda0**2 (lambda0 = 1 here): the same d0 up to the
    rounding of the sag's coefficient, computed in another order (1 ulp of float32)."""
    model = Model.from_dimensionless(*CASE)
    flat = simulate(model, draws=1, seed=8, device=device, keep_surfaces=True)
    slider, track = flat.surfaces[0]
    R_tilde = 3.0
    curved = simulate(
        model, draws=1, seed=8, device=device, slider_form=SliderForm("sphere", R_tilde)
    )
    dx = model.grid.dx
    np.save(tmp_path / "t.npy", track)
    np.save(tmp_path / "s.npy", slider)
    out = tmp_path / "scan"
    R = R_tilde / model.rq_star
    assert (
        main(
            [
                "-q",
                "scan",
                "--track",
                str(tmp_path / "t.npy"),
                "--slider",
                str(tmp_path / "s.npy"),
                "--dx",
                repr(dx),
                "--slider-face",
                "down",
                "--level",
                "none",
                "--rq-star",
                repr(model.rq_star),
                "--slider-form",
                "sphere",
                "--slider-radius",
                repr(R),
                "--out",
                str(out),
            ]
        )
        == 0
    )
    d0 = np.load(out / "d0.npy")
    assert np.allclose(d0, curved.d0, rtol=0, atol=1e-6)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["params"]["slider_radius"] == pytest.approx(R)
    lambda0, rq = summary["measured"]["lambda0"], summary["measured"]["Rq_star"]
    assert summary["measured"]["R_tilde"] == pytest.approx(R * rq / lambda0**2)
    assert summary["footprint"]["ok"] == curved.summary["footprint"]["ok"]
    np.save(tmp_path / "form.npy", np.zeros((4, 4)))  # not the slider's shape
    for bad in (
        ["--slider-form", "sphere", "--slider-radius", "-1"],
        ["--slider-form-file", str(tmp_path / "form.npy")],
        ["--slider-form", "sphere", "--slider-radius", "1", "--slider-dof", "tilt"],
    ):
        refused = tmp_path / "refused"
        assert (
            main(
                [
                    "-q",
                    "scan",
                    "--track",
                    str(tmp_path / "t.npy"),
                    "--slider",
                    str(tmp_path / "s.npy"),
                    "--dx",
                    repr(dx),
                    *bad,
                    "--out",
                    str(refused),
                ]
            )
            == 2
        )
        assert not refused.exists() or not any(refused.iterdir())


@pytest.mark.parametrize("stats", [{"slider_alpha": 3.0, "slider_b": 0.2}, {"slider_rq": 1 / 3}])
def test_an_unlike_slider_is_drawn_from_its_own_psd(device, stats):
    """The slider's heights are the numpy twin's of the slider's PSD (float32 tolerance, as
    for the track in test_surface), the track's those of the track's PSD."""
    from clrough.surface import SLIDER, TRACK, heights_reference, make_source

    model = Model.from_dimensionless(*CASE, **stats)
    gen = make_source(device, model, "scipy")
    slider, track = gen.slider(4, 1).get(), gen.track(4, 1).get()
    grid = model.grid
    assert np.abs(slider - heights_reference(model, grid.slider_shape, 4, 1, SLIDER)).max() < 1e-5
    assert np.abs(track - heights_reference(model, grid.track_shape, 4, 1, TRACK)).max() < 1e-5
    like = make_source(device, Model.from_dimensionless(*CASE), "scipy")
    assert np.array_equal(track, like.track(4, 1).get())  # the track is today's


def test_a_tip_the_grid_does_not_resolve_is_warned_of(caplog):
    """A sphere far smaller than the grid step (R_tilde 1e-3 at 12 points per wavelength):
    the apex lies between grid points, whose sag (dx_tilde**2 / (4 R_tilde) ~ 1.7 Rq*)
    lowers d0 below zero; the run says so. R_tilde 10 (a sag of 2e-4 Rq*) does not."""
    model = Model.from_dimensionless(4.0, 0.46, 8)
    dx = model.grid.dx / model.lambda0
    with caplog.at_level("WARNING"):
        run = simulate(model, draws=1, slider_form=SliderForm("sphere", 1e-3))
    assert "does not resolve the slider's apex" in caplog.text
    assert run.d0.mean() < -(dx**2) / (4e-3) / 2  # lowered by about that sag
    caplog.clear()
    with caplog.at_level("WARNING"):
        simulate(model, draws=1, slider_form=SliderForm("sphere", 10.0))
    assert "apex" not in caplog.text
