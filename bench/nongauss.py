"""Non-Gaussian heights: the cost of Johnson's translation as a fraction of generation.

    python bench/nongauss.py [--L 200] [--repeat 3] [--device SPEC]

For alpha = 4, b = 0.46 at L_tilde (default 200), a draw's slider and track are generated
slab by slab into the run's slab buffers exactly as ``Simulation.draw`` makes them (its memory
plan), Gaussian and translated (S = -2, K = 8: SB, the logistic form; S = 0, K = 6: SU), timed
alternately, best of --repeat after a warm-up, so the ratios are measured in one run on the
same load. Also the translation kernel alone on the same slabs (``queue.finish`` around
each), and a bare pass (a device copy of each slab), the floor of any separate pass over
the heights. The translation must cost at most 5 % of generation. Saves
bench/results/nongauss-<device>.json.
"""

import argparse
import time

import pyopencl as cl

from common import save
from clrough.device import Device
from clrough.model import Model
from clrough.simulate import Simulation
from clrough.surface import SLIDER, TRACK

ALPHA, B = 4.0, 0.46
CASES = {"gaussian": (0.0, 3.0), "S=-2 K=8 (SB)": (-2.0, 8.0), "S=0 K=6 (SU)": (0.0, 6.0)}


def generate(sim: Simulation, draw: int) -> None:
    """The draw's slider and track rows, slab by slab into the slab buffers (as a run)."""
    grid, gen = sim.model.grid, sim.generator
    buffers = sim.slab_buffers.arrays(grid, sim.plan.slab_rows)
    streams = [
        gen.stream(shape, 0, draw, surface, reuse=True)
        for shape, surface in ((grid.slider_shape, SLIDER), (grid.track_shape, TRACK))
    ]
    for y0, y1 in sim.plan.slabs:
        for stream, slab in zip(streams, buffers):
            stream.rows(y0, y1, out=None if slab is None else slab[: y1 - y0])
    sim.device.queue.finish()


def pass_only(sim: Simulation, translate: bool) -> float:
    """Seconds of one pass over a draw's slabs (the buffers as they are): the translation
    kernel in place, or (``translate`` False) a device copy of each slab, the floor of any
    pass that reads and writes every height once."""
    grid, gen = sim.model.grid, sim.generator
    buffers = sim.slab_buffers.arrays(grid, sim.plan.slab_rows)
    scratch = cl.Buffer(sim.device.context, cl.mem_flags.READ_WRITE, buffers[1].nbytes)
    total = 0.0
    for y0, y1 in sim.plan.slabs:
        for slab, surface in zip(buffers, (SLIDER, TRACK)):
            rows = slab[: y1 - y0]
            sim.device.queue.finish()
            t0 = time.perf_counter()
            if translate:
                gen.translation.apply(rows, -1.0 if surface == SLIDER else 1.0, 1.0)
            else:
                cl.enqueue_copy(sim.device.queue, scratch, rows.data, byte_count=rows.nbytes)
            sim.device.queue.finish()
            total += time.perf_counter() - t0
    return total


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--L", type=float, default=200.0)
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--device")
    args = p.parse_args()
    device = Device(args.device)
    sims = {
        name: Simulation(
            Model.from_dimensionless(ALPHA, B, args.L, skewness=s, kurtosis=k), device=device
        )
        for name, (s, k) in CASES.items()
    }
    for sim in sims.values():
        generate(sim, 0)  # warm-up: kernels built, pages touched
    times = {name: [] for name in sims}
    kernel = {name: [] for name in sims if name != "gaussian"}
    floor = []
    for rep in range(args.repeat):
        for name, sim in sims.items():
            t0 = time.perf_counter()
            generate(sim, rep + 1)
            times[name].append(time.perf_counter() - t0)
            if name in kernel:
                kernel[name].append(pass_only(sim, True))
            else:
                floor.append(pass_only(sim, False))
    best = {name: min(t) for name, t in times.items()}
    base = best["gaussian"]
    cases = [
        {
            "case": name,
            "skewness": CASES[name][0],
            "kurtosis": CASES[name][1],
            "generate_s": best[name],
            "times": times[name],
            "ratio_to_gaussian": best[name] / base,
            **(
                {
                    "translate_kernel_s": min(kernel[name]),
                    "kernel_times": kernel[name],
                    "kernel_fraction_of_generation": min(kernel[name]) / base,
                }
                if name in kernel
                else {}
            ),
        }
        for name in sims
    ]
    floor_s = min(floor)
    print(
        f"a bare pass (a device copy): {floor_s:.4f} s = {100 * floor_s / base:.2f} % of "
        "Gaussian generation"
    )
    for c in cases:
        extra = (
            f", kernel alone {c['translate_kernel_s']:.4f} s = "
            f"{100 * c['kernel_fraction_of_generation']:.2f} % of Gaussian generation"
            if "translate_kernel_s" in c
            else ""
        )
        print(
            f"{c['case']:>15}: generate {c['generate_s']:.3f} s, "
            f"{c['ratio_to_gaussian']:.4f} x Gaussian{extra}"
        )
    grid = sims["gaussian"].model.grid
    save(
        "nongauss",
        device,
        {
            "alpha": ALPHA,
            "b": B,
            "L_tilde": args.L,
            "Ls": grid.Ls,
            "track_shape": list(grid.track_shape),
            "slab_rows": sims["gaussian"].plan.slab_rows,
            "fft": sims["gaussian"].generator.fft_name,
            "repeat": args.repeat,
            "cases": cases,
            "bare_pass_s": floor_s,
            "bare_pass_times": floor,
            "bare_pass_fraction_of_generation": floor_s / base,
        },
    )


if __name__ == "__main__":
    main()
