"""The spectral laws of d0 (alpha*, kl*, lambda0*, delta*) under the estimator's choices, and
how much they move with them.

The paper leaves two choices open: where the moment integrals of lambda0* and delta* stop
(:data:`PSD_CUTS`: the Nyquist wavenumber by default, or a multiple of ``ks_tilde``), and the
PSD estimator (Welch's segment length ``nperseg``, default a quarter of the trace, and its
window, default Hann). :func:`spectral_fits` gives the laws for one choice;
:func:`spectral_sensitivity` tabulates them over the cuts, three segment lengths and
:data:`SENSITIVITY_WINDOWS`, with each law's range.
"""

from __future__ import annotations

import numpy as np

from ..errors import ParameterError
from .fits import fit_kl_star, fit_tail_exponent
from .spectrum import psd, spectral_moments

PSD_CUTS = {"nyquist": None, "2ks": 2.0, "ks": 1.0}
"""Upper end of the moment integrals: the whole estimate (the default), or this multiple of
``ks_tilde``. The tail fit (alpha*) and the plateau fit (kl*) do not depend on it."""
DEFAULT_CUT = "nyquist"
SEGMENT_DIVISORS = (2, 4, 8)
"""Welch segment lengths tabulated: the trace's positions over these (4: the default)."""
SENSITIVITY_WINDOWS = ("hann", "boxcar")
"""Windows tabulated: the default, and none (the leakage the window is there to avoid)."""
LAWS = ("alpha_star", "kl_star_variance", "kl_star_paper", "lambda0_star", "delta_star")


def check_cut(psd_cut: str) -> float | None:
    """The multiple of ``ks_tilde`` where ``psd_cut`` stops the moment integrals (None: the
    Nyquist wavenumber), or a ParameterError naming ``psd_cut``."""
    if psd_cut not in PSD_CUTS:
        raise ParameterError("psd_cut", f"one of {', '.join(PSD_CUTS)}", psd_cut)
    return PSD_CUTS[psd_cut]


def spectral_fits(
    k: np.ndarray,
    S: np.ndarray,
    ks_tilde: float,
    sigma2: float,
    mean: float,
    psd_cut: str = DEFAULT_CUT,
) -> dict[str, float]:
    """The laws of one PSD estimate ``S(k)`` (one-sided, ``k`` in cycles per lambda0) of
    traces of variance ``sigma2`` and mean ``mean`` (Rq* units): ``alpha_star``,
    ``kl_star_variance``, ``kl_star_paper`` (cycles per lambda0), and ``lambda0_star``
    (lambda0), ``delta_star`` from the moments up to ``psd_cut`` (:data:`PSD_CUTS`)."""
    factor = check_cut(psd_cut)
    out = {"alpha_star": fit_tail_exponent(k, S, ks_tilde)}
    for variant in ("variance", "paper"):
        out[f"kl_star_{variant}"] = fit_kl_star(k, S, sigma2, mean, variant)[0]
    kept = slice(None) if factor is None else k <= factor * ks_tilde
    moms = spectral_moments(k[kept], S[kept])
    out.update({key: moms[key] for key in ("lambda0_star", "delta_star")})
    return out


def spectral_sensitivity(d0: np.ndarray, dU: float, ks_tilde: float) -> dict:
    """The laws of the draw-averaged PSD of ``d0`` (draws, positions; Rq* units, step
    ``dU`` in lambda0) for every cut, segment length and window: ``rows`` (one per choice,
    with ``nperseg``, ``window`` and ``psd_cut``), and per law its ``min``, ``max`` and
    ``relative_range`` (``(max - min)/|default|``, the default being a quarter-trace Hann
    segment to the Nyquist).
    A segment too short for the tail fit (fewer than 3 frequencies from ``ks_tilde`` to
    half the Nyquist: a short trace's eighth) is left out, and listed in ``left_out``."""
    sigma2, mean = float(np.mean(d0.var(axis=1))), float(np.mean(d0))
    n = d0.shape[1]
    lengths = sorted({max(8, n // d) for d in SEGMENT_DIVISORS} & set(range(8, n + 1)))
    rows, left_out = [], []
    for nperseg in lengths:
        for window in SENSITIVITY_WINDOWS:
            est = psd(d0, dU, nperseg, window)
            try:
                rows += [
                    {
                        "nperseg": nperseg,
                        "window": window,
                        "psd_cut": cut,
                        **spectral_fits(est.k, est.S, ks_tilde, sigma2, mean, cut),
                    }
                    for cut in PSD_CUTS
                ]
            except ParameterError as exc:  # too few frequencies for a fit: not estimable
                left_out.append({"nperseg": nperseg, "window": window, "why": str(exc)})
    default = next(
        r
        for r in rows
        if r["nperseg"] == max(8, n // 4) and r["window"] == "hann" and r["psd_cut"] == DEFAULT_CUT
    )
    ranges = {}
    for law in LAWS:
        values = [r[law] for r in rows]
        ranges[law] = {
            "default": default[law],
            "min": min(values),
            "max": max(values),
            "relative_range": (max(values) - min(values)) / abs(default[law]),
        }
    return {"rows": rows, "range": ranges, "left_out": left_out}
