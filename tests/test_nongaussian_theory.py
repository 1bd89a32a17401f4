"""The non-Gaussian theories (clrough.evt: heights, composite, translated): exact limits
(Gaussian heights give MaxGaussian and EulerCharacteristic), the convolution's accuracy
against closed forms, the maximum of N i.i.d. composite heights by Monte Carlo, the
generalised Pareto tail fit, and measured heights turned over."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats
from scipy.integrate import quad

from clrough.errors import ParameterError
from clrough.evt import (
    CompositeHeights,
    EmpiricalHeights,
    EulerCharacteristic,
    MaxComposite,
    MaxGaussian,
    Translated,
    TranslatedEC,
    gaussian,
    johnson,
    nongaussian_predictions,
)
from clrough.evt.composite import resolved
from clrough.measured import outward_heights, prepare
from clrough.case import Case
from clrough.model import Model, WhiteNoise, check_heights
from clrough.results import analyze_run
from clrough.simulate import simulate

HALF = 1 / math.sqrt(2.0)  # each body's rms in units of Rq* = sqrt(2) Rq
LAMBDA2 = math.pi**2 / 2  # the Gaussian fields' gradient variance per lambda0**-2

# The grid's error: Sheppard's correction makes the composite's variance high by
# step**2/4 = 2.5e-7 (step 1e-3); the maximum's moments move by the same order.
GRID_RTOL = 1e-6


@pytest.mark.parametrize("N", [1.0, 10.0, 343.5, 1e4])
def test_gaussian_heights_give_max_gaussian(N):
    """T the identity: the composite of two N(0, 1/2) is N(0, 1), so the non-Gaussian EVT is
    the paper's, with and without the +1/2, to the grid's O(step**2)."""
    c = CompositeHeights(gaussian(HALF), gaussian(HALF))
    for offset in (0.0, 0.5):
        got, want = MaxComposite(c, N, offset).summary(), MaxGaussian(N, offset).summary()
        assert got["mean"] == pytest.approx(want["mean"], rel=GRID_RTOL, abs=GRID_RTOL)
        assert got["std"] == pytest.approx(want["std"], rel=GRID_RTOL)
        # skewness: a ratio of central moments, each O(step**2): 2e-6 absolute
        assert got["skew"] == pytest.approx(want["skew"], abs=2e-6)
    y = MaxGaussian(N).ppf([0.1, 0.5, 0.9])
    assert np.allclose(MaxComposite(c, N).cdf(y), [0.1, 0.5, 0.9], atol=1e-6)


@pytest.mark.parametrize("L", [10.0, 30.0])
def test_gaussian_heights_give_euler_characteristic(L):
    """T the identity: D_y is a half-plane, M1 = phi(y), M2 = y phi(y): E chi and the Poisson
    distribution are EulerCharacteristic's (the boundary quadrature to 1e-8; the moments
    to the grid's step)."""
    g = gaussian(HALF)
    ec, ref = TranslatedEC(g, g, L), EulerCharacteristic(L)
    y = np.array([1.5, 2.5, 3.5, 4.5])
    assert np.allclose(ec.expected_ec(y), ref.expected_ec(y), rtol=1e-8, atol=0)
    got, want = ec.summary(), ref.summary()
    for k in ("mean", "std"):
        assert got[k] == pytest.approx(want[k], rel=GRID_RTOL)
    assert got["skew"] == pytest.approx(want["skew"], abs=2e-6)


def test_translated_ec_on_a_rectangle_with_a_lay():
    """``TranslatedEC.rectangle``: Gaussian heights on a 12 x 6 slider of a lay (gradient
    variances 9 : 1, correlated) give ``EulerCharacteristic.rectangle``'s E chi; an isotropic
    square gives the square's prediction bit for bit; and a lay changes a translated
    field's prediction as the rectangle's L1, L2 say (a non-Gaussian pair)."""
    g = gaussian(HALF)
    lay = np.array([[9.0, 0.6], [0.6, 1.0]]) * LAMBDA2
    y = np.array([1.5, 2.5, 3.5, 4.5])
    got = TranslatedEC.rectangle(g, g, 12.0, 6.0, lay).expected_ec(y)
    want = EulerCharacteristic.rectangle(12.0, 6.0, lay).expected_ec(y)
    assert np.allclose(got, want, rtol=1e-8, atol=0)
    body = johnson(check_heights(-1.0, 5.0).record(), HALF)
    square = TranslatedEC.rectangle(body, body, 10.0, 10.0, LAMBDA2 * np.eye(2))
    assert square.summary() == TranslatedEC(body, body, 10.0).summary()
    laid = TranslatedEC.rectangle(body, body, 12.0, 6.0, lay)
    assert laid.L1 == pytest.approx(12.0 * 3.0 * math.sqrt(LAMBDA2) + 6.0 * math.sqrt(LAMBDA2))
    assert laid.L2 == pytest.approx(72.0 * math.sqrt(9.0 - 0.36) * LAMBDA2)
    assert laid.mean() > TranslatedEC(body, body, math.sqrt(72.0)).mean()  # more maxima


def test_convolution_against_closed_forms():
    """Exp(1) + Exp(1) is Gamma(2); U(0,1) + U(0,1) is triangular (a kinked, bounded density);
    an atom (a mixture) shifts the other's law: the composite's cdf to O(step)."""
    expon = Translated(stats.expon(), 0.0, 1.0)  # mean 0: the composite is Gamma(2) - 0
    c = CompositeHeights(expon, expon)
    y = np.linspace(0.05, 30.0, 50)
    assert np.allclose(c.cdf(y), stats.gamma(2).cdf(y), atol=2e-6)
    # the upper tail relative to itself: the sf summed from the top
    assert np.allclose(c.sf(y), stats.gamma(2).sf(y), rtol=2e-3)
    unif = Translated(stats.uniform(), 0.0, 1.0)
    c = CompositeHeights(unif, unif)
    y = np.linspace(0.0, 2.0, 41)
    assert np.allclose(c.cdf(y), stats.triang(0.5, scale=2).cdf(y), atol=2e-6)
    mean, std, skew, kurt = c.moments()
    assert (mean, std**2, skew, kurt) == pytest.approx((1.0, 1 / 6, 0.0, 2.4), abs=1e-6)


@pytest.mark.parametrize(
    "family, gamma, delta, sign",
    [("SU", 1.0, 1.5, -1.0), ("SB", 0.5, 0.8, -1.0), ("SU", -0.4, 2.0, 1.0)],
)
def test_johnson_record_and_composite_moments(family, gamma, delta, sign):
    """:func:`johnson` is scipy's Johnson law standardised (mean 0, rms ``scale``), and
    the sum of two copies has skewness S/sqrt(2) and kurtosis 3 + (K - 3)/2."""
    dist = {"SU": stats.johnsonsu, "SB": stats.johnsonsb}[family](gamma, delta)
    mean, var, s, k = (float(v) for v in dist.stats("mvsk"))
    record = {
        "family": family,
        "gamma": gamma,
        "delta": delta,
        "sign": sign,
        "y_mean": mean,
        "y_std": math.sqrt(var),
    }
    body = johnson(record, HALF)
    x = np.linspace(-3, 3, 13)
    y = mean + sign * x * math.sqrt(var) / HALF
    want = dist.cdf(y) if sign > 0 else dist.sf(y)
    assert np.allclose(body.cdf(x), want, atol=1e-12)
    z = np.linspace(-8, 8, 33)
    q = body.quantile(z)
    assert np.all(np.diff(q) > 0) and np.allclose(body.cdf(q), stats.norm.cdf(z), atol=1e-12)
    m, sd, skew, kurt = CompositeHeights(body, body).moments()
    # the grid truncates at the 1e-20 quantiles and bins: 1e-4 covers both (SU's tails)
    assert (m, sd, skew, kurt) == pytest.approx(
        (0.0, 1.0, sign * s / math.sqrt(2), 3 + k / 2), abs=2e-3, rel=1e-3
    )


@pytest.mark.parametrize(
    "family, gamma, delta, sign",
    [("SU", 1.0, 1.5, -1.0), ("SB", 0.0, 0.6, 1.0), ("SB", 1.626, 0.349, -1.0)],
)
def test_max_of_iid_composite_heights(family, gamma, delta, sign):
    """The maximum of N = 127 i.i.d. composite heights T(Z1) + T(Z2), 20000 times: its mean
    and std within 4 standard errors of MaxComposite's (se of the mean sd/sqrt(n), of the
    std sd sqrt((kurtosis - 1)/(4 n)) from the sample's kurtosis). The last case (Johnson's
    fit of S = -3, K = 12) is pinned within ~1e-3 Rq* of its bound: the refined grid
    (``resolved``) resolves it."""
    dist = {"SU": stats.johnsonsu, "SB": stats.johnsonsb}[family](gamma, delta)
    mean, var = (float(v) for v in dist.stats("mv"))
    body = Translated(dist, mean, math.sqrt(var), sign, HALF)
    rng = np.random.default_rng(20)
    n, N = 20000, 127
    z = rng.standard_normal((2, n, N))
    top = (body.quantile(z[0]) + body.quantile(z[1])).max(axis=1)
    theory = MaxComposite(resolved(body, body, N), N)
    sd = top.std()
    se_mean, se_std = sd / math.sqrt(n), sd * math.sqrt((stats.kurtosis(top) + 2) / (4 * n))
    assert abs(top.mean() - theory.mean()) < 4 * se_mean
    assert abs(sd - theory.std()) < 4 * se_std


def test_gpd_fit_recovers_a_known_tail():
    """Heights whose upper tail is exactly generalised Pareto (a GPD sample: its exceedances
    of any threshold are GPD of the same shape, scale sigma + c u): the fit's shape within 4
    standard errors ((1 + c)/sqrt(n_u), the maximum-likelihood asymptotics), its scale and
    the modelled quantiles far beyond the sample's own within their error."""
    c, sigma = -0.2, 1.0
    x = stats.genpareto(c, scale=sigma).rvs(200_000, random_state=np.random.default_rng(5))
    fit = EmpiricalHeights.fit(x)
    n_u = 0.05 * x.size
    assert abs(fit.shape - c) < 4 * (1 + c) / math.sqrt(n_u)
    assert fit.scale == pytest.approx(sigma + c * fit.threshold, rel=0.05)
    p = np.array([1e-4, 1e-6])  # 1e-6: 5x beyond the sample
    far = stats.genpareto(c, scale=sigma).isf(p)
    # the quantiles: near the bound 1/|c| = 5 the sf is steep in the shape; the quantiles
    # move by (d x/d c) * se(c) ~ 0.03 at 1e-6: 0.05 is about 2 standard errors
    assert np.allclose(fit.quantile(stats.norm.isf(p)), far, atol=0.05)
    back = EmpiricalHeights.from_record(fit.record())
    assert np.array_equal(back.sf(far), fit.sf(far))
    with pytest.raises(ParameterError, match="heights"):
        EmpiricalHeights.fit(x[:999])
    plateau = EmpiricalHeights.fit(np.minimum(x, np.quantile(x, 0.9)))  # a tied top
    assert plateau.gpd is None and plateau.sf(plateau.q[-1]) == 0.0
    assert plateau.cdf(np.nextafter(plateau.q[-1], 0)) == pytest.approx(0.9, abs=1e-3)
    with pytest.raises(ParameterError, match="heights"):
        EmpiricalHeights.fit(np.append(x, np.nan))


def _heavy_tailed(shape):
    """Measured heights with a normal bulk and a generalised Pareto top 5 % of ``shape``."""
    z = np.linspace(-4.0, stats.norm.isf(0.05), 1001)
    return EmpiricalHeights(HALF * z, 0.05, shape, 0.3, 10**6)


def _max_moments(body, N):
    """Mean, std and skewness of the maximum of N heights of ``body`` by quadrature in z
    (``E[g(M)] = int g(Q(z)) N Phi(z)**(N-1) phi(z) dz``): the reference where the slider
    is flat, so the composite is the track's own law."""

    def moment(k, c):
        def f(z):
            weight = (N - 1) * stats.norm.logcdf(z) + stats.norm.logpdf(z)
            return (float(body.quantile(z)) - c) ** k * N * np.exp(weight)

        cuts = [-8, 0, 3, 6, 10, 20, 30]  # past z = 30 the integrand is below e**-40
        return sum(quad(f, a, b, limit=400, epsabs=1e-14)[0] for a, b in zip(cuts, cuts[1:]))

    mean = moment(1, 0.0)
    var = moment(2, mean)
    return mean, math.sqrt(var), moment(3, mean) / var**1.5


@pytest.mark.parametrize("shape", [0.1, 0.2, 0.3])
def test_heavy_measured_tail_against_quadrature(shape):
    """A heavy upper tail (GPD shape xi > 0, as heights with spikes give) against a flat
    slider: the non-Gaussian EVT's moments are the quadrature's, the std and skewness to
    1e-3 (the part beyond the grid taken by the one big jump: at xi = 0.3 it holds over a
    third of the third moment, the grid alone giving a skewness of 9.9 for 13.5), the mean
    to the grid's step (the flat slider is an atom,
    moved to its bin's centre). The grid no longer widens to the tail's 1e-20 quantile: at
    xi = 0.3 its step would have been ~6 Rq*, against the maximum's std of ~2."""
    N = 300.0
    track, flat = _heavy_tailed(shape), EmpiricalHeights.fit(np.zeros(5000))
    composite = resolved(track, flat, N)
    got, want = MaxComposite(composite, N), _max_moments(track, N)
    assert composite.step < 0.02
    assert got.mean() == pytest.approx(want[0], abs=composite.step)
    assert got.std() == pytest.approx(want[1], rel=1e-3)
    assert got.skew() == pytest.approx(want[2], rel=1e-3)


def test_moments_of_the_maximum_that_do_not_exist_are_not_numbers():
    """The maximum's k-th moment is infinite for k xi >= 1: the skewness for xi >= 1/3, the
    std (and so the skewness) for xi >= 1/2; the mean stays finite below xi = 1."""
    N, flat = 300.0, EmpiricalHeights.fit(np.zeros(5000))
    third = nongaussian_predictions(_heavy_tailed(0.4), flat, N=N)["NG EVT"]
    assert math.isfinite(third["mean"]) and math.isfinite(third["std"])
    assert third["skew"] == math.inf
    second = nongaussian_predictions(_heavy_tailed(0.6), flat, N=N)["NG EVT"]
    assert math.isfinite(second["mean"]) and second["std"] == math.inf
    assert math.isnan(second["skew"])
    assert gaussian().tail_shape == 0.0 and _heavy_tailed(-0.1).tail_shape == 0.0


def test_empirical_gaussian_heights_give_the_gaussian_evt():
    """A large i.i.d. normal sample as measured heights: the non-Gaussian EVT of its
    empirical bulk and fitted tail is the paper's within the sample's error (the mean of the
    maximum of N = 343 moves with the 1 - 1/N quantile: 0.02 Rq* covers it at n = 2e5)."""
    rng = np.random.default_rng(8)
    bodies = [EmpiricalHeights.fit(HALF * rng.standard_normal(200_000)) for _ in range(2)]
    got = nongaussian_predictions(*bodies, N=343.5)
    want = MaxGaussian(343.5).summary()
    assert got["NG EVT"]["mean"] == pytest.approx(want["mean"], abs=0.02)
    assert got["NG EVT"]["std"] == pytest.approx(want["std"], rel=0.05)
    assert got["NG EVT+1/2"]["mean"] == pytest.approx(got["NG EVT"]["mean"] + 0.5, abs=1e-9)
    assert "NG EC" not in got  # the EC prediction needs smooth (translated) marginals


PAIRS = 12


@pytest.fixture(scope="module")
def pairs():
    """``PAIRS`` Gaussian (slider, track) pairs of clrough's generator (alpha 3.2, b 0.46,
    L 8: slider 90 x 90, track twice as long), float64, and their step."""
    model = Model.from_dimensionless(3.2, 0.46, 8, track_factor=2)
    run = simulate(model, draws=PAIRS, seed=4, keep_surfaces=True)
    return [(s.astype(float), t.astype(float)) for s, t in run.surfaces], model.grid.dx


def _ng_evt(track, slider, dx, face, N=100.0, level="plane"):
    prepared = prepare(track, slider, dx=dx, slider_face=face, level_method=level)
    unit = math.hypot(prepared.track.heights.std(), prepared.slider.heights.std())
    record = outward_heights(prepared, unit)
    bodies = [EmpiricalHeights.from_record(record[b]) for b in ("track", "slider")]
    return nongaussian_predictions(*bodies, N=N)["NG EVT"]


def test_turned_slider_changes_the_prediction_only_when_non_gaussian(pairs):
    """Measured heights through ``prepare``: turning a Gaussian slider over mirrors its
    heights, which leaves the non-Gaussian EVT where it was within sampling error (each
    draw's slider has its own upper and lower tail: the paired differences up - down over
    12 draws have mean within 4 standard errors, t with 11 dof beyond 4 has probability 2e-3),
    while a plateau (clipped) slider turned over meets the track plateau to plateau: the EVT
    then puts d0 at the sum of the plateaus (mean levelling keeps them flat) with almost no
    spread (one grid bin), and face down (valleys towards the track) well above it and
    broad."""
    surfaces, dx = pairs
    diff = []
    for s, t in surfaces:
        up, down = _ng_evt(t, s, dx, "up"), _ng_evt(t, s, dx, "down")
        diff.append([up[k] - down[k] for k in ("mean", "std")])
    diff = np.array(diff)
    se = diff.std(axis=0, ddof=1) / math.sqrt(len(diff))
    assert np.all(np.abs(diff.mean(axis=0)) < 4 * se), (diff.mean(axis=0), se)
    assert se[0] < 0.1  # resolving a shift of 0.4 Rq* (the plateaus' below: > 1)
    s, t = (np.minimum(z, 0.5 * z.std()) for z in surfaces[0])
    up, down = (_ng_evt(t, s, dx, face, level="mean") for face in ("up", "down"))
    prepared = prepare(t, s, dx=dx, slider_face="up", level_method="mean")
    unit = math.hypot(prepared.track.heights.std(), prepared.slider.heights.std())
    plateaus = (prepared.track.heights.max() - prepared.slider.heights.min()) / unit
    assert up["mean"] == pytest.approx(plateaus, abs=2e-3)
    assert up["std"] < 2e-3 and down["std"] > 5 * up["std"]
    assert down["mean"] > up["mean"] + 1.0


def _gaussian_fields(rng, n, corr, count):
    """``count`` unit-variance Gaussian fields on an ``n x n`` periodic grid of Gaussian
    covariance (length ``corr`` grid steps), and their gradient variance per component."""
    k = np.fft.fftfreq(n)
    kx, ky = np.meshgrid(k, k)
    H = np.exp(-(kx**2 + ky**2) * (math.pi * corr) ** 2)
    lambda2 = float(((2 * math.pi * kx) ** 2 * H**2).sum() / (H**2).sum())
    w = rng.standard_normal((count, n, n))
    return np.fft.ifft2(np.fft.fft2(w) * H).real * n / math.sqrt((H**2).sum()), lambda2


def _euler_characteristic(above: np.ndarray) -> int:
    """Euler characteristic of a sampled excursion set: the lattice's vertices above, minus
    its edges, plus its squares with all corners above (Adler 1981, Worsley 1995)."""
    edges = (above[:, 1:] & above[:, :-1]).sum() + (above[1:] & above[:-1]).sum()
    squares = (above[1:, 1:] & above[1:, :-1] & above[:-1, 1:] & above[:-1, :-1]).sum()
    return int(above.sum() - edges + squares)


@pytest.mark.parametrize(
    "family, gamma, delta, sign", [("SU", 1.0, 1.5, -1.0), ("SB", 0.5, 0.8, 1.0)]
)
def test_gkf_expected_euler_characteristic_by_monte_carlo(family, gamma, delta, sign):
    """E chi of the excursion sets of d = Q(g1) + Q(g2) (two independent smooth Gaussian
    fields, 16 windows of 384 x 384 points, correlation length 6 points) against the
    formula's, curvature term included: within 4 standard errors of the 16 windows' mean
    (the lattice's own bias, O(1/corr**2), is below one here)."""
    dist = {"SU": stats.johnsonsu, "SB": stats.johnsonsb}[family](gamma, delta)
    mean, var = (float(v) for v in dist.stats("mv"))
    body = Translated(dist, mean, math.sqrt(var), sign, HALF)
    rng = np.random.default_rng(3)
    n, m, count = 512, 384, 16
    (g1, lambda2), (g2, _) = (_gaussian_fields(rng, n, 6.0, count) for _ in range(2))
    d = body.quantile(g1[:, :m, :m]) + body.quantile(g2[:, :m, :m])
    levels = np.array([0.5, 1.0, 1.5, 2.0, 2.5])
    chi = np.array([[_euler_characteristic(x > y) for y in levels] for x in d])
    L = m - 1.0  # the window's side, in grid steps
    ec = TranslatedEC(body, body, L, lambda2).expected_ec(levels)
    se = chi.std(axis=0, ddof=1) / math.sqrt(count)
    assert np.all(np.abs(chi.mean(axis=0) - ec) < 4 * se), (chi.mean(axis=0), ec, se)


@pytest.mark.parametrize("skewness, kurtosis", [(-2.0, 9.0), (1.0, 4.0)])
def test_white_noise_d0_follows_the_nongaussian_evt(skewness, kurtosis, device, tmp_path):
    """i.i.d. translated heights (``WhiteNoise`` with a Johnson marginal: track T(g), slider
    seen from the track -T(-g)): each position's d0 is exactly the maximum of N = Ls**2
    i.i.d. composite heights, so ``analyze``'s ``NG EVT`` must hold within sampling error,
    end to end (the slider's sign included: without the turn, T(g1) - T(g2), the composite
    would be symmetric and its maximum 2.4 Rq* higher at S = -2). 48 draws of 257 positions;
    standard errors by the delete-one-draw jackknife of the pooled mean and std (positions
    within a draw share heights); 4 of them. (Johnson SB cases, both signs of S: with an SU
    heavy tail one slider height sets d0 for a whole draw, and 48 draws would not give a
    reliable standard error.)"""
    model = WhiteNoise(16, track_factor=17, marginal=check_heights(skewness, kurtosis))
    simulate(model, draws=48, seed=9, device=device).write(tmp_path / "run")
    result = analyze_run(tmp_path / "run")
    d0 = Case.read(tmp_path / "run").d0
    theory = result["theory"]["NG EVT"]
    for k, stat in (("mean", np.mean), ("std", np.std)):
        values = np.array([stat(np.delete(d0, i, axis=0)) for i in range(len(d0))])
        se = math.sqrt((len(d0) - 1) * values.var())
        assert abs(stat(d0) - theory[k]) < 4 * se, (k, stat(d0), theory[k], se)


@pytest.mark.slow
@pytest.mark.parametrize("skewness, kurtosis", [(-2.0, 9.0), (1.0, 4.0)])
def test_simulated_fields_follow_the_translated_ec(skewness, kurtosis, device, tmp_path):
    """``simulate`` at L_tilde = 10 (alpha 3.2, b 0.46; 24 draws of 481 positions) against
    ``analyze``'s ``NG EC``: mean and std within 4 jackknife standard errors (delete one
    draw) plus the heuristic's own error, 1 % of the mean and 5 % of the std (its error for
    Gaussian heights: 3.214 against 3.241 +- 0.021 at L_tilde = 10, docs/nongaussian.md).
    The N-point EVT without the offset is far below (> 5 %): the continuous field's excess
    is there for non-Gaussian heights too, but it is not the paper's +1/2."""
    model = Model.from_dimensionless(3.2, 0.46, 10, skewness=skewness, kurtosis=kurtosis)
    simulate(model, draws=24, seed=21, device=device).write(tmp_path / "run")
    theory = analyze_run(tmp_path / "run")["theory"]
    d0 = Case.read(tmp_path / "run").d0
    for k, stat, model_error in (("mean", np.mean, 0.01), ("std", np.std, 0.05)):
        values = np.array([stat(np.delete(d0, i, axis=0)) for i in range(len(d0))])
        se = math.sqrt((len(d0) - 1) * values.var())
        tolerance = 4 * se + model_error * theory["NG EC"][k]
        assert abs(stat(d0) - theory["NG EC"][k]) < tolerance, (k, stat(d0), theory["NG EC"])
    assert theory["NG EVT"]["mean"] < 0.95 * d0.mean()


def test_measured_johnson_models_recover_the_translation(device):
    """``scan``'s Johnson models of measured heights, on a translated pair of ``simulate``
    (S = -1, K = 5, L_tilde 16, track 4 sliders long; ``--slider-face down``: simulate's
    slider is already seen from the track; d0 in the model's Rq*): each body's sample
    skewness within 0.35 of -1, the Gaussian fields' gradient covariance recovered from the
    measured composite's (the translation's own E[T'**2] divided out) within 5 % of the
    model's (pi**2/2) I per lambda0**2, and the EC of the models on the slider's rectangle
    within 5 % of the true translation's. One surface's moments are a sample of a few
    hundred correlated patches: over seeds 6, 7, 8 the skewness spreads by 0.23 and the
    models' EC mean by 3 %, the covariance by 1 %."""
    from clrough.evt import LAMBDA2_TILDE
    from clrough.measured import scan_measured
    from clrough.results import johnson_models, nongaussian_theory

    model = Model.from_dimensionless(3.2, 0.46, 16, track_factor=4, skewness=-1.0, kurtosis=5.0)
    ((s, t),) = simulate(model, draws=1, seed=6, device=device, keep_surfaces=True).surfaces
    unit = math.sqrt(2.0) * model.Rq
    run = scan_measured(
        t.astype(float),
        s.astype(float),
        dx=model.grid.dx,
        unit="um",
        slider_face="down",
        level_method="none",
        rq_star=unit,
        device=device,
    )
    m = run.summary["measured"]
    bodies = [EmpiricalHeights.from_record(m["heights"][b]) for b in ("track", "slider")]
    assert all(abs(b.moments["skewness"] + 1.0) < 0.35 for b in bodies)
    _, _, slope_variance = johnson_models(bodies)
    gaussian_fields = np.asarray(m["gradient_covariance"]) / unit**2 / slope_variance
    assert np.allclose(gaussian_fields * model.lambda0**2 / LAMBDA2_TILDE, np.eye(2), atol=0.05)
    truth = johnson(model.marginal.record(), HALF)
    want = TranslatedEC(truth, truth, 16.0).mean()
    got = nongaussian_theory(run.case)["NG EC (Johnson fit)"]["mean"]
    assert got == pytest.approx(want, rel=0.05)


def test_evt_command_prints_the_nongaussian_predictions(capsys):
    """``clrough evt --skewness --kurtosis``: the non-Gaussian rows of two bodies of that
    Johnson translation, each of rms Rq*/sqrt(2) (what ``analyze`` lists for a ``simulate``
    run of those heights), after the Gaussian ones; (0, 3) adds none; heights outside the
    family are refused in one line naming them."""
    from clrough.cli import main
    from clrough.evt import N_from_L

    assert main(["evt", "--L", "10", "--skewness", "-1", "--kurtosis", "5"]) == 0
    table = capsys.readouterr().out
    body = johnson(check_heights(-1.0, 5.0).record(), HALF)
    want = nongaussian_predictions(body, body, N=float(N_from_L(10.0)), L_tilde=10.0)
    for name in ("NG EVT", "NG EVT+1/2", "NG EC"):
        assert f"{name:<22}{want[name]['mean']:>10.4f}{want[name]['std']:>10.4f}" in table
    assert "EVT+1/2 " in table and "Euler characteristic" in table
    assert main(["evt", "--L", "10", "--skewness", "0", "--kurtosis", "3"]) == 0
    assert "NG " not in capsys.readouterr().out
    assert main(["evt", "--L", "10", "--skewness", "-3", "--kurtosis", "10"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "skewness, kurtosis" in err[0]


def test_what_the_theories_cannot_resolve_is_not_a_number(caplog):
    """At the edge of Johnson's family (S = -3, K = 10.23: K_min is 10.228) the heights are
    nearly two-valued: the maximum of N is pinned within a few grid steps of the composite's
    top, so the non-Gaussian EVT keeps its mean (that top) and gives NaN for the std and
    skewness (they were -4e16), and E chi has no decreasing tail, so the EC is NaN; each
    with a warning. N past 1e10 (the composite's tail stops at P ~ 1e-14) is refused."""
    body = johnson(check_heights(-3.0, 10.23).record(), HALF)
    with caplog.at_level("WARNING"):
        got = nongaussian_predictions(body, body, N=127.3, L_tilde=10.0)
    evt = got["NG EVT"]
    assert 0.4 < evt["mean"] < 0.5 and math.isnan(evt["std"]) and math.isnan(evt["skew"])
    assert all(math.isnan(v) for v in got["NG EC"].values())
    assert "pinned" in caplog.text and "undefined" in caplog.text
    wide = johnson(check_heights(1.0, 5.0).record(), HALF)
    with pytest.raises(ParameterError, match="N"):
        nongaussian_predictions(wide, wide, N=1.3e12)


def test_a_mean_that_does_not_exist_is_infinite():
    """xi >= 1: the maximum's mean is infinite (its std and skewness then undefined), not a
    grid of NaN steps."""
    got = nongaussian_predictions(_heavy_tailed(1.1), EmpiricalHeights.fit(np.zeros(5000)), N=300.0)
    assert got["NG EVT"]["mean"] == math.inf and math.isnan(got["NG EVT"]["std"])
