"""How the figures look: resolution, line styles, axis labels, legend and tick helpers.

Campaign points share one encoding in every figure: marker area grows as b decreases, grey
level lightens as alpha decreases (:func:`marker_styles`, :func:`style_handles`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.axis import Axis
from matplotlib.legend import Legend
from matplotlib.lines import Line2D
from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

from ..case import Case

DPI = 150
EVT_STYLE = {"color": "black", "ls": "-", "lw": 1.3}
EVT_HALF_STYLE = {"color": "black", "ls": "--", "lw": 1.3}
EC_STYLE = {"color": "tab:red", "ls": "-", "lw": 1.5}
GUMBEL_STYLE = {"color": "0.45", "ls": ":", "lw": 1.5}
PREUMONT_COLORS = ("tab:blue", "tab:cyan")
LAW_STYLE = {"color": "tab:red", "ls": "-", "lw": 1.3}
EQUALITY_STYLE = {"color": "black", "ls": "-", "lw": 1.0}
SIZE_COLORS = ("tab:blue", "tab:orange")
U_LABEL = r"$\tilde u = u/\lambda_0$"
D0_LABEL = r"$\tilde d_0 = d_0/R_q^*$"
K_LABEL = r"$\tilde k$ (cycles per $\lambda_0$)"
MOMENT_LABELS = {"mean": r"$\langle\tilde d_0\rangle$ ($R_q^*$)",
                 "std": r"$\sigma_{\tilde d_0}$ ($R_q^*$)", "skew": r"$sk_{\tilde d_0}$"}


def case_label(alpha: float, b: float, L_tilde: float | None = None) -> str:
    r"""``alpha = .., b = ..`` and, when given, ``L_tilde = ..`` (lambda0), as mathtext."""
    label = rf"$\alpha$ = {alpha:g}, b = {b:g}"
    return label if L_tilde is None else rf"{label}, $\tilde L$ = {L_tilde:.3g}"


def marker_styles(cases: Sequence[Case]) -> tuple[np.ndarray, list[str]]:
    """Marker area (points**2, grows as b decreases) and grey level (lighter for lower alpha)."""
    alphas = np.array([c.alpha for c in cases], float)
    bs = np.array([c.b for c in cases], float)
    sizes = 25.0 + 95.0 * (1.0 - _unit(bs))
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
            handles.append(Line2D([], [], ls="", marker="o", ms=7, mfc=grey, mec="black",
                                  label=rf"$\alpha$ = {a:g}"))
    for c, size in sorted(zip(cases, sizes), key=lambda t: t[0].b):
        b = c.b
        if ("b", b) not in seen:
            seen.add(("b", b))
            handles.append(Line2D([], [], ls="", marker="o", ms=math.sqrt(size), mfc="white",
                                  mec="black", label=f"b = {b:g}"))
    return handles


def scatter(ax: Axes, x: Sequence[float], y: Sequence[float], yerr: Sequence[float],
            cases: Sequence[Case], filled: bool = True) -> None:
    """Campaign points with error bars ``yerr``, sized by b and grey by alpha.

    ``filled=False`` draws open markers, their edges grey by alpha.
    """
    sizes, greys = marker_styles(cases)
    ax.errorbar(x, y, yerr=yerr, fmt="none", ecolor="0.3", elinewidth=0.8, capsize=2, zorder=2)
    face = greys if filled else "none"
    edge = "black" if filled else greys
    ax.scatter(x, y, s=sizes, c=face, edgecolors=edge, linewidths=0.8, zorder=3)


def mark_wavenumber(ax: Axes, k: float, label: str, color: str = "0.5",
                    label_color: str = "black") -> None:
    """A dotted vertical line at wavenumber ``k`` with ``label`` just above the axes."""
    ax.axvline(k, color=color, ls=":", lw=1)
    ax.text(k, 1.01, label, transform=ax.get_xaxis_transform(), ha="center", va="bottom",
            color=label_color, fontsize=11)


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


def outside_legend(ax: Axes, **kw: Any) -> Legend:
    """The legend of ``ax`` right of it, vertically centred, without a frame."""
    return ax.legend(loc="center left", bbox_to_anchor=(1.02, 0.5), frameon=False, **kw)
