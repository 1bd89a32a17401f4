"""The spectral laws under the estimator's choices: the defaults reproduce the paper's
estimate, the cut moves lambda0* and delta* the way band-limiting must, and every choice is
tabulated."""

import numpy as np
import pytest

from clrough.analysis import PSD_CUTS, analyze, psd, spectral_moments
from clrough.cli import main
from clrough.model import Model
from clrough.simulate import simulate


@pytest.fixture(scope="module")
def run(device):
    return simulate(Model.from_dimensionless(4.0, 0.46, 20), draws=2, seed=3, device=device)


def test_the_defaults_are_the_whole_estimate(run):
    """Default: moments over the whole Welch estimate of a quarter-trace segment."""
    case = run.case
    result = analyze(case.d0, case.dU, case.ks_tilde)
    est = psd(case.d0, case.dU)
    whole = spectral_moments(est.k, est.S)
    for law in ("lambda0_star", "delta_star"):
        assert result["spectral"][law]["value"] == pytest.approx(whole[law], rel=1e-12)
    assert result["spectral_options"] == {
        "nperseg": est.nperseg,
        "window": "hann",
        "psd_cut": "nyquist",
    }


def test_a_lower_cut_lengthens_lambda0_star_and_narrows_the_band(run):
    """Dropping the high wavenumbers removes more of m2 than of m0 (k**2 weights them):
    lambda0* = sqrt(m0/m2)/2 grows and delta* shrinks as the cut goes nyquist -> 2ks -> ks;
    the tail and plateau fits do not move."""
    case = run.case
    results = [
        analyze(case.d0, case.dU, case.ks_tilde, psd_cut=cut)["spectral"]
        for cut in ("nyquist", "2ks", "ks")
    ]
    lam = [r["lambda0_star"]["value"] for r in results]
    delta = [r["delta_star"]["value"] for r in results]
    assert lam[0] < lam[1] < lam[2] and delta[0] > delta[1] > delta[2]
    for law in ("alpha_star", "kl_star_variance", "kl_star_paper"):
        assert len({r[law]["value"] for r in results}) == 1


def test_the_sensitivity_table_covers_every_choice(run):
    case = run.case
    table = analyze(case.d0, case.dU, case.ks_tilde)["spectral_sensitivity"]
    lengths = {row["nperseg"] for row in table["rows"]}
    assert len(lengths) == 3 and {row["psd_cut"] for row in table["rows"]} == set(PSD_CUTS)
    assert {row["window"] for row in table["rows"]} == {"hann", "boxcar"}
    assert table["left_out"] == []
    assert len(table["rows"]) == 18
    for law, r in table["range"].items():
        values = [row[law] for row in table["rows"]]
        assert r["min"] == min(values) and r["max"] == max(values)
        assert r["relative_range"] == pytest.approx((r["max"] - r["min"]) / abs(r["default"]))
        assert r["min"] <= r["default"] <= r["max"]


def test_a_bad_cut_is_refused_before_reading(tmp_path, capsys):
    assert main(["analyze", str(tmp_path / "nothing"), "--psd-cut", "half"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "invalid --psd-cut" in err


def test_analyze_records_the_choice(run, tmp_path, capsys):
    out = tmp_path / "run"
    run.write(out)
    assert (
        main(
            ["analyze", str(out), "--psd-cut", "2ks", "--nperseg", "64", "--psd-window", "blackman"]
        )
        == 0
    )
    import json

    result = json.loads((out / "analysis.json").read_text())
    assert result["spectral_options"] == {"nperseg": 64, "window": "blackman", "psd_cut": "2ks"}
    assert main(["analyze", str(out), "--psd-window", "square"]) == 2
    assert "invalid --psd-window" in capsys.readouterr().err
    assert np.isfinite(result["spectral"]["lambda0_star"]["value"])


def test_a_short_trace_leaves_out_the_segments_too_short_to_fit(device):
    """L_tilde = 3, 2 draws: an eighth of the trace holds too few frequencies above ks for
    the tail fit; that segment length is left out (and said), the others tabulated."""
    case = simulate(Model.from_dimensionless(4.0, 0.46, 3), draws=2, seed=1, device=device).case
    table = analyze(case.d0, case.dU, case.ks_tilde)["spectral_sensitivity"]
    assert table["left_out"] and all("k_min" in row["why"] for row in table["left_out"])
    short = {row["nperseg"] for row in table["left_out"]}
    assert short and not short & {row["nperseg"] for row in table["rows"]}
    assert len(table["rows"]) == 6 * len({row["nperseg"] for row in table["rows"]})
