r"""Statistics and spectra of the normal motion d0_tilde(u_tilde).

Inputs are arrays ``d0`` of shape ``(draws, positions)``: the dimensionless separation
``d0_tilde = d0/(sqrt(2) Rq)`` sampled every ``dU`` (``u_tilde = u/lambda0``). Wavenumbers are
in cycles per ``lambda0`` (``k_tilde = lambda0/wavelength``), as in the project's conventions.

PSD convention
--------------
``psd`` returns the **one-sided** density ``S1(k) = 2 S2(k)`` for ``0 < k < k_Nyquist`` (DC and
Nyquist bins not doubled), where ``S2`` is the two-sided density of the paper's moments
``m_i = int_{-oo}^{oo} |k|**i S2 dk = int_0^oo k**i S1 dk``. Estimator: Welch's averaged
periodogram (``scipy.signal.welch``): Hann window (periodic), segments of ``nperseg`` samples
(default a quarter of the trace) overlapping by half, each segment's mean removed, density
scaling ``|FFT(w x)|**2 dU / sum(w**2)``, averaged over segments and draws. Parseval then
holds exactly on the estimator's grid: ``sum(S1) * dk`` equals the average over segments and
draws of the window-weighted mean square ``sum(w**2 (x - xbar)**2) / sum(w**2)`` of the
mean-removed segments (``PSDEstimate.mean_square``).

One module per job:

``statistics.py``
    :func:`moments` (per draw and over draws), :func:`pooled_pdf`, and the tilted slider's
    supports (:func:`support_fractions`) and record (:func:`tilt_summary`).
``spectrum.py``
    :func:`psd` (the estimate above, a :class:`PSDEstimate`) and :func:`spectral_moments`.
``fits.py``
    :func:`fit_tail_exponent`, :func:`fit_kl_star` (with :func:`model_psd`,
    :func:`plateau_level`).
``estimators.py``
    The spectral laws under the estimator's choices (:func:`spectral_fits`) and their
    sensitivity to them (:func:`spectral_sensitivity`).
``grid.py``
    :func:`grid_bias`, the ``dx**2`` law of a grid maximum's shortfall.
``laws.py``
    The paper's empirical laws :func:`f1`, :func:`delta_star_law`, :func:`f2` (those that
    a case's parameters allow: :func:`empirical_laws`).

:func:`analyze` and :func:`analyze_tilt` (here) gather them into one JSON-serialisable dict.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from .base import check_d0, over_draws
from .bootstrap import bootstrap_ci
from .estimators import DEFAULT_CUT, PSD_CUTS, spectral_fits, spectral_sensitivity
from .fits import fit_kl_star, fit_tail_exponent, model_psd, plateau_level
from .grid import grid_bias
from .laws import delta_star_law, empirical_laws, f1, f2
from .spectrum import PSDEstimate, psd, spectral_moments
from .statistics import RMS_SLOPE, moments, pooled_pdf, support_fractions, tilt_summary

__all__ = [
    "PSD_CUTS",
    "RMS_SLOPE",
    "PSDEstimate",
    "analyze",
    "analyze_tilt",
    "bootstrap_ci",
    "delta_star_law",
    "empirical_laws",
    "f1",
    "f2",
    "fit_kl_star",
    "fit_tail_exponent",
    "grid_bias",
    "model_psd",
    "moments",
    "plateau_level",
    "pooled_pdf",
    "psd",
    "spectral_moments",
    "spectral_fits",
    "spectral_sensitivity",
    "support_fractions",
    "tilt_summary",
]


def _pdf_record(values: np.ndarray, bins: int | ArrayLike) -> dict[str, list]:
    """:func:`pooled_pdf` of ``values`` as lists: ``centres``, ``density``, ``error``."""
    return dict(
        zip(("centres", "density", "error"), (v.tolist() for v in pooled_pdf(values, bins)))
    )


def analyze(
    d0: ArrayLike,
    dU: float,
    ks_tilde: float,
    b: float | None = None,
    L_tilde: float | None = None,
    delta_z: float | None = None,
    bins: int | ArrayLike = 60,
    nperseg: int | None = None,
    psd_cut: str = DEFAULT_CUT,
    window: str = "hann",
) -> dict:
    """All statistics of a set of ``d0_tilde`` traces, as a JSON-serialisable dict.

    Parameters
    ----------
    d0 : array (draws, positions)
        Units of Rq*.
    dU : float
        Step of ``u_tilde`` (lambda0).
    ks_tilde : float
        Topographies' highest wavenumber times lambda0; lower end of the tail fit.
    b, L_tilde, delta_z : float, optional
        Model parameters, for the paper's empirical laws.
    bins : int, optional
        Histogram bins for the pooled pdf.
    nperseg : int, optional
        Welch segment length (see ``psd``).
    psd_cut : str
        Where the moment integrals of lambda0* and delta* stop (:data:`PSD_CUTS`).
    window : str
        Welch's segment window (``psd``).

    Returns
    -------
    dict
        ``moments``, ``confidence`` (:func:`bootstrap_ci` of the per-draw moments; None for
        one draw), ``pdf``, ``psd`` (k, S, dk, mean_square, nperseg, m0..m2), ``spectral``
        (``alpha_star``, ``kl_star_variance``, ``kl_star_paper``, ``lambda0_star``,
        ``delta_star``: each ``{"value"`` from the draw-averaged PSD, ``"spread"`` std over
        per-draw fits``}``), ``spectral_options`` (the ``nperseg``, ``window`` and ``psd_cut``
        used),
        ``spectral_sensitivity`` (:func:`spectral_sensitivity`) and ``laws`` (whichever the
        given parameters allow).
    """
    d0 = check_d0(d0)
    mom = moments(d0)
    est = psd(d0, dU, nperseg, window)
    sigma2 = float(np.mean(d0.var(axis=1)))
    mean = mom["mean"]["value"]
    value = spectral_fits(est.k, est.S, ks_tilde, sigma2, mean, psd_cut)
    per = [
        spectral_fits(est.k, s, ks_tilde, v, m, psd_cut)
        for s, v, m in zip(est.S_per_draw, d0.var(axis=1), d0.mean(axis=1))
    ]
    spectral = {
        key: {"value": float(value[key]), "spread": over_draws([p[key] for p in per])["spread"]}
        for key in value
    }
    moms = spectral_moments(est.k, est.S)
    return {
        "moments": mom,
        "confidence": bootstrap_ci(mom["per_draw"]),
        "pdf": _pdf_record(d0, bins),
        "psd": {
            "k": est.k.tolist(),
            "S": est.S.tolist(),
            "dk": est.dk,
            "mean_square": est.mean_square,
            "nperseg": est.nperseg,
            "sidedness": "one-sided",
            **{m: moms[m] for m in ("m0", "m1", "m2")},
        },
        "spectral": spectral,
        "spectral_options": {"nperseg": est.nperseg, "window": window, "psd_cut": psd_cut},
        "spectral_sensitivity": spectral_sensitivity(d0, dU, ks_tilde),
        "laws": empirical_laws(b, L_tilde, delta_z),
    }


def analyze_tilt(
    d_tilt: ArrayLike,
    angles: ArrayLike,
    support_count: ArrayLike,
    dU: float,
    bins: int | ArrayLike = 60,
    nperseg: int | None = None,
) -> dict:
    """Statistics of a tilted slider's traces, as a JSON-serialisable dict.

    Parameters
    ----------
    d_tilt : array (draws, positions)
        The load point's rest height, units of Rq*.
    angles : array (draws, positions, 2)
        Tilt slopes along x and y, units of Rq*/lambda0.
    support_count : array (draws, positions)
        Points the slider rests on (1, 2 or 3).
    dU : float
        Step of ``u_tilde`` (lambda0).

    Returns
    -------
    dict
        ``moments``, ``pdf`` and ``psd`` (k, S, m0..m2) of d_tilt as :func:`analyze` gives
        them for d0; ``angles``: per axis ``x``/``y`` the moments over draws and the pooled
        pdf; ``support_fractions``: the fraction of positions resting on 1, 2 and 3 points.
    """
    d_tilt = check_d0(d_tilt)
    est = psd(d_tilt, dU, nperseg)
    moms = spectral_moments(est.k, est.S)
    angles = np.asarray(angles, dtype=float)
    return {
        "moments": moments(d_tilt),
        "pdf": _pdf_record(d_tilt, bins),
        "psd": {
            "k": est.k.tolist(),
            "S": est.S.tolist(),
            "dk": est.dk,
            **{m: moms[m] for m in ("m0", "m1", "m2")},
        },
        "angles": {
            axis: {"moments": moments(angles[..., n]), "pdf": _pdf_record(angles[..., n], bins)}
            for n, axis in enumerate("xy")
        },
        "support_fractions": support_fractions(support_count),
    }
