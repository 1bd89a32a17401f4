"""Wall time of a built-in campaign, and an estimate of the full ``paper`` campaign from it.

    python bench/campaign.py [--campaign paper-small] [--workers N]

Runs ``clrough sweep`` into a temporary store, then fits the measured per-draw times against
the track size (generation ~ a n, scan ~ c n^p, n = track points; with the large cases of
bench/results/large-*.json for the same device when present) and sums the fit over every
task of ``paper``. In the same run, the bare scipy.fft transforms of every case's shapes
(``common.bare_transforms``, best of 3, once per case, counted once per draw) give the ratio
draw time / bare transforms (generation + scan over them), a cost that travels between
machines better than seconds. Saves bench/results/campaign-<device>.json.
"""

import argparse
import glob
import json
import subprocess
import sys
import tempfile
import time

import numpy as np

from common import RESULTS, bare_transforms, best_of, save
from clrough.campaign import load_campaign
from clrough.device import Device
from clrough.model import Model
from clrough.store import Store


def track_points(alpha, b, L):
    grid = Model.from_dimensionless(alpha, b, L).grid
    return grid.track_shape[0] * grid.track_shape[1]


def measured_draws(root):
    """(track points, generate_s, scan_s) of every stored draw."""
    rows = []
    for draw in Store(root).contents()[0]:
        meta = draw.meta
        t, task = meta["summary"]["timings"], meta["task"]
        rows.append(
            (track_points(task["alpha"], task["b"], task["L_tilde"]), t["generate_s"], t["scan_s"])
        )
    return np.array(rows)


def large_draws(device_name):
    rows = []
    for path in glob.glob(str(RESULTS / "large-*.json")):
        record = json.loads(open(path).read())
        if record["device"]["name"] != device_name:
            continue
        for case in record["results"]["cases"]:
            n = case["track_shape"][0] * case["track_shape"][1]
            rows.append((n, case["generate_s"], case["scan_s"]))
    return np.array(rows).reshape(-1, 3)


def bare_fft_s(campaign):
    """Seconds of the bare transforms of all the campaign's draws: each case's, times draws."""
    return campaign.draws * sum(
        best_of(bare_transforms(Model.from_dimensionless(*case))) for case in campaign.cases
    )


def fit(points):
    """Generation seconds per track point, and the power law of the scan time."""
    n, gen, scan = points.T
    big = n >= np.quantile(n, 0.5)
    per_point = float(np.sum(gen[big] * n[big]) / np.sum(n[big] ** 2))
    p, log_c = np.polyfit(np.log(n[big]), np.log(scan[big]), 1)
    return per_point, float(np.exp(log_c)), float(p)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--campaign", default="paper-small")
    parser.add_argument("--workers", type=int)
    parser.add_argument("--device")
    args = parser.parse_args()
    device = Device(args.device)
    with tempfile.TemporaryDirectory() as root:
        cmd = (
            [sys.executable, "-m", "clrough.cli", "sweep", args.campaign, "--out", root, "--quiet"]
            + (["--device", args.device] if args.device else [])
            + (["--workers", str(args.workers)] if args.workers else [])
        )
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True)
        wall = time.perf_counter() - t0
        small = measured_draws(root)
    points = np.concatenate([small, large_draws(device.info["name"])])
    per_point, c, p = fit(points)
    campaign = load_campaign(args.campaign)
    tasks = campaign.tasks()
    bare = bare_fft_s(campaign)
    ratio = float(small[:, 1:].sum() / bare)
    overhead = (wall - small[:, 1:].sum()) / len(tasks)
    paper = load_campaign("paper")
    n = np.array([track_points(a, b, L) for a, b, L in paper.cases])
    per_draw = per_point * n + c * n**p + overhead
    estimate = float(per_draw.sum() * paper.draws)
    print(
        f"{args.campaign}: {len(tasks)} draws in {wall:.1f} s wall "
        f"({small[:, 1].sum():.1f} s generation, {small[:, 2].sum():.1f} s scan, "
        f"{overhead:.2f} s overhead per draw); bare scipy.fft of the same shapes "
        f"{bare:.1f} s: draw / bare {ratio:.1f}"
    )
    print(f"fit: generation {per_point:.3e} s per track point; scan {c:.3e} n^{p:.3f} s")
    print(
        f"paper: {len(paper.tasks())} draws of {len(paper.cases)} cases, estimated "
        f"{estimate / 3600:.1f} h on this device"
    )
    save(
        "campaign",
        device,
        {
            "campaign": args.campaign,
            "draws": len(tasks),
            "wall_s": wall,
            "generate_s": float(small[:, 1].sum()),
            "scan_s": float(small[:, 2].sum()),
            "overhead_per_draw_s": overhead,
            "bare_fft_s": bare,
            "draw_over_bare_fft": ratio,
            "fit": {"generate_s_per_track_point": per_point, "scan_s": f"{c:.4e} * n^{p:.4f}"},
            "paper_estimate_s": estimate,
            "paper_draws": len(paper.tasks()),
            "paper_largest_draw_s": float(per_draw.max()),
        },
    )


if __name__ == "__main__":
    main()
