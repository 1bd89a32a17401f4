r"""Figs. 8-10: the spectrum of d0_tilde(u_tilde) and its fitted parameters against the paper.

Wavenumbers ``k_tilde`` in cycles per lambda0, ``lambda0*`` in lambda0, the PSD of
``d0_tilde`` one-sided in ``Rq*^2 lambda0``; the paper's laws f1, f2 and
``delta* = 0.38 delta_z^2 + 0.58`` from :mod:`clrough.analysis`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.axes import Axes
from matplotlib.colors import to_rgba
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from .. import analysis
from ..case import Case
from .select import analysis_at, pick, psd_cases
from .style import (
    EQUALITY_STYLE,
    FACE_ALPHA,
    K_LABEL,
    LAW_STYLE,
    case_label,
    inside_legend,
    mark_wavenumber,
    scatter,
    style_handles,
)

SPECTRAL_PARAMETERS = ("kl_star_variance", "kl_star_paper", "delta_star", "lambda0_star")


def fig8_psd_d0(
    cases: Sequence[Case], analyses: Sequence[dict | None] | None = None
) -> tuple[Figure, dict]:
    """Fig. 8: PSD of d0_tilde with the fitted plateau + k^-4 model and ks_tilde marked.

    The case nearest the paper's (alpha = 3.6, b = 0.1), the largest L_tilde first. The
    model is Eq. k-4 with ``kl*`` fitted with its zeroth moment tied to the variance.

    Parameters
    ----------
    cases : sequence of Case
    analyses : sequence of dict, optional
        The analysis of each case (``analyses_of``; computed if not given).

    Returns
    -------
    Figure, dict
        Data: ``k`` (cycles per lambda0), ``S`` (one-sided, Rq*^2 lambda0), the model,
        ``kl_star``, its plateau ``S0_star`` and ``ks_tilde``.
    """
    i = pick(cases, psd_cases(cases, "Fig. 8"), (3.6, 0.1))
    case, result = cases[i], analysis_at(cases, analyses, i)
    alpha, b, L_tilde = case.key
    k, S = np.asarray(result["psd"]["k"])[1:], np.asarray(result["psd"]["S"])[1:]
    kl = result["spectral"]["kl_star_variance"]["value"]
    sigma2 = float(np.mean(np.asarray(case.d0, float).var(axis=1)))
    S0 = float(analysis.plateau_level(kl, sigma2))
    model = analysis.model_psd(k, kl, S0)
    ks = case.ks_tilde
    alpha_star = result["spectral"]["alpha_star"]["value"]
    fig = Figure(layout="constrained")
    ax = fig.subplots()
    ax.loglog(k, S, color="0.45", lw=0.7, label="simulation (Welch)")
    ax.loglog(k, model, color="black", lw=1.1, label=r"plateau + $\tilde k^{-4}$ fit")
    for value, name, color in ((kl, r"$\tilde k_l^*$", "black"), (ks, r"$\tilde k_s$", "tab:red")):
        mark_wavenumber(ax, value, name, color=color, label_color=color)
    ax.plot([], [], ls="", label=rf"tail exponent $\alpha^*$ = {alpha_star:.2f}")
    ax.set(xlabel=K_LABEL, ylabel=r"$\mathcal{S}_{\tilde d_0\tilde d_0}(\tilde k)$")
    inside_legend(ax, loc="lower left", title=case_label(alpha, b, L_tilde))
    return fig, {
        "alpha": alpha,
        "b": b,
        "L_tilde": L_tilde,
        "k": k,
        "S": S,
        "model": model,
        "kl_star": kl,
        "S0_star": S0,
        "ks_tilde": ks,
        "alpha_star": alpha_star,
        "sidedness": "one-sided",
        "units": "k in cycles per lambda0, S in Rq*^2 lambda0",
    }


def _spectral_point(case: Case, result: dict) -> dict:
    """A case's (alpha, b, L_tilde), delta_z, fitted spectral parameters with their spreads
    and the paper's laws (``law_*``) at its parameters."""
    spectral = result["spectral"]
    point = dict(zip(("alpha", "b", "L_tilde"), case.key))
    point["delta_z"] = case.delta_z
    for name in SPECTRAL_PARAMETERS:
        point[name], point[f"{name}_spread"] = spectral[name]["value"], spectral[name]["spread"]
    point.update({f"law_{k}": v for k, v in result["laws"].items()})
    return point


def _spectral_points(
    cases: Sequence[Case], analyses: Sequence[dict | None] | None, figure: str
) -> tuple[list[Case], list[dict]]:
    """The PSD-model cases (at least two) and their :func:`_spectral_point`."""
    index = psd_cases(cases, figure, needed=2)
    points = [_spectral_point(cases[i], analysis_at(cases, analyses, i)) for i in index]
    return [cases[i] for i in index], points


def _equality(ax: Axes, values: Sequence[float]) -> None:
    """The line y = x over the span of ``values``, padded by a tenth."""
    lo, hi = min(values), max(values)
    pad = 0.1 * (hi - lo) if hi > lo else 0.1 * abs(hi)
    ax.plot([lo - pad, hi + pad], [lo - pad, hi + pad], label="equality", **EQUALITY_STYLE)


def fig9_kl_star(
    cases: Sequence[Case], analyses: Sequence[dict | None] | None = None
) -> tuple[Figure, dict]:
    """Fig. 9: simulated kl* against the paper's f1(b, L_tilde), with the equality line.

    The paper's f1 is in units of ``2 pi / lambda0``: kl* (cycles per lambda0) is plotted
    divided by ``2 pi`` (the data stay in cycles per lambda0).

    Filled markers: ``kl*`` with the default zeroth-moment tie (variance); open markers: the
    paper's literal tie. Error bars: standard deviation of the per-draw fits.

    Parameters
    ----------
    cases : sequence of Case
        At least two runs of the PSD model.
    analyses : sequence of dict, optional
        The analysis of each case (``analyses_of``; computed if not given).

    Returns
    -------
    Figure, dict
        Data: ``points`` with ``law_kl_star_f1``, ``kl_star_variance``, ``kl_star_paper`` and
        spreads (cycles per lambda0).
    """
    chosen, points = _spectral_points(cases, analyses, "Fig. 9")
    f1 = [p["law_kl_star_f1"] for p in points]
    fig = Figure(layout="constrained")
    ax = fig.subplots()
    paper = 1 / (2 * np.pi)  # cycles per lambda0 -> the paper's unit, 2 pi / lambda0
    for name, filled in (("kl_star_variance", True), ("kl_star_paper", False)):
        scatter(
            ax,
            f1,
            [paper * p[name] for p in points],
            [paper * p[f"{name}_spread"] for p in points],
            chosen,
            filled=filled,
        )
    _equality(
        ax, f1 + [paper * p[n] for p in points for n in ("kl_star_variance", "kl_star_paper")]
    )
    ax.set(
        xlabel=r"$f_1(b, \tilde L)$", ylabel=r"simulated $\tilde k_l^*/2\pi$"
    )  # the caption says why (no unit)
    handles = [
        Line2D([], [], **EQUALITY_STYLE, label="equality"),
        Line2D(
            [],
            [],
            ls="",
            marker="o",
            ms=5,
            mfc=to_rgba("0.4", FACE_ALPHA),
            mec="black",
            mew=0.5,
            label="zeroth moment = variance",
        ),
        Line2D(
            [],
            [],
            ls="",
            marker="o",
            ms=5,
            mfc="none",
            mec="0.4",
            mew=0.6,
            label="paper's literal $S_0^*$",
        ),
    ]
    fig.legend(
        handles=handles + style_handles(chosen), loc="outside lower center", ncols=2, frameon=False
    )
    return fig, {"points": points, "units": "cycles per lambda0"}


def fig10_spectral(
    cases: Sequence[Case], analyses: Sequence[dict | None] | None = None
) -> tuple[Figure, dict]:
    """Fig. 10: (a) delta* against delta_z with the paper's law; (b) lambda0* against f2.

    ``cases`` and ``analyses`` as for :func:`fig9_kl_star`.

    Returns
    -------
    Figure, dict
        Data: ``points`` with ``delta_z``, ``delta_star``, ``law_delta_star``,
        ``lambda0_star`` and ``law_lambda0_star_f2`` (lambda0), with spreads; the law curve.
    """
    chosen, points = _spectral_points(cases, analyses, "Fig. 10")
    fig = Figure(layout="constrained")
    ax_d, ax_l = fig.subplots(1, 2)
    delta = np.linspace(0, 1, 101)
    law = analysis.delta_star_law(delta)
    ax_d.plot(delta, law, label=r"$0.38\,\delta_z^2 + 0.58$", **LAW_STYLE)
    scatter(
        ax_d,
        [p["delta_z"] for p in points],
        [p["delta_star"] for p in points],
        [p["delta_star_spread"] for p in points],
        chosen,
    )
    ax_d.set(xlabel=r"$\delta_z$", ylabel=r"$\delta^*$", xlim=(0, 1), title="(a)")
    inside_legend(ax_d, loc="upper left")
    f2 = [p["law_lambda0_star_f2"] for p in points]
    _equality(ax_l, f2 + [p["lambda0_star"] for p in points])
    scatter(
        ax_l,
        f2,
        [p["lambda0_star"] for p in points],
        [p["lambda0_star_spread"] for p in points],
        chosen,
    )
    ax_l.set(xlabel=r"$f_2(\delta_z, \tilde L)$", ylabel=r"$\tilde\lambda_0^*$", title="(b)")
    inside_legend(ax_l, loc="upper left")
    fig.legend(handles=style_handles(chosen), loc="outside right center", frameon=False)
    return fig, {
        "points": points,
        "law_delta_z": delta,
        "law_delta_star": law,
        "units": "lambda0* in lambda0, delta dimensionless",
    }
