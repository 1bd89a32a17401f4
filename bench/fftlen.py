"""Which FFT lengths generate fast: the smoothness bound of the grid count Ls, measured.

    python bench/fftlen.py [--targets 300 1000 4000 17000] [--workers 2]

For each target side L/dx0 (points) and each bound B, Ls is the smallest B-smooth count at or
above it (``clrough.model.smooth_ceil``). The generation of a track (Ls x 5 Ls) is dominated by
its two host transforms: the inverse real FFT of every row along x (length 5 Ls) and the
complex inverse FFT along y (length Ls) of the band-limited columns (5 Ls / 12). Both are
timed with ``scipy.fft`` on a block of rows (columns) and scaled to the whole track; the
estimate includes the extra points that rounding Ls up costs. The unrounded target is timed
too (the grid before smooth counts). Saves bench/results/fftlen-<machine>.json.
"""

import argparse

import numpy as np
import scipy.fft

from common import best_of, save
from clrough.device import Device
from clrough.model import smooth_ceil

BOUNDS = (5, 7, 11, 13)
ROWS, COLUMNS = 128, 1024


def prime_factors(n):
    out, p = [], 2
    while n > 1:
        while n % p == 0:
            out.append(p)
            n //= p
        p += 1
    return out


def track_seconds(Ls, workers):
    """Estimated seconds of the two host transforms of one Ls x 5 Ls track, and ns/point."""
    nx, ncols = 5 * Ls, 5 * Ls // 12 + 1
    rng = np.random.default_rng(0)
    rows = rng.standard_normal((ROWS, ncols, 2), np.float32).view(np.complex64)[..., 0]
    cols = rng.standard_normal((Ls, COLUMNS, 2), np.float32).view(np.complex64)[..., 0]
    t_x = best_of(lambda: scipy.fft.irfft(rows, n=nx, axis=1, workers=workers)) / (ROWS * nx)
    t_y = best_of(lambda: scipy.fft.ifft(cols, axis=0, workers=workers)) / (Ls * COLUMNS)
    return Ls * nx * t_x + Ls * ncols * t_y, t_x * 1e9, t_y * 1e9


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument(
        "--targets",
        type=int,
        nargs="+",
        default=[317, 499, 709, 1013, 1511, 2203, 3089, 3989, 5557, 8081, 11003, 14143, 16909],
    )
    p.add_argument("--workers", type=int, default=2)
    args = p.parse_args()
    rows, totals = [], {b: 0.0 for b in ("target", *BOUNDS)}
    for target in args.targets:
        seconds, ns_x, ns_y = track_seconds(target, args.workers)
        row = {
            "target": target,
            "factors": prime_factors(target),
            "target_s": seconds,
            "target_ns_x": ns_x,
            "target_ns_y": ns_y,
        }
        totals["target"] += seconds
        line = f"{target:6d} {str(prime_factors(target)):>22}: {seconds:7.3f} s"
        for bound in BOUNDS:
            Ls = smooth_ceil(target, bound)
            seconds, ns_x, ns_y = track_seconds(Ls, args.workers)
            row[f"{bound}"] = {"Ls": Ls, "s": seconds, "ns_x": ns_x, "ns_y": ns_y}
            totals[bound] += seconds
            line += f" | {bound}: {Ls:6d} {seconds:7.3f} s ({ns_x:.2f}/{ns_y:.2f} ns)"
        rows.append(row)
        print(line, flush=True)
    print("sum over targets: " + ", ".join(f"{k}: {v:.2f} s" for k, v in totals.items()))
    save(
        "fftlen",
        Device(None),
        {
            "workers": args.workers,
            "rows": ROWS,
            "columns": COLUMNS,
            "cases": rows,
            "total_s": {str(k): v for k, v in totals.items()},
        },
    )


if __name__ == "__main__":
    main()
