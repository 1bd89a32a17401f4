r"""Fig. 11 (new): a slider free to tilt, against the paper's fixed one and the Poisson limit.

``d_tilde`` in ``Rq* = sqrt(2) Rq``; tilt angles in ``Rq*/lambda0``, shown over the
topographies' own rms slope per axis, ``pi/2`` in those units; ``N = (4/pi) L_tilde**2``.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.figure import Figure

from ..analysis import RMS_SLOPE, pooled_pdf
from ..case import Case
from ..evt import MaxGaussian, tilt_prediction
from .select import MissingInput, pick
from .style import EVT_HALF_STYLE, inside_legend, log_ticks

FIXED_COLOR, TILT_COLOR = "tab:blue", "tab:red"
FAMILY = (4.0, 0.46)  # (alpha, b) of the case whose pdfs panel (a) shows, or the nearest


def tilted_cases(cases: Sequence[Case]) -> list[int]:
    """Indices of the PSD cases with a tilted slider; MissingInput if there are none."""
    index = [i for i, c in enumerate(cases) if c.is_psd and c.tilt is not None]
    if not index:
        raise MissingInput(
            "Fig. 11 needs runs with a slider free to tilt (--slider-dof tilt, "
            "or a campaign with slider_dof = \"tilt\"); the campaign has none"
        )
    return index


def fig11_tilt(cases: Sequence[Case]) -> tuple[Figure, dict]:
    """Fig. 11: the tilted slider's rest height against the fixed slider's d0.

    (a) pdfs of d0_tilde and d_tilt_tilde for the largest tilted case of the (alpha, b)
    nearest (4, 0.46), with the EVT + 1/2 laws of both; (b) their means (error bars: std
    over draws) against N with both predictions; (c) the tilt angles' std over the rms slope
    of the topographies, and the fraction of positions resting on three points.

    Returns
    -------
    Figure, dict
        Data: ``pdf`` of the shown case, ``points`` per case (N, means, spreads, angle
        spreads, support fractions) and the prediction ``lines`` over N.
    """
    index = tilted_cases(cases)
    nearest = cases[pick(cases, index, FAMILY)].key[:2]
    family = [i for i in index if np.allclose(cases[i].key[:2], nearest)]
    shown = cases[max(family, key=lambda i: cases[i].L_tilde)]
    points = [_point(cases[i]) for i in index]
    Ns = np.array([p["N"] for p in points])
    N = np.geomspace(max(Ns.min() / 2, 3.0), Ns.max() * 2, 40)
    lines = {
        "N": N,
        "fixed": [MaxGaussian(n, 0.5).mean() for n in N],
        "tilt": [tilt_prediction(n, 0.5)["mean"] for n in N],
    }
    fig = Figure(layout="constrained")
    ax_pdf, ax_mean, ax_angle = fig.subplots(1, 3)
    pdf = _pdf_panel(ax_pdf, shown)
    _mean_panel(ax_mean, points, lines)
    _angle_panel(ax_angle, points)
    for ax, panel in zip((ax_pdf, ax_mean, ax_angle), "abc"):
        ax.set_title(f"({panel})")
    ax_pdf.set_title(rf"(a) $\tilde L={shown.L_tilde:g}$")
    return fig, {
        "pdf": pdf,
        "points": points,
        "lines": lines,
        "units": "d0 and d_tilt in Rq*, angles over the rms slope (pi/2 Rq*/lambda0)",
    }


def _point(case: Case) -> dict:
    t = case.summary["tilt"]
    return {
        **dict(zip(("alpha", "b", "L_tilde"), case.key)),
        "N": case.N,
        "mean_d0": case.value("mean"),
        "mean_d0_spread": case.spread("mean"),
        "mean_tilt": t["mean"]["value"],
        "mean_tilt_spread": t["mean"]["spread"],
        "angle_std": float(np.mean(t["angle_std"])) / RMS_SLOPE,
        "three_points": t["support_fractions"]["3"],
    }


def _pdf_panel(ax, case: Case) -> dict:
    data = {"case": list(case.key)}
    for name, values, color in (
        ("fixed", case.d0, FIXED_COLOR),
        ("tilt", case.tilt["d_tilt"], TILT_COLOR),
    ):
        centres, density, _ = pooled_pdf(values, 40)
        ax.plot(
            centres,
            density,
            "o",
            ms=2.5,
            color=color,
            label=r"$\tilde d_0$" if name == "fixed" else r"$\tilde d_{\rm tilt}$",
        )
        data[name] = {"centres": centres.tolist(), "density": density.tolist()}
    y = np.linspace(*ax.get_xlim(), 200)
    evt = MaxGaussian(case.N, 0.5)
    ax.plot(y, evt.pdf(y), **{**EVT_HALF_STYLE, "color": FIXED_COLOR}, label="EVT + 1/2")
    p = tilt_prediction(case.N, 0.5)
    ax.axvline(p["mean"], color=TILT_COLOR, ls="--", lw=1.0, label="tilt limit + 1/2, mean")
    top = max(max(data[name]["density"]) for name in ("fixed", "tilt"))
    ax.set(xlabel=r"$\tilde d$", ylabel="pdf", ylim=(0, 1.75 * top))  # room for the legend
    inside_legend(ax, loc="upper right")
    return data


def _mean_panel(ax, points: list[dict], lines: dict) -> None:
    Ns = [p["N"] for p in points]
    for name, color, label in (
        ("d0", FIXED_COLOR, r"$\langle\tilde d_0\rangle$"),
        ("tilt", TILT_COLOR, r"$\langle\tilde d_{\rm tilt}\rangle$"),
    ):
        ax.errorbar(
            Ns,
            [p[f"mean_{name}"] for p in points],
            [p[f"mean_{name}_spread"] for p in points],
            fmt="o",
            ms=3,
            color=color,
            mec="black",
            mew=0.4,
            elinewidth=0.6,
            label=label,
        )
    ax.plot(lines["N"], lines["fixed"], color=FIXED_COLOR, ls="--", lw=1.0, label="EVT + 1/2")
    ax.plot(lines["N"], lines["tilt"], color=TILT_COLOR, ls="--", lw=1.0, label="tilt limit + 1/2")
    ax.set(xscale="log", xlabel=r"$N = (4/\pi)\,\tilde L^2$", ylabel=r"$\langle\tilde d\rangle$")
    log_ticks(ax.xaxis, lines["N"][0], lines["N"][-1])
    inside_legend(ax, loc="upper left")


def _angle_panel(ax, points: list[dict]) -> None:
    Ls = [p["L_tilde"] for p in points]
    ax.plot(
        Ls,
        [p["angle_std"] for p in points],
        "o",
        ms=3,
        color="0.3",
        mec="black",
        mew=0.4,
        label=r"$\sigma_\theta / \sigma_{\nabla z}$",
    )
    ax.set(
        xscale="log",
        yscale="log",
        xlabel=r"$\tilde L$",
        ylabel=r"$\sigma_\theta / \sigma_{\nabla z}$",
    )
    twin = ax.twinx()
    twin.plot(
        Ls,
        [p["three_points"] for p in points],
        "s",
        ms=3,
        mfc="none",
        color=TILT_COLOR,
        label="on 3 points",
    )
    twin.set(ylabel="fraction on 3 points", ylim=(0, 1.05))
    handles = ax.get_legend_handles_labels()[0] + twin.get_legend_handles_labels()[0]
    ax.legend(handles=handles, loc="lower left", frameon=True)
