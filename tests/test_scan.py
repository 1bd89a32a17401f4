import numpy as np
import pyopencl.array as cl_array
import pytest

from clrough.errors import ParameterError
from clrough.model import Model
from clrough.scan import Scanner, scan, scan_reference
from clrough.surface import SurfaceGenerator, WhiteNoise

RNG = np.random.default_rng(20261213)

# (Ls, track_nx): Ls = 1 (one row), odd, prime, one past a 256-column chunk, a track exactly
# one slider long (one position), position counts below, at and past a 512-position block.
SHAPES = [(1, 1), (1, 7), (2, 3), (3, 15), (13, 67), (31, 31), (64, 575), (100, 612),
          (257, 300), (97, 1121)]


def assert_scan_exact(device, track, slider):
    d0 = scan(track, slider, device=device)
    ref = scan_reference(track, slider)
    assert d0.dtype == np.float32
    assert np.array_equal(d0.view(np.uint32), ref.view(np.uint32))


@pytest.mark.parametrize("Ls, nx", SHAPES)
def test_kernel_equals_reference_on_random_arrays(device, Ls, nx):
    track = RNG.standard_normal((Ls, nx)).astype(np.float32)
    slider = RNG.standard_normal((Ls, Ls)).astype(np.float32)
    assert_scan_exact(device, track, slider)


@pytest.mark.parametrize("field", ["constant", "step", "spike", "integers"])
def test_kernel_equals_reference_with_ties(device, field):
    Ls, nx = 40, 203
    track = np.zeros((Ls, nx), np.float32)
    slider = np.zeros((Ls, Ls), np.float32)
    if field == "constant":
        track += 1.5
    elif field == "step":
        track[:, nx // 2:] = 2.0
        slider[Ls // 2:, :] = -1.0
    elif field == "spike":
        track[17, 101] = 7.0
    else:  # many exact ties at every position
        track = RNG.integers(-3, 4, (Ls, nx)).astype(np.float32)
        slider = RNG.integers(-3, 4, (Ls, Ls)).astype(np.float32)
    assert_scan_exact(device, track, slider)


def test_kernel_equals_reference_on_generated_surfaces(device):
    model = Model.from_dimensionless(4.0, 0.46, 12)
    gen = SurfaceGenerator(device, model)
    track, slider = gen.track(9, 0), gen.slider(9, 0)
    d0 = Scanner(device)(track, slider)
    assert np.array_equal(d0, scan_reference(track.get(), slider.get()))


def test_kernel_equals_reference_on_white_noise(device):
    w = WhiteNoise(50)
    gen = SurfaceGenerator(device, w)
    track, slider = gen.track(1, 0), gen.slider(1, 0)
    assert np.array_equal(Scanner(device)(track, slider),
                          scan_reference(track.get(), slider.get()))


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf, 3e38])
@pytest.mark.parametrize("where", ["track", "slider"])
def test_non_finite_input_is_refused(device, bad, where):
    arrays = {"track": np.zeros((5, 20), np.float32), "slider": np.zeros((5, 5), np.float32)}
    arrays[where][2, 3] = bad
    with pytest.raises(ParameterError) as err:
        scan(arrays["track"], arrays["slider"], device=device)
    assert err.value.name == where


@pytest.mark.parametrize("track_shape, slider_shape", [((5, 20), (5, 4)), ((4, 20), (5, 5)),
                                                       ((5, 4), (5, 5))])
def test_bad_shapes_are_refused(device, track_shape, slider_shape):
    with pytest.raises(ParameterError):
        scan(np.zeros(track_shape, np.float32), np.zeros(slider_shape, np.float32), device=device)


def test_unknown_method_is_refused(device):
    with pytest.raises(ParameterError) as err:
        Scanner(device, "magic")
    assert err.value.name == "--scan"
