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
"""

import io
import math
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

from . import analysis
from .case import MOMENTS
from .evt import GUMBEL_SKEWNESS, EulerCharacteristic, MaxGaussian, preumont, preumont_kappas
from .io import save_json, write_bytes
from .model import PSD, Model
from .results import analyze_case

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

CAPTIONS = {
    "fig1": "(a) Single-point contact of two 1-D centred Gaussian white noises: the track Z₁ "
            "and the slider Z₂ (facing down) touch at one point; d₀ is measured between their "
            "mean lines. (b) The pdfs of both processes. Heights in Rq, abscissa in grid steps.",
    "fig2": "Radial PSD of the topographies with k_L, k_l, k_s, the plateau S₀ and the slope "
            "−α marked (units Rq = 1, λ₀ = 1).",
    "fig3": "Example topographies for several (α, b), all panels the same size in λ₀; "
            "grey scale in Rq.",
    "fig4": "Spectral bandwidth δz against α for several b (closed form, k_L → 0), with the "
            "campaign's cases (k_L = 1/L).",
    "fig5": "Separation at single-point contact d̃₀(ũ) for one draw; inset: zoom on the cusps "
            "(where the run recorded contact points, the jumps of the contact point to another "
            "asperity are marked).",
    "fig6": "pdfs of d̃₀ for two slider sizes of the same (α, b): simulation (markers, "
            "counting errors), EVT + ½ (dashed) and the Euler-characteristic prediction "
            "(dotted).",
    "fig7": "Mean, standard deviation and skewness of d̃₀ against N for every run; error bars "
            "are the standard deviation over draws; marker size grows as b decreases, lighter "
            "grey is lower α. Lines: EVT, EVT + ½, Preumont (the campaign's smallest and "
            "largest δz), the Gumbel skewness and the Euler characteristic.",
    "fig8": "One-sided PSD of d̃₀(ũ) with the fitted plateau + k̃⁻⁴ model (zeroth moment tied "
            "to the variance) and the topographies' highest wavenumber k̃s.",
    "fig9": "Simulated k̃l* against the paper's f₁(b, L̃): filled markers with the zeroth "
            "moment tied to the variance, open markers with the paper's literal S₀*; solid "
            "line: equality.",
    "fig10": "(a) δ* against δz with the paper's law 0.38 δz² + 0.58. "
             "(b) λ̃₀* against the paper's f₂(δz, L̃); solid line: equality.",
}


class MissingInput(ValueError):
    """A figure's inputs are not in the campaign; the message says what is missing."""


# --- cases ------------------------------------------------------------------------------

def _psd_cases(cases, figure, needed=1):
    """Indices of the PSD-model cases, or MissingInput if fewer than ``needed``."""
    index = [i for i, case in enumerate(cases) if case.is_psd]
    if len(index) < needed:
        raise MissingInput(f"{figure} needs at least {needed} run(s) of the PSD model "
                           f"(alpha, b, L_tilde); the campaign has {len(index)}")
    return index


def case_analysis(case):
    """The analysis of a case, as ``clrough analyze`` makes it (``results.analyze_case``)."""
    return analyze_case(case)


def analyses_of(cases):
    """``case_analysis`` of each PSD-model case, None for the others (white noise)."""
    return [case_analysis(c) if c.is_psd else None for c in cases]


def _analyses(cases, analyses):
    return analyses_of(cases) if analyses is None else analyses


def _styles(cases):
    """Marker area (grows as b decreases) and grey level (lighter for lower alpha) per run."""
    alphas = np.array([c.alpha for c in cases], float)
    bs = np.array([c.b for c in cases], float)

    def unit(x):
        span = x.max() - x.min()
        return np.full(x.shape, 0.5) if span == 0 else (x - x.min()) / span

    sizes = 25.0 + 95.0 * (1.0 - unit(bs))
    greys = [str(round(0.7 * (1.0 - a), 3)) for a in unit(alphas)]
    return sizes, greys


def _style_handles(cases):
    """Legend handles of the grey levels (alpha) and marker sizes (b) of ``cases``."""
    sizes, greys = _styles(cases)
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


def _scatter(ax, x, y, yerr, cases, filled=True):
    """Campaign points with error bars, sized by b and grey by alpha."""
    sizes, greys = _styles(cases)
    ax.errorbar(x, y, yerr=yerr, fmt="none", ecolor="0.3", elinewidth=0.8, capsize=2, zorder=2)
    face = greys if filled else "none"
    edge = "black" if filled else greys
    ax.scatter(x, y, s=sizes, c=face, edgecolors=edge, linewidths=0.8, zorder=3)


def _log_ticks(axis, lo, hi):
    """Labels at 1, 2, 5 x 10**n on a log axis spanning less than three decades."""
    if hi / lo < 1e3:
        axis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))
        axis.set_major_formatter(FuncFormatter(_power_label))
    axis.set_minor_formatter(NullFormatter())


def _power_label(x, _):
    """``m x 10^e`` (``10^e`` when m = 1), for log-axis tick labels."""
    mantissa, exponent = f"{x:.0e}".split("e")
    power = f"10^{{{int(exponent)}}}"
    return f"${power}$" if mantissa == "1" else rf"${mantissa}\times{power}$"


def _outside_legend(ax, **kw):
    return ax.legend(loc="center left", bbox_to_anchor=(1.02, 0.5), frameon=False, **kw)


# --- Figs. 1-4: models and theory only --------------------------------------------------

def fig1_contact(n=40, seed=3):
    """Fig. 1: single-point contact of two 1-D Gaussian white noises, and their pdfs.

    Parameters
    ----------
    n : int
        Points per profile.
    seed : int
        Seed of ``numpy.random.default_rng`` (an illustration, not a simulation).

    Returns
    -------
    Figure, dict
        Data: ``x`` (grid steps), ``z1`` (track), ``z2`` (slider, upward from its mean line),
        ``d0 = max(z1 + z2)`` and the contact index; heights in Rq.
    """
    rng = np.random.default_rng(seed)
    x = np.arange(n)
    z1, z2 = rng.standard_normal(n), rng.standard_normal(n)
    contact = int(np.argmax(z1 + z2))
    d0 = float(z1[contact] + z2[contact])
    fig = Figure(figsize=(7.5, 4.2), layout="constrained")
    ax, axp = fig.subplots(1, 2, sharey=True, width_ratios=(3, 1))
    low, high = -4.0, d0 + 4.0
    ax.fill_between(x, z1, low, step="mid", color="0.8", label="track $Z_1$")
    ax.fill_between(x, d0 - z2, high, step="mid", color="0.55", label="slider $Z_2$")
    ax.step(x, z1, where="mid", color="black", lw=1)
    ax.step(x, d0 - z2, where="mid", color="black", lw=1)
    for level in (0.0, d0):
        ax.axhline(level, color="black", ls="--", lw=0.8)
    ax.plot(x[contact], z1[contact], "o", color="tab:red", ms=7, label="contact point")
    ax.annotate("", xy=(-3.5, d0), xytext=(-3.5, 0.0),
                arrowprops={"arrowstyle": "<->", "color": "tab:red", "lw": 1.5})
    ax.text(-3.0, d0 / 2, "$d_0$", color="tab:red", va="center", fontsize=12)
    ax.set(xlim=(-5, n), ylim=(low, high), xlabel="x (grid steps)", ylabel="height ($R_q$)",
           title="(a) single-point contact")
    fig.legend(handles=ax.get_legend_handles_labels()[0], loc="outside lower center", ncols=3,
               fontsize=9, frameon=False)
    h = np.linspace(low, high, 400)
    gauss = np.exp(-0.5 * h**2) / np.sqrt(2 * np.pi)
    axp.plot(gauss, h, color="0.4", label="$Z_1$")
    axp.plot(np.exp(-0.5 * (h - d0) ** 2) / np.sqrt(2 * np.pi), h, color="black", ls="--",
             label="$Z_2$ (about $d_0$)")
    axp.set(xlabel="pdf (1/$R_q$)", title="(b) pdfs", xlim=(0, 0.5))
    axp.legend(loc="upper right", fontsize=8)
    data = {"x": x, "z1": z1, "z2": z2, "d0": d0, "contact_index": contact,
            "units": "heights in Rq, x in grid steps", "seed": seed}
    return fig, data


def _model_of(cases, default=(3.2, 0.46, 44.0)):
    """The first PSD-model case's (alpha, b, L_tilde), or the paper's Fig. 6 case."""
    for case in cases:
        if case.is_psd:
            return case.key
    return default


def fig2_psd(cases=()):
    """Fig. 2: the radial PSD with kL, kl, ks, S0 and the slope -alpha marked.

    Parameters
    ----------
    cases : list, optional
        The first PSD-model case sets (alpha, b, L_tilde); default 3.2, 0.46, 44.

    Returns
    -------
    Figure, dict
        Data: ``k`` (cycles per lambda0), ``S`` (Rq**2 lambda0**2) and the parameters.
    """
    alpha, b, L_tilde = _model_of(cases)
    psd = Model.from_dimensionless(alpha, b, L_tilde).psd
    k = np.geomspace(psd.kL, psd.ks, 400)
    S = psd(k)
    fig = Figure(figsize=(6.4, 4.2), layout="constrained")
    ax = fig.subplots()
    ax.loglog(k, S, color="black", lw=1.8)
    ax.set_xlim(psd.kL / 2, psd.ks * 2)
    ax.set_ylim(S.min() / 5, psd.S0 * 8)
    for value, name in ((psd.kL, r"$k_L$"), (psd.kl, r"$k_l$"), (psd.ks, r"$k_s$")):
        ax.axvline(value, color="0.5", ls=":", lw=1)
        ax.text(value, 1.01, name, transform=ax.get_xaxis_transform(), ha="center",
                va="bottom", fontsize=11)
    ax.text(np.sqrt(psd.kL * psd.kl), psd.S0 * 1.4, r"$\mathcal{S}_0$", ha="center",
            va="bottom", fontsize=11)
    mid = np.sqrt(psd.kl * psd.ks)
    ax.text(mid * 1.15, psd(mid) * 1.5, rf"slope $-\alpha$ = $-{alpha:g}$", fontsize=10)
    ax.set(xlabel=K_LABEL, ylabel=r"$\mathcal{S}_{zz}(\tilde k)$ ($R_q^2\,\lambda_0^2$)")
    ax.set_title(rf"$\alpha$ = {alpha:g}, b = {b:g}, $\tilde L$ = {L_tilde:.3g}", fontsize=10,
                 pad=18)
    data = {"k": k, "S": S, "alpha": alpha, "b": b, "L_tilde": L_tilde, "kL": psd.kL,
            "kl": psd.kl, "ks": psd.ks, "S0": psd.S0,
            "units": "k in cycles per lambda0, S in Rq^2 lambda0^2"}
    return fig, data


FIG3_SHAPES = ((3.2, 0.1), (3.2, 0.46), (4.0, 0.1), (4.0, 0.46))


def fig3_topographies(shapes=FIG3_SHAPES, L_tilde=10.0, seed=0, device=None, max_points=160):
    """Fig. 3: example slider topographies for several (alpha, b).

    Parameters
    ----------
    shapes : sequence of (alpha, b)
    L_tilde : float
        Side of every panel, lambda0.
    seed : int
        Seed of the surfaces (draw 0, the slider).
    device : clrough.device.Device or str, optional
        A device or its spec (default ``Device()``). Without any OpenCL platform the figure
        is not drawn (MissingInput); a spec that names no device is an error.
    max_points : int
        The heights are shown (and saved) every ``ceil(Ls/max_points)`` points.

    Returns
    -------
    Figure, dict
        Data: per panel ``alpha, b, x`` (lambda0) and ``z`` (Rq, ``[y, x]``, 3 decimals).
    """
    from .device import Device, NoPlatformError
    from .surface import SurfaceGenerator
    if not isinstance(device, Device):
        try:
            device = Device(device)
        except NoPlatformError as exc:
            raise MissingInput(f"its topographies are generated on an OpenCL device: {exc}") \
                from exc
    panels = []
    for alpha, b in shapes:
        model = Model.from_dimensionless(alpha, b, L_tilde)
        z = SurfaceGenerator(device, model).slider(seed, 0).get()
        step = -(-z.shape[0] // max_points)
        z = np.round(z[::step, ::step].astype(float), 3)
        x = np.arange(z.shape[0]) * step * model.grid.dx / model.psd.lambda0
        panels.append({"alpha": alpha, "b": b, "delta_z": float(model.psd.delta_z), "x": x,
                       "z": z})
    limit = max(np.abs(p["z"]).max() for p in panels)
    cols = 2 if len(panels) > 1 else 1
    rows = -(-len(panels) // cols)
    fig = Figure(figsize=(3.3 * cols + 1.0, 3.1 * rows), layout="constrained")
    axes = np.atleast_1d(fig.subplots(rows, cols, squeeze=False)).ravel()
    for ax, p in zip(axes, panels):
        extent = (0, p["x"][-1], 0, p["x"][-1])
        image = ax.imshow(p["z"], cmap="gray", origin="lower", extent=extent, vmin=-limit,
                          vmax=limit)
        ax.set_title(rf"$\alpha$ = {p['alpha']:g}, b = {p['b']:g} ($\delta_z$ = "
                     f"{p['delta_z']:.2f})", fontsize=9)
        ax.set(xlabel=r"$x/\lambda_0$", ylabel=r"$y/\lambda_0$")
    for ax in axes[len(panels):]:
        ax.set_axis_off()
    fig.colorbar(image, ax=axes.tolist(), label=r"height ($R_q$)", shrink=0.9)
    return fig, {"L_tilde": L_tilde, "seed": seed, "panels": panels,
                 "units": "x in lambda0, z in Rq"}


FIG4_B = (0.05, 0.1, 0.2, 0.46, 1.0)


def fig4_bandwidth(cases=(), b_values=FIG4_B, alphas=np.linspace(2.5, 5.0, 101)):
    """Fig. 4: the spectral bandwidth delta_z against alpha for several b (closed form).

    The curves are for ``kL -> 0`` (delta_z is then a function of alpha and b only); the
    campaign's PSD-model cases (``kL = 1/L``) are drawn as markers.

    Returns
    -------
    Figure, dict
        Data: ``alpha``, ``{b: delta_z}`` curves and the campaign points.
    """
    curves = {f"{b:g}": [PSD(1.0, 0.0, b, 1.0, a).delta_z for a in alphas] for b in b_values}
    fig = Figure(figsize=(6.4, 4.2), layout="constrained")
    ax = fig.subplots()
    for (name, values), grey in zip(curves.items(), np.linspace(0.0, 0.65, len(curves))):
        ax.plot(alphas, values, color=str(grey), lw=1.6, label=f"b = {name}")
    points = [{"alpha": c.alpha, "b": c.b, "L_tilde": c.L_tilde, "delta_z": c.delta_z}
              for c in cases if c.is_psd]
    if points:
        ax.plot([p["alpha"] for p in points], [p["delta_z"] for p in points], ls="", marker="o",
                mfc="none", mec="tab:red", label=r"campaign ($k_L = 1/L$)")
    ax.set(xlabel=r"$\alpha$", ylabel=r"$\delta_z$", ylim=(0, 1))
    _outside_legend(ax)
    return fig, {"alpha": alphas, "delta_z": curves, "kL": 0.0, "campaign": points}


# --- Figs. 5-10: from the runs -----------------------------------------------------------

def _pick(cases, index, target):
    """Index of the case closest to ``target = (alpha, b)``, the largest L_tilde first."""
    def distance(i):
        a, b, L = cases[i].key
        return (round(abs(a - target[0]) + abs(b - target[1]), 9), -L)
    return min(index, key=distance)


def contact_jumps(contacts, min_jump):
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


def fig5_trace(cases, draw=0, zoom_width=4.0):
    """Fig. 5: a d0_tilde(u_tilde) trace with an inset zoomed on the cusps.

    The case closest to the paper's (alpha = 4, b = 0.46) with the largest L_tilde is drawn;
    when it carries ``contacts``, the positions where the contact point jumps to another
    asperity (by more than ``max(2, lambda0/4)`` grid steps; see ``contact_jumps``) are marked.

    Parameters
    ----------
    cases : list of cases
    draw : int
        Which draw.
    zoom_width : float
        Width of the inset, lambda0 (at most a fifth of the trace).

    Returns
    -------
    Figure, dict
        Data: ``u`` (lambda0), ``d0`` (Rq*), the zoom window and the contact jumps.
    """
    index = _psd_cases(cases, "Fig. 5")
    i = _pick(cases, index, (4.0, 0.46))
    case = cases[i]
    alpha, b, L_tilde = case.key
    trace, u, contacts = np.asarray(case.d0[draw], float), case.u, case.contacts
    width = min(zoom_width, u[-1] / 5)
    lo = u[-1] / 2 - width / 2
    window = (u >= lo) & (u <= lo + width)
    min_jump = max(2.0, 0.25 / case.dU)
    jumps = None if contacts is None else contact_jumps(contacts[draw], min_jump)
    fig = Figure(figsize=(7.5, 4.2), layout="constrained")
    ax = fig.subplots()
    ax.plot(u, trace, color="black", lw=0.7)
    span = trace.max() - trace.min()
    ax.set_ylim(trace.min() - 0.05 * span, trace.max() + 1.3 * span)
    ax.set(xlim=(0, u[-1]), xlabel=U_LABEL, ylabel=D0_LABEL,
           title=rf"$\alpha$ = {alpha:g}, b = {b:g}, $\tilde L$ = {L_tilde:.3g}, draw {draw}")
    inset = ax.inset_axes((0.25, 0.56, 0.5, 0.4))
    inset.plot(u[window], trace[window], color="black", lw=1, marker=".", ms=2)
    if jumps is not None:
        shown = jumps[window[jumps]]
        inset.plot(u[shown], trace[shown], ls="", marker="v", color="tab:red", ms=5,
                   label=r"contact jumps > $\lambda_0/4$")
        low, high = trace[window].min(), trace[window].max()
        inset.set_ylim(low - 0.05 * (high - low), high + 0.35 * (high - low))
        inset.legend(loc="upper right", fontsize=7)
    inset.tick_params(labelsize=7)
    ax.indicate_inset_zoom(inset, edgecolor="0.4")
    data = {"alpha": alpha, "b": b, "L_tilde": L_tilde, "draw": draw, "u": u, "d0": trace,
            "zoom": [float(lo), float(lo + width)],
            "contact_jumps": None if jumps is None else jumps.tolist(),
            "min_jump_steps": min_jump,
            "units": "u in lambda0, d0 in Rq*"}
    return fig, data


def _two_sizes(cases, index):
    """Indices of the smallest and largest L_tilde of one (alpha, b), nearest (3.2, 0.46)."""
    groups = {}
    for i in index:
        a, b, L = cases[i].key
        groups.setdefault((a, b), []).append((L, i))
    usable = {k: v for k, v in groups.items() if len({L for L, _ in v}) >= 2}
    if not usable:
        have = ", ".join(f"({a:g}, {b:g}, {L:.3g})" for (a, b), v in groups.items() for L, _ in v)
        raise MissingInput("Fig. 6 needs runs of two slider sizes L_tilde with the same "
                           f"(alpha, b); the campaign has (alpha, b, L_tilde) = {have or 'none'}")
    best = min(usable, key=lambda k: (round(abs(k[0] - 3.2) + abs(k[1] - 0.46), 9)))
    sizes = sorted(usable[best])
    return sizes[0][1], sizes[-1][1]


def fig6_pdfs(cases, analyses=None):
    """Fig. 6: pdfs of d0_tilde for two slider sizes, with the EVT (+1/2) and EC pdfs.

    Parameters
    ----------
    cases : list of cases
        Needs two L_tilde of the same (alpha, b); the pair nearest (3.2, 0.46) is drawn.
    analyses : list of dict, optional
        ``case_analysis`` of each case (computed if not given).

    Returns
    -------
    Figure, dict
        Data per size: ``centres, density, error`` (the analysis' pooled pdf), the theory
        grid ``x`` (Rq*) with ``evt_half_pdf`` and ``ec_pdf`` (1/Rq*).
    """
    index = _psd_cases(cases, "Fig. 6")
    pair = _two_sizes(cases, index)
    fig = Figure(figsize=(7.0, 4.2), layout="constrained")
    ax = fig.subplots()
    sizes = []
    for i, color in zip(pair, SIZE_COLORS):
        pdf = (analyses[i] if analyses is not None else case_analysis(cases[i]))["pdf"]
        L_tilde, N = cases[i].L_tilde, cases[i].N
        c = np.asarray(pdf["centres"])
        x = np.linspace(c[0] - 0.5, c[-1] + 0.5, 400)
        evt = MaxGaussian(N, offset=0.5).pdf(x)
        ec = EulerCharacteristic(L_tilde).pdf(x)
        ax.errorbar(c, pdf["density"], yerr=pdf["error"], fmt="o", ms=3.5, color=color,
                    elinewidth=0.8, capsize=0, label=rf"$\tilde L$ = {L_tilde:.3g} (N = {N:.4g})")
        ax.plot(x, evt, color=color, ls="--", lw=1.3)
        ax.plot(x, ec, color=color, ls=":", lw=1.6)
        sizes.append({"L_tilde": L_tilde, "N": N, **pdf, "x": x, "evt_half_pdf": evt,
                      "ec_pdf": ec})
    handles, _ = ax.get_legend_handles_labels()
    handles += [Line2D([], [], color="black", ls="--", label=r"EVT + $\frac{1}{2}$"),
                Line2D([], [], color="black", ls=":", lw=1.6, label="Euler characteristic")]
    ax.set(xlabel=r"$\tilde d_0$ ($R_q^*$)", ylabel=r"pdf (1/$R_q^*$)", ylim=(0, None))
    alpha, b, _ = cases[pair[0]].key
    ax.set_title(rf"$\alpha$ = {alpha:g}, b = {b:g}", fontsize=10)
    _outside_legend(ax, handles=handles)
    return fig, {"alpha": alpha, "b": b, "sizes": sizes,
                 "units": "d0 in Rq*, pdf in 1/Rq*"}


MOMENT_LABELS = {"mean": r"$\langle\tilde d_0\rangle$ ($R_q^*$)",
                 "std": r"$\sigma_{\tilde d_0}$ ($R_q^*$)", "skew": r"$sk_{\tilde d_0}$"}


def _theory_lines(N, delta_min, delta_max):
    """EVT, EVT + 1/2, Euler characteristic and Preumont (two delta) over the N grid."""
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
        lines["Preumont"][f"{delta:.4g}"] = {"mean": [v[0] for v in values],
                                             "std": [v[1] for v in values]}
    return lines


def _draw_theory(ax, moment, N, lines):
    label = "EVT" if moment == "mean" else r"EVT and EVT + $\frac{1}{2}$"
    ax.plot(N, lines["EVT"][moment], label=label, **EVT_STYLE)
    if moment == "mean":
        ax.plot(N, lines["EVT+1/2"]["mean"], label=r"EVT + $\frac{1}{2}$", **EVT_HALF_STYLE)
    ax.plot(N, lines["Euler characteristic"][moment], label="Euler characteristic", **EC_STYLE)
    if moment == "skew":
        ax.axhline(lines["Gumbel skewness"], label="Gumbel (and Preumont)", **GUMBEL_STYLE)
        return
    for (delta, values), color in zip(lines["Preumont"].items(), PREUMONT_COLORS):
        y = np.array([np.nan if v is None else v for v in values[moment]])
        ax.plot(N, y, color=color, ls="-.", lw=1.3,
                label=rf"Preumont, $\delta_z$ = {float(delta):.2f}")


def fig7_moments(cases):
    """Fig. 7: mean, std and skewness of d0_tilde against N, with every theory.

    Points are the cases' ``value`` (mean over draws) with error bars ``spread``
    (standard deviation over draws).

    Parameters
    ----------
    cases : list of cases
        At least one run of the PSD model.

    Returns
    -------
    Figure, dict
        Data: ``points`` (alpha, b, L_tilde, N, delta_z and each moment with its spread) and
        the theory ``lines`` over ``N``.
    """
    chosen = [cases[i] for i in _psd_cases(cases, "Fig. 7")]
    points = [{**dict(zip(("alpha", "b", "L_tilde"), c.key)), "N": c.N, "delta_z": c.delta_z,
               **{k: c.value(k) for k in MOMENTS},
               **{f"{k}_spread": c.spread(k) for k in MOMENTS}} for c in chosen]
    Ns = np.array([p["N"] for p in points])
    N = np.geomspace(Ns.min() / 2, Ns.max() * 2, 40)
    deltas = [p["delta_z"] for p in points]
    lines = _theory_lines(N, min(deltas), max(deltas))
    fig = Figure(figsize=(7.5, 9.0), layout="constrained")
    axes = fig.subplots(3, 1, sharex=True)
    for ax, moment in zip(axes, MOMENTS):
        _draw_theory(ax, moment, N, lines)
        _scatter(ax, Ns, [p[moment] for p in points], [p[f"{moment}_spread"] for p in points],
                 chosen)
        ax.set(xscale="log", ylabel=MOMENT_LABELS[moment])
        _log_ticks(ax.xaxis, N[0], N[-1])
        _outside_legend(ax, fontsize=8)
    axes[-1].set_xlabel(r"$N = (4/\pi)\,\tilde L^2$")
    fig.legend(handles=_style_handles(chosen), loc="outside lower center", ncols=8,
               fontsize=8, frameon=False)
    return fig, {"points": points, "N": N, "lines": lines,
                 "units": "mean and std in Rq*, skewness dimensionless"}


def fig8_psd_d0(cases, analyses=None):
    """Fig. 8: PSD of d0_tilde with the fitted plateau + k^-4 model and ks_tilde marked.

    The case nearest the paper's (alpha = 3.6, b = 0.1), the largest L_tilde first. The
    model is Eq. k-4 with ``kl*`` fitted with its zeroth moment tied to the variance.

    Returns
    -------
    Figure, dict
        Data: ``k`` (cycles per lambda0), ``S`` (one-sided, Rq***2 lambda0), the model,
        ``kl_star``, its plateau ``S0_star`` and ``ks_tilde``.
    """
    index = _psd_cases(cases, "Fig. 8")
    i = _pick(cases, index, (3.6, 0.1))
    case = cases[i]
    result = analyses[i] if analyses is not None else case_analysis(case)
    alpha, b, L_tilde = case.key
    k, S = np.asarray(result["psd"]["k"])[1:], np.asarray(result["psd"]["S"])[1:]
    kl = result["spectral"]["kl_star_variance"]["value"]
    sigma2 = float(np.mean(np.asarray(case.d0, float).var(axis=1)))
    S0 = float(analysis.plateau_level(kl, sigma2))
    model = analysis.model_psd(k, kl, S0)
    ks = case.ks_tilde
    alpha_star = result["spectral"]["alpha_star"]["value"]
    fig = Figure(figsize=(6.4, 4.2), layout="constrained")
    ax = fig.subplots()
    ax.loglog(k, S, color="0.35", lw=0.9, label="simulation (Welch)")
    ax.loglog(k, model, color="black", lw=1.6,
              label=r"plateau + $\tilde k^{-4}$ fit")
    for value, name, color in ((kl, r"$\tilde k_l^*$", "black"), (ks, r"$\tilde k_s$", "tab:red")):
        ax.axvline(value, color=color, ls=":", lw=1)
        ax.text(value, 1.01, name, transform=ax.get_xaxis_transform(), ha="center",
                va="bottom", color=color, fontsize=11)
    ax.plot([], [], ls="", label=rf"tail exponent $\alpha^*$ = {alpha_star:.2f}")
    ax.set(xlabel=K_LABEL, ylabel=r"$\mathcal{S}_{\tilde d_0\tilde d_0}$ ($R_q^{*2}\,\lambda_0$)")
    ax.legend(loc="lower left", fontsize=9,
              title=rf"$\alpha$ = {alpha:g}, b = {b:g}, $\tilde L$ = {L_tilde:.3g}")
    return fig, {"alpha": alpha, "b": b, "L_tilde": L_tilde, "k": k, "S": S,
                 "model": model, "kl_star": kl, "S0_star": S0, "ks_tilde": ks,
                 "alpha_star": alpha_star, "sidedness": "one-sided",
                 "units": "k in cycles per lambda0, S in Rq*^2 lambda0"}


def _spectral_points(cases, analyses, index):
    points = []
    for i in index:
        case, result = cases[i], analyses[i]
        spectral = result["spectral"]
        point = dict(zip(("alpha", "b", "L_tilde"), case.key))
        point["delta_z"] = case.delta_z
        for name in ("kl_star_variance", "kl_star_paper", "delta_star", "lambda0_star"):
            point[name], point[f"{name}_spread"] = (spectral[name]["value"],
                                                    spectral[name]["spread"])
        point.update({f"law_{k}": v for k, v in result["laws"].items()})
        points.append(point)
    return points


def _equality(ax, values):
    lo, hi = min(values), max(values)
    pad = 0.1 * (hi - lo) if hi > lo else 0.1 * abs(hi)
    ax.plot([lo - pad, hi + pad], [lo - pad, hi + pad], label="equality", **EQUALITY_STYLE)


def fig9_kl_star(cases, analyses=None):
    """Fig. 9: simulated kl* against the paper's f1(b, L_tilde), with the equality line.

    Filled markers: ``kl*`` with the default zeroth-moment tie (variance); open markers: the
    paper's literal tie. Error bars: standard deviation of the per-draw fits.

    Returns
    -------
    Figure, dict
        Data: ``points`` with ``law_kl_star_f1``, ``kl_star_variance``, ``kl_star_paper`` and
        spreads (cycles per lambda0).
    """
    index = _psd_cases(cases, "Fig. 9", needed=2)
    analyses = _analyses(cases, analyses)
    points = _spectral_points(cases, analyses, index)
    chosen = [cases[i] for i in index]
    f1 = [p["law_kl_star_f1"] for p in points]
    fig = Figure(figsize=(6.8, 4.6), layout="constrained")
    ax = fig.subplots()
    for name, filled in (("kl_star_variance", True), ("kl_star_paper", False)):
        _scatter(ax, f1, [p[name] for p in points], [p[f"{name}_spread"] for p in points],
                 chosen, filled=filled)
    _equality(ax, f1 + [p[n] for p in points for n in ("kl_star_variance", "kl_star_paper")])
    ax.set(xlabel=r"$f_1(b, \tilde L)$ (cycles per $\lambda_0$)",
           ylabel=r"simulated $\tilde k_l^*$ (cycles per $\lambda_0$)")
    handles = [Line2D([], [], **EQUALITY_STYLE, label="equality"),
               Line2D([], [], ls="", marker="o", mfc="0.4", mec="black",
                      label="zeroth moment = variance"),
               Line2D([], [], ls="", marker="o", mfc="none", mec="0.4",
                      label="paper's literal $S_0^*$")]
    _outside_legend(ax, handles=handles + _style_handles(chosen), fontsize=8)
    return fig, {"points": points, "units": "cycles per lambda0"}


def fig10_spectral(cases, analyses=None):
    """Fig. 10: (a) delta* against delta_z with the paper's law; (b) lambda0* against f2.

    Returns
    -------
    Figure, dict
        Data: ``points`` with ``delta_z``, ``delta_star``, ``law_delta_star``,
        ``lambda0_star`` and ``law_lambda0_star_f2`` (lambda0), with spreads; the law curve.
    """
    index = _psd_cases(cases, "Fig. 10", needed=2)
    analyses = _analyses(cases, analyses)
    points = _spectral_points(cases, analyses, index)
    chosen = [cases[i] for i in index]
    fig = Figure(figsize=(10.0, 4.4), layout="constrained")
    ax_d, ax_l = fig.subplots(1, 2)
    delta = np.linspace(0, 1, 101)
    law = analysis.delta_star_law(delta)
    ax_d.plot(delta, law, label=r"$0.38\,\delta_z^2 + 0.58$", **LAW_STYLE)
    _scatter(ax_d, [p["delta_z"] for p in points], [p["delta_star"] for p in points],
             [p["delta_star_spread"] for p in points], chosen)
    ax_d.set(xlabel=r"$\delta_z$", ylabel=r"$\delta^*$", xlim=(0, 1), title="(a)")
    ax_d.legend(loc="upper left", fontsize=9)
    f2 = [p["law_lambda0_star_f2"] for p in points]
    _equality(ax_l, f2 + [p["lambda0_star"] for p in points])
    _scatter(ax_l, f2, [p["lambda0_star"] for p in points],
             [p["lambda0_star_spread"] for p in points], chosen)
    ax_l.set(xlabel=r"$f_2(\delta_z, \tilde L)$ ($\lambda_0$)",
             ylabel=r"$\tilde\lambda_0^*$ ($\lambda_0$)", title="(b)")
    ax_l.legend(loc="upper left", fontsize=9)
    fig.legend(handles=_style_handles(chosen), loc="outside right center", fontsize=8,
               frameon=False)
    return fig, {"points": points, "law_delta_z": delta, "law_delta_star": law,
                 "units": "lambda0* in lambda0, delta dimensionless"}


# --- all figures -------------------------------------------------------------------------

def _jsonable(obj):
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, np.generic):
        return obj.item()
    return obj


def save_figure(fig, data, out_dir, name, formats=("png",)):
    """Write ``name.<format>`` for each format, and ``name.json`` (the plotted data).

    Returns
    -------
    dict
        ``{format: path}``.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = {}
    for fmt in formats:
        buffer = io.BytesIO()
        fig.savefig(buffer, format=fmt, dpi=DPI)
        paths[fmt] = out_dir / f"{name}.{fmt}"
        write_bytes(paths[fmt], buffer.getvalue())
    save_json(out_dir / f"{name}.json", _jsonable(data))
    return paths


def make_figures(cases, out_dir, formats=("png",), device=None):
    """Render every figure the cases support into ``out_dir``.

    Parameters
    ----------
    cases : list of cases
        :class:`clrough.case.Case` objects (``clrough.results.load_cases``).
    out_dir : path
    formats : sequence of str
        Image formats (matplotlib names). PNG is always written too: the report embeds it.
    device : clrough.device.Device or str, optional
        For Fig. 3's topographies, made only then: the other figures need no OpenCL.

    Returns
    -------
    dict
        ``{"fig1": path of the PNG, ..., "figN": {"missing": reason}}`` in figure order.
    """
    cases = list(cases)
    formats = tuple(dict.fromkeys(("png", *formats)))
    analyses = analyses_of(cases)
    makers = {
        "fig1": fig1_contact,
        "fig2": lambda: fig2_psd(cases),
        "fig3": lambda: fig3_topographies(device=device),
        "fig4": lambda: fig4_bandwidth(cases),
        "fig5": lambda: fig5_trace(cases),
        "fig6": lambda: fig6_pdfs(cases, analyses),
        "fig7": lambda: fig7_moments(cases),
        "fig8": lambda: fig8_psd_d0(cases, analyses),
        "fig9": lambda: fig9_kl_star(cases, analyses),
        "fig10": lambda: fig10_spectral(cases, analyses),
    }
    results = {}
    for name, make in makers.items():
        try:
            fig, data = make()
        except MissingInput as exc:
            results[name] = {"missing": str(exc)}
            continue
        results[name] = save_figure(fig, data, out_dir, name, formats)["png"]
    return results
