r"""The paper's figures from a campaign of runs, each with the data it plots.

A *case* is a :class:`clrough.case.Case` (a run folder's, or a case of a store: its d0_tilde
traces, contact points and summary); a *campaign* is a list of cases. Units: ``d0_tilde`` in
``Rq* = sqrt(2) Rq``, ``u_tilde`` and ``L_tilde`` in ``lambda0``, ``k_tilde`` in cycles per
``lambda0``; the model topographies in ``Rq = 1``, ``lambda0 = 1``.

Every ``figN_*`` function returns ``(Figure, data)``: a :class:`matplotlib.figure.Figure`
(no pyplot, no global state; rendered by Agg) and the JSON-serialisable data it plots. A
function whose inputs the campaign lacks raises :class:`MissingInput` naming what is missing.
:func:`make_figures` renders all of them, writes ``figN.<format>`` and ``figN.json`` and
records the reason for each figure it had to skip.

Modules: :mod:`.style` (line styles, labels, legend and tick helpers), :mod:`.select` (which
cases a figure draws, their analyses), :mod:`.surfaces` (Figs. 1-4, models and theory only),
:mod:`.separation` (Figs. 5-7, d0_tilde and its moments), :mod:`.spectral` (Figs. 8-10, the
spectrum of d0_tilde), :mod:`.tilt` (Fig. 11), :mod:`.curved` (Figs. 12-13, curved sliders),
:mod:`.registry` (:data:`FIGURES`: names, captions, makers),
:mod:`.save` (:func:`save_figure`) and :mod:`.batch` (:func:`make_figures`). Only Fig. 3
imports OpenCL, when it is made.
"""

from .batch import make_figures
from .registry import FIGURES, FigureSpec
from .save import save_figure
from .select import MissingInput, analyses_of
from .separation import contact_jumps, fig5_trace, fig6_pdfs, fig7_moments
from .spectral import fig8_psd_d0, fig9_kl_star, fig10_spectral
from .surfaces import FIG3_SHAPES, FIG4_B, fig1_contact, fig2_psd, fig3_topographies, fig4_bandwidth
from .curved import fig12_curved_moments, fig13_tip_psd
from .tilt import fig11_tilt

__all__ = [
    "FIG3_SHAPES",
    "FIG4_B",
    "FIGURES",
    "FigureSpec",
    "MissingInput",
    "analyses_of",
    "contact_jumps",
    "fig10_spectral",
    "fig11_tilt",
    "fig12_curved_moments",
    "fig13_tip_psd",
    "fig1_contact",
    "fig2_psd",
    "fig3_topographies",
    "fig4_bandwidth",
    "fig5_trace",
    "fig6_pdfs",
    "fig7_moments",
    "fig8_psd_d0",
    "fig9_kl_star",
    "make_figures",
    "save_figure",
]
