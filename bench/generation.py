"""Generation throughput against a bare scipy.fft of the same shapes, in one process.

    python bench/generation.py [--L 327 1389] [--repeat 6] [--max-memory 12G] [--device SPEC]

For each L~ (alpha = 4, b = 0.46) a Simulation generates and scans draws after one warm-up
draw (fresh pages are slow to touch on these virtual machines: the warm-up pays for them, as
any draw after the first of a run does). Its generation time (spectral fill, the two
transform passes into the slab buffers) is compared with the bare transforms of the same
band-limited data: the inverse FFT along y of the kept columns of both surfaces, in place,
and the inverse real FFT of every row along x in chunks of rows. Both are timed alternately,
best of ``repeat``. Saves bench/results/generation-<device>.json.
"""

import argparse
import time

import numpy as np

from common import bare_transforms, save
from clrough.cli import parse_memory
from clrough.device import Device
from clrough.model import Model
from clrough.simulate import Simulation

ALPHA, B = 4.0, 0.46


def best_times(sim, repeat):
    """Best generation, scan and bare-transform seconds of one draw, timed alternately
    ``repeat`` times after a warm-up of each (timings here swing by tens of per cent)."""
    bare = bare_transforms(sim.model, sim.generator.fft.workers)
    sim.draw(0, 0, {"generate_s": 0.0, "scan_s": 0.0})
    bare()
    best = {"generate_s": np.inf, "scan_s": np.inf, "bare_s": np.inf}
    for draw in range(1, repeat + 1):
        timings = {"generate_s": 0.0, "scan_s": 0.0}
        sim.draw(0, draw, timings)
        t0 = time.perf_counter()
        bare()
        timings["bare_s"] = time.perf_counter() - t0
        best = {k: min(best[k], timings[k]) for k in best}
    return best


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--L", type=float, nargs="+", default=[327, 1389])
    p.add_argument(
        "--repeat",
        type=int,
        default=6,
        help="timed draws per case (half of them, at least 2, for L~ >= 1000)",
    )
    p.add_argument("--max-memory", type=parse_memory, default=parse_memory("12G"))
    p.add_argument("--device")
    args = p.parse_args()
    device = Device(args.device)
    rows = []
    for L in args.L:
        model = Model.from_dimensionless(ALPHA, B, L)
        sim = Simulation(model, draws=1, device=device, fft="scipy", max_memory=args.max_memory)
        best = best_times(sim, args.repeat if L < 1000 else max(2, args.repeat // 2))
        bare = best["bare_s"]
        grid = model.grid
        track_points = grid.track_shape[0] * grid.track_shape[1]
        row = {
            "alpha": ALPHA,
            "b": B,
            "L_tilde": L,
            "Ls": grid.Ls,
            "track_shape": list(grid.track_shape),
            "slabs": len(sim.plan.slabs),
            "slab_rows": sim.plan.slab_rows,
            "generate_s": best["generate_s"],
            "scan_s": best["scan_s"],
            "bare_scipy_s": bare,
            "generate_ns_per_track_point": best["generate_s"] / track_points * 1e9,
            "bare_ns_per_track_point": bare / track_points * 1e9,
            "generation_over_bare": best["generate_s"] / bare,
        }
        rows.append(row)
        print(
            f"L~={L:g} Ls={grid.Ls} ({row['slabs']} slabs of {row['slab_rows']} rows): "
            f"generation {best['generate_s']:.2f} s "
            f"({row['generate_ns_per_track_point']:.2f} ns per track point), bare scipy.fft "
            f"{bare:.2f} s ({row['bare_ns_per_track_point']:.2f} ns) -> "
            f"{row['generation_over_bare']:.2f}x; scan {best['scan_s']:.2f} s",
            flush=True,
        )
        del sim
    save(
        "generation", device, {"repeat": args.repeat, "max_memory": args.max_memory, "cases": rows}
    )


if __name__ == "__main__":
    main()
