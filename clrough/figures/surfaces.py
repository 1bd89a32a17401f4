r"""Figs. 1-4: the surfaces and their spectra, from the models and theory alone (no runs).

Heights in Rq, lengths in lambda0 (``Rq = 1``, ``lambda0 = 1``), wavenumbers in cycles per
lambda0. Fig. 3 alone needs an OpenCL device, made on the call. Figures take their size from
``figure.figsize`` (:func:`~clrough.figures.style.journal_style`).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
from matplotlib import rcParams
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from ..case import Case
from ..model import PSD, Model
from .select import MissingInput, model_of
from .style import K_LABEL, case_label, inside_legend, mark_wavenumber

if TYPE_CHECKING:
    from ..device import Device

FIG3_SHAPES = ((3.2, 0.1), (3.2, 0.46), (4.0, 0.1), (4.0, 0.46))
FIG4_B = (0.05, 0.1, 0.2, 0.46, 1.0)
FIG4_ALPHAS = np.linspace(2.5, 5.0, 101)


def fig1_contact(n: int = 40, seed: int = 3) -> tuple[Figure, dict]:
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
    fig = Figure(layout="constrained")
    ax, axp = fig.subplots(1, 2, sharey=True, width_ratios=(3, 1))
    heights = (-4.0, d0 + 4.0)
    _draw_contact(ax, x, z1, z2, contact, heights)
    fig.legend(
        handles=ax.get_legend_handles_labels()[0],
        loc="outside lower center",
        ncols=3,
        frameon=False,
    )
    _draw_height_pdfs(axp, d0, heights)
    data = {
        "x": x,
        "z1": z1,
        "z2": z2,
        "d0": d0,
        "contact_index": contact,
        "units": "heights in Rq, x in grid steps",
        "seed": seed,
    }
    return fig, data


def _draw_contact(
    ax: Axes,
    x: np.ndarray,
    z1: np.ndarray,
    z2: np.ndarray,
    contact: int,
    heights: tuple[float, float],
) -> None:
    """Panel (a): track ``z1`` and slider ``z2`` (facing down) touching at ``contact``."""
    low, high = heights
    d0 = z1[contact] + z2[contact]
    ax.fill_between(x, z1, low, step="mid", color="0.8", label="track $Z_1$")
    ax.fill_between(x, d0 - z2, high, step="mid", color="0.55", label="slider $Z_2$")
    ax.step(x, z1, where="mid", color="black", lw=0.7)
    ax.step(x, d0 - z2, where="mid", color="black", lw=0.7)
    for level in (0.0, d0):
        ax.axhline(level, color="black", ls="--", lw=0.6)
    ax.plot(
        x[contact],
        z1[contact],
        "o",
        color="tab:red",
        mec="black",
        mew=0.5,
        ms=5,
        label="contact point",
    )
    ax.annotate(
        "",
        xy=(-3.5, d0),
        xytext=(-3.5, 0.0),
        arrowprops={"arrowstyle": "<->", "color": "tab:red", "lw": 1.0},
    )
    ax.text(-3.0, d0 / 2, "$d_0$", color="tab:red", va="center", fontsize=9)
    ax.set(
        xlim=(-5, len(x)),
        ylim=heights,
        xlabel=r"$x/\Delta x$",
        ylabel=r"height $z/R_q$",
        title="(a) single-point contact",
    )


def _draw_height_pdfs(ax: Axes, d0: float, heights: tuple[float, float]) -> None:
    """Panel (b): the unit Gaussian pdfs of the track and of the slider about ``d0`` (Rq)."""
    h = np.linspace(*heights, 400)
    gauss = np.exp(-0.5 * h**2) / np.sqrt(2 * np.pi)
    ax.plot(gauss, h, color="0.4", label="$Z_1$")
    ax.plot(
        np.exp(-0.5 * (h - d0) ** 2) / np.sqrt(2 * np.pi),
        h,
        color="black",
        ls="--",
        label="$Z_2$ (about $d_0$)",
    )
    ax.set(xlabel="pdf", title="(b) pdfs", xlim=(0, 0.5))
    inside_legend(ax, loc="upper right")


def fig2_psd(cases: Sequence[Case] = ()) -> tuple[Figure, dict]:
    """Fig. 2: the radial PSD with kL, kl, ks, S0 and the slope -alpha marked.

    Parameters
    ----------
    cases : sequence of Case, optional
        The first PSD-model case sets (alpha, b, L_tilde); default 3.2, 0.46, 44.

    Returns
    -------
    Figure, dict
        Data: ``k`` (cycles per lambda0), ``S`` (Rq**2 lambda0**2) and the parameters.
    """
    alpha, b, L_tilde = model_of(cases)
    psd = Model.from_dimensionless(alpha, b, L_tilde).psd
    k = np.geomspace(psd.kL, psd.ks, 400)
    S = psd(k)
    fig = Figure(layout="constrained")
    ax = fig.subplots()
    ax.loglog(k, S, color="black", lw=1.2)
    ax.set_xlim(psd.kL / 2, psd.ks * 2)
    ax.set_ylim(S.min() / 5, psd.S0 * 8)
    for value, name in ((psd.kL, r"$k_L$"), (psd.kl, r"$k_l$"), (psd.ks, r"$k_s$")):
        mark_wavenumber(ax, value, name)
    ax.text(np.sqrt(psd.kL * psd.kl), psd.S0 * 1.4, r"$\mathcal{S}_0$", ha="center", va="bottom")
    mid = np.sqrt(psd.kl * psd.ks)
    ax.text(
        mid * 1.2,
        psd(mid) / 4,
        f"slope\n" rf"$-\alpha$ = $-{alpha:g}$",
        ha="right",
        va="top",
        multialignment="right",
    )
    ax.set(xlabel=K_LABEL, ylabel=r"$\mathcal{S}_{zz}\,/\,(R_q^2\lambda_0^2)$")
    ax.set_title(case_label(alpha, b, L_tilde), pad=12)
    data = {
        "k": k,
        "S": S,
        "alpha": alpha,
        "b": b,
        "L_tilde": L_tilde,
        "kL": psd.kL,
        "kl": psd.kl,
        "ks": psd.ks,
        "S0": psd.S0,
        "units": "k in cycles per lambda0, S in Rq^2 lambda0^2",
    }
    return fig, data


def fig3_topographies(
    shapes: Sequence[tuple[float, float]] = FIG3_SHAPES,
    L_tilde: float = 10.0,
    seed: int = 0,
    device: Device | str | None = None,
    max_points: int = 160,
) -> tuple[Figure, dict]:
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
    device = _device(device)
    panels = [_topography(alpha, b, L_tilde, seed, device, max_points) for alpha, b in shapes]
    limit = max(np.abs(p["z"]).max() for p in panels)
    cols = min(len(panels), 4)
    rows = -(-len(panels) // cols)
    width, height = rcParams["figure.figsize"]
    fig = Figure(figsize=(width, height * rows), layout="compressed")
    axes = fig.subplots(rows, cols, squeeze=False, sharex=True, sharey=True).ravel()
    for ax, p in zip(axes, panels):
        extent = (0, p["x"][-1], 0, p["x"][-1])
        image = ax.imshow(
            p["z"], cmap="gray", origin="lower", extent=extent, vmin=-limit, vmax=limit
        )
        ax.set_title(f"{case_label(p['alpha'], p['b'])}\n" rf"$\delta_z$ = {p['delta_z']:.2f}")
        ax.set(xlabel=r"$x/\lambda_0$")
    for ax in axes[::cols]:
        ax.set_ylabel(r"$y/\lambda_0$")
    for ax in axes[len(panels) :]:
        ax.set_axis_off()
    fig.colorbar(image, ax=axes.tolist(), label=r"height $z/R_q$", aspect=15)
    return fig, {
        "L_tilde": L_tilde,
        "seed": seed,
        "panels": panels,
        "units": "x in lambda0, z in Rq",
    }


def _device(device: Device | str | None) -> Device:
    """``device`` itself, or the device its spec names; imports OpenCL only here.

    Raises
    ------
    MissingInput
        If there is no OpenCL platform.
    """
    from ..device import Device, NoPlatformError

    if isinstance(device, Device):
        return device
    try:
        return Device(device)
    except NoPlatformError as exc:
        raise MissingInput(f"its topographies are generated on an OpenCL device: {exc}") from exc


def _topography(
    alpha: float, b: float, L_tilde: float, seed: int, device: Device, max_points: int
) -> dict:
    """One panel: the slider of draw 0, every ``ceil(Ls/max_points)``-th point (z in Rq)."""
    from ..surface import make_source

    model = Model.from_dimensionless(alpha, b, L_tilde)
    z = make_source(device, model).slider(seed, 0).get()
    step = -(-z.shape[0] // max_points)
    z = np.round(z[::step, ::step].astype(float), 3)
    x = np.arange(z.shape[0]) * step * model.grid.dx / model.psd.lambda0
    return {"alpha": alpha, "b": b, "delta_z": float(model.psd.delta_z), "x": x, "z": z}


def fig4_bandwidth(
    cases: Sequence[Case] = (), b_values: Sequence[float] = FIG4_B, alphas: np.ndarray = FIG4_ALPHAS
) -> tuple[Figure, dict]:
    """Fig. 4: the spectral bandwidth delta_z against alpha for several b (closed form).

    The curves are for ``kL -> 0`` (delta_z is then a function of alpha and b only); the
    campaign's PSD-model cases (``kL = 1/L``) are drawn as markers.

    Parameters
    ----------
    cases : sequence of Case, optional
    b_values : sequence of float
        One curve per b.
    alphas : numpy.ndarray
        The curves' abscissae.

    Returns
    -------
    Figure, dict
        Data: ``alpha``, ``{b: delta_z}`` curves and the campaign points.
    """
    curves = {f"{b:g}": [PSD(1.0, 0.0, b, 1.0, a).delta_z for a in alphas] for b in b_values}
    fig = Figure(layout="constrained")
    ax = fig.subplots()
    for (name, values), grey in zip(curves.items(), np.linspace(0.0, 0.65, len(curves))):
        ax.plot(alphas, values, color=str(grey), lw=1.1, label=f"b = {name}")
    points = [
        {"alpha": c.alpha, "b": c.b, "L_tilde": c.L_tilde, "delta_z": c.delta_z}
        for c in cases
        if c.is_psd
    ]
    if points:
        ax.plot(
            [p["alpha"] for p in points],
            [p["delta_z"] for p in points],
            ls="",
            marker="o",
            ms=4,
            mfc="none",
            mec="tab:red",
            mew=0.8,
            label=r"campaign ($k_L = 1/L$)",
        )
    ax.set(xlabel=r"$\alpha$", ylabel=r"$\delta_z$", ylim=(0, 1))
    inside_legend(ax, loc="lower center", ncols=2)
    return fig, {"alpha": alphas, "delta_z": curves, "kL": 0.0, "campaign": points}
