"""The worked example of docs/measured.md: run ``python docs/measured_example.py OUTDIR``.

1. A synthetic Gaussian pair (alpha = 3.2, b = 0.46, L_tilde = 16, seed 0) written as
   SurfaceTopography NetCDF files in micrometres, read back by ``clrough scan`` and scanned:
   d0 equal to ``simulate``'s bit for bit (``--slider-face down --level none --rq-star
   sqrt(2) Rq``: simulate's slider is already seen from the track).
2. The same pair, on a long track, with its measured scales (default levelling, the
   heights-and-slopes estimator, the slider file taken as measured face-up and turned over,
   the default): the Gaussian theories against it, with the scales' spread over the
   estimators and the systematic error it gives each prediction; then with
   ``--slider-face down`` (another draw of the same law).
3. The pair clipped like a plateau-honed surface measured face-up (heights above +0.5 Rq
   cut to +0.5 Rq, both surfaces), the slider turned over (the default): the theories,
   from the clipped surfaces' own moments, against it; then the same files with
   ``--slider-face down`` (the slider's valleys facing the track), for comparison.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np
from scipy import stats
from SurfaceTopography import Topography

from clrough.case import Case
from clrough.cli import main
from clrough.model import Model
from clrough.results import analyze_run, comparison_table, scale_errors_text
from clrough.simulate import simulate

CLIP = 0.5  # plateau level, in Rq


def write_nc(path: Path, z: np.ndarray, dx: float) -> Path:
    """``z[y, x]`` as a SurfaceTopography NetCDF file (its arrays are ``[x, y]``), in um."""
    ny, nx = z.shape
    Topography(z.astype(np.float64).T, physical_sizes=(nx * dx, ny * dx),
               unit="µm").to_netcdf(str(path))
    return path


def scan(out: Path, track: Path, slider: Path, *extra: str) -> dict:
    """``clrough scan`` then ``clrough analyze``; the analysis."""
    argv = ["-q", "scan", "--track", str(track), "--slider", str(slider), "--out", str(out),
            "--overwrite", *extra]
    print("clrough " + " ".join(argv[1:]))
    assert main(argv) == 0
    return analyze_run(out)


def describe(label: str, result: dict, case: Case, z: np.ndarray) -> dict:
    m = case.summary["measured"]
    print(f"\n{label}: Rsk {stats.skew(z.ravel()):.3f}, Rku {stats.kurtosis(z.ravel()) + 3:.3f}"
          f", Rq* {m['Rq_star']:.4f} um, lambda0 {m['lambda0']:.4f} um, delta_z "
          f"{m['delta_z']:.4f}, L_tilde {m['L_tilde']:.3f}, N {case.N:.1f}, "
          f"positions {case.d0.shape[1]}")
    print(comparison_table(result))
    systematic = m["scales"]["systematic"]
    print("scales over the estimators (relative): " + ", ".join(
        f"{k} {100 * v['relative']:.1f} %" for k, v in systematic.items()))
    print(scale_errors_text(result))
    return {"Rsk": float(stats.skew(z.ravel())), "Rku": float(stats.kurtosis(z.ravel()) + 3),
            "Rq_star": m["Rq_star"], "lambda0": m["lambda0"], "delta_z": m["delta_z"],
            "L_tilde": m["L_tilde"], "N": case.N, "positions": case.d0.shape[1],
            "moments": {k: result["moments"][k]["value"] for k in ("mean", "std", "skew")},
            "theory": result["theory"], "relative_difference": result["relative_difference"],
            "scales_systematic": systematic,
            "prediction_systematic": result["scale_systematic"]["spread"]}


def main_example(root: Path) -> dict:
    root.mkdir(parents=True, exist_ok=True)
    record = {}
    # 1. bit for bit
    model = Model.from_dimensionless(3.2, 0.46, 16)
    run = simulate(model, draws=1, seed=0, keep_surfaces=True)
    run.write(root / "simulate", overwrite=True)
    slider, track = run.surfaces[0]
    dx = model.grid.dx
    files = [write_nc(root / f"{n}.nc", z, dx) for n, z in (("track", track),
                                                             ("slider", slider))]
    rq_star = math.sqrt(2.0) * model.Rq
    scan(root / "scan-bitwise", *files, "--slider-face", "down", "--level", "none",
         "--rq-star", repr(float(rq_star)))
    a, b = Case.read(root / "simulate"), Case.read(root / "scan-bitwise")
    same = bool(np.array_equal(a.d0, b.d0) and np.array_equal(a.contacts, b.contacts))
    record["bit_for_bit"] = {"positions": int(a.d0.shape[1]), "identical": same,
                             "max_abs_difference": float(np.abs(a.d0 - b.d0).max()),
                             "mean_d0_tilde": float(a.d0.mean())}
    print(f"bit for bit: {same} over {a.d0.shape[1]} positions "
          f"(mean d0/Rq* {a.d0.mean():.6f})")
    # 2. and 3.: a long track for the statistics (one draw: 40 Ls + 1 positions)
    long = simulate(Model.from_dimensionless(3.2, 0.46, 16, track_factor=41), draws=1,
                    seed=0, keep_surfaces=True)
    slider, track = (z.astype(np.float64) for z in long.surfaces[0])
    gauss = [write_nc(root / f"{n}-gauss.nc", z, dx) for n, z in (("track", track),
                                                                   ("slider", slider))]
    result = scan(root / "gauss", *gauss)
    record["gaussian"] = describe("Gaussian (measured moments)", result,
                                  Case.read(root / "gauss"), track)
    result = scan(root / "gauss-down", *gauss, "--slider-face", "down")
    record["gaussian_face_down"] = describe("Gaussian, --slider-face down", result,
                                            Case.read(root / "gauss-down"), track)
    clipped = [np.minimum(z, CLIP * z.std()) for z in (track, slider)]
    honed = [write_nc(root / f"{n}-clipped.nc", z, dx) for n, z in zip(("track", "slider"),
                                                                       clipped)]
    result = scan(root / "clipped", *honed)
    record["clipped"] = describe(f"clipped at +{CLIP} Rq (plateau-honed-like), slider "
                                 "turned over", result, Case.read(root / "clipped"), clipped[0])
    result = scan(root / "clipped-down", *honed, "--slider-face", "down")
    record["clipped_face_down"] = describe(f"clipped at +{CLIP} Rq, --slider-face down",
                                           result, Case.read(root / "clipped-down"),
                                           clipped[0])
    (root / "example.json").write_text(json.dumps(record, indent=2) + "\n")
    return record


if __name__ == "__main__":
    main_example(Path(sys.argv[1] if len(sys.argv) > 1 else "runs/measured-example"))
