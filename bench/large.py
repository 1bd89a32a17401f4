"""The paper's largest case and past it: one full draw (generation and scan) per size and budget.

    python bench/large.py [--L 1389 2778] [--max-memory 12G 8G] [--device SPEC]

Each draw runs as ``clrough simulate`` under ``/usr/bin/time -v`` (peak RSS, wall time), after
one unrecorded warm-up run of the first case (on these virtual machines memory that no
process has touched since boot is several times slower to touch). The generation throughput
against bare transforms is bench/generation.py's. Saves bench/results/large-<device>.json.
"""

import argparse
import json
import re
import subprocess
import sys
import tempfile
from pathlib import Path

from common import save
from clrough.device import Device
from clrough.model import Model

ALPHA, B = 4.0, 0.46


def run_draw(L, max_memory, device):
    """One draw under /usr/bin/time -v: (summary, peak RSS bytes, wall s)."""
    with tempfile.TemporaryDirectory() as out:
        cmd = ["/usr/bin/time", "-v", sys.executable, "-m", "clrough.cli", "simulate",
               "--alpha", str(ALPHA), "--b", str(B), "--L", str(L), "--draws", "1",
               "--seed", "0", "--out", out, "--quiet", "--max-memory", max_memory]
        if device is not None:
            cmd += ["--device", device]
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode:
            raise SystemExit(f"simulate failed for L={L}:\n{proc.stderr}")
        rss_kb = int(re.search(r"Maximum resident set size \(kbytes\): (\d+)", proc.stderr)[1])
        wall = re.search(r"Elapsed \(wall clock\) time \(h:mm:ss or m:ss\): ([\d:.]+)",
                         proc.stderr)[1]
        seconds = sum(float(x) * 60**i for i, x in enumerate(reversed(wall.split(":"))))
        summary = json.loads((Path(out) / "summary.json").read_text())
    return summary, rss_kb * 1024, seconds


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
            row = {"alpha": ALPHA, "b": B, "L_tilde": L, "Ls": model.grid.Ls,
                   "track_shape": summary["grid"]["track_shape"],
                   "positions": model.grid.positions, "max_memory": budget,
                   "peak_rss_bytes": rss, "planned_host_bytes": plan["host_bytes"],
                   "plan_error": plan["host_bytes"] / rss - 1, "slabs": plan["slabs"],
                   "slab_rows": plan["slab_rows"], "wall_s": wall, **t,
                   "scan_method": summary["scan_method"],
                   "scan_pairs_fraction": summary["scan_pairs_fraction"],
                   "fft_backend": summary["fft_backend"], "mean": summary["mean"]["value"]}
            rows.append(row)
            print(f"L~={L:g} Ls={row['Ls']} --max-memory {budget}: wall {wall:.1f} s "
                  f"(generation {t['generate_s']:.1f} s, scan {t['scan_s']:.1f} s), peak RSS "
                  f"{rss / 2**30:.2f} GiB (planned {plan['host_bytes'] / 2**30:.2f}), "
                  f"{plan['slabs']} slabs of {plan['slab_rows']} rows; pruned fraction "
                  f"{row['scan_pairs_fraction']:.2e}; mean d0~ {row['mean']:.6f}", flush=True)
    save("large", device, {"cases": rows})


if __name__ == "__main__":
    main()
