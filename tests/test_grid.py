"""The grid rule: smooth FFT lengths, a slider exactly L wide, its fundamental always present."""

import math

import numpy as np
import pytest

from clrough.model import FFT_SMOOTH_BOUND, Model, smooth_ceil
from clrough.simulate import simulate
from clrough.surface import SLIDER, TRACK, make_source

# The cases: L/dx_max rounds up (20, 30, 60) or down (20.04, 44) to the nearest integer
CASES = [
    (4.0, 0.46, 20.0),
    (4.0, 0.46, 20.04),
    (3.0, 0.1, 30.0),
    (3.2, 0.46, 44.0),
    (3.8, 1.0, 60.0),
]


def largest_prime_factor(n):
    p, largest = 2, 1
    while p * p <= n:
        while n % p == 0:
            n //= p
            largest = p
        p += 1
    return max(largest, n)


@pytest.mark.parametrize("bound", [2, 3, 5, 7, 11, 13])
def test_smooth_ceil_is_the_next_smooth_integer(bound):
    rng = np.random.default_rng(bound)
    for n in [1, 2, *range(3, 600), *rng.integers(600, 10**7, 50)]:
        m = smooth_ceil(int(n), bound)
        assert m >= n and largest_prime_factor(m) <= bound
        # nothing smooth in between (checked directly below 600, by sampling above)
        between = range(int(n), m) if m - n < 600 else rng.integers(n, m, 200)
        assert all(largest_prime_factor(int(k)) > bound for k in between)


@pytest.mark.parametrize("alpha, b, L", CASES + [(3.5, 0.2, 327.0), (4.0, 0.46, 1389.0)])
def test_grid_rule(alpha, b, L):
    model = Model.from_dimensionless(alpha, b, L)
    grid = model.grid
    dx_max = 1 / (12 * model.psd.ks)
    assert grid.Ls == smooth_ceil(math.ceil(model.L_over_dx_max))
    for n in (*grid.slider_shape, *grid.track_shape):
        assert largest_prime_factor(n) <= FFT_SMOOTH_BOUND
    assert grid.dx <= dx_max * (1 + 1e-12)  # at least 12 points per shortest wavelength
    assert grid.L == pytest.approx(L, rel=1e-14)  # the slider is exactly L wide


def _amplitudes(z, dx):
    """|F| of a float32 surface's unnormalised rfft2 and its lattice indices (mx, my)."""
    ny, nx = z.shape
    F = np.abs(np.fft.rfft2(z.astype(np.float64)))
    mx = np.arange(nx // 2 + 1)[None, :]
    my = np.fft.fftfreq(ny, 1 / ny).round().astype(np.int64)[:, None]
    return F, mx, my


def _expected(model, shape, mx, my, in_band):
    """Eq. (A): the amplitude of every mode is sqrt(nx ny S(|k|)) / dx (phases only are random)."""
    ny, nx = shape
    dx = model.grid.dx
    k = np.hypot(mx / (nx * dx), my / (ny * dx))
    return np.where(in_band, np.sqrt(nx * ny * model.psd.level(k)) / dx, 0.0)


@pytest.mark.parametrize("alpha, b, L", CASES)
@pytest.mark.parametrize("surface", [SLIDER, TRACK])
def test_spectrum_starts_at_kL_exactly(device, alpha, b, L, surface):
    """The generated surface's FFT holds every mode kL <= |k| <= ks at its Eq. (A) amplitude,
    the slider's fundamentals (1, 0), (0, 1) and the track's (5, 0), (0, 1) (|k| = 1/L = kL)
    among them, and nothing else. Inclusion is decided here in integers, independently of the
    code: with kL L = 1, a mode of an Ls x r Ls surface is in iff mx**2 + r**2 my**2 >= r**2."""
    model = Model.from_dimensionless(alpha, b, L)
    grid = model.grid
    shape = grid.slider_shape if surface == SLIDER else grid.track_shape
    r = shape[1] // shape[0]
    z = make_source(device, model, "scipy").heights(shape, 5, 1, surface).get()
    F, mx, my = _amplitudes(z, grid.dx)
    k = np.hypot(mx / (shape[1] * grid.dx), my / (shape[0] * grid.dx))
    in_band = (mx**2 + r**2 * my**2 >= r**2) & (k <= model.psd.ks * (1 - 1e-9))
    # modes within 1e-9 of ks are left out of the comparison (none exist in these cases)
    on_edge = np.abs(k / model.psd.ks - 1) < 1e-9
    expected = _expected(model, shape, mx, my, in_band)
    scale = expected.max()
    # float32 heights: the FFT of their rounding errors is ~1e-7 of the largest amplitude
    assert np.all(np.abs(F - expected)[~on_edge] < 2e-5 * scale)
    fundamentals = [(r, 0), (0, 1), (0, -1)]
    for i, j in fundamentals:
        assert F[j, i] == pytest.approx(expected[j, i], rel=1e-3) and expected[j, i] > 0
    assert F[0, 0] < 2e-5 * scale  # zero mean
    if r > 1:
        assert F[0, r - 1] < 2e-5 * scale  # just below kL: absent


def test_kL_factor_is_inclusive_on_the_lattice(device):
    """kL = sqrt(2)/L puts the slider's (1, 1) mode exactly on kL: it is kept, (1, 0) is not."""
    model = Model.from_dimensionless(4.0, 0.46, 20.0, kL_factor=math.sqrt(2))
    shape = model.grid.slider_shape
    z = make_source(device, model).heights(shape, 2, 0, SLIDER).get()
    F, mx, my = _amplitudes(z, model.grid.dx)
    expected = _expected(model, shape, mx, my, np.ones_like(F, bool))
    assert F[1, 1] == pytest.approx(expected[1, 1], rel=1e-3)
    assert F[-1, 1] == pytest.approx(expected[-1, 1], rel=1e-3)
    assert F[0, 1] < 2e-5 * expected.max() and F[1, 0] < 2e-5 * expected.max()


def test_summary_records_the_grid_rule(device):
    model = Model.from_dimensionless(4.0, 0.46, 20.0)
    grid = simulate(model, draws=1, device=device).summary["grid"]
    assert grid["slider_shape"] == [243, 243] and grid["L"] == pytest.approx(20.0, rel=1e-14)
    assert grid["dx"] == pytest.approx(20.0 / 243, rel=1e-14) and grid["dx"] <= grid["dx_max"]
    assert grid["ks_tilde"] == pytest.approx(model.psd.ks)  # lambda0 = 1
    assert "dx = L/Ls" in grid["rule"]


@pytest.mark.slow
def test_mean_d0_is_smooth_across_a_grid_step(device):
    """<d0~> at L~ = 20 (Ls = 243) and 20.04 (Ls = 250) differ by little, paired by seed (the
    same lattice index has the same phase in both, so the draws are strongly correlated).

    Bound 0.006: the smooth drift over dL~ = 0.04 (~0.0012, from d<d0~>/dL~ ~ 0.03 near 20),
    plus the lattice-sampling jitter of a 3 % finer dx (max over grid points falls short of the
    continuous max by ~c dx**2, ~0.5 % of <d0~> at 12 points per wavelength, so ~0.002), plus
    four standard errors of the paired mean (~0.0005 each at 120 draws). Dropping the slider's
    fundamental modes (as the old rounding did, here with kL just above 1/L) removes ~0.8 % of
    the variance: <d0~> falls, by several standard errors.
    """

    def means(L, kL_factor=1.0):
        run = simulate(
            Model.from_dimensionless(4.0, 0.46, L, kL_factor=kL_factor),
            draws=120,
            seed=21,
            device=device,
        )
        return run.d0.mean(axis=1, dtype=np.float64)

    def paired(diff):
        return diff.mean(), diff.std(ddof=1) / np.sqrt(diff.size)

    base = means(20.0)
    step, se = paired(means(20.04) - base)
    assert se < 0.0015 and abs(step) < 0.006
    dropped, se = paired(means(20.0, kL_factor=1.0001) - base)
    assert dropped < -3 * se
