"""Convergence of d0_tilde's statistics with the grid: points per shortest wavelength P.

For each small case, ``draws`` draws at each P (the same seed: draw k has the same continuous
surfaces at every P, only their sampling changes), the mean, std and skewness of d0_tilde
(each per draw, then averaged over draws). Each P's difference from the finest is paired by
draw, so its standard error is that of the difference alone. The mean is fitted as
``m(dU) = m_inf + a dU**2`` (weighted least squares on the paired differences), and ``a`` is
compared with the dx**2 law ``-m pi**2 / 24`` (``clrough.analysis.grid_bias``); the bias of
P = 12 is ``m(P=12) - m_inf``.

Usage: ``python bench/convergence.py [--draws 800] [--P 8,12,16,24,32]``; writes
``bench/results/convergence-<device>.json`` and prints the table (docs/convergence.md).
"""

import argparse
import math
import time

import numpy as np
from common import save
from scipy import stats

from clrough.analysis import grid_bias
from clrough.device import Device
from clrough.model import Model
from clrough.simulate import simulate

CASES = [(4.0, 0.46, 8.0), (3.2, 0.46, 12.0), (3.8, 1.0, 16.0)]


def per_draw(d0):
    """Per-draw mean, std (ddof 0) and skewness (bias=True) of d0 (draws, positions)."""
    d0 = d0.astype(np.float64)
    return {
        "mean": d0.mean(axis=1),
        "std": d0.std(axis=1),
        "skew": stats.skew(d0, axis=1, bias=True),
    }


def fit_dx2(dU, diff, se):
    """Weighted least squares of ``diff = c + a dU**2``: (c, a, se_c, se_a)."""
    X = np.stack([np.ones_like(dU), dU**2], axis=1) / se[:, None]
    coef, *_ = np.linalg.lstsq(X, diff / se, rcond=None)
    cov = np.linalg.inv(X.T @ X)
    return coef[0], coef[1], math.sqrt(cov[0, 0]), math.sqrt(cov[1, 1])


def study_case(case, points, draws, seed, device):
    """One case's statistics at each P, paired differences from the finest, the dx**2 fit."""
    stats_at, rows = {}, []
    for P in points:
        model = Model.from_dimensionless(*case, points_per_wavelength=P)
        t0 = time.perf_counter()
        run = simulate(model, draws=draws, seed=seed, device=device)
        stats_at[P] = (
            model.grid.dx / model.lambda0,
            per_draw(run.d0),
            time.perf_counter() - t0,
            model.grid.Ls,
        )
    finest = stats_at[max(points)][1]
    for P in points:
        dU, s, seconds, Ls = stats_at[P]
        row = {"P": P, "Ls": Ls, "dU": dU, "seconds": seconds}
        for key in s:
            diff = s[key] - finest[key]
            row[key] = float(s[key].mean())
            row[f"{key}_minus_finest"] = float(diff.mean())
            row[f"{key}_minus_finest_se"] = float(diff.std(ddof=1) / math.sqrt(draws))
        rows.append(row)
    return {
        "case": dict(zip(("alpha", "b", "L_tilde"), case)),
        "rows": rows,
        "fits": {key: _fit(rows, key) for key in ("mean", "std", "skew")},
    }


def _fit(rows, key):
    """The dx**2 fit of one statistic over P: continuum value, slope, P = 12's bias."""
    coarse = [r for r in rows if r[f"{key}_minus_finest_se"] > 0]  # the finest is exact 0
    dU = np.array([r["dU"] for r in rows])
    diff = np.array([r[f"{key}_minus_finest"] for r in rows])
    se = np.array([r[f"{key}_minus_finest_se"] for r in rows])
    se[se == 0] = min(r[f"{key}_minus_finest_se"] for r in coarse) / 10  # the reference
    c, a, se_c, se_a = fit_dx2(dU, diff, se)
    finest = next(r[key] for r in rows if r[f"{key}_minus_finest_se"] == 0)
    at12 = next(r for r in rows if r["P"] == 12)
    out = {
        "continuum": finest + c,
        "continuum_se": se_c,
        "slope_dU2": a,
        "slope_dU2_se": se_a,
        "bias_P12": at12[key] - (finest + c),
        "bias_P12_se": math.hypot(at12[f"{key}_minus_finest_se"], se_c),
    }
    if key == "mean":
        law = grid_bias(finest + c, 1.0)["mean_bias"]  # slope of the law per dU**2
        out.update(
            {"law_slope_dU2": law, "law_bias_P12": grid_bias(at12[key], at12["dU"])["mean_bias"]}
        )
    return out


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--draws", type=int, default=800)
    parser.add_argument("--P", default="8,12,16,24,32")
    parser.add_argument("--seed", type=int, default=7)
    args = parser.parse_args()
    points = sorted(int(p) for p in args.P.split(","))
    device = Device()
    results = {
        "draws": args.draws,
        "seed": args.seed,
        "points_per_wavelength": points,
        "cases": [study_case(c, points, args.draws, args.seed, device) for c in CASES],
    }
    for case in results["cases"]:
        print(case["case"])
        for r in case["rows"]:
            print(
                "  P={P:2d} Ls={Ls:4d} dU={dU:.4f} mean={mean:.4f} ({mean_minus_finest:+.5f}"
                " +- {mean_minus_finest_se:.5f}) std={std:.4f} ({std_minus_finest:+.5f} +- "
                "{std_minus_finest_se:.5f}) skew={skew:.4f} ({skew_minus_finest:+.5f} +- "
                "{skew_minus_finest_se:.5f}) {seconds:.1f} s".format(**r)
            )
        for key, fit in case["fits"].items():
            print(f"  {key}: " + ", ".join(f"{k} {v:.5g}" for k, v in fit.items()))
    save("convergence", device, results)


if __name__ == "__main__":
    main()
