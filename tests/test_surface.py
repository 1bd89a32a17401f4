import numpy as np
import pytest
import scipy.stats

from clrough.device import Device, all_devices
from clrough.fft import available_backends
from clrough.model import Model, WhiteNoise
from clrough.surface import (
    SLIDER,
    TRACK,
    heights_reference,
    make_source,
    philox4x32,
    spectrum_reference,
    white_reference,
)

MODEL = Model.from_dimensionless(3.2, 0.46, 20)


def test_philox_known_answers():
    """Random123's published known-answer vectors for philox4x32-10."""

    def run(ctr, key):
        return [
            int(x) for x in philox4x32([np.uint32(c) for c in ctr], [np.uint32(k) for k in key])
        ]

    assert run([0] * 4, [0] * 2) == [0x6627E8D5, 0xE169C58D, 0xBC57AC4C, 0x9B00DBD8]
    assert run([0xFFFFFFFF] * 4, [0xFFFFFFFF] * 2) == [
        0x408F276D,
        0x41C83B0E,
        0xA20BC7C6,
        0x6D5451FD,
    ]
    pi = [0x243F6A88, 0x85A308D3, 0x13198A2E, 0x03707344, 0xA4093822, 0x299F31D0]
    assert run(pi[:4], pi[4:]) == [0xD16CFE09, 0x94FDCCEB, 0x5001E420, 0x24126EA1]


@pytest.mark.parametrize("shape", [(31, 64), (30, 47), (1, 8), (17, 1), (112, 560)])
def test_spectrum_kernel_equals_numpy_twin(device, shape):
    gen = make_source(device, MODEL)
    F = gen.spectrum(shape, seed=7, draw=3, surface=TRACK).get()
    R = spectrum_reference(MODEL, shape, 7, 3, TRACK)
    # float32 amplitude and phase: a few ulps of the largest amplitude
    assert np.abs(F - R).max() <= 2e-6 * np.abs(R).max()


def test_spectrum_is_hermitian(device):
    """Extended to the full plane, the half spectrum satisfies F(-k) = conj(F(k)) everywhere
    (the columns kx = 0 and Nyquist hold both members of their pairs), so z is real."""
    ny, nx = 40, 64
    F = make_source(device, MODEL).spectrum((ny, nx), 1, 0, SLIDER).get()
    iy = (-np.arange(ny)) % ny
    full = np.zeros((ny, nx), complex)
    full[:, : nx // 2 + 1] = F
    full[:, nx // 2 + 1 :] = np.conj(F[iy][:, 1 : nx - nx // 2][:, ::-1])
    assert np.array_equal(full[iy][:, (-np.arange(nx)) % nx], np.conj(full))
    z = np.fft.ifft2(full)
    assert np.abs(z.imag).max() < 1e-12 * np.abs(z.real).max()


def test_heights_equal_twin_and_runs(device):
    gen = make_source(device, MODEL)
    shape = MODEL.grid.track_shape
    z = gen.heights(shape, 5, 2, TRACK).get()
    assert z.dtype == np.float32 and z.shape == shape
    assert np.abs(z - heights_reference(MODEL, shape, 5, 2, TRACK)).max() < 1e-5
    assert np.array_equal(z, gen.heights(shape, 5, 2, TRACK).get())


def test_same_seed_same_heights_on_every_device():
    """Every OpenCL device here gives the same surface (float32 tolerance)."""
    devices = [Device(str(i)) for i in range(len(all_devices()))]
    shape = MODEL.grid.slider_shape
    ref = heights_reference(MODEL, shape, 11, 0, SLIDER)
    for dev in devices:
        z = make_source(dev, MODEL, "scipy").slider(11, 0).get()
        assert np.abs(z - ref).max() < 1e-5, dev


@pytest.mark.parametrize("fft", available_backends())
def test_fft_backends_agree(device, fft):
    shape = (45, 126)  # odd rows, even columns: both Hermitian special cases
    host = make_source(device, MODEL, "scipy").heights(shape, 3, 1, TRACK).get()
    other = make_source(device, MODEL, fft).heights(shape, 3, 1, TRACK).get()
    assert np.abs(other - host).max() < 1e-5 * np.abs(host).max()


def test_rq_and_lambda0_from_the_discrete_spectrum(device):
    """Parseval makes Rq of a sample exactly the discrete-spectrum value (phases do not
    enter); the discrete value approximates the model's M0 up to the grid's lattice error."""
    model = Model.from_dimensionless(3.2, 0.46, 44)
    gen = make_source(device, model)
    shape = model.grid.track_shape
    z = gen.track(0, 0).get().astype(np.float64)
    F = spectrum_reference(model, shape, 0, 0, TRACK)
    weight = np.where((np.arange(F.shape[1]) == 0) | (2 * np.arange(F.shape[1]) == shape[1]), 1, 2)
    n = z.size
    m0_discrete = (weight * np.abs(F) ** 2).sum() / n**2
    assert np.mean(z**2) == pytest.approx(m0_discrete, rel=1e-5)  # float32 heights
    # lattice sums over an annulus of radius ~kl * L ~ 20 grid steps: ~1 % error
    assert m0_discrete == pytest.approx(model.psd.M0, rel=0.02)
    # M2 from the slopes: Var(dz/dx) = (2 pi)^2 M2 / 2 in cycles per length; spectral derivative
    kx = np.arange(F.shape[1]) / (shape[1] * model.grid.dx)
    m2x_discrete = (weight * (2 * np.pi * kx) ** 2 * np.abs(F) ** 2).sum() / n**2
    lambda0 = 0.5 * np.sqrt(m0_discrete / (2 * m2x_discrete / (2 * np.pi) ** 2))
    assert lambda0 == pytest.approx(1.0, rel=0.02)


def test_radial_periodogram_follows_minus_alpha(device):
    model = Model.from_dimensionless(3.5, 0.1, 30)
    shape = model.grid.slider_shape
    z = make_source(device, model).slider(2, 0).get().astype(np.float64)
    P = np.abs(np.fft.rfft2(z)) ** 2
    ky = np.fft.fftfreq(shape[0], model.grid.dx)[:, None]
    kx = np.fft.rfftfreq(shape[1], model.grid.dx)[None, :]
    k = np.hypot(kx, ky)
    band = (k > 1.2 * model.psd.kl) & (k < 0.9 * model.psd.ks)
    slope = np.polyfit(np.log(k[band]), np.log(P[band]), 1)[0]
    # amplitudes are deterministic: only float32 rounding of the heights perturbs P
    assert slope == pytest.approx(-3.5, abs=0.01)


def test_heights_are_gaussian_and_draws_independent(device):
    model = Model.from_dimensionless(3.2, 0.46, 44)
    gen = make_source(device, model)
    tracks = [gen.track(0, d).get().astype(np.float64).ravel() for d in range(3)]
    # effective number of independent heights ~ area / lambda0^2 = 5 * 44^2 per track;
    # standard errors: skewness sqrt(6/n), excess kurtosis sqrt(24/n), correlation 1/sqrt(n)
    n = 5 * 44**2
    for z in tracks:
        assert abs(scipy.stats.skew(z)) < 5 * np.sqrt(6 / n)
        assert abs(scipy.stats.kurtosis(z)) < 5 * np.sqrt(24 / n)
    for a, b in [(0, 1), (0, 2), (1, 2)]:
        assert abs(np.corrcoef(tracks[a], tracks[b])[0, 1]) < 5 / np.sqrt(n)


def test_white_noise_is_iid_standard_gaussian(device):
    w = WhiteNoise(200)
    z = make_source(device, w).track(4, 1).get()
    assert np.abs(z - white_reference(w.grid.track_shape, 4, 1, TRACK)).max() < 1e-5
    z = z.astype(np.float64).ravel()
    assert scipy.stats.kstest(z, "norm").pvalue > 1e-3
    assert abs(np.corrcoef(z[:-1], z[1:])[0, 1]) < 5 / np.sqrt(z.size)
