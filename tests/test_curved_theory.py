"""The curved slider's predictions (clrough.evt.curved, docs/curved.md "Theory"): their
limits, closed forms, quadrature, and simulation."""

import math

import numpy as np
import pytest
from scipy import integrate, stats
from scipy.special import log_ndtr, ndtr

from clrough.errors import ParameterError
from clrough.evt import (
    LAMBDA2_TILDE,
    CurvedEulerCharacteristic,
    CurvedMaxGaussian,
    EulerCharacteristic,
    MaxGaussian,
    N_from_L,
    SliderForm,
    large_sphere_ec,
    predictions,
)
from clrough.evt.base import Distribution

LAM = LAMBDA2_TILDE


def _phi(u):
    return np.exp(-0.5 * u * u) / math.sqrt(2 * math.pi)


# ------------------------------------------------------------------ limits


def test_flat_form_is_the_flat_prediction():
    # the curved code with zero curvature is the flat EC term by term and the paper's EVT
    L = 16.0
    flat = SliderForm.of("flat", L)
    y = np.linspace(-2, 7, 37)
    ec = CurvedEulerCharacteristic(flat, variant="poisson")
    np.testing.assert_allclose(
        ec.expected_ec(y), EulerCharacteristic(L).expected_ec(y), rtol=1e-12, atol=1e-14
    )
    for mine, ref in (
        (ec, EulerCharacteristic(L)),
        (CurvedMaxGaussian(flat), MaxGaussian(N_from_L(L))),
    ):
        for a, b in zip(mine.stats(), ref.stats()):
            assert a == pytest.approx(b, rel=1e-8, abs=1e-8)


@pytest.mark.slow
def test_large_radius_tends_to_the_flat_prediction():
    # R_tilde -> oo: the sag s = O(L**2/R) vanishes, so each prediction's moments converge to
    # the flat ones, the difference shrinking like 1/R_tilde (checked over two decades)
    L = 12.0
    flat = [
        CurvedEulerCharacteristic(SliderForm.of("flat", L)).mean(),
        CurvedMaxGaussian(SliderForm.of("flat", L)).mean(),
    ]
    gaps = []
    for R in (1e3, 1e5):
        form = SliderForm.of("sphere", L, R)
        gaps.append(
            [
                flat[0] - CurvedEulerCharacteristic(form).mean(),
                flat[1] - CurvedMaxGaussian(form).mean(),
            ]
        )
    gaps = np.array(gaps)
    assert np.all(gaps > 0)  # a curved slider rests lower than the flat one
    np.testing.assert_allclose(gaps[1] * 100, gaps[0], rtol=0.05)
    assert np.all(gaps[1] < 1e-3)


def test_small_radius_is_the_apex_gaussian():
    # R_tilde -> 0: only the apex can touch, d0 is the field there, a standard Gaussian;
    # E chi -> Psi(y) + lambda2 R phi(y) (the gain R |grad Z|**2/2 of a sharp tip)
    form = SliderForm.of("sphere", 8.0, 1e-3)
    y = np.linspace(-3, 5, 17)
    ec = CurvedEulerCharacteristic(form)
    np.testing.assert_allclose(
        ec.expected_ec(y), ndtr(-y) + LAM * 1e-3 * _phi(y), rtol=1e-9, atol=1e-12
    )
    for d in (ec, CurvedMaxGaussian(form)):
        mean, var, skew = d.stats()
        assert abs(mean) < 10 * LAM * 1e-3 and abs(var - 1) < 0.02 and abs(skew) < 0.02


def test_large_sphere_closed_form():
    # a sphere whose square holds its whole footprint: E chi = Psi(y) + lambda2 R phi(y)
    # exactly (docs/curved.md), the edges and corners out of reach
    for R in (0.5, 3.0, 20.0):
        form = SliderForm.of("sphere", 8 * math.sqrt(40 * R), R)
        y = np.linspace(-2, 8, 41)
        got = CurvedEulerCharacteristic(form).expected_ec(y)
        np.testing.assert_allclose(got, large_sphere_ec(y, R), rtol=1e-10, atol=1e-300)


def test_square_larger_than_the_footprint_does_not_matter():
    # once the sag at the edge is out of reach, doubling L_tilde changes nothing (to the
    # quadrature's cut, exp(-98)): L_tilde is then a numerical parameter, as in the simulation
    a, b = (CurvedEulerCharacteristic(SliderForm.of("sphere", L, 2.0)) for L in (24.0, 48.0))
    np.testing.assert_allclose(a.stats(), b.stats(), rtol=1e-10)


def test_effective_N_of_a_large_sphere():
    # the EVT's log P(d0 <= y) = (4/pi) 2 pi R int_0^oo log Phi(y + s) ds: N(y) -> 8 R / y
    R = 40.0
    form = SliderForm.of("sphere", 8 * math.sqrt(40 * R), R)
    evt = CurvedMaxGaussian(form)
    for y in (3.0, 5.0, 8.0):
        exact = 8 * R * integrate.quad(log_ndtr, y, np.inf, epsabs=0, epsrel=1e-12)[0]
        assert evt.effective_N(y)[0] * log_ndtr(y) == pytest.approx(exact, rel=1e-9)
        # 8 R (phi - y Psi)/Psi = (8 R / y)(1 - 2/y**2 + ...): within 3/y**2 of 8 R / y
        assert evt.effective_N(y)[0] == pytest.approx(8 * R / y, rel=3 / y**2)


def test_cylinder_axes_give_the_same_law():
    # isotropic field, square slider: the axis along or across sliding is the same marginal
    y = np.linspace(-1, 6, 15)
    a, b = (
        CurvedEulerCharacteristic(SliderForm.of(k, 10.0, 5.0)) for k in ("cylinder-x", "cylinder-y")
    )
    np.testing.assert_allclose(a.expected_ec(y), b.expected_ec(y), rtol=1e-13)


# ------------------------------------------------------------------ quadrature


def _kac_rice_by_scipy(y, L, k1, k2):
    """E chi of the excursion set of Z - (k1 x1**2 + k2 x2**2)/2 above y on [-L/2, L/2]**2,
    its interior, edge and corner terms integrated by scipy's adaptive quadrature."""
    h, root = L / 2, math.sqrt(LAM)

    def interior(x2, x1):
        u = y + 0.5 * (k1 * x1**2 + k2 * x2**2)
        grad = math.exp(-((k1 * x1) ** 2 + (k2 * x2) ** 2) / (2 * LAM)) / (2 * math.pi * LAM)
        return grad * (LAM**2 * u * _phi(u) + (k1 + k2) * LAM * _phi(u) + k1 * k2 * ndtr(-u))

    total = integrate.dblquad(interior, -h, h, -h, h, epsabs=1e-13, epsrel=1e-11)[0]
    for kt, kn in ((k1, k2), (k2, k1)):

        def edge(t):
            u = y + 0.5 * (kt * t * t + kn * h * h)
            return _phi(kt * t / root) / root * (LAM * _phi(u) + kt * ndtr(-u))

        total += (
            2 * ndtr(-kn * h / root) * integrate.quad(edge, -h, h, epsabs=1e-14, epsrel=1e-12)[0]
        )
    uc = y + 0.5 * (k1 + k2) * h * h
    return total + 4 * ndtr(-k1 * h / root) * ndtr(-k2 * h / root) * ndtr(-uc)


@pytest.mark.parametrize(
    "kind, L, R", [("sphere", 6.0, 4.0), ("sphere", 20.0, 1.5), ("cylinder-x", 8.0, 3.0)]
)
def test_quadrature_against_scipy(kind, L, R):
    # the fixed Gauss-Legendre rule against adaptive quadrature, edges in reach or not
    form = SliderForm.of(kind, L, R)
    ec = CurvedEulerCharacteristic(form)
    for y in (-1.0, 1.5, 4.0):
        want = _kac_rice_by_scipy(y, L, form.k1, form.k2)
        assert ec.expected_ec(y)[0] == pytest.approx(want, rel=1e-9, abs=1e-13)


def test_moments_quadrature_against_adaptive():
    # the Gauss-Legendre panels of the moments against the base class's adaptive quad
    d = CurvedEulerCharacteristic(SliderForm.of("sphere", 10.0, 2.0))
    mine = d._central_moments()
    del d._cm
    ref = Distribution._central_moments(d)
    np.testing.assert_allclose(mine, ref, rtol=1e-8, atol=1e-10)


# ------------------------------------------------------------------ distributions


@pytest.mark.parametrize(
    "make",
    [
        lambda: CurvedEulerCharacteristic(SliderForm.of("sphere", 16.0, 1.0)),
        lambda: CurvedEulerCharacteristic(
            SliderForm.of("cylinder-y", 16.0, 10.0), variant="poisson"
        ),
        lambda: CurvedMaxGaussian(SliderForm.of("sphere", 16.0, 3.0), offset=0.5),
    ],
)
def test_is_a_distribution(make):
    d = make()
    x = np.linspace(d.ppf(1e-9), d.isf(1e-12), 400)
    cdf = d.cdf(x)
    assert np.all(np.diff(cdf) >= 0) and np.all(d.pdf(x) >= 0)
    # the density integrates to the cdf's rise (the atom at y_plus apart)
    rise = integrate.quad(d.pdf, x[0], x[-1], limit=200)[0]
    assert rise == pytest.approx(cdf[-1] - cdf[0], abs=1e-7)
    q = np.array([1e-6, 0.1, 0.5, 0.9])
    np.testing.assert_allclose(d.cdf(d.ppf(q)), q, rtol=1e-8)
    np.testing.assert_allclose(d.sf(d.isf(1e-10)), 1e-10, rtol=1e-6)


@pytest.mark.slow
def test_moments_are_monotone_in_the_radius():
    # a flatter slider offers more of itself: the maximum rises and narrows with R_tilde
    means, stds = [], []
    for R in (1.0, 4.0, 16.0, 64.0):
        d = CurvedEulerCharacteristic(SliderForm.of("sphere", 16.0, R))
        means.append(d.mean())
        stds.append(d.std())
    assert np.all(np.diff(means) > 0) and np.all(np.diff(stds) < 0)


def test_predictions_list_the_curved_theories():
    p = predictions(L_tilde=16.0, delta=0.4, form="sphere", R_tilde=10.0)
    assert {"EVT curved", "EVT+1/2 curved", "EVT curved + EC shift", "EC curved"} <= set(p)
    assert p["EVT+1/2 curved"]["mean"] == pytest.approx(p["EVT curved"]["mean"] + 0.5)
    # the shift is the flat EC's excess over the flat EVT: 0.5-0.6 Rq* (euler_characteristic.md)
    shift = p["EVT curved + EC shift"]["mean"] - p["EVT curved"]["mean"]
    assert shift == pytest.approx(p["Euler characteristic"]["mean"] - p["EVT"]["mean"])
    assert 0.5 < shift < 0.7
    assert p["EC curved"]["mean"] < p["Euler characteristic"]["mean"]
    assert "EC curved" not in predictions(L_tilde=16.0)


@pytest.mark.parametrize(
    "call",
    [
        lambda: SliderForm.of("cube", 10.0, 1.0),
        lambda: SliderForm.of("sphere", 10.0),
        lambda: SliderForm.of("sphere", 10.0, -1.0),
        lambda: SliderForm.of("sphere", 10.0, np.inf),
        lambda: SliderForm.of("sphere", np.nan, 1.0),
        lambda: predictions(N=100.0, form="sphere", R_tilde=1.0),
        lambda: predictions(L_tilde=10.0, R_tilde=1.0),
        lambda: CurvedEulerCharacteristic(SliderForm.of("flat", 5.0), variant="ec"),
    ],
)
def test_bad_input_raises(call):
    with pytest.raises(ParameterError):
        call()


# ------------------------------------------------------------------ against fields


def _curved_maxima(R, n, lam0_px, side, draws, rng):
    """Maxima of Z - r**2/(2 R) (r in lambda0 from each square's centre) over side x side
    squares of periodic Gaussian fields with lambda0 = lam0_px, refined by a parabola."""
    s = 1 / (2 * math.sqrt(2) * lam0_px)
    k = np.fft.fftfreq(n)
    amp = np.exp(-(k[:, None] ** 2 + k[None, :] ** 2) / (4 * s * s))
    amp /= math.sqrt(np.sum(amp**2)) / n
    x = (np.arange(side) - (side - 1) / 2) / lam0_px
    sag = (x[:, None] ** 2 + x[None, :] ** 2) / (2 * R)
    out = []
    for _ in range(draws):
        z = np.fft.ifft2(np.fft.fft2(rng.standard_normal((n, n))) * amp).real
        for i in range(0, n - side + 1, side + 2 * lam0_px):
            for j in range(0, n - side + 1, side + 2 * lam0_px):
                w = z[i : i + side, j : j + side] - sag
                a, b = np.unravel_index(np.argmax(w), w.shape)
                gain = sum(
                    -((hi - lo) ** 2) / (8 * (lo + hi - 2 * w[a, b]))
                    for lo, hi in ((w[a - 1, b], w[a + 1, b]), (w[a, b - 1], w[a, b + 1]))
                )
                out.append(w[a, b] + gain)
    return np.array(out)


@pytest.mark.slow
def test_curved_ec_matches_monte_carlo_of_a_continuous_field():
    # R_tilde = 10 on a 16 lambda0 square (its edges within reach: the boundary terms count)
    rng = np.random.default_rng(22)
    x = _curved_maxima(10.0, n=400, lam0_px=8, side=128, draws=60, rng=rng)
    d = CurvedEulerCharacteristic(SliderForm.of("sphere", 16.0, 10.0))
    # 4 standard errors of the 240 maxima, plus 0.01 for the grid (as the flat check)
    assert abs(x.mean() - d.mean()) < 4 * x.std() / math.sqrt(x.size) + 0.01
    se_std = x.std() / math.sqrt(2 * x.size) * math.sqrt(1 + stats.kurtosis(x) / 2)
    assert abs(x.std() - d.std()) < 4 * se_std


@pytest.mark.slow
@pytest.mark.parametrize("R, stats_", [(10.0, {}), (30.0, {"slider_rq": 0.0})])
def test_simulation_matches_the_curved_ec(device, R, stats_):
    # the simulated sphere (and a smooth tip, in the composite's units) on alpha = 4,
    # b = 0.46, L_tilde = 16 against the EC prediction of the same finite square
    from clrough.analysis import grid_bias
    from clrough.model import Model
    from clrough.simulate import simulate
    from clrough.surface.form import SliderForm as Form

    run = simulate(
        Model.from_dimensionless(4.0, 0.46, 16.0, **stats_),
        draws=40,
        seed=7,
        device=device,
        slider_form=Form("sphere", R),
    )
    d0 = run.d0.astype(float)
    means = d0.mean(axis=1)  # the draws are independent, the positions of one are not
    se = means.std(ddof=1) / math.sqrt(len(means))
    d = CurvedEulerCharacteristic(SliderForm.of("sphere", 16.0, R))
    bias = abs(grid_bias(d0.mean(), run.summary["grid"]["dU"])["mean_bias"])
    # 4 standard errors of the mean, plus the grid maximum's estimated shortfall
    assert abs(d0.mean() - d.mean()) < 4 * se + bias


def test_analyze_lists_the_curved_predictions(device):
    # a curved run's analysis holds the curved theories with their relative differences; a
    # slider unlike its track is predicted in the composite spectrum's lambda0
    from clrough.model import Model
    from clrough.results import analyze_case, theory
    from clrough.simulate import simulate
    from clrough.surface.form import SliderForm as Form

    curved = simulate(
        Model.from_dimensionless(4.0, 0.46, 6.0),
        draws=2,
        seed=3,
        device=device,
        slider_form=Form("cylinder-y", 5.0),
    ).case
    result = analyze_case(curved)
    want = predictions(L_tilde=6.0, form="cylinder-y", R_tilde=5.0)
    for name in ("EVT curved", "EVT+1/2 curved", "EC curved"):
        assert result["theory"][name] == pytest.approx(want[name], rel=1e-12)
        assert name in result["relative_difference"]
    unlike = simulate(
        Model.from_dimensionless(4.0, 0.46, 8.0, slider_alpha=3.0, slider_b=0.2),
        draws=1,
        seed=3,
        device=device,
    ).case
    L_c = math.sqrt(math.pi * unlike.N / 4)
    assert L_c != pytest.approx(8.0, rel=1e-3)  # the composite's lambda0 is not the track's
    assert theory(unlike)["Euler characteristic"] == pytest.approx(
        EulerCharacteristic(L_c).summary(), rel=1e-12
    )


def test_evt_command_prints_the_curved_predictions(capsys):
    from clrough.cli import main

    assert main(["evt", "--L", "12", "--slider-form", "cylinder-x", "--slider-radius", "4"]) == 0
    table = capsys.readouterr().out
    want = predictions(L_tilde=12.0, form="cylinder-x", R_tilde=4.0)["EC curved"]
    assert f"{'EC curved':<22}{want['mean']:>10.4f}" in table
    for bad in (
        ["--slider-form", "sphere"],
        ["--slider-radius", "3"],
        ["--slider-form", "sphere", "--slider-radius", "-1"],
    ):
        assert main(["evt", "--L", "12", *bad]) == 2
        assert len(capsys.readouterr().err.strip().splitlines()) == 1


def test_given_surfaces_are_predicted_with_their_R_tilde():
    # clrough scan records R in the surfaces' unit in params, R_tilde in "measured"
    from clrough.case import Case
    from clrough.results import theory

    summary = {
        "params": {"model": "measured", "slider_form": "sphere", "slider_radius": 0.5},
        "measured": {"L_tilde": 12.0, "R_tilde": 4.0},
        "N": N_from_L(12.0),
        "delta_z": 0.4,
    }
    got = theory(Case(np.zeros((1, 4), np.float32), summary))["EC curved"]
    assert got == pytest.approx(
        predictions(L_tilde=12.0, form="sphere", R_tilde=4.0)["EC curved"], rel=1e-12
    )
