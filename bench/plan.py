"""The memory plan against the measured peak: `clrough simulate` of the tests' cases and L~ = 100.

    python bench/plan.py [--device SPEC] [--cases NAME ...]

Each case runs as `clrough simulate` in a fresh process that reports its own peak resident
memory (VmHWM of /proc/self/status: ru_maxrss would not do, Linux keeps it across exec, so a
child of a large process reports the parent's), after one unrecorded run of the same case
(the first launch of a kernel for new work sizes has PoCL compile it, ~20 MiB once per
machine; the plan does not count it). The plan is `summary.json`'s `memory_plan.host_bytes`:
the process's resident memory when planning (the baseline) plus every component's estimate
(clrough/plan.py). Saves bench/results/plan-<device>.json.
"""

import argparse

from common import save, simulate_child
from clrough.device import Device

PSD = ["--alpha", "4", "--b", "0.46"]
CASES = {  # name: simulate arguments (those of tests/, then L~ = 100 and the white model)
    "L6-surfaces": [*PSD, "--L", "6", "--draws", "2", "--save-surfaces"],
    "L8": ["--alpha", "3.2", "--b", "0.46", "--L", "8", "--draws", "3"],
    "L44-15draws": ["--alpha", "3.2", "--b", "0.46", "--L", "44", "--draws", "15"],
    "L60": [*PSD, "--L", "60", "--draws", "3"],
    "L100": [*PSD, "--L", "100", "--draws", "1"],
    "L100-15draws": [*PSD, "--L", "100", "--draws", "15"],
    "L100-tilt": [*PSD, "--L", "100", "--draws", "1", "--slider-dof", "tilt"],
    "L100-brute": [*PSD, "--L", "100", "--draws", "1", "--scan", "brute"],
    "L100-surfaces": [*PSD, "--L", "100", "--draws", "3", "--save-surfaces"],
    "L300": [*PSD, "--L", "300", "--draws", "1"],
    "L300-0.35G": [*PSD, "--L", "300", "--draws", "1", "--max-memory", "0.35G"],
    "white16-400draws": ["--model", "white", "--Ls", "16", "--draws", "400"],
    "white24-tilt": ["--model", "white", "--Ls", "24", "--draws", "1", "--slider-dof", "tilt"],
    "white500": ["--model", "white", "--Ls", "500", "--draws", "1"],
    "white16-100000draws": ["--model", "white", "--Ls", "16", "--draws", "100000"],
    "white64-20000draws": ["--model", "white", "--Ls", "64", "--draws", "20000"],
}


def measure(args, device=None):
    """`clrough simulate ARGS` in a fresh process: (its peak RSS, its memory plan), bytes."""
    summary, peak, _ = simulate_child(args, device)
    return peak, summary["memory_plan"]


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--device")
    p.add_argument("--cases", nargs="+", choices=sorted(CASES), default=list(CASES))
    args = p.parse_args()
    device = Device(args.device)
    rows = []
    for name in args.cases:
        measure(CASES[name], args.device)  # warm-up: kernels built for these work sizes
        peak, plan = measure(CASES[name], args.device)
        row = {
            "case": name,
            "args": CASES[name],
            "peak_rss_bytes": peak,
            "planned_host_bytes": plan["host_bytes"],
            "baseline_bytes": plan["baseline_bytes"],
            "plan_error": plan["host_bytes"] / peak - 1,
            "slabs": plan["slabs"],
            "slab_rows": plan["slab_rows"],
        }
        rows.append(row)
        print(
            f"{name:<22} measured {peak / 2**20:7.1f} MiB, planned "
            f"{plan['host_bytes'] / 2**20:7.1f} MiB ({100 * row['plan_error']:+5.1f} %), "
            f"baseline {plan['baseline_bytes'] / 2**20:.1f} MiB",
            flush=True,
        )
    worst = max(rows, key=lambda r: abs(r["plan_error"]))
    print(f"worst: {worst['case']} {100 * worst['plan_error']:+.1f} %")
    save("plan", device, {"cases": rows})


if __name__ == "__main__":
    main()
