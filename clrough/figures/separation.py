r"""Figs. 5-7: the separation d0_tilde of the runs, its pdfs and its moments against theory.

``d0_tilde`` in ``Rq* = sqrt(2) Rq``, ``u_tilde`` and ``L_tilde`` in lambda0,
``N = (4/pi) L_tilde**2``.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from ..case import Case
from ..evt import GUMBEL_SKEWNESS, EulerCharacteristic, MaxGaussian, preumont, preumont_kappas
from ..summary import MOMENTS
from .select import analysis_at, pick, psd_cases, two_sizes
from .style import (
    D0_LABEL,
    EC_STYLE,
    EVT_HALF_STYLE,
    EVT_STYLE,
    GUMBEL_STYLE,
    MOMENT_LABELS,
    PREUMONT_COLORS,
    SIZE_COLORS,
    U_LABEL,
    case_label,
    inside_legend,
    log_ticks,
    scatter,
    style_handles,
)

FIG6_SHAPE = (3.2, 0.46)
"""The paper's Fig. 6 shape (alpha, b): Fig. 6 draws the campaign's (alpha, b) nearest it
(:func:`~clrough.figures.select.two_sizes`)."""


def contact_jumps(contacts: np.ndarray, min_jump: float) -> np.ndarray:
    """Positions p where the contact point jumps from p - 1 by more than ``min_jump``.

    Parameters
    ----------
    contacts : int array (positions, 2)
        Slider (i, j) of the contact point at each position.
    min_jump : float
        Grid steps. While the slider rides one asperity the contact point moves by at most
        about one step per position; a switch to another asperity (a cusp of d0) jumps far.
    """
    step = np.hypot(*np.diff(np.asarray(contacts, float), axis=0).T)
    return np.flatnonzero(step > min_jump) + 1


def fig5_trace(
    cases: Sequence[Case], draw: int = 0, zoom_width: float = 4.0
) -> tuple[Figure, dict]:
    """Fig. 5: a d0_tilde(u_tilde) trace with an inset zoomed on the cusps.

    The case closest to the paper's (alpha = 4, b = 0.46) with the largest L_tilde is drawn;
    when it carries ``contacts``, the positions where the contact point jumps to another
    asperity (by more than ``max(2, lambda0/4)`` grid steps; see ``contact_jumps``) are marked.

    Parameters
    ----------
    cases : sequence of Case
    draw : int
        Which draw.
    zoom_width : float
        Width of the inset, lambda0 (at most a fifth of the trace).

    Returns
    -------
    Figure, dict
        Data: ``u`` (lambda0), ``d0`` (Rq*), the zoom window and the contact jumps.
    """
    case = cases[pick(cases, psd_cases(cases, "Fig. 5"), (4.0, 0.46))]
    alpha, b, L_tilde = case.key
    trace, u = np.asarray(case.d0[draw], float), case.u
    width = min(zoom_width, u[-1] / 5)
    lo = u[-1] / 2 - width / 2
    window = (u >= lo) & (u <= lo + width)
    min_jump = max(2.0, 0.25 / case.dU)
    jumps = None if case.contacts is None else contact_jumps(case.contacts[draw], min_jump)
    fig = Figure(layout="constrained")
    ax = fig.subplots()
    ax.plot(u, trace, color="black", lw=0.6)
    span = trace.max() - trace.min()
    ax.set_ylim(trace.min() - 0.05 * span, trace.max() + 1.3 * span)
    ax.set(
        xlim=(0, u[-1]),
        xlabel=U_LABEL,
        ylabel=D0_LABEL,
        title=f"{case_label(alpha, b, L_tilde)}, draw {draw}",
    )
    _draw_zoom(ax, u, trace, window, jumps)
    data = {
        "alpha": alpha,
        "b": b,
        "L_tilde": L_tilde,
        "draw": draw,
        "u": u,
        "d0": trace,
        "zoom": [float(lo), float(lo + width)],
        "contact_jumps": None if jumps is None else jumps.tolist(),
        "min_jump_steps": min_jump,
        "units": "u in lambda0, d0 in Rq*",
    }
    return fig, data


def _draw_zoom(
    ax: Axes, u: np.ndarray, trace: np.ndarray, window: np.ndarray, jumps: np.ndarray | None
) -> None:
    """The inset of Fig. 5: the trace over ``window`` (bool mask), with the contact jumps in it."""
    inset = ax.inset_axes((0.25, 0.56, 0.5, 0.4))
    inset.plot(u[window], trace[window], color="black", lw=0.7, marker=".", ms=1.5)
    if jumps is not None:
        shown = jumps[window[jumps]]
        inset.plot(
            u[shown],
            trace[shown],
            ls="",
            marker="v",
            color="tab:red",
            mec="black",
            mew=0.3,
            ms=3.5,
            label=r"contact jumps > $\lambda_0/4$",
        )
        low, high = trace[window].min(), trace[window].max()
        inset.set_ylim(low - 0.05 * (high - low), high + 0.35 * (high - low))
        inside_legend(inset, loc="upper right", fontsize=6)
    inset.tick_params(labelsize=6)
    ax.indicate_inset_zoom(inset, edgecolor="0.4")


def fig6_pdfs(
    cases: Sequence[Case], analyses: Sequence[dict | None] | None = None
) -> tuple[Figure, dict]:
    """Fig. 6: pdfs of d0_tilde for two slider sizes, with the EVT (+1/2) and EC pdfs.

    Parameters
    ----------
    cases : sequence of Case
        Needs two L_tilde of the same (alpha, b); the pair nearest (3.2, 0.46) is drawn.
    analyses : sequence of dict, optional
        The analysis of each case (``analyses_of``; computed if not given).

    Returns
    -------
    Figure, dict
        Data per size: ``centres, density, error`` (the analysis' pooled pdf), the theory
        grid ``x`` (Rq*) with ``evt_half_pdf`` and ``ec_pdf`` (1/Rq*).
    """
    pair = two_sizes(cases, psd_cases(cases, "Fig. 6"), FIG6_SHAPE, "Fig. 6")
    fig = Figure(layout="constrained")
    ax = fig.subplots()
    sizes = [
        _draw_size_pdf(ax, cases[i], analysis_at(cases, analyses, i)["pdf"], color)
        for i, color in zip(pair, SIZE_COLORS)
    ]
    handles, _ = ax.get_legend_handles_labels()
    handles += [
        Line2D([], [], color="black", ls="--", label=r"EVT + $\frac{1}{2}$"),
        Line2D([], [], color="black", ls=":", lw=1.2, label="Euler characteristic"),
    ]
    ax.set(xlabel=D0_LABEL, ylabel=r"pdf of $\tilde d_0$", ylim=(0, None))
    alpha, b, _ = cases[pair[0]].key
    fig.legend(
        handles=handles,
        loc="outside upper center",
        ncols=2,
        frameon=False,
        title=case_label(alpha, b),
    )
    return fig, {"alpha": alpha, "b": b, "sizes": sizes, "units": "d0 in Rq*, pdf in 1/Rq*"}


def _draw_size_pdf(ax: Axes, case: Case, pdf: dict, color: str) -> dict:
    """One size of Fig. 6: the pooled pdf with its errors, EVT + 1/2 and EC; its data."""
    L_tilde, N = case.L_tilde, case.N
    c = np.asarray(pdf["centres"])
    x = np.linspace(c[0] - 0.5, c[-1] + 0.5, 400)
    evt = MaxGaussian(N, offset=0.5).pdf(x)
    ec = EulerCharacteristic(L_tilde).pdf(x)
    ax.errorbar(
        c,
        pdf["density"],
        yerr=pdf["error"],
        fmt="o",
        ms=3,
        color=color,
        mec="black",
        mew=0.4,
        elinewidth=0.6,
        capsize=0,
        alpha=0.85,
        label=rf"$\tilde L$ = {L_tilde:.3g} (N = {N:.4g})",
    )
    ax.plot(x, evt, color=color, ls="--", lw=1.0)
    ax.plot(x, ec, color=color, ls=":", lw=1.2)
    return {"L_tilde": L_tilde, "N": N, **pdf, "x": x, "evt_half_pdf": evt, "ec_pdf": ec}


def fig7_moments(cases: Sequence[Case]) -> tuple[Figure, dict]:
    """Fig. 7: mean, std and skewness of d0_tilde against N, with every theory.

    Points are the cases' ``value`` (mean over draws) with error bars ``spread``
    (standard deviation over draws).

    Parameters
    ----------
    cases : sequence of Case
        At least one run of the PSD model.

    Returns
    -------
    Figure, dict
        Data: ``points`` (alpha, b, L_tilde, N, delta_z and each moment with its spread) and
        the theory ``lines`` over ``N``.
    """
    chosen = [cases[i] for i in psd_cases(cases, "Fig. 7")]
    points = [_moment_point(c) for c in chosen]
    Ns = np.array([p["N"] for p in points])
    N = np.geomspace(Ns.min() / 2, Ns.max() * 2, 40)
    deltas = [p["delta_z"] for p in points]
    lines = _theory_lines(N, min(deltas), max(deltas))
    fig = Figure(layout="constrained")
    axes = fig.subplots(1, 3, sharex=True)
    theory = {}
    for ax, moment, panel in zip(axes, MOMENTS, "abc"):
        _draw_theory(ax, moment, N, lines)
        scatter(
            ax, Ns, [p[moment] for p in points], [p[f"{moment}_spread"] for p in points], chosen
        )
        ax.set(
            xscale="log",
            ylabel=MOMENT_LABELS[moment],
            title=f"({panel})",
            xlabel=r"$N = (4/\pi)\,\tilde L^2$",
        )
        log_ticks(ax.xaxis, N[0], N[-1])
        theory.update(zip(*reversed(ax.get_legend_handles_labels())))
    handles = list(theory.values()) + style_handles(chosen)
    rows = max(2, -(-len(handles) // 7))  # at most 7 columns fit the page
    fig.legend(
        handles=handles,
        loc="outside lower center",
        ncols=-(-len(handles) // rows),
        frameon=False,
        columnspacing=1.2,
    )
    return fig, {
        "points": points,
        "N": N,
        "lines": lines,
        "units": "mean and std in Rq*, skewness dimensionless",
    }


def _moment_point(case: Case) -> dict:
    """A case's (alpha, b, L_tilde), N, delta_z and each moment (Rq*) with its spread."""
    return {
        **dict(zip(("alpha", "b", "L_tilde"), case.key)),
        "N": case.N,
        "delta_z": case.delta_z,
        **{k: case.value(k) for k in MOMENTS},
        **{f"{k}_spread": case.spread(k) for k in MOMENTS},
    }


def _theory_lines(N: np.ndarray, delta_min: float, delta_max: float) -> dict:
    """EVT, EVT + 1/2, Euler characteristic, Gumbel and Preumont (two delta) over ``N``.

    Returns
    -------
    dict
        ``{theory: {moment: values}}`` (Rq*; Gumbel: its skewness); Preumont per delta,
        None where ``N min(kappa_u, kappa_alpha) <= 1`` (outside his approximation).
    """
    evt = [MaxGaussian(n).summary() for n in N]
    lines = {"EVT": {k: [r[k] for r in evt] for k in MOMENTS}}
    lines["EVT+1/2"] = {**lines["EVT"], "mean": [r["mean"] + 0.5 for r in evt]}
    ec = [EulerCharacteristic(float(np.sqrt(np.pi * n / 4))).summary() for n in N]
    lines["Euler characteristic"] = {k: [r[k] for r in ec] for k in MOMENTS}
    lines["Gumbel skewness"] = GUMBEL_SKEWNESS
    lines["Preumont"] = {}
    for delta in sorted({delta_min, delta_max}):
        valid = N * min(preumont_kappas(delta)) > 1
        values = [preumont(n, delta) if ok else (None, None) for n, ok in zip(N, valid)]
        lines["Preumont"][f"{delta:.4g}"] = {
            "mean": [v[0] for v in values],
            "std": [v[1] for v in values],
        }
    return lines


def _draw_theory(ax: Axes, moment: str, N: np.ndarray, lines: dict) -> None:
    """The theory ``lines`` of one moment of Fig. 7."""
    ax.plot(N, lines["EVT"][moment], label="EVT", **EVT_STYLE)
    if moment == "mean":
        ax.plot(N, lines["EVT+1/2"]["mean"], label=r"EVT + $\frac{1}{2}$", **EVT_HALF_STYLE)
    ax.plot(N, lines["Euler characteristic"][moment], label="Euler characteristic", **EC_STYLE)
    if moment == "skew":
        ax.axhline(lines["Gumbel skewness"], label="Gumbel (= Preumont)", **GUMBEL_STYLE)
        return
    for (delta, values), color in zip(lines["Preumont"].items(), PREUMONT_COLORS):
        y = np.array([np.nan if v is None else v for v in values[moment]])
        ax.plot(
            N, y, color=color, ls="-.", lw=1.0, label=rf"Preumont, $\delta_z$ = {float(delta):.2f}"
        )
