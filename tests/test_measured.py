"""Given (measured) topographies: formats, levelling, resampling, moments, bad input, the
sliding separation of a synthetic surface read back from a file, bit for bit as simulate
(whose slider is already seen from the track: ``slider_face="down"``), and the face-up
slider turned over onto the track (the default)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from clrough.case import Case
from clrough.cli import main
from clrough.errors import ParameterError
from clrough.measured import prepare, scan_measured
from clrough.model import Model
from clrough.results import analyze_case, analyze_run
from clrough.simulate import simulate
from clrough.topography import Topography, level, read_topography, resample, spectral_moments


@pytest.fixture(scope="module")
def sim(tmp_path_factory):
    """What ``clrough simulate --alpha 3.2 --b 0.46 --L 8 --draws 1 --seed 3
    --save-surfaces`` writes (its Python twin): (folder, summary, track, slider)."""
    out = tmp_path_factory.mktemp("sim") / "run"
    simulate(Model.from_dimensionless(3.2, 0.46, 8), draws=1, seed=3, keep_surfaces=True).write(out)
    summary = json.loads((out / "summary.json").read_text())
    return out, summary, np.load(out / "track_0000.npy"), np.load(out / "slider_0000.npy")


def _rq_star(summary):
    return math.sqrt(2.0) * summary["params"]["Rq"]


def _write(path, z, dx, unit="um"):
    """``z[y, x]`` (float32) in the format of ``path``'s suffix."""
    suffix = path.suffix
    if suffix == ".npy":
        np.save(path, z)
    elif suffix == ".npz":
        np.savez(path, heights=z, dx=dx, unit=unit)
    elif suffix == ".txt":  # %.17g of the float64 of each float32: exact
        np.savetxt(path, z.astype(np.float64), fmt="%.17g", header=f"dx = {dx!r}\nunit = {unit}")
    elif suffix == ".xyz":
        y, x = np.meshgrid(np.arange(z.shape[0]) * dx, np.arange(z.shape[1]) * dx, indexing="ij")
        np.savetxt(
            path,
            np.stack([x.ravel(), y.ravel(), z.astype(np.float64).ravel()], 1),
            fmt="%.17g",
            header=f"unit = {unit}",
        )
    elif suffix in (".nc", ".x3p"):
        st = pytest.importorskip("SurfaceTopography")
        ny, nx = z.shape
        topo = st.Topography(z.astype(np.float64).T, physical_sizes=(nx * dx, ny * dx), unit=unit)
        (topo.to_netcdf if suffix == ".nc" else topo.to_x3p)(str(path))
    return path


@pytest.mark.parametrize("suffix", [".npy", ".npz", ".txt", ".xyz", ".nc"])
def test_file_scans_to_simulate_bit_for_bit(sim, tmp_path, suffix):
    out, summary, track, slider = sim
    dx = summary["grid"]["dx"]
    files = [
        _write(tmp_path / f"{name}{suffix}", z, dx)
        for name, z in (("track", track), ("slider", slider))
    ]
    step = ["--dx", repr(dx), "--unit", "um"] if suffix == ".npy" else []
    target = tmp_path / "scan"
    assert (
        main(
            [
                "-q",
                "scan",
                "--track",
                str(files[0]),
                "--slider",
                str(files[1]),
                *step,
                "--slider-face",
                "down",
                "--level",
                "none",
                "--rq-star",
                repr(_rq_star(summary)),
                "--out",
                str(target),
            ]
        )
        == 0
    )
    case, reference = Case.read(target), Case.read(out)
    assert np.array_equal(case.d0, reference.d0)
    assert np.array_equal(case.contacts, reference.contacts)
    assert case.summary["measured"]["unit"] in ("um", "µm")
    assert math.isclose(case.dU * case.summary["measured"]["lambda0"], dx)


def test_x3p_in_metres_agrees(sim, tmp_path):
    """x3p stores metres: read back, converted, d0 * Rq* agrees to float32 precision."""
    out, summary, track, slider = sim
    dx = summary["grid"]["dx"]
    files = [_write(tmp_path / f"{n}.x3p", z, dx) for n, z in (("t", track), ("s", slider))]
    run = scan_measured(*files, level_method="none", slider_face="down")
    assert run.summary["measured"]["unit"] == "m"
    reference = Case.read(out).d0 * np.float32(_rq_star(summary))
    physical = run.d0 * run.summary["measured"]["d0_unit"] * 1e6
    assert np.allclose(physical, reference, rtol=1e-5, atol=1e-6)


def test_python_api_arrays_objects_and_direction(sim):
    out, summary, track, slider = sim
    dx, rq = summary["grid"]["dx"], _rq_star(summary)
    reference = Case.read(out).d0
    down = {"slider_face": "down", "level_method": "none", "rq_star": rq}
    run = scan_measured(track, slider, dx=dx, unit="um", **down)
    assert np.array_equal(run.d0, reference)
    run = scan_measured(track.T, slider.T, dx=dx, direction="y", **down)
    assert np.array_equal(run.d0, reference)
    st = pytest.importorskip("SurfaceTopography")
    objects = [
        st.Topography(
            z.astype(float).T, physical_sizes=(z.shape[1] * dx, z.shape[0] * dx), unit="um"
        )
        for z in (track, slider)
    ]
    assert np.array_equal(scan_measured(*objects, **down).d0, reference)


@pytest.mark.slow
def test_analyze_and_tilt_on_measured(sim, tmp_path):
    _, summary, track, slider = sim
    dx = summary["grid"]["dx"]
    target = tmp_path / "tilt"
    run = scan_measured(track, slider, dx=dx, unit="um", slider_dof="tilt", out=target)
    case = Case.read(target)
    assert case.is_measured and case.tilt is not None
    m = case.summary["measured"]
    assert math.isclose(case.N, 4 / math.pi * case.L_tilde**2)
    assert math.isclose(case.L_tilde, 8 * dx * 90 / 8 / m["lambda0"])
    assert math.isclose(m["Rq_star"], math.hypot(m["track"]["Rq"], m["slider"]["Rq"]))
    result = analyze_run(target)
    assert {"EVT+1/2", "Preumont", "Euler characteristic"} <= set(result["theory"])
    assert "tilt" in result and (target / "analysis.json").exists()
    assert np.all(run.tilt["d_tilt"] <= run.d0 + 1e-6)
    assert analyze_case(case)["theory"]["EVT"]["mean"] > 0
    # figures and report take it: the run-based figures say what they lack, the page names it
    from clrough.figures import make_figures
    from clrough.report import write_report

    results = make_figures([case], tmp_path / "figs", progress=False)
    assert "PSD model" in results["fig6"]["missing"]
    assert "given surfaces" in write_report([case], results, tmp_path / "figs").read_text()


def test_level_removes_a_plane_exactly():
    rng = np.random.default_rng(0)
    z = rng.normal(size=(40, 60))
    y, x = np.mgrid[0:40, 0:60]
    tilted = Topography(z + 3.0 + 0.2 * x - 0.7 * y, 0.5, 0.5)
    flat = level(Topography(z, 0.5, 0.5), "plane").heights
    assert np.allclose(level(tilted, "plane").heights, flat, atol=1e-12)
    plane = Topography(3.0 + 0.2 * x - 0.7 * y, 0.5, 0.5)
    assert np.abs(level(plane, "plane").heights).max() < 1e-12
    bowl = Topography(1.0 + (x - 30.0) ** 2 + 0.5 * x * y, 0.5, 0.5)
    assert np.abs(level(bowl, "quadratic").heights).max() < 1e-9
    assert abs(level(tilted, "mean").heights.mean()) < 1e-12


def _band_limited(n, dx):
    """A periodic band-limited surface on ``n x n`` points of step ``dx`` and its function."""
    L = n * dx
    modes = [(1, 2, 0.3), (3, -1, 1.1), (5, 4, 2.0), (-7, 6, 0.4)]

    def f(x, y):
        return sum(np.cos(2 * np.pi * (a * x + b * y) / L + p) for a, b, p in modes)

    y, x = np.mgrid[0:n, 0:n] * dx
    return Topography(f(x, y), dx, dx), f


@pytest.mark.parametrize("new_step", [0.5, 0.125])
def test_fourier_resampling_keeps_a_band_limited_surface(new_step):
    topo, f = _band_limited(64, 0.25)
    out = resample(topo, new_step, "fourier")
    n = out.shape[0]
    assert out.dx == new_step and n == 64 * 0.25 / new_step
    y, x = np.mgrid[0:n, 0:n] * new_step
    assert np.allclose(out.heights, f(x, y), atol=1e-10)


def test_linear_resampling_keeps_grid_points_and_planes():
    topo, _ = _band_limited(64, 0.25)
    out = resample(topo, 0.5, "linear")
    assert np.array_equal(out.heights, topo.heights[::2, ::2][: out.shape[0], : out.shape[1]])
    y, x = np.mgrid[0:30, 0:30] * 0.3
    plane = resample(Topography(1 + 2 * x - y, 0.3, 0.3), 0.45, "linear")
    yy, xx = np.mgrid[0 : plane.shape[0], 0 : plane.shape[1]] * 0.45
    assert np.allclose(plane.heights, 1 + 2 * xx - yy, atol=1e-12)


def test_measured_moments_match_the_model():
    """The slider of a generated draw (periodic): without a window the periodogram gives the
    model's moments to the lattice's discretisation (~2 %); with Hann within 10 %."""
    model = Model.from_dimensionless(3.2, 0.46, 16)
    run = simulate(model, draws=3, seed=1, keep_surfaces=True)
    psd, dx = model.psd, model.grid.dx
    for window, tol in (("none", 0.02), ("hann", 0.10)):
        found = [
            spectral_moments(Topography(s.astype(float), dx, dx), window) for s, _ in run.surfaces
        ]
        for key, expected in (("Rq", psd.Rq), ("lambda0", psd.lambda0), ("delta_z", psd.delta_z)):
            value = np.mean([m[key] for m in found])
            assert abs(value / expected - 1) < tol, (window, key, value, expected)


# --- bad input: one line, exit 2, nothing written -------------------------------------------


def _bad_inputs(tmp_path, track, slider):
    np.save(tmp_path / "t.npy", track)
    np.save(tmp_path / "s.npy", slider)
    np.savez(tmp_path / "s2.npz", heights=slider[:, ::2], dx=0.2)
    holes = track.copy()
    holes[5, 7] = np.nan
    np.save(tmp_path / "holes.npy", holes)
    (tmp_path / "junk.txt").write_text("1 2 3\n4 five 6\n")
    (tmp_path / "junk.sur").write_bytes(b"not a topography")
    t, s = str(tmp_path / "t.npy"), str(tmp_path / "s.npy")
    return {
        "--resample": ["--track", t, "--slider", str(tmp_path / "s2.npz"), "--dx", "0.1"],
        "--slider-region": ["--track", s, "--slider", t, "--dx", "0.1"],
        "track": [
            "--track",
            t,
            "--slider",
            t,
            "--dx",
            "0.1",
            "--track-region",
            "0:100,0:90",
            "--slider-region",
            "200:290,0:90",
        ],
        "track ": ["--track", str(tmp_path / "holes.npy"), "--slider", s, "--dx", "0.1"],
        "slider": ["--track", t, "--slider", str(tmp_path / "junk.txt"), "--dx", "0.1"],
        "slider ": ["--track", t, "--slider", str(tmp_path / "junk.sur"), "--dx", "0.1"],
        "track grid step (--dx)": ["--track", t, "--slider", s],
    }


def test_bad_input_exits_2_and_writes_nothing(sim, tmp_path, capsys):
    _, _, track, slider = sim
    for name, argv in _bad_inputs(tmp_path, track, slider).items():
        out = tmp_path / "out"
        assert main(["scan", *argv, "--out", str(out)]) == 2, name
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and f"invalid {name.strip()}" in err, (name, err)
        assert not out.exists(), name


def test_bad_input_python(sim):
    _, _, track, slider = sim
    with pytest.raises(
        ParameterError, match="invalid resample_method: must be given when the grid steps differ"
    ):
        prepare(
            Topography(track.astype(float), 0.1, 0.1), Topography(slider.astype(float), 0.2, 0.2)
        )
    bad = slider.astype(float)
    bad[0, 0] = np.nan
    with pytest.raises(ParameterError, match="slider.*1 of 8100 points undefined"):
        prepare(track, bad, dx=0.1)
    with pytest.raises(
        ParameterError, match="invalid slider_region: must be shorter than the track"
    ):
        prepare(slider, track, dx=0.1)
    with pytest.raises(ParameterError, match="slider"):
        read_topography("/nonexistent.npy", "slider", dx=1.0)
    # a masked region cut away is fine: undefined points outside the region are not used
    prepare(track, bad, dx=0.1, slider_region=(1, 90, 1, 90), track_region=(0, 450, 1, 90))


# --- the slider's face: measured face-up, turned over onto the track ------------------------

FACE_DRAWS = 16


@pytest.fixture(scope="module")
def draws():
    """``FACE_DRAWS`` independent Gaussian (slider, track) pairs of clrough's generator
    (alpha = 3.2, b = 0.46, L_tilde = 8: slider 90 x 90, track 21 sliders long, 1801
    positions), float64, and their step."""
    model = Model.from_dimensionless(3.2, 0.46, 8, track_factor=21)
    run = simulate(model, draws=FACE_DRAWS, seed=11, keep_surfaces=True)
    return [(s.astype(float), t.astype(float)) for s, t in run.surfaces], model.grid.dx


def _d0(pairs, dx, face, device, **options):
    """The d0 trace (units of Rq*) of each (slider, track) pair scanned with ``face``."""
    return [
        scan_measured(t, s, dx=dx, slider_face=face, device=device, **options).d0[0]
        for s, t in pairs
    ]


def _stats(traces):
    """``(draws, 3)``: mean, std and skewness of each trace."""
    from scipy import stats

    return np.array([[d.mean(), d.std(), stats.skew(d)] for d in traces])


def test_turning_a_gaussian_slider_over_keeps_the_d0_statistics(draws, device):
    """Of an isotropic Gaussian surface, -h(x, -y) has the law of h: turned over or not, d0
    has the same statistics, though each draw's d0 differs. Sampling error: the positions of
    one trace are correlated (over ~lambda0), so it is taken from the spread over draws, each
    its own slider and track: the paired differences up - down of each statistic have mean
    0 and standard error sd/sqrt(16). |mean| < 4 standard errors (Student's t with 15
    degrees of freedom passes 4 with probability 1.2e-3)."""
    pairs, dx = draws
    up, down = (_stats(_d0(pairs, dx, face, device)) for face in ("up", "down"))
    diff = up - down
    se = diff.std(axis=0, ddof=1) / math.sqrt(len(diff))
    assert np.all(se > 0)  # the turn changed every statistic's values
    assert np.all(np.abs(diff.mean(axis=0)) < 4 * se), (diff.mean(axis=0), se)
    assert se[0] < 0.05  # resolving a shift of the mean d0 of 0.2 Rq*


@pytest.mark.filterwarnings("ignore:Precision loss:RuntimeWarning")  # skew of a constant d0
def test_turning_a_plateau_slider_over_meets_plateau_to_plateau(draws, device):
    """Both surfaces clipped at +0.5 Rq (plateau-honed-like: flat peaks, deep valleys), plane
    levelled. Turned over (up), the slider's plateaus face the track's: d0 stays near the
    sum of the two plateau heights, its std a small fraction of the face-down one (only the
    levelling's tilt of each plateau moves it, by up to 10 %). As given (down), its valleys face
    the track: d0 is higher and fluctuates; both differences are many times their sampling
    error (the spread over the 16 draws over sqrt(16)). Mean levelling keeps the plateaus flat:
    d0 is then constant, which the scan refuses in one line (nothing to analyse)."""
    pairs, dx = draws
    clipped = [tuple(np.minimum(z, 0.5 * z.std()) for z in pair) for pair in pairs]
    up = _stats(_d0(clipped, dx, "up", device, level_method="plane", rq_star=1.0))
    down = _stats(_d0(clipped, dx, "down", device, level_method="plane", rq_star=1.0))
    assert up[:, 1].mean() < 0.1 * down[:, 1].mean()
    mean_shift = down[:, 0] - up[:, 0]
    for values in (mean_shift, down[:, 1] - up[:, 1]):  # t > 6: chance ~1e-5 at 15 dof
        assert values.mean() > 6 * values.std(ddof=1) / math.sqrt(len(values)), values
    ((s, t),) = clipped[:1]
    with pytest.raises(ParameterError, match="d0.*constant") as refusal:
        _d0(clipped[:1], dx, "up", device, level_method="mean", rq_star=1.0)
    constant = float(str(refusal.value).split("d0 = ")[1].split(":")[0])
    plateaus = (t.max() - t.mean()) + (s.max() - s.mean())
    assert abs(constant - plateaus) < 1e-5 * plateaus  # shown to 6 digits


def test_face_up_is_face_down_of_the_turned_array(draws, device, tmp_path):
    """``up`` scans exactly ``-h[::-1, :]`` (rows across the sliding direction reversed,
    negated): bit for bit the run of ``down`` on that array. Sliding along the file's y the
    turn is about y: ``-h[:, ::-1]`` of the file, the same d0. (Levelling none: levelling
    the turned array would round differently.) Up and down of one input are two runs."""
    (s, t), dx = draws[0][0], draws[1]
    options = {"dx": dx, "level_method": "none", "device": device}
    up = scan_measured(t, s, out=tmp_path / "up", **options)
    turned = scan_measured(t, -s[::-1, :], slider_face="down", **options)
    along_y = scan_measured(t.T, s.T, direction="y", **options)
    along_y_turned = scan_measured(t.T, -s.T[:, ::-1], direction="y", slider_face="down", **options)
    for run in (turned, along_y, along_y_turned):
        assert np.array_equal(run.d0, up.d0) and np.array_equal(run.contacts, up.contacts)
        assert run.summary["measured"] == up.summary["measured"]
    assert up.summary["params"]["slider_face"] == "up"
    assert turned.summary["params"]["slider_face"] == "down"
    with pytest.raises(ParameterError, match="invalid out=.*another run: overwrite replaces it"):
        scan_measured(t, s, out=tmp_path / "up", slider_face="down", **options)


@pytest.mark.parametrize("face", ["sideways", "", "UP", "up,down"])
def test_bad_slider_face_exits_2_and_writes_nothing(sim, tmp_path, capsys, face):
    _, _, track, slider = sim
    np.save(tmp_path / "t.npy", track)
    np.save(tmp_path / "s.npy", slider)
    out = tmp_path / "out"
    assert (
        main(
            [
                "scan",
                "--track",
                str(tmp_path / "t.npy"),
                "--slider",
                str(tmp_path / "s.npy"),
                "--dx",
                "0.1",
                "--slider-face",
                face,
                "--out",
                str(out),
            ]
        )
        == 2
    )
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert err.startswith(f"clrough: error: invalid --slider-face={face!r}: must be up ")
    assert "or down" in err and not out.exists()
    with pytest.raises(ParameterError, match="invalid slider_face="):  # before any file is read
        prepare("/nonexistent.npy", "/nonexistent.npy", slider_face=face)


@pytest.mark.parametrize(
    "regions",
    [
        [],
        ["--slider-region", "0:90,0:90"],
        ["--track-region", "0:300,0:90", "--slider-region", "250:340,0:90"],
    ],
)
def test_a_slider_overlapping_its_track_is_refused(sim, tmp_path, capsys, regions):
    """A slider cut from the track's own points would meet its own copy (face down: d0 = 0
    at the aligned position): refused, whichever face, in one line."""
    _, _, track, _ = sim
    np.save(tmp_path / "t.npy", track)
    t, out = str(tmp_path / "t.npy"), tmp_path / "out"
    for face in ("up", "down"):
        assert (
            main(
                [
                    "scan",
                    "--track",
                    t,
                    "--slider",
                    t,
                    "--dx",
                    "0.1",
                    *regions,
                    "--slider-face",
                    face,
                    "--out",
                    str(out),
                ]
            )
            == 2
        )
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and "invalid --slider-region=" in err, err
        assert "disjoint from --track-region" in err and not out.exists()


def test_disjoint_regions_of_one_surface_are_accepted(sim, tmp_path):
    _, _, track, _ = sim
    np.save(tmp_path / "t.npy", track)
    t, out = str(tmp_path / "t.npy"), tmp_path / "out"
    assert (
        main(
            [
                "-q",
                "scan",
                "--track",
                t,
                "--slider",
                t,
                "--dx",
                "0.1",
                "--track-region",
                "0:300,0:90",
                "--slider-region",
                "300:390,0:90",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    assert Case.read(out).d0.shape == (1, 300 - 90 + 1)
    prepare(track, track, dx=0.1, track_region=(0, 450, 0, 45), slider_region=(0, 90, 45, 90))
    for other in (track, track.copy()):  # one array, or an equal copy: one surface
        with pytest.raises(ParameterError, match="slider_region='0:90,0:90'"):
            prepare(track, other, dx=0.1, slider_region=(0, 90, 0, 90))
