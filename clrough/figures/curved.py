r"""Figs. 12-13 (new): curved sliders and smooth tips (issue 22, ``docs/curved.md``).

``d0_tilde`` in ``Rq*`` (the composite spectrum's for a slider unlike its track),
``R_tilde = R Rq*/lambda0**2``, ``k_tilde`` in cycles per lambda0, the PSD of ``d0_tilde``
one-sided in ``Rq*^2 lambda0``.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence

import numpy as np
from matplotlib.figure import Figure
from scipy import stats

from ..case import Case
from ..evt import FORMS, SliderForm, curved_predictions, predictions
from .select import MissingInput, analysis_at
from .style import (
    EC_STYLE,
    EVT_HALF_STYLE,
    EVT_STYLE,
    K_LABEL,
    MOMENT_LABELS,
    inside_legend,
    mark_wavenumber,
)

MOMENTS = ("mean", "std", "skew")
SHIFT_STYLE = {"color": "tab:blue", "ls": "-.", "lw": 1.1}
CURVES = {
    "EC curved": EC_STYLE,
    "EVT curved + EC shift": SHIFT_STYLE,
    "EVT+1/2 curved": EVT_HALF_STYLE,
    "EVT curved": EVT_STYLE,
}
SHIFTED = ("EVT+1/2 curved", "EVT curved + EC shift")  # the EVT's std and skewness
FLAT = {
    "Euler characteristic": ("EC, flat", EC_STYLE["color"]),
    "EVT+1/2": ("EVT + 1/2, flat", EVT_HALF_STYLE["color"]),
}  # the R_tilde -> oo limits
LINE_POINTS = 9  # R_tilde values of each theory line (each costs a few seconds)


def curved_cases(cases: Sequence[Case], figure: str, needed: int = 1) -> list[int]:
    """Indices of the PSD cases with a parabolic curved form and a radius; MissingInput
    if there are fewer than ``needed``."""
    index = [
        i
        for i, c in enumerate(cases)
        if c.is_psd
        and c.params.get("slider_radius")
        and c.params.get("slider_form", "flat") in FORMS[1:]
    ]
    if len(index) < needed:
        raise MissingInput(
            f"{figure} needs at least {needed} run(s) of a curved slider "
            "(--slider-form sphere|cylinder-x|cylinder-y with --slider-radius, "
            f"or a campaign with slider_form and R_tilde); the campaign has "
            f"{len(index)}"
        )
    return index


def _R(case: Case) -> float:
    return float(case.params["slider_radius"])


def _smooth(case: Case) -> bool:
    return case.params.get("slider_rq") == 0


def fig12_curved_moments(cases: Sequence[Case]) -> tuple[Figure, dict]:
    """Fig. 12: mean, std and skewness of d0_tilde against R_tilde, with the curved EC and
    EVT predictions for the most common (form, L_tilde) and the flat slider's as R -> oo.

    Points: each curved case's moments pooled over draws and positions, with error bars the
    standard error of the draws' own (``spread / sqrt(draws)``); open markers: a smooth
    slider (the stylus).

    Returns
    -------
    Figure, dict
        Data: ``points`` (form, L_tilde, R_tilde, smooth, each moment, its standard error),
        ``lines`` (R_tilde and each theory's moments) and ``flat`` (the flat predictions).
    """
    chosen = [cases[i] for i in curved_cases(cases, "Fig. 12")]
    points = [_point(c) for c in chosen]
    form, L_tilde = Counter((p["form"], p["L_tilde"]) for p in points).most_common(1)[0][0]
    Rs = np.array([p["R_tilde"] for p in points])
    R = np.geomspace(Rs.min() / 1.5, Rs.max() * 1.5, LINE_POINTS)
    rows = [curved_predictions(SliderForm.of(form, L_tilde, r)) for r in R]
    lines = {
        "R_tilde": R.tolist(),
        **{name: {k: [row[name][k] for row in rows] for k in MOMENTS} for name in CURVES},
    }
    flat = predictions(L_tilde=L_tilde)
    fig = Figure(layout="constrained")
    for ax, moment, panel in zip(fig.subplots(1, 3, sharex=True), MOMENTS, "abc"):
        for name, style in CURVES.items():
            if moment != "mean" and name in SHIFTED:
                continue  # the offsets move the mean only
            ax.plot(R, lines[name][moment], **style, label=name.replace("+1/2", " + 1/2"))
        for name, (label, color) in FLAT.items():
            ax.axhline(flat[name][moment], color=color, ls=":", lw=0.8, label=label)
        for smooth in (False, True):
            mine = [p for p in points if p["smooth"] == smooth]
            if mine:
                ax.errorbar(
                    [p["R_tilde"] for p in mine],
                    [p[moment] for p in mine],
                    [p[f"{moment}_se"] for p in mine],
                    fmt="o",
                    ms=3.5,
                    mfc="white" if smooth else "0.3",
                    mec="black",
                    mew=0.6,
                    ecolor="0.4",
                    elinewidth=0.6,
                    capsize=1.5,
                    label="smooth slider" if smooth else "simulation",
                )
        ax.set(
            xscale="log",
            xlabel=r"$\tilde R = R\,R_q^*/\lambda_0^2$",
            ylabel=MOMENT_LABELS[moment],
            title=f"({panel})",
        )
    handles, labels = fig.axes[0].get_legend_handles_labels()  # (a) draws every line
    fig.legend(
        handles,
        labels,
        loc="outside lower center",
        ncols=4,
        frameon=False,
        title=rf"{form}, $\tilde L$ = {L_tilde:g}",
    )
    return fig, {
        "points": points,
        "form": form,
        "L_tilde": L_tilde,
        "lines": lines,
        "flat": {name: flat[name] for name in FLAT},
        "units": "mean and std in Rq*, skewness dimensionless, R_tilde = R Rq*/lambda0^2",
    }


def _point(case: Case) -> dict:
    """A case's moments pooled over its draws and positions: the one-position marginal the
    theories predict (a draw's own std and skewness miss the spread of its mean, set by its
    slider's roughness near the apex, fixed along u)."""
    d0 = np.asarray(case.d0, dtype=np.float64)
    pooled = {
        "mean": float(d0.mean()),
        "std": float(d0.std()),
        "skew": float(stats.skew(d0, axis=None)),
    }
    se = 1.0 / np.sqrt(case.draws)
    return {
        "form": case.params["slider_form"],
        "L_tilde": case.L_tilde,
        "R_tilde": _R(case),
        "smooth": _smooth(case),
        "draws": case.draws,
        **pooled,
        **{f"{k}_se": case.spread(k) * se for k in MOMENTS},
    }


def fig13_tip_psd(
    cases: Sequence[Case], analyses: Sequence[dict | None] | None = None
) -> tuple[Figure, dict]:
    """Fig. 13: the PSD of d0_tilde for the sharpest tip (smallest R_tilde; a smooth slider
    first) against the flattest slider of the campaign (a flat case if any, else the largest
    R_tilde), with a k^-4 guide through the tip's tail and ks_tilde marked.

    Returns
    -------
    Figure, dict
        Data: per curve (``tip``, ``flat``) the case, ``k`` (cycles per lambda0), ``S``
        (one-sided, Rq*^2 lambda0) and the fitted tail exponent ``alpha_star``; ``guide``.
    """
    index = curved_cases(cases, "Fig. 13")
    tip = min(index, key=lambda i: (_R(cases[i]), not _smooth(cases[i])))
    flats = [i for i, c in enumerate(cases) if c.is_psd and not c.extras]
    others = [i for i in index if i != tip]
    if not flats and not others:
        raise MissingInput("Fig. 13 needs a flat slider or a second curved one beside the tip")
    flat = flats[0] if flats else max(others, key=lambda i: _R(cases[i]))
    fig = Figure(layout="constrained")
    ax = fig.subplots()
    data = {}
    for name, i, color in (("flat", flat, "0.55"), ("tip", tip, "tab:red")):
        result = analysis_at(cases, analyses, i)
        k, S = np.asarray(result["psd"]["k"])[1:], np.asarray(result["psd"]["S"])[1:]
        c = cases[i]
        label = (
            "flat"
            if not c.extras
            else (rf"$\tilde R$ = {_R(c):g}" + (", smooth" if _smooth(c) else ""))
        )
        ax.loglog(k, S, color=color, lw=0.8, label=label)
        data[name] = {
            "case": c.label,
            "k": k.tolist(),
            "S": S.tolist(),
            "alpha_star": result["spectral"]["alpha_star"]["value"],
        }
    k, S = np.asarray(data["tip"]["k"]), np.asarray(data["tip"]["S"])
    ks = cases[tip].ks_tilde
    tail = (k > ks / 2) & (k < 2 * ks)
    anchor = float(np.exp(np.mean(np.log(S[tail] * k[tail] ** 4)))) if tail.any() else None
    if anchor is not None:
        guide = k[k > ks / 4]
        ax.loglog(
            guide, anchor * guide**-4.0, color="black", ls="--", lw=0.9, label=r"$\tilde k^{-4}$"
        )
        data["guide"] = {"k": guide.tolist(), "S": (anchor * guide**-4.0).tolist()}
    mark_wavenumber(ax, ks, r"$\tilde k_s$", color="tab:red")
    ax.set(xlabel=K_LABEL, ylabel=r"$\mathcal{S}_{\tilde d_0\tilde d_0}(\tilde k)$")
    inside_legend(ax, loc="lower left")
    data["ks_tilde"] = ks
    data["units"] = "k in cycles per lambda0, S one-sided in Rq*^2 lambda0"
    return fig, data
