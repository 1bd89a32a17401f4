"""Pruned against brute-force scan: wall time, work fraction, speed-up and efficiency.

    python bench/scan.py [--device SPEC] [--L 44 327] [--brute-positions 2048]

For alpha = 4, b = 0.46 (the paper's Fig. 5 family) at each L_tilde: brute-force pairs/s and
its ratio to the device's subtract+max limit (bench/throughput.py's micro-kernel); pruned wall
time, fraction of the brute-force pairs it evaluates exactly, and the speed-up measured in the
same run. Above --brute-positions positions, brute force is timed on the first that many
positions only and extrapolated linearly (its cost is exactly proportional to positions); the
output says so. Both methods are checked equal (d0 bits and contacts) where both ran.
L_tilde = 1389 (Ls = 16909) is generated only if memory allows (~8x the track's bytes);
otherwise the script says so and gives an estimate from the trend instead.
Saves bench/results/scan-<device>.json.
"""

import argparse
import time

import numpy as np
import psutil
import pyopencl.array as cl_array

from common import best_of, save
from throughput import micro_pairs_per_s
from clrough.device import Device
from clrough.model import Model
from clrough.scan import Scanner
from clrough.surface import SurfaceGenerator

ALPHA, B = 4.0, 0.46
LARGEST = 1389  # the paper's largest case: Ls = 16909, 67637 positions


def timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


def case(device, L, brute_positions, micro):
    """Benchmark row of one L_tilde (surfaces generated on the device)."""
    model = Model.from_dimensionless(ALPHA, B, L)
    grid = model.grid
    need = 8 * 4 * np.prod(grid.track_shape)
    if need > psutil.virtual_memory().available:
        return {"L_tilde": L, "Ls": grid.Ls, "skipped": f"needs ~{need / 2**30:.0f} GiB to "
                "generate the surfaces in one piece (streamed generation is another issue)"}
    gen = SurfaceGenerator(device, model)
    track, slider = gen.track(0, 0), gen.slider(0, 0)
    device.queue.finish()
    npos, Ls = grid.positions, grid.Ls
    pruned = Scanner(device, "pruned")
    (d0, at), _ = timed(lambda: pruned(track, slider, contacts=True))  # warm-up and result
    pruned_s = best_of(lambda: pruned(track, slider), repeat=2)
    stats = pruned.last_stats

    m = min(npos, brute_positions)
    sub = track if m == npos else cl_array.to_device(
        device.queue, np.ascontiguousarray(track.get()[:, :Ls + m - 1]))
    brute = Scanner(device, "brute")
    (db, ab), _ = timed(lambda: brute(sub, slider, contacts=True))
    brute_s = best_of(lambda: brute(sub, slider), repeat=3 if m * Ls * Ls < 1e10 else 1)
    same = (np.array_equal(db.view(np.uint32), d0[:m].view(np.uint32))
            and np.array_equal(ab, at[:m]))
    brute_pairs = npos * Ls * Ls
    brute_full_s = brute_s * npos / m
    return {
        "alpha": ALPHA, "b": B, "L_tilde": L, "Ls": Ls, "positions": npos,
        "brute_pairs": int(brute_pairs),
        "brute_timed_positions": m, "brute_extrapolated": m < npos,
        "brute_s": brute_full_s, "brute_pairs_per_s": m * Ls * Ls / brute_s,
        "brute_over_micro": m * Ls * Ls / brute_s / micro,
        "pruned_s": pruned_s, "pruned_exact_pairs": stats["exact_pairs"],
        "pruned_fraction": stats["exact_pairs"] / brute_pairs,
        "pruned_coarse_bounds": stats["coarse_bounds"],
        "pruned_coarse_visits": stats["coarse_visits"], "pruned_fine_visits": stats["fine_visits"],
        "tiles": stats["tiles"], "speedup": brute_full_s / pruned_s,
        "identical": bool(same), "identical_positions": m,
    }


def estimate_largest(rows):
    """Pruned time at Ls = 16909 from the measured trend of seconds per position."""
    done = [r for r in rows if "pruned_s" in r]
    if len(done) < 2:
        return None
    Ls = np.array([r["Ls"] for r in done], float)
    per_pos = np.array([r["pruned_s"] / r["positions"] for r in done])
    slope = np.polyfit(np.log(Ls), np.log(per_pos), 1)[0]
    big = Model.from_dimensionless(ALPHA, B, LARGEST).grid
    seconds = done[-1]["pruned_s"] / done[-1]["positions"] * (big.Ls / Ls[-1]) ** slope \
        * big.positions
    return {"L_tilde": LARGEST, "Ls": big.Ls, "positions": big.positions,
            "per_position_exponent": float(slope), "pruned_s_estimate": float(seconds),
            "note": "ESTIMATE: power-law extrapolation of the measured pruned seconds per "
                    "position in Ls, not a measurement"}


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--device")
    p.add_argument("--L", type=float, nargs="+", default=[44, 327])
    p.add_argument("--brute-positions", type=int, default=4096,
                   help="time brute force on at most this many positions, then extrapolate")
    args = p.parse_args()
    device = Device(args.device)
    micro = micro_pairs_per_s(device)
    print(f"device: {device.info['platform']}: {device.info['name']}")
    print(f"subtract+max micro-kernel: {micro:.3e} pairs/s")
    rows = []
    for L in args.L:
        row = case(device, L, args.brute_positions, micro)
        rows.append(row)
        if "skipped" in row:
            print(f"L~={L:g} Ls={row['Ls']}: skipped, {row['skipped']}")
            continue
        note = (f" (brute timed on {row['brute_timed_positions']} of {row['positions']} "
                "positions, extrapolated)" if row["brute_extrapolated"] else "")
        print(f"L~={L:g} Ls={row['Ls']}: brute {row['brute_s']:.3f} s, "
              f"{row['brute_pairs_per_s']:.3e} pairs/s = {100 * row['brute_over_micro']:.0f} % "
              f"of micro{note}; pruned {row['pruned_s']:.3f} s, fraction "
              f"{row['pruned_fraction']:.2e}, speed-up {row['speedup']:.1f}x, "
              f"identical: {row['identical']}")
    estimate = estimate_largest(rows) if LARGEST not in args.L or any(
        "skipped" in r for r in rows) else None
    if estimate:
        print(f"L~={LARGEST} Ls={estimate['Ls']}: pruned ~{estimate['pruned_s_estimate']:.0f} s "
              f"({estimate['note']})")
    save("scan", device, {"micro_pairs_per_s": micro, "cases": rows, "largest": estimate})


if __name__ == "__main__":
    main()
