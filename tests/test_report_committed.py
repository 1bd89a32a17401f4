"""The committed ``docs/report/`` agrees with itself, with its data and with today's rules.

The folder is rebuilt by one command (``docs/campaigns.md``, "The report"):
``clrough sweep paper-small --out runs/paper-small && clrough figures runs/paper-small --out
docs/report``. Its store is not committed, so the report is checked against the data the
build wrote beside it (``figN.json``) and against the code as it is now: a change of the
selection rule, of a theory or of the figures' data left unrebuilt fails here.
"""

import base64
import html
import json
import re
from pathlib import Path
from types import SimpleNamespace

import pytest

from clrough.evt import predictions
from clrough.figures.select import two_sizes
from clrough.figures.separation import FIG6_SHAPE
from clrough.io import verify_folder
from clrough.report import THEORIES
from clrough.summary import MOMENTS

REPORT = Path(__file__).resolve().parents[1] / "docs" / "report"
ROW = re.compile(
    r'<th rowspan="\d+">(\d+): &alpha; = ([^,]+), b = ([^,]+), L&#771; = ([^<]+)'
    r"<br>N = ([^<]+)</th>(.*?)(?=<th rowspan|</tbody>)",
    re.S,
)


def _points() -> list[dict]:
    """Fig. 7's data: one point per case with its key, N, delta_z and moments."""
    return json.loads((REPORT / "fig7.json").read_text("utf-8"))["points"]


def _cells(rows_html: str) -> dict[str, list[str]]:
    """``{row name: [cell, ...]}`` of one case's rows of the summary table."""
    out = {}
    for row in re.findall(r"<tr>(.*?)</tr>", "<tr>" + rows_html, re.S):
        cells = [html.unescape(c) for c in re.findall(r"<td>(.*?)</td>", row, re.S)]
        if cells:
            out[cells[0]] = cells[1:]
    return out


def _summary_rows() -> list[tuple[tuple[str, str, str], str, dict[str, list[str]]]]:
    """(alpha, b, L_tilde as printed), N as printed and the rows of each case of the
    report's summary table."""
    page = (REPORT / "report.html").read_text("utf-8")
    return [((a, b, L), N, _cells(rest)) for _, a, b, L, N, rest in ROW.findall(page)]


def _label(point: dict) -> tuple[str, str, str]:
    """A case's (alpha, b, L_tilde) as the report prints them (``clrough.report._label``)."""
    return f"{point['alpha']:g}", f"{point['b']:g}", f"{point['L_tilde']:.4g}"


def test_the_manifest_lists_every_file_unchanged():
    """clrough's own check of a folder it wrote: each file listed with its SHA-256."""
    files = [p.name for p in REPORT.iterdir() if p.name != "manifest.json"]
    verify_folder(REPORT, files)
    listed = json.loads((REPORT / "manifest.json").read_text("utf-8"))["files"]
    assert sorted(listed) == sorted(files)


def test_report_figures_are_the_committed_images():
    """Every image inlined in report.html is, byte for byte, the figN.png of its name, and
    every figN.png (each with its figN.json) is in the report."""
    page = (REPORT / "report.html").read_text("utf-8")
    inlined = dict(re.findall(r'<img alt="Fig\. (\d+)" src="data:image/png;base64,([^"]+)"', page))
    pngs = {p.stem.removeprefix("fig"): p for p in REPORT.glob("fig*.png")}
    assert sorted(inlined) == sorted(pngs)
    for number, data in inlined.items():
        assert base64.b64decode(data) == pngs[number].read_bytes(), f"fig{number}"
        assert (REPORT / f"fig{number}.json").is_file()


def test_report_table_is_fig7_data():
    """The summary table's simulation rows are Fig. 7's points, case by case, as the report
    formats them (mean over draws to 4 decimals, spread to 2 significant digits)."""
    rows = _summary_rows()
    points = _points()
    assert [key for key, _, _ in rows] == [_label(p) for p in points]
    for (key, N, cells), p in zip(rows, points):
        assert N == f"{p['N']:.6g}", key
        expected = [f"{p[m]:.4f} ± {p[m + '_spread']:.2g}" for m in MOMENTS]
        assert cells["simulation"][:3] == expected, key


@pytest.mark.slow
def test_report_theories_are_todays():
    """Each theory row is what clrough.evt predicts today for the case's N, delta_z and
    L_tilde (4 decimals as printed), and its relative error is against the simulation's."""
    for (key, _, cells), p in zip(_summary_rows(), _points()):
        theory = predictions(N=p["N"], delta=p["delta_z"], L_tilde=p["L_tilde"])
        shown = [name for name in THEORIES if name in theory]  # flat cases: no curved rows
        assert set(cells) - {"simulation"} == set(shown), key
        for name in shown:
            values = [f"{theory[name][m]:.4f}" for m in MOMENTS]
            errors = [f"{100 * (theory[name][m] - p[m]) / abs(p[m]):+.2f} %" for m in MOMENTS]
            assert cells[name] == values + errors, (key, name)


def test_fig6_draws_the_case_todays_rule_picks():
    """Fig. 6's (alpha, b) and its two sizes are those the selection rule picks now from the
    report's cases (the smallest and largest L_tilde of the shape nearest the paper's)."""
    points = _points()
    cases = [SimpleNamespace(key=(p["alpha"], p["b"], p["L_tilde"])) for p in points]
    small, large = two_sizes(cases, range(len(cases)), FIG6_SHAPE, "Fig. 6")
    fig6 = json.loads((REPORT / "fig6.json").read_text("utf-8"))
    assert (fig6["alpha"], fig6["b"]) == cases[small].key[:2] == cases[large].key[:2]
    assert [s["L_tilde"] for s in fig6["sizes"]] == [cases[small].key[2], cases[large].key[2]]
    assert [s["N"] for s in fig6["sizes"]] == pytest.approx(
        [points[small]["N"], points[large]["N"]], rel=1e-12
    )
