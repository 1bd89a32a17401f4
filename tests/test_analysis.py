"""Tests of clrough.analysis: statistics, PSD estimate, fits and spectral moments."""

import json
import math

import numpy as np
import pytest
from scipy import stats

from clrough.analysis import (
    analyze,
    delta_star_law,
    f1,
    f2,
    fit_kl_star,
    fit_tail_exponent,
    moments,
    pooled_pdf,
    psd,
    spectral_moments,
)
from clrough.errors import ParameterError


def synthetic(draws, n, dU, kl, S0, rng, mean=0.0):
    """Gaussian traces whose two-sided PSD is exactly Eq. k-4 (S0, kl) on the DFT grid.

    White noise of unit variance has two-sided density dU; the filter |H|**2 = S2/dU gives
    density S2 at every DFT frequency, without aliasing.
    """
    k = np.fft.rfftfreq(n, dU)
    S2 = S0 * np.where(k < kl, 1.0, (kl / np.maximum(k, kl)) ** 4)
    w = np.fft.rfft(rng.standard_normal((draws, n)), axis=-1)
    return mean + np.fft.irfft(w * np.sqrt(S2 / dU), n, axis=-1), k, S2


# ------------------------------------------------------------------ statistics


def test_moments_per_draw_and_spread():
    rng = np.random.default_rng(0)
    d0 = rng.gamma(4.0, size=(5, 1000)).astype(np.float32)
    m = moments(d0)
    x = d0.astype(float)
    np.testing.assert_allclose(m["per_draw"]["std"], x.std(axis=1), rtol=1e-12)
    np.testing.assert_allclose(m["per_draw"]["skew"], stats.skew(x, axis=1, bias=True), rtol=1e-10)
    assert m["mean"]["value"] == pytest.approx(x.mean(), rel=1e-12)
    assert m["skew"]["spread"] == pytest.approx(np.std(stats.skew(x, axis=1), ddof=1), rel=1e-10)
    assert moments(d0[:1])["std"]["spread"] == 0.0


def test_pooled_pdf():
    rng = np.random.default_rng(1)
    x = rng.standard_normal((4, 25000))
    centres, density, error = pooled_pdf(x, bins=40)
    width = centres[1] - centres[0]
    assert np.sum(density) * width == pytest.approx(1.0, rel=1e-12)
    count = density * x.size * width
    np.testing.assert_allclose(error, np.sqrt(count) / (x.size * width), rtol=1e-12)
    # Poisson errors: the normalised residuals against the true density have unit scatter
    # (chi-square with ~40 dof: sum/40 within 1 +- 4*sqrt(2/40))
    ok = count > 20
    z = (density[ok] - stats.norm.pdf(centres[ok])) / error[ok]
    assert abs(np.mean(z**2) - 1) < 4 * math.sqrt(2 / ok.sum()) + 0.02  # + bin-curvature bias


# ----------------------------------------------------------------------- PSD


def test_white_noise_level():
    rng = np.random.default_rng(2)
    sigma, dU, draws, n = 1.3, 0.1, 20, 4096
    est = psd(sigma * rng.standard_normal((draws, n)), dU, nperseg=1024)
    level = 2 * sigma**2 * dU  # one-sided
    inner = est.S[1:-1] / level
    # 7 segments x 20 draws = 140 averages per bin: relative scatter ~ 1/sqrt(140) = 0.085
    # (a little more with 50% Hann overlap); the mean over 511 bins (neighbours correlated by
    # the Hann window, ~2 bins per independent value) has SE ~0.085/sqrt(255) = 0.0053
    assert abs(inner.mean() - 1) < 4 * 0.0053
    assert 0.07 < inner.std() < 0.11


@pytest.mark.parametrize("n, nperseg", [(3000, None), (4096, 1024), (1001, 333)])
def test_parseval(n, nperseg):
    rng = np.random.default_rng(3)
    d0 = 2.5 + np.cumsum(rng.standard_normal((3, n)), axis=1) * 0.1
    est = psd(d0, 0.05, nperseg)
    assert np.sum(est.S) * est.dk == pytest.approx(est.mean_square, rel=1e-6)
    assert spectral_moments(est.k, est.S)["m0"] == pytest.approx(est.mean_square, rel=1e-12)


def test_plateau_k4_signal_recovered():
    rng = np.random.default_rng(4)
    dU, kl, S0 = 1 / 12, 0.1, 0.02
    d0, k_true, S2 = synthetic(draws=8, n=2**15, dU=dU, kl=kl, S0=S0, rng=rng, mean=3.0)
    est = psd(d0, dU, nperseg=2048)  # dk = 12/2048 ~ 0.0059, kl is 17 bins
    S_true = 2 * S0 * np.where(est.k < kl, 1.0, (kl / np.maximum(est.k, kl)) ** 4)
    # 31 segments x 8 draws = 248 averages: ~0.065 relative scatter per bin; averaged over
    # bands of 32 bins (~16 independent) the SE is ~0.016: each band within 5 SE. The bands
    # skip DC and the 2 bins each side of the kink at kl, which the Hann window smooths.
    ratio = est.S / S_true
    keep = (est.k > 2 * est.dk) & (np.abs(est.k - kl) > 2.5 * est.dk) & (est.k <= 3.0)
    bands = ratio[keep][: keep.sum() // 32 * 32].reshape(-1, 32).mean(axis=1)
    assert np.max(np.abs(bands - 1)) < 5 * 0.016
    alpha = fit_tail_exponent(est.k, est.S, k_min=0.5)
    assert alpha == pytest.approx(4.0, abs=0.2)
    sigma2 = float(np.mean(d0.var(axis=1)))
    kl_fit, level = fit_kl_star(est.k, est.S, sigma2)
    assert kl_fit == pytest.approx(kl, rel=0.03)
    assert level == pytest.approx(0.75 * sigma2 / kl_fit, rel=1e-12)


def test_kl_star_variants():
    rng = np.random.default_rng(5)
    d0, _, _ = synthetic(draws=4, n=2**14, dU=1 / 12, kl=0.1, S0=0.02, rng=rng)
    est = psd(d0, 1 / 12, nperseg=2048)
    # with sigma2 = 1 and mean = 0 the paper's rms-based level equals the variance-based one
    a = fit_kl_star(est.k, est.S, 1.0, variant="variance")
    b = fit_kl_star(est.k, est.S, 1.0, mean=0.0, variant="paper")
    assert a == pytest.approx(b, rel=1e-9)
    with pytest.raises(ParameterError):
        fit_kl_star(est.k, est.S, 1.0, variant="paper")
    with pytest.raises(ParameterError):
        fit_kl_star(est.k, est.S, 1.0, variant="rms")


def test_spectral_moments_closed_form():
    # one-sided S = exp(-k/k0): m0 = k0, m1 = k0^2, m2 = 2 k0^3; lambda0* = 1/(2 sqrt2 k0),
    # delta* = sqrt(1/2). Riemann-sum error ~ dk/(2 k0) = 5e-6 relative.
    k0 = 0.7
    k = np.arange(0, 60 * k0, 1e-5)
    m = spectral_moments(k, np.exp(-k / k0))
    assert (m["m0"], m["m1"], m["m2"]) == pytest.approx((k0, k0**2, 2 * k0**3), rel=2e-5)
    assert m["lambda0_star"] == pytest.approx(1 / (2 * math.sqrt(2) * k0), rel=2e-5)
    assert m["delta_star"] == pytest.approx(math.sqrt(0.5), rel=2e-5)


def test_empirical_laws_hand_values():
    assert f1(0.46, 327) == pytest.approx((5.18e-5 / 0.46**1.54 + 0.0584) * 327**0.0892)
    assert f1(0.46, 327) == pytest.approx(0.0981708, rel=1e-5)  # 0.0585713 * 327**0.0892 (1.676091)
    assert delta_star_law(0.41) == pytest.approx(0.643878, rel=1e-9)
    assert f2(0.41, 44) == pytest.approx(-0.07298 + 1.5 / 44**0.0685, rel=1e-9)


def test_bad_input():
    with pytest.raises(ParameterError):
        psd(np.zeros((2, 4)), 0.1)
    with pytest.raises(ParameterError):
        psd(np.zeros((2, 100)), -1.0)
    with pytest.raises(ParameterError):
        fit_tail_exponent(np.arange(10.0), np.ones(10), k_min=100.0)


def test_analyze_is_json_serialisable():
    rng = np.random.default_rng(6)
    d0, _, _ = synthetic(draws=3, n=4096, dU=1 / 12, kl=0.1, S0=0.02, rng=rng, mean=3.0)
    out = analyze(d0.astype(np.float32), 1 / 12, ks_tilde=1.0, b=0.46, L_tilde=44, delta_z=0.41)
    json.dumps(out)
    assert set(out) == {
        "moments",
        "confidence",
        "pdf",
        "psd",
        "spectral",
        "spectral_options",
        "spectral_sensitivity",
        "laws",
    }
    assert set(out["spectral"]) == {
        "alpha_star",
        "kl_star_variance",
        "kl_star_paper",
        "lambda0_star",
        "delta_star",
    }
    assert out["psd"]["m0"] == pytest.approx(out["psd"]["mean_square"], rel=1e-12)
    assert out["spectral"]["alpha_star"]["spread"] > 0
    assert set(out["laws"]) == {"kl_star_f1", "delta_star", "lambda0_star_f2"}
