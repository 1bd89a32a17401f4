"""The scales of given surfaces (issue 23 part 2): one estimator (heights and slopes), the
periodogram's as alternatives and their spread; the high-pass at 1/Lx; the Euler
characteristic of an anisotropic pair from its 2-D gradient covariance; a slider that is a
copy of (part of) the track refused."""

from __future__ import annotations

import math

import numpy as np
import pytest

from clrough.case import Case
from clrough.cli import main
from clrough.errors import ParameterError
from clrough.evt import (
    EmpiricalHeights,
    EulerCharacteristic,
    nongaussian_predictions,
    scale_predictions,
)
from clrough.measured import COPY_CORRELATION, prepare, scan_measured
from clrough.model import Model
from clrough.results import analyze_case
from clrough.simulate import simulate
from clrough.topography import (
    Topography,
    gradient_moments,
    high_pass,
    window_correlation,
    window_correlation_at,
)

# --- the estimator: heights and forward differences -----------------------------------------


def test_gradient_moments_of_a_plane_wave():
    """``A cos(2 pi (kx x + ky y))`` on whole periods: rms ``A/sqrt 2``; a forward difference
    of step h has mean square ``2 A**2 sin(pi k h)**2`` (k the wavenumber along it), so
    ``Gxx = 2 A**2 sin(pi kx dx)**2/dx**2``, ``Gyy`` alike, and the diagonals give ``Gxy =
    A**2 (sin(pi (a + b))**2 - sin(pi (b - a))**2)/(2 dx dy)``, ``a = kx dx, b = ky dy``.
    np.diff leaves out the pair across the period's end: each difference's square is at
    most twice their mean, so the means are within 2/(n - 1) relative (n = 256: 0.8 %)."""
    n, dx, dy, A = 256, 0.3, 0.2, 1.7
    kx, ky = 5 / (n * dx), 3 / (n * dy)
    y, x = np.meshgrid(np.arange(n) * dy, np.arange(n) * dx, indexing="ij")
    m = gradient_moments(Topography(A * np.cos(2 * np.pi * (kx * x + ky * y)), dx, dy))
    a, b = kx * dx, ky * dy
    G = m["gradient_covariance"]
    tol = 2 / (n - 1)
    assert m["Rq"] == pytest.approx(A / math.sqrt(2), rel=1e-12)  # whole periods: exact
    assert G[0][0] == pytest.approx(2 * A**2 * math.sin(math.pi * a) ** 2 / dx**2, rel=tol)
    assert G[1][1] == pytest.approx(2 * A**2 * math.sin(math.pi * b) ** 2 / dy**2, rel=tol)
    gxy = (
        A**2 * (math.sin(math.pi * (a + b)) ** 2 - math.sin(math.pi * (b - a)) ** 2) / (2 * dx * dy)
    )
    assert G[0][1] == G[1][0] == pytest.approx(gxy, rel=2 * tol)
    # and they are the continuous field's to the forward difference's sinc**2 (kx dx = 1/51)
    assert G[0][0] == pytest.approx((2 * np.pi * kx * A) ** 2 / 2, rel=tol + 2e-3)
    assert m["lambda0"] == pytest.approx(math.pi * m["Rq"] / m["Rdq"], rel=1e-15)


def test_gradient_scales_match_the_model():
    """Generated draws (alpha 3.2, b 0.46, L_tilde 16, 12 points per lambda0): Rq and lambda0
    from the heights and slopes match the model's. Tolerance: the forward difference's sinc**2
    lowers M2, raising lambda0 by at most (pi ks dx)**2/6 = 1.0 % here, plus the sampling
    error of 3 sliders of ~330 patches each (~2 % on lambda0, 1.5 % on Rq): 5 %."""
    model = Model.from_dimensionless(3.2, 0.46, 16)
    run = simulate(model, draws=3, seed=4, keep_surfaces=True)
    dx = model.grid.dx
    found = [gradient_moments(Topography(s.astype(float), dx, dx)) for s, _ in run.surfaces]
    bias = (math.pi * model.psd.ks * dx) ** 2 / 6
    assert bias < 0.011
    for key, expected in (("Rq", model.psd.Rq), ("lambda0", model.psd.lambda0)):
        value = np.mean([m[key] for m in found])
        assert abs(value / expected - 1) < 0.05, (key, value, expected)


@pytest.fixture(scope="module")
def gauss_run():
    """One generated Gaussian pair (L_tilde 8, a track 11 sliders long) scanned with the
    defaults, and its analysis."""
    model = Model.from_dimensionless(3.2, 0.46, 8, track_factor=11)
    run = simulate(model, draws=1, seed=3, keep_surfaces=True)
    s, t = (z.astype(float) for z in run.surfaces[0])
    measured = scan_measured(t, s, dx=model.grid.dx, unit="um")
    return measured, analyze_case(measured.case), (t, s, model.grid.dx)


def test_scales_record_the_estimator_its_alternatives_and_their_spread(gauss_run):
    run, _, (t, s, dx) = gauss_run
    m = run.summary["measured"]
    scales = m["scales"]
    assert scales["estimator"] == "gradient"
    none = scales["alternatives"]["periodogram, none window"]
    # Parseval: without a window the periodogram's M0 is the heights' mean square exactly
    assert none["Rq_star"] == pytest.approx(m["Rq_star"], rel=1e-12)
    assert m["Rq_star"] == math.hypot(m["track"]["Rq"], m["slider"]["Rq"])
    rdq = math.hypot(m["track"]["Rdq"], m["slider"]["Rdq"])
    assert m["lambda0"] == pytest.approx(math.pi * m["Rq_star"] / rdq, rel=1e-12)
    assert m["N"] == pytest.approx(4 / math.pi * m["L_tilde"] ** 2, rel=1e-12)
    assert run.case.dU * m["lambda0"] == pytest.approx(dx, rel=1e-12)
    for key, spread in scales["systematic"].items():
        values = [m[key], *(a[key] for a in scales["alternatives"].values())]
        assert spread["low"] == min(values) and spread["high"] == max(values)
        assert spread["relative"] == pytest.approx(
            max(abs(v / m[key] - 1) for v in values), rel=1e-12
        )
    assert scales["systematic"]["Rq_star"]["relative"] > 0  # the Hann window's M0 differs


def test_analyze_reports_the_systematic_error_of_the_predictions(gauss_run, tmp_path, capsys):
    run, result, _ = gauss_run
    errors = result["scale_systematic"]
    m = run.summary["measured"]
    # the estimator's row: every theory analyze lists, the Gaussian and the non-Gaussian
    assert errors["predictions"]["gradient"] == result["theory"]
    assert {"NG EVT", "NG EVT+1/2"} <= set(result["theory"]) > set(scale_predictions(m))
    hann = m["scales"]["alternatives"]["periodogram, hann window"]
    factor = hann["Rq_star"] / m["Rq_star"]
    alt = errors["predictions"]["periodogram, hann window"]
    assert alt["EVT+1/2"]["mean"] == pytest.approx(
        scale_predictions(hann)["EVT+1/2"]["mean"] * factor
    )
    # the non-Gaussian ones: the same measured heights (in the estimator's Rq*), the
    # alternative's N
    bodies = [EmpiricalHeights.from_record(m["heights"][b]) for b in ("track", "slider")]
    assert alt["NG EVT"] == nongaussian_predictions(*bodies, N=hann["N"])["NG EVT"]
    assert hann["N"] != m["N"] and alt["NG EVT"] != result["theory"]["NG EVT"]
    for theory, row in errors["spread"].items():
        for k, spread in row.items():
            values = [p[theory][k] for p in errors["predictions"].values()]
            assert spread["low"] <= result["theory"][theory][k] <= spread["high"]
            assert spread["systematic"] == max(abs(v - result["theory"][theory][k]) for v in values)
    run.write(tmp_path / "run")
    assert main(["analyze", str(tmp_path / "run")]) == 0
    out = capsys.readouterr().out
    assert "systematic error of the predictions over the scale estimators" in out
    assert "EVT+1/2: mean +-" in out


def test_a_given_rq_star_puts_every_theory_in_d0s_unit(gauss_run):
    """``rq_star``: d0 is in that unit, and so is every prediction (the Gaussian ones,
    their spread over the estimators and the non-Gaussian ones): twice the measured Rq*
    halves d0 and each prediction's mean and std, and leaves every relative difference."""
    run, result, (t, s, dx) = gauss_run
    given = scan_measured(t, s, dx=dx, unit="um", rq_star=2 * run.summary["measured"]["Rq_star"])
    assert np.allclose(given.d0, run.d0 / 2, rtol=1e-6)  # float32 of d0 / rq_star
    halved = analyze_case(given.case)
    assert set(halved["theory"]) == set(result["theory"])
    # the Gaussian rows scale exactly; the non-Gaussian ones are computed on a grid of step
    # 1e-3 in d0's unit, whose O(step**2) error moves them by ~1e-5
    for name, row in result["theory"].items():
        rel = 1e-4 if name.startswith("NG") else 1e-9
        assert halved["theory"][name]["mean"] == pytest.approx(row["mean"] / 2, rel=rel)
        assert halved["theory"][name]["std"] == pytest.approx(row["std"] / 2, rel=rel)
        assert halved["theory"][name]["skew"] == pytest.approx(row["skew"], rel=rel)
        for k, v in result["relative_difference"][name].items():
            assert halved["relative_difference"][name][k] == pytest.approx(v, abs=1e-4)
    spread = halved["scale_systematic"]["spread"]["EVT+1/2"]["mean"]
    assert spread["systematic"] == pytest.approx(
        result["scale_systematic"]["spread"]["EVT+1/2"]["mean"]["systematic"] / 2, rel=1e-9
    )


# --- the high-pass at 1/Lx -------------------------------------------------------------------


def _dct_mode(shape, m, n):
    """The DCT-II mode (m along x, n along y) on a grid of ``shape``."""
    ny, nx = shape
    y, x = np.meshgrid(np.arange(ny) + 0.5, np.arange(nx) + 0.5, indexing="ij")
    return np.cos(np.pi * m * x / nx) * np.cos(np.pi * n * y / ny)


def test_high_pass_keeps_exactly_the_modes_above_the_cut():
    """A sum of DCT-II modes: those with |k| >= k_cut are kept, the others removed, to
    rounding (1e-12 of heights of order 1)."""
    shape, dx = (40, 300), 0.5
    k_cut = 1.0 / 20.0  # 1/Lx for a slider 40 points long
    modes = [
        (0, 0, 2.0),
        (3, 0, 1.5),
        (5, 1, 0.7),
        (2, 2, 0.4),
        (30, 0, 1.0),
        (40, 3, 0.3),
        (7, 9, 0.8),
        (100, 20, 0.2),
    ]
    kept = np.zeros(shape)
    total = np.zeros(shape)
    for m, n, a in modes:
        mode = a * _dct_mode(shape, m, n)
        total += mode
        if math.hypot(m / (2 * shape[1] * dx), n / (2 * shape[0] * dx)) >= k_cut:
            kept += mode
    assert 0 < np.abs(kept).max() < np.abs(total).max()
    out = high_pass(Topography(total, dx, dx), k_cut).heights
    assert np.abs(out - kept).max() < 1e-12


def test_high_pass_track_removes_the_tracks_long_waves_from_d0(device):
    """A track of roughness above 1/Lx plus a long wave (wavelength 4 Lx, 5 times its rms):
    off (the default), d0 rides the wave; with ``high_pass_track`` it is the d0 of the
    roughness alone (both surfaces high-passed first, so the filter keeps them: float32
    rounding of the scanned heights, 1e-6)."""
    rng = np.random.default_rng(7)
    ny, ns, nt, dx = 32, 32, 640, 1.0
    k_cut = 1.0 / (ns * dx)
    smooth = np.exp(
        -(np.fft.fftfreq(nt)[None, :] ** 2) / 0.02 - np.fft.fftfreq(ny)[:, None] ** 2 / 0.02
    )
    rough = [
        high_pass(
            Topography(
                np.fft.ifft2(np.fft.fft2(rng.standard_normal((ny, n))) * smooth[:, :n]).real, dx, dx
            ),
            k_cut,
        ).heights
        for n in (nt, ns)
    ]
    wave = 5 * rough[0].std() * math.sqrt(2) * _dct_mode((ny, nt), 2 * nt // (4 * ns), 0)
    track, slider = rough[0] + wave, rough[1]
    options = {"dx": dx, "level_method": "none", "device": device, "slider_face": "down"}
    on = scan_measured(track, slider, high_pass_track=True, rq_star=1.0, **options)
    reference = scan_measured(rough[0], slider, rq_star=1.0, **options)
    off = scan_measured(track, slider, rq_star=1.0, **options)
    assert np.allclose(on.d0, reference.d0, rtol=1e-6, atol=1e-6)
    assert off.d0.std() > 3 * reference.d0.std()
    assert on.summary["params"]["high_pass_track"]["k_cut"] == pytest.approx(k_cut)
    assert off.summary["params"]["high_pass_track"] is None


# --- the Euler characteristic of an anisotropic field ---------------------------------------


def test_rectangle_ec_is_the_square_one_when_isotropic():
    L, lam2 = 11.0, 2.3
    a = EulerCharacteristic.rectangle(L, L, [[lam2, 0.0], [0.0, lam2]])
    b = EulerCharacteristic(L, lambda2=lam2)
    assert (a.A, a.B) == pytest.approx((b.A, b.B), rel=1e-14)
    assert a.stats("mvs") == pytest.approx(b.stats("mvs"), rel=1e-10)


@pytest.mark.parametrize("gamma", [2.0, 10.0])
def test_rectangle_ec_of_a_stretched_field_is_the_isotropic_one_shrunk(gamma):
    """An isotropic field of gradient variance lam per component stretched by gamma along x
    has Lambda = diag(lam/gamma**2, lam); over Lx x Ly it is the isotropic field over
    (Lx/gamma) x Ly: the same E chi. The isotropic form (trace/2 for det**0.5) overstates B by
    (1 + gamma**2)/(2 gamma) (5.05 at gamma = 10)."""
    lam, Lx, Ly = 1.3, 40.0, 9.0
    a = EulerCharacteristic.rectangle(Lx, Ly, [[lam / gamma**2, 0.0], [0.0, lam]])
    b = EulerCharacteristic.rectangle(Lx / gamma, Ly, [[lam, 0.0], [0.0, lam]])
    assert (a.A, a.B) == pytest.approx((b.A, b.B), rel=1e-14)
    trace_half = (lam / gamma**2 + lam) / 2
    assert Lx * Ly * trace_half / (2 * np.pi) ** 1.5 / a.B == pytest.approx(
        (1 + gamma**2) / (2 * gamma), rel=1e-14
    )


@pytest.mark.parametrize(
    "bad",
    [
        [[1.0, 2.0], [2.0, 1.0]],
        [[1.0, 0.1], [0.2, 1.0]],
        [[-1.0, 0.0], [0.0, 1.0]],
        [[np.nan, 0], [0, 1]],
        [1.0, 1.0],
    ],
)
def test_rectangle_ec_refuses_a_matrix_that_is_no_covariance(bad):
    with pytest.raises(ParameterError, match="gradient_covariance"):
        EulerCharacteristic.rectangle(5.0, 5.0, bad)


def _parabolic_gain(sq, a, b):
    """Rise from the grid maximum to the vertex of a parabola through 3 points, per axis."""
    gain = 0.0
    for lo, hi in (
        (sq[a - 1, b], sq[a + 1, b]) if 0 < a < sq.shape[0] - 1 else (None, None),
        (sq[a, b - 1], sq[a, b + 1]) if 0 < b < sq.shape[1] - 1 else (None, None),
    ):
        if lo is not None:
            gain -= (hi - lo) ** 2 / (8 * (lo + hi - 2 * sq[a, b]))
    return gain


def _anisotropic_field(shape, sx, sy, rng):
    """A periodic unit-variance Gaussian field of PSD exp(-kx**2/2sx**2 - ky**2/2sy**2)
    (cycles per point): its gradient covariance is diag((2 pi sx)**2, (2 pi sy)**2)."""
    ny, nx = shape
    ky, kx = np.meshgrid(np.fft.fftfreq(ny), np.fft.fftfreq(nx), indexing="ij")
    amp = np.exp(-(kx**2) / (4 * sx * sx) - ky**2 / (4 * sy * sy))
    amp /= math.sqrt(np.sum(amp**2) / (nx * ny))
    return np.fft.ifft2(np.fft.fft2(rng.standard_normal(shape)) * amp).real


def test_anisotropic_ec_matches_monte_carlo_and_the_isotropic_form_does_not():
    """Maxima over 128 x 128 squares of a field with a lay (correlation 3 times longer along
    x: gamma = 3), 8 points per lambda0 across it (parabolic refinement, as
    tests/test_evt.py): the rectangle's E chi with the field's Lambda predicts their mean
    within 4 standard errors plus 0.01 (the grid, as there); the isotropic form (B times
    (1 + 9)/6) overshoots by more than 0.1 (it predicts about 0.15 more)."""
    rng = np.random.default_rng(23)
    n, side, gamma = 512, 128, 3.0
    sy = 1 / (2 * math.sqrt(2) * 8)  # lambda0 = 8 points across the lay
    sx = sy / gamma
    lam = np.diag([(2 * np.pi * sx) ** 2, (2 * np.pi * sy) ** 2])
    maxima = []
    for _ in range(100):
        z = _anisotropic_field((n, n), sx, sy, rng)
        for i in range(0, n - side + 1, side + 16):
            for j in range(0, n - side + 1, side + 3 * 16):
                sq = z[i : i + side, j : j + side]
                a, b = np.unravel_index(np.argmax(sq), sq.shape)
                maxima.append(sq[a, b] + _parabolic_gain(sq, a, b))
    x = np.array(maxima)
    ec = EulerCharacteristic.rectangle(side, side, lam)
    iso = EulerCharacteristic.rectangle(side, side, np.eye(2) * np.trace(lam) / 2)
    se = x.std() / math.sqrt(x.size)
    assert abs(x.mean() - ec.mean()) < 4 * se + 0.01, (x.mean(), ec.mean(), se)
    assert iso.mean() - x.mean() > 0.1, (iso.mean(), x.mean())


def test_measured_anisotropic_pair_gets_the_rectangle_ec(device):
    """A pair with a lay (gamma = 3) scanned: its measured gradient covariance has
    Gxx/Gyy = 1/gamma**2 within the sampling error of a few hundred patches and the forward
    differences' sinc**2 (10 % at these 8 and 24 points per lambda0), and analyze's Euler
    characteristic is the rectangle's from it, below the isotropic form's."""
    rng = np.random.default_rng(5)
    gamma, sy = 3.0, 1 / (2 * math.sqrt(2) * 8)
    t = _anisotropic_field((64, 1024), sy / gamma, sy, rng)
    s = _anisotropic_field((64, 192), sy / gamma, sy, rng)
    run = scan_measured(t, s, dx=1.0, device=device)
    m = run.summary["measured"]
    G = np.array(m["gradient_covariance"])
    assert G[0, 0] / G[1, 1] == pytest.approx(1 / gamma**2, rel=0.1)
    assert abs(G[0, 1]) < 0.1 * math.sqrt(G[0, 0] * G[1, 1])
    result = analyze_case(run.case)
    ec = EulerCharacteristic.rectangle(m["Lx"], m["Ly"], G / m["Rq_star"] ** 2)
    assert result["theory"]["Euler characteristic"]["mean"] == pytest.approx(ec.mean())
    iso = EulerCharacteristic(m["L_tilde"])  # the isotropic form of the same scales
    assert iso.mean() - ec.mean() > 0.1


# --- a slider that is a copy of (part of) the track -----------------------------------------


@pytest.mark.parametrize("slider_shape", [(20, 15), (12, 15)])
def test_window_correlation_is_its_brute_force_reference(slider_shape):
    rng = np.random.default_rng(1)
    track = rng.standard_normal((20, 60)).cumsum(axis=1)
    slider = rng.standard_normal(slider_shape)
    slider[:, 3:] += track[20 - slider_shape[0] :, 30 : 27 + slider_shape[1]]  # a bit alike
    r, (y0, x0) = window_correlation(track, slider)
    ny, nx = slider.shape
    brute = np.array(
        [
            [window_correlation_at(track, slider, i, j) for j in range(track.shape[1] - nx + 1)]
            for i in range(track.shape[0] - ny + 1)
        ]
    )
    assert r == brute.max() and (y0, x0) == np.unravel_index(np.argmax(brute), brute.shape)


@pytest.fixture(scope="module")
def pair():
    model = Model.from_dimensionless(3.2, 0.46, 8)
    run = simulate(model, draws=1, seed=3, keep_surfaces=True)
    s, t = (z.astype(float) for z in run.surfaces[0])
    return t, s, model.grid.dx


def test_a_slider_copied_from_the_track_is_refused(pair):
    """A crop of the track as its own array (check_distinct sees two surfaces), as given,
    in float32, or levelled again (a plane and an offset added): refused, any face."""
    t, s, dx = pair
    crop = t[:, 100:190].copy()
    ny, nx = crop.shape
    y, x = np.mgrid[0:ny, 0:nx]
    for copy in (crop, crop.astype(np.float32), crop + 3.0 + 0.01 * x - 0.02 * y):
        for face in ("up", "down"):
            with pytest.raises(
                ParameterError,
                match=r"slider.*not a copy of the track's: "
                r"its heights match the track's points 100:190,0:90",
            ):
                prepare(t, copy, dx=dx, slider_face=face)
    r, _ = window_correlation(t, s)  # the scan's own, independent, slider
    assert r < 0.9 < COPY_CORRELATION
    prepare(t, s, dx=dx)


def test_a_copied_slider_file_exits_2_and_writes_nothing(pair, tmp_path, capsys):
    t, _, dx = pair
    np.save(tmp_path / "t.npy", t)
    np.save(tmp_path / "crop.npy", t[:, 200:290].astype(np.float32))
    out = tmp_path / "out"
    assert (
        main(
            [
                "scan",
                "--track",
                str(tmp_path / "t.npy"),
                "--slider",
                str(tmp_path / "crop.npy"),
                "--dx",
                repr(dx),
                "--out",
                str(out),
            ]
        )
        == 2
    )
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "invalid slider=" in err and "copy" in err, err
    assert not out.exists()


def test_high_pass_track_on_the_command_line(pair, tmp_path):
    """``--high-pass-track`` reaches the scan: the summary records the cut 1/Lx."""
    t, s, dx = pair
    np.save(tmp_path / "t.npy", t)
    np.save(tmp_path / "s.npy", s)
    for flag, out in (([], tmp_path / "off"), (["--high-pass-track"], tmp_path / "on")):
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
                    *flag,
                    "--out",
                    str(out),
                ]
            )
            == 0
        )
    on = Case.read(tmp_path / "on").summary["params"]["high_pass_track"]
    assert on["k_cut"] == pytest.approx(1 / (s.shape[1] * dx), rel=1e-12)
    assert Case.read(tmp_path / "off").summary["params"]["high_pass_track"] is None


@pytest.mark.parametrize("options", [{}, {"direction": "y"}, {"level_method": "quadratic"}])
def test_the_default_unit_of_d0_is_still_the_heights_rms(pair, device, options):
    """The estimator changes lambda0, N and the theories, not d0.npy: its unit is still the
    rms of the levelled heights as scanned, ``hypot(Rq_track, Rq_slider)``, so the default
    scan is d0 over that, bit for bit (a given ``rq_star`` of that value gives the same
    array). Checked against main's code over 6 seeds x 4 option sets when this changed."""
    t, s, dx = pair
    tt, ss = (t.T, s.T) if options.get("direction") == "y" else (t, s)
    prepared = prepare(tt, ss, dx=dx, **options)
    rq = math.hypot(
        *(float(np.sqrt(np.mean(v.heights**2))) for v in (prepared.track, prepared.slider))
    )
    run = scan_measured(tt, ss, dx=dx, device=device, **options)
    assert run.summary["measured"]["Rq_star"] == rq
    given = scan_measured(tt, ss, dx=dx, device=device, rq_star=rq, **options)
    assert np.array_equal(run.d0, given.d0)
