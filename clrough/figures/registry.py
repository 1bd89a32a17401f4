"""The figures, in order: each one's name, caption, maker and the inputs its maker takes.

:data:`FIGURES` is the one list of figures: :func:`clrough.figures.make_figures` renders it
and :mod:`clrough.report` takes its captions.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

from matplotlib.figure import Figure

from .separation import fig5_trace, fig6_pdfs, fig7_moments
from .spectral import fig8_psd_d0, fig9_kl_star, fig10_spectral
from .surfaces import fig1_contact, fig2_psd, fig3_topographies, fig4_bandwidth

INPUTS = ("cases", "analyses", "device")


@dataclass(frozen=True)
class FigureSpec:
    """One figure of the paper.

    Parameters
    ----------
    name : str
        File name without extension, e.g. ``"fig6"``.
    caption : str
        Its caption in the report (plain text, units included).
    maker : callable
        Returns ``(Figure, data)``; raises :class:`~clrough.figures.select.MissingInput`
        when the campaign lacks what it draws.
    needs : tuple of str
        The keyword arguments ``maker`` takes, among :data:`INPUTS`: ``cases`` (the
        campaign), ``analyses`` (the analysis of each case), ``device`` (an OpenCL device or
        its spec).
    """

    name: str
    caption: str
    maker: Callable[..., tuple[Figure, dict]]
    needs: tuple[str, ...] = ()

    def make(self, inputs: Mapping[str, Any]) -> tuple[Figure, dict]:
        """The figure and its data, ``maker`` called with the ``needs`` of ``inputs``."""
        return self.maker(**{name: inputs[name] for name in self.needs})


FIGURES: Mapping[str, FigureSpec] = MappingProxyType({spec.name: spec for spec in (
    FigureSpec(
        "fig1",
        "(a) Single-point contact of two 1-D centred Gaussian white noises: the track Z₁ and "
        "the slider Z₂ (facing down) touch at one point; d₀ is measured between their mean "
        "lines. (b) The pdfs of both processes. Heights in Rq, abscissa in grid steps.",
        fig1_contact),
    FigureSpec(
        "fig2",
        "Radial PSD of the topographies with k_L, k_l, k_s, the plateau S₀ and the slope −α "
        "marked (units Rq = 1, λ₀ = 1).",
        fig2_psd, ("cases",)),
    FigureSpec(
        "fig3",
        "Example topographies for several (α, b), all panels the same size in λ₀; grey scale "
        "in Rq.",
        fig3_topographies, ("device",)),
    FigureSpec(
        "fig4",
        "Spectral bandwidth δz against α for several b (closed form, k_L → 0), with the "
        "campaign's cases (k_L = 1/L).",
        fig4_bandwidth, ("cases",)),
    FigureSpec(
        "fig5",
        "Separation at single-point contact d̃₀(ũ) for one draw; inset: zoom on the cusps "
        "(where the run recorded contact points, the jumps of the contact point to another "
        "asperity are marked).",
        fig5_trace, ("cases",)),
    FigureSpec(
        "fig6",
        "pdfs of d̃₀ for two slider sizes of the same (α, b): simulation (markers, counting "
        "errors), EVT + ½ (dashed) and the Euler-characteristic prediction (dotted).",
        fig6_pdfs, ("cases", "analyses")),
    FigureSpec(
        "fig7",
        "Mean, standard deviation and skewness of d̃₀ against N for every run; error bars are "
        "the standard deviation over draws; marker size grows as b decreases, lighter grey is "
        "lower α. Lines: EVT, EVT + ½, Preumont (the campaign's smallest and largest δz), the "
        "Gumbel skewness and the Euler characteristic.",
        fig7_moments, ("cases",)),
    FigureSpec(
        "fig8",
        "One-sided PSD of d̃₀(ũ) with the fitted plateau + k̃⁻⁴ model (zeroth moment tied to "
        "the variance) and the topographies' highest wavenumber k̃s.",
        fig8_psd_d0, ("cases", "analyses")),
    FigureSpec(
        "fig9",
        "Simulated k̃l* against the paper's f₁(b, L̃): filled markers with the zeroth moment "
        "tied to the variance, open markers with the paper's literal S₀*; solid line: "
        "equality.",
        fig9_kl_star, ("cases", "analyses")),
    FigureSpec(
        "fig10",
        "(a) δ* against δz with the paper's law 0.38 δz² + 0.58. "
        "(b) λ̃₀* against the paper's f₂(δz, L̃); solid line: equality.",
        fig10_spectral, ("cases", "analyses")),
)})
