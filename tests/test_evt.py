"""Tests of clrough.evt: Gaussian maxima, Gumbel, Preumont, Euler characteristic."""

import math

import mpmath as mp
import numpy as np
import pytest
from scipy import stats
from scipy.optimize import brentq

from clrough.errors import ParameterError
from clrough.evt import (
    GUMBEL_SKEWNESS,
    TILT_GAP,
    TILT_STD,
    EulerCharacteristic,
    MaxGaussian,
    N_from_L,
    OrderStatistic,
    format_table,
    gumbel_limit,
    gumbel_normalisation,
    poisson_tilt_sample,
    preumont,
    predictions,
    tilt_prediction,
)


def _bootstrap_se(x, statistic, rng, n_boot=200):
    """Standard error of ``statistic(x)`` by bootstrap (seeded)."""
    idx = rng.integers(0, x.size, size=(n_boot, x.size))
    return np.std([statistic(x[i]) for i in idx], ddof=1)


# ---------------------------------------------------------------- MaxGaussian


def test_N1_is_standard_normal():
    d = MaxGaussian(1)
    y = np.linspace(-6, 6, 25)
    np.testing.assert_allclose(d.pdf(y), stats.norm.pdf(y), rtol=1e-13)
    np.testing.assert_allclose(d.cdf(y), stats.norm.cdf(y), rtol=1e-13)
    np.testing.assert_allclose(d.sf(y), stats.norm.sf(y), rtol=1e-12)
    # quadrature accuracy is ~1e-10 (module docstring)
    assert abs(d.mean()) < 1e-10 and abs(d.std() - 1) < 1e-10 and abs(d.skew()) < 1e-9


def test_N2_closed_forms():
    # max of two standard normals: mean 1/sqrt(pi), variance 1 - 1/pi
    d = MaxGaussian(2)
    assert d.mean() == pytest.approx(1 / math.sqrt(math.pi), rel=1e-10)
    assert d.var() == pytest.approx(1 - 1 / math.pi, rel=1e-10)


def test_offset_shifts_everything():
    d, s = MaxGaussian(100), MaxGaussian(100, offset=0.5)
    assert s.mean() == pytest.approx(d.mean() + 0.5, abs=1e-12)
    assert s.std() == pytest.approx(d.std(), rel=1e-12)
    assert s.cdf(3.5) == pytest.approx(d.cdf(3.0), rel=1e-14)
    assert s.ppf(0.3) == pytest.approx(d.ppf(0.3) + 0.5, rel=1e-14)


@pytest.mark.parametrize("N, samples", [(10, 40000), (1000, 8000), (10000, 1500)])
def test_moments_match_monte_carlo(N, samples):
    rng = np.random.default_rng(12345 + N)
    x = rng.standard_normal((samples, N)).max(axis=1)
    d = MaxGaussian(N)
    # tolerance: 5 standard errors (mean: std/sqrt(n); std, skew: bootstrap)
    assert abs(x.mean() - d.mean()) < 5 * x.std() / math.sqrt(samples)
    assert abs(x.std() - d.std()) < 5 * _bootstrap_se(x, np.std, rng)
    assert abs(stats.skew(x) - d.skew()) < 5 * _bootstrap_se(x, stats.skew, rng)


def test_exact_sampling_at_large_N():
    d = MaxGaussian(1e9)
    x = d.rvs(size=100000, random_state=7)
    n = x.size
    # 5 standard errors; skewness SE by bootstrap
    assert abs(x.mean() - d.mean()) < 5 * d.std() / math.sqrt(n)
    assert abs(x.std() - d.std()) < 5 * d.std() * math.sqrt(2.0 / n)  # generous: kurtosis ~5
    se_skew = _bootstrap_se(x[:20000], stats.skew, np.random.default_rng(1)) / math.sqrt(5)
    assert abs(stats.skew(x) - d.skew()) < 5 * se_skew


def test_log_space_against_mpmath_at_1e12():
    mp.mp.dps = 40
    N = mp.mpf(10) ** 12
    d = MaxGaussian(1e12)

    def pdf(y):
        return N * mp.npdf(y) * mp.ncdf(y) ** (N - 1)

    for y in (6.0, 6.8, 7.1, 7.6, 9.0):
        assert d.cdf(y) == pytest.approx(float(mp.ncdf(y) ** N), rel=1e-11)
        assert d.pdf(y) == pytest.approx(float(pdf(y)), rel=1e-11)
        assert d.sf(y) == pytest.approx(float(1 - mp.ncdf(y) ** N), rel=1e-10)
    mean = mp.quad(lambda y: y * pdf(y), [5, 6.5, 7.0, 7.2, 7.6, 8.5, 12])
    assert d.mean() == pytest.approx(float(mean), rel=1e-10)


@pytest.mark.parametrize("N", [1, 3.5, 1e3, 1e12])
def test_quantiles_invert_cdf(N):
    d = MaxGaussian(N)
    q = np.array([1e-200, 1e-12, 1e-3, 0.1, 0.5, 0.9, 0.999])
    np.testing.assert_allclose(d.cdf(d.ppf(q)), q, rtol=1e-9)
    p = np.array([1e-300, 1e-15, 1e-6, 0.3])
    np.testing.assert_allclose(d.sf(d.isf(p)), p, rtol=1e-9)


def test_gumbel_limit():
    assert GUMBEL_SKEWNESS == pytest.approx(1.1395470994, rel=1e-9)
    assert float(gumbel_limit(1e6).stats(moments="s")) == pytest.approx(GUMBEL_SKEWNESS, 1e-9)
    # slow convergence: the distance to the Gumbel cdf shrinks with N but stays visible
    dist = []
    for N in (1e3, 1e12):
        d, g = MaxGaussian(N), gumbel_limit(N)
        y = d.ppf(np.linspace(0.01, 0.99, 99))
        dist.append(np.max(np.abs(d.cdf(y) - g.cdf(y))))
    assert dist[1] < dist[0] < 0.05
    assert MaxGaussian(1e3).skew() < MaxGaussian(1e12).skew() < GUMBEL_SKEWNESS


def test_preumont_hand_computed():
    # delta = 0.3 < 0.5: kappa_u = 1.5 (1 - e^-0.54) = 0.625878, kappa_alpha = 2.1
    ku, ka = 1.5 * (1 - math.exp(-0.54)), 2.1
    s = math.sqrt(2 * math.log(ka * 1000))
    mean, std = preumont(1000, 0.3)
    assert mean == pytest.approx(math.sqrt(2 * math.log(ku * 1000)) + 0.5772156649 / s, 1e-9)
    assert std == pytest.approx(math.pi / math.sqrt(6) / s, 1e-12)
    assert (mean, std) == pytest.approx((3.736207, 0.3278969), rel=1e-6)  # by hand
    # delta >= 0.5: constants 0.94 and 4.05; the two pieces do not join at 0.5
    assert preumont(1000, 0.7)[1] == pytest.approx(
        math.pi / math.sqrt(6) / math.sqrt(2 * math.log(4050)), 1e-12
    )
    assert preumont(1000, 0.5)[0] != pytest.approx(preumont(1000, 0.4999999)[0], rel=1e-3)


@pytest.mark.parametrize(
    "call",
    [
        lambda: MaxGaussian(0.5),
        lambda: MaxGaussian(float("nan")),
        lambda: preumont(100, -0.1),
        lambda: preumont(100, 1.1),
        lambda: preumont(0.9, 0.4),
        lambda: gumbel_limit(1),
        lambda: N_from_L(-1.0),
        lambda: EulerCharacteristic(0.0),
        lambda: EulerCharacteristic(10, variant="x"),
    ],
)
def test_bad_input_raises(call):
    with pytest.raises(ParameterError):
        call()


# ---------------------------------------------------------- Euler characteristic


@pytest.mark.parametrize("variant", ["poisson", "ec"])
@pytest.mark.parametrize("L_tilde", [5.0, 44.0, 327.0])
def test_ec_is_a_distribution(variant, L_tilde):
    d = EulerCharacteristic(L_tilde, variant=variant)
    y = np.linspace(d.y1 - 1, d.isf(1e-14), 2001)
    F = d.cdf(y)
    assert np.all(np.diff(F) >= 0) and F.min() >= 0 and F.max() <= 1
    assert F[0] == 0 and F[-1] == pytest.approx(1, abs=1e-13)
    # the density is minus the derivative of sf (central differences, error O(h**2); sf, not
    # cdf, so that the upper tail does not cancel against 1)
    h, yi = 1e-5, d.ppf(np.linspace(0.01, 0.99, 50))
    np.testing.assert_allclose((d.sf(yi - h) - d.sf(yi + h)) / (2 * h), d.pdf(yi), rtol=1e-6)
    q = np.array([1e-6, 0.2, 0.5, 0.8, 1 - 1e-9])
    q = q[q > d._atom[1]]  # quantiles inside the point mass at y_+ (poisson) return y_+
    np.testing.assert_allclose(d.cdf(d.ppf(q)), q, rtol=1e-9)


def test_ec_tail_is_the_expected_euler_characteristic():
    for variant in ("poisson", "ec"):
        d = EulerCharacteristic(44.0, variant=variant)
        y = np.array([5.0, 6.0, 8.0, 12.0, 30.0])
        ec = d.expected_ec(y)
        # poisson: 1 - exp(-x) = x (1 - x/2 + ...), so the relative gap is below x/2
        np.testing.assert_allclose(d.sf(y) / ec, 1.0, rtol=max(ec) / 2 + 1e-13)


def test_ec_terms_against_the_kinematic_formula():
    # E chi = Psi(y) + L1 sqrt(lam2) e/(2 pi) + L2 lam2 y e/(2 pi)^1.5, square L1 = 2L, L2 = L**2
    L, lam2 = 7.0, 3.3
    d = EulerCharacteristic(L, lambda2=lam2)
    y = 2.5
    e = math.exp(-y * y / 2)
    expected = (
        0.5 * math.erfc(y / math.sqrt(2))
        + 2 * L * math.sqrt(lam2) * e / (2 * math.pi)
        + L * L * lam2 * y * e / (2 * math.pi) ** 1.5
    )
    assert d.expected_ec(y) == pytest.approx(expected, rel=1e-14)


def test_gradient_variance_factor():
    # Var(dz/dx)/Var(z) of an isotropic field with radial PSD S(k) (cycles/length), summed on
    # a 2-D k grid, equals (2 pi)^2 M2 / (2 M0) with M_i = 2 pi int k^(i+1) S dk
    s = 0.05
    k = np.fft.fftfreq(1024)
    kx, ky = np.meshgrid(k, k, indexing="ij")
    S = np.exp(-(kx**2 + ky**2) / (2 * s * s))
    ratio = np.sum((2 * np.pi * kx) ** 2 * S) / np.sum(S)
    M0, M2 = 2 * np.pi * s**2, 2 * np.pi * 2 * s**4  # closed forms of the radial integrals
    assert ratio == pytest.approx((2 * np.pi) ** 2 * M2 / (2 * M0), rel=1e-10)
    # and with lambda0 = sqrt(M0/M2)/2 = 1 this is pi^2/2
    lam0 = 0.5 * math.sqrt(M0 / M2)
    assert ratio * lam0**2 == pytest.approx(math.pi**2 / 2, rel=1e-10)


def test_ec_depends_on_L_tilde_only():
    M0, M2, L = 2.7e-12, 3.1e-4, 0.013  # arbitrary units
    lam0 = 0.5 * math.sqrt(M0 / M2)
    a, b = EulerCharacteristic.from_moments(M0, M2, L), EulerCharacteristic(L / lam0)
    assert a.stats("mvs") == pytest.approx(b.stats("mvs"), rel=1e-9)


def test_ec_large_slider_asymptotics():
    # For large B, F = exp(-E chi) ~ exp(-B y exp(-y^2/2)): a Gumbel with location u,
    # B u exp(-u^2/2) = 1, and scale a = 1/(u - 1/u); corrections are O(1/u^3) on the mean
    # and O(1/u^2) relative on the std.
    for L_tilde in (1e4, 1e6):
        d = EulerCharacteristic(L_tilde)
        u = brentq(lambda y: math.log(d.B * y) - y * y / 2, 1, 100)
        a = 1 / (u - 1 / u)
        assert abs(d.mean() - (u + np.euler_gamma * a)) < 2 / u**3
        assert d.std() == pytest.approx(math.pi / math.sqrt(6) * a, rel=2 / u**2)
        assert 1.0 < d.mean() / math.sqrt(2 * math.log(d.B)) < 1.0 + 1 / u


def _max_of_gaussian_field(n, lam0_px, side, draws, rng):
    """Maxima over side x side squares of a periodic Gaussian field with lambda0 = lam0_px."""
    s = 1 / (2 * math.sqrt(2) * lam0_px)  # radial PSD exp(-k^2/2s^2): lambda0 = 1/(2 sqrt2 s)
    k = np.fft.fftfreq(n)
    amp = np.exp(-(k[:, None] ** 2 + k[None, :] ** 2) / (4 * s * s))
    amp /= math.sqrt(np.sum(amp**2)) / n  # unit variance
    step, out = side + 2 * int(lam0_px), []
    for _ in range(draws):
        z = np.fft.ifft2(np.fft.fft2(rng.standard_normal((n, n))) * amp).real
        for i in range(0, n - side + 1, step):
            for j in range(0, n - side + 1, step):
                sq = z[i : i + side, j : j + side]
                a, b = np.unravel_index(np.argmax(sq), sq.shape)
                out.append(sq[a, b] + _parabolic_gain(sq, a, b))
    return np.array(out)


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


@pytest.mark.slow
def test_ec_poisson_matches_monte_carlo_of_a_continuous_field():
    rng = np.random.default_rng(2024)
    x = _max_of_gaussian_field(n=512, lam0_px=8, side=128, draws=150, rng=rng)
    d = EulerCharacteristic(128 / 8)
    # tolerances: 4 standard errors, plus 0.01 on the mean for the grid (lambda0 = 8 px;
    # the parabolic refinement leaves a bias well below the ~0.02 drop of the raw grid max)
    assert abs(x.mean() - d.mean()) < 4 * x.std() / math.sqrt(x.size) + 0.01
    assert abs(x.std() - d.std()) < 4 * _bootstrap_se(x, np.std, rng)
    assert abs(stats.skew(x) - d.skew()) < 4 * _bootstrap_se(x, stats.skew, rng)
    # the clipped 1 - E chi variant is refuted by the same data (its bulk is too narrow)
    assert abs(x.std() - EulerCharacteristic(16.0, variant="ec").std()) > 0.05


# ------------------------------------------------------------------ predictions


def test_predictions_and_table():
    p = predictions(L_tilde=44.0, delta=0.41)
    assert set(p) == {
        "EVT",
        "EVT+1/2",
        "Gumbel",
        "Preumont",
        "Euler characteristic",
        "EC (1 - E chi)",
    }
    assert p["EVT+1/2"]["mean"] == pytest.approx(p["EVT"]["mean"] + 0.5, abs=1e-12)
    assert p["Preumont"]["skew"] == GUMBEL_SKEWNESS
    assert set(predictions(N=100)) == {"EVT", "EVT+1/2", "Gumbel"}
    sim = {"mean": 4.0, "std": 0.3, "skew": 0.8}
    text = format_table(p, sim)
    assert "Euler characteristic" in text and "simulation" in text
    evt_row = next(line for line in text.splitlines() if line.startswith("EVT "))
    assert f"{100 * (p['EVT']['mean'] - 4.0) / 4.0:+.2f}" in evt_row
    assert N_from_L(44.0) == pytest.approx(4 / math.pi * 44.0**2)
    # a number wider than its column stays apart from its neighbour
    wide = format_table({"X": {"mean": 1e6, "std": 2e5, "skew": 0.1}}, sim)
    row = wide.splitlines()[-1].split()
    assert row[1:4] == ["1000000.0000", "200000.0000", "0.1000"] and len(row) == 7


@pytest.mark.parametrize("N", [3.0, 100.0, 1e6])
def test_first_order_statistic_is_the_maximum(N):
    first, top = OrderStatistic(N, 1), MaxGaussian(N)
    y = np.linspace(-1, 6, 15)
    assert np.allclose(first.cdf(y), top.cdf(y), rtol=1e-12, atol=1e-300)
    assert np.allclose(first.pdf(y), top.pdf(y), rtol=1e-10, atol=1e-300)
    assert first.mean() == pytest.approx(top.mean(), rel=1e-10)


@pytest.mark.parametrize("k", [2, 3, 5])
def test_order_statistics_match_monte_carlo(k):
    """Mean and std of the k-th largest of N = 2000 Gaussians within 4 standard errors of
    10000 samples (the Poisson limit's own error is below 1e-3 here)."""
    N, n = 2000, 10000
    x = np.partition(np.random.default_rng(k).standard_normal((n, N)), N - k, axis=1)[:, N - k]
    theory = OrderStatistic(N, k)
    assert abs(x.mean() - theory.mean()) < 4 * x.std() / np.sqrt(n) + 1e-3
    assert abs(x.std() - theory.std()) < 4 * x.std() / np.sqrt(2 * n) + 1e-3
    q = np.array([0.1, 0.5, 0.9])
    assert np.allclose(theory.cdf(theory.ppf(q)), q) and np.allclose(theory.sf(theory.isf(q)), q)


@pytest.mark.parametrize("k", [0, 2.5, 11])
def test_order_statistic_rank_is_checked(k):
    with pytest.raises(ParameterError) as err:
        OrderStatistic(10, k)
    assert err.value.name == "k"


@pytest.mark.slow
def test_tilt_constants_are_the_poisson_limit():
    """TILT_GAP and TILT_STD recomputed from 3000 fresh draws of the Poisson limit agree
    within 4 standard errors (the constants' own errors, 0.003, are smaller)."""
    highest, rest = poisson_tilt_sample(3000, random_state=7)
    gap = highest - rest
    assert abs(gap.mean() - TILT_GAP) < 4 * gap.std() / np.sqrt(gap.size)
    assert abs(rest.std() - TILT_STD) < 4 * rest.std() / np.sqrt(2 * rest.size)
    assert (gap >= 0).all()  # the rest height is never above the highest point


def test_tilt_prediction_scale():
    """The gap below the maximum is TILT_GAP times the top spacing, which tends to the
    Gumbel scale a_N (slowly: within 3 % at N = 1e12)."""
    for N in (1e3, 1e6):
        p, top = tilt_prediction(N), MaxGaussian(N)
        spacing = OrderStatistic(N, 1).mean() - OrderStatistic(N, 2).mean()
        assert top.mean() - p["mean"] == pytest.approx(TILT_GAP * spacing)
        assert p["std"] == pytest.approx(TILT_STD * spacing)
    a_N, _ = gumbel_normalisation(1e12)
    spacing = OrderStatistic(1e12, 1).mean() - OrderStatistic(1e12, 2).mean()
    assert spacing / a_N == pytest.approx(1.0, rel=0.03)
