"""How the figures look: print style, line styles, axis labels, legend and tick helpers.

Figures are drawn for a journal page: one column (:data:`WIDTHS` ``"single"``, 3.4 in) or
two (``"double"``, 7 in) wide, 7-8 pt text, saved at 300 dpi with TrueType (Type 42) fonts
in PDF and PostScript. These settings apply only inside :func:`journal_style`, never to the
caller's ``matplotlib.rcParams``. Every quantity drawn is dimensionless (``d0_tilde`` in Rq*,
lengths in lambda0, heights in Rq): axis labels name the scaling, never a unit.

Campaign points share one encoding in every figure: marker area grows as b decreases, grey
level lightens as alpha decreases (:func:`marker_styles`, :func:`style_handles`); faces are
semi-transparent with black edges, so that overlapping points stay apart.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from contextlib import AbstractContextManager
from typing import Any, Literal

import matplotlib as mpl
import numpy as np
from matplotlib.colors import to_rgba
from matplotlib.axes import Axes
from matplotlib.axis import Axis
from matplotlib.legend import Legend
from matplotlib.lines import Line2D
from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

from ..case import Case

DPI = 300
Width = Literal["single", "double"]
WIDTHS: dict[str, float] = {"single": 3.4, "double": 7.0}
"""Figure widths, inches: one journal column and the full page."""
PRINT_RC: dict[str, Any] = {
    "savefig.dpi": DPI,
    "pdf.fonttype": 42,
    "ps.fonttype": 42,
    "font.size": 8,
    "axes.titlesize": 8,
    "axes.labelsize": 8,
    "xtick.labelsize": 7,
    "ytick.labelsize": 7,
    "legend.fontsize": 7,
    "legend.title_fontsize": 7,
    "axes.linewidth": 0.6,
    "lines.linewidth": 1.0,
    "lines.markersize": 4,
    "xtick.major.width": 0.6,
    "ytick.major.width": 0.6,
    "xtick.minor.width": 0.4,
    "ytick.minor.width": 0.4,
    "xtick.major.size": 3,
    "ytick.major.size": 3,
    "xtick.minor.size": 1.5,
    "ytick.minor.size": 1.5,
    "patch.linewidth": 0.6,
    "legend.framealpha": 0.85,
    "legend.edgecolor": "0.7",
    "legend.fancybox": False,
    "legend.borderaxespad": 0.4,
    "legend.handlelength": 1.8,
    "legend.labelspacing": 0.3,
    "axes.titlepad": 4,
    "figure.constrained_layout.h_pad": 0.02,
    "figure.constrained_layout.w_pad": 0.02,
}
"""The print settings :func:`journal_style` applies."""
FACE_ALPHA = 0.75
EVT_STYLE = {"color": "black", "ls": "-", "lw": 1.0}
EVT_HALF_STYLE = {"color": "black", "ls": "--", "lw": 1.0}
EC_STYLE = {"color": "tab:red", "ls": "-", "lw": 1.1}
GUMBEL_STYLE = {"color": "0.45", "ls": ":", "lw": 1.2}
PREUMONT_COLORS = ("tab:blue", "tab:cyan")
LAW_STYLE = {"color": "tab:red", "ls": "-", "lw": 1.0}
EQUALITY_STYLE = {"color": "black", "ls": "-", "lw": 0.8}
SIZE_COLORS = ("tab:blue", "tab:orange")
U_LABEL = r"$\tilde u = u/\lambda_0$"
D0_LABEL = r"$\tilde d_0 = d_0/R_q^*$"
K_LABEL = r"$\tilde k = k\,\lambda_0$"
MOMENT_LABELS = {
    "mean": r"$\langle\tilde d_0\rangle$",
    "std": r"$\sigma_{\tilde d_0}$",
    "skew": r"$sk_{\tilde d_0}$",
}


def journal_style(
    width: Width | None = None, height: float | None = None
) -> AbstractContextManager:
    """A context in which figures are made and saved for print (:data:`PRINT_RC`).

    Parameters
    ----------
    width : {"single", "double"}, optional
        With ``height`` (inches), the size of the figures made in the context
        (``figure.figsize``); unchanged if not given.
    height : float, optional

    Returns
    -------
    context manager
        :func:`matplotlib.rc_context`: ``matplotlib.rcParams`` are restored on leaving it.
    """
    rc = dict(PRINT_RC)
    if width is not None and height is not None:
        rc["figure.figsize"] = (WIDTHS[width], height)
    return mpl.rc_context(rc)


def case_label(alpha: float, b: float, L_tilde: float | None = None) -> str:
    r"""``alpha = .., b = ..`` and, when given, ``L_tilde = ..`` (lambda0), as mathtext."""
    label = rf"$\alpha$ = {alpha:g}, b = {b:g}"
    return label if L_tilde is None else rf"{label}, $\tilde L$ = {L_tilde:.3g}"


def marker_styles(cases: Sequence[Case]) -> tuple[np.ndarray, list[str]]:
    """Marker area (points**2, grows as b decreases) and grey level (lighter for lower alpha)."""
    alphas = np.array([c.alpha for c in cases], float)
    bs = np.array([c.b for c in cases], float)
    sizes = 10.0 + 30.0 * (1.0 - _unit(bs))
    greys = [str(round(0.7 * (1.0 - a), 3)) for a in _unit(alphas)]
    return sizes, greys


def _unit(x: np.ndarray) -> np.ndarray:
    """``x`` mapped linearly onto [0, 1]; 0.5 everywhere when all values are equal."""
    span = x.max() - x.min()
    return np.full(x.shape, 0.5) if span == 0 else (x - x.min()) / span


def style_handles(cases: Sequence[Case]) -> list[Line2D]:
    """Legend handles of the grey levels (alpha) and marker sizes (b) of ``cases``."""
    sizes, greys = marker_styles(cases)
    handles, seen = [], set()
    for c, grey in sorted(zip(cases, greys), key=lambda t: t[0].alpha):
        a = c.alpha
        if ("a", a) not in seen:
            seen.add(("a", a))
            handles.append(
                Line2D(
                    [],
                    [],
                    ls="",
                    marker="o",
                    ms=5,
                    mfc=to_rgba(grey, FACE_ALPHA),
                    mec="black",
                    mew=0.5,
                    label=rf"$\alpha$ = {a:g}",
                )
            )
    for c, size in sorted(zip(cases, sizes), key=lambda t: t[0].b):
        b = c.b
        if ("b", b) not in seen:
            seen.add(("b", b))
            handles.append(
                Line2D(
                    [],
                    [],
                    ls="",
                    marker="o",
                    ms=math.sqrt(size),
                    mfc="white",
                    mec="black",
                    mew=0.5,
                    label=f"b = {b:g}",
                )
            )
    return handles


def scatter(
    ax: Axes,
    x: Sequence[float],
    y: Sequence[float],
    yerr: Sequence[float],
    cases: Sequence[Case],
    filled: bool = True,
) -> None:
    """Campaign points with error bars ``yerr``, sized by b and grey by alpha.

    Filled faces are semi-transparent (:data:`FACE_ALPHA`) with black edges, so that points
    drawn over each other stay apart; ``filled=False`` draws open markers, their edges grey
    by alpha.
    """
    sizes, greys = marker_styles(cases)
    ax.errorbar(
        x,
        y,
        yerr=yerr,
        fmt="none",
        ecolor="0.45",
        elinewidth=0.5,
        capsize=1.5,
        capthick=0.5,
        zorder=2,
    )
    face = [to_rgba(g, FACE_ALPHA) for g in greys] if filled else "none"
    edge = "black" if filled else greys
    ax.scatter(x, y, s=sizes, facecolors=face, edgecolors=edge, linewidths=0.6, zorder=3)


def mark_wavenumber(
    ax: Axes, k: float, label: str, color: str = "0.5", label_color: str = "black"
) -> None:
    """A dotted vertical line at wavenumber ``k`` with ``label`` just above the axes."""
    ax.axvline(k, color=color, ls=":", lw=0.8)
    ax.text(
        k,
        1.01,
        label,
        transform=ax.get_xaxis_transform(),
        ha="center",
        va="bottom",
        color=label_color,
    )


def log_ticks(axis: Axis, lo: float, hi: float) -> None:
    """Labels at 1, 2, 5 x 10**n on a log axis from ``lo`` to ``hi`` (under three decades)."""
    if hi / lo < 1e3:
        axis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))
        axis.set_major_formatter(FuncFormatter(_power_label))
    axis.set_minor_formatter(NullFormatter())


def _power_label(x: float, _) -> str:
    """``m x 10^e`` (``10^e`` when m = 1), for log-axis tick labels."""
    mantissa, exponent = f"{x:.0e}".split("e")
    power = f"10^{{{int(exponent)}}}"
    return f"${power}$" if mantissa == "1" else rf"${mantissa}\times{power}$"


def inside_legend(ax: Axes, loc: str = "best", **kw: Any) -> Legend:
    """The legend of ``ax`` inside it at ``loc``, on a semi-opaque white frame over the data."""
    legend = ax.legend(loc=loc, frameon=True, **kw)
    legend.set_zorder(5)
    return legend
