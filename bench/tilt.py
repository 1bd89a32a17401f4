"""The tilted slider against the fixed one: wall time of the scans of the same surfaces.

    python bench/tilt.py [--L 44 100 327] [--repeat 3] [--device SPEC]

For alpha = 4, b = 0.46 at each L_tilde (surfaces generated on the device in one piece):
the fixed pruned scan and the tilted scan (whose time includes its own fixed scan, which it
needs for its tables and warm starts) are timed alternately, best of --repeat after a
warm-up, so their ratio is measured in one run on the same load. Also the tilted search's
work: pivots, exact pairs, bounds per position. Saves bench/results/tilt-<device>.json.
"""

import argparse
import time

import numpy as np

from common import save
from clrough.device import Device
from clrough.model import Model
from clrough.scan import make_scanner
from clrough.surface import make_source

ALPHA, B = 4.0, 0.46


def timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


def case(device, L, repeat):
    model = Model.from_dimensionless(ALPHA, B, L)
    gen = make_source(device, model)
    track, slider = gen.track(0, 0), gen.slider(0, 0)
    device.queue.finish()
    fixed = make_scanner(device, "pruned")
    tilted = make_scanner(device, "pruned", "tilt")
    fixed(track, slider), tilted(track, slider)  # warm-up: kernels built, buffers made
    times = {"fixed_s": [], "tilt_s": []}
    for _ in range(repeat):
        _, t = timed(lambda: fixed(track, slider))
        times["fixed_s"].append(t)
        result, t = timed(lambda: tilted(track, slider))
        times["tilt_s"].append(t)
    npos = model.grid.positions
    best = {k: min(v) for k, v in times.items()}
    counts = np.bincount(result.support_count, minlength=4)[1:]
    rq_star = np.sqrt(2) * model.Rq
    return {
        "alpha": ALPHA,
        "b": B,
        "L_tilde": L,
        "Ls": model.grid.Ls,
        "positions": npos,
        **best,
        "ratio": best["tilt_s"] / best["fixed_s"],
        "times": times,
        "identical_fixed_d0": bool(np.array_equal(result.d0, fixed(track, slider).d0)),
        "tilt_work_per_position": {k: v / npos for k, v in result.tilt_work.items()},
        "support_fractions": (counts / counts.sum()).tolist(),
        "mean_d0_tilde": float(result.d0.mean() / rq_star),
        "mean_d_tilt_tilde": float(result.d_tilt.mean() / rq_star),
    }


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--device")
    p.add_argument("--L", type=float, nargs="+", default=[44, 100, 327])
    p.add_argument("--repeat", type=int, default=3)
    args = p.parse_args()
    device = Device(args.device)
    print(f"device: {device.info['platform']}: {device.info['name']}")
    rows = []
    for L in args.L:
        row = case(device, L, args.repeat)
        rows.append(row)
        work = row["tilt_work_per_position"]
        print(
            f"L~={L:g} Ls={row['Ls']}: fixed {row['fixed_s']:.3f} s, tilted "
            f"{row['tilt_s']:.3f} s, ratio {row['ratio']:.2f}; per position "
            f"{work['pivots']:.2f} pivots, {work['exact_pairs']:.0f} exact pairs; supports "
            f"1/2/3: {', '.join(f'{100 * f:.1f} %' for f in row['support_fractions'])}"
        )
    save("tilt", device, {"cases": rows})


if __name__ == "__main__":
    main()
