"""The tilting slider (clrough.scan.tilt): the kernel against the dense linear program, a
brute force over triangles, and the properties of the rest position."""

import itertools

import numpy as np
import pyopencl.array as cl_array
import pytest

from clrough.device import KERNEL_SHAPES, Device
from clrough.errors import ParameterError
from clrough.model import Model
from clrough.scan import ScanResult, Work, scan_reference
from clrough.scan.tilt import TOL_REL, TiltResult, TiltScan, load_point_indices, tilt_reference
from clrough.surface import make_source


@pytest.fixture(scope="module", params=KERNEL_SHAPES)
def device(request):
    """Every tilt test in both kernel shapes (the GPU's table passes and launch run here
    too)."""
    return Device(kernel_shape=request.param)


def tilt(device, track, slider, load_point=(0.5, 0.5)):
    put = [
        cl_array.to_device(device.queue, np.ascontiguousarray(a, np.float32))
        for a in (track, slider)
    ]
    return TiltScan(device, load_point)(*put)


def flat_supports(result, Ls):
    return [tuple(j * Ls + i for i, j in s if i >= 0) for s in result.supports]


def assert_rest_position(track, slider, result, load_point):
    """The plane is above every point (to tol), touches its supports, holds the load point
    inside their hull, and the load point is no higher than the fixed slider's d0."""
    ny, Ls = slider.shape
    px, py = load_point_indices(load_point, ny, Ls)
    tol = TOL_REL * float(np.abs(track).max() + np.abs(slider).max())
    j, i = np.mgrid[:ny, :Ls]
    for u in range(track.shape[1] - Ls + 1):
        D = (track[:, u : u + Ls] - slider).astype(np.float64)
        a, b = result.slopes[u]
        P = result.d_tilt[u] + a * (i - px) + b * (j - py)
        assert (D - P).max() <= 2 * tol, u
        count = result.support_count[u]
        sup = result.supports[u, :count]
        assert 1 <= count <= 3 and (result.supports[u, count:] == -1).all()
        assert np.allclose(D[sup[:, 1], sup[:, 0]], P[sup[:, 1], sup[:, 0]], atol=2 * tol)
        assert result.d_tilt[u] <= float(result.d0[u]) + 2 * tol
        # the load point is a convex combination of the supports
        A = np.vstack([sup.T.astype(float), np.ones(count)])
        w, *_ = np.linalg.lstsq(A, [px, py, 1.0], rcond=None)
        assert np.allclose(A @ w, [px, py, 1.0], atol=1e-9) and (w > -1e-9).all()


@pytest.mark.slow
@pytest.mark.parametrize(
    "ny, Ls, nx", [(2, 2, 5), (5, 5, 20), (12, 12, 40), (9, 31, 60), (16, 7, 300), (20, 20, 80)]
)
@pytest.mark.parametrize("load_point", [(0.5, 0.5), (0.3, 0.8), (1.0, 0.25)])
def test_tilt_equals_the_dense_linear_program(device, rng, ny, Ls, nx, load_point):
    """Same height (to rounding) and same supports as HiGHS on the dense program, on
    Gaussian heights; 16 x 7 x 300 spans several groups of 16 and runs of positions."""
    track = rng.standard_normal((ny, nx)).astype(np.float32)
    slider = rng.standard_normal((ny, Ls)).astype(np.float32)
    result = tilt(device, track, slider, load_point)
    ref = tilt_reference(track, slider, load_point)
    scale = np.abs(track).max() + np.abs(slider).max()
    assert np.abs(result.d_tilt - ref["d_tilt"]).max() <= 1e-7 * scale
    assert flat_supports(result, Ls) == ref["supports"]
    assert_rest_position(track, slider, result, load_point)


def best_triangle(D, px, py):
    """Brute force: the highest value at the load point over every point, segment and
    triangle of slider points that holds it (the dual's basic solutions)."""
    ny, Ls = D.shape
    points = [(i, j) for j in range(ny) for i in range(Ls)]
    best = -np.inf
    for k in (1, 2, 3):
        for combo in itertools.combinations(points, k):
            A = np.vstack([np.array(combo, float).T, np.ones(k)])
            w, *_ = np.linalg.lstsq(A, [px, py, 1.0], rcond=None)
            if np.allclose(A @ w, [px, py, 1.0], atol=1e-12) and (w >= -1e-12).all():
                best = max(best, sum(wk * D[j, i] for wk, (i, j) in zip(w, combo)))
    return best


@pytest.mark.parametrize("load_point", [(0.5, 0.5), (0.0, 0.0), (0.4, 1.0)])
def test_tilt_equals_brute_force_over_triangles(device, rng, load_point):
    ny, Ls = 3, 4
    track = rng.standard_normal((ny, 10)).astype(np.float32)
    slider = rng.standard_normal((ny, Ls)).astype(np.float32)
    result = tilt(device, track, slider, load_point)
    px, py = load_point_indices(load_point, ny, Ls)
    for u in range(7):
        D = (track[:, u : u + Ls] - slider).astype(np.float64)
        assert result.d_tilt[u] == pytest.approx(best_triangle(D, px, py), abs=1e-12)


def test_load_point_at_a_corner_rests_on_that_point(device, rng):
    """Loaded at a corner point, the slider tilts away from every other point: it rests on
    that point alone, at its own D."""
    track = rng.standard_normal((6, 30)).astype(np.float32)
    slider = rng.standard_normal((6, 6)).astype(np.float32)
    result = tilt(device, track, slider, (0.0, 0.0))
    assert (result.support_count == 1).all() and (result.supports[:, 0] == 0).all()
    D00 = (track[0, :25] - slider[0, 0]).astype(np.float64)
    assert np.array_equal(result.d_tilt, D00)


def test_flat_surfaces_keep_the_starting_triangle(device):
    """A flat D: every plane through it is a rest position; the answer is the level plane
    and the starting corners of positive weight (the centre lies on their diagonal)."""
    result = tilt(device, np.full((8, 30), 1.5), np.full((8, 8), 0.5))
    assert (result.d_tilt == 1.0).all() and (result.slopes == 0).all()
    assert (result.support_count == 2).all()
    assert (result.supports[:, :2] == [[0, 0], [7, 7]]).all()


def test_integer_heights_ties(device, rng):
    """Many exact ties (integer heights): the same height as the dense program, and a valid
    rest position whatever supports the ties allow."""
    track = rng.integers(-3, 4, (10, 70)).astype(np.float32)
    slider = rng.integers(-3, 4, (10, 10)).astype(np.float32)
    result = tilt(device, track, slider)
    ref = tilt_reference(track, slider)
    assert np.abs(result.d_tilt - ref["d_tilt"]).max() <= 1e-9
    assert_rest_position(track, slider, result, (0.5, 0.5))


def test_fixed_part_is_the_pruned_scan(device, rng):
    track = rng.standard_normal((15, 90)).astype(np.float32)
    slider = rng.standard_normal((15, 15)).astype(np.float32)
    result = tilt(device, track, slider)
    ref_d0, ref_at = scan_reference(track, slider, contacts=True)
    assert np.array_equal(result.d0.view(np.uint32), ref_d0.view(np.uint32))
    assert np.array_equal(result.contacts, ref_at)


def test_repeatable(device, rng):
    track = rng.integers(-2, 3, (12, 200)).astype(np.float32)
    slider = rng.integers(-2, 3, (12, 12)).astype(np.float32)
    first, second = tilt(device, track, slider), tilt(device, track, slider)
    assert np.array_equal(first.d_tilt, second.d_tilt)
    assert np.array_equal(first.supports, second.supports)


@pytest.mark.slow
def test_tilt_on_correlated_surfaces(device):
    """Generated self-affine surfaces (L~ = 8, Ls = 96): the dense program on the first 60
    positions, and the rest-position properties on all."""
    model = Model.from_dimensionless(4.0, 0.46, 8)
    gen = make_source(device, model)
    track, slider = gen.track(2, 0), gen.slider(2, 0)
    result = TiltScan(device)(track, slider)
    t, s = track.get(), slider.get()
    ref = tilt_reference(t[:, : model.grid.Ls + 59], s)
    scale = np.abs(t).max() + np.abs(s).max()
    assert np.abs(result.d_tilt[:60] - ref["d_tilt"]).max() <= 1e-7 * scale
    assert flat_supports(result, model.grid.Ls)[:60] == ref["supports"]
    assert_rest_position(t, s, result, (0.5, 0.5))
    assert (result.d_tilt < result.d0).mean() > 0.9


@pytest.mark.parametrize("ny, Ls, nx", [(2, 2, 5), (7, 9, 1031), (64, 40, 2000)])
def test_height_scale_is_the_largest_magnitudes(device, rng, ny, Ls, nx):
    """The tolerance's scale is max|track| + max|slider| exactly, whatever the sizes (a
    negative extreme, sizes that split unevenly over the pass's work-items)."""
    track = rng.standard_normal((ny, nx)).astype(np.float32)
    slider = rng.standard_normal((ny, Ls)).astype(np.float32)
    track.flat[rng.integers(track.size)] = -7.5
    put = [cl_array.to_device(device.queue, a) for a in (track, slider)]
    scale = TiltScan(device)._height_scale(*put)
    assert scale == float(np.abs(track).max()) + float(np.abs(slider).max())


@pytest.mark.parametrize("shape", [(1, 5), (5, 1)])
def test_tilt_needs_two_rows_and_columns(device, shape):
    with pytest.raises(ParameterError) as err:
        tilt(device, np.zeros((shape[0], 20)), np.zeros(shape))
    assert err.value.name == "slider"


@pytest.mark.parametrize("load_point", [(1.2, 0.5), (0.5, -0.1), (np.nan, 0.5)])
def test_load_point_outside_the_slider_is_refused(device, load_point):
    with pytest.raises(ParameterError) as err:
        load_point_indices(load_point, 10, 10)
    assert err.value.name == "load_point"


# --- the tilted slider in runs ----------------------------------------------------------


@pytest.mark.slow
def test_tilted_run_folder_round_trip(device, tmp_path):
    """A tilted run keeps the fixed run's d0 bit for bit, writes the tilt arrays, reads them
    back unchanged, and `analyze` reports them against the top order statistics."""
    from clrough.case import TILT_FILES, Case
    from clrough.results import analyze_case
    from clrough.simulate import simulate

    model = Model.from_dimensionless(4.0, 0.46, 6)
    fixed = simulate(model, draws=2, seed=4, device=device)
    tilted = simulate(model, draws=2, seed=4, device=device, slider_dof="tilt")
    assert np.array_equal(fixed.d0.view(np.uint32), tilted.d0.view(np.uint32))
    assert (tilted.tilt["d_tilt"] <= tilted.d0 + 1e-6).all()
    assert tilted.summary["params"]["slider_dof"] == "tilt"
    tilted.write(tmp_path / "run")
    case = Case.read(tmp_path / "run")
    for name, (tail, dtype) in TILT_FILES.items():
        assert case.tilt[name].dtype == dtype
        assert np.array_equal(case.tilt[name], tilted.tilt[name])
    result = analyze_case(case)
    fractions = result["tilt"]["support_fractions"]
    assert sum(fractions.values()) == pytest.approx(1.0) and fractions["3"] > 0.9
    assert result["tilt"]["moments"]["mean"]["value"] < result["moments"]["mean"]["value"]
    assert set(result["tilt"]["theory"]) == {
        "EVT tilt",
        "EVT+1/2 tilt",
        "k = 1 highest",
        "k = 2 highest",
        "k = 3 highest",
    }


def test_tilt_angles_are_the_plane_slopes_in_rq_star_per_lambda0(device):
    """The saved angles are the plane's slopes in units of Rq*/lambda0, the saved height is
    in units of Rq* (both recomputed from the kept surfaces), and max_angle_rad is the largest
    slope per unit length."""
    from clrough.simulate import simulate

    model = Model.from_dimensionless(4.0, 0.46, 5)
    run = simulate(model, draws=1, seed=1, device=device, slider_dof="tilt", keep_surfaces=True)
    slider, track = run.surfaces[0]
    raw = tilt(device, track, slider)
    rq_star = np.sqrt(2) * model.Rq
    unit = rq_star * model.grid.dx / model.lambda0
    assert np.allclose(run.tilt["tilt_angles"][0], raw.slopes / unit, rtol=1e-6, atol=1e-7)
    assert np.allclose(run.tilt["d_tilt"][0], raw.d_tilt / rq_star, rtol=1e-6)
    summary = run.summary["tilt"]
    assert summary["max_angle_rad"] == pytest.approx(
        np.abs(raw.slopes).max() / model.grid.dx, rel=1e-5
    )


@pytest.mark.parametrize(
    "argv, name",
    [
        (["--slider-dof", "wobble"], "--slider-dof"),
        (["--slider-dof", "tilt", "--scan", "brute"], "--scan"),
        (["--slider-dof", "tilt", "--load-point", "2,0.5"], "--load-point"),
    ],
)
def test_tilt_options_are_checked(tmp_path, capsys, argv, name):
    from clrough.cli import main

    code = main(
        [
            "simulate",
            "--alpha",
            "4",
            "--b",
            "0.46",
            "--L",
            "5",
            "--draws",
            "1",
            "--out",
            str(tmp_path / "run"),
            *argv,
        ]
    )
    assert code == 2 and name in capsys.readouterr().err
    assert not (tmp_path / "run").exists()


def test_white_noise_tilts(device):
    from clrough.model import WhiteNoise
    from clrough.simulate import simulate

    run = simulate(WhiteNoise(24), draws=1, device=device, slider_dof="tilt")
    assert (run.tilt["support_count"] >= 1).all()
    assert run.tilt["d_tilt"].mean() < run.d0.mean()


def test_in_units_divides_heights_and_slopes():
    """Heights by the height unit (d0 in float32), slopes by the slope unit, the rest kept."""
    d0, contacts = np.array([3.0], np.float32), np.zeros((1, 2), np.int32)
    fixed = ScanResult(d0, contacts, Work()).in_units(2.0, 7.0)
    assert fixed.d0.dtype == np.float32 and fixed.d0.tolist() == [1.5]
    supports = np.array([[[0, 0], [1, 1], [-1, -1]]], np.int32)
    tilted = TiltResult(
        d0,
        contacts,
        Work(),
        d_tilt=np.array([1.0]),
        slopes=np.array([[4.0, -8.0]]),
        supports=supports,
        support_count=np.array([2], np.int8),
        tilt_work={},
    ).in_units(2.0, 4.0)
    assert tilted.d0.dtype == np.float32 and tilted.d0.tolist() == [1.5]
    assert tilted.d_tilt.tolist() == [0.5] and tilted.slopes.tolist() == [[1.0, -2.0]]
    assert tilted.supports is supports and tilted.contacts is contacts


@pytest.mark.slow
def test_tilt_skew_is_the_poisson_limits():
    """TILT_SKEW, the skewness of the limit's rest height Y (clrough.evt), recomputed from 3000
    fresh draws of the Poisson limit, agrees within 4 bootstrap standard errors (its own
    error, ~0.03, is smaller)."""
    from scipy import stats
    from clrough.evt import TILT_SKEW, poisson_tilt_sample

    _, rest = poisson_tilt_sample(3000, random_state=8)
    rng = np.random.default_rng(0)
    boot = [stats.skew(rest[rng.integers(0, rest.size, rest.size)]) for _ in range(200)]
    assert abs(stats.skew(rest) - TILT_SKEW) < 4 * np.std(boot)


def test_a_load_point_without_tilt_is_refused_in_python_too():
    """``load_point`` means nothing to the fixed slider: ``simulate`` and ``Simulation``
    refuse it (as the CLI's ``--load-point``), the centre (its default) passes."""
    from clrough.simulate import Simulation, simulate

    model = Model.from_dimensionless(4.0, 0.46, 5.0)
    for make in (simulate, Simulation):
        with pytest.raises(ParameterError, match="load_point"):
            make(model, draws=1, load_point=(0.2, 0.2))
    assert simulate(model, draws=1, load_point=(0.5, 0.5)).d0.shape[0] == 1
