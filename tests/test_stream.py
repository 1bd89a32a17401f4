import numpy as np
import pytest

from clrough.fft import available_backends
from clrough.model import Model, WhiteNoise
from clrough.surface import SLIDER, TRACK, heights_reference, make_source

# L_tilde 8 (Ls = 96), 11.3 (Ls = 288) and 9 (Ls = 80), b = 0.46, 0.1 and 1
CASES = [(4.0, 0.46, 8.0), (3.2, 0.1, 11.3), (3.6, 1.0, 9.0)]


BAND_BACKENDS = [f for f in ("scipy", "vkfft") if f in available_backends()]
# every case on the host FFT; VkFFT (whose plans PoCL compiles slowly) on the first case's
# track and the prime-sided surface
SLAB_CASES = [
    ("scipy", *case, surface) for case in CASES for surface in (SLIDER, TRACK, "prime")
] + [("vkfft", *CASES[0], surface) for surface in (TRACK, "prime") if "vkfft" in BAND_BACKENDS]


@pytest.mark.parametrize("fft, alpha, b, L, surface", SLAB_CASES)
def test_slabs_equal_the_whole_surface(device, alpha, b, L, surface, fft):
    """Slabs of the grid's surfaces, and of a surface of prime sides (97 x 487), equal the
    whole surface bit for bit, on the host's and the device's band-limited transform; any
    shape streams, not only the grid's smooth ones."""
    model = Model.from_dimensionless(alpha, b, L)
    gen = make_source(device, model, fft)
    shape = {SLIDER: model.grid.slider_shape, TRACK: model.grid.track_shape, "prime": (97, 487)}[
        surface
    ]
    surface = SLIDER if surface == "prime" else surface
    whole = gen.heights(shape, 3, 1, surface).get()
    stream = gen.stream(shape, 3, 1, surface)
    for rows in (1, 7, 64):
        slabs = [stream.rows(y0, min(y0 + rows, shape[0])).get() for y0 in range(0, shape[0], rows)]
        assert np.array_equal(np.concatenate(slabs), whole)
    # and the band-limited two-pass transform equals numpy's full irfft2 in float64
    assert np.abs(whole - heights_reference(model, shape, 3, 1, surface)).max() < 2e-5


def test_band_holds_every_non_zero_column(device):
    """The kept columns include every mode with |k| <= ks: the rest of the spectrum is zero."""
    model = Model.from_dimensionless(3.2, 0.46, 10)
    gen = make_source(device, model)
    shape = model.grid.track_shape
    full = gen.spectrum(shape, 0, 0, TRACK).get()
    ncols = gen.columns(shape)
    assert ncols < shape[1] // 2 + 1
    assert not full[:, ncols:].any()
    assert np.array_equal(gen.spectrum(shape, 0, 0, TRACK, ncols=ncols).get(), full[:, :ncols])
    # and the band's rows, ky = 0 .. K then -K .. -1: the other rows are zero
    pos, rows = gen.band_rows(shape)
    band = gen.spectrum(shape, 0, 0, TRACK, ncols=ncols, rows=(pos, rows)).get()
    neg = rows - pos
    assert rows < shape[0] and not full[pos : shape[0] - neg].any()
    assert np.array_equal(
        band, np.concatenate([full[:pos, :ncols], full[shape[0] - neg :, :ncols]])
    )


def test_a_stream_whose_buffers_were_taken_refuses_to_read(device):
    gen = make_source(device, Model.from_dimensionless(4.0, 0.46, 8.0))
    old = gen.stream((96, 96), 1, 0, SLIDER, reuse=True)
    new = gen.stream((96, 96), 1, 1, SLIDER, reuse=True)
    with pytest.raises(RuntimeError, match="taken by a newer stream"):
        old.rows(0, 10)
    assert np.array_equal(new.rows(0, 96).get(), gen.heights((96, 96), 1, 1, SLIDER).get())


def test_white_noise_slabs(device):
    gen = make_source(device, WhiteNoise(30))
    stream = gen.stream((30, 150), 2, 0, TRACK)
    assert np.array_equal(
        np.concatenate([stream.rows(0, 11).get(), stream.rows(11, 30).get()]), gen.track(2, 0).get()
    )


def test_interleaved_streams_of_several_shapes(device):
    """Slabs of three shapes made in turn by one generator (its row pass keeps padded buffers
    for two widths at a time) equal each surface made alone."""
    model = Model.from_dimensionless(4.0, 0.46, 8.0)
    gen = make_source(device, model)
    shapes = [(96, 96), (96, 480), (96, 131)]
    streams = [gen.stream(shape, 4, 0, TRACK, reuse=True) for shape in shapes]
    slabs = {shape: [] for shape in shapes}
    for y0 in range(0, 96, 40):
        for shape, stream in zip(shapes, streams):
            slabs[shape].append(stream.rows(y0, min(y0 + 40, 96)).get())
    for shape in shapes:
        alone = make_source(device, model).heights(shape, 4, 0, TRACK).get()
        assert np.array_equal(np.concatenate(slabs[shape]), alone)


@pytest.mark.parametrize("fft", BAND_BACKENDS)
def test_d0_does_not_depend_on_the_slab_plan(device, monkeypatch, fft):
    """A draw streamed in slabs of 64 rows gives the d0 and contacts of one slab, bit for
    bit: the surfaces' bits do not depend on the memory plan (scipy, and VkFFT's chunks)."""
    import clrough.plan
    from clrough.simulate import Simulation

    model = Model.from_dimensionless(4.0, 0.46, 20)
    whole = Simulation(model, draws=1, device=device, fft=fft)
    monkeypatch.setattr(clrough.plan, "SLAB_BYTES", 1)  # the smallest slabs: 64 rows
    sliced = Simulation(model, draws=1, device=device, fft=fft)
    assert len(whole.plan.slabs) == 1 and sliced.plan.slab_rows == 64
    a, b = whole.run(seed=2), sliced.run(seed=2)
    assert np.array_equal(a.d0.view(np.uint32), b.d0.view(np.uint32))
    assert np.array_equal(a.contacts, b.contacts)
