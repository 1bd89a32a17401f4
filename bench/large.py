"""The paper's largest case and past it: one full draw (generation and scan) per size and budget.

    python bench/large.py [--L 1389 2778] [--max-memory 12G 8G] [--device SPEC]

Each draw runs as ``clrough simulate`` in a fresh process (its peak RSS, wall time), after
one unrecorded warm-up run of the first case (on these virtual machines memory that no
process has touched since boot is several times slower to touch). In the same run, the bare
scipy.fft transforms of the same shapes (``common.bare_transforms``, best of 3) give the
ratio draw time / bare transforms (generation + scan over them), a cost that travels between
machines better than seconds. Saves bench/results/large-<device>.json.
"""

import argparse

from common import bare_transforms, best_of, save, simulate_child
from clrough.device import Device
from clrough.model import Model

ALPHA, B = 4.0, 0.46


def run_draw(L, max_memory, device):
    """One draw in a fresh process: (summary, peak RSS bytes, wall s)."""
    return simulate_child(
        [
            "--alpha",
            str(ALPHA),
            "--b",
            str(B),
            "--L",
            str(L),
            "--draws",
            "1",
            "--seed",
            "0",
            "--max-memory",
            max_memory,
        ],
        device,
    )


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--L", type=float, nargs="+", default=[1389, 2778])
    p.add_argument("--max-memory", nargs="+", default=["12G", "8G"])
    p.add_argument("--device")
    args = p.parse_args()
    device = Device(args.device)
    run_draw(args.L[0], args.max_memory[0], args.device)  # warm-up, not recorded
    rows = []
    for L in args.L:
        for budget in args.max_memory:
            model = Model.from_dimensionless(ALPHA, B, L)
            summary, rss, wall = run_draw(L, budget, args.device)
            plan, t = summary["memory_plan"], summary["timings"]
            bare = best_of(bare_transforms(model))
            row = {
                "alpha": ALPHA,
                "b": B,
                "L_tilde": L,
                "Ls": model.grid.Ls,
                "track_shape": summary["grid"]["track_shape"],
                "positions": model.grid.positions,
                "max_memory": budget,
                "peak_rss_bytes": rss,
                "planned_host_bytes": plan["host_bytes"],
                "plan_error": plan["host_bytes"] / rss - 1,
                "slabs": plan["slabs"],
                "slab_rows": plan["slab_rows"],
                "wall_s": wall,
                **t,
                "scan_method": summary["scan_method"],
                "scan_pairs_fraction": summary["scan_pairs_fraction"],
                "fft_backend": summary["fft_backend"],
                "mean": summary["mean"]["value"],
                "bare_fft_s": bare,
                "draw_over_bare_fft": (t["generate_s"] + t["scan_s"]) / bare,
            }
            rows.append(row)
            print(
                f"L~={L:g} Ls={row['Ls']} --max-memory {budget}: wall {wall:.1f} s "
                f"(generation {t['generate_s']:.1f} s, scan {t['scan_s']:.1f} s), peak RSS "
                f"{rss / 2**30:.2f} GiB (planned {plan['host_bytes'] / 2**30:.2f}), "
                f"{plan['slabs']} slabs of {plan['slab_rows']} rows; pruned fraction "
                f"{row['scan_pairs_fraction']:.2e}; mean d0~ {row['mean']:.6f}; bare "
                f"scipy.fft {bare:.2f} s, draw / bare {row['draw_over_bare_fft']:.1f}",
                flush=True,
            )
    save("large", device, {"cases": rows})


if __name__ == "__main__":
    main()
