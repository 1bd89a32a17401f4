"""Non-Gaussian heights: the cost of Johnson's translation as a fraction of generation.

    python bench/nongauss.py [--L 200] [--repeat 3] [--device SPEC]

For alpha = 4, b = 0.46 at L_tilde (default 200), a draw's slider and track are generated
slab by slab into the run's slab buffers exactly as ``Simulation.draw`` makes them (its memory
plan), Gaussian and translated (S = -2, K = 8: SB, the logistic form; S = 0, K = 6: SU), timed
alternately, best of --repeat after a warm-up, so the ratios are measured in one run on the
same load. Also the translation kernel alone on the same slabs (``queue.finish`` around
each), and two floors on the same slabs, with the kernel's own loads and stores
(``bench/floors.cl``): a pass with no arithmetic (the memory traffic of any separate pass
over the heights) and a pass taking one exp per height (the least a Johnson translation
computes; less the first, what it would cost even fused into the pass that writes the
heights); and a whole Gaussian draw (generated, then scanned by the run's default scan).
The translation must cost at most 5 % of generation. Saves
bench/results/nongauss-<device>.json.
"""

import argparse
import time
from importlib.resources import files
from pathlib import Path

import numpy as np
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


def floor_kernels(device: Device) -> dict[str, cl.Kernel]:
    """The kernels of ``bench/floors.cl`` (``vec16.h`` prepended), by name."""
    source = (files("clrough.kernels") / "vec16.h").read_text()
    source += (Path(__file__).parent / "floors.cl").read_text()
    program = cl.Program(device.context, source).build(options=["-w"])
    return {name: cl.Kernel(program, name) for name in ("pass_only", "exp_only")}


def pass_over(sim: Simulation, run) -> float:
    """Seconds of one pass over a draw's slabs (the buffers as they are), ``run(rows,
    surface)`` enqueuing it on each slab's rows, ``queue.finish`` around each."""
    buffers = sim.slab_buffers.arrays(sim.model.grid, sim.plan.slab_rows)
    total = 0.0
    for y0, y1 in sim.plan.slabs:
        for slab, surface in zip(buffers, (SLIDER, TRACK)):
            rows = slab[: y1 - y0]
            sim.device.queue.finish()
            t0 = time.perf_counter()
            run(rows, surface)
            sim.device.queue.finish()
            total += time.perf_counter() - t0
    return total


def translate(sim: Simulation):
    """The translation kernel in place on a slab (``pass_over``'s ``run``)."""
    return lambda rows, surface: sim.generator.translation.apply(
        rows, -1.0 if surface == SLIDER else 1.0, 1.0
    )


def floor(sim: Simulation, kernel: cl.Kernel):
    """A floor kernel in place on a slab (``pass_over``'s ``run``)."""
    return lambda rows, surface: kernel(
        sim.device.queue,
        ((rows.size + 15) // 16,),
        None,
        rows.data,
        np.int32(rows.size),
        np.float32(1.0),
    )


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
    floors = floor_kernels(device)
    gaussian = sims["gaussian"]
    times = {name: [] for name in sims}
    passes = {name: [] for name in [*sims, *floors] if name != "gaussian"}
    draws = []  # a whole Gaussian draw: generated and scanned (the run's default scan)
    for rep in range(args.repeat):
        for name, sim in sims.items():
            t0 = time.perf_counter()
            generate(sim, rep + 1)
            times[name].append(time.perf_counter() - t0)
            if name in passes:
                passes[name].append(pass_over(sim, translate(sim)))
        for name, kernel in floors.items():  # on the Gaussian slabs (exp of them is finite)
            generate(gaussian, rep + 1)
            passes[name].append(pass_over(gaussian, floor(gaussian, kernel)))
        t0 = time.perf_counter()
        gaussian.draw(0, rep + 1, {"generate_s": 0.0, "scan_s": 0.0})
        draws.append(time.perf_counter() - t0)
    best = {name: min(t) for name, t in times.items()}
    base = best["gaussian"]
    fraction = {name: min(t) / base for name, t in passes.items()}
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
                    "translate_kernel_s": min(passes[name]),
                    "kernel_times": passes[name],
                    "kernel_fraction_of_generation": fraction[name],
                    "kernel_fraction_of_draw": min(passes[name]) / min(draws),
                }
                if name in passes
                else {}
            ),
        }
        for name in sims
    ]
    for name in floors:
        print(
            f"{name:>15}: {min(passes[name]):.4f} s = {100 * fraction[name]:.2f} % of "
            "Gaussian generation"
        )
    fused = fraction["exp_only"] - fraction["pass_only"]
    print(f"{'one exp, fused':>15}: {100 * fused:.2f} % of Gaussian generation")
    for c in cases:
        extra = (
            f", kernel alone {c['translate_kernel_s']:.4f} s = "
            f"{100 * c['kernel_fraction_of_generation']:.2f} % of Gaussian generation, "
            f"{100 * c['kernel_fraction_of_draw']:.2f} % of a Gaussian draw"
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
            "floors": {
                name: {
                    "s": min(passes[name]),
                    "times": passes[name],
                    "fraction_of_generation": fraction[name],
                }
                for name in floors
            },
            "one_exp_fused_fraction_of_generation": fused,
            "gaussian_draw_s": min(draws),
            "gaussian_draw_times": draws,
        },
    )


if __name__ == "__main__":
    main()
