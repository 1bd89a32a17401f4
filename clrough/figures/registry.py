"""The figures, in order: each one's name, caption, maker, the inputs its maker takes and its
printed size (one column or two wide).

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
from .style import Width, journal_style
from .surfaces import fig1_contact, fig2_psd, fig3_topographies, fig4_bandwidth
from .curved import fig12_curved_moments, fig13_tip_psd
from .tilt import fig11_tilt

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
    width : {"single", "double"}
        One journal column (3.4 in) or the page (7 in): multi-panel figures are double.
    height : float
        Inches.
    """

    name: str
    caption: str
    maker: Callable[..., tuple[Figure, dict]]
    needs: tuple[str, ...] = ()
    width: Width = "single"
    height: float = 2.6

    def make(self, inputs: Mapping[str, Any]) -> tuple[Figure, dict]:
        """The figure and its data, ``maker`` called with the ``needs`` of ``inputs`` inside
        :func:`~clrough.figures.style.journal_style` at this figure's size."""
        with journal_style(self.width, self.height):
            return self.maker(**{name: inputs[name] for name in self.needs})


FIGURES: Mapping[str, FigureSpec] = MappingProxyType(
    {
        spec.name: spec
        for spec in (
            FigureSpec(
                "fig1",
                "(a) Single-point contact of two 1-D centred Gaussian white noises: the track Z₁ "
                "and "
                "the slider Z₂ (facing down) touch at one point; d₀ is measured between their mean "
                "lines. (b) The pdfs of both processes. Heights z/Rq; abscissa x/Δx, in grid "
                "steps.",
                fig1_contact,
                width="double",
                height=2.4,
            ),
            FigureSpec(
                "fig2",
                "Radial PSD of the topographies, S_zz/(Rq² λ₀²) against k̃ = kλ₀ (cycles per λ₀), "
                "with k_L, k_l, k_s, the plateau S₀ and the slope −α marked.",
                fig2_psd,
                ("cases",),
            ),
            FigureSpec(
                "fig3",
                "Example topographies for several (α, b), all panels the same size in λ₀; grey "
                "scale: "
                "height z/Rq.",
                fig3_topographies,
                ("device",),
                width="double",
                height=2.1,
            ),
            FigureSpec(
                "fig4",
                "Spectral bandwidth δz against α for several b (closed form, k_L → 0), with the "
                "campaign's cases (k_L = 1/L).",
                fig4_bandwidth,
                ("cases",),
            ),
            FigureSpec(
                "fig5",
                "Separation at single-point contact d̃₀(ũ) for one draw; inset: zoom on the cusps "
                "(where the run recorded contact points, the jumps of the contact point to another "
                "asperity are marked). d̃₀ = d₀/Rq* (Rq* = √2 Rq), ũ = u/λ₀.",
                fig5_trace,
                ("cases",),
                width="double",
                height=2.6,
            ),
            FigureSpec(
                "fig6",
                "pdfs of d̃₀ for two slider sizes of the same (α, b): simulation (markers, counting "
                "errors), EVT + ½ (dashed) and the Euler-characteristic prediction (dotted); "
                "d̃₀ = d₀/Rq*.",
                fig6_pdfs,
                ("cases", "analyses"),
                height=2.6,
            ),
            FigureSpec(
                "fig7",
                "(a) Mean, (b) standard deviation and (c) skewness of d̃₀ (in Rq*) against N for "
                "every run; error bars are the standard deviation over draws; marker size grows "
                "as b "
                "decreases, lighter grey is lower α. Lines: EVT, EVT + ½ (which shifts the mean "
                "only), "
                "Preumont (the campaign's smallest and largest δz), the Gumbel skewness and the "
                "Euler "
                "characteristic.",
                fig7_moments,
                ("cases",),
                width="double",
                height=2.8,
            ),
            FigureSpec(
                "fig8",
                "One-sided PSD of d̃₀(ũ) against k̃ = kλ₀ (cycles per λ₀) with the fitted plateau + "
                "k̃⁻⁴ model (zeroth moment tied to the variance) and the topographies' highest "
                "wavenumber k̃s.",
                fig8_psd_d0,
                ("cases", "analyses"),
            ),
            FigureSpec(
                "fig9",
                "Simulated k̃l* against the paper's f₁(b, L̃), in the paper's unit 2π/λ₀: clrough's "
                "k̃l* (cycles per λ₀, docs/conventions.md) divided by 2π, the factor by which the "
                "paper's f₁ sits below it otherwise. Filled markers with the zeroth moment tied to "
                "the variance, open markers with the paper's literal S₀*; solid line: equality.",
                fig9_kl_star,
                ("cases", "analyses"),
                height=3.4,
            ),
            FigureSpec(
                "fig10",
                "(a) δ* against δz with the paper's law 0.38 δz² + 0.58. "
                "(b) λ̃₀* = λ₀*/λ₀ against the paper's f₂(δz, L̃); solid line: equality.",
                fig10_spectral,
                ("cases", "analyses"),
                width="double",
                height=2.6,
            ),
            FigureSpec(
                "fig11",
                "New: a slider free to tilt (loaded at its centre) against the paper's fixed one, "
                "on "
                "the same surfaces. (a) pdfs of d̃₀ and of the tilted slider's rest height d̃_tilt "
                "(both over Rq*) for the largest case, with EVT + 1/2 and the mean of the Poisson-"
                "limit prediction for the tilt (the maximum lowered by 0.912 times the spacing of "
                "the "
                "top two of N), + 1/2. (b) Their means against N = (4/π)L̃² (bars: std over draws). "
                "(c) The tilt angles' std over the topographies' rms slope (π/2 Rq*/λ₀) against L̃, "
                "and the fraction of positions resting on three points.",
                fig11_tilt,
                ("cases",),
                width="double",
                height=2.6,
            ),
            FigureSpec(
                "fig12",
                "New: a curved slider (sphere or cylinder of radius R̃ = R·Rq*/λ₀², "
                "docs/curved.md). "
                "(a) Mean, (b) standard deviation and (c) skewness of d̃₀ (Rq*) against R̃ for every "
                "curved run, pooled over draws and positions (bars: standard error of the draws' "
                "own; "
                "open markers: a smooth slider, the stylus). Lines: the Euler-characteristic and "
                "EVT "
                "predictions with the sag raising the level away from the apex (EVT + 1/2 and EVT "
                "+ "
                "the flat EC's shift over the EVT on the mean), for the campaign's most common "
                "form "
                "and L̃; dotted: the flat slider's, their R̃ → ∞ limit.",
                fig12_curved_moments,
                ("cases",),
                width="double",
                height=3.3,
            ),
            FigureSpec(
                "fig13",
                "New: one-sided PSD of d̃₀(ũ) for the sharpest tip of the campaign (smallest R̃) "
                "against its flattest slider, with a k̃⁻⁴ guide through the tip's tail (the cusps "
                "of "
                "the sliding maximum: Church & Takacs) and the topographies' highest wavenumber "
                "k̃s; "
                "k̃ = kλ₀ in cycles per λ₀.",
                fig13_tip_psd,
                ("cases", "analyses"),
            ),
        )
    }
)
