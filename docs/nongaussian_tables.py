"""The tables of docs/nongaussian.md: realised skewness, kurtosis and PSD of Johnson-translated
surfaces against their targets, over a grid of (S, K).

Each case draws ``--draws`` (slider, track) pairs of one PSD (no scan) and, with the same
seeds, the Gaussian fields they were translated from, so the PSD ratio is paired (the same
phases): the realised spectrum of T(g) over the realised spectrum of g, per band, free of
g's own sampling noise. Prints Markdown and writes the numbers as JSON::

    python docs/nongaussian_tables.py --out docs/nongaussian_tables.json
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import platform
import time

import numpy as np
from scipy import stats

from clrough.device import Device
from clrough.model import Model, check_heights
from clrough.model.johnson import sb_kurtosis_min
from clrough.surface import SLIDER, TRACK, make_source

SKEWNESS = (-3.0, -2.0, -1.0, -0.5, 0.0, 0.5, 1.0)
KURTOSIS = (3.0, 4.0, 6.0, 8.0, 10.0)


def radial_power(h: np.ndarray, dx: float, edges: np.ndarray) -> np.ndarray:
    """The periodogram's power (|FFT|**2, Parseval-normalised to the variance) summed over
    radial wavenumber bins ``edges`` (cycles per length), and above the last edge."""
    ny, nx = h.shape
    power = np.abs(np.fft.rfft2(h - h.mean())) ** 2 / (nx * ny) ** 2
    power[:, 1:(nx + 1) // 2] *= 2  # the half spectrum's columns stand for two modes
    ky, kx = np.fft.fftfreq(ny, dx), np.fft.rfftfreq(nx, dx)
    k = np.hypot(*np.meshgrid(kx, ky))
    which = np.digitize(k, edges)
    return np.bincount(which.ravel(), power.ravel(), len(edges) + 1)[1:]


def gradient_power(h: np.ndarray, dx: float) -> float:
    """``M2`` of the periodogram: the mean of |k|**2 |F|**2 (cycles**2; a ratio is used)."""
    ny, nx = h.shape
    F = np.fft.fft2(h)
    ky, kx = np.fft.fftfreq(ny, dx), np.fft.fftfreq(nx, dx)
    return float((np.add.outer(ky**2, kx**2) * np.abs(F) ** 2).sum())


def case(device: Device, s: float, k: float, draws: int, L: float) -> dict:
    model = Model.from_dimensionless(3.5, 0.2, L, skewness=s, kurtosis=k)
    gauss = dataclasses.replace(model, marginal=None)
    psd, dx = model.psd, model.grid.dx
    edges = np.array([psd.kL, psd.kl, psd.ks / 2, psd.ks])
    translated, plain = make_source(device, model), make_source(device, gauss)
    moments, bands, slopes = [], [], []
    for draw in range(draws):
        for surface in (TRACK, SLIDER):
            shape = model.grid.track_shape if surface == TRACK else model.grid.slider_shape
            h = translated.heights(shape, 7, draw, surface).get().astype(float)
            g = plain.heights(shape, 7, draw, surface).get().astype(float)
            outward = h if surface == TRACK else -h  # the slider's skewness is seen outward
            if surface == TRACK:
                moments.append((stats.skew(outward.ravel()),
                                stats.kurtosis(outward.ravel(), fisher=False),
                                stats.skew(g.ravel()), stats.kurtosis(g.ravel(), fisher=False)))
                bands.append(radial_power(h, dx, edges) / radial_power(g, dx, edges).sum())
                slopes.append(gradient_power(h, dx) / gradient_power(g, dx))
            else:
                moments[-1] += (stats.skew(outward.ravel()),
                                stats.kurtosis(outward.ravel(), fisher=False))
    m = np.array(moments)
    fit = model.marginal
    factors = fit.spectral_factors if fit else {"linear": 1.0, "slope": 1.0}
    return {"skewness": s, "kurtosis": k, "family": fit.family if fit else "Gaussian",
            "draws": draws, "L_tilde": L, "track_shape": list(model.grid.track_shape),
            "track_skew": [m[:, 0].mean(), m[:, 0].std(ddof=1)],
            "track_kurt": [m[:, 1].mean(), m[:, 1].std(ddof=1)],
            "gauss_skew": [m[:, 2].mean(), m[:, 2].std(ddof=1)],
            "gauss_kurt": [m[:, 3].mean(), m[:, 3].std(ddof=1)],
            "slider_skew": [m[:, 4].mean(), m[:, 4].std(ddof=1)],
            "slider_kurt": [m[:, 5].mean(), m[:, 5].std(ddof=1)],
            "band_power": np.mean(bands, axis=0).tolist(),  # of T(g), over g's total
            "band_edges": ["kL", "kl", "ks/2", "ks", "above ks"],
            "linear_fraction": factors["linear"], "slope_factor": factors["slope"],
            "slope_realised": [float(np.mean(slopes)), float(np.std(slopes, ddof=1))]}


def markdown(rows: list[dict]) -> str:
    draws = rows[0]["draws"]
    lines = [f"Realised moments ({draws} draws of the track, {draws} of the slider seen "
             "outward; mean over draws ± its standard error, sd/√draws):", "",
             "| S | K | family | track skew | track kurt | slider skew | slider kurt | "
             "sd skew (1 draw) | sd kurt (1 draw) |", "|---|---|---|---|---|---|---|---|---|"]
    se = np.sqrt(draws)
    for r in rows:
        ts, tk, ss, sk = (r[f] for f in ("track_skew", "track_kurt", "slider_skew",
                                         "slider_kurt"))
        lines.append(f"| {r['skewness']:g} | {r['kurtosis']:g} | {r['family']} | "
                     f"{ts[0]:.3f} ± {ts[1] / se:.3f} | {tk[0]:.3f} ± {tk[1] / se:.3f} | "
                     f"{ss[0]:.3f} ± {ss[1] / se:.3f} | {sk[0]:.3f} ± {sk[1] / se:.3f} | "
                     f"{ts[1]:.3f} | {tk[1]:.3f} |")
    lines += ["", "Realised spectrum of the track T(g) over its Gaussian g (same phases): "
              "the power in each band as a fraction of g's variance (g: "
              "[kL, kl) plateau, [kl, ks/2), [ks/2, ks], nothing above ks), c₁² the "
              "variance left in g's own spectrum (theory), and M2 of T(g) over g's, "
              "theory E[T'(Z)²] and realised:", "",
              "| S | K | [kL, kl) | [kl, ks/2) | [ks/2, ks] | > ks | c₁² | M2 ratio theory | "
              "M2 ratio realised |", "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        b = r["band_power"]
        lines.append(f"| {r['skewness']:g} | {r['kurtosis']:g} | {b[0]:.4f} | {b[1]:.4f} | "
                     f"{b[2]:.4f} | {b[3]:.4f} | {r['linear_fraction']:.4f} | "
                     f"{r['slope_factor']:.4f} | {r['slope_realised'][0]:.4f} ± "
                     f"{r['slope_realised'][1] / se:.4f} |")
    return "\n".join(lines)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--draws", type=int, default=16)
    p.add_argument("--L", type=float, default=16.0)
    p.add_argument("--out", help="JSON file of the numbers")
    args = p.parse_args()
    device, rows, start = Device(), [], time.perf_counter()
    for s in SKEWNESS:
        for k in KURTOSIS:
            if k > sb_kurtosis_min(s) or (s, k) == (0.0, 3.0):
                check_heights(s, k)
                rows.append(case(device, s, k, args.draws, args.L))
    text = markdown(rows)
    print(text)
    skipped = [(s, k) for s in SKEWNESS for k in KURTOSIS
               if not (k > sb_kurtosis_min(s) or (s, k) == (0.0, 3.0))]
    print(f"\nrefused (outside the fitted family): {skipped}")
    if args.out:
        with open(args.out, "w") as f:
            json.dump({"rows": rows, "refused": skipped, "device": device.info,
                       "machine": platform.platform(), "seconds": time.perf_counter() - start,
                       "model": {"alpha": 3.5, "b": 0.2}}, f, indent=1, default=float)


if __name__ == "__main__":
    main()
