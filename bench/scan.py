"""Pruned against brute-force scan: wall time, work fraction, speed-up and efficiency.

    python bench/scan.py [--device SPEC] [--L 44 327 1389] [--brute-positions 4096]
                         [--check-positions 512] [--max-memory 11G]

For alpha = 4, b = 0.46 (the paper's Fig. 5 family) at each L_tilde: brute-force pairs/s and
its ratio to the device's subtract+max limit (bench/throughput.py's micro-kernel); pruned wall
time, fraction of the brute-force pairs it evaluates exactly, and the speed-up measured in the
same run. Above --brute-positions positions, brute force is timed on the first that many
positions only and extrapolated linearly (its cost is exactly proportional to positions); the
output says so. Both methods are checked equal (d0 bits and contacts) where both ran.
Cases too large to generate in one piece (L_tilde = 1389: Ls = 17280) are generated and
scanned in row slabs exactly as the simulator does (Simulation's memory plan, make_source's
streams, SlabMax), and the pruned time is the sum over slabs of the scan alone. Brute force is
far too slow there (~10^3 s): its time is ESTIMATED as the brute pairs/s measured on the
largest one-piece case of the same run times the case's pair count (printed and marked in the
JSON); brute force is also run on the first --check-positions positions, slab by slab, to check
the pruned d0 and contacts there and to give a second, direct rate at this Ls.
Without a streamed case, the pruned time at L_tilde = 1389 is estimated from the trend.
Saves bench/results/scan-<device>.json.
"""

import argparse
import sys
import time
from functools import partial

import numpy as np
import psutil
import pyopencl as cl
import pyopencl.array as cl_array

from common import best_of, save
from throughput import micro_pairs_per_s
from clrough.device import Device
from clrough.model import Model
from clrough.scan import SlabMax, make_scanner
from clrough.simulate import Simulation
from clrough.surface import SLIDER, TRACK, make_source

ALPHA, B = 4.0, 0.46
LARGEST = 1389  # the paper's largest case: Ls = 17280, 69121 positions


def timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


def stats_row(work, tiling):
    """The pruned scan's work record (a ``clrough.scan.Work``) as result-row fields."""
    return {
        "pruned_exact_pairs": work.exact_pairs,
        "pruned_fraction": work.fraction,
        **{f"pruned_{k}": v for k, v in work.tiles.items()},
        "tiles": tiling.as_dict(),
    }


def first_columns(device, rows, ncols):
    """Device copy of the first ``ncols`` columns of device array ``rows`` (ny, nx)."""
    ny, nx = rows.shape
    out = cl_array.empty(device.queue, (ny, ncols), np.float32)
    cl.enqueue_copy(
        device.queue,
        out.data,
        rows.data,
        src_origin=(0, 0),
        dst_origin=(0, 0),
        region=(ncols * 4, ny),
        src_pitches=(nx * 4,),
        dst_pitches=(ncols * 4,),
    )
    return out


def case_streamed(device, L, check_positions, max_memory, brute_rate):
    """Benchmark row of an L_tilde generated and scanned in row slabs (the simulator's way)."""
    model = Model.from_dimensionless(ALPHA, B, L)
    grid = model.grid
    npos, Ls = grid.positions, grid.Ls
    sim = Simulation(model, 1, device, scan="pruned", max_memory=max_memory)
    gen, queue, pruned = sim.generator, device.queue, sim.scanner
    brute = make_scanner(device, "brute")
    m = min(npos, check_positions)
    warm = [
        cl_array.to_device(queue, np.zeros(shape, np.float32)) for shape in ((40, 300), (40, 40))
    ]
    pruned(*warm), brute(*warm)  # kernels built and compiled before the timing
    slider, track = (
        gen.stream(shape, 0, 0, which)
        for shape, which in ((grid.slider_shape, SLIDER), (grid.track_shape, TRACK))
    )
    slabs, checks = SlabMax(pruned, npos), SlabMax(brute, m)
    pruned_s = brute_s = 0.0
    for y0, y1 in sim.plan.slabs:
        slider_rows, track_rows = slider.rows(y0, y1), track.rows(y0, y1)
        queue.finish()
        (_, t) = timed(partial(slabs.add, track_rows, slider_rows, y0))
        pruned_s += t
        sub = first_columns(device, track_rows, Ls + m - 1)
        queue.finish()
        (_, t) = timed(partial(checks.add, sub, slider_rows, y0))
        brute_s += t
        del slider_rows, track_rows, sub
    same = np.array_equal(
        checks.d0.view(np.uint32), slabs.d0[:m].view(np.uint32)
    ) and np.array_equal(checks.contacts, slabs.contacts[:m])
    brute_pairs = npos * Ls * Ls
    row = {
        "alpha": ALPHA,
        "b": B,
        "L_tilde": L,
        "Ls": Ls,
        "positions": npos,
        "slabs": [list(s) for s in sim.plan.slabs],
        "brute_pairs": int(brute_pairs),
        "brute_estimated": True,
        "brute_s": brute_pairs / brute_rate["pairs_per_s"] if brute_rate else None,
        "brute_estimate_note": (
            f"ESTIMATE: brute pairs/s measured at L_tilde = {brute_rate['L_tilde']:g} in this "
            "run times this case's pair count; not timed"
            if brute_rate
            else "no one-piece case in this run to take the brute rate from"
        ),
        "brute_rate_from_L_tilde": brute_rate["L_tilde"] if brute_rate else None,
        "brute_pairs_per_s": brute_rate["pairs_per_s"] if brute_rate else None,
        "brute_check_positions": m,
        "brute_check_s": brute_s,
        "brute_check_pairs_per_s": m * Ls * Ls / brute_s,
        "brute_s_from_check_rate": brute_pairs / (m * Ls * Ls / brute_s),
        "pruned_s": pruned_s,
        **stats_row(slabs.work, pruned.tiling),
        "identical": bool(same),
        "identical_positions": m,
    }
    row["speedup"] = row["brute_s"] / pruned_s if row["brute_s"] else None
    row["speedup_from_check_rate"] = row["brute_s_from_check_rate"] / pruned_s
    return row


def case(device, L, brute_positions, micro):
    """Benchmark row of one L_tilde (surfaces generated on the device in one piece), or None
    if they do not fit in memory."""
    model = Model.from_dimensionless(ALPHA, B, L)
    grid = model.grid
    need = 8 * 4 * np.prod(grid.track_shape)
    if need > psutil.virtual_memory().available:
        return None
    gen = make_source(device, model)
    track, slider = gen.track(0, 0), gen.slider(0, 0)
    device.queue.finish()
    npos, Ls = grid.positions, grid.Ls
    pruned = make_scanner(device, "pruned")
    result, _ = timed(lambda: pruned(track, slider))  # warm-up and result
    d0, at = result.d0, result.contacts
    pruned_s = best_of(lambda: pruned(track, slider), repeat=2)

    m = min(npos, brute_positions)
    sub = (
        track
        if m == npos
        else cl_array.to_device(device.queue, np.ascontiguousarray(track.get()[:, : Ls + m - 1]))
    )
    brute = make_scanner(device, "brute")
    check, _ = timed(lambda: brute(sub, slider))
    db, ab = check.d0, check.contacts
    brute_s = best_of(lambda: brute(sub, slider), repeat=3 if m * Ls * Ls < 1e10 else 1)
    same = np.array_equal(db.view(np.uint32), d0[:m].view(np.uint32)) and np.array_equal(ab, at[:m])
    brute_pairs = npos * Ls * Ls
    brute_full_s = brute_s * npos / m
    return {
        "alpha": ALPHA,
        "b": B,
        "L_tilde": L,
        "Ls": Ls,
        "positions": npos,
        "brute_pairs": int(brute_pairs),
        "brute_timed_positions": m,
        "brute_extrapolated": m < npos,
        "brute_s": brute_full_s,
        "brute_pairs_per_s": m * Ls * Ls / brute_s,
        "brute_over_micro": m * Ls * Ls / brute_s / micro,
        "pruned_s": pruned_s,
        **stats_row(result.work, pruned.tiling),
        "speedup": brute_full_s / pruned_s,
        "identical": bool(same),
        "identical_positions": m,
    }


def estimate_largest(rows):
    """Pruned time at the largest case from the measured trend of seconds per position."""
    done = [r for r in rows if "pruned_s" in r]
    if len(done) < 2:
        return None
    Ls = np.array([r["Ls"] for r in done], float)
    per_pos = np.array([r["pruned_s"] / r["positions"] for r in done])
    slope = np.polyfit(np.log(Ls), np.log(per_pos), 1)[0]
    big = Model.from_dimensionless(ALPHA, B, LARGEST).grid
    seconds = (
        done[-1]["pruned_s"] / done[-1]["positions"] * (big.Ls / Ls[-1]) ** slope * big.positions
    )
    return {
        "L_tilde": LARGEST,
        "Ls": big.Ls,
        "positions": big.positions,
        "per_position_exponent": float(slope),
        "pruned_s_estimate": float(seconds),
        "note": "ESTIMATE: power-law extrapolation of the measured pruned seconds per "
        "position in Ls, not a measurement",
    }


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--device")
    p.add_argument("--L", type=float, nargs="+", default=[44, 327, LARGEST])
    p.add_argument(
        "--brute-positions",
        type=int,
        default=4096,
        help="time brute force on at most this many positions, then extrapolate",
    )
    p.add_argument(
        "--check-positions",
        type=int,
        default=512,
        help="streamed cases: brute force on this many positions (one full 512-"
        "position block), to check and for a direct rate",
    )
    p.add_argument(
        "--max-memory",
        default="11G",
        help="streamed cases: memory budget of the slab plan (default 11G)",
    )
    p.add_argument(
        "--stream-from",
        type=float,
        default=float("inf"),
        help="stream the cases of L_tilde >= this even if they fit in one piece",
    )
    args = p.parse_args()
    sys.path.insert(0, str(__import__("pathlib").Path(__file__).resolve().parents[1]))
    from clrough.cli import parse_memory

    max_memory = parse_memory(args.max_memory)
    device = Device(args.device)
    micro = micro_pairs_per_s(device)
    print(f"device: {device.info['platform']}: {device.info['name']}")
    print(f"subtract+max micro-kernel: {micro:.3e} pairs/s")
    rows, brute_rate = [], None
    for L in sorted(args.L):
        row = case(device, L, args.brute_positions, micro) if L < args.stream_from else None
        if row is None:
            row = case_streamed(device, L, args.check_positions, max_memory, brute_rate)
            rows.append(row)
            print(
                f"L~={L:g} Ls={row['Ls']}: streamed in {len(row['slabs'])} slabs; pruned "
                f"{row['pruned_s']:.2f} s, fraction {row['pruned_fraction']:.2e}; brute "
                f"{row['brute_s'] or float('nan'):.0f} s ({row['brute_estimate_note']}), "
                f"speed-up {row['speedup'] or float('nan'):.0f}x; brute on the first "
                f"{row['brute_check_positions']} "
                f"positions: {row['brute_check_pairs_per_s']:.3e} pairs/s (speed-up "
                f"{row['speedup_from_check_rate']:.0f}x at that rate), identical there: "
                f"{row['identical']}"
            )
            continue
        rows.append(row)
        brute_rate = {"L_tilde": L, "pairs_per_s": row["brute_pairs_per_s"]}
        note = (
            f" (brute timed on {row['brute_timed_positions']} of {row['positions']} "
            "positions, extrapolated)"
            if row["brute_extrapolated"]
            else ""
        )
        print(
            f"L~={L:g} Ls={row['Ls']}: brute {row['brute_s']:.3f} s, "
            f"{row['brute_pairs_per_s']:.3e} pairs/s = {100 * row['brute_over_micro']:.0f} % "
            f"of micro{note}; pruned {row['pruned_s']:.3f} s, fraction "
            f"{row['pruned_fraction']:.2e}, speed-up {row['speedup']:.1f}x, "
            f"identical: {row['identical']}"
        )
    estimate = estimate_largest(rows) if LARGEST not in args.L else None
    if estimate:
        print(
            f"L~={LARGEST} Ls={estimate['Ls']}: pruned ~{estimate['pruned_s_estimate']:.0f} s "
            f"({estimate['note']})"
        )
    save("scan", device, {"micro_pairs_per_s": micro, "cases": rows, "largest": estimate})


if __name__ == "__main__":
    main()
