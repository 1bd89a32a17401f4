"""A self-contained HTML report of a campaign: figures (base64 PNG), tables, provenance.

``write_report(cases, fig_results, out_dir)`` writes ``out_dir/report.html`` with the figures
of :func:`clrough.figures.make_figures`, the parameters of every run, the comparison of the
simulated mean, standard deviation and skewness of ``d0_tilde`` (units of Rq*) with EVT + 1/2,
Preumont and the Euler characteristic (relative errors ``(theory - simulation)/|simulation|``),
and the device, FFT backend, scan method and clrough version of each run. The page loads
nothing: no external ``src`` or ``href``.
"""

import base64
import datetime
import html
from pathlib import Path

from . import __version__
from .figures import FIGURES
from .io import write_bytes
from .results import relative_difference, theory
from .summary import MOMENTS

THEORIES = (
    "EVT+1/2",
    "Preumont",
    "Euler characteristic",
    "EVT+1/2 curved",
    "EVT curved + EC shift",
    "EC curved",
)

STYLE = """
body { font-family: sans-serif; max-width: 70em; margin: 2em auto; padding: 0 1em;
       color: #222; line-height: 1.4; }
table { border-collapse: collapse; margin: 0.5em 0 1.5em; font-size: 0.9em; }
th, td { border: 1px solid #bbb; padding: 0.2em 0.6em; text-align: right; }
th:first-child, td:first-child { text-align: left; }
thead th { background: #eee; }
tbody th { text-align: left; font-weight: normal; vertical-align: top; background: #f7f7f7; }
figure { margin: 1.5em 0; }
figure img { max-width: 100%; border: 1px solid #ddd; }
figcaption { font-size: 0.9em; color: #444; }
.missing { color: #a40; }
"""


def _esc(value):
    return html.escape(str(value))


def _fmt(value, digits=4):
    if value is None:
        return "&mdash;"
    if isinstance(value, float):
        return f"{value:.{digits}g}"
    return _esc(value)


def _table(header, rows):
    head = "".join(f"<th>{h}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{c}</td>" for c in row) + "</tr>" for row in rows)
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def _label(case):
    """A run's name: (alpha, b, L_tilde), the white-noise slider side, or given surfaces."""
    if case.is_measured:
        return f"given surfaces, L&#771; = {case.L_tilde:.4g}"
    if not case.is_psd:
        return f"white noise, Ls = {case.params['Ls']}"
    extras = "".join(
        f", {_esc(k)} = {v:g}" if isinstance(v, float) else f", {_esc(v)}"
        for k, v in case.extras.items()
    )
    return f"&alpha; = {case.alpha:g}, b = {case.b:g}, L&#771; = {case.L_tilde:.4g}{extras}"


def parameters_table(cases):
    """HTML table of every run's parameters."""
    header = [
        "run",
        "model",
        "N",
        "&delta;<sub>z</sub>",
        "draws",
        "seed",
        "k<sub>L</sub> (1/&lambda;<sub>0</sub>)",
        "slider (points)",
        "positions",
        "&Delta;u&#771; (&lambda;<sub>0</sub>)",
    ]
    rows = []
    for i, c in enumerate(cases):
        p, g = c.params, c.grid
        rows.append(
            [
                f"{i}: {_label(c)}",
                _esc(p.get("model", "psd")),
                _fmt(c.N, 6),
                _fmt(c.delta_z),
                _fmt(c.draws),
                _fmt(p.get("seed")),
                _fmt(p.get("kL")),
                " &times; ".join(str(int(n)) for n in g["slider_shape"]),
                _fmt(g["positions"]),
                _fmt(g["dU"]),
            ]
        )
    return _table(header, rows)


def comparison_rows(case):
    """``[(name, {moment: value}, {moment: relative error or None})]``, simulation first.

    Relative errors are ``(theory - simulation)/|simulation|``, as ``clrough analyze``.
    """
    measured = {k: case.value(k) for k in MOMENTS}
    predicted = theory(case)
    rows = [("simulation", measured, {k: None for k in MOMENTS})]
    for name in THEORIES:
        row = predicted.get(name)
        if row is None:
            continue
        rows.append((name, {k: row[k] for k in MOMENTS}, relative_difference(row, measured)))
    return rows


def summary_table(cases):
    """One HTML table, four rows per run: simulation (value &plusmn; spread over draws), then
    EVT + 1/2, Preumont and the Euler characteristic with their relative errors."""
    header = [
        "run",
        "",
        "mean (R<sub>q</sub>*)",
        "std (R<sub>q</sub>*)",
        "skewness",
        "&Delta; mean",
        "&Delta; std",
        "&Delta; skewness",
    ]
    head = "".join(f"<th>{h}</th>" for h in header)
    body = []
    for i, case in enumerate(cases):
        rows = comparison_rows(case)
        for j, (name, values, errors) in enumerate(rows):
            if name == "simulation":
                cells = [f"{values[k]:.4f} &plusmn; {case.spread(k):.2g}" for k in MOMENTS] + [
                    "",
                    "",
                    "",
                ]
            else:
                cells = [f"{values[k]:.4f}" for k in MOMENTS]
                cells += [f"{100 * errors[k]:+.2f} %" for k in MOMENTS]
            first = (
                (f'<th rowspan="{len(rows)}">{i}: {_label(case)}<br>N = {case.N:.6g}</th>')
                if j == 0
                else ""
            )
            body.append(
                "<tr>" + first + "".join(f"<td>{c}</td>" for c in [_esc(name), *cells]) + "</tr>"
            )
    return f"<table><thead><tr>{head}</tr></thead><tbody>{''.join(body)}</tbody></table>"


def provenance_table(cases):
    """HTML table of the device, FFT backend, scan method and clrough version of each run."""
    header = ["run", "device", "FFT backend", "scan method", "clrough version"]
    rows = []
    for i, c in enumerate(cases):
        s = c.summary
        d = s.get("device", {})
        device = f"{d.get('platform', '?')}: {d.get('name', '?')} [{d.get('type', '?')}]"
        rows.append(
            [
                f"{i}: {_label(c)}",
                _esc(device),
                _esc(s.get("fft_backend")),
                _esc(s.get("scan_method")),
                _esc(s.get("version")),
            ]
        )
    return _table(header, rows)


def _figure_html(name, result):
    caption = _esc(FIGURES[name].caption)
    title = f"Fig. {name.removeprefix('fig')}"
    if isinstance(result, dict):
        return f'<p class="missing"><b>{title}</b> not drawn: {_esc(result["missing"])}</p>'
    png = Path(result)
    data = base64.b64encode(png.read_bytes()).decode("ascii")
    return (
        f'<figure><img alt="{title}" src="data:image/png;base64,{data}">'
        f"<figcaption><b>{title}.</b> {caption} Data: {_esc(png.stem)}.json.</figcaption>"
        "</figure>"
    )


def report_html(cases, fig_results):
    """The report page as a string (see the module docstring)."""
    now = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    parts = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        "<title>clrough report</title>",
        f"<style>{STYLE}</style></head><body>",
        "<h1>Separation at single-point contact: simulation and theory</h1>",
        f"<p>Written {now} by clrough {_esc(__version__)} from {len(cases)} run(s). "
        "d&#771;<sub>0</sub> = d<sub>0</sub>/(&radic;2 R<sub>q</sub>) in R<sub>q</sub>*, "
        "u&#771; in &lambda;<sub>0</sub>, k&#771; in cycles per &lambda;<sub>0</sub>; "
        "N = (4/&pi;) L&#771;&sup2;.</p>",
        "<h2>Runs</h2>",
        parameters_table(cases),
        "<h2>Statistics of d&#771;<sub>0</sub> against the theories</h2>",
        "<p>Simulation: mean over draws &plusmn; standard deviation over draws. "
        "&Delta;: relative error (theory &minus; simulation)/|simulation|. Preumont's skewness "
        "is Gumbel's.</p>",
    ]
    parts += [summary_table(cases), "<h2>Figures</h2>"]
    parts += [_figure_html(name, result) for name, result in fig_results.items()]
    parts += ["<h2>Provenance</h2>", provenance_table(cases), "</body></html>"]
    return "\n".join(parts)


def write_report(cases, fig_results, out_dir):
    """Write ``out_dir/report.html`` atomically and return its path.

    Parameters
    ----------
    cases : list of cases
        :class:`clrough.case.Case` objects.
    fig_results : dict
        As returned by :func:`clrough.figures.make_figures`: ``{name: PNG path}`` or
        ``{name: {"missing": reason}}``.
    out_dir : path
    """
    path = Path(out_dir) / "report.html"
    path.parent.mkdir(parents=True, exist_ok=True)
    write_bytes(path, report_html(cases, fig_results).encode("utf-8"))
    return path
