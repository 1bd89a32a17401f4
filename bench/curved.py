"""Curved sliders against the flat one: wall time of the pruned scan of the same track.

    python bench/curved.py [--L 327] [--repeat 3] [--device SPEC]

For alpha = 4, b = 0.46 at L_tilde (default the paper's 327; surfaces generated on the device
in one piece): the pruned scan of the flat rough slider, of the same slider with a sphere of
R_tilde = 10 and 1000, and of a smooth tip (no roughness) of R_tilde = 10, all on the same
track, timed alternately, best of --repeat after a warm-up, so the ratios to the flat scan
are measured in one run on the same load. Also each scan's fraction of brute force's pairs
and its mean d0. A curved slider must not be slower than the flat one: its bounds are
tighter. Saves bench/results/curved-<device>.json.
"""

import argparse
import time

import numpy as np
import pyopencl.array as cl_array

from common import save
from clrough.device import Device
from clrough.model import Model
from clrough.scan import make_scanner
from clrough.surface import make_source
from clrough.surface.form import FormApplier, SliderForm

ALPHA, B = 4.0, 0.46
SLIDERS = {
    "sphere R_tilde=10": (10.0, True),
    "sphere R_tilde=1000": (1000.0, True),
    "smooth tip R_tilde=10": (10.0, False),
}  # (R_tilde, rough)


def sliders(device, model, rough):
    """The flat rough slider and each of SLIDERS (device arrays), from the same roughness."""
    grid = model.grid
    out = {"flat": rough}
    for name, (R_tilde, has_roughness) in SLIDERS.items():
        slider = rough.copy() if has_roughness else cl_array.zeros_like(rough)
        FormApplier(
            device,
            SliderForm("sphere", R_tilde),
            grid.slider_shape,
            model.rq_star,
            grid.dx / model.lambda0,
        )(slider, 0)
        out[name] = slider
    device.queue.finish()
    return out


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--L", type=float, default=327.0)
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--device")
    args = p.parse_args()
    device = Device(args.device)
    model = Model.from_dimensionless(ALPHA, B, args.L)
    gen = make_source(device, model)
    track = gen.track(0, 0)
    every = sliders(device, model, gen.slider(0, 0))
    scanner = make_scanner(device, "pruned")
    results = {name: scanner(track, slider) for name, slider in every.items()}  # warm-up
    times = {name: [] for name in every}
    for _ in range(args.repeat):
        for name, slider in every.items():
            t0 = time.perf_counter()
            scanner(track, slider)
            times[name].append(time.perf_counter() - t0)
    best = {name: min(t) for name, t in times.items()}
    rq_star = np.float32(model.rq_star)
    cases = [
        {
            "slider": name,
            "scan_s": best[name],
            "ratio_to_flat": best[name] / best["flat"],
            "times": times[name],
            "pairs_fraction": results[name].work.fraction,
            "mean_d0_tilde": float((results[name].d0 / rq_star).mean()),
        }
        for name in every
    ]
    for c in cases:
        print(
            f"{c['slider']:>22}: {c['scan_s']:.3f} s, {c['ratio_to_flat']:.3f} x flat, "
            f"pairs {c['pairs_fraction']:.2e} of brute, <d0> {c['mean_d0_tilde']:.4f}"
        )
    save(
        "curved",
        device,
        {
            "alpha": ALPHA,
            "b": B,
            "L_tilde": args.L,
            "Ls": model.grid.Ls,
            "positions": model.grid.positions,
            "repeat": args.repeat,
            "cases": cases,
        },
    )


if __name__ == "__main__":
    main()
