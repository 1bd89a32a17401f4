"""Figures and report from a tiny campaign made here (8 runs of 2 draws, L_tilde 6 and 10)."""

import html
import inspect
import json
import logging
import re
import subprocess
import sys

import matplotlib as mpl
import numpy as np
import pytest
from PIL import Image

from clrough import __version__, analysis
from clrough.case import Case
from clrough.evt import EulerCharacteristic, MaxGaussian, preumont
from clrough.figures import fig5_trace, make_figures, registry
from clrough.figures.select import MissingInput, analyses_of
from clrough.figures.style import WIDTHS
from clrough.model import Model
from clrough.report import write_report
from clrough.results import theory
from clrough.simulate import simulate
from clrough.surface.form import SliderForm
from clrough.model import WhiteNoise

# the figure set (its session fixtures simulate ten cases and render every figure, ~40 s):
# the full suite only
pytestmark = pytest.mark.slow

FIGURES = [f"fig{i}" for i in range(1, 14)]


@pytest.fixture(scope="session")
def campaign(device):
    """Every (alpha, b, L_tilde) of alpha in {3.2, 4}, b in {0.3, 0.46}, L_tilde in {6, 10},
    two with a slider free to tilt (L_tilde 5 and 8, alpha 4, b 0.46) and two spheres
    (L_tilde 7, R_tilde 2 and 50: Figs. 12-13, left out of the paper's)."""
    runs = [
        simulate(Model.from_dimensionless(a, b, L), draws=2, seed=11, device=device)
        for a in (3.2, 4.0)
        for b in (0.3, 0.46)
        for L in (6.0, 10.0)
    ]
    runs += [
        simulate(
            Model.from_dimensionless(4.0, 0.46, L),
            draws=2,
            seed=11,
            device=device,
            slider_dof="tilt",
        )
        for L in (5.0, 8.0)
    ]
    runs += [
        simulate(
            Model.from_dimensionless(4.0, 0.46, 7.0),
            draws=2,
            seed=11,
            device=device,
            slider_form=SliderForm("sphere", R),
        )
        for R in (2.0, 50.0)
    ]
    return [run.case for run in runs]


@pytest.fixture(scope="session")
def rendered(campaign, device, tmp_path_factory):
    out = tmp_path_factory.mktemp("figures")
    results = make_figures(campaign, out, formats=("png", "pdf"), device=device)
    return out, results, write_report(campaign, results, out)


def _data(out, name):
    return json.loads((out / f"{name}.json").read_text())


def _analysis(case):
    """The analysis of a case, called here directly (not through clrough.results)."""
    return analysis.analyze(
        case.d0,
        case.dU,
        ks_tilde=case.ks_tilde,
        b=case.b,
        L_tilde=case.L_tilde,
        delta_z=case.delta_z,
    )


def _paper(campaign):
    """The runs of the paper's geometry: a flat slider like its track (Figs. 5-10)."""
    return [c for c in campaign if not c.extras]


def _find(campaign, point):
    """The case whose (alpha, b, L_tilde) are the point's."""
    (case,) = [c for c in campaign if c.key == (point["alpha"], point["b"], point["L_tilde"])]
    return case


def test_every_figure_renders(rendered):
    """Every figure, as PNG (magic bytes) and PDF, each with its non-empty JSON data."""
    out, results, _ = rendered
    assert list(results) == FIGURES
    for name in FIGURES:
        assert results[name] == out / f"{name}.png"
        assert (out / f"{name}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert (out / f"{name}.pdf").read_bytes()[:5] == b"%PDF-"
        assert _data(out, name)


@pytest.fixture(scope="module")
def drawn(campaign, device):
    """``{name: Figure}`` of every registry figure, made as make_figures makes them."""
    inputs = {"cases": campaign, "analyses": analyses_of(campaign), "device": device}
    return {name: spec.make(inputs)[0] for name, spec in registry.FIGURES.items()}


def _rc():
    """The rcParams but the backend (reading it may resolve and import one)."""
    return {k: mpl.rcParams[k] for k in mpl.rcParams if k != "backend"}


def test_images_are_300_dpi_at_column_widths_with_truetype_pdf_fonts(rendered):
    """PNGs are 300 dpi and as large as the registry states, 3.4 or 7 in wide; PDFs embed
    TrueType (Type 42) fonts, no Type 3."""
    out = rendered[0]
    for name, spec in registry.FIGURES.items():
        image = Image.open(out / f"{name}.png")
        assert image.info["dpi"] == pytest.approx((300, 300), abs=0.01), name
        assert spec.width in ("single", "double")
        assert image.size[0] / 300 == pytest.approx(WIDTHS[spec.width], abs=1 / 300), name
        assert image.size[0] / 300 in (
            pytest.approx(3.4, abs=0.004),
            pytest.approx(7.0, abs=0.004),
        ), name
        assert image.size[1] / 300 == pytest.approx(spec.height, abs=1 / 300), name
        pdf = (out / f"{name}.pdf").read_bytes()
        assert b"/Subtype /Type3" not in pdf and b"/FontType 3" not in pdf, name
        assert b"/CIDFontType2" in pdf or b"/Subtype /TrueType" in pdf, name
        assert b"/FontFile2" in pdf, name  # the TrueType program is embedded


def test_multi_panel_figures_are_double_width(drawn):
    """Figures of several panels (grid axes, not insets or colorbars) span both columns."""
    for name, fig in drawn.items():
        panels = [
            ax
            for ax in fig.axes
            if ax.get_subplotspec() is not None and ax.get_label() != "<colorbar>"
        ]
        if len(panels) > 1:
            assert registry.FIGURES[name].width == "double", name
    assert {n for n, s in registry.FIGURES.items() if s.width == "double"} >= {
        "fig1",
        "fig3",
        "fig7",
        "fig10",
    }


def _unit(label):
    """The parenthesised text of ``label`` outside its mathtext, e.g. ``($R_q^*$)``, or None."""
    match = re.search(r"\([^()]*\)|[()]", re.sub(r"\$[^$]*\$", "$", label))
    return match and match.group()


def test_dimensionless_axis_labels_carry_no_unit(drawn):
    """Every quantity drawn is dimensionless (d0_tilde, u_tilde, k_tilde, L_tilde, alpha, b
    and heights over Rq): no axis label, colorbars and insets included, has a unit in
    parentheses such as (R_q*), (lambda_0) or (cycles per lambda_0); parentheses inside
    mathtext (f_1(b, L), N = (4/pi) L^2) are formulas, not units."""
    assert _unit(r"$\tilde d_0$ ($R_q^*$)") == "($)"
    assert _unit(r"$\tilde k$ (cycles per $\lambda_0$)") == "(cycles per $)"
    assert _unit("x (grid steps)") and _unit("pdf (1/$R_q$)")
    assert not _unit(r"$f_1(b, \tilde L)$") and not _unit(r"$N = (4/\pi)\,\tilde L^2$")
    labels = [
        (name, label)
        for name, fig in drawn.items()
        for parent in fig.axes
        for ax in (parent, *parent.child_axes)
        for label in (ax.get_xlabel(), ax.get_ylabel())
        if label
    ]
    assert len(labels) >= 25
    assert [(name, label) for name, label in labels if _unit(label)] == []


def test_rcparams_are_unchanged_and_progress_is_logged(campaign, device, tmp_path, caplog, capsys):
    """make_figures draws in its own style whatever the caller's rcParams (here Type 3 PDF
    fonts, 72 dpi, 13 pt text) and leaves them as they were; it logs one INFO line per
    figure and, stderr not being a terminal, shows no progress bar."""
    with mpl.rc_context({"pdf.fonttype": 3, "savefig.dpi": 72, "font.size": 13}):
        before = _rc()
        with caplog.at_level(logging.INFO, logger="clrough.figures.batch"):
            results = make_figures(campaign[:1], tmp_path, formats=("pdf",), device=device)
        assert _rc() == before
    assert b"/Subtype /Type3" not in (tmp_path / "fig2.pdf").read_bytes()
    assert Image.open(tmp_path / "fig2.png").info["dpi"] == pytest.approx((300, 300), abs=0.01)
    lines = [r.getMessage() for r in caplog.records if r.name == "clrough.figures.batch"]
    assert [line.split(":")[0] for line in lines] == list(results) == FIGURES
    assert "not drawn" in lines[5] and "wrote" in lines[0]
    assert "figures" not in capsys.readouterr().err


def test_registry_holds_every_figure_with_a_caption():
    """The registry lists the figures in order, each with a caption and a maker that takes
    the inputs it names, all among those make_figures supplies."""
    assert list(registry.FIGURES) == FIGURES
    for name, spec in registry.FIGURES.items():
        assert spec.name == name and spec.caption.strip()
        assert set(spec.needs) <= set(registry.INPUTS)
        assert set(spec.needs) <= set(inspect.signature(spec.maker).parameters)


def test_report_shows_the_registry_figures_and_captions(rendered):
    """report.html shows the registry's figures, in its order, each with its caption."""
    page = rendered[2].read_text()
    caption = r"<figcaption><b>Fig\. (\d+)\.</b> (.*?) Data: fig\1\.json\.</figcaption>"
    shown = re.findall(caption, page)
    assert [f"fig{n}" for n, _ in shown] == list(registry.FIGURES)
    assert [c for _, c in shown] == [html.escape(s.caption) for s in registry.FIGURES.values()]


def test_importing_figures_and_report_loads_no_opencl():
    """Only Fig. 3 needs OpenCL, and imports it when made: the figures of stored data and the
    report import without pyopencl."""
    code = (
        "import sys, clrough.figures, clrough.report; "
        "assert 'pyopencl' not in sys.modules, 'pyopencl imported'"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_fig6_data_are_the_analysis_pdfs(rendered, campaign):
    """Fig. 6: the smallest and largest L_tilde of one (alpha, b); the histograms are the
    analysis' pooled pdfs, the dashed and dotted curves EVT + 1/2 and the Euler characteristic."""
    data = _data(rendered[0], "fig6")
    sizes = data["sizes"]
    assert [s["L_tilde"] for s in sizes] == pytest.approx([6.0, 10.0])
    for size in sizes:
        case = _find(campaign, {"alpha": data["alpha"], "b": data["b"], **size})
        pdf = _analysis(case)["pdf"]
        for key in ("centres", "density", "error"):
            assert size[key] == pdf[key]
        x = np.asarray(size["x"])
        assert size["N"] == case.N
        np.testing.assert_allclose(
            size["evt_half_pdf"], MaxGaussian(size["N"], 0.5).pdf(x), rtol=1e-12
        )
        np.testing.assert_allclose(
            size["ec_pdf"], EulerCharacteristic(size["L_tilde"]).pdf(x), rtol=1e-12
        )


def test_fig7_data_are_the_summaries(rendered, campaign):
    """Fig. 7: one point per run of the paper's geometry (the curved ones are Fig. 12's),
    mean/std/skew and their spreads from its summary; the lines are EVT, EVT + 1/2 and
    Preumont at those runs' smallest and largest delta_z."""
    data = _data(rendered[0], "fig7")
    campaign = _paper(campaign)
    assert len(data["points"]) == len(campaign)
    for point in data["points"]:
        summary = _find(campaign, point).summary
        assert point["N"] == summary["N"] and point["delta_z"] == summary["delta_z"]
        for k in ("mean", "std", "skew"):
            assert point[k] == summary[k]["value"]
            assert point[f"{k}_spread"] == summary[k]["spread"]
    N, lines = np.asarray(data["N"]), data["lines"]
    assert N.min() < min(p["N"] for p in data["points"])
    assert N.max() > max(p["N"] for p in data["points"])
    for j in (0, len(N) - 1):
        evt = MaxGaussian(N[j])
        assert lines["EVT"]["mean"][j] == pytest.approx(evt.mean(), rel=1e-12)
        assert lines["EVT+1/2"]["mean"][j] == pytest.approx(evt.mean() + 0.5, rel=1e-12)
        assert lines["EVT"]["skew"][j] == pytest.approx(evt.skew(), rel=1e-12)
    deltas = [c.delta_z for c in campaign]
    assert sorted(float(d) for d in lines["Preumont"]) == pytest.approx(
        [min(deltas), max(deltas)], rel=1e-3
    )
    delta = max(deltas)
    (row,) = [v for d, v in lines["Preumont"].items() if float(d) == pytest.approx(delta, 1e-3)]
    assert row["mean"][-1] == pytest.approx(preumont(N[-1], delta)[0], rel=1e-12)


@pytest.mark.parametrize("figure", ["fig9", "fig10"])
def test_fig9_fig10_data_are_the_analysis(rendered, campaign, figure):
    """Figs. 9 and 10: kl* (both zeroth-moment ties), delta*, lambda0* and their spreads from
    the analysis of each run; f1, the delta* law and f2 at the run's parameters."""
    points = _data(rendered[0], figure)["points"]
    campaign = _paper(campaign)
    assert len(points) == len(campaign)
    for point in points:
        case = _find(campaign, point)
        spectral = _analysis(case)["spectral"]
        for name in ("kl_star_variance", "kl_star_paper", "delta_star", "lambda0_star"):
            assert point[name] == spectral[name]["value"]
            assert point[f"{name}_spread"] == spectral[name]["spread"]
        delta_z = case.delta_z
        assert point["law_kl_star_f1"] == pytest.approx(analysis.f1(point["b"], point["L_tilde"]))
        assert point["law_delta_star"] == pytest.approx(analysis.delta_star_law(delta_z))
        assert point["law_lambda0_star_f2"] == pytest.approx(analysis.f2(delta_z, point["L_tilde"]))


def test_missing_inputs_are_named_and_the_rest_renders(campaign, device, tmp_path):
    """One fixed run: Figs. 6, 9-13 name what they lack, the seven others render. White
    noise only: every run-based figure names what it lacks; Figs. 1-4 still render."""
    one = make_figures(campaign[:1], tmp_path / "one", device=device)
    assert "two slider sizes" in one["fig6"]["missing"]
    assert "(3.2, 0.3, 6)" in one["fig6"]["missing"]
    for name in ("fig9", "fig10"):
        assert "at least 2 run(s) of the PSD model" in one[name]["missing"]
    assert "free to tilt" in one["fig11"]["missing"]
    for name in ("fig12", "fig13"):
        assert "curved slider" in one[name]["missing"]
    for name in sorted(set(FIGURES) - {"fig6", "fig9", "fig10", "fig11", "fig12", "fig13"}):
        assert (tmp_path / "one" / f"{name}.png").stat().st_size > 0, name
    assert not (tmp_path / "one" / "fig6.png").exists()

    white = simulate(WhiteNoise(16), draws=2, seed=1, device=device)
    only_white = make_figures([white.case], tmp_path / "white", device=device)
    for name in FIGURES[4:10]:
        assert "PSD model" in only_white[name]["missing"], name
    assert "free to tilt" in only_white["fig11"]["missing"]
    for name in FIGURES[:4]:
        assert (tmp_path / "white" / f"{name}.png").stat().st_size > 0, name
    page = write_report([white.case], only_white, tmp_path / "white").read_text()
    assert "not drawn" in page and "white noise, Ls = 16" in page


def test_fig5_marks_contact_jumps(campaign):
    """With contacts, Fig. 5 lists the positions where the contact point jumps to another
    asperity; the one-step drift of a contact riding one asperity is not a jump."""
    case = _paper(campaign)[-1]
    d0 = case.d0
    contacts = np.zeros(d0.shape + (2,), np.int32)
    contacts[0, :, 0] = np.arange(d0.shape[1]) % 7  # drifts by one step, jumps back by 6
    contacts[0, 150:, 1] = 10
    _, data = fig5_trace([Case(d0, case.summary, contacts)])
    assert 3.0 <= data["min_jump_steps"] < 6
    expected = sorted({*range(7, d0.shape[1], 7), 150})
    assert data["contact_jumps"] == expected
    assert fig5_trace([Case(d0, case.summary)])[1]["contact_jumps"] is None


def test_report_is_self_contained_with_the_tables(rendered, campaign):
    """report.html embeds every figure as base64 PNG, links to nothing, and holds each run's
    simulated moments, the EVT + 1/2, Preumont and Euler-characteristic values with their
    relative errors, and the device, FFT backend, scan method and version."""
    page = rendered[2].read_text()
    sources = re.findall(r'src="([^"]*)"', page)
    assert len(sources) == len(FIGURES)
    assert all(s.startswith("data:image/png;base64,") for s in sources)
    assert not re.search(r"href\s*=|url\(|@import", page)
    for case in campaign:
        measured = {k: case.value(k) for k in ("mean", "std", "skew")}
        assert f"{measured['mean']:.4f} &plusmn;" in page
        for name in ("EVT+1/2", "Preumont", "Euler characteristic"):
            row = theory(case)[name]
            for k in measured:
                assert f"<td>{row[k]:.4f}</td>" in page
                assert f"{100 * (row[k] - measured[k]) / abs(measured[k]):+.2f} %" in page
    summary = campaign[0].summary
    for text in (
        summary["device"]["name"],
        summary["fft_backend"],
        summary["scan_method"],
        __version__,
    ):
        assert text in page


def test_fig11_tilt(rendered, campaign):
    """Fig. 11 shows the largest tilted case of (4, 0.46) and one point per tilted case, each
    the case's own means; without tilted cases it is not drawn, and says why."""
    out, _, _ = rendered
    data = _data(out, "fig11")
    tilted = [c for c in campaign if c.tilt is not None]
    assert data["pdf"]["case"] == [4.0, 0.46, 8.0]
    assert len(data["points"]) == len(tilted)
    for point in data["points"]:
        case = _find(campaign, point)
        assert point["mean_tilt"] == pytest.approx(
            float(case.tilt["d_tilt"].mean(axis=1).mean()), rel=1e-6
        )
        assert point["mean_tilt"] < point["mean_d0"] == pytest.approx(case.value("mean"))
    fixed_only = [c for c in campaign if c.tilt is None]
    with pytest.raises(MissingInput, match="free to tilt"):
        registry.FIGURES["fig11"].make({"cases": fixed_only})


@pytest.mark.parametrize("formats", [("jpgx",), ("png", "")])
def test_unknown_format_is_refused_before_drawing(campaign, tmp_path, formats):
    from clrough.errors import ParameterError

    with pytest.raises(ParameterError) as err:
        make_figures(campaign, tmp_path / "figs", formats=formats)
    assert err.value.name == "formats"
    assert not (tmp_path / "figs").exists()
