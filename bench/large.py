"""The paper's largest case and past it: one full draw (generation and scan) per size.

    python bench/large.py [--L 1389 2778] [--max-memory 11G] [--device SPEC]

Each draw runs as ``clrough simulate`` under ``/usr/bin/time -v`` (peak RSS, wall time). In
the same run, a bare ``scipy.fft`` transform of the same band-limited data (the inverse
along y of the kept columns, then the row transforms along x, slab by slab) gives the
reference for the generation throughput. Saves bench/results/large-<device>.json.
"""

import argparse
import json
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import scipy.fft

from common import save
from clrough.device import Device
from clrough.model import Model
from clrough.surface import SurfaceGenerator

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


def bare_scipy(model, generator, slab_rows):
    """Seconds of the bare scipy.fft transforms of both surfaces' band-limited data."""
    rng = np.random.default_rng(0)
    total = 0.0
    for shape in (model.grid.slider_shape, model.grid.track_shape):
        ny, nx = shape
        data = np.empty((ny, generator.columns(shape)), np.complex64)
        data.real, data.imag = rng.standard_normal(data.shape), rng.standard_normal(data.shape)
        t0 = time.perf_counter()
        scipy.fft.ifft(data, axis=0, workers=-1, overwrite_x=True)
        for y0 in range(0, ny, slab_rows):
            scipy.fft.irfft(data[y0:y0 + slab_rows], n=nx, axis=1, workers=-1)
        total += time.perf_counter() - t0
        del data
    return total


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--L", type=float, nargs="+", default=[1389, 2778])
    p.add_argument("--max-memory", default="11G")
    p.add_argument("--device")
    args = p.parse_args()
    device = Device(args.device)
    rows = []
    for L in args.L:
        model = Model.from_dimensionless(ALPHA, B, L)
        summary, rss, wall = run_draw(L, args.max_memory, args.device)
        plan, t = summary["memory_plan"], summary["timings"]
        slab_rows = plan["slab_rows"]
        bare = bare_scipy(model, SurfaceGenerator(device, model, "scipy"), slab_rows)
        row = {"alpha": ALPHA, "b": B, "L_tilde": L, "Ls": model.grid.Ls,
               "track_shape": summary["grid"]["track_shape"], "positions": model.grid.positions,
               "peak_rss_bytes": rss, "planned_host_bytes": plan["host_bytes"],
               "plan_error": plan["host_bytes"] / rss - 1, "slabs": plan["slabs"],
               "slab_rows": slab_rows, "wall_s": wall, **t,
               "bare_scipy_generation_s": bare, "generation_over_bare": t["generate_s"] / bare,
               "scan_method": summary["scan_method"],
               "scan_pairs_fraction": summary["scan_pairs_fraction"],
               "fft_backend": summary["fft_backend"]}
        rows.append(row)
        print(f"L~={L:g} Ls={row['Ls']}: wall {wall:.0f} s (generation {t['generate_s']:.1f} s,"
              f" scan {t['scan_s']:.1f} s), peak RSS {rss / 2**30:.2f} GiB (planned "
              f"{plan['host_bytes'] / 2**30:.2f}), {plan['slabs']} slabs; bare scipy.fft "
              f"{bare:.1f} s -> generation/bare {row['generation_over_bare']:.2f}; pruned "
              f"fraction {row['scan_pairs_fraction']:.2e}", flush=True)
    save("large", device, {"max_memory": args.max_memory, "cases": rows})


if __name__ == "__main__":
    main()
