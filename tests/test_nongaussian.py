"""Non-Gaussian heights (issue 23 part 3): Johnson's fit, the device translation against its
numpy twin, the identity at (0, 3), slab invariance, the CLI and its refusals."""

import csv
import json
import math

import numpy as np
import pytest
from scipy import integrate

from clrough.campaign import parse_campaign, sweep, task_seed
from clrough.cli import main
from clrough.errors import ParameterError
from clrough.model import Model, WhiteNoise, check_heights
from clrough.model.johnson import KURTOSIS_MAX, Johnson, _sb_moments, _su_moments, sb_kurtosis_min
from clrough.scan import scan_reference
from clrough.simulate import simulate
from clrough.results import store_case
from clrough.store import cases
from clrough.surface import SLIDER, TRACK, make_source

SMALL = ["--alpha", "4", "--b", "0.46", "--L", "8", "--draws", "2", "--quiet"]

# the fitted domain, on a grid: every admitted (S, K) of |S| <= 3, K <= 12, and each S's
# smallest kurtosis plus 1e-3
GRID = [
    (s, k)
    for s in np.linspace(-3, 3, 9)
    for k in [*np.linspace(1.2, KURTOSIS_MAX, 19), sb_kurtosis_min(s) + 1e-3]
    if k > sb_kurtosis_min(s) and (s, k) != (0, 3)
]


def test_fit_reproduces_the_moments_over_the_domain():
    families = set()
    for s, k in GRID:
        fit = check_heights(float(s), float(k))
        families.add(fit.family)
        _, _, skew, kurt = fit.y_moments
        # the roots are solved to 1e-12; the moments' rounding is ~1e-13 relative
        assert fit.sign * skew == pytest.approx(s, abs=1e-8)
        assert kurt == pytest.approx(k, rel=1e-8)
    assert families == {"SU", "SB"}


QUAD_ROUNDOFF = "ignore::scipy.integrate.IntegrationWarning"  # quad's roundoff note at 1e-12


@pytest.mark.filterwarnings(QUAD_ROUNDOFF)
@pytest.mark.parametrize("s, k", [(0.5, 4.0), (-1.0, 6.0), (0.0, 9.0), (-2.0, 12.0)])
def test_su_closed_forms_match_a_quadrature(s, k):
    fit = Johnson.fit(s, k)
    assert fit.family == "SU"

    def moment(p, mean=0.0):
        def f(z):
            return (np.sinh((z - fit.gamma) / fit.delta) - mean) ** p * np.exp(-z * z / 2)

        return integrate.quad(f, -40, 40, limit=400, epsabs=0, epsrel=1e-12)[0] / math.sqrt(
            2 * math.pi
        )

    mean, std, skew, kurt = _su_moments(math.exp(fit.delta**-2), fit.gamma / fit.delta)
    assert moment(1) == pytest.approx(mean, rel=1e-8, abs=1e-12)
    assert math.sqrt(moment(2, mean)) == pytest.approx(std, rel=1e-8)
    assert moment(3, mean) / std**3 == pytest.approx(skew, rel=1e-7, abs=1e-10)
    assert moment(4, mean) / std**4 == pytest.approx(kurt, rel=1e-7)


@pytest.mark.filterwarnings(QUAD_ROUNDOFF)
@pytest.mark.parametrize(
    "gamma, delta", [(0.0, 0.06), (0.3, 0.5), (2.0, 1.0), (40.0, 2.0), (0.1, 30.0)]
)
def test_sb_quadrature_matches_scipy_quad(gamma, delta):
    for form in ("tanh", "logistic"):
        mean, std, skew, kurt = _sb_moments(gamma, delta, form)
        shift = 0.5 if form == "tanh" else 0.0

        def moment(p, centre):
            def f(z):
                y = 1 / (1 + np.exp(-(z - gamma) / delta)) - shift
                return (y - centre) ** p * np.exp(-z * z / 2)

            return integrate.quad(f, -12, 12, points=[gamma], limit=400, epsabs=0, epsrel=1e-12)[
                0
            ] / math.sqrt(2 * math.pi)

        # tanh (near the normal) and logistic (far from it) each keep their own digits
        if form == "tanh" and gamma < delta or form == "logistic" and gamma > delta:
            assert moment(1, 0.0) == pytest.approx(mean, rel=1e-9, abs=1e-14)
            assert math.sqrt(moment(2, mean)) == pytest.approx(std, rel=1e-8)
            assert moment(3, mean) / std**3 == pytest.approx(skew, rel=1e-6, abs=1e-9)
            assert moment(4, mean) / std**4 == pytest.approx(kurt, rel=1e-7)


@pytest.mark.parametrize("s, k", [(-2.0, 8.0), (0.0, 2.0), (1.0, 3.0), (0.0, 1.5), (-1.5, 4.0)])
def test_cdf_pdf_and_transform_agree(s, k):
    fit = check_heights(s, k)
    z = np.linspace(-6, 6, 2001)
    x = fit.transform(z)
    assert np.all(np.diff(x) > 0)  # T is increasing: the heights' order is the Gaussian's
    assert fit.cdf(x) == pytest.approx(
        0.5 * (1 + np.vectorize(math.erf)(z / math.sqrt(2))), abs=1e-9
    )
    mass = integrate.quad(fit.pdf, x[0], x[-1], limit=400, points=[0.0])[0]
    assert mass == pytest.approx(fit.cdf(x[-1]) - fit.cdf(x[0]), rel=1e-6)
    # mean 0, rms 1 exactly (quadrature of T over the normal)
    weight = np.exp(-z * z / 2) / math.sqrt(2 * math.pi) * (z[1] - z[0])
    assert weight @ x == pytest.approx(0, abs=1e-6)
    assert weight @ x**2 == pytest.approx(1, rel=1e-5)


@pytest.mark.parametrize(
    "s, k",
    [
        (float("nan"), 3.0),
        (0.0, float("inf")),
        (0.0, 1.0),
        (-3.0, 10.0),
        (3.5, 14.0),
        (0.0, 12.5),
        (2.0, 5.0),
        (True, 3),
        (-2.0, 5.12),
        ("1", 4.0),
    ],
)
def test_heights_outside_the_family_are_refused(s, k):
    with pytest.raises(ParameterError, match=r"invalid skewness, kurtosis"):
        check_heights(s, k)


def test_gaussian_heights_make_no_transform_and_todays_d0(device):
    assert check_heights(0.0, 3.0) is None and check_heights(0, 3) is None
    model = Model.from_dimensionless(4.0, 0.46, 8)
    same = Model.from_dimensionless(4.0, 0.46, 8, skewness=0.0, kurtosis=3.0)
    assert same == model and same.marginal is None
    assert make_source(device, same).translation is None
    assert same.params(1, 0) == model.params(1, 0)  # no new keys: old store keys hold
    assert np.array_equal(
        simulate(same, draws=2, seed=4, device=device).d0,
        simulate(model, draws=2, seed=4, device=device).d0,
    )


@pytest.mark.parametrize("s, k", [(-2.0, 8.0), (0.0, 1.8), (0.8, 3.2), (0.5, 1.5), (0.0, 6.0)])
def test_device_translation_matches_numpy(device, s, k):
    gauss = Model.from_dimensionless(4.0, 0.46, 8)
    model = Model.from_dimensionless(4.0, 0.46, 8, skewness=s, kurtosis=k)
    forms = model.marginal.form
    plain, translated = make_source(device, gauss), make_source(device, model)
    for surface, outward in ((TRACK, 1.0), (SLIDER, -1.0)):
        shape = model.grid.slider_shape
        g = plain.heights(shape, 3, 1, surface).get().astype(float)
        h = translated.heights(shape, 3, 1, surface).get()
        # -T(-g) of the slider, T(g) of the track (Rq = 1); float32 sinh/tanh/exp are within
        # 4 ulp (OpenCL 1.2 s. 7.4) and the float32 coefficients add ~3 ulp of the range
        want = outward * model.marginal.transform(outward * g)
        assert np.abs(h - want).max() <= 32 * np.finfo(np.float32).eps * np.abs(want).max(), forms


def test_slabs_give_the_whole_surfaces_bits(device):
    model = Model.from_dimensionless(4.0, 0.46, 8, skewness=-1.5, kurtosis=6.0)
    source = make_source(device, model)
    shape = model.grid.track_shape
    whole = source.heights(shape, 2, 0, TRACK).get()
    stream = source.stream(shape, 2, 0, TRACK)
    cuts = [0, 7, 8, 40, shape[0]]
    parts = [stream.rows(a, b).get() for a, b in zip(cuts, cuts[1:])]
    assert np.array_equal(np.concatenate(parts), whole)


def test_white_noise_heights_translate_too(device):
    model = WhiteNoise(64, marginal=check_heights(-1.0, 5.0))
    assert model.params(1, 0)["skewness"] == -1.0
    heights = make_source(device, model).track(0, 0).get().astype(float)
    # 64 x 324 iid heights: sampling se of the skewness ~ sqrt(6/n) * 3 (kurtosis 5) < 0.03
    assert heights.mean() == pytest.approx(0, abs=0.02)
    z = (heights - heights.mean()) / heights.std()
    assert (z**3).mean() == pytest.approx(-1.0, abs=0.15)


def test_cli_non_gaussian_run_records_and_recomputes_d0(tmp_path):
    out = tmp_path / "run"
    assert (
        main(
            [
                "simulate",
                *SMALL,
                "--skewness",
                "-2",
                "--kurtosis",
                "8",
                "--out",
                str(out),
                "--save-surfaces",
            ]
        )
        == 0
    )
    summary = json.loads((out / "summary.json").read_text())
    assert summary["params"]["skewness"] == -2.0 and summary["params"]["kurtosis"] == 8.0
    assert summary["heights"]["family"] == "SB" and summary["heights"]["sign"] == -1.0
    d0 = np.load(out / "d0.npy")
    rq_star = np.float32(np.sqrt(2.0))
    for draw in range(2):
        track, slider = (np.load(out / f"{name}_{draw:04d}.npy") for name in ("track", "slider"))
        assert np.array_equal(scan_reference(track, slider) / rq_star, d0[draw])
    gauss, plain = tmp_path / "gauss", tmp_path / "plain"
    assert (
        main(["simulate", *SMALL, "--skewness", "0", "--kurtosis", "3", "--out", str(gauss)]) == 0
    )
    assert main(["simulate", *SMALL, "--out", str(plain)]) == 0
    assert np.array_equal(np.load(gauss / "d0.npy"), np.load(plain / "d0.npy"))
    assert "heights" not in json.loads((gauss / "summary.json").read_text())


@pytest.mark.parametrize(
    "values",
    [
        ["--skewness", "-3", "--kurtosis", "9"],
        ["--skewness", "nan"],
        ["--kurtosis", "inf"],
        ["--kurtosis", "1"],
        ["--skewness", "5"],
    ],
)
def test_cli_refuses_heights_outside_the_family(tmp_path, capsys, values):
    out = tmp_path / "run"
    assert main(["simulate", *SMALL, *values, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "invalid skewness, kurtosis" in err
    assert not out.exists()


NONGAUSS = {
    "draws": 2,
    "seed": 1,
    "grid": [
        {
            "alpha": 4.0,
            "b": 0.46,
            "L_tilde": 8,
            "skewness": [0.0, -0.0, -2.0],
            "kurtosis": [3.0, 4.0, 8.0],
        }
    ],
}


def test_campaign_sweeps_skewness_and_kurtosis_skipping_pairs_outside_the_family():
    campaign = parse_campaign(NONGAUSS)
    assert campaign.extra_axes == ("skewness", "kurtosis")
    # -0.0 is 0.0, and the Gaussian pair (0, 3) is the paper's case: no extras, and the
    # tasks (so the seeds and store keys) of a campaign without these axes
    assert [case[3:] for case in campaign.cases] == [
        (None, None),
        (0.0, 4.0),
        (0.0, 8.0),
        (-2.0, 8.0),
    ]
    plain = parse_campaign({**NONGAUSS, "grid": [{"alpha": 4.0, "b": 0.46, "L_tilde": 8}]})
    gaussian = [t for t in campaign.tasks() if "skewness" not in t]
    assert [task_seed(t) for t in gaussian] == [task_seed(t) for t in plain.tasks()]
    # (-2, 3) and (-2, 4) lie below the fitted domain's kurtosis (5.13 at |S| = 2)
    assert [s[3:5] for s in campaign.skipped] == [(-2.0, 3.0), (-2.0, 4.0)]
    assert all("invalid skewness, kurtosis" in s[5] for s in campaign.skipped)


@pytest.mark.slow
def test_nongaussian_sweep_stores_each_case_as_its_simulation(tmp_path):
    campaign = parse_campaign(NONGAUSS)
    report = sweep(campaign, tmp_path / "store", workers=1, progress=False)
    assert report.failures == [] and report.computed == 8
    found, rejected = cases(tmp_path / "store")
    assert rejected == [] and len(found) == 4
    root = tmp_path / "store"
    for case in campaign.cases:
        fields = campaign.case_fields(case)
        heights = fields.get("skewness", 0.0), fields.get("kurtosis", 3.0)
        model = Model.from_dimensionless(4.0, 0.46, 8, skewness=heights[0], kurtosis=heights[1])
        # each case by its full label; the Gaussian pair (0, 3), today's case, by its own
        stored = store_case(root, (4.0, 0.46, 8.0, *zip(("skewness", "kurtosis"), heights)))
        runs = [
            simulate(model, draws=1, seed=task_seed(t))
            for t in campaign.tasks()
            if (t.get("skewness", 0.0), t.get("kurtosis", 3.0)) == heights
        ]
        assert np.array_equal(stored.d0, np.concatenate([r.d0 for r in runs]))
    # ALPHA,B,L alone is the case of no extra axes; skewness 0 alone, (0, 3) (kurtosis'
    # default), not (0, 4); summary.csv tells the rows apart
    assert store_case(root, (4.0, 0.46, 8.0)).extras == {}
    assert store_case(root, (4.0, 0.46, 8.0, ("skewness", 0.0))).extras == {}
    assert store_case(root, (4.0, 0.46, 8.0, ("kurtosis", 4.0))).extras["kurtosis"] == 4.0
    rows = list(csv.DictReader(open(root / "summary.csv")))
    assert sorted((r["skewness"], r["kurtosis"]) for r in rows) == [
        ("", ""),
        ("-2", "8"),
        ("0", "4"),
        ("0", "8"),
    ]


@pytest.mark.slow
def test_realised_skewness_and_kurtosis_are_within_sampling_error_over_the_grid(device):
    """Over S in [-3, 1] x K in [3, 10] where the family admits them, the realised moments of
    the track T(g) and of the slider seen outward, -(-T(-g)), averaged over 16 draws, lie
    within 5 standard errors of the targets. The standard error is estimated from the draws
    themselves (sd over draws / 4), as a correlated field's sample moments scatter more than
    i.i.d. heights': at K = 10 a draw's kurtosis has sd ~1.7 on this track (512k heights),
    against 1.2 for as many independent ones (sqrt((mu8 - mu4**2)/n), mu8 = 7.4e5 for SU
    at S = 0, K = 10: the kurtosis is driven by the 8th moment). docs/nongaussian.md tabulates
    the same over 24 draws of another seed (largest deviation 3.7 standard errors)."""
    draws = 16
    admitted = [
        (s, k)
        for s in (-3.0, -2.0, -1.0, -0.5, 0.0, 0.5, 1.0)
        for k in (3.0, 4.0, 6.0, 8.0, 10.0)
        if k > sb_kurtosis_min(s) and (s, k) != (0, 3)
    ]
    assert len(admitted) == 27  # S = -3 admits no K <= 10, S = -2 only K >= 5.13
    for s, k in admitted:
        model = Model.from_dimensionless(3.5, 0.2, 16, skewness=s, kurtosis=k)
        source = make_source(device, model)
        for surface, shape, outward in (
            (TRACK, model.grid.track_shape, 1.0),
            (SLIDER, model.grid.slider_shape, -1.0),
        ):
            moments = []
            for draw in range(draws):
                h = outward * source.heights(shape, 11, draw, surface).get().astype(float)
                z = (h - h.mean()) / h.std()
                moments.append(((z**3).mean(), (z**4).mean()))
            mean, sd = np.mean(moments, axis=0), np.std(moments, axis=0, ddof=1)
            se = sd / np.sqrt(draws)
            assert abs(mean[0] - s) <= 5 * se[0] + 1e-3, (s, k, surface, mean, se)
            assert abs(mean[1] - k) <= 5 * se[1] + 1e-3, (s, k, surface, mean, se)
