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
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike
from scipy import signal, stats
from scipy.optimize import minimize_scalar

from .errors import ParameterError
from .memory import MOMENTS_BLOCK_VALUES
from .spectral import bandwidth, central_wavelength


def _check_d0(d0: ArrayLike) -> np.ndarray:
    d0 = np.asarray(d0, dtype=float)
    if d0.ndim == 1:
        d0 = d0[None, :]
    if d0.ndim != 2 or d0.shape[1] < 8:
        raise ParameterError("d0", "an array (draws, positions) with >= 8 positions",
                             getattr(d0, "shape", None))
    return d0


def _check_varies(block: np.ndarray, first: int) -> None:
    """ParameterError naming ``d0`` if a trace of ``block`` (draws ``first``, ...) is
    constant: it has no distribution, skewness or spectrum to compare with a theory."""
    flat = np.flatnonzero(block.min(axis=1) == block.max(axis=1))
    if flat.size:
        raise ParameterError("d0", "a separation that varies along the track (draw "
                             f"{first + flat[0]} is constant, d0 = {block[flat[0], 0]:g}: "
                             "surfaces that never change the contact height)")


def _over_draws(values: ArrayLike) -> dict[str, float]:
    values = np.asarray(values, dtype=float)
    spread = values.std(ddof=1) if values.size > 1 else 0.0
    return {"value": float(values.mean()), "spread": float(spread)}


def moments(d0: ArrayLike) -> dict:
    """Mean, standard deviation and skewness of ``d0_tilde``, per draw and over draws.

    Parameters
    ----------
    d0 : array (draws, positions)
        Dimensionless separation (units of Rq*).

    Returns
    -------
    dict
        ``{"per_draw": {"mean", "std", "skew"}: lists, "mean"|"std"|"skew": {"value",
        "spread"}}``: per-draw population statistics (``std`` with ``ddof=0``, skewness
        ``scipy.stats.skew(bias=True)`` = ``m3/m2**1.5``); ``value`` is their mean over draws,
        ``spread`` their standard deviation over draws (``ddof=1``; 0 for a single draw).
    """
    d0 = np.asarray(d0)
    _check_d0(d0[:1] if d0.ndim == 2 else d0)
    d0 = d0[None, :] if d0.ndim == 1 else d0
    # blocks of draws in float64: the working memory stays ~MOMENTS_BLOCK_VALUES values
    # whatever the draws (each draw's statistics are its own row's: the same numbers)
    rows = max(1, MOMENTS_BLOCK_VALUES // d0.shape[1])
    parts = {"mean": [], "std": [], "skew": []}
    for i in range(0, max(len(d0), 1), rows):
        block = _check_d0(d0[i:i + rows])  # float64, one block at a time
        parts["mean"].append(block.mean(axis=1))
        parts["std"].append(block.std(axis=1))
        _check_varies(block, i)
        parts["skew"].append(stats.skew(block, axis=1))
    per = {k: np.concatenate(v) for k, v in parts.items()}
    out = {"per_draw": {k: v.tolist() for k, v in per.items()}}
    out.update({k: _over_draws(v) for k, v in per.items()})
    return out


def pooled_pdf(d0: ArrayLike,
               bins: int | ArrayLike = 60) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Histogram density of all draws pooled, with Poisson counting errors.

    Parameters
    ----------
    d0 : array (draws, positions)
        Units of Rq*.
    bins : int or sequence, optional
        As ``numpy.histogram``.

    Returns
    -------
    centres, density, error : arrays
        Bin centres (Rq*), density ``count/(n width)`` and its error ``sqrt(count)/(n width)``
        (1/Rq*).
    """
    x = _check_d0(d0).ravel()
    count, edges = np.histogram(x, bins=bins)
    norm = x.size * np.diff(edges)
    return 0.5 * (edges[1:] + edges[:-1]), count / norm, np.sqrt(count) / norm


@dataclass(frozen=True)
class PSDEstimate:
    """One-sided PSD of ``d0_tilde`` (see the module docstring).

    Attributes
    ----------
    k : array
        Wavenumbers, cycles per lambda0, ``0, dk, ..., k_Nyquist``.
    S : array
        One-sided density (Rq***2 lambda0), averaged over draws.
    S_per_draw : array (draws, len(k))
        The same per draw.
    dk : float
        Grid step ``1/(nperseg dU)``.
    mean_square : float
        The quantity Parseval equates with ``sum(S) dk``.
    nperseg : int
        Segment length, samples.
    """

    k: np.ndarray
    S: np.ndarray
    S_per_draw: np.ndarray
    dk: float
    mean_square: float
    nperseg: int


def psd(d0: ArrayLike, dU: float, nperseg: int | None = None) -> PSDEstimate:
    """Welch estimate of the one-sided PSD of ``d0_tilde(u_tilde)``, averaged over draws.

    Parameters
    ----------
    d0 : array (draws, positions)
        Units of Rq*.
    dU : float
        Step of ``u_tilde`` (units of lambda0).
    nperseg : int, optional
        Segment length (samples); default ``positions // 4`` (7 half-overlapping segments).

    Returns
    -------
    PSDEstimate
    """
    d0 = _check_d0(d0)
    if not (np.isscalar(dU) and dU > 0):
        raise ParameterError("dU", "> 0", dU)
    n = d0.shape[1]
    nperseg = max(8, n // 4) if nperseg is None else int(nperseg)
    if not 8 <= nperseg <= n:
        raise ParameterError("nperseg", f"in [8, {n}]", nperseg)
    k, S = signal.welch(d0, fs=1.0 / dU, window="hann", nperseg=nperseg,
                        noverlap=nperseg // 2, detrend="constant", scaling="density", axis=-1)
    return PSDEstimate(k=k, S=S.mean(axis=0), S_per_draw=S, dk=float(k[1] - k[0]),
                       mean_square=_windowed_mean_square(d0, nperseg), nperseg=nperseg)


def _windowed_mean_square(d0: np.ndarray, nperseg: int) -> float:
    """Average over draws and Welch segments of ``sum(w**2 (x - xbar)**2) / sum(w**2)``."""
    w = signal.get_window("hann", nperseg)
    step = nperseg - nperseg // 2
    starts = range(0, d0.shape[1] - nperseg + 1, step)
    seg = np.stack([d0[:, s:s + nperseg] for s in starts], axis=1)
    seg = seg - seg.mean(axis=-1, keepdims=True)
    return float(np.mean(np.sum(w**2 * seg**2, axis=-1)) / np.sum(w**2))


def _fit_range(k: np.ndarray, k_min: float, k_max: float | None) -> np.ndarray:
    k_max = 0.5 * k[-1] if k_max is None else k_max
    sel = (k >= k_min) & (k <= k_max) & (k > 0)
    if sel.sum() < 3:
        raise ParameterError("k_min, k_max", "a range holding >= 3 frequencies", (k_min, k_max))
    return sel


def fit_tail_exponent(k: ArrayLike, S: ArrayLike, k_min: float,
                      k_max: float | None = None) -> float:
    """Exponent ``alpha*`` of the PSD tail ``S ~ k**-alpha*`` by least squares in log-log.

    Parameters
    ----------
    k, S : arrays
        Wavenumbers (cycles per lambda0) and PSD (any sidedness).
    k_min : float
        Lower end of the fit, e.g. ``ks_tilde`` (the topographies' highest wavenumber).
    k_max : float, optional
        Upper end; default half the highest frequency (Nyquist). Aliasing of a ``k**-4``
        tail adds ``(k/(2 k_N - k))**4`` relative to the true level: 1.2% at ``k_N/2`` but 20%
        at ``0.8 k_N``, flattening the top of the range.

    Returns
    -------
    float
        ``-slope`` of ``log S`` against ``log k`` (unweighted least squares).
    """
    k, S = np.asarray(k, float), np.asarray(S, float)
    sel = _fit_range(k, k_min, k_max)
    slope = np.polyfit(np.log(k[sel]), np.log(S[sel]), 1)[0]
    return float(-slope)


def model_psd(k: ArrayLike, kl_star: float, S0_star: float) -> np.ndarray | float:
    """The paper's Eq. k-4: ``S0*`` below ``kl*``, ``S0* (kl*/k)**4`` above."""
    k = np.abs(np.asarray(k, dtype=float))
    return S0_star * np.where(k < kl_star, 1.0, (kl_star / np.maximum(k, kl_star)) ** 4)


def plateau_level(kl_star: float, sigma2: float, mean: float | None = None,
                  variant: Literal["variance", "paper"] = "variance") -> float:
    """One-sided plateau ``2 S0*`` of the model tied to the signal's zeroth moment.

    ``"variance"``: two-sided zeroth moment ``(8/3) S0* kl* = sigma2`` -> one-sided level
    ``3 sigma2 / (4 kl*)``. ``"paper"``: the paper's literal ``(3/4) sqrt(sigma2 + mean**2)/kl*``,
    read as the one-sided level (the sidedness for which 3/4 is a zeroth-moment factor),
    although it ties the moment to an rms, not a mean square.
    """
    if variant == "variance":
        return 0.75 * sigma2 / kl_star
    if variant == "paper":
        if mean is None:
            raise ParameterError("mean", "given for variant 'paper'")
        return 0.75 * np.sqrt(sigma2 + mean**2) / kl_star
    raise ParameterError("variant", "'variance' or 'paper'", variant)


def fit_kl_star(k: ArrayLike, S: ArrayLike, sigma2: float, mean: float | None = None,
                variant: Literal["variance", "paper"] = "variance",
                k_max: float | None = None) -> tuple[float, float]:
    """Fit the crossover ``kl*`` of Eq. k-4 to a one-sided PSD under the zeroth-moment constraint.

    Minimises ``sum (log S - log model)**2`` over ``0 < k <= k_max`` (one parameter, bounded
    to the fitted range); the level follows from ``plateau_level``.

    Parameters
    ----------
    k, S : arrays
        Wavenumbers (cycles per lambda0) and one-sided PSD (as ``psd``).
    sigma2 : float
        Variance of ``d0_tilde - <d0_tilde>`` (Rq***2).
    mean : float, optional
        ``<d0_tilde>``, needed by ``variant="paper"``.
    variant : {"variance", "paper"}, optional
    k_max : float, optional
        Upper end of the fit; default half the Nyquist frequency (see ``fit_tail_exponent``).

    Returns
    -------
    kl_star, S0_star : float
        Crossover (cycles per lambda0) and one-sided plateau level.
    """
    k, S = np.asarray(k, float), np.asarray(S, float)
    sel = _fit_range(k, 0.0, k_max)
    kk, logS = k[sel], np.log(S[sel])

    def cost(log_kl: float) -> float:
        kl = np.exp(log_kl)
        return np.sum((logS - np.log(model_psd(kk, kl, plateau_level(kl, sigma2, mean, variant))))
                      ** 2)

    res = minimize_scalar(cost, bounds=(np.log(kk[0]), np.log(kk[-1])), method="bounded",
                          options={"xatol": 1e-10})
    kl = float(np.exp(res.x))
    return kl, float(plateau_level(kl, sigma2, mean, variant))


def spectral_moments(k: ArrayLike, S: ArrayLike) -> dict[str, float]:
    """Moments, central wavelength and bandwidth of a one-sided PSD on a uniform grid.

    ``m_i = int_{-oo}^{oo} |k|**i S2 dk = int_0^oo k**i S dk`` by the Riemann sum
    ``sum(k**i S) dk`` over the grid (so ``m0`` equals ``PSDEstimate.mean_square`` exactly).

    Parameters
    ----------
    k, S : arrays
        Uniform wavenumbers from 0 (cycles per lambda0) and one-sided PSD.

    Returns
    -------
    dict
        ``m0, m1, m2``; ``lambda0_star = sqrt(m0/m2)/2`` (lambda0);
        ``delta_star = sqrt(1 - m1**2/(m0 m2))``.
    """
    k, S = np.asarray(k, float), np.asarray(S, float)
    dk = k[1] - k[0]
    if not np.allclose(np.diff(k), dk):
        raise ParameterError("k", "a uniform grid")
    m0, m1, m2 = (float(np.sum(k**i * S) * dk) for i in range(3))
    return {"m0": m0, "m1": m1, "m2": m2, "lambda0_star": central_wavelength(m0, m2),
            "delta_star": bandwidth(m0, m1, m2)}


def f1(b: ArrayLike, L_tilde: ArrayLike) -> np.ndarray | float:
    """Paper's Eq. f1: ``kl* ~ (5.18e-5 / b**1.54 + 0.0584) L_tilde**0.0892`` (cycles/lambda0)."""
    return (5.18e-5 / np.asarray(b, float) ** 1.54 + 0.0584) * np.asarray(L_tilde, float) ** 0.0892


def delta_star_law(delta_z: ArrayLike) -> np.ndarray | float:
    """Paper's Eq. deltatilde: ``delta* ~ 0.38 delta_z**2 + 0.58``."""
    return 0.38 * np.asarray(delta_z, float) ** 2 + 0.58


def f2(delta_z: ArrayLike, L_tilde: ArrayLike) -> np.ndarray | float:
    """Paper's Eq. lambdatilde: ``lambda0* ~ -0.178 delta_z + 1.50 / L_tilde**0.0685`` (lambda0)."""
    return -0.178 * np.asarray(delta_z, float) + 1.50 / np.asarray(L_tilde, float) ** 0.0685


def _spectral_fits(k: np.ndarray, S: np.ndarray, ks_tilde: float, sigma2: float,
                   mean: float) -> dict[str, float]:
    out = {"alpha_star": fit_tail_exponent(k, S, ks_tilde)}
    for variant in ("variance", "paper"):
        out[f"kl_star_{variant}"] = fit_kl_star(k, S, sigma2, mean, variant)[0]
    out.update({key: spectral_moments(k, S)[key] for key in ("lambda0_star", "delta_star")})
    return out


def analyze(d0: ArrayLike, dU: float, ks_tilde: float, b: float | None = None,
            L_tilde: float | None = None, delta_z: float | None = None,
            bins: int | ArrayLike = 60, nperseg: int | None = None) -> dict:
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

    Returns
    -------
    dict
        ``moments``, ``pdf``, ``psd`` (k, S, dk, mean_square, nperseg, m0..m2), ``spectral``
        (``alpha_star``, ``kl_star_variance``, ``kl_star_paper``, ``lambda0_star``,
        ``delta_star``: each ``{"value"`` from the draw-averaged PSD, ``"spread"`` std over
        per-draw fits``}``) and ``laws`` (whichever the given parameters allow).
    """
    d0 = _check_d0(d0)
    mom = moments(d0)
    centres, density, error = pooled_pdf(d0, bins)
    est = psd(d0, dU, nperseg)
    sigma2 = float(np.mean(d0.var(axis=1)))
    mean = mom["mean"]["value"]
    value = _spectral_fits(est.k, est.S, ks_tilde, sigma2, mean)
    per = [_spectral_fits(est.k, s, ks_tilde, v, m)
           for s, v, m in zip(est.S_per_draw, d0.var(axis=1), d0.mean(axis=1))]
    spectral = {key: {"value": float(value[key]),
                      "spread": _over_draws([p[key] for p in per])["spread"]} for key in value}
    moms = spectral_moments(est.k, est.S)
    return {
        "moments": mom,
        "pdf": {"centres": centres.tolist(), "density": density.tolist(),
                "error": error.tolist()},
        "psd": {"k": est.k.tolist(), "S": est.S.tolist(), "dk": est.dk,
                "mean_square": est.mean_square, "nperseg": est.nperseg,
                "sidedness": "one-sided", **{m: moms[m] for m in ("m0", "m1", "m2")}},
        "spectral": spectral,
        "laws": _laws(b, L_tilde, delta_z),
    }


def analyze_tilt(d_tilt: ArrayLike, angles: ArrayLike, support_count: ArrayLike, dU: float,
                 bins: int | ArrayLike = 60, nperseg: int | None = None) -> dict:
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
    d_tilt = _check_d0(d_tilt)
    centres, density, error = pooled_pdf(d_tilt, bins)
    est = psd(d_tilt, dU, nperseg)
    moms = spectral_moments(est.k, est.S)
    angles = np.asarray(angles, dtype=float)
    counts = np.bincount(np.asarray(support_count).ravel(), minlength=4)[1:4]
    return {
        "moments": moments(d_tilt),
        "pdf": {"centres": centres.tolist(), "density": density.tolist(),
                "error": error.tolist()},
        "psd": {"k": est.k.tolist(), "S": est.S.tolist(), "dk": est.dk,
                **{m: moms[m] for m in ("m0", "m1", "m2")}},
        "angles": {axis: {"moments": moments(angles[..., n]),
                          "pdf": dict(zip(("centres", "density", "error"),
                                          (v.tolist() for v in pooled_pdf(angles[..., n], bins))))}
                   for n, axis in enumerate("xy")},
        "support_fractions": {str(k): float(c / counts.sum()) for k, c in zip((1, 2, 3), counts)},
    }


RMS_SLOPE = np.pi / 2
"""rms slope of one topography along an axis, Rq*/lambda0: pi sqrt(2 M2) over
Rq*/lambda0 = 2 sqrt(2 M2) (``lambda0 = sqrt(M0/M2)/2``, ``Rq* = sqrt(2 M0)``)."""


def tilt_summary(tilt: dict[str, np.ndarray], rq_star_over_lambda0: float) -> dict:
    """The ``tilt`` record of ``summary.json``: d_tilt_tilde's moments (:func:`moments`), the
    fractions of positions resting on 1, 2 and 3 points, the angles' standard deviation per
    axis (Rq*/lambda0) and over the topographies' rms slope per axis (``RMS_SLOPE``), the
    largest angle over it, the factor that makes the angles radians and the largest (rad)."""
    stats = moments(tilt["d_tilt"])
    counts = np.bincount(np.asarray(tilt["support_count"]).ravel(), minlength=4)[1:4]
    angles = np.asarray(tilt["tilt_angles"], dtype=float)
    return {**{k: stats[k] for k in ("mean", "std", "skew")},
            "support_fractions": {str(n): float(c / counts.sum())
                                  for n, c in zip((1, 2, 3), counts)},
            "angle_std": [float(a) for a in angles.reshape(-1, 2).std(axis=0)],
            "angle_std_over_rms_slope": [float(a) / RMS_SLOPE
                                         for a in angles.reshape(-1, 2).std(axis=0)],
            "max_angle_over_rms_slope": float(np.abs(angles).max() / RMS_SLOPE),
            "rq_star_over_lambda0": float(rq_star_over_lambda0),
            "max_angle_rad": float(np.abs(angles).max() * rq_star_over_lambda0)}


def _laws(b: float | None, L_tilde: float | None, delta_z: float | None) -> dict[str, float]:
    laws = {}
    if b is not None and L_tilde is not None:
        laws["kl_star_f1"] = float(f1(b, L_tilde))
    if delta_z is not None:
        laws["delta_star"] = float(delta_star_law(delta_z))
        if L_tilde is not None:
            laws["lambda0_star_f2"] = float(f2(delta_z, L_tilde))
    return laws
