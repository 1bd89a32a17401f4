import numpy as np
import pyopencl.array as cl_array
import pytest

from clrough.device import KERNEL_SHAPES, Device
from clrough.errors import ParameterError
from clrough.model import Model
from clrough.scan import METHODS, SlabMax, Tiling, Work, make_scanner, scan, scan_reference
from clrough.model import WhiteNoise
from clrough.surface import make_source


@pytest.fixture(scope="module", params=KERNEL_SHAPES)
def device(request):
    """Every scan test in both kernel shapes: the GPU's launch shapes run on this device
    too, so their exactness is tested without a GPU."""
    return Device(kernel_shape=request.param)


# (Ls, track_nx): Ls = 1 (one row), odd, prime, one past a 256-column chunk, a track exactly
# one slider long (one position), position counts below, at and past a 512-position block.
SHAPES = [
    (1, 1),
    (1, 7),
    (2, 3),
    (3, 15),
    (13, 67),
    (31, 31),
    (64, 575),
    (100, 612),
    (257, 300),
    (97, 1121),
]


def assert_scan_exact(device, track, slider):
    """Every method equals the numpy reference bit for bit, d0 and contact points."""
    ref, ref_at = scan_reference(track, slider, contacts=True)
    for method in METHODS:
        d0, at = scan(track, slider, method, device=device, contacts=True)
        assert d0.dtype == np.float32 and at.dtype == np.int32
        assert np.array_equal(d0.view(np.uint32), ref.view(np.uint32)), method
        assert np.array_equal(at, ref_at), method


def assert_slabs_exact(device, rng, scanner, Ls, nx, rows):
    """Slabs of ``rows`` rows combined by SlabMax equal the numpy reference, d0 bits and
    contacts, on Gaussian and on integer heights (exact ties across slabs)."""
    for track, slider in [
        (rng.standard_normal((Ls, nx)), rng.standard_normal((Ls, Ls))),
        (rng.integers(-2, 3, (Ls, nx)), rng.integers(-2, 3, (Ls, Ls))),
    ]:
        track, slider = track.astype(np.float32), slider.astype(np.float32)
        ref_d0, ref_at = scan_reference(track, slider, contacts=True)
        slabs = SlabMax(scanner, nx - Ls + 1)
        for y0 in range(0, Ls, rows):
            put = [
                cl_array.to_device(device.queue, np.ascontiguousarray(a[y0 : y0 + rows]))
                for a in (track, slider)
            ]
            slabs.add(*put, y0)
        assert np.array_equal(slabs.d0.view(np.uint32), ref_d0.view(np.uint32))
        assert np.array_equal(slabs.contacts, ref_at)


def assert_scanner_exact(device, track, slider, **options):
    """Both methods on device arrays equal the reference (d0 and contacts)."""
    ref, ref_at = scan_reference(track.get(), slider.get(), contacts=True)
    for method in METHODS:
        kw = options if method == "pruned" else {}
        result = make_scanner(device, method, **kw)(track, slider)
        assert np.array_equal(result.d0.view(np.uint32), ref.view(np.uint32)), method
        assert np.array_equal(result.contacts, ref_at), method


@pytest.mark.parametrize("Ls, nx", SHAPES)
def test_kernel_equals_reference_on_random_arrays(device, rng, Ls, nx):
    track = rng.standard_normal((Ls, nx)).astype(np.float32)
    slider = rng.standard_normal((Ls, Ls)).astype(np.float32)
    assert_scan_exact(device, track, slider)


@pytest.mark.parametrize("field", ["constant", "step", "spike", "integers"])
def test_kernel_equals_reference_with_ties(device, rng, field):
    Ls, nx = 40, 203
    track = np.zeros((Ls, nx), np.float32)
    slider = np.zeros((Ls, Ls), np.float32)
    if field == "constant":
        track += 1.5
    elif field == "step":
        track[:, nx // 2 :] = 2.0
        slider[Ls // 2 :, :] = -1.0
    elif field == "spike":
        track[17, 101] = 7.0
    else:  # many exact ties at every position
        track = rng.integers(-3, 4, (Ls, nx)).astype(np.float32)
        slider = rng.integers(-3, 4, (Ls, Ls)).astype(np.float32)
    assert_scan_exact(device, track, slider)


def test_kernel_equals_reference_on_generated_surfaces(device):
    model = Model.from_dimensionless(4.0, 0.46, 12)
    gen = make_source(device, model)
    track, slider = gen.track(9, 0), gen.slider(9, 0)
    d0 = make_scanner(device)(track, slider).d0
    assert np.array_equal(d0, scan_reference(track.get(), slider.get()))


def test_kernel_equals_reference_on_white_noise(device):
    w = WhiteNoise(50)
    gen = make_source(device, w)
    track, slider = gen.track(1, 0), gen.slider(1, 0)
    assert np.array_equal(
        make_scanner(device)(track, slider).d0, scan_reference(track.get(), slider.get())
    )


@pytest.mark.slow
@pytest.mark.parametrize(
    "alpha, b, L",
    [
        (4.0, 0.46, 12),
        (3.2, 0.46, 8),
        (3.6, 0.1, 10),
        (3.0, 1.0, 6),
        (4.0, 0.05, 14),
        (3.0, 0.3, 4),
    ],
)
def test_pruned_equals_brute_on_correlated_surfaces(device, alpha, b, L):
    gen = make_source(device, Model.from_dimensionless(alpha, b, L))
    assert_scanner_exact(device, gen.track(3, 1), gen.slider(3, 1))


@pytest.mark.slow
@pytest.mark.parametrize(
    "fine, coarse, run",
    [((8, 8), (4, 4), 256), ((3, 5), (2, 3), 16), ((1, 1), (1, 1), 32), ((16, 4), (3, 1), 48)],
)
def test_pruned_tilings_all_equal(device, fine, coarse, run):
    # tile sizes that do not divide Ls, degenerate 1 x 1 tiles, runs ending mid-group
    gen = make_source(device, Model.from_dimensionless(4.0, 0.46, 5))
    assert_scanner_exact(
        device, gen.track(0, 2), gen.slider(0, 2), fine=fine, coarse=coarse, run=run
    )


@pytest.mark.slow
@pytest.mark.parametrize(
    "fine, coarse, sup, run",
    [
        ((8, 8), (4, 4), (4, 4), 256),
        ((3, 5), (2, 3), (3, 2), 16),
        ((1, 1), (1, 1), (1, 1), 32),
        ((2, 3), (1, 2), (5, 1), 48),
        ((4, 4), (2, 2), (2, 2), 64),
    ],
)
def test_pruned_super_tilings_all_equal(device, fine, coarse, sup, run):
    # super tiles that do not divide the coarse tile counts, 1 x 1 at every level
    gen = make_source(device, Model.from_dimensionless(4.0, 0.46, 5))
    assert_scanner_exact(
        device, gen.track(0, 2), gen.slider(0, 2), fine=fine, coarse=coarse, super_tile=sup, run=run
    )


@pytest.mark.parametrize("sup", [(1, 1), (2, 2), (3, 5)])
@pytest.mark.parametrize("rows", [1, 7, 40])
def test_pruned_super_tiles_on_slabs_and_ties(device, rng, sup, rows):
    """Super tiles with slabs of rows (prior from SlabMax) and integer heights (ties)."""
    scanner = make_scanner(device, "pruned", fine=(4, 4), coarse=(2, 2), super_tile=sup, run=32)
    assert_slabs_exact(device, rng, scanner, 40, 250, rows)


@pytest.mark.parametrize("strips", [True, False])
def test_pruned_with_and_without_strips(device, strips):
    gen = make_source(device, Model.from_dimensionless(4.0, 0.46, 8))
    assert_scanner_exact(
        device,
        gen.track(1, 3),
        gen.slider(1, 3),
        fine=(4, 4),
        coarse=(2, 2),
        super_tile=(2, 3),
        strips=strips,
    )


def test_pruned_white_noise_contacts(device):
    gen = make_source(device, WhiteNoise(37))
    assert_scanner_exact(device, gen.track(5, 0), gen.slider(5, 0))


@pytest.mark.parametrize("Ls, nx", [(1, 1), (1, 40), (2, 2), (2, 9), (3, 3), (3, 13)])
@pytest.mark.parametrize("field", ["constant", "random"])
def test_tiny_sliders(device, rng, Ls, nx, field):
    track = (
        np.full((Ls, nx), -2.0) if field == "constant" else rng.standard_normal((Ls, nx))
    ).astype(np.float32)
    slider = (
        np.full((Ls, Ls), 0.5) if field == "constant" else rng.standard_normal((Ls, Ls))
    ).astype(np.float32)
    assert_scan_exact(device, track, slider)


def test_signed_zero_is_plus_zero(device):
    # -0 - (+0) = -0 everywhere: d0 is returned as +0 by every method
    track = np.full((4, 20), -0.0, np.float32)
    slider = np.zeros((4, 4), np.float32)
    assert_scan_exact(device, track, slider)
    assert not np.signbit(scan(track, slider, device=device)).any()


def test_work_records(device):
    """Each call returns its own work: brute force evaluates every pair, the pruned scan a
    small part of them; slabs add up to one scan's pair count."""
    gen = make_source(device, Model.from_dimensionless(4.0, 0.46, 12))
    track, slider = gen.track(0, 0), gen.slider(0, 0)
    pruned, brute = make_scanner(device, "pruned"), make_scanner(device, "brute")
    full = (track.shape[1] - slider.shape[1] + 1) * slider.shape[0] * slider.shape[1]
    first, second = pruned(track, slider).work, pruned(track, slider).work
    assert first == second  # nothing carried over between calls
    assert brute(track, slider).work == Work(full, full, {})
    assert first.brute_pairs == full and 0 < first.exact_pairs < full / 10
    assert first.tiles["super_bounds"] >= first.tiles["super_visits"] > 0
    slabs = SlabMax(brute, track.shape[1] - slider.shape[1] + 1)
    for y0 in (0, 20):
        slabs.add(track[y0 : y0 + 20].copy(), slider[y0 : y0 + 20].copy(), y0)
    assert slabs.work.exact_pairs == slabs.work.brute_pairs == full * 40 // slider.shape[0]


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("rows", [5, 37])
def test_footprint_is_what_the_scan_allocates(device, method, rows):
    """The memory a strategy states for the plan equals the device buffers it holds after
    scanning a slab of that many rows (the pruned tables' shapes feed both)."""
    grid = WhiteNoise(37).grid
    gen = make_source(device, WhiteNoise(37))
    scanner = make_scanner(device, method)
    scanner(gen.track(0, 0)[:rows].copy(), gen.slider(0, 0)[:rows].copy())
    assert scanner.footprint(grid, rows).device == scanner.buffers.nbytes


@pytest.mark.parametrize(
    "fields",
    [
        {"fine": (0, 8)},
        {"coarse": (2,)},
        {"super_tile": (1.5, 2)},
        {"run": 24},
        {"run": 0},
        {"column_chunk": 0},
    ],
)
def test_bad_tilings_are_refused(fields):
    with pytest.raises(ParameterError) as err:
        Tiling(**fields)
    assert err.value.name == next(iter(fields))


@pytest.mark.parametrize("method", METHODS)
def test_one_scanner_for_changing_shapes(device, rng, method):
    """A scanner reuses its buffers: scans that grow, shrink and grow again all stay exact."""
    scanner = make_scanner(device, method)
    for Ls, nx in [(60, 400), (9, 30), (130, 500), (60, 400)]:
        track = rng.standard_normal((Ls, nx)).astype(np.float32)
        slider = rng.standard_normal((Ls, Ls)).astype(np.float32)
        ref, ref_at = scan_reference(track, slider, contacts=True)
        put = [cl_array.to_device(device.queue, a) for a in (track, slider)]
        result = scanner(*put)
        assert np.array_equal(result.d0.view(np.uint32), ref.view(np.uint32))
        assert np.array_equal(result.contacts, ref_at)


def test_default_method_is_pruned(device):
    assert make_scanner(device).method == "pruned"


def test_kernel_shape_sets_the_launch_shape(device):
    """The device's kernel shape picks the brute work-group and the pruned tiling, and the
    device's record (summary.json, benchmarks) names it."""
    shape = device.kernel_shape
    assert device.info["kernel_shape"] == shape
    assert make_scanner(device, "brute").work_group == (64 if shape == "gpu" else 32)
    assert make_scanner(device, "pruned").tiling == Tiling.for_shape(shape)
    assert Tiling.for_shape("gpu").run == 16 and Tiling.for_shape("cpu").run == 256


@pytest.mark.parametrize("where", ["argument", "environment"])
def test_unknown_kernel_shape_is_refused(monkeypatch, where):
    if where == "environment":
        monkeypatch.setenv("CLROUGH_KERNEL_SHAPE", "fpga")
    with pytest.raises(ParameterError) as err:
        Device(kernel_shape="fpga" if where == "argument" else None)
    assert err.value.name == ("kernel_shape" if where == "argument" else "$CLROUGH_KERNEL_SHAPE")


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf, 3e38])
@pytest.mark.parametrize("where", ["track", "slider"])
@pytest.mark.parametrize("at", [(2, 3), (-1, -1)], ids=["vector", "tail"])
@pytest.mark.parametrize("method", METHODS)
def test_non_finite_input_is_refused(device, bad, where, at, method):
    # 1100 track columns: more than one column chunk of the pruned column passes, and a
    # scalar tail after the float16 loads (the last point)
    arrays = {"track": np.zeros((9, 1100), np.float32), "slider": np.zeros((9, 41), np.float32)}
    arrays[where][at] = bad
    with pytest.raises(ParameterError) as err:
        scan(arrays["track"], arrays["slider"], method, device=device)
    assert err.value.name == where


@pytest.mark.parametrize(
    "track_shape, slider_shape",
    [((5, 20), (5, 0)), ((4, 20), (5, 5)), ((5, 4), (5, 5)), ((0, 20), (0, 5))],
)
def test_bad_shapes_are_refused(device, track_shape, slider_shape):
    with pytest.raises(ParameterError):
        scan(np.zeros(track_shape, np.float32), np.zeros(slider_shape, np.float32), device=device)


def test_unknown_method_is_refused(device):
    with pytest.raises(ParameterError) as err:
        make_scanner(device, "magic")
    assert err.value.name == "scan"


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("rows", [1, 5, 16, 33])
def test_slabs_of_rows_combine_to_the_whole_scan(device, rng, method, rows):
    """Scanning row slabs with SlabMax gives the whole scan's d0 and contacts, bit for bit,
    ties included (integer heights: many exact ties across slabs)."""
    assert_slabs_exact(device, rng, make_scanner(device, method), 40, 170, rows)


@pytest.mark.parametrize("method", METHODS)
def test_rectangular_slider(device, rng, method):
    track = rng.standard_normal((9, 120)).astype(np.float32)
    slider = rng.standard_normal((9, 31)).astype(np.float32)
    d0, at = scan(track, slider, method=method, device=device, contacts=True)
    ref_d0, ref_at = scan_reference(track, slider, contacts=True)
    assert np.array_equal(d0, ref_d0) and np.array_equal(at, ref_at)
