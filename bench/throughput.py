"""Generation and brute-force scan throughput, against a plain numpy loop and the device's limit.

    python bench/throughput.py [--device SPEC] [--L 8 20 44]

The brute-force scan is timed in the device's kernel shape and in the other one
(``clrough.device.KERNEL_SHAPES``), in the same run. Prints a table and saves
bench/results/throughput-<device>.json.
"""

import argparse

import numpy as np
import pyopencl as cl
import pyopencl.array as cl_array

from common import best_of, save
from clrough.device import KERNEL_SHAPES, Device
from clrough.fft import available_backends
from clrough.model import Model
from clrough.scan import make_scanner, scan_reference
from clrough.surface import make_source

ALPHA, B = 3.2, 0.46


def micro_pairs_per_s(device):
    """Subtract+max pairs/s of kernels/micro.cl: the device's attainable rate for the scan."""
    kernel = cl.Kernel(device.program("micro"), "subtract_max")
    items, iterations = 64 * device.info["compute_units"] * 64, 20000
    out = cl.Buffer(device.context, cl.mem_flags.WRITE_ONLY, 4 * items)

    def run():
        kernel(device.queue, (items,), (64,), out, np.int32(iterations), np.float32(0.5))
        device.queue.finish()

    return items * iterations * 64 / best_of(run)


def generation(device, model, fft):
    gen = make_source(device, model, fft)

    def run():
        gen.slider(0, 0), gen.track(0, 0)
        device.queue.finish()

    points = sum(np.prod(s) for s in (model.grid.slider_shape, model.grid.track_shape))
    return points / best_of(run)


def scan_rates(devices, model, numpy_reference):
    """Brute-force pairs/s on each of ``devices`` (by kernel shape; the first is the
    default's), and of the numpy loop."""
    device = devices[0]
    gen = make_source(device, model)
    track, slider = gen.track(0, 0), gen.slider(0, 0)
    pairs = (track.shape[1] - slider.shape[1] + 1) * slider.shape[0] * slider.shape[1]
    by_shape = {}
    for other in devices:
        t, s = (cl_array.to_device(other.queue, a.get()) for a in (track, slider))
        scanner = make_scanner(other, "brute")
        by_shape[other.kernel_shape] = pairs / best_of(lambda: scanner(t, s))
    out = {
        "pairs": int(pairs),
        "brute_pairs_per_s": by_shape[device.kernel_shape],
        "brute_pairs_per_s_by_kernel_shape": by_shape,
    }
    if numpy_reference:
        t, s = track.get(), slider.get()
        out["numpy_pairs_per_s"] = pairs / best_of(lambda: scan_reference(t, s), repeat=1)
    return out


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--device")
    p.add_argument("--L", type=float, nargs="+", default=[8, 20, 44])
    p.add_argument(
        "--numpy-up-to", type=float, default=44, help="largest L_tilde for the (slow) numpy loop"
    )
    args = p.parse_args()
    device = Device(args.device)
    devices = [device] + [
        Device(args.device, kernel_shape=shape)
        for shape in KERNEL_SHAPES
        if shape != device.kernel_shape
    ]
    micro = micro_pairs_per_s(device)
    print(f"device: {device.info['platform']}: {device.info['name']}")
    print(f"subtract+max micro-kernel: {micro:.3e} pairs/s")
    rows = []
    for L in args.L:
        model = Model.from_dimensionless(ALPHA, B, L)
        row = {
            "alpha": ALPHA,
            "b": B,
            "L_tilde": L,
            "Ls": model.grid.Ls,
            **scan_rates(devices, model, L <= args.numpy_up_to),
        }
        row["brute_over_micro"] = row["brute_pairs_per_s"] / micro
        if "numpy_pairs_per_s" in row:
            row["brute_over_numpy"] = row["brute_pairs_per_s"] / row["numpy_pairs_per_s"]
        row["generation_points_per_s"] = {
            f: generation(device, model, f) for f in available_backends()
        }
        rows.append(row)
        gen = ", ".join(f"{f} {v:.3e}" for f, v in row["generation_points_per_s"].items())
        shapes = ", ".join(
            f"{k} shape {v:.3e}" for k, v in row["brute_pairs_per_s_by_kernel_shape"].items()
        )
        print(
            f"L~={L:g} Ls={row['Ls']}: brute {row['brute_pairs_per_s']:.3e} pairs/s "
            f"({shapes}; {100 * row['brute_over_micro']:.0f} % of micro"
            + (f", {row['brute_over_numpy']:.0f}x numpy" if "brute_over_numpy" in row else "")
            + f"); generation points/s: {gen}"
        )
    save("throughput", device, {"micro_pairs_per_s": micro, "cases": rows})


if __name__ == "__main__":
    main()
