"""Figs. 12-13 (curved sliders) from a tiny curved campaign made here; the paper's figures
leave curved cases out."""

import json

import numpy as np
import pytest

from clrough.figures import make_figures, registry
from clrough.figures.select import MissingInput, analyses_of
from clrough.model import Model
from clrough.simulate import simulate
from clrough.surface.form import SliderForm

RADII = (1.0, 4.0, 300.0)


@pytest.fixture(scope="module")
def curved(device):
    """Spheres of three R_tilde at L_tilde = 7 (2 draws), a smooth tip, and a flat run."""

    def run(R, **stats):
        form = None if R is None else SliderForm("sphere", R)
        return simulate(
            Model.from_dimensionless(4.0, 0.46, 7.0, **stats),
            draws=2,
            seed=5,
            device=device,
            slider_form=form,
        ).case

    return [run(R) for R in RADII] + [run(2.0, slider_rq=0.0), run(None)]


@pytest.mark.slow
def test_fig12_points_are_the_cases_and_lines_the_theory(curved):
    fig, data = registry.FIGURES["fig12"].make({"cases": curved})
    assert len(data["points"]) == 4 and (data["form"], data["L_tilde"]) == ("sphere", 7.0)
    for point, case in zip(data["points"], curved):
        assert point["R_tilde"] == case.params["slider_radius"]
        assert point["mean"] == pytest.approx(case.value("mean"))  # equal positions per draw
        assert point["std"] == pytest.approx(np.std(case.d0.astype(float)))
        assert point["mean_se"] == pytest.approx(case.spread("mean") / np.sqrt(2))
    assert [p["smooth"] for p in data["points"]] == [False, False, False, True]
    lines = data["lines"]
    assert lines["R_tilde"][0] < min(RADII) and lines["R_tilde"][-1] > max(RADII)
    # the theory lines rise with R_tilde towards, and stay below, the flat limit
    for name in ("EC curved", "EVT curved"):
        assert np.all(np.diff(lines[name]["mean"]) > 0)
    assert lines["EC curved"]["mean"][-1] < data["flat"]["Euler characteristic"]["mean"]
    json.dumps({k: v for k, v in data.items()})  # JSON-serialisable


@pytest.mark.slow
def test_fig13_is_the_sharpest_tip_against_the_flat_slider(curved):
    _, data = registry.FIGURES["fig13"].make({"cases": curved, "analyses": analyses_of(curved)})
    assert "R_tilde=1" in data["tip"]["case"] and "slider_rq" not in data["tip"]["case"]
    assert data["flat"]["case"] == curved[-1].label  # the flat run, not the largest R_tilde
    k, S = np.array(data["guide"]["k"]), np.array(data["guide"]["S"])
    np.testing.assert_allclose(S * k**4, S[0] * k[0] ** 4)  # a k^-4 line
    # without a flat run the flattest curved one is the reference
    _, data = registry.FIGURES["fig13"].make({"cases": curved[:3], "analyses": None})
    assert "R_tilde=300" in data["flat"]["case"]


@pytest.mark.slow
def test_paper_figures_leave_curved_cases_out_and_name_what_they_lack(curved, device, tmp_path):
    results = make_figures(curved[:4], tmp_path, device=device)  # curved only: no paper case
    for name in ("fig5", "fig7", "fig8"):
        assert "flat slider like its track" in results[name]["missing"]
    assert results["fig12"] == tmp_path / "fig12.png" and (tmp_path / "fig12.json").exists()
    with pytest.raises(MissingInput, match="curved slider"):
        registry.FIGURES["fig12"].make({"cases": curved[-1:]})
    with pytest.raises(MissingInput, match="flat slider or a second"):
        registry.FIGURES["fig13"].make({"cases": curved[:1], "analyses": None})


def test_curved_small_campaign_spans_the_stylus_to_the_flat_slider():
    import subprocess
    import sys

    from clrough.campaign import load_campaign

    c = load_campaign("curved-small")
    assert c.slider_form == "sphere" and c.extra_axes == ("R_tilde", "slider_rq")
    radii = sorted({case[3] for case in c.cases})
    assert radii[0] <= 1.0 and radii[-1] >= 1e6 and len(radii) >= 6  # Fig. 12's range
    assert sum(case[4] == 0.0 for case in c.cases) >= 1  # a smooth tip, for Fig. 13
    code = (
        "import sys, clrough.campaign as c; c.load_campaign('curved-small'); "
        "assert 'pyopencl' not in sys.modules"
    )
    subprocess.run([sys.executable, "-c", code], check=True)
